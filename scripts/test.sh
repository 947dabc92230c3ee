#!/usr/bin/env bash
# Every test: install packages, build, check formatting and clang-tidy, run the whole CTest suite
# (unit tests and real-SUMO integration tests, headless), then the ASan + UBSan build of the stages without
# libtorch with their tests, and the libFuzzer harnesses for a bounded time (docs/benchmarks.md, "Sanitizer
# and fuzzing time").
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
bash "$root/scripts/check_format.sh"
bash "$root/scripts/check_tidy.sh"
ctest --test-dir "${IAPLAN_BUILD_DIR:-$root/build}" --output-on-failure -j "${IAPLAN_JOBS:-$(nproc)}"
bash "$root/scripts/check_sanitizers.sh"
bash "$root/scripts/run_fuzzers.sh"
