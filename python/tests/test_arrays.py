"""Any numpy array: byte order, strides (0 and negative too), Fortran order,
read-only, any integer or float dtype, meshio's and PyVista's arrays as they
come. Each layout must draw the image of the packed array bit for bit; what
is not numbers (complex, object, wrong shape) raises TypeError / ValueError
naming the argument, never std:: text."""
import json

import numpy as np
import pytest

import tetvr
from tetvr import _tetvr

SIZE = (56, 48)


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype == np.float32
    assert np.array_equal(a, b), f"differs by up to {np.abs(a.astype(float) - b.astype(float)).max()}"


@pytest.fixture(scope="module")
def packed(post_path):
    t = tetvr.read(post_path).tetrahedra("Pressure")
    pts, cells, s = t.points(), t.tets(), t.scalars()
    assert pts.flags.c_contiguous and cells.flags.c_contiguous
    img = tetvr.render(tetvr.Mesh(pts, cells, point_data={"Pressure": s}), view="iso", size=SIZE)
    assert img[..., 3].max() > 0.1  # something drawn: a layout read wrongly cannot pass by accident
    return pts, cells, s, img


def negative(a):
    """The same values in the same order, through negative strides."""
    r = a[::-1].copy()
    v = r[::-1]
    assert v.strides[0] < 0
    return v


def readonly(a):
    a = a.copy()
    a.setflags(write=False)
    return a


def wide_rows(a):
    """Every other row of a twice-as-long array: a row stride of two rows."""
    w = np.zeros((2 * len(a),) + a.shape[1:], a.dtype)
    w[::2] = a
    return w[::2]


def columns(a):
    """The columns of a wider array (the components adjacent, rows 2 items apart)."""
    w = np.zeros((len(a), a.shape[1] + 2), a.dtype)
    w[:, 1:-1] = a
    return w[:, 1:-1]


LAYOUTS = {
    "big_endian": lambda a: a.astype(a.dtype.newbyteorder(">")),
    "fortran": np.asfortranarray,
    "readonly": readonly,
    "negative_strides": negative,
    "row_stride": wide_rows,
    "float64_int64": lambda a: a.astype(np.float64 if a.dtype.kind == "f" else np.int64),
}


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_layouts_draw_the_packed_image(packed, layout):
    pts, cells, s, want = packed
    f = LAYOUTS[layout]
    m = tetvr.Mesh(f(pts), f(cells), point_data={"Pressure": f(s)})
    same(tetvr.render(m, view="iso", size=SIZE), want)


def test_columns_and_small_dtypes(packed):
    pts, cells, s, want = packed
    same(tetvr.render(tetvr.Mesh(columns(pts), columns(cells), point_data={"Pressure": s}), view="iso", size=SIZE),
         want)
    # Index dtypes the core has no reader for are converted once (exact).
    small = np.uint16 if len(pts) < 65536 else None
    if small is not None:
        same(tetvr.render(tetvr.Mesh(pts, cells.astype(small), point_data={"Pressure": s}), view="iso", size=SIZE),
             want)
    # (n, 1) values are one component (as VTK and meshio hold them), not a vector's magnitude.
    same(tetvr.render(tetvr.Mesh(pts, cells, point_data={"Pressure": s[:, None]}), view="iso", size=SIZE), want)


