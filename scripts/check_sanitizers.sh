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
# The two longest control tests repeat what shorter ones cover — 100 MPC cycles on an arc (the lane-change
# tests run the same solver), six closed-loop weight-search trials (ReferenceLaneChangeMetrics runs one) —
# and under ASan they would double the run for no new code path.
export GTEST_FILTER="${GTEST_FILTER:--Mpc.TracksCircularArcWithOneLinearisationPerSolve:WeightSearch.SearchKeepsScaleAndReturnsBestTrial}"
ctest --test-dir "$iaplan_sanitize_build" --output-on-failure -j "$iaplan_jobs"
echo "sanitizers: no ASan/UBSan/LSan report"
