"""Opaque surfaces in a Python render (issue 24): depth_in, color_in, a VTK
z-buffer with its clipping range, depth_out. Checked against independent
references: a depth cut of a box at one of its grid planes equals the box
clipped there (composited over the surface's colour); the z-buffer of a known
plane gives the distances of depth_in; Renderer.render equals the CLI's
--depth-in/--color-in/--depth-out bit for bit; every array layout equals the
packed float32 array bit for bit; bad input is a ValueError / TypeError
naming the argument and the pixel."""
import numpy as np
import pytest

import tetvr

SIZE = (40, 32)
TF = {"colors": [[0.0, 0.1, 0.3, 0.9], [3.0, 0.9, 0.6, 0.1]], "opacity": [[0.0, 0.4], [3.0, 0.9]], "unit_distance": 0.5}


def box(n=4, lo_x=0.0):
    """[lo_x, 1] x [0, 1]^2 on an n^3 grid of cubes, each split into six tetrahedra (Freudenthal: conforming),
    with the field x + y + z."""
    xs = np.linspace(0.0, 1.0, n + 1)
    k = int(round(lo_x * n))
    pts = np.array([[x, y, z] for z in xs for y in xs for x in xs[k:]], float)
    m = n + 1 - k
    idx = lambda i, j, l: (l * (n + 1) + j) * m + i
    tets = []
    for l in range(n):
        for j in range(n):
            for i in range(n - k):
                c = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1)], [(0, 0, 0), (1, 0, 0), (1, 0, 1), (1, 1, 1)], \
                    [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 1, 1)], [(0, 0, 0), (0, 1, 0), (0, 1, 1), (1, 1, 1)], \
                    [(0, 0, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1)], [(0, 0, 0), (0, 0, 1), (0, 1, 1), (1, 1, 1)]
                for t in c:
                    tets.append([idx(i + a, j + b, l + d) for a, b, d in t])
    return tetvr.Mesh(pts, np.array(tets), point_data={"f": pts.sum(axis=1)})


def side_camera(parallel=True):
    """Looking along -x at the box from x = 3."""
    return tetvr.Camera(position=(3.0, 0.5, 0.5), focal_point=(0.5, 0.5, 0.5), view_up=(0, 0, 1), view_angle=30.0,
                        parallel_projection=parallel, parallel_scale=0.75)


def plane_x_hits(cam, c):
    """Each pixel's ray (camera.hpp's rays, built here from the camera's definition) against the plane
    x = c, for side_camera's views along -x: the distance along the ray and the hit point."""
    w, h = SIZE
    pos = np.array(cam.position)
    d = np.array(cam.focal_point) - pos
    d /= np.linalg.norm(d)
    right = np.cross(d, cam.view_up)
    right /= np.linalg.norm(right)
    up = np.cross(right, d)
    i, j = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    nx, ny = 2 * i / w - 1, 1 - 2 * j / h
    if cam.parallel_projection:
        origin = pos + (nx[..., None] * cam.parallel_scale * w / h) * right + (ny[..., None] * cam.parallel_scale) * up
        dist = np.full((h, w), pos[0] - c)
        return dist, origin + dist[..., None] * d
    t = np.tan(np.radians(cam.view_angle) / 2)
    ray = d + (nx[..., None] * t * w / h) * right + (ny[..., None] * t) * up
    ray /= np.linalg.norm(ray, axis=-1)[..., None]
    dist = (c - pos[0]) / ray[..., 0]
    return dist, pos + dist[..., None] * ray


@pytest.fixture(scope="module")
def renderer():
    return tetvr.Renderer(box(), size=SIZE, threads=2)


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a, b), f"differs by up to {np.abs(a.astype(float) - b.astype(float)).max()}"


@pytest.mark.parametrize("parallel", [True, False])
def test_cut_at_a_grid_plane_equals_the_clipped_box(renderer, parallel):
    """A surface at x = 0.5 (a plane of the grid) seen from +x: the volume in front of it is the box
    clipped at x = 0.5, and the surface's colour shows through what is left."""
    cam = side_camera(parallel)
    w, h = SIZE
    dist, _ = plane_x_hits(cam, 0.5)
    color = np.zeros((h, w, 4), np.float32)
    color[...] = (0.2, 0.4, 0.6, 1.0)
    img = renderer.render(camera=cam, tf=TF, depth_in=dist.astype(np.float32), color_in=color)
    front = tetvr.render(box(lo_x=0.5), camera=cam, tf=TF, size=SIZE, threads=2)
    want = front + (1 - front[..., 3:4]) * color
    err = np.abs(img.astype(np.float64) - want).max()
    assert front[..., 3].max() > 0.2 and err < 1e-5, err