def test_zero_strides(packed):
    """np.broadcast_to gives a stride of 0: a valid numpy stride, read as one repeated value (not as packed)."""
    pts, cells, s, want = packed
    n = len(pts)
    c = np.float32(s[n // 2])
    zero = np.broadcast_to(c, (n,))
    assert zero.strides == (0,)
    r = tetvr.Renderer(tetvr.Mesh(pts, cells, point_data={"c": zero}), size=SIZE)
    assert r.scalar_range == (float(c), float(c))
    # The constant field's image equals the packed constant array's.
    tf = {"colors": [[float(c) - 1, 0, 0, 1], [float(c) + 1, 1, 0, 0]], "opacity": [[float(c) - 1, 0], [float(c) + 1, 1]]}
    packed_const = tetvr.Renderer(tetvr.Mesh(pts, cells, point_data={"c": np.full(n, c)}), size=SIZE)
    same(r.render(view="iso", tf=tf), packed_const.render(view="iso", tf=tf))
    # Time steps through set_scalars, zero-stride too, then the real field again.
    r.set_scalars(np.broadcast_to(np.float32(2.5), (n,)))
    assert r.scalar_range == (2.5, 2.5)
    r.set_scalars(s)
    same(r.render(view="iso"), want)
    # Zero-stride cells: one tetrahedron repeated (the same as the packed repetition).
    rep = np.broadcast_to(cells[7], (5, 4))
    assert rep.strides[0] == 0
    same(tetvr.render(tetvr.Mesh(pts, rep, point_data={"Pressure": s}), view="iso", size=SIZE),
         tetvr.render(tetvr.Mesh(pts, np.tile(cells[7], (5, 1)), point_data={"Pressure": s}), view="iso", size=SIZE))


def test_the_binding_itself_reads_zero_and_odd_strides(packed):
    """The extension, called without the Python layer's conversions, copies what an ArrayView cannot describe."""
    pts, cells, s, want = packed
    opts = {"width": SIZE[0], "height": SIZE[1]}
    cam = tetvr.Camera.preset("iso", tetvr.Mesh(pts, cells, point_data={"p": s}), aspect=SIZE[0] / SIZE[1])

    def draw(**arrays):
        core = _tetvr.Renderer(None, dict(arrays, order="point-index", field="Pressure"), opts, -1)
        b = core.bounds
        diag = float(np.sqrt((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2))
        t = tetvr.transfer_function(None, tuple(core.scalar_range), diag)
        return core.render(cam.to_json(), json.dumps(t), 0, 0)

    base = draw(points=pts, tets=cells, point_scalars=s)
    same(draw(points=np.asfortranarray(pts), tets=np.asfortranarray(cells), point_scalars=s), base)
    same(draw(points=pts, tets=cells, point_scalars=negative(s)), base)
    const = np.broadcast_to(np.float32(1.5), (len(s),))
    core = _tetvr.Renderer(None, {"points": pts, "tets": cells, "point_scalars": const, "order": "point-index"}, opts, -1)
    assert tuple(core.scalar_range) == (1.5, 1.5)  # not the neighbours of the one value in memory


def test_meshio_big_endian_file(post_path):
    meshio = pytest.importorskip("meshio")
    m = meshio.read(post_path)
    big = [a for a in [m.points, *m.point_data.values()] if a.dtype.byteorder == ">"]
    assert big, "meshio no longer returns big-endian arrays for legacy binary VTK: the test needs another source"
    mesh = tetvr.Mesh.from_meshio(m)
    for field in ("Pressure", None):
        same(tetvr.render(mesh, field=field, view="+x", size=SIZE),
             tetvr.render(tetvr.read(post_path), field=field, view="+x", size=SIZE))
    # A Mesh of meshio's tetrahedra and big-endian arrays as they come.
    tets = next(b.data for b in m.cells if b.type == "tetra")
    direct = tetvr.Mesh(m.points, tets, point_data=dict(m.point_data))
    same(tetvr.render(direct, field="Pressure", view="+x", size=SIZE),
         tetvr.render(tetvr.Mesh(m.points.astype("=f4"), tets.astype(np.int64),
                                 point_data={"Pressure": m.point_data["Pressure"].astype(np.float64)}),
                      field="Pressure", view="+x", size=SIZE))


def test_pyvista_arrays_as_they_come(post_path):
    pv = pytest.importorskip("pyvista")
    grid = pv.read(post_path)
    same(tetvr.render(tetvr.Mesh.from_pyvista(grid), field="Pressure", view="-y", size=SIZE),
         tetvr.render(tetvr.read(post_path), field="Pressure", view="-y", size=SIZE))


PTS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
TET = np.array([[0, 1, 2, 3]])


def no_std(excinfo):
    text = str(excinfo.value)
    assert "std::" not in text and "bad_cast" not in text and "bad_alloc" not in text, text
    return text


@pytest.mark.parametrize("what,make,err,words", [
    ("points", lambda: tetvr.Mesh(PTS.astype(complex), TET), TypeError, ["points", "complex128"]),
    ("points", lambda: tetvr.Mesh(np.array([[object()] * 3] * 4), TET), TypeError, ["points", "object"]),
    ("tets", lambda: tetvr.Mesh(PTS, TET.astype(float)), TypeError, ["tets", "float64"]),
    ("point data", lambda: tetvr.Mesh(PTS, TET, point_data={"s": np.zeros(4, complex)}), TypeError, ["'s'", "complex"]),
    ("point data", lambda: tetvr.Mesh(PTS, TET, point_data={"s": np.zeros((4, 2, 2))}), ValueError, ["'s'", "(4, 2, 2)"]),
    ("points", lambda: tetvr.Mesh(np.zeros((4, 3, 1)), TET), ValueError, ["points", "(4, 3, 1)"]),
    ("structured", lambda: tetvr.Mesh(np.zeros(4, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")]), TET), TypeError,
     ["points"]),
    ("cell types", lambda: tetvr.Mesh.from_arrays(PTS, np.array([10.0]), [0, 4], [0, 1, 2, 3]), TypeError,
     ["cell types", "float64"]),
    ("values", lambda: tetvr.Renderer(tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)})).set_scalars(
        np.zeros(4, complex)), TypeError, ["values", "complex"]),
    ("option", lambda: tetvr.Renderer(tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)}), regions="two"),
     TypeError, ["regions", "integer"]),
])
def test_not_numbers_name_the_argument(what, make, err, words):
    with pytest.raises(err) as e:
        make()
    text = no_std(e)
    for w in words:
        assert w in text, f"{w!r} not in {text!r}"


def test_the_binding_names_arguments_it_cannot_take():
    """Arrays nanobind cannot take (big-endian, complex, lists) give a TypeError naming them, not std::bad_cast."""
    opts = {"width": 8, "height": 8}
    for bad, word in ((PTS.astype(">f8"), ">f8"), (PTS.astype(complex), "complex128"), ([[0, 0, 0]] * 4, "list")):
        with pytest.raises(TypeError) as e:
            _tetvr.Renderer(None, {"points": bad, "tets": TET, "point_scalars": np.arange(4.0)}, opts, -1)
        text = no_std(e)
        assert "points" in text and word in text, text
    with pytest.raises(TypeError) as e:
        _tetvr.Grid.from_arrays(PTS, np.array([10], ">i8"), np.array([0, 4]), np.arange(4), {}, {}, "t")
    assert "cell types" in no_std(e)
    with pytest.raises(TypeError) as e:
        _tetvr.Renderer(None, {"points": PTS, "tets": TET, "point_scalars": np.arange(4.0)}, {"interleave": 3}, -1)
    assert "interleave" in no_std(e)


def test_out_of_memory_is_a_memory_error():
    m = tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)})
    with pytest.raises((MemoryError, ValueError)) as e:
        tetvr.Renderer(m, size=(32768, 32768), buffers=1 << 30, buffer_depth=1 << 30)
    no_std(e)
