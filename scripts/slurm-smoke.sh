#!/usr/bin/env bash
# Slurm smoke test: a one-node Slurm cluster on localhost (Debian's slurm-wlm and munge),
# the array job of docs/sweeps.md (extracted from it, so the two cannot drift) submitted for
# a small sweep, `merge`, and a byte-for-byte comparison with an unsharded run. Every process
# it starts is ended on exit. Needs root (apt-get, daemons as root).
#
#   scripts/slurm-smoke.sh            # uses the debug cablesweep where cargo puts it
#                                     # (CARGO_TARGET_DIR honoured; built if missing)
#   CABLESWEEP_BIN=path/to/cablesweep scripts/slurm-smoke.sh
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
SHARDS=${SHARDS:-3}
T0=$(date +%s)

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi
# shellcheck source=lib/cargo-target.sh
. "$ROOT/scripts/lib/cargo-target.sh"
if [ -n "${CABLESWEEP_BIN:-}" ]; then
  BIN=$CABLESWEEP_BIN
else
  BIN=$(cd "$ROOT" && cargo_bin dev) || { echo "slurm-smoke: no cablesweep binary (see above)" >&2; exit 1; }
fi
case "$BIN" in /*) ;; *) BIN="$PWD/$BIN" ;; esac
if [ ! -x "$BIN" ]; then
  echo "slurm-smoke: $BIN is not an executable file" >&2
  exit 1
fi

WORK=$(mktemp -d /tmp/slurm-smoke.XXXXXX)
PIDS=()
cleanup() {
  local rc=$?
  if [ -n "${SLURM_CONF:-}" ]; then scancel --quiet -u root 2>/dev/null || true; fi
  for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
  if [ $rc -ne 0 ]; then
    echo "slurm-smoke: FAILED (logs in $WORK)" >&2
    tail -n 20 "$WORK"/*.log "$WORK"/logs/* 2>/dev/null >&2 || true
  else
    rm -rf "$WORK"
  fi
  exit $rc
}
trap cleanup EXIT

# munge with a private key and socket (no system service touched).
mkdir -p "$WORK/munge" "$WORK/state" "$WORK/spool" "$WORK/logs"
chmod 700 "$WORK/munge"
dd if=/dev/urandom of="$WORK/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$WORK/munge/munge.key"
munged --foreground --force --key-file="$WORK/munge/munge.key" \
  --socket="$WORK/munge/munge.sock" --pid-file="$WORK/munge/munged.pid" \
  --log-file="$WORK/munged.log" --seed-file="$WORK/munge/munge.seed" >"$WORK/munged.out" 2>&1 &
PIDS+=($!)

HOST=$(hostname -s)
PORT=$((17000 + RANDOM % 2000))
export SLURM_CONF=$WORK/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=smoke
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$WORK/munge/munge.sock
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$HOST CPUs=$(nproc) State=UNKNOWN
PartitionName=smoke Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
for _ in $(seq 50); do [ -S "$WORK/munge/munge.sock" ] && break; sleep 0.1; done
slurmctld -D -i -f "$SLURM_CONF" >"$WORK/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" -N "$HOST" >"$WORK/slurmd.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do
  sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)' && break
  sleep 0.2
done
sinfo -h -o '%P %t %D' | grep -qE 'idle|mix' || { echo "no idle node" >&2; sinfo >&2; exit 1; }

# A small sweep: 9 short real deployments.
BASE=$(sed -e 's/^t_end_s = .*/t_end_s = 0.1/' -e '/^snapshot_times_s/d' "$ROOT/scenarios/paper-tbar4.toml")
cat >"$WORK/small.sweep.toml" <<EOF
samples = 9
seed = 3
[base]
inline = '''
$BASE
'''
[[parameter]]
path = "environment.wind.speed_mps"
distribution = "uniform"
min = 0.0
max = 30.0
EOF

# The job script of docs/sweeps.md: the first ```bash block after "### Slurm".
awk '/^### Slurm/{s=1} s&&/^```bash/{b=1;next} b&&/^```/{exit} b{print}' "$ROOT/docs/sweeps.md" >"$WORK/job.sh"
grep -q -- '--shard auto' "$WORK/job.sh" || { echo "docs/sweeps.md: no array job found" >&2; exit 1; }
mkdir -p "$WORK/bin" && ln -s "$BIN" "$WORK/bin/cablesweep"
# Command-line options override the script's #SBATCH lines: a small array on this node.
(cd "$WORK" && sbatch --wait --quiet --array=0-$((SHARDS - 1)) --cpus-per-task=1 \
  --time=00:10:00 --output="$WORK/logs/%A_%a.out" \
  --export=ALL,PATH="$WORK/bin:$PATH",SWEEP="$WORK/small.sweep.toml",OUT="$WORK/out" \
  job.sh)

"$BIN" merge "$WORK"/out/shard-* --out "$WORK/merged"
"$BIN" sweep "$WORK/small.sweep.toml" --out "$WORK/whole" --backend cpu --quiet
cmp "$WORK/merged/results.csv" "$WORK/whole/results.csv"
cmp "$WORK/merged/results.parquet" "$WORK/whole/results.parquet"
cmp "$WORK/merged/links.csv" "$WORK/whole/links.csv"
cmp "$WORK/merged/links.parquet" "$WORK/whole/links.parquet"
echo "slurm-smoke: ok: $SHARDS array tasks merged = the unsharded run, byte for byte ($(($(date +%s) - T0)) s)"
