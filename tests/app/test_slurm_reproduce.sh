#!/usr/bin/env bash
# scripts/slurm_reproduce.sh on a real one-node Slurm cluster that this test brings up and tears down itself
# (munged, slurmctld, slurmd; state, spool, logs and key in the scratch folder, ports of its own), against the
# same chain run here without Slurm (--local): the quick chain through sbatch job arrays, afterok dependencies
# and merges must give byte for byte the same episode logs, data sets and experiment metrics.
# Skipped (exit 77) with the reason where Slurm is not installed or the test is not root (the daemons run as
# root here; docs/experiments.md, "On a Slurm cluster", has the set-up for a real cluster).
# Usage: test_slurm_reproduce.sh SOURCE_DIR SCRATCH_DIR
set -euo pipefail
src="$1"
scratch="$2"
skip() { echo "SKIP: $*" >&2; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
for tool in munged slurmctld slurmd sbatch squeue scancel; do
  command -v "$tool" > /dev/null 2>&1 || skip "'$tool' not found: apt-get install slurmctld slurmd munge slurm-client"
done
[ "$(id -u)" -eq 0 ] || skip "the one-node cluster runs its daemons as root (SlurmUser=root); run the test as root"
[ -x "$src/build/src/app/iaplan" ] || fail "no $src/build/src/app/iaplan (slurm_reproduce.sh runs the repository's build)"

rm -rf "$scratch"
mkdir -p "$scratch"/{state,spool,log,munge,run}
scratch="$(cd "$scratch" && pwd)"
chmod 700 "$scratch/munge"
head -c 1024 /dev/urandom > "$scratch/munge/munge.key"
chmod 400 "$scratch/munge/munge.key"
host="$(hostname -s)"
port=$((20000 + $$ % 20000))
export SLURM_CONF="$scratch/slurm.conf"
cat > "$SLURM_CONF" <<EOF
ClusterName=iaplantest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$scratch/munge/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$scratch/state
SlurmdSpoolDir=$scratch/spool
SlurmctldPidFile=$scratch/run/slurmctld.pid
SlurmdPidFile=$scratch/run/slurmd.pid
SlurmctldLogFile=$scratch/log/slurmctld.log
SlurmdLogFile=$scratch/log/slurmd.log
SlurmctldPort=$port
SlurmdPort=$((port + 1))
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
stop_cluster() {
  scancel --user=root > /dev/null 2>&1 || true
  for pid in "$scratch/run/slurmd.pid" "$scratch/run/slurmctld.pid" "$scratch/munge/munged.pid"; do
    [ -f "$pid" ] && kill "$(cat "$pid")" > /dev/null 2>&1 || true
  done
}
trap stop_cluster EXIT
munged --key-file="$scratch/munge/munge.key" --socket="$scratch/munge/munge.socket" \
  --pid-file="$scratch/munge/munged.pid" --log-file="$scratch/munge/munged.log" --seed-file="$scratch/munge/seed" -f
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 1 30); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 1
done
sinfo -h -o %t | grep -q idle || fail "the node did not come up: $(tail -5 "$scratch/log/slurmctld.log" "$scratch/log/slurmd.log")"

# The chain through Slurm (shard arrays, merges, the serial steps as jobs), then the same here.
cd "$src"
bash scripts/slurm_reproduce.sh --out "$scratch/cluster" --quick --shards 2 --cpus 1 2> "$scratch/submit.log" ||
  fail "slurm_reproduce.sh did not submit: $(cat "$scratch/submit.log")"
# Done when the queue is empty (a squeue that fails, e.g. on a loaded machine, is asked again) or when a job
# failed (its dependants then never start).
for _ in $(seq 1 900); do
  if queue="$(squeue -h -o '%T %r' 2>/dev/null)"; then
    [ -z "$queue" ] && break
    if echo "$queue" | grep -q DependencyNeverSatisfied; then
      fail "a job of the chain failed: $(tail -n 20 "$scratch"/cluster/slurm/*.out)"
    fi
  fi
  sleep 1
done
[ -s "$scratch/cluster/report.md" ] ||
  fail "the Slurm chain did not finish with a report: $(squeue 2>&1; tail -n 20 "$scratch"/cluster/slurm/*.out)"
bash scripts/slurm_reproduce.sh --out "$scratch/local" --quick --shards 2 --cpus 1 --local > /dev/null 2> "$scratch/local.log" ||
  fail "the local chain failed: $(tail -n 20 "$scratch/local.log")"

# Byte for byte: every episode log and prediction log, every data set's samples, both experiments' metrics.
compared=0
while IFS= read -r rel; do
  cmp -s "$scratch/cluster/$rel" "$scratch/local/$rel" || fail "$rel differs between the Slurm and the local chain"
  compared=$((compared + 1))
done < <(cd "$scratch/local" && find logs data experiment merge \( -name '*.csv' -path '*/episodes/*' -o \
  -name '*.csv' -path '*/predictions/*' -o -name samples.f32 -o -name metrics.csv \) | sort)
[ "$compared" -gt 50 ] || fail "only $compared files compared"
n_cluster=$(cd "$scratch/cluster" && find logs data experiment merge \( -name '*.csv' -path '*/episodes/*' -o \
  -name '*.csv' -path '*/predictions/*' -o -name samples.f32 -o -name metrics.csv \) | wc -l)
[ "$n_cluster" -eq "$compared" ] || fail "the Slurm chain has $n_cluster such files, the local one $compared"
echo "slurm: the quick chain through sbatch arrays equals the local run in $compared files"
