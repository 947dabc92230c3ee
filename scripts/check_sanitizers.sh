#!/usr/bin/env bash
# ASan + UBSan (-fsanitize=address,undefined -fno-sanitize-recover=undefined, clang) build of the stages that
# do not link libtorch — common, config, vehicle, uq, plan, control, sim, data — and their tests, run with
# CTest. The tests of predict/ and of the CLI (which links libtorch) are not built here. Leaks: LeakSanitizer
# with tests/sanitizers/lsan.supp (third-party only). The build directory is shared with
# scripts/run_fuzzers.sh (scripts/sanitize_common.sh).
set -euo pipefail
source "$(dirname "$0")/sanitize_common.sh"
configure_sanitize_build
cmake --build "$iaplan_sanitize_build" -j "$iaplan_jobs"
ctest --test-dir "$iaplan_sanitize_build" --output-on-failure -j "$iaplan_jobs"
echo "sanitizers: no ASan/UBSan/LSan report"
