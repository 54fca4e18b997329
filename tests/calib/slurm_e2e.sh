#!/bin/bash
# End-to-end test of `dem-sweep emit-slurm` on a real single-node SLURM (../shared/slurm-local.md): starts munged,
# slurmctld and slurmd on a scratch config, then
#  1. plans a 4-row sweep with the fake solver, submits the array job, waits (bounded), collects and checks every
#     row is ok;
#  2. plans a 2-row sweep of a shortened data/cases/diagnose.toml with the real solver (dem-run), runs it as an
#     array job and with the local pool (`dem-sweep run`), and checks that both give the same results table:
#     a run's numbers depend on its case, seed and thread count only, not on where it ran.
# Installs nothing: exits 77 (CTest SKIP_RETURN_CODE) when the SLURM/munge programs are absent or it is not run as
# root. Daemons are stopped by their pid files on exit.
# Usage: slurm_e2e.sh DEM_SWEEP FAKE_DEM_RUN SCRATCH_DIR [DEM_RUN CASE_DIR]
set -u
DEM_SWEEP=$1 FAKE=$2 D=$3 DEM_RUN=${4:-} CASES=${5:-}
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
submit_and_wait() {  # SWEEP_DIR: submits its sweep.sbatch, waits (bounded) until the job has left the queue
  JOB=$(sbatch --parsable "$1/sweep.sbatch") || fail "sbatch $1"
  JOB=${JOB%%;*}
  for _ in $(seq $((WAIT_S * 2))); do
    [ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] && break
    sleep 0.5
  done
  [ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] || fail "job $JOB still queued/running after $WAIT_S s: $(squeue 2>&1)"
}
submit_and_wait "$D/sweep"

"$DEM_SWEEP" collect "$D/sweep" >/dev/null || fail "collect"
ROWS=$(tail -n +2 "$D/sweep/results.csv" | wc -l)
OK=$(tail -n +2 "$D/sweep/results.csv" | awk -F, '$2 == "ok"' | wc -l)
[ "$ROWS" = 4 ] || fail "results.csv has $ROWS rows, expected 4"
[ "$OK" = 4 ] || fail "$OK of 4 rows ok: $(cat "$D/sweep/results.csv")"
N_LOGS=$(ls "$D/sweep/logs"/slurm-"$JOB"_*.out 2>/dev/null | wc -l)
[ "$N_LOGS" = 4 ] || fail "expected 4 array task logs, found $N_LOGS"
echo "fake solver: job $JOB ran 4 array tasks on $HOST; 4/4 rows ok"
[ -n "$DEM_RUN" ] || { echo "PASS (fake solver only: no DEM_RUN given)"; exit 0; }

# 2. The real solver: data/cases/diagnose.toml (880 spheres) without cohesion, with a short settling and 0.15 s of
# flow, 2 rows.
sed -e 's/^settle_max_time_s = .*/settle_max_time_s = 0.25/' -e 's/^flow_time_s = .*/flow_time_s = 0.15/' \
  -e 's/^ced_j_m3 = .*/ced_j_m3 = 0.0/' \
  -e 's/^snapshot_times_s = .*/snapshot_times_s = []/' "$CASES/diagnose.toml" > "$D/real_case.toml"
grep -q '^flow_time_s = 0.15' "$D/real_case.toml" && grep -q '^ced_j_m3 = 0.0' "$D/real_case.toml" ||
  fail "could not shorten $CASES/diagnose.toml"
cat > "$D/real_design.toml" <<TOML
base_case = "real_case.toml"
openings = [0.06]
[[axis]]
key = "contact.friction_pp"
values = [0.3, 0.6]
TOML
for where in slurm local; do
  "$DEM_SWEEP" plan "$D/real_design.toml" --out "$D/real_$where" >/dev/null || fail "plan (real solver)"
done
"$DEM_SWEEP" emit-slurm "$D/real_slurm" -T 1 --max-parallel 2 --solver "$DEM_RUN" --time 00:05:00 >/dev/null ||
  fail "emit-slurm (real solver)"
submit_and_wait "$D/real_slurm"
"$DEM_SWEEP" run "$D/real_local" -P 2 -T 1 --quiet --solver "$DEM_RUN" >/dev/null || fail "local run (real solver)"
for where in slurm local; do
  "$DEM_SWEEP" collect "$D/real_$where" >/dev/null || fail "collect real_$where"
done
N_LOGS=$(ls "$D/real_slurm/logs"/slurm-"$JOB"_*.out 2>/dev/null | wc -l)
[ "$N_LOGS" = 2 ] || fail "expected 2 array task logs of the real solver, found $N_LOGS"
OK=$(tail -n +2 "$D/real_slurm/results.csv" | awk -F, '$2 == "ok"' | wc -l)
[ "$OK" = 2 ] || fail "$OK of 2 real-solver rows ok: $(cat "$D/real_slurm/results.csv")"
# Without cohesion every row flows through the 60 mm slot, and loses a finite mass below the 0.5 kg or so that
# the upper box holds.
awk -F, 'NR == 1 { for (c = 1; c <= NF; ++c) col[$c] = c; next }
         { m = $col["mass_loss_kg"]; s = $col["flow_state"]
           if (!(m > 0 && m < 0.6) || s != "flow") { print "row " NR - 1 ": " s ", mass_loss_kg = " m; bad = 1 } }
         END { exit bad }' "$D/real_slurm/results.csv" || fail "real-solver rows: $(cat "$D/real_slurm/results.csv")"
cmp -s "$D/real_slurm/results.csv" "$D/real_local/results.csv" ||
  fail "SLURM and local results differ: $(diff "$D/real_slurm/results.csv" "$D/real_local/results.csv")"
echo "PASS: job $JOB ran 2 real dem-run tasks on $HOST, results.csv identical to the local pool's"
