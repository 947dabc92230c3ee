#!/usr/bin/env bash
# Issue 18, item 1: the student's plan sensitivity. Trains the paper's student (Algorithm 1) and the student
# with each lever of docs/predictor.md ("Student initialisation", "Gate regularisation", "Counterfactual
# branches as training data") over three seeds on the closed-loop AV–HDV data of models/README.md, beside the
# teacher, HAI, CTF and the fine-tuned teacher, and scores every model on the AV–HDV test split and on
# held-out counterfactual branches (docs/results.md, "The student's plan sensitivity").
#
#   bash scripts/student_levers.sh [--out DIR] [--iaplan BIN] [--levers a,b,...] [--seeds N] [--merge]
#
# --merge adds the forced merge of configs/merge.yaml to the AV–HDV data (closed-loop logs with the teacher
# driving, both speed classes, the same split sizes and their own seeds), and trains the shipped recipe
# (student_init: teacher_decoder) and the baselines on the pooled data (cmp/merge_*; models/README.md), then
# the merge student with the merge's own counterfactual branches and its no-plan ablation (the merge models of
# configs/merge.yaml: models/student_merge.pt, models/no_plan_merge.pt).
#
# Every step is skipped when its output exists (compare-predictors runs continue with --resume), so a rerun
# after an interruption loses nothing. One job at a time, one torch thread each.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out=/tmp/student
iaplan="$root/build/src/app/iaplan"
seeds=3
levers="init_decoder,init_teacher,branches,gate10,decoder_branches,decoder_gate10,teacher_branches"
merge=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --iaplan) iaplan=$2; shift 2 ;;
    --levers) levers=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --merge) merge=1; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"/{cfg,logs,data,cf,cmp}
