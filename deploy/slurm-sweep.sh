#!/bin/bash
# A campaign on Slurm: an array of 8 shards, then the merge. Submit from
# the project root (the directory holding deploy/): the task finds
# deploy/run-shard.sh there, and CAMPAIGN and OUT_DIR are relative to it.
#
#   sbatch deploy/slurm-sweep.sh campaigns/paper-dispersions.toml out/paper
#   # when the array is done (or chain it: see slurm-merge.sh)
#   sbatch --dependency=afterok:<array job id> deploy/slurm-merge.sh out/paper
#
# Each task asks for one CPU, which every node has, and flies its runs
# (run % 8 == task id) on as many threads as it is given CPUs
# (--jobs $SLURM_CPUS_PER_TASK). Size it on the sbatch command line, which
# overrides the lines below: `sbatch --cpus-per-task=4 …` on nodes with at
# least 4 CPUs, `--array=0-15` for more shards; the tables do not depend
# on how the runs are split. A request larger than every node is accepted
# and then pends forever (squeue: PartitionConfig).
#SBATCH --job-name=vskye-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=vskye-sweep-%A_%a.log
set -euo pipefail
campaign=${1:?usage: sbatch slurm-sweep.sh CAMPAIGN.toml OUT_DIR}
out=${2:?usage: sbatch slurm-sweep.sh CAMPAIGN.toml OUT_DIR}
here=${SLURM_SUBMIT_DIR:-$(pwd)}
if [ ! -f "$here/deploy/run-shard.sh" ]; then
    echo "$0: no deploy/run-shard.sh in $here: run sbatch from the project root" >&2
    exit 2
fi
# Task ids run from SLURM_ARRAY_TASK_MIN (0 above) up; count them from 0.
index=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
exec "$here/deploy/run-shard.sh" "$index" "$SLURM_ARRAY_TASK_COUNT" \
    "$campaign" "$out" --jobs "${SLURM_CPUS_PER_TASK:-1}"
