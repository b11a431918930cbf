"""The PLOT3D reader against VTK's own (vtkMultiBlockPLOT3DReader, auto-detection on; VTK comes with
PyVista): small files in every layout written here, and the Blunt Fin, Oxygen Post and Combustor.
tetvr's side goes through the CLI (`tetvr split GRID --q Q`, VTK XML), so this test needs no module."""
import os
import struct
import subprocess

import numpy as np
import pytest

from conftest import CLI, DATA, ROOT

vtk = pytest.importorskip("vtk")
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402

BLUNTFIN = os.path.join(ROOT, "share", "data", "bluntfin")
FUNCTIONS = {110: "Pressure", 120: "Temperature", 153: "VelocityMagnitude", 200: "Velocity"}


def vtk_read(xyz, q):
    r = vtk.vtkMultiBlockPLOT3DReader()
    r.SetXYZFileName(xyz)
    r.SetQFileName(q)
    r.AutoDetectFormatOn()
    for f in FUNCTIONS:
        r.AddFunction(f)
    r.Update()
    out = r.GetOutput()
    blocks = [out.GetBlock(i) for i in range(out.GetNumberOfBlocks())]
    assert blocks and all(b is not None for b in blocks), f"VTK did not read {xyz}"
    return blocks


def tetvr_read(xyz, q, tmp):
    out = os.path.join(tmp, "p3d.pvtu")
    subprocess.run([CLI, "split", xyz, "--q", q, "--pieces", "1", "--mode", "round-robin", "--out", out], check=True,
                   stderr=subprocess.DEVNULL)
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(os.path.join(tmp, "p3d_0.vtu"))
    r.Update()
    return r.GetOutput()


def compare(xyz, q, tmp):
    if not os.path.exists(CLI):
        pytest.skip(f"{CLI}: build the CLI first")
    blocks = vtk_read(xyz, q)
    mine = tetvr_read(xyz, q, str(tmp))
    pts = vtk_to_numpy(mine.GetPoints().GetData())
    base, cell_base = 0, 0
    conn = vtk_to_numpy(mine.GetCells().GetConnectivityArray())
    offs = vtk_to_numpy(mine.GetCells().GetOffsetsArray())
    ids = mine.GetPointData().GetArray("GlobalNodeIds")  # a piece keeps the points its cells use
    order = vtk_to_numpy(ids).astype(np.int64) if ids is not None else np.arange(len(pts))
    for b in blocks:
        n = b.GetNumberOfPoints()
        local = np.nonzero((order >= base) & (order < base + n))[0]
        theirs = order[local] - base
        np.testing.assert_array_equal(pts[local], vtk_to_numpy(b.GetPoints().GetData())[theirs])
        for name in ["Density", "Momentum", "StagnationEnergy", *FUNCTIONS.values()]:
            want = vtk_to_numpy(b.GetPointData().GetArray(name)).astype(np.float64)[theirs]
            got = vtk_to_numpy(mine.GetPointData().GetArray(name))[local]
            np.testing.assert_allclose(got, want, rtol=2e-6, atol=2e-6 * max(1.0, np.abs(want).max()), err_msg=name)
        # Cells: VTK's, less those VTK hides (a blanked point).
        ghost = b.GetCellData().GetArray("vtkGhostType")
        hidden = vtk_to_numpy(ghost) & 32 if ghost is not None else np.zeros(b.GetNumberOfCells(), int)
        kept = np.nonzero(hidden == 0)[0]
        ug = vtk.vtkAppendFilter()  # VTK's own cells of the block, as arrays
        ug.AddInputData(b)
        ug.Update()
        u = ug.GetOutput()
        uc, uo = vtk_to_numpy(u.GetCells().GetConnectivityArray()), vtk_to_numpy(u.GetCells().GetOffsetsArray())
        size = int(uo[kept[0] + 1] - uo[kept[0]])
        assert (uo[kept + 1] - uo[kept] == size).all()
        want = uc[uo[kept][:, None] + np.arange(size)]
        span = slice(offs[cell_base], offs[cell_base + len(kept)])
        got = order[conn[span]].reshape(-1, size) - base
        np.testing.assert_array_equal(got, want)
        types = vtk_to_numpy(mine.GetCellTypes())[cell_base:cell_base + len(kept)]
        assert (types == u.GetCellType(int(kept[0]))).all()
        cell_base += len(kept)
        base += n
    assert cell_base == mine.GetNumberOfCells()


