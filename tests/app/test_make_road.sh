#!/usr/bin/env bash
# The road generator (scripts/make_road.py, docs/roads.md) on real netconvert, SUMO and sumo-gui:
# - every road of the road family's two sets and every shipped road that it replaced a script for rebuilds
#   from its spec, byte for byte, passing SUMO's own checks (no netconvert warning, one step in SUMO with no
#   warning or error);
# - every rebuilt road opens in sumo-gui (under Xvfb) and takes a screenshot;
# - bad specs exit 2 naming the file, the key and what was expected, and leave no file under a final name.
# Usage: test_make_road.sh SOURCE_DIR SCRATCH_DIR
set -euo pipefail
src="$(cd "$1" && pwd)"
scratch="$2"
rm -rf "$scratch"
mkdir -p "$scratch"
make_road=("/usr/bin/python3" "$src/scripts/make_road.py")
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
fail=0

# 1. Every committed road rebuilds to the same bytes.
specs=()
for set in tuning heldout; do
  while IFS= read -r spec; do specs+=("$spec"); done < <(/usr/bin/python3 -c '
import json, os, sys
path = sys.argv[1]
for cfg in json.load(open(path))["roads"].values():
    print(os.path.join(os.path.dirname(path), cfg[:-len(".sumocfg")] + ".road.json"))' "$src/sumo_scenarios/roads/$set.json")
done
specs+=("$src/sumo_scenarios/narrow4to3/narrow4to3.road.json" "$src/sumo_scenarios/widen2to3/widen2to3.road.json"
        "$src/sumo_scenarios/scurve3/scurve3.road.json")
[ "${#specs[@]}" -ge 17 ] || { echo "FAIL: expected at least 17 road specs, found ${#specs[@]}" >&2; exit 1; }
for spec in "${specs[@]}"; do
  name="$(basename "$spec" .road.json)"
  out="$scratch/rebuilt/$name"
  mkdir -p "$out"
  cp "$spec" "$out/"
  if ! "${make_road[@]}" "$out/$name.road.json" --check > "$out.log" 2>&1; then
    echo "FAIL: $spec does not build and pass SUMO's checks:" >&2
    cat "$out.log" >&2
    fail=1
    continue
  fi
  for suffix in nod.xml edg.xml rou.xml sumocfg net.xml; do
    if ! cmp -s "$out/$name.$suffix" "$(dirname "$spec")/$name.$suffix"; then
      echo "FAIL: $name.$suffix rebuilt from $spec differs from the committed file" >&2
      fail=1
    fi
  done
done
echo "make_road: ${#specs[@]} roads rebuilt"

# 2. sumo-gui opens every rebuilt road and takes a screenshot of it (under Xvfb).
if command -v xvfb-run > /dev/null && command -v sumo-gui > /dev/null; then
  opened=0
  for dir in "$scratch"/rebuilt/*/; do
    name="$(basename "$dir")"
    printf '<viewsettings>\n  <viewport zoom="300" x="550" y="0"/>\n  <delay value="0"/>\n  <snapshot file="%s" time="0"/>\n</viewsettings>\n' \
      "$dir$name.png" > "$dir/view.xml"
    timeout 60 xvfb-run -a -s "-screen 0 800x600x24" sumo-gui -c "$dir$name.sumocfg" --gui-settings-file "$dir/view.xml" \
      --start --quit-on-end --end 1 --window-size 800,600 > "$scratch/gui_$name.log" 2>&1 || true
    if [ -s "$dir$name.png" ]; then
      opened=$((opened + 1))
    else
      echo "FAIL: sumo-gui did not open $name.sumocfg (no screenshot):" >&2
      cat "$scratch/gui_$name.log" >&2
      fail=1
    fi
  done
  echo "make_road: sumo-gui opened $opened roads"
else
  echo "FAIL: xvfb-run or sumo-gui missing (scripts/setup.sh installs xvfb and sumo)" >&2
  fail=1
fi

# 3. Bad specs: exit 2, every problem named with the file and the key, nothing left under a final name.
bad="$scratch/bad"
mkdir -p "$bad"
cat > "$bad/bad.road.json" <<'EOF'
{"kind": "lane_drop", "through_lanes": 2, "lane_width_m": 4.5, "speed_kmh": 110, "lane_end_m": 600,
 "curve": {"start_m": 650, "radius_m": 300, "angle_deg": 20}, "turn": 2}
EOF
status=0
"${make_road[@]}" "$bad/bad.road.json" > "$bad/out.log" 2>&1 || status=$?
for want in "bad.road.json: key 'lane_width_m': value 4.5 is out of range (expected 3.0 to 3.9)" \
            "key 'turn': unknown key" \
            "key 'curve.radius_m': value 300.0 is below the motorway minimum for 110 km/h (492 m)"; do
  grep -qF "$want" "$bad/out.log" || { echo "FAIL: bad spec: no '$want' in:" >&2; cat "$bad/out.log" >&2; fail=1; }
done
[ "$status" = 2 ] || { echo "FAIL: bad spec exited $status, expected 2" >&2; fail=1; }
if ls "$bad" | grep -qv -e '^bad.road.json$' -e '^out.log$'; then
  echo "FAIL: a refused spec left files: $(ls "$bad")" >&2
  fail=1
fi
echo '{"kind": "lane_drop", "through_lanes": 2' > "$bad/cut.road.json"
status=0
"${make_road[@]}" "$bad/cut.road.json" > "$bad/cut.log" 2>&1 || status=$?
grep -qF "cut.road.json: not JSON (line" "$bad/cut.log" && [ "$status" = 2 ] ||
  { echo "FAIL: a truncated spec: exit $status, $(cat "$bad/cut.log")" >&2; fail=1; }

[ "$fail" = 0 ] && echo "make_road: every check passed"
exit "$fail"
