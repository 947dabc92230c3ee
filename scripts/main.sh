#!/usr/bin/env bash
# The main job on the shipped default: install packages, build, then run the default experiment of
# configs/default.yaml (20 paired encounters, alternating between the two speed classes, under
# with_uncertainty and without_uncertainty, the shipped student and calibrations of models/) and print its
# summary table. Extra arguments go to 'iaplan experiment' (e.g. --episodes 100, --jobs 4, --variants
# with_uncertainty,cv_predictor).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh" iaplan  # only what the main job runs (scripts/test.sh builds the rest)
out="${IAPLAN_OUT:-$root/out/default}"
jobs="${IAPLAN_JOBS:-$(nproc)}"
"${IAPLAN_BUILD_DIR:-$root/build}/src/app/iaplan" experiment --config "$root/configs/default.yaml" \
  --episodes 20 --jobs "$jobs" --out "$out" --overwrite "$@"
/usr/bin/python3 "$root/scripts/plot_experiment.py" "$out" --out "$out/figures" > /dev/null
/usr/bin/python3 "$root/scripts/make_report.py" "$out" --command "scripts/main.sh $*" > /dev/null
cat "$out/summary.md"
echo
echo "summary:  $out/summary.md"
echo "report:   $out/report.md (the summary with the figures of $out/figures; docs/figures.md)"
echo "metrics:  $out/metrics.csv (one row per episode and variant)"
echo "logs:     $out/runs/<speed class>/<variant>/episodes/"
