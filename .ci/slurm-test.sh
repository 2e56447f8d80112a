#!/usr/bin/env bash
# Integration test against a real single-node SLURM on this machine: installs Debian's slurm-wlm
# and munge if missing, writes a slurm.conf for the local host under a temp folder, starts munged,
# slurmctld and slurmd, submits a small sweep as 3 shards with `cargo xtask sweep --slurm ...
# --submit`, waits for the merge job, and checks that the merged outputs are byte-identical to
# the same sweep run locally. The daemons it started are stopped by their pid files, pass or fail.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
  echo "== installing slurm-wlm and munge"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
T=$(mktemp -d /tmp/crl-slurm.XXXXXX)
chmod 755 "$T"
HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
mkdir -p "$T/state" "$T/spool" "$T/log" "$T/munge" "$T/run"
stop() {
  for p in "$T/run/slurmd.pid" "$T/run/slurmctld.pid" "$T/run/munged.pid"; do
    [ -f "$p" ] && kill "$(cat "$p")" 2>/dev/null || true
  done
  sleep 1
  for p in "$T/run/slurmd.pid" "$T/run/slurmctld.pid" "$T/run/munged.pid"; do
    [ -f "$p" ] && kill -9 "$(cat "$p")" 2>/dev/null || true
  done
}
trap 'status=$?; stop; if [ $status -ne 0 ]; then echo "--- slurmctld log"; tail -n 30 "$T/log/slurmctld.log" 2>/dev/null || true; echo "--- slurmd log"; tail -n 30 "$T/log/slurmd.log" 2>/dev/null || true; for f in "$T"/study/logs/*.out; do [ -f "$f" ] && { echo "--- $f"; tail -n 20 "$f"; }; done; fi; rm -rf "$T"; exit $status' EXIT

# munge: a key of our own, a socket of our own.
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$T/munge/munge.key"
SOCK="$T/munge/munge.socket"
munged --force --key-file="$T/munge/munge.key" --socket="$SOCK" --pid-file="$T/run/munged.pid" \
  --log-file="$T/log/munged.log" --seed-file="$T/munge/seed"

cat > "$T/slurm.conf" <<CONF
ClusterName=crl-ci
SlurmctldHost=$HOST
AuthType=auth/munge
AuthInfo=socket=$SOCK
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/run/slurmctld.pid
SlurmdPidFile=$T/run/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=ci Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$T/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for i in $(seq 1 60); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then break; fi
  sleep 1
done
sinfo

# The study: a small payoff sweep, 3 shards.
cargo build --release --locked --quiet -p crl-cli --bin crl
cargo xtask sweep --dyads 4 --slurm "$T/study" --shards 3 --partition ci --time 00:10:00 --cpus 1 --submit | tee "$T/submit.txt"
MERGE=$(sed -n 's/.*merge job \([0-9]*\).*/\1/p' "$T/submit.txt")
[ -n "$MERGE" ] || { echo "no merge job id"; exit 1; }
for i in $(seq 1 300); do
  if [ -f "$T/study/merged/manifest.json" ]; then break; fi
  if ! squeue -h -j "$MERGE" 2>/dev/null | grep -q .; then
    # The merge job has left the queue: done or failed.
    [ -f "$T/study/merged/manifest.json" ] && break
    sleep 2
    [ -f "$T/study/merged/manifest.json" ] || { echo "the merge job ended without a merged result"; exit 1; }
  fi
  sleep 1
done
[ -f "$T/study/merged/manifest.json" ] || { echo "timed out waiting for the merge job"; exit 1; }

# The same study locally.
./target/release/crl run experiments/sweep.toml --out "$T/local" --dyads 4 --quiet >/dev/null
for f in rounds.csv dyads.csv policies.csv summary.json report.md; do
  cmp "$T/local/$f" "$T/study/merged/$f" || { echo "$f differs between SLURM and local"; exit 1; }
done
./target/release/crl verify "$T/study/merged"
echo "slurm: 3 shards merged byte-identical to the local run"

# A lost shard: re-submitting the same scripts re-runs only that shard, and the merge follows.
rm -rf "$T/study/shards/shard-2" "$T/study/merged"
bash "$T/study/submit.sh" | tee "$T/resubmit.txt"
for i in $(seq 1 300); do
  [ -f "$T/study/merged/manifest.json" ] && break
  sleep 1
done
[ -f "$T/study/merged/manifest.json" ] || { echo "timed out waiting for the second merge"; exit 1; }
grep -q "nothing to do" "$T/study/logs/shard-1.out" || { echo "shard 1 was run again"; exit 1; }
grep -q "nothing to do" "$T/study/logs/shard-3.out" || { echo "shard 3 was run again"; exit 1; }
for f in rounds.csv dyads.csv policies.csv summary.json report.md; do
  cmp "$T/local/$f" "$T/study/merged/$f" || { echo "$f differs after re-submission"; exit 1; }
done
echo "slurm: re-submission re-ran only the missing shard; merged again byte-identical"
