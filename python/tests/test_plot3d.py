"""tetvr.read(grid, q=solution): the PLOT3D Blunt Fin as the CLI reads it (--q), bit for bit."""
import os

import numpy as np
import pytest

import tetvr

from conftest import ROOT

BLUNTFIN = os.path.join(ROOT, "share", "data", "bluntfin")
XYZ, Q = os.path.join(BLUNTFIN, "bluntfinxyz.bin"), os.path.join(BLUNTFIN, "bluntfinq.bin")


def test_read_with_solution_has_vtk_fields():
    mesh = tetvr.read(XYZ, q=Q)
    for name in ("Density", "Momentum", "StagnationEnergy", "Pressure", "VelocityMagnitude"):
        assert name in mesh.fields
    assert "37479 cells" in repr(mesh)
    assert tetvr.read(XYZ).fields == []  # the grid alone


def test_render_equals_cli_raw(cli, tmp_path):
    mesh = tetvr.read(XYZ, q=Q)
    img = tetvr.render(mesh, field="density", view="+z", size=(64, 40))  # the old lowercase name
    ref = cli([XYZ, "--q", Q, "--field", "Density", "--view", "+z", "--size", "64x40"], str(tmp_path))
    assert np.array_equal(np.asarray(img), ref)


def test_bad_solution_is_a_clear_error(tmp_path):
    cut = tmp_path / "cut.q"
    cut.write_bytes(open(Q, "rb").read()[:1000])
    with pytest.raises(ValueError, match="cut.q: byte .*truncated"):
        tetvr.read(XYZ, q=cut)
    with pytest.raises(FileNotFoundError):
        tetvr.read(XYZ, q=tmp_path / "missing.q")


def test_native_and_split_cells_equal_the_cli(cli, tmp_path):
    """Hexahedra are rendered with their own field by default; split_cells=True is --split-cells."""
    mesh = tetvr.read(XYZ, q=Q)
    native = np.asarray(tetvr.render(mesh, field="Density", view="iso", size=(48, 32)))
    split = np.asarray(tetvr.render(mesh, field="Density", view="iso", size=(48, 32), split_cells=True))
    args = [XYZ, "--q", Q, "--field", "Density", "--view", "iso", "--size", "48x32"]
    assert np.array_equal(native, cli(args, str(tmp_path)))
    assert np.array_equal(split, cli(args + ["--split-cells"], str(tmp_path)))
    assert not np.array_equal(native, split)  # two different fields: trilinear and piecewise linear
    assert np.abs(native - split).max() < 0.2
