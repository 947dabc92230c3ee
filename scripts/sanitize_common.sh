# Sourced by scripts/check_sanitizers.sh and scripts/run_fuzzers.sh: both use one clang build directory,
# ${IAPLAN_SANITIZE_BUILD_DIR:-build-sanitize}, separate from the gcc Release build. Its libraries carry
# ASan + UBSan and libFuzzer's coverage instrumentation (fuzzer-no-link), so the unit tests and the
# harnesses link the same objects and a CI run builds them once. No libtorch stage (IAPLAN_WITH_TORCH=OFF):
# the model-file harness compiles the few predictor sources it needs.

iaplan_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
iaplan_sanitize_build="${IAPLAN_SANITIZE_BUILD_DIR:-$iaplan_root/build-sanitize}"
iaplan_jobs="${IAPLAN_JOBS:-$(nproc)}"

# Runtime options: halt on the first report; leak checks with the committed suppressions (third-party
# code only, each line explained in the file).
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:check_initialization_order=1:strict_init_order=1:detect_odr_violation=2}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$iaplan_root/tests/sanitizers/lsan.supp:print_suppressions=0}"

configure_sanitize_build() {
  if ! command -v clang++-14 >/dev/null 2>&1; then
    echo "sanitize: clang++-14 not found (Debian packages clang-14 libclang-rt-14-dev; scripts/setup.sh)" >&2
    return 1
  fi
  local flags="-O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined"
  local generator=()
  if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
  if [ ! -f "$iaplan_sanitize_build/CMakeCache.txt" ]; then
    cmake -S "$iaplan_root" -B "$iaplan_sanitize_build" "${generator[@]}" \
      -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_CXX_FLAGS="$flags" \
      -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
      -DIAPLAN_WITH_TORCH=OFF -DIAPLAN_BUILD_BENCH=OFF -DIAPLAN_BUILD_TESTS=ON -DIAPLAN_BUILD_FUZZERS=ON \
      -DIAPLAN_TEST_PER_EXECUTABLE=ON >/dev/null
  else
    cmake -S "$iaplan_root" -B "$iaplan_sanitize_build" >/dev/null
  fi
}
