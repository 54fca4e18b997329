#!/usr/bin/env python3
"""The upper box of a draw-down run file over time: the bulk (farther than 2 diameters from the front and back
walls) at every snapshot, and the layer that adhesion holds on the front wall at the last one (docs/angles.md,
"Depth regions"). Needs h5py, numpy and matplotlib (Debian: python3-h5py python3-matplotlib).

Usage: scripts/paper-crater-figure.py RUN.h5 OUT.png
"""
import os
import sys

import h5py
import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main(run_path, out_path):
    with h5py.File(run_path, "r") as f:
        geo = f["geometry"].attrs
        half_w, half_d, height = geo["upper_width_m"] / 2, geo["upper_depth_m"] / 2, geo["upper_height_m"]
        snaps = sorted(f["snapshots"].keys())
        frames = []
        for name in snaps:
            s = f["snapshots"][name]
            frames.append((s.attrs["label"], float(s.attrs["time_s"]), s["position_m"][:], s["radius_m"][:]))
    d = 2 * np.median(frames[-1][3])
    # The walls are extended to hold a fill taller than the box (docs/case-file.md, "Filling"): show all of it.
    top_m = max(height, max(float(np.max(p[:, 2] + r)) for _, _, p, r in frames))
    fig, axes = plt.subplots(1, len(frames) + 1, figsize=(3.2 * (len(frames) + 1), 4.2), sharey=True)
    for ax, (label, t, p, _) in zip(axes, frames):
        upper = p[:, 2] > 0
        bulk = upper & (np.abs(p[:, 1]) < half_d - 2 * d)
        ax.scatter(p[bulk, 0] * 1e3, p[bulk, 2] * 1e3, s=0.3, c="tab:brown")
        ax.set_title(f"{label}\n{upper.sum()} particles in the box", fontsize=9)
    label, t, p, _ = frames[-1]
    front = (p[:, 2] > 0) & (p[:, 1] < -half_d + d)
    axes[-1].scatter(p[front, 0] * 1e3, p[front, 2] * 1e3, s=0.3, c="tab:blue")
    axes[-1].set_title(f"{label}: front wall layer\n{front.sum()} centres within 1 d", fontsize=9)
    for ax in axes:
        ax.set_xlim(-half_w * 1e3, half_w * 1e3)
        ax.set_ylim(0, top_m * 1e3)
        ax.axhline(height * 1e3, color="0.4", lw=0.8, ls="--")
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
    axes[0].set_ylabel("z above the upper floor (mm)")
    fig.suptitle(f"{run_path.split('/')[-1]}: upper box, bulk (brown) and front wall layer (blue); dashed: top of the box",
                 fontsize=10)
    fig.tight_layout()
    tmp = out_path + ".tmp.png"  # published only when complete
    fig.savefig(tmp, dpi=60)
    os.replace(tmp, out_path)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
