#!/usr/bin/env bash
# The whole method in one run, from an empty folder to DIR/report.md (issue 10):
#   1. HDV–HDV encounters on both speed classes (configs/hdv_dataset.yaml) -> train / calibration / test sets;
#   2. the interaction-aware teacher and the no-plan ablation (configs/teacher_training.yaml), over 3 training
#      seeds (seed 1 is the run's model), both scored on the held-out HDV–HDV test split;
#   3. calibration of their per-step 95 % regions and of constant velocity;
#   4. AV–HDV data from the closed loop: the pipeline with that teacher drives the AV (and, for comparison,
#      the scripted policy), HDVs apply the response profile;
#   5. the student (hint + bounded distillation) and the HAI / CTF / fine-tune baselines over seeds and
#      student-data sizes (iaplan compare-predictors), the student's calibration on closed-loop data;
#   6. the counterfactual (what-if) evaluation against SUMO re-simulation, when the binary has it, and the
#      models of step 5 scored on its branches (compare-predictors --counterfactual);
#   7. the paired experiment: with / without uncertainty (the student plans, as in configs/default.yaml), the
#      teacher, constant velocity and SUMO's own driver on the same encounters; then the forced merge of
#      configs/merge.yaml with this run's models (the planners that can and cannot read the HDVs' response);
#   8. the report: DIR/report.md (tables and figures in the paper's order) and DIR/summary.json.
# Every step prints what it does and skips work whose output is complete; interrupted steps continue
# (generate/experiment/train/compare-predictors --resume), so rerunning after Ctrl-C loses nothing.
#
# Usage: scripts/reproduce.sh --out DIR [--quick] [--jobs J] [--build DIR] [--until STEP] [--plan]
#   --quick     a few episodes and epochs: the chain end to end in about 1.5 minutes (tests/app/test_reproduce.sh)
#   --jobs J    worker processes (default: the number of cores); one torch thread each
#   --until N   stop after step N (scripts/slurm_reproduce.sh runs the chain in parts)
#   --plan      print the generation runs and the experiment of this scale, one per line, and exit:
#               "generate NAME CONFIG SCENARIO SEED EPISODES [EXTRA...]" and "experiment EPISODES VARIANTS"
# The default scale is timed in docs/results.md ("End-to-end reproduction").
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${IAPLAN_BUILD_DIR:-$root/build}"
out=""
quick=0
until=8
plan=0
jobs="$(nproc)"
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=${2:?--out needs a directory}; shift 2 ;;
    --quick) quick=1; shift ;;
    --jobs) jobs=${2:?--jobs needs a number}; shift 2 ;;
    --build) build=${2:?--build needs a directory}; shift 2 ;;
    --until) until=${2:?--until needs a step number}; shift 2 ;;
    --plan) plan=1; shift ;;
    -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
    *) echo "reproduce.sh: unknown option '$1' (usage: scripts/reproduce.sh --out DIR [--quick] [--jobs J] [--build DIR])" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "reproduce.sh: --out DIR is required" >&2; exit 2; }
case "$jobs" in ''|*[!0-9]*|0) echo "reproduce.sh: --jobs '$jobs': expected a positive integer" >&2; exit 2 ;; esac
case "$until" in [1-8]) ;; *) echo "reproduce.sh: --until '$until': expected a step number 1..8" >&2; exit 2 ;; esac
iaplan="$build/src/app/iaplan"
[ -x "$iaplan" ] || { echo "reproduce.sh: no iaplan binary at $iaplan (run scripts/build.sh, or pass --build DIR)" >&2; exit 2; }
py=/usr/bin/python3
mkdir -p "$out"
out="$(cd "$out" && pwd)"
case "$out$root" in *[[:space:]]*) echo "reproduce.sh: paths with spaces are not supported ('$out')" >&2; exit 2 ;; esac
started=$(date +%s)

# ---- scale -----------------------------------------------------------------------------------------------
if [ "$quick" = 1 ]; then
  scale=quick
  hdv_high=(48 12 12); hdv_low=(24 8 8)    # train / calibration / test episodes per speed class
  av_high=(16 8 8); av_low=(8 4 4)
  teacher_epochs=3; student_epochs=2; seeds=1; sizes="0.2"; networks="student,hai"; plan_seeds=1
  cf_scenes=2; exp_episodes=4; merge_episodes=4