def test_no_surface_is_the_plain_image(renderer):
    cam = side_camera()
    plain = renderer.render(camera=cam, tf=TF)
    same(renderer.render(camera=cam, tf=TF, depth_in=np.full(SIZE[::-1], np.inf, np.float32)), plain)
    same(renderer.render(camera=cam, tf=TF, zbuffer=np.ones(SIZE[::-1]), clipping_range=(0.5, 9.0)), plain)


def layouts(a):
    """The same values as float64, big-endian, broadcast (stride 0), negative strides, Fortran order, lists."""
    flipped = np.ascontiguousarray(a[::-1])
    yield "float64", a.astype(np.float64)
    yield "big-endian", a.astype(">f4")
    yield "negative strides", flipped[::-1]
    yield "fortran", np.asfortranarray(a)
    yield "read-only", np.frombuffer(a.tobytes(), np.float32).reshape(a.shape)
    if (a == a.flat[0]).all():
        yield "broadcast", np.broadcast_to(np.float32(a.flat[0]), a.shape)


def test_every_layout_is_the_packed_array(renderer):
    cam = side_camera(False)
    h, w = SIZE[::-1]
    depth = (2.0 + 0.02 * np.arange(w)[None, :] + 0.01 * np.arange(h)[:, None]).astype(np.float32)
    color = np.random.default_rng(3).random((h, w, 4), np.float32)
    color[..., :3] *= color[..., 3:4]
    ref = renderer.render(camera=cam, tf=TF, depth_in=depth, color_in=color)
    assert ref[..., 3].max() > 0.2
    for name, d in layouts(depth):
        same(renderer.render(camera=cam, tf=TF, depth_in=d, color_in=color), ref)
    for name, c in layouts(color):
        same(renderer.render(camera=cam, tf=TF, depth_in=depth, color_in=c), ref)
    const = np.full((h, w), 2.25, np.float32)
    ref = renderer.render(camera=cam, tf=TF, depth_in=const)
    for name, d in layouts(const):
        same(renderer.render(camera=cam, tf=TF, depth_in=d), ref)


