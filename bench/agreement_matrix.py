#!/usr/bin/python3
"""Helper of bench/agreement_matrix.sh: one CSV row per run file, and the matrix tables.

Observables: the mass retained in the upper box at the end, the mean discharge rate 0.05-0.55 s after the
opening (rate_flow_kg_s), the rate over the last 0.1 s (rate_end_kg_s, ~0 once the discharge has ended).

Flow states (fixed before the matrix was measured): "arch" when the mass loss is below 10 % of the fill (the run
file's own criterion, output.arching_mass_fraction), "partial" when more left but the upper box still holds at
least 40 % of the fill, "flow" otherwise. Means of the retained mass are given over all runs and over the
flowing runs; arching probabilities (arch or partial) with Wilson 95 % intervals. A difference counts as beyond
the scatter when it exceeds two standard errors (Welch). Arching probabilities differ beyond the scatter when
Fisher's exact test (two-sided) gives p < 0.05; the difference is given with Newcombe's hybrid score 95 %
interval (Newcombe, Statistics in Medicine 17 (1998) 873-890, method 10). Needs python3-h5py, python3-numpy and
python3-scipy."""
import math
import statistics
import sys

import h5py
from scipy.stats import fisher_exact

COLUMNS = ["case", "point", "variant", "seed", "threads", "mass_initial_kg", "retained_kg", "mass_loss_kg",
           "rate_end_kg_s", "rate_flow_kg_s", "state", "wall_s", "cpu_s", "commit"]
PARTIAL_RETAINED_FRACTION = 0.40


def attr_str(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def row(h5, point, variant, seed, wall_s, cpu_s, commit, case):
    with h5py.File(h5, "r") as f:
        s, m = f["summary"].attrs, f["metadata"].attrs
        lc = f["loadcell"]
        t, mu = lc["time_s"][:], lc["mass_upper_kg"][:]
        initial, loss = float(s["mass_initial_kg"]), float(s["mass_loss_kg"])
        retained = float(mu[-1])
        # Discharge rate over the last 0.1 s of the record: ~0 when the discharge has ended.
        k = max(0, int((t <= t[-1] - 0.1).nonzero()[0][-1]) if (t <= t[-1] - 0.1).any() else 0)
        rate = (float(mu[k]) - retained) / max(float(t[-1] - t[k]), 1e-12)
        # Mean discharge rate 0.05-0.55 s after the opening: the flow itself, free of the end state.
        t_open = float(m["flap_open_time_s"])
        m_at = lambda tt: float(mu[min(range(len(t)), key=lambda i: abs(t[i] - tt))])
        rate_flow = (m_at(t_open + 0.05) - m_at(t_open + 0.55)) / 0.5
        if attr_str(s["flow_state"]) == "arching":
            state = "arch"
        elif retained >= PARTIAL_RETAINED_FRACTION * initial:
            state = "partial"
        else:
            state = "flow"
        threads = int(m["threads"]) if "threads" in m else 1
    vals = [case, point, variant, seed, threads, "%.5f" % initial, "%.5f" % retained, "%.5f" % loss, "%.4f" % rate,
            "%.4f" % rate_flow, state, wall_s, cpu_s, commit]
    print(",".join(str(v) for v in vals))


def wilson(k, n, z=1.96):
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def arch_difference(k, n, k_ref, n_ref):
    """P(arch) ours - reference: the difference, Newcombe's 95 % interval, Fisher's two-sided p."""
    if n == 0 or n_ref == 0:
        return None
    l1, u1 = wilson(k, n)
    l2, u2 = wilson(k_ref, n_ref)
    p1, p2 = k / n, k_ref / n_ref
    d = p1 - p2
    lo = d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2)
    hi = d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)
    _, pv = fisher_exact([[k, n - k], [k_ref, n_ref - k_ref]])
    return d, lo, hi, pv


def arch_text(rs, ref):
    if not ref or rs is ref:
        return "-"
    k = sum(r["state"] != "flow" for r in rs)
    kr = sum(r["state"] != "flow" for r in ref)
    d, lo, hi, pv = arch_difference(k, len(rs), kr, len(ref))
    return "%+.2f [%+.2f, %+.2f] p=%.2f%s" % (d, lo, hi, pv, " *" if pv < 0.05 else "")


def mean_sd(v):
    if not v:
        return (float("nan"), float("nan"))
    return statistics.mean(v), (statistics.stdev(v) if len(v) > 1 else float("nan"))


def read(path):
    rows = []
    with open(path) as f:
        head = f.readline().strip().split(",")
        for line in f:
            p = line.strip().split(",")
            if len(p) == len(head):
                rows.append(dict(zip(head, p)))
    return rows


