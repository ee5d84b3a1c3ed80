#!/usr/bin/env python3
"""Where a run's cohesive dissipation sits: reads the last cracks_*.vtp of a
run directory and tabulates the fully open length and the partly open
pieces by opening fraction (`damage` = delta_max / delta_c, which for the
linear law is also the fraction of G_c a piece has dissipated).

With `--ring INNER OUTER` (radii, m; a ring centred at the origin) it
also groups the pieces into crack lines by angle (a new line where the
angular gap between piece midpoints exceeds `--gap`, default 2e-5 m of
arc) and counts the lines whose fully open pieces cover the whole radial
thickness, listing the radial cover (um from the inner face) of a few
that do not.

Usage: crack_pieces.py RUN_DIR FRACTURE_ENERGY [--ring INNER OUTER [--gap ARC]]
       (FRACTURE_ENERGY in J/m^2; 2D: J/m per m of crack)
"""
import glob
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader


def last_pieces(run, tool):
    """The crack pieces of a run's last cracks_*.vtp: its name, the points,
    each piece's two point indices and its `damage` (exits naming `tool`
    when the run has none)."""
    files = sorted(glob.glob(f"{run}/cracks_*.vtp"))
    if not files:
        print(f"{tool}: no cracks_*.vtp in {run}")
        sys.exit(1)
    r = vtkXMLPolyDataReader()
    r.SetFileName(files[-1])
    r.Update()
    pd = r.GetOutput()
    damage = vtk_to_numpy(pd.GetCellData().GetArray("damage"))
    pts = vtk_to_numpy(pd.GetPoints().GetData())
    ends = np.array([[pd.GetCell(i).GetPointId(0), pd.GetCell(i).GetPointId(1)] for i in range(pd.GetNumberOfCells())])
    return files[-1], pts, ends, damage


def lines_through(a, b, full, ri, ro, gap):
    """Crack lines (pieces grouped by midpoint angle) and their radial cover."""
    ra, rb = np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1])
    mid = np.arctan2(0.5 * (a[:, 1] + b[:, 1]), 0.5 * (a[:, 0] + b[:, 0]))
    order = np.argsort(mid)
    step = gap / (0.5 * (ri + ro))
    groups, cur = [], [order[0]]
    for i in order[1:]:
        if mid[i] - mid[cur[-1]] > step:
            groups.append(cur)
            cur = []
        cur.append(i)
    groups.append(cur)
    through, partial = 0, []
    tol = 1e-4 * (ro - ri)
    for grp in groups:
        cover = []
        for lo, hi in sorted((min(ra[i], rb[i]), max(ra[i], rb[i])) for i in grp if full[i]):
            if cover and lo <= cover[-1][1] + tol:
                cover[-1][1] = max(cover[-1][1], hi)
            else:
                cover.append([lo, hi])
        if any(lo <= ri + tol and hi >= ro - tol for lo, hi in cover):
            through += 1
        elif cover:
            partial.append([(round(float(lo - ri) * 1e6, 1), round(float(hi - ri) * 1e6, 1)) for lo, hi in cover])
    print(f"crack lines: {len(groups)}, {through} fully open across the thickness ({(ro - ri) * 1e6:.1f} um)")
    for p in partial[:8]:
        print(f"  part-open line, fully open over (um from the inner face): {p}")


def main():
    args = sys.argv[1:]
    ring = None
    gap = 2e-5
    if "--gap" in args:
        k = args.index("--gap")
        gap = float(args[k + 1])
        del args[k : k + 2]
    if "--ring" in args:
        k = args.index("--ring")
        ring = (float(args[k + 1]), float(args[k + 2]))
        del args[k : k + 3]
    if len(args) != 2:
        print(__doc__)
        sys.exit(2)
    run, g = args[0], float(args[1])
    name, pts, ends, damage = last_pieces(run, "crack_pieces")
    length = np.linalg.norm(pts[ends[:, 1]] - pts[ends[:, 0]], axis=1)
    full = damage >= 1.0
    print(f"{name}: {len(length)} pieces")
    print(f"fully open: {length[full].sum() * 1e3:.3f} mm, G_c x length {g * length[full].sum():.4f}")
    partly = ~full
    print(f"partly open: {length[partly].sum() * 1e3:.3f} mm, dissipated {g * (length[partly] * damage[partly]).sum():.4f}")
    bins = [0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0]
    for lo, hi in zip(bins[:-1], bins[1:]):
        m = partly & (damage >= lo) & (damage < hi)
        print(f"  opening {lo:.1f}-{hi:.1f} of delta_c: {length[m].sum() * 1e3:.3f} mm, dissipated {g * (length[m] * damage[m]).sum():.4f}")
    if ring is not None and len(length):
        lines_through(pts[ends[:, 0], :2], pts[ends[:, 1], :2], full, ring[0], ring[1], gap)


if __name__ == "__main__":
    main()
