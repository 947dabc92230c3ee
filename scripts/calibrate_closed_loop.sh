#!/usr/bin/env bash
# Issue 18, item 6: calibrate the predictors' 95 % error regions on the closed loop they protect. The planner's
# behaviour shapes the data its calibration is fitted on (an endogenous shift), so the calibration is iterated
# with the runs: run the experiment with the current calibrations (every interactive HDV's prediction logged,
# pipeline.log_predictions: interactive), refit each predictor's split-conformal regions on its own variant's
# logs (`iaplan calibrate --logs`), and repeat. Each iteration reports the coverage of the calibration it ran
# with on the logs it produced; a last run on held-out seeds measures the final calibrations' coverage.
#
#   bash scripts/calibrate_closed_loop.sh [--config FILE] [--out DIR] [--episodes N] [--iterations K]
#        [--seed S] [--heldout-seed S] [--jobs J] [--iaplan BIN] [--install DIR] [--variants A,B,...]
#        [--pool K] [--speed-limit-edges E1,E2,...]
#
# Variants and the predictors they calibrate: with_uncertainty -> the config's pipeline.predictor,
# no_plan_input -> no_plan, cv_predictor -> cv, teacher -> teacher, finetune -> finetune, scene -> scene (those of the config's
# experiment.variants, or of --variants).
# OUT/iter_K/ holds each iteration's config, experiment and calibrations, OUT/heldout/ the held-out run,
# OUT/summary.md the coverage table. --install DIR copies the final calibrations to DIR/<entry>.calibration.json.
# --pool K (default 1): each refit uses the logs of the last K iterations together, a damped iteration for a
# planner whose coverage oscillates between runs (smaller regions, bolder runs, larger errors, larger regions).
# --speed-limit-edges LIST: each refit is a Mondrian calibration with regions per class of the HDV's speed (iaplan
# calibrate --speed-limit-edges), so that the coverage holds per class and not only on the mix. The summary gives
# each scenario's coverage beside the pooled one.
# Every step is skipped when its output exists, so a rerun after an interruption continues.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
config="$root/configs/merge.yaml"
out=""
episodes=200
iterations=3
seed=101
heldout_seed=202
jobs="$(nproc)"
iaplan="$root/build/src/app/iaplan"
install=""
variants_arg=""
pool=1
speed_limit_edges=""
while [ $# -gt 0 ]; do
  case "$1" in
    --config) config=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --iterations) iterations=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --heldout-seed) heldout_seed=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --iaplan) iaplan=$2; shift 2 ;;
    --install) install=$2; shift 2 ;;
    --variants) variants_arg=$2; shift 2 ;;
    --pool) pool=$2; shift 2 ;;
    --speed-limit-edges) speed_limit_edges=$2; shift 2 ;;
    -h | --help) sed -n '2,23p' "$0"; exit 0 ;;
    *) echo "calibrate_closed_loop.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -f "$config" ] || { echo "calibrate_closed_loop.sh: --config '$config' is not a file" >&2; exit 2; }
[ -x "$iaplan" ] || { echo "calibrate_closed_loop.sh: --iaplan '$iaplan' is not an executable" >&2; exit 2; }
[ "$pool" -ge 1 ] 2>/dev/null || { echo "calibrate_closed_loop.sh: --pool '$pool' is not a count >= 1" >&2; exit 2; }
for n in "$episodes" "$iterations" "$seed" "$heldout_seed" "$jobs" "$pool"; do
  [[ "$n" =~ ^[0-9]+$ ]] || { echo "calibrate_closed_loop.sh: '$n' is not a non-negative integer" >&2; exit 2; }
