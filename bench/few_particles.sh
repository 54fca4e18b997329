#!/usr/bin/env bash
# Few-particle scenarios in both solvers from one packing (docs/liggghts.md, "Agreement in the cohesive regime"):
# with a handful of particles nothing is chaotic, so the two trajectories must agree particle by particle. Each
# scenario is a packing written as a LIGGGHTS dump (ids, positions, radii in our frame), turned into
# fill.packing_file by dem-import-liggghts --packing-out, run in dem-run and in the exported deck, and compared at
# every snapshot: the largest distance between the same particle in the two solvers, mm, for each of our rolling
# histories (contact.rolling_history).
# Scenarios (bench/cases/agree50.toml, radius 3 mm, CED 1e5 J/m3): "drop" (particles on the flaps fall through the
# slot onto the lower floor, a cohesive pair among them), "walls" (particles pressed 20 um into the front and back
# walls above the slot, on the slot's edge and next to it), each at AED 1e5, 3e5 and 1e6 J/m3.
# Usage: bash bench/few_particles.sh   (env: OUT, BUILD; needs liggghts and python3-h5py)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
OUT=${OUT:-/tmp/dd_few_particles}
CASE=$ROOT/bench/cases/agree50.toml
mkdir -p "$OUT"
command -v liggghts > /dev/null || { echo "LIGGGHTS not found: bash scripts/setup-bench.sh" >&2; exit 2; }

dump() {  # name, then "id x y z" lines (m); radius 3 mm
  local f="$OUT/$1.dump"; shift
  { printf 'ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n' "$#"
    printf -- '-0.2 0.2\n-0.1 0.1\n-0.3 0.3\nITEM: ATOMS id type x y z radius\n'
    for p in "$@"; do set -- $p; echo "$1 1 $2 $3 $4 0.003"; done; } > "$f"
}
dump drop "1 0.0 0.0 0.004" "2 0.05 -0.0115 0.0035" "3 -0.03 0.0 0.03" "4 0.01 0.006 0.02" "5 0.011 0.006 0.0275"
dump walls "1 -0.01 -0.01202 0.003" "2 0.01 0.01202 0.003" "3 0.025 0.0 0.003" "4 -0.0235 0.0 0.003" \
  "5 0.0 0.0 0.003"

printf '%-6s %-8s %-17s %-22s %s\n' scenario AED "ours: history" "largest distance mm" "at snapshot"
for sc in drop walls; do
  "$BUILD/dem-import-liggghts" --case "$CASE" --dump "$OUT/$sc.dump" --packing-out "$OUT/$sc.h5" > /dev/null
  for aed in 1e5 3e5 1e6; do
    d="$OUT/${sc}_$aed"; rm -rf "$d"
    S=(--set "fill.packing_file=\"$OUT/$sc.h5\"" --set fill.settle_min_time_s=0 --set fill.settle_max_time_s=0.3
       --set fill.settle_ke_per_mass_j_kg=0 --set time.flow_time_s=0.5 --set "output.snapshot_times_s=[0.02,0.05,0.1,0.2]"
       --set stop.when_discharged=false --set contact.ced_j_m3=1e5 --set walls.aed_j_m3=$aed)
    "$BUILD/dem-run" "$CASE" "${S[@]}" --export-liggghts "$d" > /dev/null
    (cd "$d" && mpirun --allow-run-as-root -np 1 liggghts -in in.drawdown > screen.txt 2>&1)
    "$BUILD/dem-import-liggghts" --dir "$d" --out "$d/liggghts.h5" > /dev/null
    for h in rotation torque_projected torque_liggghts; do
      "$BUILD/dem-run" "$CASE" "${S[@]}" --set contact.rolling_history=$h --threads 1 --quiet --out "$d/ours_$h.h5" \
        > /dev/null
      /usr/bin/python3 "$ROOT/bench/few_particles.py" "$d/ours_$h.h5" "$d/liggghts.h5" "$sc" "$aed" "$h"
    done
  done
done
