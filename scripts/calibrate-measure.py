#!/usr/bin/python3
"""Helpers of scripts/calibrate-measure.sh (docs/calibrate.md "Measuring it").

  derive SRC OUT [--set SECTION.KEY=TOML-VALUE ...]
      a copy of a TOML file (calibration or case) with base_case/measurements made absolute and values overridden
  grid-design CAL OUT --counts N1,N2,...
      a dem-sweep design: a cell-centred grid over the calibration file's parameters and ranges, its openings and
      its [fixed] keys (one value each), so the grid and the calibration share field, openings and fixed settings
  step-row NAME KIND CONFIG CASE SEED THREADS PROCS ELAPSED_S COMMIT RESULT FOLDER...
      one provenance row (CSV) of a finished step from the run files under FOLDER.../runs
  summary --dir DIR --targets CAL1,CAL2,... --grids NAME=DIR,... --csv OUT
      the comparison table (CSV) and its markdown, by the rule of docs/calibrate.md "Measuring it"
  best-sets CALDIR [--scale KEY=FACTOR ...]
      the `--set k=v` words of a finished calibration's best point (result.toml [best]), KEY's value times FACTOR
  info CAL truth-seeds|base-case|seed|collect-opts
      one item of a calibration file (collect-opts: its [angles] as dem-sweep collect options)
  result-line CALDIR
      one line on a reported calibration (stop rule, runs, NROY volume)
"""
import argparse
import csv
import fractions
import glob
import json
import math
import os
import re
import sys
import tomllib

import h5py

OBSERVABLES = ["mass_loss_kg", "shear_angle_deg", "aor_deg", "flow_rate_kg_s"]
SLOT_KEY = "apparatus.slot_width_m"


# ----------------------------------------------------------------------------------------------------- derive

def toml_set(text, dotted, value):
    """Set SECTION.KEY = value (TOML text) in TOML text: replace the key's line, or add it (and the section)."""
    section, key = dotted.split(".", 1)
    lines = text.split("\n")
    head = None
    for i, line in enumerate(lines):
        if line.split("#", 1)[0].strip() == "[" + section + "]":
            head = i
            break
    if head is None:
        return text.rstrip("\n") + "\n\n[" + section + "]\n" + key + " = " + value + "\n"
    end = len(lines)
    for i in range(head + 1, len(lines)):
        if lines[i].lstrip().startswith("["):
            end = i
            break
    pat = re.compile(r"^\s*" + re.escape(key) + r"\s*=")
    for i in range(head + 1, end):
        if pat.match(lines[i]):
            lines[i] = key + " = " + value
            return "\n".join(lines)
    lines.insert(head + 1, key + " = " + value)
    return "\n".join(lines)


def derive(a):
    src = os.path.abspath(a.src)
    text = open(src).read()
    here = os.path.dirname(src)
    for key in ("base_case", "measurements"):
        m = re.search(r'^(' + key + r'\s*=\s*)"([^"]*)"', text, re.M)
        if m and not os.path.isabs(m.group(2)):
            text = text[:m.start()] + m.group(1) + '"' + os.path.normpath(os.path.join(here, m.group(2))) + '"' + \
                text[m.end():]
    for kv in a.set or []:
        k, v = kv.split("=", 1)
        text = toml_set(text, k, v)
    with open(a.out, "w") as f:
        f.write(text if text.endswith("\n") else text + "\n")


# ------------------------------------------------------------------------------------------------ grid-design

def read_cal(path):
    with open(path, "rb") as f:
        cal = tomllib.load(f)
    here = os.path.dirname(os.path.abspath(path))
    cal["_base_case"] = os.path.normpath(os.path.join(here, cal["base_case"]))
    cal["_measurements"] = os.path.normpath(os.path.join(here, cal["measurements"]))
    return cal


