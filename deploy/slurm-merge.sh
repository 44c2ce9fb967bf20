#!/bin/bash
# The merge step after slurm-sweep.sh's array, submitted like it from the
# project root (OUT_DIR is relative to where sbatch runs; one CPU):
#
#   jid=$(sbatch --parsable deploy/slurm-sweep.sh CAMPAIGN.toml OUT_DIR)
#   sbatch --dependency=afterok:$jid deploy/slurm-merge.sh OUT_DIR
#
# Writes OUT_DIR/merged/runs.csv and summary.json, byte for byte what one
# unsharded sweep writes; fails if a shard is missing.
#SBATCH --job-name=vskye-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:05:00
#SBATCH --output=vskye-merge-%j.log
set -euo pipefail
out=${1:?usage: sbatch slurm-merge.sh OUT_DIR}
"${VSKYE_VIZ:-vskye-viz}" sweep merge "$out"/shard-* --out "$out/merged"
