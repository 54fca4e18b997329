#!/usr/bin/env bash
# Agreement matrix with LIGGGHTS 3.8 in the cohesive regime (docs/liggghts.md, "Agreement in the cohesive
# regime"): bench/cases/agree50.toml (about 2,950 spheres, 50 mm slot) over CED x AED, both solvers from the same
# jittered lattice (the export), ours once per variant (rolling histories and the one-at-a-time modelling
# switches below), SEEDS seeds per point, JOBS runs at once (each on 1 thread / 1 rank).
#
# Resumable: every finished run is one row file under $OUT/rows, written whole and renamed; a rerun skips it.
# Usage:
#   bash bench/agreement_matrix.sh            # run what is missing, then print the tables
#   bash bench/agreement_matrix.sh summary    # tables from the rows so far; writes RESULTS and its _summary.txt
# env: OUT (default /tmp/dd_agreement), SEEDS ("1 2 ... 8"), CEDS ("1e5 3e5"), AED_FACTORS ("0 1 3"),
#      VARIANTS (names of the table below; default "liggghts rotation torque_projected torque_liggghts"),
#      JOBS (2), RESULTS (bench/results/agreement_matrix.csv), BUILD (build/), CASE (bench/cases/agree50.toml), FLOW_S (the case's flow time), COMMIT (of BUILD)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
OUT=${OUT:-/tmp/dd_agreement}
CASE=${CASE:-$ROOT/bench/cases/agree50.toml}
SEEDS=${SEEDS:-"1 2 3 4 5 6 7 8"}
CEDS=${CEDS:-"1e5 3e5"}
AED_FACTORS=${AED_FACTORS:-"0 1 3"}
VARIANTS=${VARIANTS:-"liggghts rotation torque_projected torque_liggghts"}
JOBS=${JOBS:-2}
# The committed table (rows with provenance); `summary` rewrites it from $OUT/rows, `run` resumes from it.
RESULTS=${RESULTS:-$ROOT/bench/results/agreement_matrix.csv}
LIGGGHTS=${LIGGGHTS:-$(command -v liggghts || true)}
PY=/usr/bin/python3
# The commit the binaries in BUILD were built from (recorded in every row).
COMMIT=${COMMIT:-$(git -C "$ROOT" rev-parse --short HEAD)}

# Our variants: the three rolling memories, and one further modelling difference each on top of the default
# (torque_projected) memory (docs/liggghts.md, "What cannot be identical").
variant_sets() {
  case "$1" in
    rotation) echo "--set contact.rolling_history=rotation" ;;
    torque_projected) echo "--set contact.rolling_history=torque_projected" ;;
    torque_liggghts) echo "--set contact.rolling_history=torque_liggghts" ;;
    reduce) echo "--set contact.rolling_history=torque_projected --set contact.cohesion_reduces_limits=true" ;;
    rebuild) echo "--set contact.rolling_history=torque_projected --set contact.pair_memory_clearing=rebuild" ;;
    wallreset) echo "--set contact.rolling_history=torque_projected --set contact.wall_memory_reset_at_opening=true" ;;
    liggghts_memory) echo "--set contact.rolling_history=torque_projected --set contact.pair_memory_clearing=rebuild" \
                          "--set contact.wall_memory_reset_at_opening=true" ;;
    *) echo "unknown variant '$1' (allowed: liggghts rotation torque_projected torque_liggghts reduce rebuild" \
            "wallreset liggghts_memory)" >&2
       return 2 ;;
  esac
}

point_sets() {  # ced aed_factor -> the --set options of a matrix point
  local aed
  aed=$($PY -c "print('%g' % ($1 * $2))")
  echo "--set contact.ced_j_m3=$1 --set walls.aed_j_m3=$aed"
}

row_of() {  # run file, point, variant, seed, wall seconds, cpu seconds -> one CSV row
  $PY "$ROOT/bench/agreement_matrix.py" row "$1" "$2" "$3" "$4" "$5" "$6" "$COMMIT" "$(basename "$CASE")"
}

