#!/usr/bin/env python3
"""Renders the last snapshot of a run to a PNG: particles (reference
positions plus displacement x MAG) coloured by fragment, cracked particles
marked, crack pieces drawn (red: fully open, orange: cohesive).

Usage: render.py RUN_DIR OUT.png [--magnify MAG] [--title TITLE]
Needs the `vtk` and `matplotlib` packages (pip install vtk matplotlib).
"""
import argparse
import os
import xml.etree.ElementTree as ET

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("out")
    ap.add_argument("--magnify", type=float, default=1.0)
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    coll = ET.parse(os.path.join(a.run, "particles.pvd")).getroot().find("Collection")
    last = {}
    for d in coll:
        last[d.get("part")] = (float(d.get("timestep")), d.get("file"))
    t, vtu = last["0"]
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(os.path.join(a.run, vtu))
    r.Update()
    g = r.GetOutput()
    pts = vtk_to_numpy(g.GetPoints().GetData())
    pd = g.GetPointData()
    u = vtk_to_numpy(pd.GetArray("displacement"))
    x = pts[:, :2] - u[:, :2] + a.magnify * u[:, :2]
    frag = vtk_to_numpy(pd.GetArray("fragment")) if pd.GetArray("fragment") else None
    cracked = vtk_to_numpy(pd.GetArray("cracked")) if pd.GetArray("cracked") else None
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, s=2, c=frag if frag is not None else "0.5", cmap="tab20", linewidths=0)
    if cracked is not None:
        m = cracked == 1.0
        ax.scatter(x[m, 0] * 1e3, x[m, 1] * 1e3, s=6, c="k", marker="x", linewidths=0.6, label="cracked particles")
    if "1" in last:
        pr = vtkXMLPolyDataReader()
        pr.SetFileName(os.path.join(a.run, last["1"][1]))
        pr.Update()
        p = pr.GetOutput()
        if p.GetNumberOfPoints() > 0:
            cp = vtk_to_numpy(p.GetPoints().GetData())
            dmg = vtk_to_numpy(p.GetCellData().GetArray("damage"))
            for k in range(p.GetNumberOfCells()):
                seg = cp[2 * k : 2 * k + 2]
                ax.plot(seg[:, 0] * 1e3, seg[:, 1] * 1e3, color="r" if dmg[k] >= 1.0 else "orange", lw=1.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{a.title}  t = {t * 1e6:.1f} us".strip())
    if cracked is not None:
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
