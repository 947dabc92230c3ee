#!/usr/bin/env bash
# Sim-to-real on NGSIM US-101: the whole chain from the shared data file.
#
#   1. gunzip the NGSIM subset into WORK (never into the repository);
#   2. import-ngsim --mode all and --mode lane-change, split by vehicle (--split, --split-seed), and the
#      predictor datasets of every part (train windows every --train-stride s; validation and test every 0.2 s;
#      the validation part is kept for calibration and is not used here);
#   3. the SUMO teacher: --teacher FILE, or generated (configs/hdv_dataset.yaml, --episodes) and trained
#      (configs/teacher_training.yaml, as the shipped teacher);
#   4. compare-predictors on the real split with that teacher: sumo_zero_shot (the teacher as is), real_scratch
#      (HAI: the real train part only), real_finetune, real_student (hint + bounded distillation), real_ctf;
#   5. the same transfer from a teacher trained on SUMO encounters that imitate the data's speeds, gaps and
#      lane widths (configs/ngsim_like_hdv.yaml; --like-teacher FILE, or generated and trained; --no-like skips);
#   6. the merged table (WORK/sim_to_real.md, .json), its figure, the domain-gap and road-check figures, and
#      every model per partner relation of the test windows (WORK/by_relation.md: leader, target lane, ...);
#   7. the 95 % regions calibrated on the real validation vehicles, per-step coverage on the real test vehicles,
#      and the SUMO-calibrated regions of the teacher on the same vehicles (WORK/calibration, coverage_real.png).
# Every step whose output exists is skipped (compare-predictors resumes), so an interrupted run continues.
#
# Usage: scripts/sim_to_real.sh --work DIR [--build DIR] [--ngsim FILE.csv.gz] [--teacher FILE]
#          [--like-teacher FILE | --no-like] [--seeds N] [--jobs J] [--split 0.7,0.1,0.2] [--split-seed S]
#          [--train-stride S] [--config FILE] [--episodes N]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build"
work=""
ngsim="$root/data/ngsim-us101-subset/us101_subset.csv.gz"  # shipped (data/ngsim-us101-subset/README.md)
teacher=""
like_teacher=""
like=1
seeds=3
jobs=1
split="0.7,0.1,0.2"
split_seed=1
train_stride=0.6
config="$root/configs/sim_to_real.yaml"
episodes=900
while [ $# -gt 0 ]; do
  case "$1" in
    --work) work=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --ngsim) ngsim=$2; shift 2 ;;
    --teacher) teacher=$2; shift 2 ;;
    --like-teacher) like_teacher=$2; shift 2 ;;
    --no-like) like=0; shift ;;
    --seeds) seeds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --split) split=$2; shift 2 ;;
    --split-seed) split_seed=$2; shift 2 ;;
    --train-stride) train_stride=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    *) echo "sim_to_real.sh: unknown option '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
[ -n "$work" ] || { echo "sim_to_real.sh: --work DIR is required" >&2; exit 2; }
iaplan="$build/src/app/iaplan"
[ -x "$iaplan" ] || { echo "sim_to_real.sh: no iaplan binary at $iaplan (build first, or --build DIR)" >&2; exit 2; }
[ -f "$ngsim" ] || { echo "sim_to_real.sh: NGSIM file '$ngsim' not found" >&2; exit 2; }
py=/usr/bin/python3
mkdir -p "$work"
step() { echo "== $*" >&2; }

# 1-2. Real data, split by vehicle.
csv="$work/ngsim/us101.csv"
if [ ! -f "$csv" ]; then
  step "unpacking $ngsim"
  mkdir -p "$work/ngsim"
  gunzip -c "$ngsim" > "$csv.part" && mv "$csv.part" "$csv"
fi
for mode in all lane-change; do
  runs="$work/ngsim/$mode"
  if [ ! -f "$runs/split.json" ]; then
    step "import-ngsim --mode $mode --split $split --split-seed $split_seed"
    "$iaplan" import-ngsim --in "$csv" --out "$runs" --mode "$mode" --split "$split" --split-seed "$split_seed"
  fi
  for part in train validation test; do
    stride=0.2
    [ "$part" = train ] && stride=$train_stride
    if [ ! -f "$work/ngsim/ds_${mode}_$part/meta.json" ]; then
      "$iaplan" dataset --logs "$runs/$part" --out "$work/ngsim/ds_${mode}_$part" --stride-s "$stride"
    fi
  done
done
real_train="$work/ngsim/ds_all_train"
real_test="$work/ngsim/ds_all_test"

# 3 and 5. A teacher from SUMO HDV–HDV encounters of a config (generated and trained unless given).
train_teacher() {  # NAME CONFIG → prints the model path
  local name=$1 cfg=$2 dir="$work/$1"
  if [ ! -f "$dir/teacher.pt" ]; then
    [ -f "$dir/runs/manifest.json" ] || { step "generate $name ($cfg, $episodes episodes)";
      "$iaplan" generate --config "$cfg" --episodes "$episodes" --jobs "$jobs" --out "$dir/runs" --resume --max-failed "$episodes" --quiet >&2; }
    [ -f "$dir/ds/meta.json" ] || "$iaplan" dataset --logs "$dir/runs" --out "$dir/ds" >&2
    step "train the $name teacher"
    "$iaplan" train --stage teacher --data "$dir/ds" --out "$dir/teacher.pt" --seed 1 --threads 1 --resume \
      --config "$root/configs/teacher_training.yaml" \
      2> "$dir/teacher.log" || { tail -n 5 "$dir/teacher.log" >&2; exit 1; }
    tail -n 1 "$dir/teacher.log" >&2
  fi
  echo "$dir/teacher.pt"
}
[ -n "$teacher" ] || teacher=$(train_teacher sumo_teacher "$root/configs/hdv_dataset.yaml")

