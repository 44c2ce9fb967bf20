#!/usr/bin/env bash
# One-time setup on a fresh machine: what the tests and the viewer need
# beyond Rust. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

# The Rerun viewer and CLI, and the Python reader the .rrd tests use. The
# version must match the `rerun` crate pinned in Cargo.toml.
if ! python3 -c 'import rerun, sys; sys.exit(rerun.__version__ != "0.36.3")' 2>/dev/null; then
    python3 -m pip install --quiet --disable-pip-version-check rerun-sdk==0.36.3
fi

# tmux drives the keyboard mode in a real terminal in the tests.
if ! command -v tmux >/dev/null; then
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq tmux
fi

cargo fetch --locked
