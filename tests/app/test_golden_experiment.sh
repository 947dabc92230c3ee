#!/usr/bin/env bash
# Golden regression test of the shipped configuration: `iaplan experiment` on configs/default.yaml (the
# shipped student, its calibration, the YAML's planner and MPC) for a handful of encounters must reproduce
# tests/golden/default_experiment_metrics.csv: the same runs and statuses, every rate and count exactly, every
# other metric within 1e-4 relative (1e-6 absolute). The closed loop reads no clock, so this holds on any
# machine load. A deliberate change of behaviour re-records the file:
#   bash tests/app/test_golden_experiment.sh build/src/app/iaplan . /tmp/golden --record
# IAPLAN_GOLDEN_CONFIG=merge does the same for configs/merge.yaml (tests/golden/merge_experiment_metrics.csv,
# 4 encounters of its seven variants).
# Usage: test_golden_experiment.sh IAPLAN_BINARY SOURCE_DIR SCRATCH_DIR [--record]
set -euo pipefail
iaplan="$1"
src="$2"
scratch="$3"
record="${4:-}"
name="${IAPLAN_GOLDEN_CONFIG:-default}"
episodes=8
[ "$name" = default ] || episodes=4
golden="$src/tests/golden/${name}_experiment_metrics.csv"
rm -rf "$scratch"
mkdir -p "$scratch"
"$iaplan" experiment --config "$src/configs/$name.yaml" --episodes "$episodes" --jobs 2 --out "$scratch/experiment" \
  --quiet > "$scratch/experiment.log" 2>&1 || { cat "$scratch/experiment.log" >&2; exit 1; }
if [ "$record" = "--record" ]; then
  cp "$scratch/experiment/metrics.csv" "$golden"
  echo "recorded $golden"
  exit 0
fi
/usr/bin/python3 - "$scratch/experiment/metrics.csv" "$golden" <<'PY'
import csv, math, sys
got_path, want_path = sys.argv[1], sys.argv[2]
got = list(csv.DictReader(open(got_path)))
want = list(csv.DictReader(open(want_path)))
exact = {"episode", "variant", "speed_class", "status"}
rates_counts = {"crash", "collision", "at_fault_collision", "road_departure", "safety_violation",
                "lane_change_completed", "merge_success", "frozen", "aborted_manoeuvres", "mpc_fallbacks",
                "mpc_unchecked_constraints", "mpc_iterations", "planner_fallbacks", "prediction_fallbacks",
                "hdvs_beyond_perception"}
bad = []
if list(got[0].keys()) != list(want[0].keys()):
    sys.exit(f"FAIL: metrics.csv columns {list(got[0].keys())}, recorded {list(want[0].keys())}")
if len(got) != len(want):
    sys.exit(f"FAIL: {len(got)} rows, {len(want)} recorded")
for g, w in zip(got, want):
    row = f"episode {w['episode']} {w['variant']}"
    for key in w:
        a, b = g[key], w[key]
        if key in exact or key in rates_counts or a == "" or b == "":
            if a != b:
                bad.append(f"{row} {key}: {a!r}, recorded {b!r}")
        elif not math.isclose(float(a), float(b), rel_tol=1e-4, abs_tol=1e-6):
            bad.append(f"{row} {key}: {a}, recorded {b}")
if bad:
    sys.exit("FAIL: the shipped configuration's metrics moved (re-record deliberately with --record):\n  " +
             "\n  ".join(bad[:40]))
print(f"golden: {len(got)} runs reproduce {want_path}")
PY
