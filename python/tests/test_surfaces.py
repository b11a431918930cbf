"""tetvr.Surface from Python (issue 24): the boundary and isosurfaces of a box
against their analytic shapes; tetvr's own rasterised surfaces in a render
against the same surface given as depth_in with its analytic distance and
shaded colour; triangles from arrays and files; bad input named; and
surfaces_from_cli as `tetvr render --surface ... --surface-opacity` draws it,
bit for bit."""
import os
import subprocess

import numpy as np
import pytest

import tetvr
from test_geometry import SIZE, TF, box, plane_x_hits, side_camera


def test_boundary_of_a_box():
    s = tetvr.Surface.boundary(box(4))
    assert s.n_triangles == 6 * 4 * 4 * 2  # each face of the box: 4 x 4 squares, two triangles each
    assert s.bounds == (0.0, 1.0, 0.0, 1.0, 0.0, 1.0)
    p = s.points[s.triangles]  # (m, 3, 3)
    on_face = np.isclose(p, 0.0).all(axis=1) | np.isclose(p, 1.0).all(axis=1)  # all 3 corners on one face
    assert on_face.any(axis=1).all()


def test_walls_of_a_box():
    """boundary:x=1 (the faces whose corners all have x = 1) and boundary:x=0..0.5 on a point array, and the
    region of a cell array's cells."""
    m = box(4)
    m.point_data["x"] = m.points[:, 0].copy()
    wall = tetvr.Surface.boundary(m, "x", value=1.0)
    assert wall.n_triangles == 4 * 4 * 2 and np.all(wall.points[:, 0] == 1.0)
    # The face x = 0 and the halves x <= 0.5 of the four side faces.
    assert tetvr.Surface.boundary(m, "x", range=(0.0, 0.5)).n_triangles == 4 * 4 * 2 + 4 * (2 * 4 * 2)
    cx = m.points[m.tets].mean(axis=1)[:, 0]
    m.cell_data["left"] = (cx < 0.5).astype(np.float64)
    region = tetvr.Surface.boundary(m, "left", value=1.0)  # the half box x <= 0.5: 16 + 4 * 8 + 16 squares
    assert region.n_triangles == 2 * (16 + 4 * 8 + 16) and region.points[:, 0].max() == 0.5
    with pytest.raises(ValueError, match="give value= or range="):
        tetvr.Surface.boundary(m, "x")


def test_isosurface_of_a_linear_field_is_exact():
    s = tetvr.Surface.isosurface(box(4), "f", 1.3)  # f = x + y + z: the plane x + y + z = 1.3
    assert s.n_triangles > 20
    assert np.abs(s.points.astype(np.float64).sum(axis=1) - 1.3).max() < 1e-6
    assert tetvr.Surface.isosurface(box(4), "f", 7.0).n_triangles == 0


def flat(color):
    """A style without shading: the colour as it is (ambient 1, diffuse 0)."""
    return {"color": color, "ambient": 1.0, "diffuse": 0.0}


@pytest.mark.parametrize("parallel", [True, False])
def test_rasterised_surface_is_the_surface_as_depth_in(parallel):
    """An isosurface of x at 0.6 seen from +x, opaque and unshaded, equals depth_in at the plane's analytic
    distance with its colour (as test_geometry's cut)."""
    m = box(4)
    m.point_data["x"] = m.points[:, 0].copy()
    r = tetvr.Renderer(m, field="f", size=SIZE, threads=2)
    cam = side_camera(parallel)
    iso = tetvr.Surface.isosurface(m, "x", 0.6)
    img = r.render(camera=cam, tf=TF, surfaces=[(iso, flat((0.2, 0.4, 0.6)))])
    w, h = SIZE
    dist, o = plane_x_hits(cam, 0.6)
    inside = (o[..., 1] > 1e-3) & (o[..., 1] < 1 - 1e-3) & (o[..., 2] > 1e-3) & (o[..., 2] < 1 - 1e-3)
    dist = np.where(inside, dist, np.inf).astype(np.float32)
    color = np.zeros((h, w, 4), np.float32)
    color[inside] = (0.2, 0.4, 0.6, 1.0)
    want = r.render(camera=cam, tf=TF, depth_in=dist, color_in=color)
    err = np.abs(img - want)[inside].max()
    assert inside.sum() > 100 and err < 1e-5, err


