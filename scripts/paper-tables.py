#!/usr/bin/env python3
"""Tables of docs/paper-case.md from the campaign's results (data/paper/campaign_results.csv, written by
scripts/paper-campaign.sh): the mid rig by fill, both rigs with the 300 mm fill by CED, the full rig against the
paper's Tables 2 and 3, the mid rig beside the full one, and the end-of-discharge stop against runs to 6 s. Prints
markdown on stdout.

Usage: scripts/paper-tables.py [RESULTS_CSV]
The fill (docs/case-file.md, "Filling"): "loose" (settled under the case's laws) or "compacted xK" (fill.compaction
with friction factor K); rows of different fills are never pooled. Only runs at the paper's best fit (no override
of the contact, wall or particle parameters but CED = AED) whose discharge ended, or that ran to 6 s, enter the
full and agreement tables; the fill table takes seed 1 and the 1.5 s screens at 90 mm too; the CED table takes
every run of the 300 mm fill at CED = AED, screens included.
"""
import csv
import math
import statistics
import sys

# The seed paper (docs/physics.md "The seed paper"): experiment (Table 2) and best-fit LIGGGHTS (Table 3), per
# opening in mm: mass loss kg, shear angle deg, AOR deg (None: not given).
EXPERIMENT = {90: (0.47, None, 1.75), 120: (7.23, 78.57, 28.7), 150: (7.79, 84.51, 30.1)}
PAPER_SIM = {90: (0.43, None, 1.25), 120: (8.36, 77.49, 40.35), 150: (8.77, 83.03, 35.1)}
# The agreement the mid rig must reach against the full one (issue: mass loss within 5 %, angles within 3 deg).
MASS_TOL_REL, ANGLE_TOL_DEG = 0.05, 3.0
# The mid rig's particles are coarser by s (paper_mid.toml: radii 3.17-4.50 mm against 1.9-2.7 mm).
COARSENING = 0.0045 / 0.0027
# Keys that change the material or the model: a row with any of them is not at the paper's best fit.
MODEL_PREFIXES = ("contact.", "walls.", "particles.", "fill.", "apparatus.upper_width_m")


FILL_KEYS = ("fill.compaction", "fill.compaction_friction_factor")


def overrides(row):
    return dict(kv.split("=", 1) for kv in row["overrides"].split(";") if "=" in kv)


