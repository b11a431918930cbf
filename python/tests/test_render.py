"""The Python API against the CLI (bit for bit), numpy round trips, meshio and PyVista."""
import json
import os
import threading
import time

import numpy as np
import pytest

import tetvr

from conftest import DERIVED, ROOT


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype == np.float32
    diff = np.abs(a.astype(np.float64) - b.astype(np.float64)).max()
    assert np.array_equal(a, b), f"differs from the CLI's --raw by up to {diff}"


# Scenes: (Python keyword arguments, the same as CLI flags).
SCENES = [
    ({"view": "+x", "size": (64, 56), "parallel": True}, ["--view", "+x", "--size", "64x56", "--parallel"]),
    ({"view": "iso", "size": (80, 60)}, ["--view", "iso", "--size", "80x60"]),
    ({"view": "-z", "size": (48, 48), "zoom": 2.5, "field": "Pressure"},
     ["--view", "-z", "--size", "48x48", "--zoom", "2.5", "--field", "Pressure"]),
    ({"view": "+y", "size": (64, 64), "tf": "viridis", "early_termination": 0.99, "threads": 3},
     ["--view", "+y", "--size", "64x64", "--early-termination", "0.99", "--threads", "1"]),
]


@pytest.mark.parametrize("kw,flags", SCENES, ids=["ortho_x", "iso", "zoom_pressure", "viridis_threads"])
def test_render_equals_cli_raw(post_path, cli, tmp_path, kw, flags):
    mesh = tetvr.read(post_path)
    img = tetvr.render(mesh, **kw)
    assert isinstance(img, np.ndarray) and img.shape == (kw["size"][1], kw["size"][0], 4)
    if kw.get("tf") == "viridis":  # the CLI's default TF is viridis with the same opacity ramp, 9 colour points
        flags = flags + ["--tf", str(tmp_path / "tf.json")]
        b = tetvr.Renderer(mesh, size=kw["size"]).bounds
        diag = float(np.linalg.norm(np.array(b[1::2]) - np.array(b[0::2])))
        tf = tetvr.transfer_function("viridis", tetvr.Renderer(mesh).scalar_range, diag)
        (tmp_path / "tf.json").write_text(json.dumps(tf))
    same(img, cli([post_path, *flags], str(tmp_path)))


def test_camera_and_tf_files_as_the_cli_reads_them(post_path, cli, tmp_path):
    mesh = tetvr.read(post_path)
    cam = tetvr.Camera.preset("iso", mesh).zoom(1.7)
    cam.view_angle = 25.0
    (tmp_path / "cam.json").write_text(cam.to_json())
    tf = {"colors": [[0.0, 0, 0, 1], [0.5, 1, 1, 1], [1.0, 1, 0, 0]], "opacity": [[0.0, 0], [0.4, 0.3], [1.0, 0.9]]}
    (tmp_path / "tf.json").write_text(json.dumps(tf))
    img = tetvr.render(mesh, camera=tetvr.Camera.load(tmp_path / "cam.json"), tf=str(tmp_path / "tf.json"),
                       size=(72, 64), tf_rescale=True)
    same(img, cli([post_path, "--camera", str(tmp_path / "cam.json"), "--tf", str(tmp_path / "tf.json"),
                   "--tf-rescale", "--size", "72x64"], str(tmp_path)))
    # A dict is the same as the file.
    same(tetvr.render(mesh, camera=cam.to_dict(), tf=tf, size=(72, 64), tf_rescale=True), img)


def test_paraview_preset_file_without_unit_distance(post_path, cli, tmp_path):
    preset = [{"Name": "Blue Orange", "ColorSpace": "Lab",
               "RGBPoints": [0, 0.1, 0.2, 0.8, 0.5, 0.9, 0.9, 0.9, 1, 0.9, 0.5, 0.1], "Points": [0, 0, 0.5, 0, 1, 0.8, 0.5, 0]}]
    p = tmp_path / "preset.json"
    p.write_text(json.dumps(preset))
    mesh = tetvr.read(post_path)
    img = tetvr.render(mesh, tf=str(p), tf_rescale=True, size=(40, 40))
    same(img, cli([post_path, "--tf", str(p), "--tf-rescale", "--size", "40x40"], str(tmp_path)))


