#!/usr/bin/env bash
# Configures and builds iaplan (Release) into ${IAPLAN_BUILD_DIR:-build}: every target, or only the targets
# named as arguments (scripts/main.sh builds only `iaplan`, not the tests and benchmarks).
#   bash scripts/build.sh [TARGET...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${IAPLAN_BUILD_DIR:-$root/build}"
jobs="${IAPLAN_JOBS:-$(nproc)}"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release
else
  cmake -S "$root" -B "$build" >/dev/null
fi
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build" -j "$jobs" "${targets[@]}"
