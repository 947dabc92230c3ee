#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz (clang, ASan + UBSan, in the sanitizer build directory of
# scripts/sanitize_common.sh) and runs each for a bounded time on its committed corpus. Fails on any crash,
# sanitizer report, time-out (10 s per input) or allocation above 512 MB, leaving the reproducer in
# ${IAPLAN_FUZZ_OUT:-build-sanitize/fuzz}/<harness>/crash-*: fix the bug, then copy the file into
# tests/fuzz/corpus/<harness>/ so every later run replays it.
# IAPLAN_FUZZ_SECONDS: seconds per harness (default 8; six harnesses, two at a time on two cores).
set -euo pipefail
source "$(dirname "$0")/sanitize_common.sh"
root="$iaplan_root"
build="$iaplan_sanitize_build"
seconds="${IAPLAN_FUZZ_SECONDS:-8}"
out="${IAPLAN_FUZZ_OUT:-$build/fuzz}"
parallel=$(( iaplan_jobs < 2 ? 1 : 2 ))

configure_sanitize_build
cmake --build "$build" -j "$iaplan_jobs" --target iaplan_fuzzers

# harness|extra seed directory|environment. Set IAPLAN_FUZZ_LIBTORCH=1 for one more run, not part of CI:
# fuzz_model_file with the CRC-32s of the mutated entries restamped, so that mutations get past our
# container check into libtorch. It finds crashes inside libtorch 1.13's TorchScript parser that iaplan
# cannot fix (a SEGV in ScriptTypeParser::parseClassConstant: docs/errors.md); only a file crafted with
# valid CRCs reaches them.
runs=(
  "fuzz_config|$root/configs|"
  "fuzz_ngsim||"
  "fuzz_episode_log||"
  "fuzz_run_files||"
  "fuzz_dataset||"
  "fuzz_model_file||"
)
if [ "${IAPLAN_FUZZ_LIBTORCH:-0}" = "1" ]; then
  runs+=("fuzz_model_file||IAPLAN_FUZZ_RESTAMP_CRC=1")
fi

run_one() {
  local harness="$1" extra="$2" env="$3" tag="$4"
  local work="$out/$tag"
  rm -rf "$work" && mkdir -p "$work/new"
  local seeds=("$root/tests/fuzz/corpus/$harness")
  if [ -n "$extra" ]; then seeds+=("$extra"); fi
  if [ -n "$env" ]; then  # the libtorch run: start from the clean model only (the corpus holds its crashes)
    mkdir -p "$work/seeds" && cp "$root/tests/fuzz/corpus/$harness/tiny.pt" "$work/seeds/"
    seeds=("$work/seeds")
  fi
  # New inputs go to $work/new (scratch): the committed corpus changes only by hand.
  if env $env "$build/tests/fuzz/$harness" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -malloc_limit_mb=512 -print_final_stats=1 -artifact_prefix="$work/" "$work/new" "${seeds[@]}" \
      >"$work/log.txt" 2>&1; then
    echo "fuzz: $tag: $(grep -E '^stat::number_of_executed_units' "$work/log.txt" | awk '{print $2}') runs in ${seconds} s, no crash"
    return 0
  fi
  echo "fuzz: $tag FAILED; reproducer and log in $work:" >&2
  grep -E "ERROR|SUMMARY|Test unit written|terminate called|what\(\)" "$work/log.txt" | head -20 >&2
  return 1
}

start=$(date +%s)
failed=0
pids=()
for i in "${!runs[@]}"; do
  IFS='|' read -r harness extra env <<<"${runs[$i]}"
  tag="$harness"
  if [ -n "$env" ]; then tag="$harness.restamp"; fi
  run_one "$harness" "$extra" "$env" "$tag" &
  pids+=($!)
  if [ "${#pids[@]}" -ge "$parallel" ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
echo "fuzz: ${#runs[@]} runs in $(( $(date +%s) - start )) s"
exit "$failed"