run_job() {  # ced aed_factor variant seed
  local ced=$1 fac=$2 var=$3 seed=$4
  local point="ced${ced}_aed${fac}x" key="ced${ced}_aed${fac}x_${var}_s${seed}"
  local row="$OUT/rows/$key.csv"
  [ -f "$row" ] && return 0
  local sets
  sets="$(point_sets "$ced" "$fac") --set run.seed=$seed ${FLOW_S:+--set time.flow_time_s=$FLOW_S}"
  local t0 t1 h5="$OUT/runs/$key.h5"
  t0=$(date +%s.%N)
  if [ "$var" = liggghts ]; then
    local d="$OUT/decks/$key"
    rm -rf "$d"
    # shellcheck disable=SC2086
    "$BUILD/dem-run" "$CASE" $sets --export-liggghts "$d" > /dev/null || return 1
    (cd "$d" && /usr/bin/time -f "%U %S" -o "$OUT/rows/$key.cpu" mpirun --allow-run-as-root \
       --mca mpi_yield_when_idle 1 -np 1 "$LIGGGHTS" -in in.drawdown > screen.txt 2>&1) ||
      { echo "LIGGGHTS failed in $d:"; tail -5 "$d/screen.txt"; return 1; }
    t1=$(date +%s.%N)
    "$BUILD/dem-import-liggghts" --dir "$d" --out "$h5.tmp" --ranks 1 \
      --wall-time "$($PY -c "print($t1 - $t0)")" > /dev/null || return 1
    rm -f "$d"/*.dump  # the run file holds what the tables need
  else
    local vs
    vs=$(variant_sets "$var")
    # shellcheck disable=SC2086
    /usr/bin/time -f "%U %S" -o "$OUT/rows/$key.cpu" \
      "$BUILD/dem-run" "$CASE" $sets $vs --threads 1 --quiet --out "$h5.tmp" > /dev/null || return 1
    t1=$(date +%s.%N)
  fi
  mv "$h5.tmp" "$h5" || return 1
  # CPU seconds (user + system) besides the wall time: the cost of a run even when the machine is shared.
  local cpu
  cpu=$(awk '{printf "%.1f", $1 + $2}' "$OUT/rows/$key.cpu")
  rm -f "$OUT/rows/$key.cpu"
  row_of "$h5" "$point" "$var" "$seed" "$($PY -c "print(round($t1 - $t0, 1))")" "$cpu" > "$row.tmp" &&
    [ -s "$row.tmp" ] || { echo "no row for $key" >&2; rm -f "$row.tmp"; return 1; }
  mv "$row.tmp" "$row"
  echo "$(date -u +%H:%M:%S) done $key ($(cut -d, -f8,9 "$row"))"
}

if [ "${1:-run}" = job ]; then shift; run_job "$@"; exit; fi

if [ "${1:-run}" = run ]; then
  [ -x "$BUILD/dem-run" ] || { echo "build first: bash scripts/setup.sh" >&2; exit 2; }
  if [[ " $VARIANTS " == *" liggghts "* ]] && [ -z "$LIGGGHTS" ]; then
    echo "LIGGGHTS not found: bash scripts/setup-bench.sh" >&2; exit 2
  fi
  for v in $VARIANTS; do [ "$v" = liggghts ] || variant_sets "$v" > /dev/null; done
  mkdir -p "$OUT/rows" "$OUT/runs" "$OUT/decks"
  # Rows already in the committed table count as done (a fresh machine resumes from what git holds).
  if [ -f "$RESULTS" ]; then
    tail -n +2 "$RESULTS" | while IFS= read -r line; do
      IFS=, read -r _ pt var sd _ <<< "$line"
      [ -f "$OUT/rows/${pt}_${var}_s$sd.csv" ] || echo "$line" > "$OUT/rows/${pt}_${var}_s$sd.csv"
    done
  fi
  export ROOT BUILD OUT CASE LIGGGHTS PY FLOW_S COMMIT
  export -f run_job variant_sets point_sets row_of
  list="$OUT/jobs.txt"; : > "$list"
  # Seeds outermost, so that every point has a few seeds early; LIGGGHTS first within a seed (the longest runs).
  for s in $SEEDS; do for c in $CEDS; do for f in $AED_FACTORS; do for v in $VARIANTS; do
    [ -f "$OUT/rows/ced${c}_aed${f}x_${v}_s$s.csv" ] || echo "$c $f $v $s" >> "$list"
  done; done; done; done
  echo "# agreement_matrix: $(date -u +%FT%TZ), $(wc -l < "$list") runs to do, $JOBS at once, out $OUT"
  export OMP_WAIT_POLICY=PASSIVE
  start=$(date +%s)
  xargs -P "$JOBS" -L 1 bash -c 'run_job "$@"' _ < "$list" || echo "# some runs failed (see above)"
  echo "# matrix runs took $(( $(date +%s) - start )) s of wall time"
fi
cat "$OUT"/rows/*.csv 2>/dev/null | $PY "$ROOT/bench/agreement_matrix.py" upgrade | sort -t, -k2,2 -k3,3 -k4,4n > "$OUT/matrix.body" || true
{ $PY "$ROOT/bench/agreement_matrix.py" header; cat "$OUT/matrix.body"; } > "$OUT/matrix.csv"
mkdir -p "$(dirname "$RESULTS")"
cp "$OUT/matrix.csv" "$RESULTS.tmp" && mv "$RESULTS.tmp" "$RESULTS"
$PY "$ROOT/bench/agreement_matrix.py" summary "$RESULTS" | tee "${RESULTS%.csv}_summary.txt"
