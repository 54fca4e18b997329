#!/usr/bin/env python3
"""Rates of the discrepancy loop and thresholds frozen on null draws (docs/diagnose.md "Identification rate").

  diagnose-rates.py summary TABLE            rates of the calls in TABLE (written by scripts/diagnose-id-rate.sh),
                                             each with its 95 % Clopper-Pearson interval
  diagnose-rates.py freeze TABLE CONFIG OUT  thresholds from the null and out-of-family calls of TABLE by the
                                             rule below; writes CONFIG with them as OUT (a frozen diagnosis file)

The freeze rule, fixed before any rate is measured with its output:
  1. min_base_error: the smallest value of BASE_GRID at or above which the confirmed base error of at least 95 %
     of the null draws lies below (their finding would be `consistent`).
  2. (min_abs_gain, min_rel_gain): the first pair of GAIN_GRID (ordered by the absolute cut, then the relative)
     under which no null or out-of-family draw names a cause, with min_base_error from step 1.
The decision is that of decide_cause (calib/diagnose/diagnose.cpp) on the numbers of each report.json; before
using them, the script checks that it reproduces every report's own named cause under the thresholds the call
ran with, so this copy of the rule cannot drift from the solver's.
A frozen file is then used on fresh seeds only (seeds not in TABLE): the rates it gets there are the ones to report.
"""
import csv
import json
import math
import os
import re
import sys
import tomllib

BASE_GRID = [1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0]
GAIN_GRID = [(a, r) for a in (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0) for r in (0.2, 0.3, 0.4, 0.5)]
NULL_QUANTILE = 0.95


def clopper_pearson(k, n, level=0.95):
    """Exact binomial interval for k successes in n trials (bisection on the binomial tails)."""
    if n == 0:
        return math.nan, math.nan
    a = (1 - level) / 2

    def tail_ge(p):
        return sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k, n + 1))

    def tail_le(p):
        return sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(0, k + 1))

    def solve(pred):
        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if pred(mid) else (mid, hi)
        return (lo + hi) / 2

    lower = 0.0 if k == 0 else solve(lambda p: tail_ge(p) >= a)
    upper = 1.0 if k == n else solve(lambda p: tail_le(p) <= a)
    return lower, upper


def rate(k, n):
    lo, hi = clopper_pearson(k, n)
    return f"{k}/{n} ({100 * lo:.0f}-{100 * hi:.0f} %)" if n else "0/0"


