#!/usr/bin/env bash
# The AV mapped across a junction shorter than a metre (real SUMO, the shipped default config and student;
# docs/results.md, "Held-out roads"). Held-out road h04 has a node every 250 m turning the road by 1 degree, where
# netconvert builds a 0.1 m junction. In episode 1133 of the default encounter on the held-out set, without the
# uncertainty constraint, the AV's front bumper lands inside the first one at t = 6.6 s. SUMO 1.15 maps no lane
# there ("SUMO placed the AV on no lane at t=6.7 s although it is on the road"), and a step later it can abort.
# SumoWorld::push_av pushes such a front bumper to just past the junction.
# `--shard 1134/2500` of a 2 500-encounter experiment runs episode 1133 alone.
# Usage: test_junction_mapping.sh IAPLAN_BINARY SOURCE_DIR SCRATCH_DIR
set -euo pipefail
iaplan="$1"
src="$(cd "$2" && pwd)"
scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch"
"$iaplan" experiment --config "$src/configs/default.yaml" --roads "$src/sumo_scenarios/roads/heldout.json" \
  --episodes 2500 --shard 1134/2500 --variants without_uncertainty --out "$scratch/run" --quiet \
  > "$scratch/run.log" 2>&1 || true
/usr/bin/python3 - "$scratch/run/runs/h04/without_uncertainty/manifest.json" <<'PY'
import json, sys
episodes = json.load(open(sys.argv[1]))["episodes"]
e = [e for e in episodes if e["index"] == 1133]
if len(e) != 1:
    sys.exit(f"FAIL: {sys.argv[1]}: no episode 1133")
e = e[0]
if e["status"] != "ok":
    sys.exit(f"FAIL: h04 episode 1133: {e['status']}: {e.get('reason')}")
error = e["summary"]["max_av_pose_error_m"]
if not 0.0 < error <= 1.1:
    sys.exit(f"FAIL: h04 episode 1133: SUMO's AV {error} m from the plant's (expected the push past the junction, "
             "0 < error <= 1.1 m: if 0, the episode no longer crosses a short junction; pick another)")
print(f"junction_mapping: h04 episode 1133 ok, SUMO's AV at most {error} m ahead of the plant for a step")
PY
