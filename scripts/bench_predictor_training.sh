#!/usr/bin/env bash
# Training-throughput and accuracy measurement of the predictor on synthetic data (docs/benchmarks_predictor.md).
# Usage: scripts/bench_predictor_training.sh BUILD_DIR WORK_DIR [EPISODES] [EPOCHS] [EXTRA_TRAIN_ARGS...]
# Writes WORK_DIR/{train,test} datasets (seeds 1 and 2), WORK_DIR/teacher.pt, WORK_DIR/train.log,
# WORK_DIR/eval.json; prints the train summary line and the evaluation table.
set -euo pipefail
build=${1:?build dir}
work=${2:?work dir}
episodes=${3:-1100}
epochs=${4:-40}
shift $(( $# < 4 ? $# : 4 ))
iaplan="$build/src/app/iaplan"
mkdir -p "$work"
"$iaplan" synthetic-dataset --out "$work/train" --episodes "$episodes" --seed 1
"$iaplan" synthetic-dataset --out "$work/test" --episodes $(( episodes / 5 )) --seed 2
start=$(date +%s)
"$iaplan" train --stage teacher --data "$work/train" --out "$work/teacher.pt" --seed 1 --epochs "$epochs" \
  --threads 1 "$@" 2> "$work/train.log"
end=$(date +%s)
tail -n 1 "$work/train.log"
echo "wall time of iaplan train: $(( end - start )) s"
"$iaplan" evaluate --model teacher="$work/teacher.pt" --data "$work/test" --json "$work/eval.json"
