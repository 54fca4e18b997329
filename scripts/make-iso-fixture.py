#!/usr/bin/env python3
"""Writes tests/golden/iso_fixture.csv: a fixed, synthetic results table shaped like the paper's sweep
(mu_pp 0.3..1.1 x mu_r 0.4..1.2, openings 90/120/150 mm, CED 300k and 700k, smooth responses with small
deterministic noise, overlap near mu_pp = 0.7, mu_r = 0.8 at 700k, two masked runs). Only needed to change
the fixture; the checked-in CSV is what the tests read."""
import math, random, sys

rng = random.Random(42)
out = sys.argv[1] if len(sys.argv) > 1 else "tests/golden/iso_fixture.csv"
cols = ["run_id", "status", "slot_width_m", "friction_pp", "rolling_friction", "ced_j_m3", "aed_j_m3",
        "mass_loss_kg", "shear_angle_left_deg", "shear_angle_right_deg", "aor_left_deg", "aor_right_deg",
        "flow_state", "message"]
rows = []
for ced in (3e5, 7e5):
    shift = 0.0 if ced == 7e5 else 2.5          # weaker cohesion: more mass loss, flatter heaps
    for slot in (0.09, 0.12, 0.15):
        for i in range(9):
            for j in range(9):
                x, y = 0.3 + 0.1 * i, 0.4 + 0.1 * j
                dx, dy = x - 0.7, y - 0.8
                n = lambda s: rng.gauss(0, s)
                if slot == 0.15:
                    m = 7.79 + shift - 6.0 * dx - 3.0 * dy - 2.0 * dx * dx + n(0.03)
                    a = 30.1 - 2 * shift + 4 * dx + 25 * dy + 6 * dx * dy + n(0.2)
                    s = 84.51 + 25 * dx - 8 * dy + n(0.3)
                    arch = False
                elif slot == 0.12:
                    m = 7.23 + shift - 3.0 * dx - 7.0 * dy + 2.0 * dy * dy + n(0.03)
                    a = 28.7 - 2 * shift + 22 * dx + 6 * dy + n(0.2)
                    s = 78.57 + 20 * dx + 15 * dy + n(0.3)
                    arch = False
                else:
                    arch = 1.2 * x + y > 1.55 - 0.5 * shift
                    m = (0.45 + n(0.03)) if arch else (3.5 - 2 * dx + n(0.1))
                    a = (1.5 + n(0.2)) if arch else (20 + 5 * dy + n(0.3))
                    s = float("nan")
                rid = "%s-%d-%d-%d" % ("a" if ced == 7e5 else "b", int(slot * 1000), i, j)
                status, msg = "ok", ""
                if ced == 7e5 and slot == 0.15 and (i, j) == (6, 2):
                    status, msg = "unstable", "overlap guard tripped at step 41210"
                if ced == 7e5 and slot == 0.12 and (i, j) == (0, 8):
                    status, msg = "failed", "exit code 134"
                def f(v):
                    return "nan" if math.isnan(v) else "%.6g" % v
                sl, sr = (s + n(0.2), s + n(0.2)) if not math.isnan(s) else (s, s)
                rows.append([rid, status, "%g" % slot, "%g" % round(x, 3), "%g" % round(y, 3), "%g" % ced,
                             "%g" % ced, f(m), f(sl), f(sr), f(a + n(0.3)), f(a + n(0.3)),
                             "arching" if arch else "flow", msg])
with open(out, "w") as fh:
    fh.write(",".join(cols) + "\n")
    for r in rows:
        fh.write(",".join(r) + "\n")
