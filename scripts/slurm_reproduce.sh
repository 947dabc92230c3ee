#!/usr/bin/env bash
# scripts/reproduce.sh at cluster scale on Slurm: the generation runs and the experiment become shard arrays
# (`iaplan generate|experiment --shard i/N`), each followed by a merge into exactly the folders reproduce.sh
# uses; the serial steps (training, calibration, compare-predictors, counterfactual, report) are
# reproduce.sh itself, which skips what the arrays produced. Run it on the login node, from the repository
# root, after scripts/build.sh; it only submits jobs (sbatch --parsable, afterok dependencies):
#
#   A  array: every HDV–HDV generation run x shard          D  array: every AV–HDV generation run x shard
#   B  merge them                                           E  merge them
#   C  reproduce.sh --until 3 (datasets, teacher, calib.)   F  reproduce.sh --until 6 (students, counterfactual)
#   G  array: experiment shards      H  merge, then reproduce.sh (report)
#
# Usage: scripts/slurm_reproduce.sh --out DIR [--shards N] [--cpus C] [--quick] [--dry-run]
#   --shards N   shards per generation run and of the experiment (default 20)
#   --cpus C     cores per job (default 8): worker processes of each shard, trainings in parallel
#   --dry-run    print the sbatch commands instead of submitting them
#   --local      run the jobs here, one after another (array tasks in turn): the same chain without Slurm
# Partition, account and time limits: the SBATCH_* environment variables of sbatch (e.g. SBATCH_PARTITION).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out=""
shards=20
cpus=8
quick=()
dry=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=${2:?}; shift 2 ;;
    --shards) shards=${2:?}; shift 2 ;;
    --cpus) cpus=${2:?}; shift 2 ;;
    --quick) quick=(--quick); shift ;;
    --dry-run) dry=1; shift ;;
    --local) dry=2; shift ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "slurm_reproduce.sh: unknown option '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "slurm_reproduce.sh: --out DIR is required" >&2; exit 2; }
for v in "$shards" "$cpus"; do
  case "$v" in ''|*[!0-9]*|0) echo "slurm_reproduce.sh: '$v' is not a positive integer" >&2; exit 2 ;; esac
done
mkdir -p "$out/slurm"
out="$(cd "$out" && pwd)"
iaplan="$root/build/src/app/iaplan"
[ -x "$iaplan" ] || { echo "slurm_reproduce.sh: build first (scripts/build.sh): no $iaplan" >&2; exit 2; }
repro="bash $root/scripts/reproduce.sh --out $out --jobs $cpus ${quick[*]}"

submit() {  # DEPENDENCY NAME [sbatch args...] -- COMMAND   -> prints the job id
  local dep=$1 name=$2; shift 2
  local args=(--parsable --job-name "iaplan-$name" --cpus-per-task "$cpus" --output "$out/slurm/$name-%A_%a.out")
  [ -n "$dep" ] && args+=(--dependency "afterok:$dep")
  while [ "$1" != "--" ]; do args+=("$1"); shift; done
  shift
  if [ "$dry" = 1 ]; then
    echo "sbatch ${args[*]} --wrap '$*'" >&2
    echo "$name"
  elif [ "$dry" = 2 ]; then
    local count=1 i
    for ((k = 0; k < ${#args[@]}; k++)); do
      [ "${args[$k]}" = "--array" ] && count=${args[$((k + 1))]#1-}
    done
    echo "== local job $name ($count task(s))" >&2
    for i in $(seq 1 "$count"); do SLURM_ARRAY_TASK_ID=$i bash -c "$*" >&2; done
    echo "$name"
  else
    sbatch "${args[@]}" --wrap "$*"
  fi
}

# One array over (run, shard) pairs of the given generation runs, then one merge job.
generation() {  # DEPENDENCY NAME KIND(hdv|av|scripted)
  local dep=$1 name=$2 pattern=$3
  mapfile -t runs < <($repro --plan | grep -E "^generate ($pattern)_")
  local tasks="$out/slurm/$name.tasks" merges=""
  : > "$tasks"
  for r in "${runs[@]}"; do
    read -r _ run config scenario seed episodes extra <<< "$r"
    for i in $(seq 1 "$shards"); do
      echo "$iaplan generate --config $config --scenario $scenario --seed $seed --episodes $episodes --shard $i/$shards --jobs $cpus --out $out/shards/$run/$i --resume --max-failed $episodes --quiet $extra" >> "$tasks"
    done
    merges+="[ -f $out/logs/$run/manifest.json ] || $iaplan merge --out $out/logs/$run $(for i in $(seq 1 "$shards"); do printf '%s ' "$out/shards/$run/$i"; done); "
  done
  local n
  n=$(wc -l < "$tasks")
  local array
  array=$(submit "$dep" "$name" --array "1-$n" -- "bash -c \"\$(sed -n \${SLURM_ARRAY_TASK_ID}p $tasks)\"")
  submit "$array" "$name-merge" -- "$merges"
}

a=$(generation "" hdv "hdv")
c=$(submit "$a" teacher -- "$repro --until 3")
d=$(generation "$c" av "av|scripted")
f=$(submit "$d" transfer -- "$repro --until 6")
read -r _ episodes variants < <($repro --plan | grep '^experiment ')
exp_tasks="$out/slurm/experiment.tasks"
: > "$exp_tasks"
for i in $(seq 1 "$shards"); do
  echo "$iaplan experiment --config $out/config_closed_loop.yaml --episodes $episodes --variants $variants --shard $i/$shards --jobs $cpus --out $out/experiment_shards/$i --resume --max-failed $episodes --quiet > /dev/null" >> "$exp_tasks"
done
g=$(submit "$f" experiment --array "1-$shards" -- "bash -c \"\$(sed -n \${SLURM_ARRAY_TASK_ID}p $exp_tasks)\"")
h=$(submit "$g" report -- "[ -f $out/experiment/summary.md ] || $iaplan merge --out $out/experiment $(for i in $(seq 1 "$shards"); do printf '%s ' "$out/experiment_shards/$i"; done); $repro")
echo "submitted: the report job is $h; its output will be $out/report.md (logs in $out/slurm/)" >&2
