#!/usr/bin/env python3
"""Draws the crack pieces of a ring run unrolled (arc length along the mean
circle against the distance from the inner face), from the run's last
cracks_*.vtp: red where a piece is fully open, else coloured by its opening
(`damage` = delta_max / delta_c, dark = shut). Also prints the cracking
events of crack_events.csv by kind and by the angle of their normal to the
hoop direction (10-degree bins).

Usage: unrolled_ring.py RUN_DIR OUT.png ARC_FROM ARC_TO --ring INNER OUTER
       (arc window in mm from the +x axis; radii in m; a ring centred at
       the origin). Needs the `vtk` and `matplotlib` packages.
"""
import collections
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from crack_pieces import last_pieces  # noqa: E402


def events(run):
    path = os.path.join(run, "crack_events.csv")
    if not os.path.exists(path):
        return
    bins = collections.Counter()
    kinds = collections.Counter()
    for r in csv.DictReader(open(path)):
        x, y = float(r["x"]), float(r["y"])
        nx, ny = float(r["normal_x"]), float(r["normal_y"])
        rad = math.hypot(x, y)
        cos = abs(nx * (-y / rad) + ny * (x / rad))
        bins[(r["kind"], int(math.degrees(math.acos(min(1.0, cos))) // 10) * 10)] += 1
        kinds[r["kind"]] += 1
    print("events:", dict(kinds))
    for (kind, a), n in sorted(bins.items()):
        print(f"  {kind:12} normal {a:2d}-{a + 10:2d} degrees off hoop: {n}")


def main():
    args = sys.argv[1:]
    if "--ring" not in args or len(args) != 7:
        print(__doc__)
        sys.exit(2)
    k = args.index("--ring")
    inner, outer = float(args[k + 1]), float(args[k + 2])
    del args[k : k + 3]
    run, out, s0, s1 = args[0], args[1], float(args[2]), float(args[3])
    name, pts, conn, damage = last_pieces(run, "unrolled_ring")
    mean = 0.5 * (inner + outer)

    def unroll(p):
        return np.arctan2(p[:, 1], p[:, 0]) * mean * 1e3, (np.hypot(p[:, 0], p[:, 1]) - inner) * 1e6

    sa, ra = unroll(pts[conn[:, 0]])
    sb, rb = unroll(pts[conn[:, 1]])
    fig, ax = plt.subplots(figsize=(16, 4))
    for i in np.where((sa > s0) & (sa < s1))[0]:
        full = damage[i] >= 1.0
        ax.plot([sa[i], sb[i]], [ra[i], rb[i]], color="red" if full else plt.cm.viridis(damage[i]), lw=2 if full else 1)
    ax.set_xlim(s0, s1)
    ax.set_ylim(-0.05 * (outer - inner) * 1e6, 1.05 * (outer - inner) * 1e6)
    ax.set_xlabel("arc (mm)")
    ax.set_ylabel("from the inner face (um)")
    ax.set_title(f"{name}: red fully open, else by opening (dark shut)")
    fig.savefig(out, dpi=80, bbox_inches="tight")
    print(f"wrote {out}")
    events(run)


if __name__ == "__main__":
    main()
