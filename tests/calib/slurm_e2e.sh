#!/bin/bash
# End-to-end test of `dem-sweep emit-slurm` on a real single-node SLURM (../shared/slurm-local.md): starts munged,
# slurmctld and slurmd on a scratch config, plans a 4-row sweep with the fake solver, submits the array job,
# waits (bounded), collects and checks every row is ok. Installs nothing: exits 77 (CTest SKIP_RETURN_CODE) when
# the SLURM/munge programs are absent or it is not run as root. Daemons are stopped by their pid files on exit.
# Usage: slurm_e2e.sh DEM_SWEEP FAKE_DEM_RUN SCRATCH_DIR
set -u
DEM_SWEEP=$1 FAKE=$2 D=$3
WAIT_S=${SLURM_E2E_WAIT_S:-120}

for exe in sbatch squeue sinfo slurmctld slurmd munged; do
  if ! command -v "$exe" >/dev/null 2>&1; then
    echo "SKIP: $exe not found (apt-get install -y --no-install-recommends slurm-wlm munge)"; exit 77
  fi
done
if [ "$(id -u)" != 0 ]; then echo "SKIP: needs root to run slurmctld/slurmd as SlurmUser=root"; exit 77; fi

rm -rf "$D"; mkdir -p "$D/state" "$D/spool" "$D/munge"
fail() { echo "FAIL: $*"; for f in "$D"/*.log; do echo "--- $f"; tail -n 20 "$f"; done; exit 1; }
stop() {
  for p in slurmd slurmctld munged; do
    [ -s "$D/$p.pid" ] && kill "$(cat "$D/$p.pid")" 2>/dev/null
  done
  return 0
}
trap stop EXIT

# munged on a private socket and key, so nothing under /etc is touched and a system munged is not disturbed.
dd if=/dev/urandom bs=1 count=1024 of="$D/munge/munge.key" status=none
chmod 700 "$D/munge"; chmod 400 "$D/munge/munge.key"
munged --force --key-file="$D/munge/munge.key" --socket="$D/munge/munge.sock" --pid-file="$D/munged.pid" \
  --log-file="$D/munged.log" --seed-file="$D/munge/munge.seed" || fail "munged did not start"

HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(( $(free -m | awk '/^Mem:/ {print $2}') * 9 / 10 ))
PORT=$(( 20000 + ($$ % 20000) ))  # private ports: another test's cluster may be running on this machine
cat > "$D/slurm.conf" <<CONF
ClusterName=ddtest$$
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
AuthInfo=socket=$D/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$D/slurm.conf
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed)' && break
  sleep 0.5
done
sinfo -h -o %T | grep -qE '^(idle|mixed)' || fail "node not idle after 30 s: $(sinfo 2>&1)"

# A 4-row sweep with the fake solver (tests/calib/fake_dem_run.cpp).
echo "" > "$D/base.toml"
cat > "$D/design.toml" <<TOML
base_case = "base.toml"
openings = [0.12, 0.15]
[[axis]]
key = "contact.friction_pp"
values = [0.3, 0.6]
TOML
"$DEM_SWEEP" plan "$D/design.toml" --out "$D/sweep" >/dev/null || fail "plan"
"$DEM_SWEEP" emit-slurm "$D/sweep" -T 1 --max-parallel 2 --solver "$FAKE" --time 00:05:00 >/dev/null || fail "emit-slurm"
JOB=$(sbatch --parsable "$D/sweep/sweep.sbatch") || fail "sbatch"
JOB=${JOB%%;*}
for _ in $(seq $((WAIT_S * 2))); do
  [ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] || fail "job $JOB still queued/running after $WAIT_S s: $(squeue 2>&1)"

"$DEM_SWEEP" collect "$D/sweep" >/dev/null || fail "collect"
ROWS=$(tail -n +2 "$D/sweep/results.csv" | wc -l)
OK=$(tail -n +2 "$D/sweep/results.csv" | awk -F, '$2 == "ok"' | wc -l)
[ "$ROWS" = 4 ] || fail "results.csv has $ROWS rows, expected 4"
[ "$OK" = 4 ] || fail "$OK of 4 rows ok: $(cat "$D/sweep/results.csv")"
N_LOGS=$(ls "$D/sweep/logs"/slurm-"$JOB"_*.out 2>/dev/null | wc -l)
[ "$N_LOGS" = 4 ] || fail "expected 4 array task logs, found $N_LOGS"
echo "PASS: job $JOB ran 4 array tasks on $HOST; 4/4 rows ok"
