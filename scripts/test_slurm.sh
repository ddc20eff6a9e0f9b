#!/usr/bin/env bash
# `make test-slurm`: a single-node Slurm cluster on this machine (slurmctld + slurmd, munge, a
# generated slurm.conf with 2 CPUs), a 2-task benchmark array over two scenes plus the merge job
# that depends on it, and the merged tables checked against a single run's. With the argument
# `suite` (`make test-slurm-suite`), the whole robustness suite as the array, checked against
# the single run committed in results/robustness/. Installs Debian's
# slurm-wlm and munge when missing; stops the daemons it started.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$PWD/target/release/langgrasp

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  if [ "$(id -u)" != 0 ]; then echo "test-slurm: install slurm-wlm and munge (needs root)" >&2; exit 1; fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

work=$(mktemp -d /tmp/langgrasp-slurm.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [ "${keep:-0}" = 1 ]; then echo "test-slurm: logs kept in $work" >&2; else rm -rf "$work"; fi
}
trap cleanup EXIT

# munge: a fresh key and a socket of our own, so a running munged is left alone.
mkdir -p "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$work/munge"
chmod 400 "$work/munge/munge.key"
socket=$work/munge/munge.socket
munged --force -F --key-file="$work/munge/munge.key" --socket="$socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
  --seed-file="$work/munge/munged.seed" > "$work/munged.out" 2>&1 &
pids+=($!)

host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<CONF
ClusterName=langgrasp-test
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
NodeName=$host CPUs=2 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
# Slurm 22.05 has no "disabled" cgroup plugin; with proctrack/linuxproc and task/none it
# needs none, and slurmd finds the cgroup version itself.
export SLURM_CONF=$work/slurm.conf

for i in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
slurmctld -D -i > "$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D > "$work/slurmd.out" 2>&1 &
pids+=($!)
for i in $(seq 100); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
  sleep 0.3
done
sinfo -h -o %T | grep -qE '^(idle|mixed|allocated)' || {
  echo "test-slurm: the node did not come up" >&2; tail -n 20 "$work"/*.out >&2; keep=1; exit 1; }

export LANGGRASP=$bin

# Waits up to $1 seconds for the array and merge jobs, then checks the merge ran.
await_merge() {
  for i in $(seq "$1"); do
    [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
    sleep 1
  done
  state=$(sacct -n -X -j "$merge" -o State 2>/dev/null | head -1 | tr -d ' ' || true)
  if [ ! -f "$work/run/merged/$2" ]; then
    echo "test-slurm: the merge did not finish (merge job state: ${state:-unknown})" >&2
    tail -n 20 "$work"/run/*.out "$work"/*.out >&2 || true
    keep=1
    exit 1
  fi
}

same() {
  cmp "$1" "$2" || { echo "test-slurm: merged $1 differs from a single run's $2" >&2; keep=1; exit 1; }
}

if [ "${1:-bench}" = suite ]; then
  # The whole committed robustness suite as a 2-task array, against the single run whose
  # tables and episodes are committed in results/robustness/.
  export LANGGRASP_JOB=suite
  read -r array merge < <(scripts/slurm/submit.sh 2 "$work/run")
  echo "test-slurm: suite array job $array, merge job $merge"
  await_merge 3600 robustness.csv
  same "$work/run/merged/robustness.csv" results/robustness/robustness.csv
  sets=0
  for f in results/robustness/level0/episodes.csv results/robustness/*/level*/episodes.csv; do
    same "$work/run/merged/${f#results/robustness/}" "$f"
    sets=$((sets + 1))
  done
  echo "test-slurm: passed: the suite's 2 shards, merged, equal the single run's robustness.csv and the episodes of all $sets sets"
  exit 0
fi

# Two scenes, every named method; the array and the merge through scripts/slurm/.
mkdir -p "$work/scenes"
cp scenes/scene_03.json scenes/scene_07.json "$work/scenes/"
read -r array merge < <(scripts/slurm/submit.sh 2 "$work/run" --scenes "$work/scenes")
echo "test-slurm: array job $array, merge job $merge"
"$bin" bench --scenes "$work/scenes" --out "$work/single" > /dev/null
await_merge 600 run.json
for i in 0 1; do
  [ -d "$work/run/shard-$i/episodes" ] || { echo "test-slurm: shard $i wrote nothing" >&2; keep=1; exit 1; }
done
for f in episodes.csv summary.csv table.md table.csv; do
  same "$work/run/merged/$f" "$work/single/$f"
done
echo "test-slurm: passed: array tasks 0 ($(ls "$work/run/shard-0/episodes")) and 1 ($(ls "$work/run/shard-1/episodes")), merged after them, equal a single run's tables"
