#!/usr/bin/env bash
# The braking fallback's quick return in the shipped forced merge (real SUMO, the shipped scene student and
# its regions; docs/results.md, "The scene student's last violation"). Episode 733 at 110 km/h: the AV aborts
# its merge with the target closing in from behind in the other lane at 30 m/s, and brakes. With the quick
# return (configs/merge.yaml, planner.braking_quick_lateral_share: 0.5) it keeps its 1 m clearance; with the
# paper's single braking per lane (0) the target passes it 0.82 m away. Episode 717 is the case that sets the
# quick return's floor (braking_quick_min_lateral_s: 1.5; with 1 s it violates). `--shard N/1000` of a
# 1 000-encounter experiment runs episode N-1 alone.
# Usage: test_merge_abort_return.sh IAPLAN_BINARY SOURCE_DIR SCRATCH_DIR
set -euo pipefail
iaplan="$1"
src="$(cd "$2" && pwd)"
scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch"

# A copy of the shipped merge config whose relative paths point into the source tree, with one planner key
# changed ($2 = key, $3 = value).
variant_config() {
  sed -e "s#\.\./#$src/#g" -e "s#^\(  $2:\) *[^ ]*#\1 $3#" "$src/configs/merge.yaml" > "$1"
  grep -q "^  $2: $3" "$1" || { echo "FAIL: could not set planner.$2 in $1" >&2; exit 1; }
}

# run CONFIG EPISODE NAME: prints "safety_violation min_distance_m" of the scene variant's episode.
run() {
  local out="$scratch/$3"
  "$iaplan" experiment --config "$1" --episodes 1000 --shard "$(($2 + 1))/1000" --variants scene --out "$out" \
    --quiet > "$out.log" 2>&1 || { cat "$out.log" >&2; exit 1; }
  /usr/bin/python3 - "$out/metrics.csv" "$2" <<'PY'
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["episode"] == sys.argv[2] and r["variant"] == "scene"]
if len(rows) != 1 or rows[0]["status"] != "ok":
    sys.exit(f"FAIL: {sys.argv[1]}: no ok run of episode {sys.argv[2]}")
print(rows[0]["safety_violation"], rows[0]["min_distance_m"])
PY
}

fail=0
for episode in 733 717; do
  read -r violation distance < <(run "$src/configs/merge.yaml" "$episode" "shipped_$episode")
  echo "shipped config, episode $episode: violation $violation, min distance $distance m"
  if [ "$violation" != 0 ]; then
    echo "FAIL: episode $episode of configs/merge.yaml (scene) violates the 1 m clearance ($distance m)" >&2
    fail=1
  fi
done

# The same episodes without the quick return, and with a 1 s floor: the failures the shipped values remove.
# When a model or scenario change makes these pass, the episodes no longer test the abort: pick others.
# expect_violation KEY VALUE EPISODE WHAT
expect_violation() {
  variant_config "$scratch/$1.yaml" "$1" "$2"
  read -r violation distance < <(run "$scratch/$1.yaml" "$3" "$1_$3")
  echo "$4, episode $3: violation $violation, min distance $distance m"
  if [ "$violation" != 1 ]; then
    echo "FAIL: episode $3 no longer violates $4: it no longer tests it" >&2
    fail=1
  fi
}
expect_violation braking_quick_lateral_share 0.0 733 "without the quick return"
expect_violation braking_quick_min_lateral_s 1.0 717 "with a 1 s quick-return floor"
exit "$fail"