def summary(path):
    rows = read(path)
    by = {}
    for r in rows:
        by.setdefault(r["point"], {}).setdefault(r["variant"], []).append(r)
    print("Per point and solver: n runs; states flow/partial/arch; P(arch) = (partial + arch)/n with its Wilson 95 %")
    print("interval; retained mass in the upper box at the end, kg, over all runs and over the flowing runs; the mean")
    print("discharge rate 0.05-0.55 s after opening over the flowing runs, kg/s; diff = ours - LIGGGHTS (over all")
    print("runs, or over the flowing runs) with its standard error (Welch), * where |diff| > 2 s.e.; P(arch) ours -")
    print("LIGGGHTS with Newcombe's 95 % interval and Fisher's exact p, * where p < 0.05.")
    print("%-14s %-16s %2s %-7s %-17s %-15s %-19s %-15s %-19s %-15s %-19s %-32s %s" % (
        "point", "variant", "n", "f/p/a", "P(arch) [95 %]", "retained all", "diff all +- se", "retained flow",
        "diff +- se kg", "rate flow", "diff +- se kg/s", "P(arch) diff [95 %], Fisher p", "cpu s"))

    def diff(fl, ref):
        if len(ref) < 2 or len(fl) < 2:
            return "-"
        d = statistics.mean(fl) - statistics.mean(ref)
        se = math.sqrt(statistics.variance(fl) / len(fl) + statistics.variance(ref) / len(ref))
        return "%+.4f +- %.4f%s" % (d, se, " *" if abs(d) > 2 * se else "")

    for point in sorted(by, key=lambda p: (float(p.split("_")[0][3:]), float(p.split("_")[1][3:-1]))):
        vs = by[point]
        flow_of = lambda rs, key: [float(r[key]) for r in rs if r["state"] == "flow"]
        ref = vs.get("liggghts", [])
        for v in ["liggghts"] + sorted(v for v in vs if v != "liggghts"):
            if v not in vs:
                continue
            rs = vs[v]
            cnt = {s: sum(r["state"] == s for r in rs) for s in ("flow", "partial", "arch")}
            n = len(rs)
            k = cnt["partial"] + cnt["arch"]
            lo, hi = wilson(k, n)
            ma, sa = mean_sd([float(r["retained_kg"]) for r in rs])
            da = diff([float(r["retained_kg"]) for r in rs],
                      [float(r["retained_kg"]) for r in ref]) if v != "liggghts" else "-"
            mf, sf = mean_sd(flow_of(rs, "retained_kg"))
            mq, sq = mean_sd(flow_of(rs, "rate_flow_kg_s"))
            dm = diff(flow_of(rs, "retained_kg"), flow_of(ref, "retained_kg")) if v != "liggghts" else "-"
            dq = diff(flow_of(rs, "rate_flow_kg_s"), flow_of(ref, "rate_flow_kg_s")) if v != "liggghts" else "-"
            cpus = [float(r["cpu_s"]) for r in rs if r.get("cpu_s", "-") != "-"]
            wall = statistics.median(cpus) if cpus else float("nan")
            print("%-14s %-16s %2d %d/%d/%-3d %.2f [%.2f,%.2f] %.3f+-%-9.3f %-19s %.3f+-%-9.3f %-19s %.3f+-%-9.3f %-19s"
                  " %-32s %.0f"
                  % (point, v, n, cnt["flow"], cnt["partial"], cnt["arch"], k / n, lo, hi, ma, sa, da, mf, sf, dm, mq,
                     sq, dq, arch_text(rs, ref), wall))
        print()
    cpu = [float(r["cpu_s"]) for r in rows if r.get("cpu_s", "-") != "-"]
    print("runs %d; CPU time of the %d runs that recorded it: %.2f core-hours (1 thread / 1 rank each); the last"
          " column is the median CPU s per run" % (len(rows), len(cpu), sum(cpu) / 3600))


