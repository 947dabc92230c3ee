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

# A refused input: `refused STATUS PATTERN CMD...` runs CMD, which must exit with STATUS ("2", or "nonzero" for any
# failure) and print a message matching PATTERN (grep).
refused() {
  local expected=$1 pattern=$2
  shift 2
  local message status
  set +e
  message="$("$@" 2>&1)"
  status=$?
  set -e
  if [ "$expected" = nonzero ]; then
    [ "$status" -ne 0 ] || fail "$(basename "$2") accepted a bad input: $*"
  else
    [ "$status" -eq "$expected" ] || fail "$(basename "$2") exited with $status, expected $expected: $*"
  fi
  echo "$message" | grep -q -- "$pattern" || fail "unexpected message: $message"
}

"$iaplan" synthetic-dataset --out ds --episodes 20 --seed 3 >/dev/null
"$iaplan" calibrate --model cv --data ds --out cv.calibration.json >/dev/null

# interaction_probe.py on two data sets with ds's layout and known answers: the target's future deviation
# from constant velocity is a copy of the ego's (the plan explains everything the histories do not), or
# independent of it (the plan explains nothing).
"$python" - "$scratch" <<'PY'
import json, shutil, sys, numpy as np
from pathlib import Path
root = Path(sys.argv[1])
meta = json.loads((root / "ds/meta.json").read_text())
n, width = 4000, meta["record_floats"]
off = {f["name"]: f["offset"] for f in meta["fields"]}
rng = np.random.default_rng(1)
for name, coupled in (("probe_coupled", True), ("probe_independent", False)):
    rec = np.zeros((n, width), dtype="<f4")
    t = 0.2 * np.arange(1, 26)
    for i in range(n):
        v = 25.0 + rng.normal()
        hist = np.stack([v * (0.2 * np.arange(-15, 1)), np.full(16, 5.0), np.full(16, v), np.zeros(16)], 1)
        rec[i, off["ego_history"]:off["ego_history"] + 64] = hist.ravel()
        rec[i, off["target_history"]:off["target_history"] + 64] = (hist - [20.0, 0, 0, 0]).ravel()
        ego_dev = rng.normal() * t ** 2
        own_dev = rng.normal() * t ** 2
        ef = np.stack([v * t + ego_dev, np.full(25, 5.0)], 1)
        tf = np.stack([v * t - 20.0 + (ego_dev if coupled else own_dev), np.full(25, 5.0)], 1)
        rec[i, off["ego_future"]:off["ego_future"] + 50] = ef.ravel()
        rec[i, off["target_future"]:off["target_future"] + 50] = tf.ravel()
        rec[i, off["meta"]] = i // 40
    d = root / name
    d.mkdir()
    m = dict(meta, samples=n, episodes=[{"name": f"ep{e:06d}", "first_sample": 40 * e, "samples": 40,
                                         "kind": "hdv_hdv"} for e in range(n // 40)])
    (d / "meta.json").write_text(json.dumps(m))
    rec.tofile(d / "samples.f32")
PY
"$python" "$scripts/interaction_probe.py" probe_coupled --json coupled.json >/dev/null
"$python" "$scripts/interaction_probe.py" probe_independent --json independent.json >/dev/null
"$python" - <<'PY' || fail "interaction_probe.py: wrong answer on the known data sets"
import json
c = json.load(open("coupled.json"))["longitudinal"]
i = json.load(open("independent.json"))["longitudinal"]
print("probe coupled", c, "independent", i)
assert c["r2_added_by_plan"] > 0.95, c
assert abs(i["r2_added_by_plan"]) < 0.02 and abs(i["r2_with_ego_future"]) < 0.02, i
PY
if "$python" "$scripts/interaction_probe.py" ds_missing 2>probe_err.txt; then fail "probe accepted a missing data set"; fi
grep -q "ds_missing/meta.json" probe_err.txt || fail "probe error does not name the file: $(cat probe_err.txt)"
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
refused 2 "broken/metrics.csv: missing column(s) 'min_distance_m'" \
  "$python" "$scripts/plot_experiment.py" broken --out broken_figures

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

# sim_to_real_by_relation.py: every model of a compare table scored on the subsets of one run that
# `dataset --where` builds (here by encounter kind of a small SUMO run). The subsets partition the windows, so
# their sample counts add up and their sample-weighted FDE is the whole set's.
"$iaplan" generate --config "$source_dir/configs/hdv_dataset.yaml" --episodes 6 --out gen --quiet >/dev/null 2>&1
"$iaplan" dataset --logs gen --out gen_all >/dev/null 2>&1
"$iaplan" train --stage teacher --data gen_all --out m.pt --epochs 1 --seed 1 --threads 1 >/dev/null 2>&1
kinds=$("$python" -c 'import json,sys; print(" ".join(sorted({e["summary"]["kind"] for e in json.load(open(sys.argv[1]))["episodes"] if e["status"] == "ok"})))' gen/manifest.json)
[ "$(echo "$kinds" | wc -w)" -ge 2 ] || fail "the 6-episode run has fewer than two encounter kinds: $kinds"
rel_args=()
for k in $kinds; do
  "$iaplan" dataset --logs gen --out "gen_$k" --where "kind=$k" >/dev/null 2>&1 || fail "dataset --where kind=$k"
  rel_args+=(--data "$k=gen_$k")
done
mkdir -p table
cat >table/table.json <<JSON
{"test": {"samples": 0, "source": "gen_all"}, "models": [
 {"network": "hai", "label": "one", "seed": 1, "file": "$scratch/m.pt"},
 {"network": "cv", "label": "cv", "seed": 0, "file": ""}]}
JSON
"$python" "$scripts/sim_to_real_by_relation.py" --iaplan "$iaplan" --out byrel "${rel_args[@]}" table >/dev/null ||
  fail "sim_to_real_by_relation.py exited with $?"
"$iaplan" evaluate --model one=m.pt --data gen_all --json whole.json --threads 1 >/dev/null 2>&1
"$python" - byrel.json whole.json <<'PY' || fail "per-kind scores do not add up to the whole set's"
import json, sys
parts, whole = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))["models"]
n = sum(p["samples"] for p in parts.values())
assert n == whole["one"]["samples"], (n, whole["one"]["samples"])
for label, key in (("one", "one"), ("cv", "constant_velocity")):
    fde = sum(p["samples"] * p["models"][label]["fde_m"]["mean"] for p in parts.values()) / n
    assert abs(fde - whole[key]["fde_m"]) < 1e-6 * whole[key]["fde_m"], (label, fde, whole[key]["fde_m"])
PY
grep -q "^### " byrel.md || fail "byrel.md has no per-relation section"
refused nonzero "nowhere" \
  "$python" "$scripts/sim_to_real_by_relation.py" --iaplan "$iaplan" --out bad --data x=nowhere table

# scene_by_neighbours.py --split leader on gen_all's windows rewritten with known answers: the first third has the
# partner ahead in the target's lane, the second a neighbour ahead within half a lane (partner in another lane),
# the rest no leader (partner behind, a neighbour ahead but a lane over, one ahead beyond 60 m). The groups must
# have exactly those windows, and their scores must add up to the whole set's.
"$python" - gen_all leaders <<'PY'
import json, os, shutil, sys, numpy as np
src, dst = sys.argv[1], sys.argv[2]
meta = json.load(open(os.path.join(src, "meta.json")))
off = {f["name"]: f["offset"] for f in meta["fields"]}
rec = np.fromfile(os.path.join(src, "samples.f32"), dtype="<f4").reshape(-1, meta["record_floats"]).copy()
n = rec.shape[0]
third = n // 3
for i in range(n):
    t_now = rec[i, off["target_history"] + 60:off["target_history"] + 64]
    rec[i, off["neighbour_history"]:off["neighbour_valid"] + 128] = 0.0
    m = off["meta"]
    e_now = off["ego_history"] + 60
    if i < third:  # the partner leads in the target's lane
        rec[i, m + 3] = rec[i, m + 2]
        rec[i, e_now] = t_now[0] + 25.0
    else:  # the partner is in another lane, or behind
        rec[i, m + 3] = rec[i, m + 2] + 1
        rec[i, e_now] = t_now[0] + (25.0 if i < 2 * third else -25.0)
    slots = [(30.0, 0.8)] if third <= i < 2 * third else [(20.0, 3.5), (75.0, 0.0)]
    for k, (ds, dd) in enumerate(slots):
        h = off["neighbour_history"] + k * 64 + 60
        rec[i, h:h + 4] = [t_now[0] + ds, t_now[1] + dd, t_now[2], t_now[3]]
        rec[i, off["neighbour_valid"] + k * 16 + 15] = 1.0
os.makedirs(dst, exist_ok=True)
rec.tofile(os.path.join(dst, "samples.f32"))
shutil.copy(os.path.join(src, "meta.json"), os.path.join(dst, "meta.json"))
json.dump({"leader": 2 * third, "no leader": n - 2 * third}, open("leaders_expected.json", "w"))
PY
"$python" "$scripts/scene_by_neighbours.py" --iaplan "$iaplan" --data leaders --out by_leader --split leader \
  --model one=m.pt >/dev/null || fail "scene_by_neighbours.py --split leader exited with $?"
check_png by_leader/by_leader.png
"$iaplan" evaluate --model one=m.pt --data leaders --json leaders_whole.json --threads 1 >/dev/null 2>&1
"$python" - by_leader/by_leader.json leaders_expected.json leaders_whole.json <<'PY' || fail "scene_by_neighbours.py --split leader: wrong groups"
import json, sys
got, expected, whole = (json.load(open(p)) for p in sys.argv[1:4])
assert sorted(got) == sorted(expected), (sorted(got), sorted(expected))
for g, n in expected.items():
    assert got[g]["one"]["samples"] == n, (g, got[g]["one"]["samples"], n)
fde = sum(got[g]["one"]["fde_m"] * got[g]["one"]["samples"] for g in got) / sum(expected.values())
assert abs(fde - whole["models"]["one"]["fde_m"]) < 1e-3 * max(1.0, fde), (fde, whole["models"]["one"]["fde_m"])
PY
refused nonzero "lane-width-m" \
  "$python" "$scripts/scene_by_neighbours.py" --iaplan "$iaplan" --data leaders --out bad_leader --split leader \
  --lane-width-m 0 --model one=m.pt

# plot_branch_responses.py: a known answer (per scene the largest true difference of its scored branches, each
# branch counted once whatever the number of models), a real counterfactual run, and a broken table.
mkdir -p known_cf
cat >known_cf/branches.csv <<'EOF'
scene,plan,model,status,true_difference_to_driven_m
0,0,cv,ok,0.0
0,1,cv,ok,0.5
0,2,cv,ok,2.0
0,3,cv,failed,
0,0,m,ok,0.0
0,1,m,ok,0.5
0,2,m,ok,2.0
1,0,cv,ok,0.0
1,1,cv,ok,0.2
1,0,m,ok,0.0
1,1,m,ok,0.2
EOF
table="$("$python" "$scripts/plot_branch_responses.py" known_cf --labels known --out known_cf.png)" ||
  fail "plot_branch_responses.py exited with $?"
check_png known_cf.png
[ -s known_cf.txt ] || fail "caption known_cf.txt missing"
echo "$table" | grep -q "^| known | 2 | 5 | 1.10 | 50% |$" || fail "plot_branch_responses.py: wrong table: $table"
"$iaplan" counterfactual --config "$source_dir/configs/default.yaml" --scenes 2 --jobs 1 --quiet --out cf2 >/dev/null 2>&1 ||
  fail "counterfactual for plot_branch_responses.py"
"$python" "$scripts/plot_branch_responses.py" cf2 --out cf2.png >/dev/null || fail "plot_branch_responses.py on a real run"
check_png cf2.png
mkdir -p broken_cf
sed '1s/true_difference_to_driven_m/true_diff/' known_cf/branches.csv >broken_cf/branches.csv
refused 2 "broken_cf/branches.csv: missing column(s) 'true_difference_to_driven_m'" \
  "$python" "$scripts/plot_branch_responses.py" broken_cf --out broken_cf.png

# plan_effect_bound.py: a known answer (two runs of one scene, weights 1:2; D = (1, 3, 2) and (1, 1, 0) over
# the candidate pairs, plan 4 completed in one run only and left out: E = (1, 5/3, 2/3), mean 10/9, r² = 0.226
# by hand), a real run against
# itself (no hidden draw: r 1), and refused inputs.
"$python" - "$scratch" <<'PY'
import json, sys, numpy as np
from pathlib import Path
root = Path(sys.argv[1])
width, off = 1072, 210
for name, s_by_plan, failed in (("bound_a", {0: 0, 1: 0, 2: 1, 3: 3, 4: 9}, []), ("bound_b", {0: 0, 1: 0, 2: 1, 3: 1}, [4])):
    d = root / name
    (d / "branches").mkdir(parents=True, exist_ok=True)
    recs = np.zeros((len(s_by_plan), width), dtype=np.float32)
    for k, p in enumerate(sorted(s_by_plan)):
        recs[k, off:off + 50].reshape(25, 2)[:, 0] = s_by_plan[p]
    recs.tofile(d / "branches/samples.f32")
    meta = {"samples": len(recs), "record_floats": width,
            "fields": [{"name": "target_future", "offset": off, "shape": [25, 2]}]}
    (d / "branches/meta.json").write_text(json.dumps(meta))
    rows = ["scene,plan,model,status"] + [f"0,{p},{m},ok" for m in ("cv", "x") for p in sorted(s_by_plan)]
    rows += [f"0,{p},cv,failed" for p in failed]
    (d / "branches.csv").write_text("\n".join(rows) + "\n")
PY
out="$("$python" "$scripts/plan_effect_bound.py" bound_a=1 bound_b=2)" || fail "plan_effect_bound.py exited with $?"
echo "$out" | grep -q "^pairs completed in every run: 3 in 1 scenes$" || fail "plan_effect_bound.py: wrong pairs: $out"
echo "$out" | grep -q "bound_a: weight 0.333, mean true difference 2.000 m" || fail "plan_effect_bound.py: run a: $out"
echo "$out" | grep -q "r 0.475, slope 0.226 (predicted on true), mean true difference 1.111 m" ||
  fail "plan_effect_bound.py: wrong bound: $out"
# one draw per scene: the single scene is run a's (r 0.655 by hand) or run b's (0.756, probability 2/3)
echo "$out" | grep -q "one draw per scene: its r 0.655-0.756 (5-95 % of 2000 draws)" ||
  fail "plan_effect_bound.py: wrong range over draws: $out"
self="$("$python" "$scripts/plan_effect_bound.py" cf2=0.3 cf2=0.7)" || fail "plan_effect_bound.py on a real run"
echo "$self" | grep -q "r 1.000, slope 1.000" || fail "plan_effect_bound.py: a real run against itself must give r 1: $self"
refused 2 "bound_missing: missing bound_missing/branches/meta.json" \
  "$python" "$scripts/plan_effect_bound.py" bound_a=1 bound_missing=1
refused 2 "'bound_a=x': weight 'x' is not a number" "$python" "$scripts/plan_effect_bound.py" bound_a=x

# headline.py: the README's figures are docs/headline.json's; a changed figure is caught, then rewritten.
mkdir -p headline/docs
cp "$source_dir/README.md" headline/
cp "$source_dir/docs/headline.json" headline/docs/
"$python" "$scripts/headline.py" check >/dev/null || fail "README.md's headline block differs from docs/headline.json"
IAPLAN_ROOT="$scratch/headline" "$python" "$scripts/headline.py" check >/dev/null || fail "headline copy differs"
"$python" - headline/docs/headline.json <<'PY'
import json, sys
h = json.load(open(sys.argv[1]))
h["default"]["variants"]["with_uncertainty"]["crash"] = 0.123
json.dump(h, open(sys.argv[1], "w"))
PY
if IAPLAN_ROOT="$scratch/headline" "$python" "$scripts/headline.py" check 2>/dev/null; then
  fail "headline.py check accepted a README whose figures differ from docs/headline.json"
fi
IAPLAN_ROOT="$scratch/headline" "$python" "$scripts/headline.py" readme >/dev/null
grep -q "12.3" headline/README.md || fail "headline.py readme did not write the changed figure"
IAPLAN_ROOT="$scratch/headline" "$python" "$scripts/headline.py" check >/dev/null || fail "rewritten README still differs"

echo "figure scripts: ok"
