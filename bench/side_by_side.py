#!/usr/bin/python3
"""Helper of bench/side_by_side.sh: reads run files (ours and imported LIGGGHTS runs) and prints the tables.
Needs Debian's python3-h5py and python3-numpy (python3-matplotlib for the plot)."""
import re
import statistics
import sys

import h5py


def run_summary(path):
    with h5py.File(path, "r") as f:
        s, m = f["summary"].attrs, f["metadata"].attrs
        return {"loss": float(s["mass_loss_kg"]), "initial": float(s["mass_initial_kg"]),
                "state": s["flow_state"].decode() if isinstance(s["flow_state"], bytes) else str(s["flow_state"]),
                "wall": float(m["wall_time_s"]), "steps": int(m["steps"]), "n": int(m["particle_count"]),
                # the time-stepping loop alone (run files before it was recorded: none)
                "loop": float(m["loop_time_s"]) if "loop_time_s" in m else None}


def mean_sd(v):
    return statistics.mean(v), (statistics.stdev(v) if len(v) > 1 else 0.0)


def agree(table):
    """table lines: config solver seed h5 [aor]"""
    rows = {}
    for line in open(table):
        p = line.split()
        if len(p) < 4:
            continue
        cfg, solver, seed, h5 = p[:4]
        s = run_summary(h5)
        s["aor"] = float(p[4]) if len(p) > 4 and p[4] != "-" else None
        rows.setdefault(cfg, {}).setdefault(solver, []).append((int(seed), s))
    print("%-22s %-9s %-5s %-11s %-11s %-8s %s" % ("opening / CED", "solver", "seed", "loss kg", "loss %", "state", "AOR deg"))
    for cfg, by in rows.items():
        for solver, runs in by.items():
            for seed, s in sorted(runs):
                print("%-22s %-9s %-5d %-11.4f %-11.1f %-8s %s" % (cfg, solver, seed, s["loss"], 100 * s["loss"] / s["initial"],
                                                                s["state"], "-" if s["aor"] is None else "%.1f" % s["aor"]))
    print()
    print("%-22s %-9s %-20s %-18s %s" % ("opening / CED", "solver", "loss kg mean +- sd", "states", "agreement"))
    for cfg, by in rows.items():
        stats = {}
        for solver, runs in by.items():
            losses = [s["loss"] for _, s in runs]
            stats[solver] = mean_sd(losses)
            states = ",".join(s["state"] for _, s in sorted(runs))
            print("%-22s %-9s %8.4f +- %-8.4f %-18s" % (cfg, solver, stats[solver][0], stats[solver][1], states))
        if len(stats) == 2:
            (m1, s1), (m2, s2) = stats.values()
            n = max(len(r) for r in by.values())
            scatter = max(s1, s2)
            se = ((s1 ** 2 + s2 ** 2) / n) ** 0.5
            ok = abs(m1 - m2) <= max(2 * se, scatter)
            st = [set(s["state"] for _, s in r) for r in by.values()]
            print("%-22s %-9s difference %.4f kg vs seed scatter %.4f kg (2 s.e. %.4f): %s; flow state %s" %
                  (cfg, "both", abs(m1 - m2), scatter, 2 * se, "AGREE within scatter" if ok else "DIFFER",
                   "same" if st[0] == st[1] else "differs"))


def before_after(p, tag):
    """The check `tag` around a run (side_by_side.sh writes 'tag:BEFORE:AFTER' after the repetition): the two
    strings, or None when absent (tables written before the check was added)."""
    for f in p[5:]:
        if f.startswith(tag + ":"):
            before, after = f[len(tag) + 1:].split(":")
            return before, after
    return None


def cpu_field(p):
    """The speed check: 'cpu:B0,B1:A0,A1', ms of fixed work on each CPU before and after the run; None if absent."""
    c = before_after(p, "cpu")
    return tuple([float(x) for x in v.split(",")] for v in c) if c else None


