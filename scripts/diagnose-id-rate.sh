#!/bin/bash
# Identification rate of the discrepancy loop (docs/diagnose.md "Identification rate"): for each seed, synthetic
# measurements with a hidden effect drawn from the seed, then dem-diagnose; also null data (no effect). Prints one
# line per seed and the rates. Runs outside CI: each seed is 80-160 solver runs of data/cases/diagnose.toml.
#   scripts/diagnose-id-rate.sh [FIRST_SEED] [LAST_SEED] [NULL_SEEDS]      (defaults 1 10 3)
# Env: BUILD (default build), WORK (default out/diagnose-id-rate), PROCS (default nproc), SOLVER (dem-run),
#      NULL_FIRST (first null seed, default 1: the null seeds are NULL_FIRST .. NULL_FIRST + NULL_SEEDS - 1).
# Resumable: finished runs are reused, so a stopped call continues where it was.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
first=${1:-1}; last=${2:-10}; nulls=${3:-3}
bin=$(cd "${BUILD:-$here/build}" && pwd)
work=${WORK:-$here/out/diagnose-id-rate}
procs=${PROCS:-$(nproc)}
solver=${SOLVER:-$bin/dem-run}
cfg=$here/data/diagnose/diagnose.toml
openings=0.05,0.06,0.07
mkdir -p "$work"
echo "base sweep: $work/base"
"$bin/dem-sweep" plan "$here/data/diagnose/base_design.toml" --out "$work/base" > /dev/null
"$bin/dem-sweep" run "$work/base" -P "$procs" --quiet --solver "$solver" > /dev/null
"$bin/dem-sweep" collect "$work/base" --band-width 0.5 > /dev/null
table=$work/id_rate.csv
echo "kind,seed,hidden,strength,named,gain_pct,base_error,best_penalised,confirmed_base,confirmed_best,best,named_strict,seconds" > "$table"
one() {  # kind seed
  local kind=$1 seed=$2 out=$work/$1-$2 flag="" t0=$SECONDS
  [ "$kind" = null ] && flag=--null
  "$bin/dem-diagnose" synth "$cfg" --seed "$seed" --openings "$openings" --out "$out/synth" -P "$procs" --quiet \
    --solver "$solver" $flag > /dev/null
  "$bin/dem-diagnose" run "$cfg" --measurements "$out/synth/measured.toml" --base-sweep "$work/base" \
    --out "$out/diag" -P "$procs" --quiet --solver "$solver" > /dev/null
  python3 - "$out" "$kind" "$seed" $((SECONDS - t0)) "$cfg" >> "$table" <<'PY'
import json, re, sys, tomllib
out, kind, seed, secs, cfg = sys.argv[1:]
r = json.load(open(out + "/diag/report.json"))
t = open(out + "/synth/truth.toml").read()
hidden = re.search(r'^candidate = "([^"]*)"', t, re.M).group(1)
m = re.search(r'^strength = (\S+)', t, re.M)
best = min(r["candidates"], key=lambda c: c["penalised_error"])
conf = best["confirmed_error"] if best["confirmed_error"] is not None else float("nan")
# named_strict: the decision with the absolute cut required of the surrogate too (the rule before 2026-12-13).
dec = tomllib.load(open(cfg, "rb")).get("decision", {})
rel, ab, mb = dec.get("min_rel_gain", 0.3), dec.get("min_abs_gain", 1.0), dec.get("min_base_error", 1.5)
e0, e1, c0 = r["base"]["heldout_error"], best["penalised_error"], r["base"]["confirmed_error"]
strict = best["name"] if (c0 >= mb and e1 <= (1 - rel) * e0 and e0 - e1 >= ab and conf <= (1 - rel) * c0
                          and c0 - conf >= ab) else "none"
print(",".join(str(x) for x in [kind, seed, hidden, m.group(1) if m else "", r["named_cause"],
      "%.0f" % r["gain_pct"], "%.2f" % e0, "%.2f" % e1, "%.2f" % c0, "%.2f" % conf, best["name"], strict, secs]))
PY
  tail -1 "$table"
}
for s in $(seq "$first" "$last"); do one hidden "$s"; done
null_first=${NULL_FIRST:-1}
for s in $(seq "$null_first" $((null_first + nulls - 1))); do one null "$s"; done
python3 - "$table" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
h = [r for r in rows if r["kind"] == "hidden"]; n = [r for r in rows if r["kind"] == "null"]
hit = [r for r in h if r["named"] == r["hidden"]]
cut = [r for r in hit if float(r["gain_pct"]) >= 50]
print(f"hidden effects: named correctly {len(hit)}/{len(h)}, of which with >= 50 % cut {len(cut)}")
for c in sorted({r["hidden"] for r in h}):
    rc = [r for r in h if r["hidden"] == c]
    print(f"  {c}: {sum(r['named'] == c for r in rc)}/{len(rc)}  (named instead: "
          f"{', '.join(r['named'] for r in rc if r['named'] != c) or '-'})")
print(f"null data: no cause named {sum(r['named'] == 'none' for r in n)}/{len(n)}")
print(f"with the strict rule (absolute cut in the surrogate too): named correctly "
      f"{sum(r['named_strict'] == r['hidden'] for r in h)}/{len(h)}, "
      f"null data clean {sum(r['named_strict'] == 'none' for r in n)}/{len(n)}")
PY
