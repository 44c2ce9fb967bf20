#!/bin/sh
# One shard of a campaign, as a batch engine's array task runs it.
#
#   run-shard.sh INDEX COUNT CAMPAIGN.toml OUT_DIR [sweep options...]
#
# INDEX is the engine's 0-based task index (Kubernetes JOB_COMPLETION_INDEX,
# Slurm SLURM_ARRAY_TASK_ID minus its first index), COUNT the number of
# tasks. The task flies the runs with run % COUNT == INDEX
# (`--shard INDEX+1/COUNT`) into OUT_DIR/shard-INDEX; `vskye-viz sweep merge
# OUT_DIR/shard-* --out OUT_DIR/merged` then gives the unsharded tables.
# VSKYE_VIZ names the binary (default: vskye-viz on PATH).
set -eu
if [ "$#" -lt 4 ]; then
    echo "usage: $0 INDEX COUNT CAMPAIGN.toml OUT_DIR [sweep options...]" >&2
    exit 2
fi
index=$1 count=$2 campaign=$3 out=$4
shift 4
case "$index$count" in
    *[!0-9]*) echo "$0: INDEX and COUNT must be whole numbers, got '$index' '$count'" >&2; exit 2 ;;
esac
if [ "$index" -ge "$count" ]; then
    echo "$0: INDEX $index is not below COUNT $count" >&2
    exit 2
fi
exec "${VSKYE_VIZ:-vskye-viz}" sweep "$campaign" \
    --shard "$((index + 1))/$count" --out "$out/shard-$index" --quiet "$@"