def test_zbuffer_of_a_plane_is_its_distance(renderer):
    """A parallel camera's window z is linear in the distance: z = (d - near) / (far - near), row 0 at the top."""
    cam = side_camera(True)
    near, far = 1.0, 5.0
    h, w = SIZE[::-1]
    dist = np.full((h, w), 2.5, np.float32)
    dist[: h // 2] = np.inf  # the top half: nothing drawn (z = 1)
    z = np.where(np.isinf(dist), 1.0, (dist - near) / (far - near)).astype(np.float32)
    a = renderer.render(camera=cam, tf=TF, zbuffer=z, clipping_range=(near, far))
    b = renderer.render(camera=cam, tf=TF, depth_in=dist)
    assert np.abs(a - b).max() < 1e-6
    assert np.abs(a[: h // 2] - b[: h // 2]).max() == 0


def test_depth_out(renderer):
    cam = side_camera(True)
    img, depth = renderer.render(camera=cam, tf=TF, depth_out=0.5)
    assert isinstance(img, tetvr.Image) and depth.shape == SIZE[::-1] and depth.dtype == np.float32
    same(img, renderer.render(camera=cam, tf=TF))
    reached = img[..., 3] >= 0.5
    assert reached.any() and (~reached).any()
    # Where the opacity reaches 0.5 the depth lies inside the box (from x = 1 to x = 0, 2 to 3 from the eye).
    assert np.all((depth[reached] >= 2.0 - 1e-5) & (depth[reached] <= 3.0 + 1e-5)), depth[reached]
    assert np.isinf(depth[~reached]).all()
    _, d1 = renderer.render(camera=cam, tf=TF, depth_out=True)
    same(d1, depth)


def test_cli_depth_in_color_in_depth_out(renderer, cli, tmp_path):
    import json
    import os
    import subprocess

    from conftest import CLI

    m = box()
    vtk = tmp_path / "box.vtk"
    with open(vtk, "w") as f:  # legacy ASCII VTK: the CLI reads the same points and tets
        f.write("# vtk DataFile Version 3.0\nbox\nASCII\nDATASET UNSTRUCTURED_GRID\n")
        f.write(f"POINTS {len(m.points)} double\n" + "\n".join(" ".join(repr(float(c)) for c in p) for p in m.points))
        f.write(f"\nCELLS {len(m.tets)} {5 * len(m.tets)}\n" + "\n".join("4 " + " ".join(map(str, t)) for t in m.tets))
        f.write(f"\nCELL_TYPES {len(m.tets)}\n" + "\n".join("10" for _ in m.tets))
        f.write(f"\nPOINT_DATA {len(m.points)}\nSCALARS f double 1\nLOOKUP_TABLE default\n")
        f.write("\n".join(repr(float(v)) for v in m.point_data["f"]) + "\n")
    cam = side_camera(False)
    h, w = SIZE[::-1]
    depth = (2.2 + 0.02 * np.arange(w)[None, :]).repeat(h, 0).astype(np.float32)
    depth[:4] = np.inf
    color = np.zeros((h, w, 4), np.float32)
    color[...] = (0.5, 0.25, 0.125, 1.0)
    np.save(tmp_path / "d.npy", depth)
    np.save(tmp_path / "c.npy", color)
    (tmp_path / "cam.json").write_text(cam.to_json())
    (tmp_path / "tf.json").write_text(json.dumps(TF))
    subprocess.run([CLI, "render", str(vtk), "--field", "f", "--size", f"{w}x{h}", "--camera", str(tmp_path / "cam.json"),
                    "--tf", str(tmp_path / "tf.json"), "--depth-in", str(tmp_path / "d.npy"), "--color-in",
                    str(tmp_path / "c.npy"), "--depth-out", str(tmp_path / "out_depth.npy"), "--raw",
                    str(tmp_path / "out.npy"), "--out", "", "--no-table", "--threads", "2"], check=True,
                   stderr=subprocess.DEVNULL, env=dict(os.environ, TETVR_THREADS="2"))
    img, d = tetvr.render(tetvr.read(str(vtk)), field="f", camera=cam, tf=TF, size=SIZE, depth_in=depth,
                          color_in=color, depth_out=0.5, threads=2)
    same(img, np.load(tmp_path / "out.npy"))
    same(d, np.load(tmp_path / "out_depth.npy"))


@pytest.mark.parametrize("kw, kind, text", [
    ({"depth_in": np.zeros((3, 3), np.float32)}, ValueError, "depth_in: expected shape (32, 40) for a 40x32 image, got (3, 3)"),
    ({"depth_in": "x"}, TypeError, "depth_in: expected numbers"),
    ({"depth_in": np.where(np.eye(32, 40) > 0, np.nan, 1.0)}, ValueError, "depth_in: NaN at pixel (x=0, y=0)"),
    ({"depth_in": -np.ones((32, 40))}, ValueError, "depth_in: -1.0 at pixel (x=0, y=0)"),
    ({"zbuffer": np.ones((32, 40))}, ValueError, "zbuffer: needs clipping_range"),
    ({"zbuffer": np.full((32, 40), 1.5), "clipping_range": (1, 2)}, ValueError, "zbuffer: 1.5 at pixel (x=0, y=0)"),
    ({"zbuffer": np.ones((32, 40)), "clipping_range": (2, 1)}, ValueError, "clipping_range (2.0, 1.0)"),
    ({"zbuffer": np.ones((32, 40)), "clipping_range": (0, 1)}, ValueError, "0 < near < far"),
    ({"zbuffer": np.ones((32, 40)), "clipping_range": (np.nan, 1)}, ValueError, "clipping_range near is nan"),
    ({"zbuffer": np.ones((32, 40)), "depth_in": np.ones((32, 40)), "clipping_range": (1, 2)}, ValueError, "give one"),
    ({"clipping_range": (1, 2)}, ValueError, "clipping_range: only with zbuffer"),
    ({"color_in": np.ones((32, 40, 4), np.float32)}, ValueError, "color_in: needs depth_in or zbuffer"),
    ({"depth_in": np.ones((32, 40)), "color_in": np.ones((32, 40, 4), np.uint8)}, TypeError, "img / 255"),
    ({"depth_in": np.ones((32, 40)), "color_in": np.full((32, 40, 4), 2.0)}, ValueError, "color_in: [2.0, 2.0, 2.0, 2.0] at pixel (x=0, y=0)"),
    ({"depth_in": np.ones((32, 40)), "color_in": np.ones((32, 41, 4))}, ValueError, "color_in: expected shape (32, 40, 4)"),
    ({"depth_out": 0}, ValueError, "depth_out 0.0: expected an opacity in (0, 1]"),
    ({"depth_out": 1.5}, ValueError, "depth_out 1.5"),
    ({"depth_out": float("nan")}, ValueError, "depth_out is nan"),
])
def test_bad_geometry_names_the_argument(renderer, kw, kind, text):
    with pytest.raises(kind) as e:
        renderer.render(camera=side_camera(False), tf=TF, **kw)
    assert text in str(e.value), str(e.value)
    assert "std::" not in str(e.value)
    renderer.render(camera=side_camera(False), tf=TF)  # still usable
