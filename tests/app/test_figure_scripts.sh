#!/usr/bin/env bash
# The figure and replay scripts on a tiny experiment made here (one encounter, both uncertainty variants,
# constant-velocity predictor calibrated on a small synthetic data set, real SUMO headless):
# plot_experiment.py must write every PNG with its caption and index.md, and name the column of a broken
# metrics.csv; plot_coverage.py must draw a closed-loop coverage report; replay_in_sumo.py --check must
# replay the episode in plain sumo with every pose matching the log.
# Usage: test_figure_scripts.sh IAPLAN_BINARY SOURCE_DIR SCRATCH_DIR
set -euo pipefail

iaplan="$1"
source_dir="$2"
scratch="$3"
python=/usr/bin/python3  # Debian's matplotlib, numpy, pandas and SUMO's traci live here
scripts="$source_dir/scripts"

rm -rf "$scratch"
mkdir -p "$scratch"
cd "$scratch"

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# A PNG: exists, non-empty, starts with the PNG signature.
check_png() {
  [ -s "$1" ] || fail "$1 missing or empty"
  [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || fail "$1 is not a PNG"
}

"$iaplan" synthetic-dataset --out ds --episodes 20 --seed 3 >/dev/null
"$iaplan" calibrate --model cv --data ds --out cv.calibration.json >/dev/null
cat >experiment.yaml <<EOF
seed: 5
scenario:
  sumocfg: $source_dir/sumo_scenarios/highway3/highway_low.sumocfg
  duration_s: 12.0
policy: pipeline
pipeline:
  predictor: cv
predictors:
  cv: {calibration: cv.calibration.json}
experiment:
  variants: [with_uncertainty, without_uncertainty]
  scenarios:
    low: $source_dir/sumo_scenarios/highway3/highway_low.sumocfg
EOF
"$iaplan" experiment --config experiment.yaml --episodes 1 --out ex --jobs 1 --quiet >/dev/null

# plot_experiment.py: the four panel sets of the automatically chosen episode and the distribution.
"$python" "$scripts/plot_experiment.py" ex --out figures || fail "plot_experiment.py exited with $?"
for stem in low_ep000000_speed low_ep000000_trajectories low_ep000000_heading_rate low_ep000000_phase_plane \
    min_distance; do
  check_png "figures/$stem.png"
  [ -s "figures/$stem.txt" ] || fail "caption figures/$stem.txt missing"
  grep -q "($stem.png)" figures/index.md || fail "figures/index.md does not list $stem.png"
done
grep -q "with_uncertainty" figures/low_ep000000_trajectories.txt || fail "trajectory caption names no variant"

# A broken input: the message names the file and the column, the exit status is 2.
mkdir -p broken
cp -r ex/manifest.json ex/runs broken/
sed '1s/min_distance_m/min_dist/' ex/metrics.csv >broken/metrics.csv
set +e
message="$("$python" "$scripts/plot_experiment.py" broken --out broken_figures 2>&1)"
status=$?
set -e
[ "$status" -eq 2 ] || fail "plot_experiment.py on a broken metrics.csv exited with $status, expected 2"
echo "$message" | grep -q "broken/metrics.csv: missing column(s) 'min_distance_m'" ||
  fail "unexpected message: $message"

# plot_coverage.py on the closed-loop coverage of the with_uncertainty run.
"$iaplan" coverage --logs ex/runs/low/with_uncertainty --out coverage.md >/dev/null
"$python" "$scripts/plot_coverage.py" coverage.md.json --labels "closed loop" --out coverage.png ||
  fail "plot_coverage.py exited with $?"
check_png coverage.png
[ -s coverage.txt ] || fail "caption coverage.txt missing"

# replay_in_sumo.py --check: plain sumo, every pose read back must match the log.
"$python" "$scripts/replay_in_sumo.py" ex/runs/low/with_uncertainty 0 --check 2>replay.log ||
  fail "replay_in_sumo.py --check exited with $?: $(cat replay.log)"
grep -q "check passed" replay.log || fail "replay_in_sumo.py reported no check: $(cat replay.log)"

echo "figure scripts: ok"