def num(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def opening_mm(row):
    return int(round(1000 * float(overrides(row)["apparatus.slot_width_m"])))


def fill_label(row):
    """The fill as the campaign recorded it from the run file (column fill), else from the row's overrides (rows
    from before that column, when the paper cases had no compaction of their own)."""
    recorded = row.get("fill") or ""
    if recorded:
        return "loose" if recorded == "none" else recorded.replace("cohesionless", "compacted")
    ov = overrides(row)
    if ov.get("fill.compaction", "none") == "none":
        return "loose"
    return "compacted x" + ov.get("fill.compaction_friction_factor", "0")


PAPER_CED_J_M3 = 7e5
CED_KEYS = ("contact.ced_j_m3", "walls.aed_j_m3")


def ced_point(row):
    """The CED (J/m3) of a run at the paper's best fit but for CED = AED, else None (another model change)."""
    ov = overrides(row)
    if row["status"] != "ok" or any(k.startswith(MODEL_PREFIXES) and k not in FILL_KEYS + CED_KEYS for k in ov):
        return None
    ced = num(ov.get(CED_KEYS[0], PAPER_CED_J_M3))
    aed = num(ov.get(CED_KEYS[1], ced))  # the cases tie AED to CED
    return ced if ced == aed else None


def at_best_fit(row):
    return ced_point(row) == PAPER_CED_J_M3


def complete(row):
    """Its discharge ended (whatever the cap), or it ran the paper's 6 s."""
    return row["stop_reason"] == "discharge_ended" or num(overrides(row).get("time.flow_time_s")) >= 6


def fmt(x, digits=2):
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def mean_sd(values):
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return math.nan, math.nan, 0
    return statistics.fmean(v), (statistics.stdev(v) if len(v) > 1 else math.nan), len(v)


def shear(row):
    """The shear angle of the run: the bulk's (docs/angles.md "Depth regions") where fitted, else the whole depth's."""
    b = num(row.get("shear_bulk_deg"))
    return b if not math.isnan(b) else num(row["shear_deg"])


def outcome(row):
    """A run in a few words: arches or flows, the mass lost, and how long it flowed."""
    state = "arches" if row["flow_state"] == "arching" else "flows"
    t = fmt(num(row["flow_time_s"]), 2)
    if row["stop_reason"] == "discharge_ended":
        return f"{state}: {fmt(num(row['mass_loss_kg']))} kg, ended {t} s"
    if state == "arches":  # held, but the stop's thresholds not met before the cap
        return f"arches: {fmt(num(row['mass_loss_kg']))} kg, run to the {t} s cap"
    return f"flows: {fmt(num(row['mass_loss_kg']))} kg in the first {t} s"


def fill_table(rows):
    """The mid rig at the paper's best fit, seed 1, by fill: the bed height and each opening's outcome."""
    fills = sorted({fill_label(r) for r in rows}, key=lambda f: (f != "loose", f))
    print("| fill | bed height at the opening, mm | 90 mm | 120 mm | 150 mm |")
    print("|---|---|---|---|---|")
    for f in fills:
        mine = [r for r in rows if fill_label(r) == f]
        beds = [1000 * num(r.get("bed_height_m")) for r in mine]
        beds = [b for b in beds if not math.isnan(b)]
        bed = "" if not beds else (f"{statistics.fmean(beds):.0f}" if max(beds) - min(beds) < 5
                                   else f"{min(beds):.0f}-{max(beds):.0f}")
        cells = []
        for o in (90, 120, 150):
            at = [r for r in mine if opening_mm(r) == o]
            cells.append("; ".join(outcome(r) for r in at))
        print(f"| {f} | {bed} | " + " | ".join(cells) + " |")


def ced_label(ced):
    """7e5, 4.2e5, 1.17e6: up to three significant digits, no trailing zeros; 0 as 0."""
    if ced == 0:
        return "0"
    mantissa, exponent = f"{ced:.2e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def ced_table(rows):
    """Both rigs with the same fill, CED = AED: each opening's outcome per CED (a screen: "in the first 1.50 s" or "run to the 1.50 s cap")."""
    print("| rig | CED = AED, J/m3 | 90 mm | 120 mm | 150 mm |")
    print("|---|---|---|---|---|")
    for case, rig in (("paper_mid.toml", "mid"), ("paper.toml", "full")):
        mine = [r for r in rows if r["case"] == case]
        for ced in sorted({ced_point(r) for r in mine}, reverse=True):
            cells = []
            for o in (90, 120, 150):
                at = [r for r in mine if ced_point(r) == ced and opening_mm(r) == o]
                cells.append("; ".join(f"{outcome(r)}" + (f" (seed {r['seed']})" if r["seed"] != "1" else "")
                                       for r in at))
            print(f"| {rig} | {ced_label(ced)} | " + " | ".join(cells) + " |")


def full_table(rows):
    print("| opening | fill | CED = AED | seed | mass loss kg | shear deg, bulk / front bed / front | AOR deg |"
          " ended after s | wall s | paper's LIGGGHTS: mass / shear / AOR | experiment: mass / shear / AOR |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        o = opening_mm(r)
        ps, ex = PAPER_SIM[o], EXPERIMENT[o]
        print(f"| {o} mm | {fill_label(r)} | {ced_label(ced_point(r))} | {r['seed']} | "
              f"{fmt(num(r['mass_loss_kg']))} ({r['flow_state']}) | {fmt(num(r['shear_bulk_deg']), 1)} / "
              f"{fmt(num(r.get('shear_front_bed_deg')), 1)} / {fmt(num(r['shear_front_deg']), 1)} | "
              f"{fmt(num(r['aor_deg']), 1)} | "
              f"{fmt(num(r['flow_time_s']), 1)} ({r['stop_reason']}) | {r['wall_s']} | "
              f"{ps[0]} / {ps[1] or 'n/a'} / {ps[2]} | {ex[0]} / {ex[1] or 'n/a'} / {ex[2]} |")


def agreement_table(mid, full, mid_ced_ratio=1.0):
    """Mid against full at the same fill and opening, the mid rig's CED = AED being the full rig's times
    mid_ced_ratio (1: CED unchanged; 1/s: the rule CED_mid = CED_full / s, docs/fidelity.md)."""
    print("| fill | CED = AED (full) | opening | quantity | mid: mean +- sd (seeds) | full: mean +- sd (seeds) |"
          " mid - full | tolerance | within |")
    print("|---|---|---|---|---|---|---|---|---|")
    full_ced = lambda r: float(f"{ced_point(r) / (mid_ced_ratio if r['case'] == 'paper_mid.toml' else 1.0):.3g}")
    key = lambda r: (fill_label(r), -full_ced(r), opening_mm(r))
    for k in sorted({key(r) for r in mid + full}):
        fill, ced, o = k[0], ced_label(-k[1]), k[2]
        m = [r for r in mid if key(r) == k]
        f = [r for r in full if key(r) == k]
        if not m or not f:  # only what both rigs have run
            continue
        states = lambda rows: "/".join(sorted({"arches" if r["flow_state"] == "arching" else "flows" for r in rows}))
        same = "yes" if states(m) == states(f) and "/" not in states(m) else "no"
        print(f"| {fill} | {ced} | {o} mm | state | {states(m)} ({len(m)}) | {states(f)} ({len(f)}) | | the same |"
              f" {same} |")
        for name, get, rel in (("mass loss kg", lambda r: num(r["mass_loss_kg"]), True),
                               ("shear deg (bulk)", shear, False), ("AOR deg", lambda r: num(r["aor_deg"]), False)):
            mm, ms, mn = mean_sd([get(r) for r in m])
            fm, fs, fn = mean_sd([get(r) for r in f])
            diff = mm - fm
            tol = MASS_TOL_REL * fm if rel else ANGLE_TOL_DEG
            ok = "" if math.isnan(diff) else ("yes" if abs(diff) <= tol else "no")
            print(f"| {fill} | {ced} | {o} mm | {name} | {fmt(mm)} +- {fmt(ms)} ({mn}) | {fmt(fm)} +- {fmt(fs)} ({fn}) |"
                  f" {fmt(diff)} | "
                  f"{'5 %' if rel else '3 deg'} | {ok} |")


def stop_table(rows):
    print("| run | seed | stop after s of flow | mass loss kg, stop / 6 s | shear deg (bulk), stop / 6 s |"
          " AOR deg, stop / 6 s | wall s, to the stop / to 6 s |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['name']} | {r['seed']} | {fmt(num(r['ended_flow_time_s']), 2)} | "
              f"{fmt(num(r['ended_mass_loss_kg']), 3)} / {fmt(num(r['mass_loss_kg']), 3)} | "
              f"{fmt(num(r['ended_shear_bulk_deg']), 1)} / {fmt(num(r['shear_bulk_deg']), 1)} | "
              f"{fmt(num(r['ended_aor_deg']), 1)} / {fmt(num(r['aor_deg']), 1)} | {r['ended_wall_s']} / {r['wall_s']} |")


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "data/paper/campaign_results.csv"
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    to_end = [r for r in rows if ced_point(r) is not None and complete(r)]
    full = [r for r in to_end if r["case"] == "paper.toml"]
    mid = [r for r in to_end if r["case"] == "paper_mid.toml"]
    compacted = [r for r in rows if ced_point(r) is not None and fill_label(r) == "compacted x0.3" and
                 "apparatus.slot_width_m" in overrides(r)]
    stops = [r for r in rows if r.get("ended_flow_time_s")]
    fills = [r for r in rows if r["case"] == "paper_mid.toml" and at_best_fit(r) and r["seed"] == "1" and
             (opening_mm(r) == 90 or num(overrides(r).get("time.flow_time_s")) >= 6)]
    print("### The mid rig by fill, the paper's best fit, seed 1\n")
    fill_table(fills)
    print()
    print("### Both rigs with the 300 mm fill (compacted x0.3) by CED\n")
    ced_table(compacted)
    print()
    print("### The full rig, each run to the end of its discharge\n")
    full_table(full) if full else print("(no full-size run to the end of its discharge yet)")
    print("\n### The mid rig beside the full one, CED unchanged\n")
    agreement_table(mid, full)
    print(f"\n### The mid rig beside the full one, CED_mid = CED_full / s (s = {COARSENING:.4g})\n")
    agreement_table(mid, full, 1.0 / COARSENING)
    print("\n### The end-of-discharge stop against runs to 6 s\n")
    stop_table(stops) if stops else print("(no run with stop.snapshot_when_discharged yet)")


if __name__ == "__main__":
    try:
        main()
    except BrokenPipeError:  # the reader (e.g. head) stopped early
        pass
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"paper-tables.py: {e.__class__.__name__}: {e} (a results table of scripts/paper-campaign.sh is needed)")
