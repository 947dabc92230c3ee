#!/usr/bin/env bash
# scripts/reproduce.sh --quick end to end (real SUMO, real training on tiny data): every step runs, the report
# has its sections in the paper's order with every embedded figure present and a PNG, summary.json has its
# stable keys with numbers in them, and a second run skips every step. Bad options exit 2.
# Usage: test_reproduce.sh BUILD_DIR SOURCE_DIR SCRATCH_DIR
set -euo pipefail
build="$1"
source_dir="$2"
scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch"
fail() { echo "FAIL: $*" >&2; exit 1; }

set +e
bash "$source_dir/scripts/reproduce.sh" --quick --jobs 0 --out "$scratch/x" --build "$build" 2> "$scratch/bad.log"
[ $? -eq 2 ] || fail "--jobs 0 did not exit 2"
set -e
grep -q -- "--jobs '0'" "$scratch/bad.log" || fail "--jobs 0: message does not name the value: $(cat "$scratch/bad.log")"

out="$scratch/run"
bash "$source_dir/scripts/reproduce.sh" --quick --jobs 2 --out "$out" --build "$build" 2> "$scratch/first.log" ||
  { tail -n 40 "$scratch/first.log" >&2; fail "reproduce.sh --quick failed"; }

report="$out/report.md"
[ -s "$report" ] || fail "no report.md"
prev=0
for heading in "## 1. Predictors" "## 2. Counterfactual" "## 3. Coverage" "## 4. Paired closed-loop experiment" \
  "## 5. Forced merge"; do
  line=$(grep -n -F "$heading" "$report" | head -n 1 | cut -d: -f1)
  [ -n "$line" ] || fail "report.md has no section '$heading'"
  [ "$line" -gt "$prev" ] || fail "report.md: section '$heading' out of order"
  prev=$line
done
grep -q "| student |" "$report" || fail "report.md: no student row in the predictor table"
grep -q "### The plan input" "$report" || fail "report.md: no plan-input section"
grep -q "with_uncertainty" "$report" || fail "report.md: no experiment variant"
# Every embedded figure exists and is a PNG.
n=0
while IFS= read -r png; do
  f="$out/$png"
  [ -s "$f" ] || fail "report.md embeds $png, which is missing"
  [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || fail "$png is not a PNG"
  n=$((n + 1))
done < <(grep -o '](\([^)]*\.png\))' "$report" | sed 's/^](\(.*\))$/\1/')
[ "$n" -ge 6 ] || fail "report.md embeds only $n figures"

/usr/bin/python3 - "$out/summary.json" <<'PY' || fail "summary.json lacks its keys"
import json, math, sys
s = json.load(open(sys.argv[1]))
for key in ("scale", "wall_s", "git_revision", "plan_input", "predictors", "reductions", "coverage", "experiment",
            "counterfactual"):
    assert key in s, key
p = s["plan_input"]
assert p["seeds"] == ["1"], p
assert p["teacher"]["fde_m"] > 0 and p["no_plan"]["fde_m"] > 0, p
assert abs(p["fde_ratio_teacher_to_no_plan"]["mean"] - p["teacher"]["fde_m"] / p["no_plan"]["fde_m"]) < 1e-9, p
assert s["scale"] == "quick"
for net in ("teacher", "student", "hai", "cv"):
    for size, v in s["predictors"][net].items():
        assert math.isfinite(v["ade_m"]) and v["ade_m"] > 0, (net, v)
for name in ("teacher_hdv_test", "teacher_av_test", "student_av_test"):
    for pred, c in s["coverage"][name].items():
        assert 0.0 <= c["per_step_min"] <= c["per_step_max"] <= 1.0, (name, c)
for variant in ("with_uncertainty", "without_uncertainty", "teacher", "cv_predictor", "sumo_driver"):
    e = s["experiment"]["all"][variant]
    assert e["runs"] == 4 and 0.0 <= e["collision_rate"] <= 1.0, (variant, e)
PY

# The report's figures are the outputs' own, recomputed independently: constant velocity's ADE on the AV–HDV
# test split (iaplan evaluate), the experiment's rates from its metrics.csv, the student's coverage from its
# coverage report.
"$build/src/app/iaplan" evaluate --data "$out/data/av_test" --json "$scratch/eval_cv.json" > /dev/null
/usr/bin/python3 - "$out" "$scratch/eval_cv.json" <<'PY' || fail "summary.json disagrees with the outputs it summarises"
import csv, json, sys
out, ev = sys.argv[1], json.load(open(sys.argv[2]))["models"]["constant_velocity"]
s = json.load(open(out + "/summary.json"))
for size, v in s["predictors"]["cv"].items():
    assert abs(v["ade_m"] - ev["ade_m"]) <= 1e-6 * ev["ade_m"], (size, v["ade_m"], ev["ade_m"])
rows = list(csv.DictReader(open(out + "/experiment/metrics.csv")))
for variant, e in s["experiment"]["all"].items():
    mine = [r for r in rows if r["variant"] == variant]
    ok = [r for r in mine if r["status"] == "ok"]
    assert e["runs"] == len(mine), (variant, e["runs"], len(mine))
    rate = sum(float(r["collision"]) > 0.5 for r in ok) / max(len(ok), 1)
    assert abs(e["collision_rate"] - rate) < 1e-9, (variant, e["collision_rate"], rate)
merge_rows = list(csv.DictReader(open(out + "/merge/metrics.csv")))
for variant in ("with_uncertainty", "no_plan_input", "cv_predictor", "teacher", "sumo_driver"):
    e = s["merge"]["all"][variant]
    mine = [r for r in merge_rows if r["variant"] == variant and r["status"] == "ok"]
    assert e["runs"] == 4 and e["ok"] == len(mine), (variant, e)
    rate = sum(float(r["merge_success"]) > 0.5 for r in mine) / max(len(mine), 1)
    assert abs(e["merge_success_rate"] - rate) < 1e-9, (variant, e, rate)
cov = json.load(open(out + "/coverage/student_av_test.md.json"))
for pred, c in s["coverage"]["student_av_test"].items():
    inside = cov[pred]["inside_fraction"]
    assert abs(c["per_step_min"] - min(inside)) < 1e-9 and abs(c["per_step_max"] - max(inside)) < 1e-9, (pred, c)
PY

# A second run finds every step complete.
bash "$source_dir/scripts/reproduce.sh" --quick --jobs 2 --out "$out" --build "$build" 2> "$scratch/second.log" ||
  fail "the second run failed"
if grep -q "^== .*generate \|^== .*dataset " "$scratch/second.log"; then
  fail "the second run redid work: $(grep '^== ' "$scratch/second.log")"
fi
grep -q "done already" "$scratch/second.log" || fail "the second run did not report skipped steps"
echo "reproduce.sh --quick: report with $n figures, summary.json complete, rerun skipped every step"