def test_numpy_round_trip_is_the_file_render(post_path):
    """The arrays of a read mesh, handed back as numpy arrays (a strided view too), draw the same image."""
    mesh = tetvr.read(post_path)
    tets = mesh.tetrahedra("Pressure")
    pts, cells, s = tets.points(), tets.tets(), tets.scalars()
    assert pts.shape == (tets.n_nodes, 3) and cells.shape == (tets.n_cells, 4) and s.shape == (tets.n_nodes,)
    want = tetvr.render(mesh, field="Pressure", size=(64, 64))
    wide = np.zeros((len(pts), 5), np.float32)  # points as columns of a wider array: read in place
    wide[:, 1:4] = pts
    for p in (pts, wide[:, 1:4], pts.astype(np.float64)):
        m = tetvr.Mesh(p, cells.astype(np.int64), point_data={"Pressure": s})
        same(tetvr.render(m, size=(64, 64)), want)


def test_cell_data_from_arrays():
    # Two tets sharing a face, a value per cell: drawn piecewise constant.
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], float)
    tets = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])
    m = tetvr.Mesh(pts, tets, cell_data={"c": np.array([1.0, 5.0])})
    r = tetvr.Renderer(m, size=(32, 32))
    assert r.scalar_range == (1.0, 5.0) and r.field == "c"
    img = r.render(view="iso")
    assert img[..., 3].max() > 0
    assert r.stats["segments"] > 0 and len(r.stats["ranks"]) == 1


def test_meshio_mixed_cells_as_the_file(tmp_path, cli):
    meshio = pytest.importorskip("meshio")
    # A hexahedron, a wedge and a tetrahedron: split into tets as the readers do.
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1],
                    [2, 0, 0], [2, 1, 0], [2, 0, 1], [2, 1, 1], [1, 0.5, 2]], float)
    cells = [("hexahedron", np.array([[0, 1, 2, 3, 4, 5, 6, 7]])), ("wedge", np.array([[1, 8, 9, 5, 10, 11]])),
             ("tetra", np.array([[4, 5, 6, 12]]))]
    m = meshio.Mesh(pts, cells, point_data={"t": pts[:, 0] + 2 * pts[:, 2]}, cell_data={"id": [[1.0], [2.0], [3.0]]})
    mesh = tetvr.Mesh.from_meshio(m)
    assert set(mesh.fields) == {"t", "id"}
    img = tetvr.render(mesh, field="t", size=(48, 40), view="iso")
    path = tmp_path / "mixed.vtu"
    meshio.write(path, m)
    same(img, tetvr.render(tetvr.read(path), field="t", size=(48, 40), view="iso"))
    same(img, cli([str(path), "--field", "t", "--size", "48x40"], str(tmp_path)))
    cells_img = tetvr.render(mesh, field="id", size=(48, 40))
    same(cells_img, cli([str(path), "--field", "id", "--size", "48x40"], str(tmp_path)))


def test_pyvista_grid_as_the_file(tmp_path, cli):
    pv = pytest.importorskip("pyvista")
    grid = pv.ImageData(dimensions=(5, 4, 3), spacing=(0.5, 0.4, 0.3)).cast_to_unstructured_grid()
    grid.point_data["f"] = np.sin(np.asarray(grid.points)[:, 0] * 3) + np.asarray(grid.points)[:, 2]
    mesh = tetvr.Mesh.from_pyvista(grid)
    img = tetvr.render(mesh, field="f", size=(40, 40), view="+y")
    path = str(tmp_path / "grid.vtu")
    grid.save(path)
    same(img, cli([path, "--field", "f", "--size", "40x40", "--view", "+y"], str(tmp_path)))