else
  scale=default
  # The shipped models' recipe (models/README.md): the same seeds, episodes and training config.
  hdv_high=(700 150 150); hdv_low=(350 75 75)
  av_high=(160 60 60); av_low=(80 30 30)
  teacher_epochs=30; student_epochs=15; seeds=3; sizes="0.01,0.05"; networks="student,hai,ctf,finetune"
  plan_seeds=3
  cf_scenes=30; exp_episodes=60; merge_episodes=100
fi
largest_size="${sizes##*,}"

step() { printf '\n== [%s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }
skip() { printf '   (done already: %s)\n' "$*" >&2; }

# A run directory of `generate`: skipped when finished, continued when interrupted. Insertion failures of
# SUMO at the sampled start positions are expected (a few per hundred) and allowed.
generate() {  # NAME CONFIG SCENARIO SEED EPISODES [extra...]
  local name=$1 config=$2 scenario=$3 seed=$4 episodes=$5; shift 5
  local dir="$out/logs/$name"
  if [ -f "$dir/manifest.json" ]; then skip "$dir"; return; fi
  step "generate $name: $episodes episodes, seed $seed, $(basename "$scenario") $*"
  "$iaplan" generate --config "$config" --scenario "$scenario" --seed "$seed" --episodes "$episodes" \
    --jobs "$jobs" --out "$dir" --resume --max-failed "$episodes" --quiet "$@"
}

dataset() {  # NAME RUN...
  local name=$1; shift
  local dir="$out/data/$name"
  if [ -f "$dir/meta.json" ]; then skip "$dir"; return; fi
  local args=()
  for r in "$@"; do args+=(--logs "$out/logs/$r"); done
  step "dataset $name from $*"
  "$iaplan" dataset "${args[@]}" --out "$dir"
}

train() {  # OUT_FILE LOG [train args...]
  local file=$1 log=$2; shift 2
  if [ -f "$file" ]; then skip "$file"; return; fi
  "$iaplan" train "$@" --out "$file" --threads 1 --resume > "$log" 2>&1 || { tail -n 20 "$log" >&2; return 1; }
  tail -n 1 "$log" >&2
}

calibrate() {  # MODEL DATA OUT
  if [ -f "$3" ]; then skip "$3"; return; fi
  "$iaplan" calibrate --model "$1" --data "$2" --out "$3"
}

coverage() {  # OUT MODEL CALIBRATION DATA
  if [ -f "$1.json" ]; then skip "$1"; return; fi
  "$iaplan" coverage --model "$2" --calibration "$3" --data "$4" --out "$1" > /dev/null
}

low="$root/sumo_scenarios/highway3/highway_low.sumocfg"
high="$root/sumo_scenarios/highway3/highway_high.sumocfg"
hdv="$root/configs/hdv_dataset.yaml"
models="$out/models"
mkdir -p "$out/logs" "$out/data" "$models" "$out/coverage"

# The generation runs of steps 1 and 4: NAME CONFIG SCENARIO SEED EPISODES [EXTRA...].
config="$out/config.yaml"  # written in step 3: configs/default.yaml with this run's models
hdv_runs=(
  "hdv_high_train $hdv $high 1 ${hdv_high[0]}" "hdv_high_cal $hdv $high 1234 ${hdv_high[1]}"
  "hdv_high_test $hdv $high 4321 ${hdv_high[2]}" "hdv_low_train $hdv $low 2 ${hdv_low[0]}"
  "hdv_low_cal $hdv $low 1235 ${hdv_low[1]}" "hdv_low_test $hdv $low 4322 ${hdv_low[2]}")
av_runs=(
  "av_high_train $config $high 11 ${av_high[0]} --policy pipeline"
  "av_high_cal $config $high 1311 ${av_high[1]} --policy pipeline"
  "av_high_test $config $high 4411 ${av_high[2]} --policy pipeline"
  "av_low_train $config $low 12 ${av_low[0]} --policy pipeline"
  "av_low_cal $config $low 1312 ${av_low[1]} --policy pipeline"
  "av_low_test $config $low 4412 ${av_low[2]} --policy pipeline"
  "scripted_high_train $config $high 11 ${av_high[0]} --policy scripted"
  "scripted_low_train $config $low 12 ${av_low[0]} --policy scripted")
variants="with_uncertainty,without_uncertainty,teacher,cv_predictor,sumo_driver"
if [ "$plan" = 1 ]; then
  for r in "${hdv_runs[@]}" "${av_runs[@]}"; do echo "generate $r"; done
  echo "experiment $exp_episodes $variants"
  exit 0
fi
stop_after() { if [ "$until" -le "$1" ]; then step "stopping after step $1 (--until $until)"; exit 0; fi; }

# ---- 1. HDV–HDV data ---------------------------------------------------------------------------------------
step "1. HDV-HDV encounters ($scale scale)"
for r in "${hdv_runs[@]}"; do generate $r; done
for s in train cal test; do dataset "hdv_$s" "hdv_high_$s" "hdv_low_$s"; done
stop_after 1

# ---- 2. teacher and no-plan ablation (in parallel when there are two cores) ----------------------------------
step "2. teacher and no-plan ablation (at most $teacher_epochs epochs, seed 1)"
# One teacher / no-plan pair of the recipe: TEACHER_OUT NO_PLAN_OUT SEED (side by side with two cores).
train_pair() {
  local args=(--stage teacher --data "$out/data/hdv_train" --config "$root/configs/teacher_training.yaml"
    --seed "$3" --epochs "$teacher_epochs")
  if [ "$jobs" -ge 2 ]; then
    train "$1" "${1%.pt}.log" "${args[@]}" &
    local t_pid=$!
    train "$2" "${2%.pt}.log" "${args[@]}" --no-plan-input
    wait "$t_pid"
  else
    train "$1" "${1%.pt}.log" "${args[@]}"
    train "$2" "${2%.pt}.log" "${args[@]}" --no-plan-input
  fi
}
train_pair "$models/teacher.pt" "$models/no_plan.pt" 1
# The question of issue 8 (does the plan input help?) over training seeds: more teacher / ablation pairs of
# the same recipe, and every pair scored on the held-out HDV–HDV test split.
mkdir -p "$models/seeds" "$out/plan_input"
for ((s = 2; s <= plan_seeds; s++)); do
  train_pair "$models/seeds/teacher_seed$s.pt" "$models/seeds/no_plan_seed$s.pt" "$s"
done
for ((s = 1; s <= plan_seeds; s++)); do
  result="$out/plan_input/seed$s.json"
  if [ -f "$result" ]; then skip "$result"; continue; fi
  if [ "$s" = 1 ]; then t="$models/teacher.pt" n="$models/no_plan.pt"
  else t="$models/seeds/teacher_seed$s.pt" n="$models/seeds/no_plan_seed$s.pt"; fi
  "$iaplan" evaluate --model teacher="$t" --model no_plan="$n" --data "$out/data/hdv_test" --json "$result" > /dev/null
done
stop_after 2

# ---- 3. calibration ----------------------------------------------------------------------------------------
step "3. calibration of the 95 % regions on the held-out calibration split"
calibrate "$models/teacher.pt" "$out/data/hdv_cal" "$models/teacher.calibration.json"
calibrate "$models/no_plan.pt" "$out/data/hdv_cal" "$models/no_plan.calibration.json"
calibrate cv "$out/data/hdv_cal" "$models/cv.calibration.json"
coverage "$out/coverage/teacher_hdv_test.md" "$models/teacher.pt" "$models/teacher.calibration.json" "$out/data/hdv_test"
coverage "$out/coverage/cv_hdv_test.md" cv "$models/cv.calibration.json" "$out/data/hdv_test"

# The config of the closed-loop data (step 4): configs/default.yaml with this run's teacher as the planner's
# predictor and its HDV–HDV calibration (the closed-loop one is fitted on that data), without the student
# (trained in step 5 on that data; configs/default.yaml plans with it).
if [ ! -f "$config" ]; then
  sed -e "s|\.\./models/teacher_closed_loop\.calibration\.json|../models/teacher.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/teacher\.calibration\.json|../models/teacher.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/no_plan\.calibration\.json|../models/no_plan.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/cv\.calibration\.json|../models/cv.calibration.json|" \
    -e "s|^  predictor: student |  predictor: teacher |" \
    -e "s|\.\./models/|$models/|g" -e "s|\.\./sumo_scenarios/|$root/sumo_scenarios/|g" \
    "$root/configs/default.yaml" | awk '/^  (student|finetune):/ {skip=1; next} skip && /^    / {next} {skip=0; print}' \
    > "$config.tmp"
  mv "$config.tmp" "$config"
fi
stop_after 3

# ---- 4. AV–HDV data from the closed loop ---------------------------------------------------------------------
step "4. AV-HDV encounters in the closed loop (pipeline with the teacher; scripted policy for comparison)"
for r in "${av_runs[@]}"; do generate $r; done
for s in train cal test; do dataset "av_$s" "av_high_$s" "av_low_$s"; done
dataset scripted_train scripted_high_train scripted_low_train
# How the teacher's HDV–HDV regions hold on closed-loop data, and the same after recalibrating on it.
calibrate "$models/teacher.pt" "$out/data/av_cal" "$models/teacher_closed_loop.calibration.json"
coverage "$out/coverage/teacher_av_test.md" "$models/teacher.pt" "$models/teacher.calibration.json" "$out/data/av_test"
coverage "$out/coverage/teacher_recalibrated_av_test.md" "$models/teacher.pt" \
  "$models/teacher_closed_loop.calibration.json" "$out/data/av_test"
stop_after 4

# ---- 5. transfer: student and baselines over seeds -----------------------------------------------------------
step "5. student (hint + distillation), HAI, CTF, fine-tuning: $seeds seed(s), sizes $sizes of the teacher set"
compare_args=(--teacher "$models/teacher.pt" --teacher-data "$out/data/hdv_train"
  --student-data "$out/data/av_train" --test "$out/data/av_test" --seeds "$seeds" --student-sizes "$sizes"
  --networks "$networks" --epochs "$student_epochs" --config "$root/configs/teacher_training.yaml"
  --jobs "$jobs" --out "$out/compare")
if [ -f "$out/compare/table.json" ]; then
  skip "$out/compare"
else
  resume=()
  [ -f "$out/compare/manifest.json" ] && resume=(--resume)
  "$iaplan" compare-predictors "${compare_args[@]}" "${resume[@]}"
fi
student="$out/compare/models/student_size${largest_size}_seed1.pt"
if [ ! -f "$models/student.pt" ]; then cp "$student" "$models/student.pt.tmp" && mv "$models/student.pt.tmp" "$models/student.pt"; fi
calibrate "$models/student.pt" "$out/data/av_cal" "$models/student.calibration.json"
coverage "$out/coverage/student_av_test.md" "$models/student.pt" "$models/student.calibration.json" "$out/data/av_test"
# A shipped config with every model of this run: the student and the teacher with the closed-loop
# calibrations of steps 3 and 5, the no-plan ablation and constant velocity with theirs, in place of the
# shipped models and of the regions fitted on the shipped configs' own closed loop (models/closed_loop/; this
# run does not iterate them: scripts/calibrate_closed_loop.sh). No fine-tuned teacher or scene student file (the
# scene chain is models/README.md's, not this script's): their entries and variants go. The
# merge's own student and ablation (models/student_merge.pt, no_plan_merge.pt: trained with the merge's
# counterfactual branches by scripts/student_levers.sh --merge) become this run's student and ablation.
run_config() {  # SHIPPED_CONFIG DEST
  [ -f "$2" ] && return
  sed -e "s|\.\./models/closed_loop/[a-z_]*/student\.calibration\.json|$models/student.calibration.json|" \
    -e "s|\.\./models/student_merge\.pt|$models/student.pt|" -e "s|\.\./models/no_plan_merge\.pt|$models/no_plan.pt|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/teacher\.calibration\.json|$models/teacher_closed_loop.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/no_plan\.calibration\.json|$models/no_plan.calibration.json|" \
    -e "s|\.\./models/closed_loop/[a-z_]*/cv\.calibration\.json|$models/cv.calibration.json|" \
    -e "s|\.\./models/|$models/|g" -e "s|\.\./sumo_scenarios/|$root/sumo_scenarios/|g" \
    -e "s|^\(  variants: \[.*\), finetune\(.*\]\)|\1\2|" -e "s|^\(  variants: \[.*\), scene\(.*\]\)|\1\2|" \
    "$1" | awk '/^  (finetune|scene):/ {skip=1; next} skip && /^    / {next} {skip=0; print}' > "$2.tmp"
  mv "$2.tmp" "$2"
}
# The config of steps 6 and 7.
experiment_config="$out/config_closed_loop.yaml"
run_config "$root/configs/default.yaml" "$experiment_config"
stop_after 5

# ---- 6. counterfactual evaluation ----------------------------------------------------------------------------
step "6. counterfactual (what-if) evaluation: $cf_scenes scenes"
if "$iaplan" --help | grep -q '^  counterfactual'; then
  if [ -f "$out/counterfactual/summary.json" ]; then
    skip "$out/counterfactual"
  else
    # The scripted AV drives up to the branching instant, so that the scenes do not depend on this run's models
    # (docs/experiments.md, "Which scenes to compare models on").
    "$iaplan" counterfactual --config "$experiment_config" --model teacher="$models/teacher.pt" \
      --model no_plan="$models/no_plan.pt" --model student="$models/student.pt" --scenes "$cf_scenes" \
      --policy scripted --jobs "$jobs" --out "$out/counterfactual" --resume --quiet > /dev/null
  fi
  # Every network and seed of step 5 scored on the branches too (no retraining: the models are kept).
  if [ -f "$out/counterfactual/branches/meta.json" ] && ! grep -q '"cf_ade_m"' "$out/compare/table.json"; then
    step "6b. the compared predictors on the counterfactual branches"
    "$iaplan" compare-predictors "${compare_args[@]}" --resume --counterfactual "$out/counterfactual" > /dev/null
  fi
else
  echo "   this binary has no 'counterfactual' command: the report says so" >&2
fi

stop_after 6

# ---- 7. the paired experiment --------------------------------------------------------------------------------
step "7. paired experiment: $exp_episodes encounters x ($variants)"
if [ -f "$out/experiment/summary.md" ] && [ ! -f "$out/experiment/progress.json" ]; then
  skip "$out/experiment"
else
  "$iaplan" experiment --config "$experiment_config" --episodes "$exp_episodes" --variants "$variants" --jobs "$jobs" \
    --out "$out/experiment" --resume --max-failed "$exp_episodes" --quiet > /dev/null
fi

# The forced merge with this run's models (configs/merge.yaml; the student and the teacher with the closed-loop
# calibrations of step 5, the no-plan ablation and constant velocity with theirs; no fine-tuned teacher file).
merge_config="$out/config_merge.yaml"
run_config "$root/configs/merge.yaml" "$merge_config"
step "7b. forced merge: $merge_episodes encounters (configs/merge.yaml with this run's models)"
if [ -f "$out/merge/summary.md" ] && [ ! -f "$out/merge/progress.json" ]; then
  skip "$out/merge"
else
  "$iaplan" experiment --config "$merge_config" --episodes "$merge_episodes" --jobs "$jobs" --out "$out/merge" \
    --resume --max-failed "$merge_episodes" --quiet > /dev/null
fi

stop_after 7

# ---- 8. figures and the report -------------------------------------------------------------------------------
step "8. figures and report"
mkdir -p "$out/figures"
"$py" "$root/scripts/plot_compare_predictors.py" "$out/compare" > /dev/null
"$py" "$root/scripts/plot_coverage.py" "$out/coverage/teacher_hdv_test.md.json" "$out/coverage/cv_hdv_test.md.json" \
  --labels "teacher (HDV-HDV test),CV (HDV-HDV test)" --out "$out/figures/coverage_hdv_test.png"
"$py" "$root/scripts/plot_coverage.py" "$out/coverage/teacher_av_test.md.json" \
  "$out/coverage/teacher_recalibrated_av_test.md.json" "$out/coverage/student_av_test.md.json" \
  --labels "teacher / HDV-HDV calibration,teacher / closed-loop calibration,student / closed-loop calibration" \
  --out "$out/figures/coverage_closed_loop.png"
"$py" "$root/scripts/plot_experiment.py" "$out/experiment" --variants with_uncertainty,without_uncertainty \
  --out "$out/figures/experiment" > /dev/null
"$py" "$root/scripts/plot_merge.py" "$out/merge" --out "$out/figures/merge" > /dev/null
elapsed=$(( $(date +%s) - started ))
"$py" "$root/scripts/make_report.py" "$out" --scale "$scale" --wall-s "$elapsed" \
  --command "scripts/reproduce.sh --out $out$([ "$quick" = 1 ] && echo ' --quick') --jobs $jobs"
step "done in $((elapsed / 60)) min $((elapsed % 60)) s"
echo "report:  $out/report.md" >&2
echo "summary: $out/summary.json" >&2
