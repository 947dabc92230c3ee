#!/usr/bin/env bash
# The main job on the shipped default: install packages, build, run one AV–HDV encounter with
# configs/default.yaml and print where its log is. Extra arguments go to 'iaplan simulate'.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
out="${IAPLAN_OUT:-$root/out/default}"
"${IAPLAN_BUILD_DIR:-$root/build}/src/app/iaplan" simulate --config "$root/configs/default.yaml" --out "$out" \
  --overwrite "$@"
echo "episode log: $out/episodes/ep000000.csv"
echo "manifest:    $out/manifest.json"