def test_renderer_many_frames_fields_and_time_steps(post_path):
    t = tetvr.read(post_path).tetrahedra("Pressure")
    s = t.scalars()
    mesh = tetvr.Mesh(t.points(), t.tets(), point_data={"Pressure": s, "twice": 2 * s + 1})
    r = tetvr.Renderer(mesh, field="Pressure", size=(48, 48), threads=2)
    assert r.setup["threads"] == 2
    a = r.render(view="+x")
    b = r.render(view="+x", size=(40, 30))
    assert b.shape == (30, 40, 4)
    # Another field of the same mesh, then back: the first image again.
    r.set_scalars(field="twice")
    assert r.field == "twice" and r.scalar_range == (float(np.float32(2 * s + 1).min()), float(np.float32(2 * s + 1).max()))
    same(r.render(view="+x", size=(48, 48)), tetvr.render(mesh, field="twice", view="+x", size=(48, 48)))
    r.set_scalars(field="Pressure")
    same(r.render(view="+x", size=(48, 48)), a)
    # New values as an array (a time step) give the image of a fresh renderer.
    r.set_scalars(2 * s + 1, field="step2")
    same(r.render(view="+x"), tetvr.render(mesh, field="twice", view="+x", size=(48, 48)))


def test_repr_png_and_to_png(post_path, tmp_path):
    img = tetvr.render(tetvr.read(post_path), size=(32, 24))
    png = img._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    tetvr.to_png(img, tmp_path / "a.png", background=(0, 0, 0))
    assert (tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"


def test_render_releases_the_gil(post_path):
    mesh = tetvr.read(os.path.join(DERIVED, "oxygen_post_tet", "post_tet.vtk")) if os.path.exists(
        os.path.join(DERIVED, "oxygen_post_tet", "post_tet.vtk")) else tetvr.read(post_path)
    r = tetvr.Renderer(mesh, size=(600, 600), threads=1)
    ticks = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    before = ticks[0]
    t0 = time.time()
    r.render(view="iso")
    elapsed = time.time() - t0
    during = ticks[0] - before
    stop.set()
    t.join()
    # A thread sleeping 1 ms per tick makes ~ elapsed / 1.1 ms ticks if the render lets it run.
    assert elapsed > 0.05, "render too short to tell"
    assert during >= 0.3 * elapsed / 0.0011, f"{during} ticks in {elapsed:.3f} s: the GIL was held"


def test_ctrl_c_stops_a_long_render(post_path):
    import _thread

    path = os.path.join(DERIVED, "oxygen_post_tet", "post_tet.vtk")
    mesh = tetvr.read(path if os.path.exists(path) else post_path)
    r = tetvr.Renderer(mesh, size=(1600, 1600), threads=1)
    t0 = time.time()
    r.render(view="iso", size=(64, 64))  # warm
    timer = threading.Timer(0.1, _thread.interrupt_main)
    timer.start()
    t0 = time.time()
    with pytest.raises(KeyboardInterrupt):
        r.render(view="iso", size=(1600, 1600))
    stopped = time.time() - t0
    assert stopped < 1.5, f"took {stopped:.2f} s to stop"
    # The renderer still works.
    assert r.render(view="+x", size=(32, 32)).shape == (32, 32, 4)


def test_pvtu_pieces_read_as_one_mesh(post_path, tmp_path):
    import subprocess

    from conftest import CLI

    if not os.path.exists(CLI):
        pytest.skip(f"{CLI}: build the CLI first (make)")
    pvtu = str(tmp_path / "post.pvtu")
    subprocess.run([CLI, "split", post_path, "--pieces", "3", "--out", pvtu], check=True, stdout=subprocess.DEVNULL)
    whole = tetvr.render(tetvr.read(post_path), field="Pressure", size=(48, 40), early_termination=1.0)
    pieces = tetvr.render(tetvr.read(pvtu), field="Pressure", size=(48, 40), early_termination=1.0)
    assert np.abs(np.asarray(pieces) - np.asarray(whole)).max() <= 1e-6
