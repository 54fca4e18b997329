#!/bin/bash
# End-to-end tests of the discrepancy loop on the scaled-down case (docs/diagnose.md "Tests"), run by CTest:
#   diagnose_e2e.sh base   BIN_DIR WORK            base sweep of data/diagnose/base_design.toml (CTest fixture)
#   diagnose_e2e.sh hidden BIN_DIR WORK SEED       synthetic data with a hidden effect drawn from SEED; the
#                                                  diagnosis may name it or nothing, never another candidate; it
#                                                  writes WORK/hidden-SEED/outcome ("named" or "missed")
#   diagnose_e2e.sh null   BIN_DIR WORK SEED       data of the base model itself; no cause may be named
#   diagnose_e2e.sh oof    BIN_DIR WORK SEED NAME  data with the out-of-family effect NAME; no cause may be named
#   diagnose_e2e.sh count  BIN_DIR WORK MIN SEED.. at least MIN of the hidden tests of these seeds named their effect
# PROCS (default 1) sets concurrent solver runs: CTest runs two diagnoses side by side on 2 cores. CONFIG: the
# diagnosis file (default data/diagnose/diagnose_ci.toml).
set -euo pipefail
mode=$1; bin=$2; work=$3; seed=${4:-1}
src=$(cd "$(dirname "$0")/../.." && pwd)
procs=${PROCS:-1}
cfg=${CONFIG:-$src/data/diagnose/diagnose_ci.toml}
openings=0.05,0.06,0.07
base=$work/base
case $mode in
  base)
    "$bin/dem-sweep" plan "$src/data/diagnose/base_design.toml" --out "$base"
    "$bin/dem-sweep" run "$base" -P "${PROCS:-2}" -T 1 --quiet
    "$bin/dem-sweep" collect "$base" --band-width 0.5
    ;;
  hidden|null|oof)
    out=$work/$mode-$seed
    flag=()
    [ "$mode" = null ] && flag=(--null)
    if [ "$mode" = oof ]; then flag=(--out-of-family "$5"); out=$work/oof-$5-$seed; fi
    rm -f "$out/outcome"
    "$bin/dem-diagnose" synth "$cfg" --seed "$seed" --openings "$openings" --out "$out/synth" -P "$procs" --quiet \
      "${flag[@]}"
    "$bin/dem-diagnose" run "$cfg" --measurements "$out/synth/measured.toml" --base-sweep "$base" --out "$out/diag" \
      -P "$procs" --quiet
    python3 - "$out" "$mode" <<'PY'
import json, re, sys
out, mode = sys.argv[1], sys.argv[2]
rep = json.load(open(out + "/diag/report.json"))
truth = re.search(r'^candidate = "([^"]*)"', open(out + "/synth/truth.toml").read(), re.M).group(1)
named, finding = rep["named_cause"], rep["finding"]
print(f"hidden: {truth}; named: {named}; finding: {finding}; confirmed held-out error cut: {rep['gain_pct']:.0f} %")
print(rep["verdict"])
for f in ("report.md", "heldout_errors.png", "heldout_errors.svg"):
    open(out + "/diag/" + f).close()
if mode == "hidden":
    # A miss ("none") is allowed here and counted by the `count` test; a wrong cause never is.
    assert named in (truth, "none"), f"named {named}, hidden {truth}: a wrong cause"
    assert (named == "none") == (finding != "explained"), f"named {named} with finding {finding}"
    open(out + "/outcome", "w").write("named\n" if named == truth else "missed\n")
else:
    assert named == "none", f"{truth}: named {named}"
    assert finding != "explained", f"{truth}: finding {finding}"
PY
    ;;
  count)
    min=$4; shift 4; named=0; total=0
    for s in "$@"; do
      total=$((total + 1))
      f=$work/hidden-$s/outcome
      [ -f "$f" ] || { echo "hidden seed $s: no outcome (its test failed or did not run)" >&2; exit 1; }
      echo "hidden seed $s: $(cat "$f")"
      [ "$(cat "$f")" = named ] && named=$((named + 1))
    done
    echo "named $named of $total hidden effects (required: at least $min)"
    [ "$named" -ge "$min" ]
    ;;
  *) echo "usage: $0 base|hidden|null|oof BIN_DIR WORK [SEED [NAME]], or $0 count BIN_DIR WORK MIN SEED..." >&2; exit 2 ;;
esac
