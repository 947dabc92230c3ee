#!/usr/bin/env bash
# Every test: install packages, build, check formatting, run the whole CTest suite (unit tests and real-SUMO
# integration tests, headless, among them reproduce.sh --quick end to end), then the ASan + UBSan build of the
# stages without libtorch with their tests, and the libFuzzer harnesses for a bounded time
# (docs/benchmarks.md, "Test command time"). clang-tidy is scripts/lint.sh (format + tidy), run before a
# commit: it parses every translation unit again and would add a quarter to CI's time.
# Each stage prints its wall time.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
stage() {
  local name=$1; shift
  local start=$SECONDS
  "$@"
  echo "test.sh: stage '$name' took $((SECONDS - start)) s" >&2
}
stage setup bash "$root/scripts/setup.sh"
stage build bash "$root/scripts/build.sh"
stage format bash "$root/scripts/check_format.sh"
stage ctest ctest --test-dir "${IAPLAN_BUILD_DIR:-$root/build}" --output-on-failure -j "${IAPLAN_JOBS:-$(nproc)}"
stage sanitizers bash "$root/scripts/check_sanitizers.sh"
stage fuzzers bash "$root/scripts/run_fuzzers.sh"
echo "test.sh: every stage passed in $SECONDS s" >&2
