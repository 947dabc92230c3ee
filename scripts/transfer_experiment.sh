#!/usr/bin/env bash
# Transfer-learning comparison on synthetic data (docs/benchmarks_predictor.md): a teacher trained on HDV–HDV
# data, then on a small AV–HDV set (different target response): HAI (from scratch), fine-tuning, CTF
# (distillation without hints), hint + distillation (the named recipes of `iaplan train --stage`); all
# evaluated on a held-out AV–HDV set. For several seeds and data sizes use `iaplan compare-predictors`.
# Usage: scripts/transfer_experiment.sh BUILD_DIR WORK_DIR TEACHER.pt [AV_HDV_EPISODES] [SEED]
set -euo pipefail
build=${1:?build dir}
work=${2:?work dir}
teacher=${3:?teacher model}
episodes=${4:-60}
seed=${5:-1}
iaplan="$build/src/app/iaplan"
mkdir -p "$work"
"$iaplan" synthetic-dataset --kind av_hdv --out "$work/av_train" --episodes "$episodes" --seed 11
"$iaplan" synthetic-dataset --kind av_hdv --out "$work/av_test" --episodes 200 --seed 12
run() { local name=$1; shift; "$iaplan" train --data "$work/av_train" --seed "$seed" --threads 1 "$@" \
  2> "$work/$name.log"; tail -n 1 "$work/$name.log"; }
run hai --stage hai --out "$work/hai.pt"
run finetune --stage finetune --teacher "$teacher" --out "$work/finetune.pt"
run ctf --stage ctf --teacher "$teacher" --out "$work/ctf.pt"
run student --stage student --teacher "$teacher" --out "$work/student.pt"
"$iaplan" evaluate --data "$work/av_test" --json "$work/eval.json" --model teacher="$teacher" \
  --model hai="$work/hai.pt" --model finetune="$work/finetune.pt" --model ctf="$work/ctf.pt" \
  --model hint_distill="$work/student.pt"
