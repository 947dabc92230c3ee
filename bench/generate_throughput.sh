#!/usr/bin/env bash
# Generation throughput of `iaplan generate` on twenty-second HDV–HDV episodes (configs/hdv_dataset.yaml,
# 4 background vehicles), with --jobs 1 and --jobs 2. Prints episodes per minute for each.
# Usage: bench/generate_throughput.sh [EPISODES]   (default 600)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${IAPLAN_BUILD_DIR:-$root/build}/src/app/iaplan"
episodes="${1:-600}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for jobs in 1 2; do
  start=$(date +%s.%N)
  "$bin" generate --config "$root/configs/hdv_dataset.yaml" --episodes "$episodes" --jobs "$jobs" \
    --out "$tmp/j$jobs" --quiet
  end=$(date +%s.%N)
  awk -v n="$episodes" -v s="$start" -v e="$end" -v j="$jobs" \
    'BEGIN { printf "generate --jobs %d: %d episodes in %.2f s = %.0f episodes/min\n", j, n, e - s, 60 * n / (e - s) }'
done
cmp -s "$tmp/j1/manifest.json" "$tmp/j2/manifest.json" && echo "manifests of --jobs 1 and --jobs 2 are identical"
