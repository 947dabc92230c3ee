#!/usr/bin/env bash
# Every shipped config that generates encounters runs all of its episodes: 1 000 episodes of each, with the
# default --max-failed 0 (a config whose geometry SUMO cannot insert would fail some, and exit 3). The AV
# configs run with the scripted AV: the encounter geometry and SUMO's insertion do not depend on who drives.
# Usage: test_shipped_configs_generate.sh IAPLAN_BINARY SOURCE_DIR SCRATCH_DIR
set -euo pipefail
iaplan="$1"
src="$2"
scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch"
for config in hdv_dataset ngsim_like_hdv default merge; do
  policy=()
  case "$config" in default | merge) policy=(--policy scripted) ;; esac
  if ! "$iaplan" generate --config "$src/configs/$config.yaml" --episodes 1000 --seed 4 --jobs 2 "${policy[@]}" \
       --out "$scratch/$config" --quiet > "$scratch/$config.log" 2>&1; then
    echo "FAIL: configs/$config.yaml: $(tail -2 "$scratch/$config.log")" >&2
    /usr/bin/python3 - "$scratch/$config/manifest.json" <<'PY' >&2 || true
import collections, json, sys
m = json.load(open(sys.argv[1]))
bad = [e for e in m["episodes"] if e["status"] != "ok"]
print(f"{len(bad)} failed:", collections.Counter(e["reason"][:80] for e in bad).most_common(3))
PY
    exit 1
  fi
  echo "configs/$config.yaml: 1000 of 1000 episodes ran"
  rm -rf "${scratch:?}/$config"
done