out="$(cd "$out" && pwd)"
cd "$out"
step() { printf '\n== [%s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

# ---- 1. configs: the closed loop with the shipped teacher driving (models/README.md), the shipped default ----
models="$root/models"
scenarios="$root/sumo_scenarios/highway3"
if [ ! -f cfg/closed_loop.yaml ]; then
  sed -e "s|\.\./models/teacher_closed_loop\.calibration\.json|../models/teacher.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/teacher\.calibration\.json|../models/teacher.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/no_plan\.calibration\.json|../models/no_plan.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/cv\.calibration\.json|../models/cv.calibration.json|" \
    -e "s|^  predictor: student |  predictor: teacher |" \
    -e "s|\.\./models/|$models/|g" -e "s|\.\./sumo_scenarios/highway3|$scenarios|g" \
    "$root/configs/default.yaml" | awk '/^  (student|finetune):/ {skip=1; next} skip && /^    / {next} {skip=0; print}' \
    > cfg/closed_loop.yaml
  sed "s|sumocfg: $scenarios/highway_high.sumocfg|sumocfg: $scenarios/highway_low.sumocfg|" cfg/closed_loop.yaml \
    > cfg/closed_loop_low.yaml
  sed -e "s|\.\./models/|$models/|g" -e "s|\.\./sumo_scenarios/highway3|$scenarios|g" "$root/configs/default.yaml" \
    > cfg/default_abs.yaml
  sed "s|\.\./sumo_scenarios/highway3|$scenarios|" "$root/configs/hdv_dataset.yaml" > cfg/hdv_dataset.yaml
  # The paper's recipe (Algorithm 1, random start); each lever adds its training: keys.
  grep -v "^  student_init:" "$root/configs/teacher_training.yaml" > cfg/teacher_training.yaml
fi

# ---- 2. data: closed-loop AV–HDV train/calibration/test (models/README.md), the HDV–HDV training set (only its
#         sample count: the student-data size is 0.05 x it, as for the shipped student) -------------------------
generate() {  # NAME CONFIG SCENARIO SEED EPISODES [extra...]
  local name=$1 config=$2 scenario=$3 seed=$4 episodes=$5; shift 5
  [ -f "logs/$name/manifest.json" ] && return
  step "generate $name"
  "$iaplan" generate --config "$config" --scenario "$scenario" --seed "$seed" --episodes "$episodes" --jobs 1 \
    --max-failed "$episodes" --quiet --out "logs/$name" "$@"
}
dataset() {  # NAME RUN...
  local name=$1; shift
  [ -f "data/$name/meta.json" ] && return
  local args=()
  for r in "$@"; do args+=(--logs "logs/$r"); done
  "$iaplan" dataset "${args[@]}" --out "data/$name"
}
high="$scenarios/highway_high.sumocfg"
low="$scenarios/highway_low.sumocfg"
generate av_high_train cfg/closed_loop.yaml "$high" 11 160 --policy pipeline
generate av_high_cal cfg/closed_loop.yaml "$high" 1311 60 --policy pipeline
generate av_high_test cfg/closed_loop.yaml "$high" 4411 60 --policy pipeline
generate av_low_train cfg/closed_loop.yaml "$low" 12 80 --policy pipeline
generate av_low_cal cfg/closed_loop.yaml "$low" 1312 30 --policy pipeline
generate av_low_test cfg/closed_loop.yaml "$low" 4412 30 --policy pipeline
for s in train cal test; do dataset "av_$s" "av_high_$s" "av_low_$s"; done
generate hdv_high_train cfg/hdv_dataset.yaml "$high" 1 700
generate hdv_low_train cfg/hdv_dataset.yaml "$low" 2 350
dataset hdv_train hdv_high_train hdv_low_train

# ---- 3. counterfactual branches: held-out scoring scenes (the shipped config, seed 1, as docs/results.md; the
#         scripted AV drives up to the branch, so the scenes do not depend on the shipped models) and
#         training branches on other seeds (21 and 22; the closed-loop data use 11/12, 1311/1312, 4411/4412) -----
counterfactual() {  # NAME CONFIG SEED SCENES [--model ...]
  local name=$1 config=$2 seed=$3 scenes=$4; shift 4
  [ -f "cf/$name/summary.json" ] && return
  step "counterfactual $name"
  "$iaplan" counterfactual --config "$config" --seed "$seed" --scenes "$scenes" --jobs 1 --quiet --resume \
    --out "cf/$name" "$@" > /dev/null
}
counterfactual eval_default200 cfg/default_abs.yaml 1 200 --policy scripted --model teacher="$models/teacher.pt"
counterfactual eval_high cfg/closed_loop.yaml 7001 100 --policy scripted --model teacher="$models/teacher.pt"
counterfactual train_high cfg/closed_loop.yaml 21 300
counterfactual train_low cfg/closed_loop_low.yaml 22 150

# ---- 4. the lever configs: teacher_training.yaml plus the training: keys of each lever ---------------------------
lever_keys() {  # NAME -> the extra training: lines
  local branches="  branch_data: [$out/cf/train_high, $out/cf/train_low]"
  case "$1" in
    init_decoder) echo "  student_init: teacher_decoder" ;;
    init_teacher) echo "  student_init: teacher" ;;
    branches) echo "$branches" ;;
    gate1) echo "  gate_weight: 1.0" ;;
    gate10) echo "  gate_weight: 10.0" ;;
    decoder_branches) printf '  student_init: teacher_decoder\n%s\n' "$branches" ;;
    decoder_gate10) printf '  student_init: teacher_decoder\n  gate_weight: 10.0\n' ;;
    teacher_branches) printf '  student_init: teacher\n%s\n' "$branches" ;;
    decoder_branches_gate10) printf '  student_init: teacher_decoder\n  gate_weight: 10.0\n%s\n' "$branches" ;;
    decoder_whatif) printf '  student_init: teacher_decoder\n  whatif_weight: 1.0\n' ;;
    *) echo "unknown lever $1" >&2; exit 2 ;;
  esac
}
for lever in ${levers//,/ }; do
  [ -f "cfg/$lever.yaml" ] && continue
  { cat cfg/teacher_training.yaml; lever_keys "$lever"; } > "cfg/$lever.yaml"
done

# ---- 5. the comparison: the paper's recipes, then the student with each lever (same data, split and seeds) ----
student_data=data/av_train test_data=data/av_test cf_eval=cf/eval_default200
compare() {  # DIR CONFIG NETWORKS [extra...] (data: $student_data, $test_data, $cf_eval)
  local dir=$1 config=$2 networks=$3; shift 3
  [ -f "cmp/$dir/table.json" ] && grep -q '"cf_ade_m"' "cmp/$dir/table.json" && return
  local resume=()
  [ -f "cmp/$dir/manifest.json" ] && resume=(--resume)
  step "compare-predictors $dir ($networks)"
  "$iaplan" compare-predictors --teacher "$models/teacher.pt" --teacher-data data/hdv_train \
    --student-data "$student_data" --test "$test_data" --seeds "$seeds" --student-sizes 0.05 --networks "$networks" \
    --epochs 15 --config "$config" --jobs 1 --out "cmp/$dir" --counterfactual "$cf_eval" "${resume[@]}" "$@" \
    > "cmp/$dir.out" 2> "cmp/$dir.err"
}
compare base05 cfg/teacher_training.yaml student,hai,ctf,finetune
for lever in ${levers//,/ }; do
  compare "$lever" "cfg/$lever.yaml" student --label student="student_$lever"
done

# ---- 6. the table over seeds ------------------------------------------------------------------------------------
/usr/bin/python3 "$root/scripts/student_levers_table.py" "$out" base05 ${levers//,/ } > student_levers.md
step "wrote $out/student_levers.md"

# ---- 7. (--merge) the forced merge in the AV–HDV data -------------------------------------------------------------
[ "$merge" = 1 ] || exit 0
merge_scenarios="$root/sumo_scenarios/merge"
if [ ! -f cfg/merge_closed_loop.yaml ]; then
  sed -e "s|\.\./models/teacher_closed_loop\.calibration\.json|../models/teacher.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/teacher\.calibration\.json|../models/teacher.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/no_plan\.calibration\.json|../models/no_plan.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/cv\.calibration\.json|../models/cv.calibration.json|" \
    -e "s|^  predictor: student |  predictor: teacher |" \
    -e "s|\.\./models/|$models/|g" -e "s|\.\./sumo_scenarios/merge|$merge_scenarios|g" \
    "$root/configs/merge.yaml" | awk '/^  (student|finetune):/ {skip=1; next} skip && /^    / {next} {skip=0; print}' \
    > cfg/merge_closed_loop.yaml
  sed -e "s|\.\./models/|$models/|g" -e "s|\.\./sumo_scenarios/merge|$merge_scenarios|g" "$root/configs/merge.yaml" \
    > cfg/merge_abs.yaml
  { cat cfg/teacher_training.yaml; lever_keys init_decoder; } > cfg/merge_init_decoder.yaml
fi
mhigh="$merge_scenarios/merge_high.sumocfg"
mlow="$merge_scenarios/merge_low.sumocfg"
generate merge_high_train cfg/merge_closed_loop.yaml "$mhigh" 13 160 --policy pipeline
generate merge_high_cal cfg/merge_closed_loop.yaml "$mhigh" 1313 60 --policy pipeline
generate merge_high_test cfg/merge_closed_loop.yaml "$mhigh" 4413 60 --policy pipeline
generate merge_low_train cfg/merge_closed_loop.yaml "$mlow" 14 80 --policy pipeline
generate merge_low_cal cfg/merge_closed_loop.yaml "$mlow" 1314 30 --policy pipeline
generate merge_low_test cfg/merge_closed_loop.yaml "$mlow" 4414 30 --policy pipeline
for s in train cal test; do dataset "avm_$s" "av_high_$s" "av_low_$s" "merge_high_$s" "merge_low_$s"; done
dataset merge_test merge_high_test merge_low_test
# Held-out merge scenes (the shipped merge config, seed 1, as docs/results.md) for the what-if scores.
counterfactual eval_merge100 cfg/merge_abs.yaml 1 100 --policy scripted --model teacher="$models/teacher.pt"
student_data=data/avm_train test_data=data/avm_test cf_eval=cf/eval_merge100
compare merge_base cfg/teacher_training.yaml student,hai,ctf,finetune
compare merge_init_decoder cfg/merge_init_decoder.yaml student --label student=student_init_decoder
# The merge's own counterfactual branches as training data (SUMO's responses to the plans the planner did not
# choose; seeds 23/24, apart from the scoring scenes of seed 1): the shipped merge student (models/student_merge.pt
# is seed 1) and its no-plan ablation (models/no_plan_merge.pt: the same data and recipe, plan input zeroed,
# distilled from the no-plan teacher).
if [ ! -f cfg/merge_closed_loop_low.yaml ]; then
  sed "s|merge/merge_high.sumocfg|merge/merge_low.sumocfg|" cfg/merge_closed_loop.yaml > cfg/merge_closed_loop_low.yaml
fi
counterfactual train_merge_high cfg/merge_closed_loop.yaml 23 600
counterfactual train_merge_low cfg/merge_closed_loop_low.yaml 24 300
if [ ! -f cfg/merge_decoder_branches.yaml ]; then
  { cat cfg/teacher_training.yaml; lever_keys init_decoder
    echo "  branch_data: [$out/cf/train_merge_high, $out/cf/train_merge_low]"; } > cfg/merge_decoder_branches.yaml
fi
compare merge_decoder_branches cfg/merge_decoder_branches.yaml student --label student=student_merge_branches
if [ ! -f cmp/no_plan_merge_branches.pt ]; then
  step "train the no-plan ablation on the same data"
  "$iaplan" train --stage student --no-plan-input --teacher "$models/no_plan.pt" \
    --data cmp/merge_decoder_branches/data/size_0.05 --config cfg/merge_decoder_branches.yaml --seed 1 --threads 1 \
    --epochs 15 --out cmp/no_plan_merge_branches.pt > cmp/no_plan_merge_branches.log 2>&1
fi
/usr/bin/python3 "$root/scripts/student_levers_table.py" "$out" merge_base merge_init_decoder merge_decoder_branches \
  > student_levers_merge.md
step "wrote $out/student_levers_merge.md"
