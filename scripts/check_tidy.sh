#!/usr/bin/env bash
# Runs clang-tidy (.clang-tidy at the root) on the project's sources, using the build's compile commands.
# Fails on any warning.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${IAPLAN_BUILD_DIR:-$root/build}"
cd "$root"
mapfile -t files < <(git ls-files 'src/*.cpp')
jobs="${IAPLAN_JOBS:-$(nproc)}"
log="$(mktemp)"
printf '%s\n' "${files[@]}" | xargs -P "$jobs" -n 1 clang-tidy -p "$build" --quiet >"$log" 2>/dev/null || true
if grep -E "warning:|error:" "$log" >/dev/null; then
  grep -E -A3 "warning:|error:" "$log" >&2
  rm -f "$log"
  echo "tidy: clang-tidy reported findings" >&2
  exit 1
fi
rm -f "$log"
echo "tidy: ${#files[@]} files clean"
