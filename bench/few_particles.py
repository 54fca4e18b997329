#!/usr/bin/python3
"""Helper of bench/few_particles.sh: the largest distance between the same particle in two run files over the
snapshots both have (matched by label), mm. Usage: few_particles.py OURS.h5 LIGGGHTS.h5 SCENARIO AED HISTORY"""
import sys

import h5py
import numpy as np


def label(g):
    v = g.attrs["label"]
    return v.decode() if isinstance(v, bytes) else v


a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
theirs = {label(g): g for g in b["snapshots"].values()}
worst, where = 0.0, "-"
for g in a["snapshots"].values():
    if label(g) in theirs:
        d = np.linalg.norm(g["position_m"][:] - theirs[label(g)]["position_m"][:], axis=1).max() * 1e3
        if d > worst:
            worst, where = d, label(g)
print("%-6s %-8s %-17s %-22.3f %s" % (sys.argv[3], sys.argv[4], sys.argv[5], worst, where))
