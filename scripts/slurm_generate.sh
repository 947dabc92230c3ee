#!/usr/bin/env bash
# Example Slurm job array: 50 shards of one generation run, then a merge job.
#   sbatch --array=1-50 scripts/slurm_generate.sh            # generation
#   sbatch --dependency=afterok:<jobid> --wrap "build/src/app/iaplan merge --out out/hdv_all out/shards/*"
#SBATCH --job-name=iaplan-generate
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=01:00:00
#SBATCH --output=logs/iaplan-%A_%a.out
set -euo pipefail
SHARDS="${SHARDS:-50}"
EPISODES="${EPISODES:-100000}"
CONFIG="${CONFIG:-configs/hdv_dataset.yaml}"
i="${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=1-$SHARDS}"
build/src/app/iaplan generate --config "$CONFIG" --episodes "$EPISODES" --shard "$i/$SHARDS" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "out/shards/$i" --quiet --overwrite
