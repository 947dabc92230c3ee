#!/usr/bin/env bash
# Fails if any of the project's C++ files is not clang-format clean (.clang-format at the root).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find src include tests bench -name '*.[ch]pp')
bad=0
for f in "${files[@]}"; do
  if ! clang-format --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "format: $f is not clang-format clean (run: clang-format -i $f)" >&2
    bad=1
  fi
done
if [ "$bad" -ne 0 ]; then exit 1; fi
echo "format: ${#files[@]} files clean"
