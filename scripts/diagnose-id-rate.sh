#!/bin/bash
# Identification rate of the discrepancy loop (docs/diagnose.md "Identification rate"): for each seed, synthetic
# measurements with a hidden effect drawn from the seed, then dem-diagnose; also null data (no effect) and data
# with each out-of-family effect of the diagnosis file. Writes one line per call to WORK/id_rate.csv and prints the
# rates with their 95 % intervals (scripts/diagnose-rates.py summary). Runs outside CI: with the shipped files each
# call is 80-160 solver runs of data/cases/diagnose.toml.
#   scripts/diagnose-id-rate.sh [FIRST_SEED] [LAST_SEED] [NULL_SEEDS] [OOF_SEEDS]      (defaults 1 10 3 0)
# Hidden seeds FIRST..LAST; null seeds NULL_FIRST..NULL_FIRST+NULL_SEEDS-1; out-of-family seeds
# OOF_FIRST..OOF_FIRST+OOF_SEEDS-1 for every [[out_of_family]] entry.
# Env: BUILD (build), WORK (out/diagnose-id-rate), PROCS (nproc), SOLVER (dem-run), NULL_FIRST (1), OOF_FIRST (1),
#      CONFIG (data/diagnose/diagnose.toml; a file frozen by `diagnose-rates.py freeze` for a rate on fresh seeds),
#      BASE_DESIGN (data/diagnose/base_design.toml), OPENINGS (0.05,0.06,0.07).
# Resumable: finished runs are reused, so a stopped call continues where it was.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
first=${1:-1}; last=${2:-10}; nulls=${3:-3}; oofs=${4:-0}
bin=$(cd "${BUILD:-$here/build}" && pwd)
work=${WORK:-$here/out/diagnose-id-rate}
procs=${PROCS:-$(nproc)}
solver=${SOLVER:-$bin/dem-run}
cfg=$(realpath "${CONFIG:-$here/data/diagnose/diagnose.toml}")
design=$(realpath "${BASE_DESIGN:-$here/data/diagnose/base_design.toml}")
openings=${OPENINGS:-0.05,0.06,0.07}
mkdir -p "$work"
echo "base sweep: $work/base"
"$bin/dem-sweep" plan "$design" --out "$work/base" > /dev/null
"$bin/dem-sweep" run "$work/base" -P "$procs" --quiet --solver "$solver" > /dev/null
"$bin/dem-sweep" collect "$work/base" --band-width 0.5 > /dev/null
table=$work/id_rate.csv
echo "kind,seed,hidden,strength,named,finding,gain_pct,base_error,best_penalised,confirmed_base,confirmed_best,best,seconds,report" > "$table"
one() {  # kind seed [flag...]: kind is hidden, null or oof:NAME
  local kind=$1 seed=$2 out=$work/${1//:/-}-$2 t0=$SECONDS
  shift 2
  "$bin/dem-diagnose" synth "$cfg" --seed "$seed" --openings "$openings" --out "$out/synth" -P "$procs" --quiet \
    --solver "$solver" "$@" > /dev/null
  "$bin/dem-diagnose" run "$cfg" --measurements "$out/synth/measured.toml" --base-sweep "$work/base" \
    --out "$out/diag" -P "$procs" --quiet --solver "$solver" > /dev/null
  python3 - "$out" "$kind" "$seed" $((SECONDS - t0)) >> "$table" <<'PY'
import json, math, re, sys
out, kind, seed, secs = sys.argv[1:]
r = json.load(open(out + "/diag/report.json"))
t = open(out + "/synth/truth.toml").read()
hidden = re.search(r'^candidate = "([^"]*)"', t, re.M).group(1)
m = re.search(r'^strength = (\S+)', t, re.M)
best = next((c for c in r["candidates"] if c["name"] == r["best_candidate"]), None)
f = lambda v: "%.2f" % v if v is not None else "nan"
print(",".join(str(x) for x in [kind, seed, hidden, m.group(1) if m else "", r["named_cause"], r["finding"],
      "%.0f" % r["gain_pct"], f(r["base"]["heldout_error"]), f(best["penalised_error"] if best else None),
      f(r["base"]["confirmed_error"]), f(best["confirmed_error"] if best else None),
      best["name"] if best else "none", secs, out + "/diag/report.json"]))
PY
  tail -1 "$table"
}
for s in $(seq "$first" "$last"); do one hidden "$s"; done
null_first=${NULL_FIRST:-1}
for s in $(seq "$null_first" $((null_first + nulls - 1))); do one null "$s" --null; done
oof_first=${OOF_FIRST:-1}
if [ "$oofs" -gt 0 ]; then
  names=$(python3 -c 'import sys, tomllib; print(" ".join(e["name"] for e in tomllib.load(open(sys.argv[1], "rb")).get("out_of_family", [])))' "$cfg")
  for name in $names; do
    for s in $(seq "$oof_first" $((oof_first + oofs - 1))); do one "oof:$name" "$s" --out-of-family "$name"; done
  done
fi
python3 "$here/scripts/diagnose-rates.py" summary "$table"
