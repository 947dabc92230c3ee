#!/usr/bin/env bash
# Closed-loop calibration (issue 18, item 6), real SUMO headless on configs/merge.yaml:
# scripts/calibrate_closed_loop.sh with 8 encounters and one iteration must log every interactive HDV's
# prediction, fit each variant's predictor on its own logs (`iaplan calibrate --logs`), evaluate the fitted
# regions on held-out seeds and write the coverage table; `iaplan calibrate` must refuse runs without
# prediction logs and ambiguous input, naming what is wrong.
# Usage: test_closed_loop_calibration.sh IAPLAN_BINARY SOURCE_DIR SCRATCH_DIR
set -euo pipefail
iaplan="$1"
src="$2"
scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch"
fail() { echo "FAIL: $*" >&2; exit 1; }

bash "$src/scripts/calibrate_closed_loop.sh" --config "$src/configs/merge.yaml" --out "$scratch/ccl" --episodes 8 \
  --iterations 1 --jobs 1 --iaplan "$iaplan" --install "$scratch/installed" > "$scratch/ccl.out" 2> "$scratch/ccl.err" ||
  fail "calibrate_closed_loop.sh failed: $(tail -5 "$scratch/ccl.err")"
summary="$scratch/ccl/summary.md"
for v in with_uncertainty no_plan_input cv_predictor teacher; do
  grep -q "^| iteration 0 | $v | [1-9]" "$summary" || fail "$summary: no iteration-0 coverage of $v"
  grep -q "^| held-out (seed 202) | $v | [1-9]" "$summary" || fail "$summary: no held-out coverage of $v"
done
for e in student no_plan cv teacher; do
  cal="$scratch/installed/$e.calibration.json"
  [ -s "$cal" ] || fail "$cal was not installed"
  grep -q '"data_source": "closed-loop logs: ' "$cal" || fail "$cal does not name the closed-loop logs it was fitted on"
done
# The held-out run used the fitted calibrations, and logged more than the nearest HDV per planning cycle.
grep -q "calibration: $scratch/ccl/iter_0/student.calibration.json" "$scratch/ccl/heldout/config.yaml" ||
  fail "the held-out config does not use the fitted student calibration"
/usr/bin/python3 - "$scratch/ccl/iter_0/experiment/runs" <<'PY'
import collections, csv, glob, sys
per_cycle = collections.Counter()
for f in glob.glob(sys.argv[1] + "/*/with_uncertainty/predictions/*.csv"):
    for row in csv.DictReader(open(f)):
        if row["step"] == "1":
            per_cycle[(f, row["time_s"])] += 1
assert per_cycle, "no prediction logs"
assert max(per_cycle.values()) >= 2, "log_predictions: interactive logged one HDV per cycle at most"
PY
# Regions fitted on a run cover that run's errors: the split-conformal radius is the 95 % quantile on its odd
# episodes, so over all of them every step stays near 0.95 (here: at least 0.9; the merge plans with
# models/student_merge.pt). The shipped calibration,
# fitted on other data, is evaluated on the same logs for the contrast.
run="$scratch/ccl/iter_0/experiment/runs/high/with_uncertainty"
"$iaplan" calibrate --model "$src/models/student_merge.pt" --logs "$run" --out "$scratch/refit.json" 2> /dev/null
"$iaplan" coverage --model "$src/models/student_merge.pt" --calibration "$scratch/refit.json" --logs "$run" \
  --out "$scratch/refit_coverage.md" > /dev/null
/usr/bin/python3 - "$scratch/refit_coverage.md.json" <<'PY'
import json, sys
reports = json.load(open(sys.argv[1]))
assert list(reports) == ["transformer:student_merge.pt"], list(reports)
inside = reports["transformer:student_merge.pt"]["inside_fraction"]
# 4 episodes (2 in each half): the guarantee is on the quantile half; over the whole run the late steps of a
# fit episode can fall below it, so the whole run's coverage is checked loosely.
assert len(inside) == 25 and sum(inside) / 25 >= 0.85 and min(inside) >= 0.75, inside
PY

# Regions per speed class (a Mondrian calibration) on both scenarios' logs: a version-2 file with a class
# below and one above a 25 m/s speed limit, each fitted on the errors of its own road, each covering them
# (the 60 km/h road falls below the edge, the 110 km/h one above).
runs="$scratch/ccl/iter_0/experiment/runs"
"$iaplan" calibrate --model "$src/models/student_merge.pt" --logs "$runs/low/with_uncertainty" \
  --logs "$runs/high/with_uncertainty" --speed-limit-edges 25 --out "$scratch/mondrian.json" 2> "$scratch/mondrian.err" ||
  fail "calibrate --speed-limit-edges 25 failed: $(cat "$scratch/mondrian.err")"
grep -q "speed class \[25, inf) m/s" "$scratch/mondrian.err" || fail "no per-class counts in $(cat "$scratch/mondrian.err")"
for cls in low high; do
  "$iaplan" coverage --model "$src/models/student_merge.pt" --calibration "$scratch/mondrian.json" \
    --logs "$runs/$cls/with_uncertainty" --out "$scratch/mondrian_$cls.md" > /dev/null
done
/usr/bin/python3 - "$scratch/mondrian.json" "$scratch/mondrian_low.md.json" "$scratch/mondrian_high.md.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
assert c["version"] == 2 and c["speed_limit_edges_mps"] == [25.0], (c["version"], c.get("speed_limit_edges_mps"))
classes = c["speed_classes"]
assert len(classes) == 2 and classes[1]["max_speed_limit_mps"] is None, classes
assert all(k["samples_fit"] >= 20 and k["samples_quantile"] >= 20 for k in classes)
# the 110 km/h class has the larger longitudinal regions at 5 s
assert classes[1]["steps"][24]["covariance_m2"][0] > classes[0]["steps"][24]["covariance_m2"][0], classes
for f in sys.argv[2:]:  # two episodes per road: the mean over the steps, not each step, is near 0.95
    inside = json.load(open(f))["transformer:student_merge.pt"]["inside_fraction"]
    assert sum(inside) / len(inside) >= 0.85 and min(inside) >= 0.75, (f, inside)
