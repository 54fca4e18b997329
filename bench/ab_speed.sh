#!/usr/bin/env bash
# Speed of two builds of bench_solver against each other, interleaved in one invocation (A B A B ...), so that a
# busy or throttled machine slows both alike: the median particle-steps per second of each, and the ratio B / A.
#   bash bench/ab_speed.sh BUILD_A BUILD_B [ROUNDS] [bench_solver options]
# e.g. bash bench/ab_speed.sh build /tmp/build_new 5 --counts 20000 --threads 1 --steps 300 --reps 3
set -euo pipefail
[ $# -ge 2 ] || { sed -n 2,5p "$0" >&2; exit 2; }
a=$1/bench_solver b=$2/bench_solver rounds=${3:-5}
shift 3 || shift $#
for x in "$a" "$b"; do [ -x "$x" ] || { echo "ab_speed.sh: no $x (build the bench target)" >&2; exit 2; }; done
opts=("$@")
[ ${#opts[@]} -gt 0 ] || opts=(--counts 20000 --threads 1 --steps 300 --reps 3)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for ((i = 1; i <= rounds; i++)); do
  for side in A B; do
    bin=$a; [ $side = B ] && bin=$b
    "$bin" "${opts[@]}" --csv "$tmp/$side.$i.csv" > /dev/null
  done
done
/usr/bin/python3 - "$tmp" "$rounds" <<'PY'
import csv, statistics, sys, glob
tmp, rounds = sys.argv[1], int(sys.argv[2])
def load(side):
    out = {}
    for f in sorted(glob.glob(f"{tmp}/{side}.*.csv")):
        for r in csv.DictReader(open(f)):
            key = (r["particles"], r["threads"])
            out.setdefault(key, []).append(float(r["median_particle_steps_per_s"]))
    return out
A, B = load("A"), load("B")
print("%10s %8s %16s %16s %10s %s" % ("particles", "threads", "A median p-st/s", "B median p-st/s", "B / A",
                                      "per-round B/A"))
for key in sorted(A):
    ra = [b / a for a, b in zip(A[key], B[key])]
    print("%10s %8s %16.4g %16.4g %10.3f %s" % (key[0], key[1], statistics.median(A[key]), statistics.median(B[key]),
                                                statistics.median(ra), " ".join("%.3f" % x for x in ra)))
print(f"# {rounds} interleaved rounds")
PY