def read_measurements(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


def openings_of(cal, meas):
    ops = cal.get("observables", {}).get("openings")
    return [float(w) for w in ops] if ops else [float(o["slot_width_m"]) for o in meas["opening"]]


def g6(x):
    return float("%.6g" % x)


def nodes(lo, hi, n, log):
    """n cell centres of [lo, hi] (in log where asked)."""
    if log:
        a, b = math.log(lo), math.log(hi)
        return [g6(math.exp(a + (i + 0.5) * (b - a) / n)) for i in range(n)]
    return [g6(lo + (i + 0.5) * (hi - lo) / n) for i in range(n)]


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(v)


def grid_design(a):
    cal = read_cal(a.cal)
    meas = read_measurements(cal["_measurements"])
    counts = [int(x) for x in a.counts.split(",")]
    params = cal["parameter"]
    if len(counts) != len(params):
        sys.exit("grid-design: %d counts for %d parameters" % (len(counts), len(params)))
    out = ["# Grid of scripts/calibrate-measure.sh over the parameters, ranges, openings and [fixed] keys of",
           "# " + os.path.abspath(a.cal) + ": cell-centred nodes, " + " x ".join(map(str, counts)) + " points.",
           'base_case = "%s"' % cal["_base_case"],
           "openings = [%s]" % ", ".join(repr(w) for w in openings_of(cal, meas)), ""]
    for p, n in zip(params, counts):
        lo, hi = p["range"]
        out += ["[[axis]]", 'key = "%s"' % p["key"],
                "values = [%s]" % ", ".join(repr(v) for v in nodes(float(lo), float(hi), n, p.get("log", False))), ""]
    for k, v in cal.get("fixed", {}).items():
        out += ["[[axis]]", 'key = "%s"' % k, "values = [%s]" % toml_value(v), ""]
    for t in cal.get("tie", []):
        out += ["[[axis]]", 'key = "%s"' % t["key"], 'same_as = "%s"' % t["same_as"], ""]
    with open(a.out, "w") as f:
        f.write("\n".join(out))


# --------------------------------------------------------------------------------------------------- step-row

def run_files(folders):
    files = []
    for d in folders:
        files += sorted(glob.glob(os.path.join(d, "runs", "*.h5")))
    return files


def manifest_rows(folder):
    p = os.path.join(folder, "manifest.csv")
    if not os.path.exists(p):
        return 0
    with open(p) as f:
        return max(0, sum(1 for _ in f) - 1)


def run_stats(folders):
    """runs planned, ok, unstable, failed (.failed marker), sum of wall s, core-hours (wall x threads)."""
    planned = sum(manifest_rows(d) for d in folders)
    ok = unstable = 0
    wall = core = 0.0
    for p in run_files(folders):
        try:
            with h5py.File(p, "r") as f:
                st = f["summary"].attrs.get("status", "")
                st = st.decode() if isinstance(st, bytes) else str(st)
                md = f["metadata"].attrs if "metadata" in f else {}
                w = float(md.get("wall_time_s", float("nan")))
                t = float(md.get("threads", 1))
        except (OSError, KeyError):
            continue
        if st == "unstable":
            unstable += 1
        else:
            ok += 1
        if math.isfinite(w):
            wall += w
            core += w * t
    failed = sum(len(glob.glob(os.path.join(d, "runs", "*.failed"))) for d in folders)
    planned = max(planned, ok + unstable + failed)  # a folder without a manifest: its run files
    return planned, ok, unstable, failed, wall, core / 3600.0


def calibration_folders(d):
    """The run folders of a dem-calibrate folder (waves, confirmation) or of a sweep folder (itself)."""
    waves = sorted(glob.glob(os.path.join(d, "wave*")), key=lambda s: int(re.sub(r"\D", "", os.path.basename(s))))
    conf = [os.path.join(d, "confirm")] if os.path.isdir(os.path.join(d, "confirm")) else []
    return waves + conf if waves else [d]


STEP_HEADER = ["step", "kind", "config", "case", "seed", "threads", "procs", "runs", "ok", "unstable", "failed",
               "run_wall_s", "core_h", "elapsed_s", "commit", "result", "finished_utc"]


def step_row(a):
    folders = []
    for d in a.folders:
        folders += calibration_folders(d)
    planned, ok, unstable, failed, wall, core = run_stats(folders)
    import datetime
    row = [a.name, a.kind, a.config, a.case, a.seed, a.threads, a.procs, planned, ok, unstable, failed,
           "%.1f" % wall, "%.4f" % core, a.elapsed, a.commit, a.result,
           datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")]
    w = csv.writer(sys.stdout, lineterminator="\n")
    if a.header:
        w.writerow(STEP_HEADER)
    w.writerow(row)


# ---------------------------------------------------------------------------------------------------- summary

def targets_of(cal, meas):
    """[(slot, observable, mean, half_width)] of the used targets, and {slot: arched} of the arching constraints."""
    use = cal.get("observables", {}).get("use", OBSERVABLES)
    arching_on = cal.get("observables", {}).get("arching", True)
    ops = openings_of(cal, meas)
    rel = float(meas.get("band", {}).get("rel_tol", 0.10))
    std_factor = float(meas.get("band", {}).get("std_factor", 1.0))
    targets, arched = [], {}
    for o in meas["opening"]:
        w = float(o["slot_width_m"])
        if not any(abs(w - x) < 1e-9 for x in ops):
            continue
        if arching_on and "arched" in o:
            arched[w] = bool(o["arched"])
        for obs in OBSERVABLES:
            t = o.get(obs)
            if not isinstance(t, dict) or obs not in use or t.get("use", True) is False:
                continue
            mean = float(t["mean"])
            if "tol" in t:
                hw = float(t["tol"])
            elif "tol_rel" in t:
                hw = float(t["tol_rel"]) * abs(mean)
            elif "std" in t:
                hw = std_factor * float(t["std"])
            else:
                hw = rel * abs(mean)
            targets.append((w, obs, mean, hw))
    return targets, arched


def fnum(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return float("nan")


def mean_sides(l, r):
    if math.isnan(l):
        return r
    if math.isnan(r):
        return l
    return 0.5 * (l + r)


def sim_value(row, obs):
    if obs == "shear_angle_deg":
        return mean_sides(fnum(row.get("shear_angle_left_deg")), fnum(row.get("shear_angle_right_deg")))
    if obs == "aor_deg":
        return mean_sides(fnum(row.get("aor_left_deg")), fnum(row.get("aor_right_deg")))
    return fnum(row.get(obs))


class Field:
    def __init__(self, params):
        self.keys = [p["key"] for p in params]
        self.lo = [float(p["range"][0]) for p in params]
        self.hi = [float(p["range"][1]) for p in params]
        self.log = [bool(p.get("log", False)) for p in params]

    def unit(self, j, x):
        if self.log[j]:
            return (math.log(x) - math.log(self.lo[j])) / (math.log(self.hi[j]) - math.log(self.lo[j]))
        return (x - self.lo[j]) / (self.hi[j] - self.lo[j])

    def value(self, j, u):
        if self.log[j]:
            return math.exp(math.log(self.lo[j]) + u * (math.log(self.hi[j]) - math.log(self.lo[j])))
        return self.lo[j] + u * (self.hi[j] - self.lo[j])

    def distance(self, a, b):
        """Euclidean distance of two points in range units (each axis scaled to [0, 1], log axes in log)."""
        return math.sqrt(sum((self.unit(j, a[j]) - self.unit(j, b[j])) ** 2 for j in range(len(self.keys))))


def short(key):
    return key.split(".")[-1]


def grid_analysis(sweep_dir, cal, meas, field, truth):
    """The band rule on a grid: a node is kept when all its runs are ok, every used target is inside its band and
    the flow state matches at every arching constraint; each node stands for its cell (cut halfway between
    neighbouring nodes and at the range ends)."""
    targets, arched = targets_of(cal, meas)
    rows = list(csv.DictReader(open(os.path.join(sweep_dir, "results.csv"))))
    mani = list(csv.DictReader(open(os.path.join(sweep_dir, "manifest.csv"))))
    by_id = {r["run_id"]: r for r in rows}
    points = {}
    for m in mani:
        p = tuple(float(m[k]) for k in field.keys)
        points.setdefault(p, []).append((float(m[SLOT_KEY]), by_id.get(m["run_id"], {"status": "failed"})))
    axes = [sorted({p[j] for p in points}) for j in range(len(field.keys))]

    def cell(j, x):  # [lo, hi] in unit coordinates of the node x on axis j
        v = axes[j]
        i = v.index(x)
        lo = 0.0 if i == 0 else 0.5 * (field.unit(j, v[i - 1]) + field.unit(j, x))
        hi = 1.0 if i == len(v) - 1 else 0.5 * (field.unit(j, x) + field.unit(j, v[i + 1]))
        return lo, hi

    kept, best, best_err = [], None, None
    runs = 0
    for p, prs in points.items():
        runs += len(prs)
        ok = all(r["status"] == "ok" for _, r in prs)
        inside = ok
        flow_ok = ok
        errs = []
        for w, obs, mean, hw in targets:
            r = next((r for s, r in prs if abs(s - w) < 1e-9), None)
            v = sim_value(r, obs) if r is not None and r["status"] == "ok" else float("nan")
            inside = inside and math.isfinite(v) and abs(v - mean) <= hw
            if math.isfinite(v) and mean != 0:
                errs.append(((v - mean) / abs(mean)) ** 2)
        for w, a in arched.items():
            r = next((r for s, r in prs if abs(s - w) < 1e-9), None)
            match = r is not None and r["status"] == "ok" and (r.get("flow_state") == "arching") == a
            inside = inside and match
            flow_ok = flow_ok and match
        if inside:
            kept.append(p)
        if errs:
            rms = math.sqrt(sum(errs) / len(errs))
            key = (0 if flow_ok else 1, rms)  # least RMS relative error where the flow states hold (as dem-iso)
            if best_err is None or key < best_err:
                best, best_err = p, key
    vol = 0.0
    lo = [math.inf] * len(axes)
    hi = [-math.inf] * len(axes)
    for p in kept:
        c = [cell(j, p[j]) for j in range(len(axes))]
        vol += math.prod(b - a for a, b in c)
        for j, (a, b) in enumerate(c):
            lo[j], hi[j] = min(lo[j], a), max(hi[j], b)
    truth_in = False
    for p in kept:
        truth_in = truth_in or all(cell(j, p[j])[0] <= field.unit(j, truth[j]) <= cell(j, p[j])[1]
                                   for j in range(len(axes)))
    bounds = [(field.value(j, lo[j]), field.value(j, hi[j])) if kept else (None, None) for j in range(len(axes))]
    return {"runs": runs, "fraction": vol, "bounds": bounds, "truth_inside": truth_in, "in_credible": None,
            "best": list(best) if best else None, "kept_points": len(kept), "points": len(points),
            "stop": "grid %s points, %d kept" % ("x".join(str(len(v)) for v in axes), len(kept))}


def calibration_analysis(cal_dir, field):
    rep = os.path.join(cal_dir, "report", "report.json")
    if not os.path.exists(rep):
        return None
    j = json.load(open(rep))
    par = {p["key"]: p for p in j["parameters"]}
    truth = next((c for c in j.get("checks", []) if c["name"] == "truth"), None)
    return {"runs": j["runs"] + j["confirm_runs"], "fraction": j["nroy_fraction"],
            "bounds": [(par[k]["nroy_min"], par[k]["nroy_max"]) for k in field.keys],
            "truth_inside": truth["in_nroy"] if truth else None,
            "in_credible": truth["in_credible"] if truth else None,
            "best": [par[k]["best"] for k in field.keys], "finished": j["finished"], "stop": j["stop"] or ""}


def rel_to(path, root):
    path = os.path.abspath(path)
    return os.path.relpath(path, root) if root and path.startswith(os.path.abspath(root) + os.sep) else path


def fmt(x, spec="%.4g"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    return spec % x


def summary(a):
    d = a.dir
    rows = []
    field = None
    for t, cal_path in enumerate(a.targets.split(","), start=1):
        cal = read_cal(cal_path)
        field = Field(cal["parameter"])
        truth = [float(cal["truth"]["set"][k]) for k in field.keys]
        truth_dir, cal_dir = os.path.join(d, "truth%d" % t), os.path.join(d, "cal%d" % t)
        meas_path = os.path.join(truth_dir, "measurements.toml")
        if not os.path.exists(meas_path):
            continue
        meas = read_measurements(meas_path)
        _, _, _, _, _, truth_core = run_stats([truth_dir])
        results = []
        c = calibration_analysis(cal_dir, field)
        if c:
            c["core_h"] = run_stats(calibration_folders(cal_dir))[5]
            results.append(("dem-calibrate", c))
        for spec in filter(None, a.grids.split(",")):
            name, gdir = spec.split("=", 1)
            if os.path.exists(os.path.join(gdir, "results.csv")):
                g = grid_analysis(gdir, cal, meas, field, truth)
                g["core_h"] = run_stats([gdir])[5]
                results.append((name, g))
        for method, r in results:
            dist = field.distance(r["best"], truth) if r["best"] else None
            row = {"target": t, "config": rel_to(cal_path, a.root),
                   "truth": ";".join("%s=%g" % (short(k), v) for k, v in zip(field.keys, truth)),
                   "method": method, "runs": r["runs"], "region_fraction": fmt(r["fraction"], "%.5g"),
                   "truth_inside": fmt(r["truth_inside"]), "truth_in_credible": fmt(r["in_credible"])}
            for j, k in enumerate(field.keys):
                row[short(k) + "_lo"] = fmt(r["bounds"][j][0])
                row[short(k) + "_hi"] = fmt(r["bounds"][j][1])
            for j, k in enumerate(field.keys):
                row["best_" + short(k)] = fmt(r["best"][j]) if r["best"] else ""
            row["best_distance"] = fmt(dist, "%.3f")
            row["core_h"] = fmt(r["core_h"], "%.3f")
            row["truth_core_h"] = fmt(truth_core, "%.3f")
            row["note"] = r["stop"] + ("" if r.get("finished", True) else " (unfinished)")
            rows.append(row)
    if not rows:
        print("no results yet")
        return
    cols = list(rows[0].keys())
    if a.csv:
        tmp = a.csv + ".tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, cols, lineterminator="\n")
            w.writeheader()
            w.writerows(rows)
        os.replace(tmp, a.csv)
    keys = field.keys
    print("| target | method | runs | region (% of field) | " + " | ".join(short(k) + " bounds" for k in keys) +
          " | truth inside (credible) | best point | distance | core-h |")
    print("|" + "---|" * (8 + len(keys)))
    for r in rows:
        b = " | ".join(("%s-%s" % (r[short(k) + "_lo"], r[short(k) + "_hi"])) if r[short(k) + "_lo"] else "empty"
                       for k in keys)
        cr = " (%s)" % r["truth_in_credible"] if r["truth_in_credible"] else ""
        best = ", ".join(r["best_" + short(k)] for k in keys) if r["best_" + short(keys[0])] else ""
        frac = "%.3g" % (100 * float(r["region_fraction"])) if r["region_fraction"] else ""
        print("| %d | %s | %d | %s | %s | %s%s | %s | %s | %s |" % (r["target"], r["method"], r["runs"], frac, b,
                                                                  r["truth_inside"], cr, best, r["best_distance"],
                                                                  r["core_h"]))


def best_sets(a):
    with open(os.path.join(a.dir, "result.toml"), "rb") as f:
        best = tomllib.load(f)["best"]
    factors = {}
    for word in a.scale:  # KEY=FACTOR: the mid rig's value of KEY times FACTOR is the full rig's (docs/fidelity.md)
        key, _, factor = word.partition("=")
        try:
            factors[key] = float(fractions.Fraction(factor))  # "5/3" or "1.6667"
        except (ValueError, ZeroDivisionError):
            print("best-sets: --scale %r: expected KEY=FACTOR, FACTOR a number or a fraction" % word, file=sys.stderr)
            sys.exit(2)
    print(" ".join("%s=%r" % (k, float(v) * factors.get(k, 1.0)) for k, v in best.items()))


def info(a):
    cal = read_cal(a.cal)
    if a.what == "truth-seeds":
        print(" ".join(str(x) for x in cal["truth"]["seeds"]))
    elif a.what == "base-case":
        print(cal["_base_case"])
    elif a.what == "seed":
        print(cal.get("seed", 1))
    elif a.what == "collect-opts":  # dem-calibrate's defaults of [angles]
        g = cal.get("angles", {})
        print("--band-width %r --slice %r --max-speed %r" % (float(g.get("band_width", 1)), float(g.get("slice", 4)),
                                                             float(g.get("max_speed", 0.2))))
    else:
        sys.exit("info: unknown item " + a.what)


def result_line(a):
    j = json.load(open(os.path.join(a.dir, "report", "report.json")))
    print("stop %s; %d runs + %d confirmation; NROY %s; best in NROY %s" %
          (j["stop"], j["runs"], j["confirm_runs"], fmt(j["nroy_fraction"]), fmt(j["best_in_nroy"])))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("derive")
    p.add_argument("src")
    p.add_argument("out")
    p.add_argument("--set", action="append")
    p = sub.add_parser("grid-design")
    p.add_argument("cal")
    p.add_argument("out")
    p.add_argument("--counts", required=True)
    p = sub.add_parser("step-row")
    for k in ("name", "kind", "config", "case", "seed", "threads", "procs", "elapsed", "commit", "result"):
        p.add_argument(k)
    p.add_argument("folders", nargs="+")
    p.add_argument("--header", action="store_true")
    p = sub.add_parser("summary")
    p.add_argument("--dir", required=True)
    p.add_argument("--targets", required=True)
    p.add_argument("--grids", default="")
    p.add_argument("--csv")
    p.add_argument("--root")
    p = sub.add_parser("best-sets")
    p.add_argument("dir")
    p.add_argument("--scale", action="append", default=[], metavar="KEY=FACTOR")
    p = sub.add_parser("info")
    p.add_argument("cal")
    p.add_argument("what")
    p = sub.add_parser("result-line")
    p.add_argument("dir")
    a = ap.parse_args()
    {"derive": derive, "grid-design": grid_design, "step-row": step_row, "summary": summary,
     "best-sets": best_sets, "info": info, "result-line": result_line}[a.cmd](a)


if __name__ == "__main__":
    main()
