#!/usr/bin/env bash
# Side by side with LIGGGHTS 3.8 (docs/liggghts.md): agreement (mass loss, flow/arching, AOR when dem-angles
# exists) over seeds and two openings, rotational energy of a settled cohesive bed, speed at 1 and 2
# threads/ranks, and the growth table of bench_solver. Needs Debian's liggghts, python3-h5py, python3-numpy,
# python3-matplotlib (bench only). Usage: bash bench/side_by_side.sh   (env: SECTIONS, SEEDS, REPS, OUT, BUILD, BIND)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
OUT=${OUT:-/tmp/dd_side_by_side}
SECTIONS=${SECTIONS:-"agree energy speed growth"}
SEEDS=${SEEDS:-"1 2 3"}
REPS=${REPS:-3}
PY=/usr/bin/python3
HELP="$PY $ROOT/bench/side_by_side.py"
source "$ROOT/bench/speed_case.sh"
LIGGGHTS=${LIGGGHTS:-$(command -v liggghts || true)}
SMALL=$ROOT/data/cases/small.toml
mkdir -p "$OUT"
for exe in dem-run bench_cpu_speed; do
  [ -x "$BUILD/$exe" ] || { echo "build first ($exe missing): cmake -S . -B build && make -C build -j2"; exit 2; }
done
[ -n "$LIGGGHTS" ] || { echo "LIGGGHTS not found: apt-get install -y liggghts"; exit 2; }
echo "# side_by_side: $(date -u +%FT%TZ) on $(nproc) cores; timings are noisy on a shared machine (medians)"

# Fixed opening time and fixed flow time in both solvers: a LIGGGHTS deck has neither a KE criterion for the
# opening (a threshold of 0 never holds, so ours opens at settle_max too; any positive one holds at once for a
# saved packing, which starts at rest) nor an end-of-discharge stop.
FIXED=(--set fill.settle_ke_per_mass_j_kg=0 --set stop.when_discharged=false)

# On a shared machine busy-waiting threads/ranks lose their time slices: both solvers yield when idle
# (OMP_WAIT_POLICY=ACTIVE and YIELD=0 restore the defaults for a quiet machine).
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
YIELD=${YIELD:-1}
echo "# OMP_WAIT_POLICY=$OMP_WAIT_POLICY, Open MPI mpi_yield_when_idle=$YIELD"

run_liggghts() {  # dir ranks
  (cd "$1" && mpirun --allow-run-as-root --mca mpi_yield_when_idle "$YIELD" -np "$2" "$LIGGGHTS" -in in.drawdown \
     > screen.txt 2>&1) ||
    { echo "LIGGGHTS failed in $1:"; tail -5 "$1/screen.txt"; return 1; }
}

aor_of() {  # the AOR of a run file, mean of both flanks (dem-angles' per-opening line); - without dem-angles
  if [ -x "$BUILD/dem-angles" ]; then
    "$BUILD/dem-angles" "$1" 2>/dev/null | grep -oE 'AOR [-0-9.]+' | head -1 | awk '{print $2}' | grep . || echo -
  else echo -; fi
}

if [[ " $SECTIONS " == *" agree "* ]]; then
  echo; echo "## 1. Same answers: small.toml, seeds $SEEDS, flaps opened at 0.5 s in both"
  T="$OUT/agree.txt"; : > "$T"
  for cfg in "0.05 0" "0.03 7e5"; do
    set -- $cfg; slot=$1; ced=$2; name="slot${slot}_ced${ced}"
    for s in $SEEDS; do
      SETS=("${FIXED[@]}" --set run.seed=$s --set apparatus.slot_width_m=$slot --set contact.ced_j_m3=$ced)
      d="$OUT/agree_${name}_s$s"; rm -rf "$d"
      "$BUILD/dem-run" "$SMALL" "${SETS[@]}" --export-liggghts "$d" > /dev/null
      run_liggghts "$d" 1 &
      "$BUILD/dem-run" "$SMALL" "${SETS[@]}" --threads 1 --quiet --out "$OUT/ours_${name}_s$s.h5" > /dev/null
      wait
      "$BUILD/dem-import-liggghts" --dir "$d" --out "$OUT/liggghts_${name}_s$s.h5" > /dev/null
      echo "slot=${slot}m,CED=$ced ours $s $OUT/ours_${name}_s$s.h5 $(aor_of "$OUT/ours_${name}_s$s.h5")" >> "$T"
      echo "slot=${slot}m,CED=$ced liggghts $s $OUT/liggghts_${name}_s$s.h5 $(aor_of "$OUT/liggghts_${name}_s$s.h5")" >> "$T"
    done
  done
  $HELP agree "$T"
fi

