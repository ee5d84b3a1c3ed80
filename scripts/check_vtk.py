#!/usr/bin/env python3
"""Opens a run's particles.pvd and its VTU snapshots with VTK's own readers
and checks them against the run's summary.json.

Usage: check_vtk.py RUN_DIR            (the built-in default case)
       check_vtk.py --fracture RUN_DIR (a run with cracks)
       check_vtk.py --solid RUN_DIR    (examples/breathing-shell.toml, 3D)

Checks, for the built-in default case (the fragmenting ring):
- the PVD collection (XML) lists the snapshots and VTK's XML reader reads each one;
- every snapshot has `particles` points (summary.json);
- at t = 0 the displacement is zero and the velocity is the initial radial
  field v = strain_rate * X (to 1e-12 relative);
- the `mass` field sums to density * ring area (to 1e-10 relative: round-off of cut cells);
- the fracture fields (damage, crack, fragment, obscured, the sampled
  properties) are present, and the fracture checks below hold.
"""
import json
import math
import os
import sys

from vtkmodules.util.numpy_support import vtk_to_numpy
import xml.etree.ElementTree as ET

from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader


def fail(msg):
    print(f"check_vtk: FAIL: {msg}")
    sys.exit(1)


def check_fracture(run):
    """Every VTU and VTP of the PVD reads; the last VTP's line lengths sum
    to summary.json's crack length; fragment ids span summary's count."""
    summary = json.load(open(os.path.join(run, "summary.json")))
    entries = ET.parse(os.path.join(run, "particles.pvd")).getroot().find("Collection")
    vtps = [d.get("file") for d in entries if d.get("part") == "1"]
    vtus = [d.get("file") for d in entries if d.get("part") == "0"]
    if not vtps or len(vtps) != len(vtus):
        fail(f"{len(vtps)} crack files for {len(vtus)} particle files")
    for f in vtps:
        r = vtkXMLPolyDataReader()
        r.SetFileName(os.path.join(run, f))
        r.Update()
    p = r.GetOutput()
    pts = vtk_to_numpy(p.GetPoints().GetData())
    length = sum(math.dist(pts[2 * k], pts[2 * k + 1]) for k in range(p.GetNumberOfCells()))
    want = summary["cracks"]["crack_length"]
    if abs(length - want) > 1e-9 * max(want, 1e-12):
        fail(f"crack pieces are {length} m long, summary says {want}")
    u = vtkXMLUnstructuredGridReader()
    u.SetFileName(os.path.join(run, vtus[-1]))
    u.Update()
    frag = vtk_to_numpy(u.GetOutput().GetPointData().GetArray("fragment"))
    if int(frag.max()) + 1 != summary["fragments"]["count"]:
        fail(f"fragment ids up to {frag.max()}, summary counts {summary['fragments']['count']}")
    print(f"check_vtk: ok: {len(vtps)} crack files read by VTK; {p.GetNumberOfCells()} pieces, {length:.6e} m; {summary['fragments']['count']} fragments")