def writer(big, markers, dbl):
    e = ">" if big else "<"
    rec = (lambda p: struct.pack(e + "i", len(p)) + p + struct.pack(e + "i", len(p))) if markers else (lambda p: p)
    real = lambda v: struct.pack(e + ("%dd" if dbl else "%df") % len(v), *v)
    ints = lambda v: struct.pack(e + "%di" % len(v), *v)
    return rec, real, ints


def tiny(tmp, big, markers, dbl, iblank, multi):
    rec, real, ints = writer(big, markers, dbl)
    grids = [(3, 2, 2), (2, 3, 4)] if multi else [(3, 2, 2)]
    x = q = b""
    if multi:
        x += rec(ints([len(grids)]))
        q += rec(ints([len(grids)]))
    x += rec(ints([d for g in grids for d in g]))
    q += rec(ints([d for g in grids for d in g]))
    for g, (a, b, c) in enumerate(grids):
        I, J, K = np.meshgrid(np.arange(a), np.arange(b), np.arange(c), indexing="ij")
        f = lambda v: list(v.transpose(2, 1, 0).ravel())  # i fastest
        p = real(f(I + 10.0 * g + 0.25 * J) + f(J + 0.5 * I) + f(1.5 * K + 0.125 * J))
        if iblank:
            blank = np.ones((a, b, c), int)
            blank[0, 0, 0] = 0 if g == 1 else 1
            blank[:, :, -1][blank[:, :, -1] == 1] = -1 if g == 1 else 1
            p += ints([int(v) for v in f(blank)])
        x += rec(p)
        q += rec(real([0.5 + g, 1.0, 1000.0, 2.5]))
        rho = 1 + 0.5 * I + 0.25 * J + 0.125 * K + g
        q += rec(real(f(rho) + f(0.5 * I) + f(0.25 * J) + f(-0.5 * K - 0.25) + f(10.0 + I + J + K)))
    xp, qp = os.path.join(tmp, "t.xyz"), os.path.join(tmp, "t.q")
    open(xp, "wb").write(x)
    open(qp, "wb").write(q)
    return xp, qp


LAYOUTS = [(big, markers, dbl, iblank, multi) for big in (True, False) for markers in (False, True)
           for dbl in (False, True) for iblank in (False, True) for multi in (False, True)]


@pytest.mark.parametrize("layout", LAYOUTS, ids=lambda l: "_".join(
    n for n, v in zip(("be", "fortran", "f64", "iblank", "multi"), l) if v) or "le_c_f32")
def test_layout_like_vtk(tmp_path, layout):
    compare(*tiny(str(tmp_path), *layout), tmp_path)


@pytest.mark.parametrize("name,xyz,q", [
    ("bluntfin", os.path.join(BLUNTFIN, "bluntfinxyz.bin"), os.path.join(BLUNTFIN, "bluntfinq.bin")),
    ("post", os.path.join(DATA, "oxygen_post_tet", "postxyz.bin"), os.path.join(DATA, "oxygen_post_tet", "postq.bin")),
    ("combustor", os.path.join(DATA, "combustor_tet", "combxyz.bin"), os.path.join(DATA, "combustor_tet", "combq.bin")),
])
def test_dataset_like_vtk(tmp_path, name, xyz, q):
    if not os.path.exists(xyz):
        pytest.skip(f"{xyz}: the shared data is not here")
    compare(xyz, q, tmp_path)
