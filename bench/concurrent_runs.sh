#!/usr/bin/env bash
# What the machine itself takes from a second busy core (bench/results/liggghts-side-by-side-history.md, round of
# 2026-12-14 09:40): the speed case of side_by_side.sh at 1 thread alone, then two independent 1-thread copies at
# once (nothing shared but the machine), then at 2 threads, each round within seconds. The slower copy's time bounds
# what a lockstep 2-thread run can reach: efficiency <= alone / slower copy. Prints each round and the medians.
# Usage: bash bench/concurrent_runs.sh   (env: CASES, REPS, OUT, BUILD; OMP_WAIT_POLICY as for side_by_side.sh)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
OUT=${OUT:-/tmp/dd_concurrent_runs}
REPS=${REPS:-5}
[[ "$REPS" =~ ^[1-9][0-9]*$ ]] || { echo "REPS=$REPS: a whole number of rounds >= 1"; exit 2; }
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-ACTIVE}
source "$ROOT/bench/speed_case.sh"
mkdir -p "$OUT"
[ -x "$BUILD/dem-run" ] || { echo "build first: cmake -S . -B build && make -C build -j2"; exit 2; }
[ "$(nproc)" -ge 2 ] || { echo "needs 2 CPUs, this machine has $(nproc)"; exit 2; }
echo "# concurrent_runs: $(date -u +%FT%TZ) on $(nproc) cores, OMP_WAIT_POLICY=$OMP_WAIT_POLICY, $REPS rounds"

loop_s() { sed -n 's/.*(loop \([0-9.]*\) s).*/\1/p' "$1"; }  # dem-run's summary line
for case in ${CASES:-small medium10k}; do
  speed_case "$case"
  cf=$SPEED_CF; SETS=("${SPEED_SETS[@]}")
  run() {  # threads tag
    "$BUILD/dem-run" "$cf" "${SETS[@]}" --threads "$1" --quiet --out "$OUT/${case}_$2.h5" > "$OUT/$2.txt" 2>&1
  }
  echo; echo "## $case: loop seconds"
  echo -n "| round | 1 thread alone | two 1-thread copies at once | slower copy / alone | bound: alone / slower copy "
  echo "| 2 threads | 2-thread efficiency |"
  echo "|---|---|---|---|---|---|---|"
  rows=()
  for r in $(seq "$REPS"); do
    run 1 alone
    run 1 copy_a & pid=$!
    run 1 copy_b
    wait "$pid"
    run 2 two
    a=$(loop_s "$OUT/alone.txt"); ca=$(loop_s "$OUT/copy_a.txt"); cb=$(loop_s "$OUT/copy_b.txt")
    t2=$(loop_s "$OUT/two.txt")
    [ -n "$a" ] && [ -n "$ca" ] && [ -n "$cb" ] && [ -n "$t2" ] || { echo "a run failed: see $OUT/*.txt"; exit 1; }
    row=$(awk -v r="$r" -v a="$a" -v ca="$ca" -v cb="$cb" -v t2="$t2" 'BEGIN { s = (ca > cb ? ca : cb);
      printf "%d %.2f %.2f %.2f %.3f %.3f %.2f %.3f", r, a, ca, cb, s / a, a / s, t2, a / (2 * t2) }')
    rows+=("$row")
    echo "$row" | awk '{printf "| %d | %.2f | %.2f / %.2f | %.3f | %.3f | %.2f | %.3f |\n",
                              $1, $2, $3, $4, $5, $6, $7, $8}'
  done
  printf '%s\n' "${rows[@]}" | /usr/bin/python3 -c '
import statistics as st, sys
rows = [list(map(float, l.split())) for l in sys.stdin if l.strip()]
col = lambda k: [r[k] for r in rows]
med = lambda k: "%.3f (%.3f-%.3f)" % (st.median(col(k)), min(col(k)), max(col(k)))
print("\nmedians (range): slower copy / alone %s; bound %s; 2-thread efficiency %s" % (med(4), med(5), med(7)))'
done