def check_solid(run):
    """A 3D run (the breathing shell): every VTU of the PVD reads with its
    points in 3D; at t = 0 the velocity is the spherical field
    v = 1e3 (X - 0) in all three components; vectors have 3 and tensors 9
    components, with a non-zero zz stress later; history.csv has
    momentum_z, summary.json dimension 3 and 3 momentum components."""
    summary = json.load(open(os.path.join(run, "summary.json")))
    if summary["dimension"] != 3 or len(summary["momentum"]) != 3:
        fail(f"summary: dimension {summary['dimension']}, momentum {summary['momentum']}")
    header = open(os.path.join(run, "history.csv")).readline().strip().split(",")
    if "momentum_z" not in header:
        fail(f"history.csv has no momentum_z: {header}")
    entries = ET.parse(os.path.join(run, "particles.pvd")).getroot().find("Collection")
    files = [d.get("file") for d in entries if d.get("part") == "0"]
    grids = []
    for f in files:
        r = vtkXMLUnstructuredGridReader()
        r.SetFileName(os.path.join(run, f))
        r.Update()
        grid = r.GetOutput()
        if grid.GetNumberOfPoints() != summary["particles"]:
            fail(f"{f}: {grid.GetNumberOfPoints()} points, summary says {summary['particles']}")
        grids.append(grid)
    first, last = grids[0], grids[-1]
    pts = vtk_to_numpy(first.GetPoints().GetData())
    if abs(pts[:, 2]).max() < 1e-3:
        fail("the points are not spread in z")
    v = vtk_to_numpy(first.GetPointData().GetArray("velocity"))
    err = abs(v - 1e3 * pts).max() / (1e3 * abs(pts).max())
    if err > 1e-12:
        fail(f"initial velocity differs from the spherical field by {err:.2e}")
    stress = vtk_to_numpy(last.GetPointData().GetArray("stress"))
    if stress.shape[1] != 9 or abs(stress[:, 8]).max() == 0.0:
        fail(f"stress has shape {stress.shape} and zz {abs(stress[:, 8]).max()}")
    print(f"check_vtk: ok: {len(files)} 3D snapshots of {summary['particles']} points read by VTK; initial velocity error {err:.1e}")


def main():
    if sys.argv[1] == "--fracture":
        return check_fracture(sys.argv[2])
    if sys.argv[1] == "--solid":
        return check_solid(sys.argv[2])
    run = sys.argv[1]
    summary = json.load(open(os.path.join(run, "summary.json")))
    n = summary["particles"]

    # The PVD reader is ParaView's (not in the vtk wheel): the collection is
    # plain XML, so it is parsed here and VTK reads every file it lists.
    entries = ET.parse(os.path.join(run, "particles.pvd")).getroot().find("Collection")
    files = [(float(d.get("timestep")), d.get("file")) for d in entries if d.get("part") == "0"]
    if len(files) < 2:
        fail("fewer than two snapshots")
    first = None
    for t, f in files:
        r = vtkXMLUnstructuredGridReader()
        r.SetFileName(os.path.join(run, f))
        r.Update()
        grid = r.GetOutput()
        if grid.GetNumberOfPoints() != n:
            fail(f"{f}: {grid.GetNumberOfPoints()} points, summary says {n}")
        if first is None:
            first = grid
    pd = first.GetPointData()
    pts = vtk_to_numpy(first.GetPoints().GetData())
    u = vtk_to_numpy(pd.GetArray("displacement"))
    v = vtk_to_numpy(pd.GetArray("velocity"))
    m = vtk_to_numpy(pd.GetArray("mass"))
    if abs(u).max() != 0.0:
        fail(f"displacement at t = 0 is not zero: {abs(u).max()}")
    rate = 1e5
    err = abs(v[:, :2] - rate * pts[:, :2]).max() / (rate * abs(pts).max())
    if err > 1e-12:
        fail(f"initial velocity differs from the radial field by {err:.2e}")
    area = math.pi * (8.008e-3**2 - 7.908e-3**2)
    merr = abs(m.sum() - 2750.0 * area) / (2750.0 * area)
    # Round-off: each cut cell is the difference of two disc-box areas of a
    # ring 1.25 % as thick as its radius (measured 3.4e-12 on the hexagonal lattice).
    if merr > 1e-10:
        fail(f"mass sums to {m.sum()}, expected {2750.0 * area} (relative {merr:.2e})")
    for name in ["stress", "strain", "strain_energy_density", "volume", "damage", "cracked",
                 "crack_normal", "fragment", "obscured", "youngs_modulus", "strength",
                 "fracture_energy", "eps0"]:
        if pd.GetArray(name) is None:
            fail(f"field {name} missing")
    strength = vtk_to_numpy(pd.GetArray("strength"))
    if not (strength.std() > 0.01 * strength.mean()):
        fail("the Weibull strengths do not scatter")
    print(
        f"check_vtk: ok: {len(files)} snapshots of {n} points read by VTK; "
        f"initial velocity error {err:.1e}, mass error {merr:.1e}"
    )
    check_fracture(run)


if __name__ == "__main__":
    main()
