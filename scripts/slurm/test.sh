#!/usr/bin/env bash
# Runs a small grid (scripts/slurm/test-grid.toml, 8 cells of one day) on a real single-node
# Slurm cluster as a 4-task job array with a dependent merge job, and checks that its grid.csv
# equals a local `geokeep grid run` of the same spec (apart from the clocked columns).
#
# Debian, as root. Installs slurm-wlm and munge from Debian's packages when they are missing,
# writes a private munge key and slurm.conf under $WORK (default /tmp/geokeep-slurm-test),
# starts munged, slurmctld and slurmd in the foreground of this script and stops them, by
# their pids, when it exits. Idempotent: a rerun first stops the daemons an interrupted run
# left (by the pids it recorded) and starts from an empty $WORK. The ports are
# GEOKEEP_SLURMCTLD_PORT and GEOKEEP_SLURMD_PORT (default 6817 and 6818).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
work=${GEOKEEP_SLURM_WORK:-/tmp/geokeep-slurm-test}
ctld_port=${GEOKEEP_SLURMCTLD_PORT:-6817}
slurmd_port=${GEOKEEP_SLURMD_PORT:-6818}
spec=$root/scripts/slurm/test-grid.toml
log() { echo "slurm test: $*" >&2; }

if [ "$(id -u)" -ne 0 ]; then
  log "must run as root (it installs packages and runs the Slurm daemons as root)"
  exit 1
fi

# --- packages --------------------------------------------------------------------------
missing=()
command -v slurmctld >/dev/null 2>&1 || missing+=(slurm-wlm)
command -v munged >/dev/null 2>&1 || missing+=(munge)
if [ ${#missing[@]} -gt 0 ]; then
  log "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# --- the binary ------------------------------------------------------------------------
cargo build --release --bin geokeep
geokeep=${CARGO_TARGET_DIR:-$root/target}/release/geokeep
geokeep=$(cd "$(dirname "$geokeep")" && pwd)/geokeep

# --- daemons of an earlier, interrupted run ----------------------------------------------
stop_recorded() {
  [ -f "$work/pids" ] || return 0
  while read -r name pid; do
    # Only a process that is still that daemon (pids are reused).
    if [ -r "/proc/$pid/cmdline" ] && tr '\0' ' ' <"/proc/$pid/cmdline" | grep -q "$name"; then
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do [ -d "/proc/$pid" ] || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
    fi
  done <"$work/pids"
  rm -f "$work/pids"
}
stop_recorded
rm -rf "$work"
mkdir -p "$work"/{munge,state,spool,log,jobs}
chmod 711 "$work/munge"
pids=()
cleanup() {
  local status=$?
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill "${pids[i]}" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -f "$work/pids"
  if [ $status -ne 0 ]; then
    for f in "$work"/log/* "$work"/jobs/*.out; do
      [ -f "$f" ] && { echo "--- $f" >&2; tail -n 30 "$f" >&2; }
    done
  fi
  exit $status
}
trap cleanup EXIT
trap 'exit 130' INT TERM
start() { # name, command...
  local name=$1
  shift
  "$@" >"$work/log/$name.out" 2>&1 &
  pids+=($!)
  echo "$name $!" >>"$work/pids"
}

# --- munge -------------------------------------------------------------------------------
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
socket=$work/munge/munge.socket
start munged munged --foreground --force --socket="$socket" --key-file="$work/munge/munge.key" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/log/munged.log" \
  --seed-file="$work/munge/munged.seed"
for _ in $(seq 100); do [ -S "$socket" ] && break; sleep 0.1; done
[ -S "$socket" ] || { log "munged did not start"; exit 1; }

# --- slurm.conf ----------------------------------------------------------------------------
host=$(hostname -s)
node=$(slurmd -C | head -n 1)
export SLURM_CONF=$work/slurm.conf
cat >"$SLURM_CONF" <<CONF
ClusterName=geokeep-test
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CryptoType=crypto/munge
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
$node
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF

start slurmctld slurmctld -D -i -f "$SLURM_CONF"
start slurmd slurmd -D -f "$SLURM_CONF"
for _ in $(seq 120); do
  state=$(sinfo -h -o %T 2>/dev/null | head -n 1 || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "${state:-}" = idle ] || { log "the node did not come up (state: ${state:-none})"; exit 1; }
log "single-node cluster up on $host ($node)"

# --- the grid on Slurm, and locally ----------------------------------------------------------
cd "$work/jobs"
export GEOKEEP=$geokeep
array=$(sbatch --parsable --wait --array=1-4 "$root/scripts/slurm/grid.sbatch" "$spec" "$work/slurm")
array=${array%%;*}
log "job array $array finished"
sbatch --parsable --wait --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  "$root/scripts/slurm/grid.sbatch" "$spec" "$work/slurm" >/dev/null
log "merge job finished"
for k in 1 2 3 4; do
  grep -l "(shard $k/4)" "$work"/jobs/geokeep-grid-*.out >/dev/null \
    || { log "no task ran shard $k/4"; exit 1; }
done
"$geokeep" grid run "$spec" --out "$work/local" --jobs 2 2>"$work/log/local.log"

# grid.csv without the clocked columns (no field of this grid is quoted).
deterministic() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) keep[i] = ($i !~ /^(solve_median_us|solve_p99_us|solve_max_us|wall_time_s)$/) }
           { out = ""; for (i = 1; i <= NF; i++) if (keep[i]) out = out $i ","; print out }' "$1"
}
rows=$(($(wc -l <"$work/slurm/grid.csv") - 1))
[ "$rows" -ge 8 ] || { log "grid.csv has $rows rows"; exit 1; }
if ! diff <(deterministic "$work/slurm/grid.csv") <(deterministic "$work/local/grid.csv"); then
  log "the Slurm grid.csv differs from the local one"
  exit 1
fi
log "passed: $rows cells on a 4-task array, grid.csv equal to the local run's"
