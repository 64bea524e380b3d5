#!/usr/bin/env bash
# The Slurm test of issue 11: a one-node Slurm cluster of Debian's slurm-wlm and munge, with
# a state folder of its own (daemons started and stopped here by pid), runs a small batch as
# an array job (tools/slurm/batch.sbatch, one shard per task, sbatch --wait); the shards,
# merged, must give the rows of the same batch run locally. Needs root and the packages;
# exits 77 (skipped) without them.
#   slurm_batch.sh UAVCOV_BIN SOURCE_DIR
set -u
bin=$1
src=$2
if [ "$(id -u)" != 0 ]; then echo "SKIP: the Slurm test needs root"; exit 77; fi
for c in munged slurmctld slurmd sbatch; do
  command -v "$c" > /dev/null || { echo "SKIP: no $c (apt-get install slurm-wlm munge)"; exit 77; }
done
work=$(mktemp -d /tmp/uavcov-slurm-XXXXXX)
host=$(hostname -s)
# Ports of its own, from the pid (the cluster of another run of this test keeps its own).
port=$(( 20000 + ($$ % 2000) * 2 ))
cleanup() {
  for f in slurmd slurmctld munged; do
    [ -s "$work/$f.pid" ] && kill "$(cat "$work/$f.pid")" 2> /dev/null
  done
  sleep 0.5
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$work/state" "$work/spool"
head -c 1024 /dev/urandom > "$work/munge.key"
chmod 400 "$work/munge.key"
munged -f --key-file="$work/munge.key" --socket="$work/munge.sock" --pid-file="$work/munged.pid" \
  --log-file="$work/munged.log" --seed-file="$work/munge.seed" || { echo "FAIL: munged did not start"; exit 1; }
cat > "$work/slurm.conf" << CONF
ClusterName=uavcov$$
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$(( port + 1 ))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge.sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 NodeHostname=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -f "$SLURM_CONF" || { echo "FAIL: slurmctld did not start"; cat "$work/slurmctld.log"; exit 1; }
slurmd -f "$SLURM_CONF" -N "$host" || { echo "FAIL: slurmd did not start"; cat "$work/slurmd.log"; exit 1; }
for _ in $(seq 1 100); do sinfo -h -o %T 2> /dev/null | grep -q idle && break; sleep 0.1; done
sinfo -h -o %T | grep -q idle || { echo "FAIL: the node is not idle"; sinfo; cat "$work/slurmctld.log"; exit 1; }

batch="$src/scenarios/batches/smoke.yaml"
"$bin" batch "$batch" --out "$work/local" 2> /dev/null || { echo "FAIL: the local batch"; exit 1; }
timeout 300 sbatch --wait --array=1-3 --chdir="$work" --output="$work/task-%a.out" \
  "$src/tools/slurm/batch.sbatch" "$batch" "$work/slurm" "$bin" > /dev/null \
  || { echo "FAIL: the array job"; cat "$work"/task-*.out; exit 1; }
"$bin" batch merge "$work"/slurm/shard-* --out "$work/merged" 2> "$work/merge.err" \
  || { echo "FAIL: batch merge"; cat "$work/merge.err"; exit 1; }
# Identical rows, but for the wall time of each run and the row's check, which covers it.
strip() { /usr/bin/python3 -c '
import json, sys
for l in open(sys.argv[1]):
    r = json.loads(l); r.pop("wall_s"); r.pop("check"); print(json.dumps(r, sort_keys=True))' "$1" | sort; }
if ! diff <(strip "$work/local/runs.jsonl") <(strip "$work/merged/runs.jsonl") > "$work/diff"; then
  echo "FAIL: the Slurm rows differ from the local ones"; head "$work/diff"; exit 1
fi
for i in 1 2 3; do
  [ -s "$work/slurm/shard-$i/runs.jsonl" ] || { echo "FAIL: shard $i ran nothing"; exit 1; }
done
echo "PASS: 3 array tasks, $(wc -l < "$work/merged/runs.jsonl") rows, identical to the local batch"