if [[ " $SECTIONS " == *" energy "* ]]; then
  TE=${TE:-2.0}
  echo; echo "## 2. Energy: small.toml at CED 7e5, slot 0.03 m, flaps kept closed for $TE s (rotational KE, J)"
  E=(--set contact.ced_j_m3=7e5 --set apparatus.slot_width_m=0.03)
  d="$OUT/energy_liggghts"; rm -rf "$d"
  "$BUILD/dem-run" "$SMALL" "${E[@]}" --set fill.settle_max_time_s=$TE --set time.flow_time_s=0 \
    --set 'output.snapshot_times_s=[]' --set output.loadcell_interval_s=0.1 --export-liggghts "$d" > /dev/null
  run_liggghts "$d" 1 &
  for h in rotation torque_liggghts; do
    "$BUILD/settled_energy" "$SMALL" "$TE" 0.1 contact.ced_j_m3=7e5 apparatus.slot_width_m=0.03 \
      contact.rolling_history=\"$h\" > "$OUT/energy_ours_$h.txt" &
  done
  wait
  printf "%-8s %-14s %-14s %-14s %-16s %-16s\n" t_s LIGGGHTS ours_rotation ours_torque_lig "max|w| ours_rot" "max|w| ours_tlig"
  paste <(grep -v '^#' "$d/mass.txt" | awk '{print $1, $5}') <(grep -v '^#' "$OUT/energy_ours_rotation.txt") \
        <(grep -v '^#' "$OUT/energy_ours_torque_liggghts.txt") |
    awk '{printf "%-8.2f %-14.3e %-14.3e %-14.3e %-16.3g %-16.3g\n", $1, $2, $4, $8, $6, $10}'
fi

if [[ " $SECTIONS " == *" speed "* ]]; then
  echo; echo "## 3. Speed: settled packing -> 0.05 s closed + 0.15 s flow, identical start in both; medians of $REPS"
  T="$OUT/speed.txt"; : > "$T"
  for case in ${CASES:-small medium10k}; do
    speed_case "$case"
    cf=$SPEED_CF; SETS=("${SPEED_SETS[@]}")
    d="$OUT/speed_$case"; rm -rf "$d"
    "$BUILD/dem-run" "$cf" "${SETS[@]}" --export-liggghts "$d" > /dev/null
    steps=$(awk '/end_step/ {print $3}' "$d/liggghts_export.txt"); n=$(awk '/particle_count/ {print $3}' "$d/liggghts_export.txt")
    # The thread counts take turns within each repetition, so that a repetition's 1- and 2-thread runs are seconds
    # apart and the 2-thread efficiency compares like with like on a machine whose speed drifts over minutes.
    # Threads bound one per core from core 0, as mpirun binds LIGGGHTS's ranks (to core for 2 ranks or fewer): the two
    # vCPUs of the development VM differ in speed by up to 20 %, so an unbound 1-thread run would compare itself with
    # a LIGGGHTS rank on core 0 from either core (bench/results/liggghts-side-by-side-history.md, round of 2026-12-14
    # 11:45). BIND=0 leaves ours unbound.
    BIND_ENV=(OMP_PLACES=cores OMP_PROC_BIND=close); [ "${BIND:-1}" = 0 ] && BIND_ENV=()
    # Each vCPU of the development VM switches between two speeds about 1.4x apart on the solver (bench_cpu_speed),
    # so each run is preceded and followed by a speed check of every CPU (0.1 s): the table then tells even
    # repetitions from those in which a core was slow.
    cpu_now() { "$BUILD/bench_cpu_speed" --once | tr ' ' ','; }
    # And the one-way latency of a cache line between the two vCPUs (50-105 or about 250 ns there, as the host
    # places them; small's 2-thread efficiency follows it: bench/results/liggghts-side-by-side-history.md, round of
    # 2026-12-14 16:30).
    lat_now() { "$BUILD/bench_cpu_speed" --once-latency; }
    for r in $(seq "$REPS"); do
      for t in 1 2; do
        before=$(cpu_now); lat_before=$(lat_now)
        env "${BIND_ENV[@]}" "$BUILD/dem-run" "$cf" "${SETS[@]}" --threads $t --quiet \
          --out "$OUT/speed_ours_${case}_${t}_$r.h5" > /dev/null
        echo "$case ours $t $OUT/speed_ours_${case}_${t}_$r.h5 $r cpu:$before:$(cpu_now) lat:$lat_before:$(lat_now)" \
          >> "$T"
        echo "$case ours $t $($HELP summary "$OUT/speed_ours_${case}_${t}_$r.h5" | tr -d "{}',")" >&2
        before=$(cpu_now); lat_before=$(lat_now)
        run_liggghts "$d" $t
        echo "$case liggghts $t wall:$($HELP looptime "$d/log.liggghts"):$n:$steps $r cpu:$before:$(cpu_now)" \
          "lat:$lat_before:$(lat_now)" >> "$T"
      done
    done
  done
  $HELP speed "$T"
fi

if [[ " $SECTIONS " == *" growth "* ]]; then
  echo; echo "## 4. Growth: bench_solver, 1,000-100,000 particles, 1 and 2 threads"
  "$BUILD/bench_solver" --counts ${COUNTS:-1000,3000,10000,30000,100000} --threads 1,2 --steps ${STEPS:-300} \
    --reps ${GREPS:-3} --settle-s ${SETTLE_S:-0.06} --csv "$OUT/growth.csv"
  $HELP plot "$OUT/growth.csv" "$OUT/growth.png" && echo "plot: $OUT/growth.png"
fi