def read_table(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def num(v, missing=math.nan):
    return missing if v is None else float(v)


def decision_numbers(report_path):
    """The numbers decide_cause uses: base surrogate and confirmed errors, the tested candidate's errors."""
    r = json.load(open(report_path))
    best = next((c for c in r["candidates"] if c["name"] == r["best_candidate"]), None)
    return {
        "named": r["named_cause"],
        "e0": num(r["base"]["heldout_error"]),
        "c0": num(r["base"]["confirmed_error"]),
        "best": best["name"] if best else "none",
        "e1": num(best["penalised_error"], math.inf) if best else math.inf,
        "c1": num(best["confirmed_error"], math.inf) if best else math.inf,
    }


def named(x, d):
    """decide_cause on the numbers x with the thresholds d (a [decision] table with its defaults)."""
    mbe, rel, ab = d["min_base_error"], d["min_rel_gain"], d["min_abs_gain"]
    srel, sab = d.get("min_rel_gain_surrogate", rel), d.get("min_abs_gain_surrogate", ab)
    sur = x["e1"] <= (1 - srel) * x["e0"] and x["e0"] - x["e1"] >= sab
    conf = x["c1"] <= (1 - rel) * x["c0"] and x["c0"] - x["c1"] >= ab
    return x["best"] if x["c0"] >= mbe and sur and conf else "none"


def decision_of(config_path):
    d = tomllib.load(open(config_path, "rb")).get("decision", {})
    d.setdefault("min_base_error", 1.5)
    d.setdefault("min_rel_gain", 0.3)
    d.setdefault("min_abs_gain", 1.0)
    return d


def summary(rows):
    hidden = [r for r in rows if r["kind"] == "hidden"]
    nulls = [r for r in rows if r["kind"] == "null"]
    oof = [r for r in rows if r["kind"].startswith("oof")]
    hit = sum(r["named"] == r["hidden"] for r in hidden)
    print(f"hidden effects named correctly: {rate(hit, len(hidden))}")
    for c in sorted({r["hidden"] for r in hidden}):
        rc = [r for r in hidden if r["hidden"] == c]
        wrong = [r["named"] for r in rc if r["named"] not in (c, "none")]
        print(f"  {c}: {rate(sum(r['named'] == c for r in rc), len(rc))}; wrong cause named: {len(wrong)}")
    wrong_hidden = sum(r["named"] not in (r["hidden"], "none") for r in hidden)
    false_calls = sum(r["named"] != "none" for r in nulls + oof)
    print(f"wrong cause named on hidden effects: {rate(wrong_hidden, len(hidden))}")
    print(f"false cause on null and out-of-family data: {rate(false_calls, len(nulls) + len(oof))}")
    print(f"null data consistent: {rate(sum(r['finding'] == 'consistent' for r in nulls), len(nulls))}")
    print(f"out-of-family data unexplained: {rate(sum(r['finding'] == 'unexplained' for r in oof), len(oof))}")


def freeze(rows, config_path, out_path):
    d0 = decision_of(config_path)
    calls = [r for r in rows if r["kind"] == "null" or r["kind"].startswith("oof")]
    nums = [decision_numbers(r["report"]) for r in calls]
    for r, x in zip(calls, nums):
        if named(x, d0) != x["named"]:
            sys.exit(f"{r['report']}: the rule here names {named(x, d0)}, the report {x['named']}: "
                     f"the copy of decide_cause is out of date")
    null_c0 = sorted(x["c0"] for r, x in zip(calls, nums) if r["kind"] == "null")
    min_null = int(os.environ.get("FREEZE_MIN_NULL", "10"))
    if len(null_c0) < min_null:
        sys.exit(f"freeze: {len(null_c0)} null draws in the table, at least {min_null} needed (FREEZE_MIN_NULL)")
    need = math.ceil(NULL_QUANTILE * len(null_c0))
    mbe = next((b for b in BASE_GRID if sum(c < b for c in null_c0) >= need), BASE_GRID[-1])
    chosen = None
    for ab, rel in GAIN_GRID:
        d = dict(d0, min_base_error=mbe, min_abs_gain=ab, min_rel_gain=rel)
        if all(named(x, d) == "none" for x in nums):
            chosen = (ab, rel)
            break
    if chosen is None:
        chosen = GAIN_GRID[-1]
        print("freeze: no pair of the grid names nothing on every draw; the largest is used", file=sys.stderr)
    ab, rel = chosen
    text = open(config_path).read()
    # base_case is relative to the diagnosis file: keep it pointing at the same case from OUT's folder.
    base = tomllib.load(open(config_path, "rb")).get("base_case", "")
    if base and not os.path.isabs(base):
        moved = os.path.relpath(os.path.join(os.path.dirname(os.path.abspath(config_path)), base),
                                os.path.dirname(os.path.abspath(out_path)))
        text = re.sub(r'(?m)^base_case\s*=.*$', f'base_case = "{moved}"', text, count=1)
    by_kind = {}
    for r in calls:
        by_kind.setdefault(r["kind"], []).append(int(r["seed"]))
    seeds = ", ".join(f"{k} seeds {min(v)}-{max(v)} ({len(v)})" for k, v in by_kind.items())
    for key, value in (("min_base_error", mbe), ("min_abs_gain", ab), ("min_rel_gain", rel)):
        text, n = re.subn(rf"(?m)^{key}\s*=.*$", f"{key} = {value}   # frozen: see the head of this file", text,
                          count=1)
        if n == 0:
            text = re.sub(r"(?m)^\[decision\]\s*$", f"[decision]\n{key} = {value}", text, count=1)
    head = (f"# FROZEN by scripts/diagnose-rates.py freeze from {len(calls)} calibration draws ({seeds}) of the\n"
            f"# table {sys.argv[2]}: min_base_error {mbe} (>= {NULL_QUANTILE:.0%} of {len(null_c0)} null draws below),\n"
            f"# min_abs_gain {ab}, min_rel_gain {rel} (the first pair naming nothing on them). Use on fresh seeds only.\n")
    with open(out_path + ".part", "w") as fh:
        fh.write(head + text)
    os.replace(out_path + ".part", out_path)
    print(f"frozen: min_base_error {mbe}, min_abs_gain {ab}, min_rel_gain {rel} -> {out_path}")


def main():
    if len(sys.argv) >= 3 and sys.argv[1] == "summary":
        summary(read_table(sys.argv[2]))
    elif len(sys.argv) == 5 and sys.argv[1] == "freeze":
        freeze(read_table(sys.argv[2]), sys.argv[3], sys.argv[4])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    try:
        main()
    except BrokenPipeError:  # the reader (e.g. head) stopped early
        pass
    except (OSError, KeyError, ValueError, tomllib.TOMLDecodeError) as e:
        sys.exit(f"diagnose-rates.py: {e.__class__.__name__}: {e} (a table written by diagnose-id-rate.sh and a "
                 "diagnosis file are needed)")