def markdown(path):
    """The per-point table of docs/liggghts.md: retained mass over all runs, states, P(arch), rate over the flowing
    runs, and the difference from LIGGGHTS over all runs."""
    rows = read(path)
    by = {}
    for r in rows:
        by.setdefault(r["point"], {}).setdefault(r["variant"], []).append(r)
    print("| point | solver | n | flow/partial/arch | P(arch) [95 %] | P(arch) minus LIGGGHTS [95 %], Fisher p |"
          " retained kg, mean +- sd | minus LIGGGHTS +- s.e. | rate kg/s (flowing, n) | minus LIGGGHTS +- s.e. |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for point in sorted(by, key=lambda p: (float(p.split("_")[0][3:]), float(p.split("_")[1][3:-1]))):
        vs = by[point]
        ref_rows = vs.get("liggghts", [])
        ref = [float(r["retained_kg"]) for r in ref_rows]
        ref_q = [float(r["rate_flow_kg_s"]) for r in ref_rows if r["state"] == "flow"]
        for v in ["liggghts"] + sorted(x for x in vs if x != "liggghts"):
            if v not in vs:
                continue
            rs = vs[v]
            ret = [float(r["retained_kg"]) for r in rs]
            cnt = [sum(r["state"] == s for r in rs) for s in ("flow", "partial", "arch")]
            k = cnt[1] + cnt[2]
            lo, hi = wilson(k, len(rs))
            m, sd = mean_sd(ret)
            d = "-"
            if v != "liggghts" and len(ref) >= 2 and len(ret) >= 2:
                dd = statistics.mean(ret) - statistics.mean(ref)
                se = math.sqrt(statistics.variance(ret) / len(ret) + statistics.variance(ref) / len(ref))
                d = "%+.3f +- %.3f%s" % (dd, se, " *" if abs(dd) > 2 * se else "")
            q = [float(r["rate_flow_kg_s"]) for r in rs if r["state"] == "flow"]
            qs = "%.3f (%d)" % (statistics.mean(q), len(q)) if q else "-"
            dq = "-"
            if v != "liggghts" and len(ref_q) >= 2 and len(q) >= 2:
                dd = statistics.mean(q) - statistics.mean(ref_q)
                se = math.sqrt(statistics.variance(q) / len(q) + statistics.variance(ref_q) / len(ref_q))
                dq = "%+.3f +- %.3f%s" % (dd, se, " *" if abs(dd) > 2 * se else "")
            sds = "%.3f" % sd if len(ret) > 1 else "-"
            ad = arch_text(rs, ref_rows) if v != "liggghts" else "-"
            print("| %s | %s | %d | %d/%d/%d | %.2f [%.2f, %.2f] | %s | %.3f +- %s | %s | %s | %s |" % (
                point.replace("_", " "), v, len(rs), cnt[0], cnt[1], cnt[2], k / len(rs), lo, hi, ad, m, sds, d, qs,
                dq))


def confirm(path, point, seed_lo, seed_hi):
    """The pre-registered confirmation (bench/results/agreement_confirmation_rule.txt): on the seeds seed_lo..seed_hi
    of one point only, each variant's flowing discharge rate minus LIGGGHTS's, Welch s.e., confirmed beyond 2 s.e."""
    rows = [r for r in read(path) if r["point"] == point and int(seed_lo) <= int(r["seed"]) <= int(seed_hi)]
    rate = lambda v: [float(r["rate_flow_kg_s"]) for r in rows if r["variant"] == v and r["state"] == "flow"]
    ref = rate("liggghts")
    print("%s, seeds %s-%s: flowing discharge rate 0.05-0.55 s after opening, kg/s" % (point, seed_lo, seed_hi))
    for v in ["liggghts"] + sorted({r["variant"] for r in rows} - {"liggghts"}):
        q = rate(v)
        n_all = sum(r["variant"] == v for r in rows)
        line = "%-17s n %d (flowing %d)  %.4f +- %.4f" % (v, n_all, len(q), *mean_sd(q))
        if v != "liggghts" and len(q) >= 2 and len(ref) >= 2:
            d = statistics.mean(q) - statistics.mean(ref)
            se = math.sqrt(statistics.variance(q) / len(q) + statistics.variance(ref) / len(ref))
            line += "  minus LIGGGHTS %+.4f +- %.4f (%.1f s.e.)%s" % (d, se, d / se,
                                                                   "  confirmed" if abs(d) > 2 * se else "")
        print(line)


if __name__ == "__main__":
    if sys.argv[1] == "row":
        row(*sys.argv[2:10])
    elif sys.argv[1] == "upgrade":  # rows written before cpu_s was recorded get "-" there
        for line in sys.stdin:
            p = line.strip().split(",")
            if len(p) == len(COLUMNS) - 1:
                p.insert(COLUMNS.index("cpu_s"), "-")
            print(",".join(p))
    elif sys.argv[1] == "header":
        print(",".join(COLUMNS))
    elif sys.argv[1] == "summary":
        summary(sys.argv[2])
    elif sys.argv[1] == "markdown":
        markdown(sys.argv[2])
    elif sys.argv[1] == "confirm":
        confirm(*sys.argv[2:6])
    else:
        sys.exit("usage: agreement_matrix.py row H5 POINT VARIANT SEED WALL CPU COMMIT CASE | header | upgrade |"
                 " summary CSV | markdown CSV | confirm CSV POINT SEED_LO SEED_HI")