PY
# The predictor reports its class's regions in the closed loop: a run with the Mondrian file logs two sets.
derived="$scratch/mondrian_merge.yaml"
sed -e "s|: \.\./|: $src/configs/../|g" \
  -e "s|^\(    calibration:\) .*closed_loop/merge/student.calibration.json.*|\1 $scratch/mondrian.json|" \
  "$src/configs/merge.yaml" > "$derived"
"$iaplan" experiment --config "$derived" --episodes 2 --variants with_uncertainty --jobs 1 --quiet \
  --out "$scratch/mondrian_run" > /dev/null 2>&1 || fail "experiment with the Mondrian calibration failed"
/usr/bin/python3 - "$scratch/mondrian_run/runs" "$scratch/mondrian.json" <<'PY'
import csv, glob, json, sys
c = json.load(open(sys.argv[2]))
radius = {round(k["steps"][0]["radius"], 4): i for i, k in enumerate(c["speed_classes"])}
seen = set()
for f in glob.glob(sys.argv[1] + "/*/with_uncertainty/predictions/*.csv"):
    for row in csv.DictReader(open(f)):
        if row["step"] == "1" and row["radius"] and row["predictor"] == "transformer:student_merge.pt":
            seen.add(radius.get(round(float(row["radius"]), 4), "pooled"))
assert seen == {0, 1}, seen
PY
set +e
msg="$("$iaplan" calibrate --model cv --logs "$runs/low/cv_predictor" --speed-limit-edges 25,10 --out "$scratch/z.json" 2>&1)"
code=$?
msg2="$("$iaplan" calibrate --model cv --logs "$runs/low/cv_predictor" --speed-limit-edges 25 --out "$scratch/z.json" 2>&1)"
code2=$?
set -e
[ "$code" -eq 2 ] && echo "$msg" | grep -q -- "--speed-limit-edges: speed edge 2 (10 m/s)" ||
  fail "descending --speed-limit-edges: exit $code, $msg"
[ "$code2" -eq 2 ] && echo "$msg2" | grep -q "speed class \[25, inf) m/s has 0 fit" ||
  fail "an empty speed class: exit $code2, $msg2"
[ ! -e "$scratch/z.json" ] || fail "a refused calibration left $scratch/z.json"

# The variants come from the bracketed list (configs/default.yaml's comment names others) or from --variants.
# --pool 2: the second refit is fitted on the logs of both iterations.
bash "$src/scripts/calibrate_closed_loop.sh" --config "$src/configs/default.yaml" --out "$scratch/ccl_default" \
  --episodes 4 --iterations 2 --pool 2 --jobs 1 --iaplan "$iaplan" --variants cv_predictor > /dev/null \
  2> "$scratch/ccl_default.err" ||
  fail "calibrate_closed_loop.sh --variants cv_predictor failed: $(tail -5 "$scratch/ccl_default.err")"
grep -q "iter_0/experiment/runs/.*iter_1/experiment/runs/" "$scratch/ccl_default/iter_1/cv.calibrate.log" ||
  fail "--pool 2: the second refit did not use both iterations' logs: $(cat "$scratch/ccl_default/iter_1/cv.calibrate.log")"
# One pooled row per run and one per scenario (the default config has a low and a high one).
rows="$(grep -c '^| \(iteration [0-9]*\|held-out (seed [0-9]*)\) |' "$scratch/ccl_default/summary.md")"
class_rows="$(grep -c '^| \(iteration [0-9]*\|held-out (seed [0-9]*)\), \(low\|high\) |' "$scratch/ccl_default/summary.md")"
[ "$rows" -eq 3 ] && [ "$class_rows" -eq 6 ] && [ "$(grep -c '| cv_predictor |' "$scratch/ccl_default/summary.md")" -eq 9 ] ||
  fail "--variants cv_predictor: expected only cv_predictor rows, pooled and per scenario, in $(cat "$scratch/ccl_default/summary.md")"
grep -q "^  variants: \[cv_predictor\]" "$scratch/ccl_default/iter_0/config.yaml" ||
  fail "the derived config does not run exactly --variants"

# Bad input: a run without prediction logs (the scripted AV), and --data together with --logs.
"$iaplan" generate --config "$src/configs/merge.yaml" --policy scripted --episodes 2 --out "$scratch/scripted" \
  --quiet --max-failed 2 2> /dev/null
set +e
msg="$("$iaplan" calibrate --model "$src/models/student.pt" --logs "$scratch/scripted" --out "$scratch/x.json" 2>&1)"
code=$?
set -e
[ "$code" -eq 2 ] || fail "calibrate --logs on a run without predictions exited $code, not 2"
echo "$msg" | grep -q "$scratch/scripted" || fail "the message does not name the run: $msg"
echo "$msg" | grep -q "transformer:student.pt" || fail "the message does not name the predictor: $msg"
[ ! -e "$scratch/x.json" ] || fail "a refused calibration left $scratch/x.json"
set +e
msg="$("$iaplan" calibrate --model cv --logs "$scratch/scripted" --data "$scratch/scripted" --out "$scratch/y.json" 2>&1)"
code=$?
set -e
[ "$code" -eq 2 ] || fail "calibrate with --data and --logs exited $code, not 2"
echo "$msg" | grep -q -- "--logs" || fail "unexpected message: $msg"
echo "closed-loop calibration: ok"
