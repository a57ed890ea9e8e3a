#!/usr/bin/env bash
# A fine grid split over a SLURM job array, one shard per task, then merged into the
# exact CSV an unsharded run writes. Submit with
#
#   sbatch --array=1-16 examples/slurm-array.sh configs/paper-extended.toml out/
#
# and, when every task has finished (e.g. sbatch --dependency=afterok:JOBID),
#
#   MERGE=1 examples/slurm-array.sh configs/paper-extended.toml out/
#
# Outside SLURM, SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT can be set by hand.
#SBATCH --job-name=cdpr-wfw
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
set -euo pipefail
config=${1:?config}
dir=${2:?output directory}
bin=${CDPR_WFW:-cdpr-wfw}
count=${SLURM_ARRAY_TASK_COUNT:-16}
mkdir -p "$dir"
if [[ "${MERGE:-0}" == 1 ]]; then
  "$bin" merge "$dir"/part-*.csv -o "$dir/wfw.csv"
  exit
fi
k=${SLURM_ARRAY_TASK_ID:?run as an array task or set SLURM_ARRAY_TASK_ID}
"$bin" analyze "$config" --shard "$k/$count" --threads "${SLURM_CPUS_PER_TASK:-2}" \
  --set grid.step=0.01 -o "$dir/part-$k.csv" --summary "$dir/part-$k.json"
