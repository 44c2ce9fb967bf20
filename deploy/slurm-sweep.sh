#!/bin/bash
# A campaign on Slurm: an array of 8 shards, then the merge.
#
#   sbatch deploy/slurm-sweep.sh campaigns/paper-dispersions.toml out/paper
#   # when the array is done (or chain it: see slurm-merge.sh)
#   sbatch --dependency=afterok:<array job id> deploy/slurm-merge.sh out/paper
#
# Each task flies the runs with run % 8 == task id on all the cores it is
# given (--jobs $SLURM_CPUS_PER_TASK); the table does not depend on how the
# runs are split, so change --array and --cpus-per-task freely.
#SBATCH --job-name=vskye-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --output=vskye-sweep-%A_%a.log
set -euo pipefail
campaign=${1:?usage: sbatch slurm-sweep.sh CAMPAIGN.toml OUT_DIR}
out=${2:?usage: sbatch slurm-sweep.sh CAMPAIGN.toml OUT_DIR}
here=${SLURM_SUBMIT_DIR:-$(pwd)}
# Task ids run from SLURM_ARRAY_TASK_MIN (0 above) up; count them from 0.
index=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
exec "$here/deploy/run-shard.sh" "$index" "$SLURM_ARRAY_TASK_COUNT" \
    "$campaign" "$out" --jobs "${SLURM_CPUS_PER_TASK:-0}"