def test_opaque_boundary_hides_the_volume():
    """From outside, the box's opaque boundary stops every ray at the box: the bone colour, lit head on."""
    m = box(4)
    r = tetvr.Renderer(m, size=SIZE, threads=2)
    img = r.render(camera=side_camera(True), tf=TF, surfaces=[tetvr.Surface.boundary(m)])
    bone = np.array(tetvr._tetvr.surface_color("bone", "test"), np.float32)
    covered = img[..., 3] > 0
    assert covered.sum() > 100
    assert np.allclose(img[covered], np.append(bone, 1.0), atol=1e-6), img[covered][:3]  # ambient + diffuse = 1


def test_surfaces_from_arrays_files_and_pyvista(tmp_path):
    tri = tetvr.Surface(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float64), np.array([[0, 1, 2]]))
    assert tri.n_triangles == 1 and tri.points.dtype == np.float32
    stl = tmp_path / "t.stl"
    stl.write_text("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                   "endloop\nendfacet\nendsolid t\n")
    f = tetvr.Surface.read(stl)
    assert f.n_triangles == 1 and f.bounds[:4] == (0.0, 1.0, 0.0, 1.0)
    pv = pytest.importorskip("pyvista")
    s = tetvr.Surface.from_pyvista(pv.Cube())
    assert s.n_triangles == 12


@pytest.mark.parametrize("call, kind, text", [
    (lambda: tetvr.Surface(np.zeros((3, 3)), np.array([[0, 1, 3]])), ValueError, "point index 3 outside [0, 3)"),
    (lambda: tetvr.Surface(np.zeros((3, 3)), np.zeros((1, 3))), TypeError, "triangles: expected integer indices"),
    (lambda: tetvr.Surface(np.zeros((3, 2)), np.array([[0, 1, 2]])), ValueError, "points"),
    (lambda: tetvr.Surface.read("/nonexistent.stl"), FileNotFoundError, "/nonexistent.stl"),
    (lambda: tetvr.Surface.isosurface(box(2), "nope", 1.0), ValueError, "nope"),
    (lambda: tetvr.Surface.isosurface(box(2), "f", float("nan")), ValueError, "must be finite"),
    (lambda: tetvr.render(box(2), size=SIZE, surfaces=["boundary"]), TypeError, "surfaces[0]: expected a tetvr.Surface"),
    (lambda: tetvr.render(box(2), size=SIZE, surfaces=[(tetvr.Surface.boundary(box(2)), {"opacity": 0})]),
     ValueError, "surfaces[0] opacity 0.0: must lie in (0, 1]"),
    (lambda: tetvr.render(box(2), size=SIZE, surfaces=[(tetvr.Surface.boundary(box(2)), {"colour": "red"})]),
     TypeError, "unknown style key 'colour'"),
    (lambda: tetvr.render(box(2), size=SIZE, surfaces=[(tetvr.Surface.boundary(box(2)), {"color": "nocolour"})]),
     ValueError, "nocolour"),
])
def test_bad_surfaces_are_named(call, kind, text):
    with pytest.raises(kind) as e:
        call()
    assert text in str(e.value) and "std::" not in str(e.value), str(e.value)


def test_surfaces_from_cli_is_the_cli(cli, tmp_path):
    from conftest import CLI

    post = os.path.join(os.path.dirname(__file__), "..", "..", "data", "vtk_post_small", "post.vtk")
    mesh = tetvr.read(post)
    lo, hi = mesh.tetrahedra("Pressure").scalar_range
    specs = ["boundary", f"iso:Pressure={lo + 0.6 * (hi - lo)!r}",
             f"boundary:Pressure={lo + 0.2 * (hi - lo)!r}..{lo + 0.7 * (hi - lo)!r}:red"]
    cam = tetvr.Camera.preset("iso", mesh, aspect=SIZE[0] / SIZE[1])
    (tmp_path / "cam.json").write_text(cam.to_json())
    for opacity in (None, 0.4):
        img = tetvr.render(mesh, field="Pressure", size=SIZE, camera=cam, threads=2,
                           surfaces=tetvr.surfaces_from_cli(mesh, specs, opacity))
        args = [CLI, "render", post, "--field", "Pressure", "--size", f"{SIZE[0]}x{SIZE[1]}", "--camera",
                str(tmp_path / "cam.json"), "--raw", str(tmp_path / "o.npy"), "--out", "", "--no-table", "--threads", "2"]
        for s in specs:
            args += ["--surface", s]
        if opacity is not None:
            args += ["--surface-opacity", str(opacity)]
        subprocess.run(args, check=True, stderr=subprocess.DEVNULL)
        assert np.array_equal(img, np.load(tmp_path / "o.npy")), opacity