done
[ "$episodes" -ge 4 ] || { echo "calibrate_closed_loop.sh: --episodes $episodes: at least 4" >&2; exit 2; }
[ "$iterations" -ge 1 ] || { echo "calibrate_closed_loop.sh: --iterations $iterations: at least 1" >&2; exit 2; }
config="$(cd "$(dirname "$config")" && pwd)/$(basename "$config")"
config_dir="$(dirname "$config")"
[ -n "$out" ] || out="$root/runs/calibrate_closed_loop/$(basename "$config" .yaml)"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
step() { printf '[%s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

# The variants this script knows, those of --variants or of the config's experiment.variants (the list in
# brackets, not its comment), and their predictors: entries.
variants_line="$variants_arg"
if [ -z "$variants_line" ]; then
  variants_line="$(grep -E '^  variants:' "$config" | head -1 | sed -e 's/#.*//' -e 's/^[^[]*\[//' -e 's/\].*//')"
fi
variants_line=",$(echo "$variants_line" | tr -d ' '),"
interactive_entry="$(awk '/^pipeline:/ {p=1; next} p && /^[^ #]/ {p=0} p && /^  predictor:/ {print $2; exit}' "$config")"
declare -A entry_of=([with_uncertainty]="$interactive_entry" [no_plan_input]=no_plan [cv_predictor]=cv [teacher]=teacher
  [finetune]=finetune [scene]=scene)
variants=()
for v in with_uncertainty no_plan_input cv_predictor teacher finetune scene; do
  if [[ "$variants_line" == *",$v,"* ]]; then variants+=("$v"); fi
done
[ "${#variants[@]}" -gt 0 ] || {
  echo "calibrate_closed_loop.sh: $config: experiment.variants has none of with_uncertainty, no_plan_input, cv_predictor, teacher, finetune, scene" >&2
  exit 2
}

# A copy of the config with absolute paths, every interactive prediction logged, these variants, and the
# calibration of each entry replaced where OUT/iter_K/<entry>.calibration.json is given (arguments ENTRY=FILE).
derive() {  # DEST [ENTRY=FILE ...]
  local dest=$1; shift
  local subst=""
  for kv in "$@"; do subst+="${kv%%=*}=${kv#*=};"; done
  sed -e "s|: \.\./|: $config_dir/../|g" -e "s|^\(  log_predictions:\) *[a-z]*|\1 interactive  |" \
    -e "s|^  variants: \[[^]]*\]|  variants: [$(IFS=,; echo "${variants[*]}" | sed 's/,/, /g')]|" "$config" |
    awk -v subst="$subst" '
      BEGIN { n = split(subst, kv, ";"); for (i = 1; i <= n; i++) if (kv[i] != "") { split(kv[i], p, "="); file[p[1]] = p[2] } }
      /^predictors:/ { inside = 1; print; next }
      inside && /^[^ #]/ { inside = 0 }
      inside && /^  [a-z_]+:/ { entry = $1; sub(":", "", entry) }
      inside && /^    calibration:/ && (entry in file) { print "    calibration: " file[entry] "  # [path] closed-loop iterate"; next }
      { print }' > "$dest.tmp"
  mv "$dest.tmp" "$dest"
}

# The coverage of each variant's logged predictions (its predictor, every interactive HDV) in one experiment:
# the per-step inside fractions, the scenarios pooled (or only CLASS), as "variant min max mean" lines.
coverage_of() {  # EXPERIMENT_DIR [CLASS]
  local dir=$1 only=${2:-*}
  for v in "${variants[@]}"; do
    local reports=()
    for cls in "$dir"/runs/$only/; do
      [ -d "$cls/$v" ] || continue
      local md="$cls/$v/coverage.md"
      [ -f "$md.json" ] || "$iaplan" coverage --logs "$cls/$v" --out "$md" > /dev/null
      reports+=("$md.json")
    done
    /usr/bin/python3 - "$v" "${reports[@]}" <<'PY'
import json, sys
variant, files = sys.argv[1], sys.argv[2:]
inside, samples = None, 0
for f in files:
    for name, r in json.load(open(f)).items():
        if name == "constant_velocity" and variant != "cv_predictor":
            continue  # the fallback beyond the interaction range is not this variant's predictor
        n = r["samples"]
        frac = r["inside_fraction"]
        inside = [x * n for x in frac] if inside is None else [a + x * n for a, x in zip(inside, frac)]
        samples += n
per_step = [x / samples for x in inside] if samples else []
print(variant, samples, f"{min(per_step):.4f}" if per_step else "nan", f"{max(per_step):.4f}" if per_step else "nan",
      f"{sum(per_step) / len(per_step):.4f}" if per_step else "nan")
PY
  done
}

# The summary table's rows of one run: "| LABEL | variant | predictions | min | max | mean |".
summary_rows() {  # LABEL EXPERIMENT_DIR
  coverage_of "$2" | while read -r v n lo hi mean; do
    echo "| $1 | $v | $n | $lo | $hi | $mean |" >> "$summary.tmp"
  done
  local classes=("$2"/runs/*/)
  [ "${#classes[@]}" -gt 1 ] || return 0
  for cls in "${classes[@]}"; do
    local name; name="$(basename "$cls")"
    coverage_of "$2" "$name" | while read -r v n lo hi mean; do
      echo "| $1, $name | $v | $n | $lo | $hi | $mean |" >> "$summary.tmp"
    done
  done
}

run_experiment() {  # CONFIG DIR SEED
  local cfg=$1 dir=$2 s=$3
  [ -f "$dir/metrics.csv" ] && return
  step "experiment $dir ($episodes encounters, seed $s)"
  "$iaplan" experiment --config "$cfg" --episodes "$episodes" --seed "$s" --jobs "$jobs" --max-failed "$episodes" \
    --quiet --out "$dir" $([ -d "$dir" ] && echo --resume) > /dev/null
}

summary="$out/summary.md"
{
  echo "# Closed-loop calibration of $(basename "$config")"
  echo
  echo "Per-step coverage of the 95 % regions of every interactive HDV's prediction (for the chosen plan), on the"
  echo "run made with them; target 0.93–0.97 at every step. Iteration 0 runs the config's own calibrations."
  echo "Command: \`bash scripts/calibrate_closed_loop.sh --config $(basename "$config") --episodes $episodes --iterations $iterations --seed $seed --heldout-seed $heldout_seed$([ -n "$variants_arg" ] && echo " --variants $variants_arg")$([ "$pool" != 1 ] && echo " --pool $pool")$([ -n "$speed_limit_edges" ] && echo " --speed-limit-edges $speed_limit_edges")\`."
  echo
  echo "| run | variant | predictions | min step | max step | mean |"
  echo "|---|---|---:|---:|---:|---:|"
} > "$summary.tmp"

current=()  # ENTRY=FILE of the calibrations the next run uses (none: the config's own)
for ((k = 0; k < iterations; k++)); do
  dir="$out/iter_$k"
  mkdir -p "$dir"
  derive "$dir/config.yaml" "${current[@]}"
  run_experiment "$dir/config.yaml" "$dir/experiment" "$seed"
  summary_rows "iteration $k" "$dir/experiment"
  next=()
  for v in "${variants[@]}"; do
    e="${entry_of[$v]}"
    cal="$dir/$e.calibration.json"
    if [ ! -f "$cal" ]; then
      model="$(awk -v e="$e" '/^predictors:/ {p=1; next} p && /^[^ #]/ {p=0} p && $1 == e":" {q=1; next}
                              p && /^  [a-z_]+:/ {q=0} q && $1 == "model:" {print $2; exit}' "$dir/config.yaml")"
      [ -n "$model" ] || model=cv
      logs=()
      for ((j = k - pool + 1; j <= k; j++)); do
        [ "$j" -ge 0 ] || continue
        for cls in "$out/iter_$j"/experiment/runs/*/; do [ -d "$cls/$v" ] && logs+=(--logs "$cls/$v"); done
      done
      "$iaplan" calibrate --model "$model" "${logs[@]}" $([ -n "$speed_limit_edges" ] && echo --speed-limit-edges "$speed_limit_edges") \
        --out "$cal" 2> "$dir/$e.calibrate.log" ||
        { cat "$dir/$e.calibrate.log" >&2; exit 1; }
    fi
    next+=("$e=$cal")
  done
  current=("${next[@]}")
done

dir="$out/heldout"
mkdir -p "$dir"
derive "$dir/config.yaml" "${current[@]}"
run_experiment "$dir/config.yaml" "$dir/experiment" "$heldout_seed"
summary_rows "held-out (seed $heldout_seed)" "$dir/experiment"
mv "$summary.tmp" "$summary"
if [ -n "$install" ]; then
  mkdir -p "$install"
  for kv in "${current[@]}"; do
    cp "${kv#*=}" "$install/${kv%%=*}.calibration.json.tmp"
    mv "$install/${kv%%=*}.calibration.json.tmp" "$install/${kv%%=*}.calibration.json"
  done
  step "installed the calibrations of iteration $((iterations - 1)) in $install"
fi
cat "$summary"