def lat_field(p):
    """The latency check: 'lat:B:A', the one-way latency of a cache line between CPUs 0 and 1 before and after the
    run, ns; None if absent."""
    c = before_after(p, "lat")
    return tuple(float(v) for v in c) if c else None


def check_ms(checks, cpus):
    """The ms of the given CPUs in the checks (each a (before, after) pair from cpu_field)."""
    return [c[k] for before_after in checks for c in before_after for k in cpus if k < len(c)]


def even(ms, limit):
    """True when every check took at most `limit` times the fastest."""
    return bool(ms) and max(ms) <= limit * min(ms)


def speed(table, uneven=0.15, near_ns=150.0):
    """table lines: case solver threads h5|wall:seconds:n:steps [repetition [cpu:before:after [lat:before:after]]]
    (LIGGGHTS: the sum of its loop times). Like for like: ours is rated by its loop time too (metadata loop_time_s);
    the rate over its whole run (start-up, packing read and run file included) is the extra column. With
    repetitions, the 2-thread efficiency rate(2) / (2 rate(1)) and the ratio ours / LIGGGHTS are also given per
    repetition (paired). With the CPU speed checks, the repetitions in which the CPUs the runs used all kept one
    speed (within `uneven`) are also summarised alone: the 1-thread runs use CPU 0, the 2-thread runs CPUs 0 and 1.
    With the latency checks, the efficiency is also summarised over the even repetitions whose 2-thread run had the
    two CPUs near (one-way latency below `near_ns` before and after it) and over those that had them far (at least
    `near_ns` both times): on the development VM it is 50-105 ns or about 250 ns."""
    data, whole, by_rep, cpu, lat = {}, {}, {}, {}, {}
    for line in open(table):
        p = line.split()
        if len(p) < 4:
            continue
        case, solver, threads, src = p[0], p[1], int(p[2]), p[3]
        if src.startswith("wall:"):
            _, wall, n, steps = src.split(":")
            rate = int(n) * int(steps) / float(wall)
        else:
            s = run_summary(src)
            rate = s["n"] * s["steps"] / (s["loop"] if s["loop"] else s["wall"])
            whole.setdefault((case, threads), []).append(s["n"] * s["steps"] / s["wall"])
        data.setdefault((case, threads), {}).setdefault(solver, []).append(rate)
        if len(p) > 4:
            by_rep.setdefault((case, solver, p[4]), {})[threads] = rate
            c = cpu_field(p)
            if c:
                cpu[(case, solver, p[4], threads)] = c
            c = lat_field(p)
            if c:
                lat[(case, solver, p[4], threads)] = c
    print("%-12s %-8s %-16s %-16s %-10s %-18s %s" % ("case", "threads", "ours p-steps/s", "LIGGGHTS p-st/s", "ratio",
                                                      "ours whole-run", "runs"))
    for (case, threads), by in sorted(data.items()):
        o = statistics.median(by.get("ours", [float("nan")]))
        l = statistics.median(by.get("liggghts", [float("nan")]))
        w = statistics.median(whole.get((case, threads), [float("nan")]))
        print("%-12s %-8d %-16.4g %-16.4g %-10.3g %-18.4g %d+%d (medians; p-steps/s over loop times)" %
              (case, threads, o, l, o / l, w, len(by.get("ours", [])), len(by.get("liggghts", []))))
    if not by_rep:
        return
    limit = 1.0 + uneven

    def summary(v):
        if not v:
            return "-"
        return "%.3f median (%.3f-%.3f), %d reps" % (statistics.median(v), min(v), max(v), len(v))

    cases = sorted(set(c for c, _ in data))
    reps = sorted(set(r for _, _, r in by_rep), key=lambda r: int(r) if r.isdigit() else r)
    print()
    print("%-12s %-8s %-36s %s" % ("case", "threads", "ours / LIGGGHTS, paired reps", "reps with the CPUs even"))
    for case in cases:
        for threads in (1, 2):
            ratio, ratio_even = [], []
            cpus = [0] if threads == 1 else [0, 1]
            for r in reps:
                o, l = by_rep.get((case, "ours", r), {}), by_rep.get((case, "liggghts", r), {})
                if threads not in o or threads not in l:
                    continue
                ratio.append(o[threads] / l[threads])
                checks = [cpu.get((case, s, r, threads)) for s in ("ours", "liggghts")]
                if all(checks) and even(check_ms(checks, cpus), limit):
                    ratio_even.append(ratio[-1])
            if ratio:
                print("%-12s %-8d %-36s %s" % (case, threads, summary(ratio), summary(ratio_even)))
    print()
    print("%-12s %-9s %-34s %-36s %-36s %-36s %s" % ("case", "solver", "2-thread efficiency, paired reps",
                                                     "reps with the CPUs even", "even, and the CPUs near",
                                                     "even, and the CPUs far", "of the medians"))
    for case in cases:
        for solver in ("ours", "liggghts"):
            eff, eff_even, eff_near, eff_far = [], [], [], []
            for r in reps:
                rr = by_rep.get((case, solver, r), {})
                if 1 not in rr or 2 not in rr:
                    continue
                eff.append(rr[2] / (2 * rr[1]))
                # Even: CPU 0 around the 1-thread run and both CPUs around the 2-thread run, all at one speed.
                c1, c2 = cpu.get((case, solver, r, 1)), cpu.get((case, solver, r, 2))
                if c1 and c2 and even(check_ms([c1], [0]) + check_ms([c2], [0, 1]), limit):
                    eff_even.append(eff[-1])
                    l2 = lat.get((case, solver, r, 2))
                    if l2 and max(l2) < near_ns:
                        eff_near.append(eff[-1])
                    elif l2 and min(l2) >= near_ns:
                        eff_far.append(eff[-1])
            if not eff:
                continue
            one, two = data.get((case, 1), {}).get(solver), data.get((case, 2), {}).get(solver)
            of_medians = statistics.median(two) / (2 * statistics.median(one)) if one and two else float("nan")
            print("%-12s %-9s %-34s %-36s %-36s %-36s %.3f" % (
                case, solver, summary(eff), summary(eff_even), summary(eff_near) if lat else "-",
                summary(eff_far) if lat else "-", of_medians))
    if cpu:
        print("(CPUs even: every speed check of the CPUs a repetition's runs used within %.2fx of the fastest; "
              "bench_cpu_speed)" % limit)
    if lat:
        v = sorted(x for pair in lat.values() for x in pair)
        print("(CPUs near: the one-way latency between CPUs 0 and 1 below %.0f ns before and after the 2-thread run, "
              "far: at least that both times; %d of %d checks were below, median of all %.0f ns; "
              "bench_cpu_speed --once-latency)" %
              (near_ns, sum(x < near_ns for x in v), len(v), statistics.median(v)))


def liggghts_loop_time(log):
    return sum(float(x) for x in re.findall(r"Loop time of ([0-9.eE+-]+)", open(log).read()))


def plot(csv, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [l.strip().split(",") for l in open(csv) if l[0].isdigit()]
    fig, ax = plt.subplots(figsize=(6, 4))
    for t in sorted(set(int(r[1]) for r in rows)):
        pts = sorted((int(r[0]), float(r[2])) for r in rows if int(r[1]) == t)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label="%d thread%s" % (t, "s" if t > 1 else ""))
    ax.set_xscale("log")
    ax.set_xlabel("particles")
    ax.set_ylabel("particle-steps / s (median)")
    ax.set_title("dd::Simulation throughput, settled cohesive bed")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=100)


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "summary":
        for p in sys.argv[2:]:
            print(run_summary(p))
    elif cmd == "agree":
        agree(sys.argv[2])
    elif cmd == "speed":
        speed(sys.argv[2])
    elif cmd == "looptime":
        print("%.4f" % liggghts_loop_time(sys.argv[2]))
    elif cmd == "plot":
        plot(sys.argv[2], sys.argv[3])
