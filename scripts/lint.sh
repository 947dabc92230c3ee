#!/usr/bin/env bash
# Static checks before a commit: clang-format on every source (scripts/check_format.sh) and clang-tidy
# (.clang-tidy) on every translation unit of src/ with the build's compile commands (scripts/check_tidy.sh;
# about 5 min on 2 cores after scripts/build.sh). Fails on any finding.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/check_format.sh"
bash "$root/scripts/check_tidy.sh"
