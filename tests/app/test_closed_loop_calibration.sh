#!/usr/bin/env bash
# Closed-loop calibration (issue 18, item 6), real SUMO headless on configs/merge.yaml:
# scripts/calibrate_closed_loop.sh with 4 encounters and one iteration must log every interactive HDV's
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

bash "$src/scripts/calibrate_closed_loop.sh" --config "$src/configs/merge.yaml" --out "$scratch/ccl" --episodes 4 \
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
assert len(inside) == 25 and min(inside) >= 0.9, inside
PY

# The variants come from the bracketed list (configs/default.yaml's comment names others) or from --variants.
# --pool 2: the second refit is fitted on the logs of both iterations.
bash "$src/scripts/calibrate_closed_loop.sh" --config "$src/configs/default.yaml" --out "$scratch/ccl_default" \
  --episodes 4 --iterations 2 --pool 2 --jobs 1 --iaplan "$iaplan" --variants cv_predictor > /dev/null \
  2> "$scratch/ccl_default.err" ||
  fail "calibrate_closed_loop.sh --variants cv_predictor failed: $(tail -5 "$scratch/ccl_default.err")"
grep -q "iter_0/experiment/runs/.*iter_1/experiment/runs/" "$scratch/ccl_default/iter_1/cv.calibrate.log" ||
  fail "--pool 2: the second refit did not use both iterations' logs: $(cat "$scratch/ccl_default/iter_1/cv.calibrate.log")"
rows="$(grep -c '^| \(iteration\|held-out\)' "$scratch/ccl_default/summary.md")"
[ "$rows" -eq 3 ] && [ "$(grep -c '| cv_predictor |' "$scratch/ccl_default/summary.md")" -eq 3 ] ||
  fail "--variants cv_predictor: expected only cv_predictor rows in $(cat "$scratch/ccl_default/summary.md")"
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
