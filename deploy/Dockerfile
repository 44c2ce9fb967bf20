# The batch image: the headless binary (no Rerun viewer: `viz` off), the
# missions, campaigns and these scripts under /opt/vskye-viz.
#   docker build -f deploy/Dockerfile -t vskye-viz .
FROM rust:1.95 AS build
WORKDIR /src
COPY . .
RUN cargo build --release --no-default-features

FROM debian:bookworm-slim
COPY --from=build /src/target/release/vskye-viz /usr/local/bin/vskye-viz
COPY missions /opt/vskye-viz/missions
COPY campaigns /opt/vskye-viz/campaigns
COPY deploy /opt/vskye-viz/deploy
WORKDIR /opt/vskye-viz
ENTRYPOINT []