# 4. Transfer from the SUMO teacher to the real train part; every model scored on the real test vehicles.
compare() {  # OUT TEACHER NETWORKS LABELS...
  local out=$1 t=$2 networks=$3
  shift 3
  local labels=()
  for l in "$@"; do labels+=(--label "$l"); done
  local resume=()
  [ -f "$out/manifest.json" ] && resume=(--resume)
  step "compare-predictors -> $out"
  "$iaplan" compare-predictors --teacher "$t" --student-data "$real_train" --test "$real_test" --student-sizes all \
    --seeds "$seeds" --networks "$networks" --config "$config" --jobs "$jobs" --out "$out" "${labels[@]}" \
    "${resume[@]}" > /dev/null
  "$py" "$root/scripts/plot_compare_predictors.py" "$out" --title "NGSIM US-101 test vehicles" >&2
}
compare "$work/compare_sumo" "$teacher" student,hai,ctf,finetune teacher=sumo_zero_shot hai=real_scratch \
  finetune=real_finetune student=real_student ctf=real_ctf
tables=("$work/compare_sumo")
if [ "$like" = 1 ]; then
  [ -n "$like_teacher" ] || like_teacher=$(train_teacher like_teacher "$root/configs/ngsim_like_hdv.yaml")
  compare "$work/compare_like" "$like_teacher" student,finetune teacher=like_zero_shot student=real_student_like \
    finetune=real_finetune_like
  tables+=("$work/compare_like")
fi

# 6. The merged table and the figures; the same models per partner relation of the test windows.
"$py" "$root/scripts/sim_to_real_table.py" "$work/sim_to_real" "${tables[@]}"
rel_data=()
for rel in leader target_lane adjacent follower; do
  ds="$work/ngsim/ds_all_test_$rel"
  [ -f "$ds/meta.json" ] || "$iaplan" dataset --logs "$work/ngsim/all/test" --out "$ds" --stride-s 0.2 \
    --where "relation=$rel" >&2
  rel_data+=(--data "$rel=$ds")
done
"$py" "$root/scripts/sim_to_real_by_relation.py" --iaplan "$iaplan" --out "$work/by_relation" "${rel_data[@]}" \
  "${tables[@]}" > /dev/null
gap_runs=()
[ -d "$work/sumo_teacher/runs" ] && gap_runs+=("SUMO highway (hdv_dataset.yaml)=$work/sumo_teacher/runs")
[ -d "$work/like_teacher/runs" ] && gap_runs+=("SUMO NGSIM-like (ngsim_like_hdv.yaml)=$work/like_teacher/runs")
if [ ${#gap_runs[@]} -gt 0 ]; then
  "$py" "$root/scripts/domain_gap.py" "$work/domain_gap.png" "$csv" "${gap_runs[@]}" > "$work/domain_gap.md"
fi
"$py" "$root/scripts/ngsim_road_check.py" "$csv" "$work/ngsim_road_check.png" > "$work/ngsim_road_check.txt"

# 7. Calibration on real data: the 95 % regions fitted on the real validation vehicles, per-step coverage on
#    the real test vehicles; and the SUMO-fitted regions of the teacher applied to the real test vehicles.
real_validation="$work/ngsim/ds_all_validation"
cal="$work/calibration"
mkdir -p "$cal"
calibrate_real() {  # NAME MODEL
  [ -f "$cal/$1.calibration.json" ] || "$iaplan" calibrate --model "$2" --data "$real_validation" \
    --out "$cal/$1.calibration.json" > /dev/null
  [ -f "$cal/$1_real_test.md.json" ] || "$iaplan" coverage --model "$2" --calibration "$cal/$1.calibration.json" \
    --data "$real_test" --out "$cal/$1_real_test.md" > /dev/null
}
step "calibration on the real validation vehicles, coverage on the real test vehicles"
calibrate_real sumo_zero_shot "$teacher"
calibrate_real real_student "$work/compare_sumo/models/student_sizeall_seed1.pt"
calibrate_real real_finetune "$work/compare_sumo/models/finetune_sizeall_seed1.pt"
calibrate_real cv cv
sumo_cal="${teacher%.pt}.calibration.json"
if [ -f "$sumo_cal" ] && [ ! -f "$cal/sumo_calibrated_real_test.md.json" ]; then
  "$iaplan" coverage --model "$teacher" --calibration "$sumo_cal" --data "$real_test" \
    --out "$cal/sumo_calibrated_real_test.md" > /dev/null
fi
reports=("$cal"/*_real_test.md.json)
"$py" "$root/scripts/plot_coverage.py" "${reports[@]}" --out "$work/coverage_real.png" >&2
step "done: $work/sim_to_real.md"
