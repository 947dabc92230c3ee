#!/usr/bin/env bash
# The shipped models of models/ (teacher, no-plan ablation, student, fine-tuned teacher, the merge's student and
# ablation, the scene teacher and the merge's scene student): each loads, matches its own calibration (and a swapped pair is refused
# naming both files), and gives the ADE/FDE recorded in models/recorded_ade.json on a small fixed test set
# made here (real SUMO, deterministic HDV–HDV encounters), within 1 %.
# Usage: test_shipped_models.sh IAPLAN_BINARY SOURCE_DIR SCRATCH_DIR [--record]
set -euo pipefail
iaplan="$1"
src="$2"
scratch="$3"
record="${4:-}"
rm -rf "$scratch"
mkdir -p "$scratch"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$iaplan" generate --config "$src/configs/hdv_dataset.yaml" --episodes 8 --seed 777 --out "$scratch/high" \
  --quiet --max-failed 8 2> /dev/null
"$iaplan" generate --config "$src/configs/hdv_dataset.yaml" --scenario "$src/sumo_scenarios/highway3/highway_low.sumocfg" \
  --episodes 8 --seed 778 --out "$scratch/low" --quiet --max-failed 8 2> /dev/null
"$iaplan" dataset --logs "$scratch/high" --logs "$scratch/low" --out "$scratch/data" 2> /dev/null
"$iaplan" evaluate --model teacher="$src/models/teacher.pt" --model no_plan="$src/models/no_plan.pt" \
  --model student="$src/models/student.pt" --model finetune="$src/models/finetune.pt" \
  --model student_merge="$src/models/student_merge.pt" --model no_plan_merge="$src/models/no_plan_merge.pt" \
  --model teacher_scene="$src/models/teacher_scene.pt" --model student_merge_scene="$src/models/student_merge_scene.pt" \
  --data "$scratch/data" --json "$scratch/eval.json" > /dev/null

for m in teacher no_plan student finetune student_merge no_plan_merge teacher_scene student_merge_scene; do
  "$iaplan" coverage --model "$src/models/$m.pt" --calibration "$src/models/$m.calibration.json" \
    --data "$scratch/data" --out "$scratch/$m.coverage.md" > /dev/null || fail "models/$m.pt and its calibration do not match"
done
set +e
"$iaplan" coverage --model "$src/models/teacher.pt" --calibration "$src/models/no_plan.calibration.json" \
  --data "$scratch/data" --out "$scratch/swapped.md" > "$scratch/swapped.log" 2>&1
code=$?
set -e
[ "$code" -eq 2 ] || fail "a swapped model/calibration pair exited $code, not 2"
grep -q "no_plan.calibration.json" "$scratch/swapped.log" && grep -q "teacher.pt" "$scratch/swapped.log" ||
  fail "the swapped pair's message does not name both files: $(cat "$scratch/swapped.log")"

/usr/bin/python3 - "$scratch/eval.json" "$src/models/recorded_ade.json" "$record" <<'PY'
import json, sys
evaluated = json.load(open(sys.argv[1]))["models"]
path, record = sys.argv[2], sys.argv[3] == "--record"
if record:
    r = json.load(open(path))
    r["samples"] = evaluated["teacher"]["samples"]
    r["models"] = {k: {"ade_m": evaluated[k]["ade_m"], "fde_m": evaluated[k]["fde_m"]}
                   for k in ("teacher", "no_plan", "student", "finetune", "student_merge", "no_plan_merge",
                              "teacher_scene", "student_merge_scene", "constant_velocity")}
    open(path, "w").write(json.dumps(r, indent=1) + "\n")
    print(f"recorded {path}")
    sys.exit(0)
recorded = json.load(open(path))
assert evaluated["teacher"]["samples"] == recorded["samples"], \
    f"the fixed test set has {evaluated['teacher']['samples']} samples, {recorded['samples']} recorded"
bad = []
for name, rec in recorded["models"].items():
    for key in ("ade_m", "fde_m"):
        got = evaluated[name][key]
        if abs(got - rec[key]) > 0.01 * rec[key]:
            bad.append(f"{name} {key}: {got:.4f} m, recorded {rec[key]:.4f} m")
if bad:
    sys.exit("FAIL: " + "; ".join(bad))
print("shipped models: " + ", ".join(f"{n} ADE {evaluated[n]['ade_m']:.3f} m" for n in recorded["models"]))
PY
