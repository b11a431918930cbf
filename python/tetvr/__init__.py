"""tetvr: exact volume rendering of unstructured tetrahedral meshes.

    import tetvr
    mesh = tetvr.read("post.vtk")                      # any file the CLI reads
    img = tetvr.render(mesh, field="velocity_magnitude", view="+x", size=(400, 400))
    tetvr.to_png(img, "post.png", background=(1, 1, 1))

`render` returns a float32 array (H, W, 4) of premultiplied RGBA (the volume
alone, row 0 at the top): bit for bit what `tetvr render ... --raw` writes
for the same arguments. `Renderer` keeps a mesh for many frames, on one
process or over an mpi4py communicator. See docs/python.md.
"""
from __future__ import annotations

import json
import os
import threading
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from . import _geometry, _tetvr

__version__ = _tetvr.version
__all__ = ["Mesh", "Renderer", "Camera", "Image", "Surface", "read", "render", "to_png", "transfer_function",
           "default_threads", "surfaces_from_cli"]

# VTK cell type ids of the cell kinds meshio and PyVista name.
_MESHIO_TYPES = {
    "vertex": 1, "line": 3, "triangle": 5, "quad": 9, "tetra": 10, "hexahedron": 12, "wedge": 13,
    "pyramid": 14, "line3": 21, "triangle6": 22, "quad8": 23, "tetra10": 24, "hexahedron20": 25,
    "wedge15": 26, "pyramid13": 27, "hexahedron27": 29,
}
_INDEX_TYPES = (np.int32, np.int64, np.uint32, np.uint64)
_FLOAT_TYPES = (np.float32, np.float64)


def default_threads() -> int:
    """Threads a render uses by default: $TETVR_THREADS, else the CPUs this process may run on."""
    return _tetvr.default_threads()


def _numeric(a, what: str, kinds) -> np.ndarray:
    """`a` as a numpy array the core reads in place, converted once where needed.

    Any integer or float dtype, byte order and strides are taken: dtypes the
    core has no reader for (float16, int8, bool, ...) become float64 or int64,
    big-endian arrays (meshio's for legacy binary VTK files) native order,
    and layouts an ArrayView cannot describe (a stride of 0 from
    np.broadcast_to, misaligned or partial-item strides, components not
    adjacent: Fortran order) a packed copy. An array the core can read is
    used as is (no copy, read-only is fine). Anything else is a TypeError
    naming `what` and the dtype.
    """
    if not isinstance(a, np.ndarray):
        try:
            a = np.asarray(a)
        except Exception as e:  # ragged lists and the like
            raise TypeError(f"{what}: not an array ({e})") from None
    if a.dtype.kind not in "fiub" or a.dtype.fields is not None:
        raise TypeError(f"{what}: expected numbers (integers or floats), got dtype {a.dtype}")
    if kinds is _INDEX_TYPES and a.dtype.kind == "f":
        raise TypeError(f"{what}: expected integer indices, got dtype {a.dtype}")
    if a.dtype.type not in kinds:
        a = a.astype(np.float64 if a.dtype.kind == "f" or kinds is _FLOAT_TYPES else np.int64)
    elif not a.dtype.isnative:
        a = a.astype(a.dtype.newbyteorder("="))
    packed_items = a.ndim == 2 and a.shape[0] > 0 and a.strides[1] != a.itemsize
    if (packed_items or not a.flags.aligned or any(s % a.itemsize for s in a.strides)
            or any(s == 0 and n > 1 for s, n in zip(a.strides, a.shape))):
        a = np.ascontiguousarray(a)
    return a


def _column(a: np.ndarray) -> np.ndarray:
    """(n, 1) values (one component, as meshio and VTK files often hold them) as (n,)."""
    return a[:, 0] if a.ndim == 2 and a.shape[1] == 1 else a


def _shape(a: np.ndarray, cols: Optional[int], what: str, rows: Optional[int] = None):
    if cols is None:
        if a.ndim != 1:
            raise ValueError(f"{what}: expected a 1-D array, got shape {a.shape}")
        n = a.shape[0]
    else:
        if a.ndim != 2 or a.shape[1] != cols:
            raise ValueError(f"{what}: expected shape (n, {cols}), got {a.shape}")
        n = a.shape[0]
    if rows is not None and n != rows:
        raise ValueError(f"{what}: {n} values for {rows} {'points' if 'point' in what else 'cells'}")


class Mesh:
    """A mesh to render: tetrahedra with point and cell arrays.

    ``Mesh(points, tets, point_data={...}, cell_data={...})`` takes numpy
    arrays (points (N, 3), tets (M, 4) point indices, values (N,) or (M,),
    vectors (N, k) rendered as their magnitude) and keeps them as given: the
    renderer reads them in place where their dtype and layout allow.
    ``tetvr.read``, ``Mesh.from_meshio`` and ``Mesh.from_pyvista`` also take
    other cell kinds: hexahedra, voxels, wedges and pyramids keep their types
    and are rendered with their own interpolation (``split_cells=True``
    splits them into tetrahedra, as the CLI's ``--split-cells``); quadratic
    cells by their corners.
    """

    def __init__(self, points, tets, point_data: Optional[Mapping[str, Any]] = None,
                 cell_data: Optional[Mapping[str, Any]] = None):
        self._grid = None
        self._tet_cache = {}
        self.points = _numeric(points, "points", _FLOAT_TYPES)
        self.tets = _numeric(tets, "tets", _INDEX_TYPES)
        _shape(self.points, 3, "points")
        _shape(self.tets, 4, "tets")
        if self.points.size and not np.isfinite(self.points).all():
            raise ValueError("points: NaN or infinite coordinates")
        if self.tets.size:
            lo, hi = int(self.tets.min()), int(self.tets.max())
            if lo < 0 or hi >= len(self.points):
                raise ValueError(f"tets: point index {lo if lo < 0 else hi} out of range [0, {len(self.points)})")
        self.point_data = {}
        self.cell_data = {}
        for name, v in (point_data or {}).items():
            self.point_data[str(name)] = self._values(v, f"point data '{name}'", len(self.points))
        for name, v in (cell_data or {}).items():
            self.cell_data[str(name)] = self._values(v, f"cell data '{name}'", len(self.tets))

    @staticmethod
    def _values(v, what, rows):
        a = _column(_numeric(v, what, _FLOAT_TYPES + _INDEX_TYPES))
        if a.ndim == 1:
            _shape(a, None, what, rows)
        elif a.ndim == 2:
            _shape(a, a.shape[1], what, rows)
        else:
            raise ValueError(f"{what}: expected shape (n,) or (n, k), got {a.shape}")
        if a.dtype.kind == "f" and a.size and not np.isfinite(a).all():
            raise ValueError(f"{what}: NaN or infinite values")
        return a

    # --- other sources -------------------------------------------------------------
    @classmethod
    def _from_grid(cls, grid) -> "Mesh":
        m = cls.__new__(cls)
        m._grid = grid
        m._tet_cache = {}
        m.points = grid.points()
        m.tets = None  # made per field by the split (see tetrahedra())
        m.point_data = {n: None for n in grid.point_arrays}
        m.cell_data = {n: None for n in grid.cell_arrays}
        return m

    @classmethod
    def from_arrays(cls, points, cell_types, offsets, connectivity, point_data=None, cell_data=None,
                    source: str = "arrays") -> "Mesh":
        """Any VTK cells: types (M,), offsets (M + 1,) into connectivity (the layout of VTK's vtkCellArray)."""
        pts = _numeric(points, "points", _FLOAT_TYPES)
        _shape(pts, 3, "points")

        def arrays(d, what):
            out = {}
            for k, v in (d or {}).items():
                a = _column(_numeric(v, f"{what} '{k}'", _FLOAT_TYPES + _INDEX_TYPES))
                if a.ndim not in (1, 2):
                    raise ValueError(f"{what} '{k}': expected shape (n,) or (n, k), got {a.shape}")
                out[str(k)] = a
            return out

        grid = _tetvr.Grid.from_arrays(pts, _numeric(cell_types, "cell types", _INDEX_TYPES),
                                       _numeric(offsets, "offsets", _INDEX_TYPES),
                                       _numeric(connectivity, "connectivity", _INDEX_TYPES),
                                       arrays(point_data, "point data"), arrays(cell_data, "cell data"), source)
        return cls._from_grid(grid)

    @classmethod
    def from_meshio(cls, m) -> "Mesh":
        """A meshio.Mesh: every cell block (mixed kinds are split into tetrahedra), its point and cell data."""
        types, conn, offsets = [], [], [np.zeros(1, np.int64)]
        end = 0
        for block in m.cells:
            t = _MESHIO_TYPES.get(block.type)
            if t is None:
                raise ValueError(f"meshio mesh: cell kind '{block.type}' is not supported")
            data = np.asarray(block.data, dtype=np.int64)
            types.append(np.full(len(data), t, np.uint8))
            conn.append(data.reshape(-1))
            offsets.append(end + np.arange(1, len(data) + 1, dtype=np.int64) * data.shape[1])
            end += data.size
        cell_data = {name: np.concatenate([np.asarray(b) for b in blocks]) for name, blocks in m.cell_data.items()}
        pts = np.asarray(m.points)  # as meshio holds them (big-endian from legacy binary VTK): from_arrays converts
        if pts.ndim == 2 and pts.shape[1] == 2:  # 2-D points: z = 0
            pts = np.pad(pts, ((0, 0), (0, 1)))
        return cls.from_arrays(pts, np.concatenate(types) if types else np.zeros(0, np.uint8), np.concatenate(offsets),
                               np.concatenate(conn) if conn else np.zeros(0, np.int64),
                               {k: np.asarray(v) for k, v in m.point_data.items()}, cell_data, source="meshio mesh")

    @classmethod
    def from_pyvista(cls, grid) -> "Mesh":
        """A pyvista.UnstructuredGrid (or any dataset PyVista can cast to one)."""
        if not hasattr(grid, "celltypes"):
            grid = grid.cast_to_unstructured_grid()
        types = np.asarray(grid.celltypes)
        conn = np.asarray(grid.cell_connectivity)
        offsets = np.asarray(grid.cell_offsets if hasattr(grid, "cell_offsets") else grid.offset)
        return cls.from_arrays(np.asarray(grid.points), types, offsets, conn,
                               {k: np.asarray(grid.point_data[k]) for k in grid.point_data.keys()},
                               {k: np.asarray(grid.cell_data[k]) for k in grid.cell_data.keys()},
                               source="PyVista grid")

    # --- what the renderer takes ------------------------------------------------------
    @property
    def fields(self) -> list:
        return list(self.point_data) + [n for n in self.cell_data if n not in self.point_data]

    def tetrahedra(self, field: Optional[str] = None, merge_points: bool = False, cell_to_point: bool = False):
        """The library's tetrahedral mesh for one field (cells split, zero-volume ones skipped)."""
        key = (field or "", merge_points, cell_to_point)
        if self._grid is None:
            raise TypeError("tetrahedra() is for meshes read or converted from other cell kinds")
        if key not in self._tet_cache:
            self._tet_cache[key] = self._grid.tetrahedralize(field or "", merge_points, cell_to_point)
        return self._tet_cache[key]

    def _source(self, field: Optional[str], merge_points=False, cell_to_point=False):
        """(core TetMesh or None, arrays dict) for the core's Renderer."""
        if self._grid is not None:
            return self.tetrahedra(field, merge_points, cell_to_point), {}
        if merge_points:
            raise ValueError("merge_points: only for meshes read or converted from other cell kinds")
        arrays = {"points": self.points, "tets": self.tets, "order": "point-index", "source": "mesh"}
        name = field
        if name is None or name == "":
            name = next(iter(self.point_data), None) or next(iter(self.cell_data), None)
        if name is None:
            raise ValueError("the mesh has no point or cell data to render")
        if name in self.point_data:
            v = self.point_data[name]
            arrays["point_scalars"] = v if v.ndim == 1 else np.linalg.norm(v, axis=1)
        elif name in self.cell_data:
            v = self.cell_data[name]
            v = v if v.ndim == 1 else np.linalg.norm(v, axis=1)
            if cell_to_point:
                arrays["point_scalars"] = _cell_to_point(self.tets, v, len(self.points))
            else:
                arrays["cell_scalars"] = v
        else:
            raise ValueError(f"no point or cell array '{name}' (the mesh has: {', '.join(self.fields) or 'none'})")
        arrays["field"] = name
        return None, arrays

    @property
    def bounds(self):
        """(xmin, xmax, ymin, ymax, zmin, zmax) of the points the cells use."""
        if self._grid is not None:
            return tuple(self.tetrahedra(None).bounds)
        used = self.points[np.unique(self.tets)] if self.tets.size else self.points[:0]
        if not len(used):
            return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        lo = used.astype(np.float32).min(axis=0).astype(np.float64)
        hi = used.astype(np.float32).max(axis=0).astype(np.float64)
        return (lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])

    def __repr__(self):
        if self._grid is not None:
            return f"tetvr.Mesh({self._grid.n_points} points, {self._grid.n_cells} cells, fields {self.fields})"
        return f"tetvr.Mesh({len(self.points)} points, {len(self.tets)} tets, fields {self.fields})"


def _cell_to_point(tets, values, n):
    s = np.zeros(n)
    c = np.zeros(n)
    for k in range(4):
        np.add.at(s, tets[:, k], values)
        np.add.at(c, tets[:, k], 1)
    return np.where(c > 0, s / np.maximum(c, 1), 0.0)


def read(path, field: Optional[str] = None, q=None) -> Mesh:
    """Reads any file the CLI reads (.vtk, .vtu, .pvtu, .off, a PLOT3D grid). `q`: a PLOT3D solution
    file for the PLOT3D grid `path` (its fields: Density, Momentum, StagnationEnergy, Pressure, ...).
    `field` only checks the name exists."""
    path = os.fspath(path)
    for p in (path,) + ((os.fspath(q),) if q is not None else ()):
        if not os.path.exists(p):
            raise FileNotFoundError(f"{p}: cannot open (no such file)")
    mesh = Mesh._from_grid(_tetvr.Grid.read(path, os.fspath(q) if q is not None else ""))
    if field:
        mesh.tetrahedra(field)  # a ValueError naming the file and its arrays if there is no such field
    return mesh


def _number(v, key: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"camera: \"{key}\" must be a number, got {v!r}") from None
    if not np.isfinite(x):
        raise ValueError(f"camera: \"{key}\" is {x} (it must be finite)")
    return x


def _vector(v, key: str) -> tuple:
    try:
        t = tuple(float(c) for c in v)
    except (TypeError, ValueError):
        raise TypeError(f"camera: \"{key}\" must be [x, y, z], got {v!r}") from None
    if len(t) != 3:
        raise ValueError(f"camera: \"{key}\" must be [x, y, z], got {len(t)} numbers")
    if not all(np.isfinite(t)):
        raise ValueError(f"camera: \"{key}\" is {list(t)} (every coordinate must be finite)")
    return t


class Camera:
    """A camera with VTK's conventions (the JSON `tetvr render --camera` reads)."""

    def __init__(self, position=(0, 0, 1), focal_point=(0, 0, 0), view_up=(0, 1, 0), view_angle=30.0,
                 parallel_projection=False, parallel_scale=1.0):
        self.position = _vector(position, "position")
        self.focal_point = _vector(focal_point, "focal_point")
        self.view_up = _vector(view_up, "view_up")
        self.view_angle = _number(view_angle, "view_angle")
        self.parallel_projection = bool(parallel_projection)
        self.parallel_scale = _number(parallel_scale, "parallel_scale")

    def to_dict(self) -> dict:
        return {"position": list(self.position), "focal_point": list(self.focal_point), "view_up": list(self.view_up),
                "view_angle": self.view_angle, "parallel_projection": self.parallel_projection,
                "parallel_scale": self.parallel_scale}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), allow_nan=False)

    @classmethod
    def from_dict(cls, d: Mapping) -> "Camera":
        if not isinstance(d, Mapping):
            raise TypeError(f"camera: expected a dict, got {type(d).__name__}")
        plain = {}
        for k, v in d.items():
            if k in ("position", "focal_point", "view_up"):
                v = list(_vector(v, k))
            elif k in ("view_angle", "parallel_scale"):
                v = _number(v, k)
            elif hasattr(v, "tolist"):
                v = v.tolist()
            plain[str(k)] = v
        try:
            text = json.dumps(plain, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise ValueError(f"camera: not a JSON object of numbers ({e})") from None
        c = json.loads(_tetvr.check_camera(text))  # validated as the CLI does
        return cls(**c)

    @classmethod
    def load(cls, path) -> "Camera":
        with open(os.fspath(path)) as f:
            return cls.from_dict(json.load(f))

    @classmethod
    def preset(cls, view: str, mesh, parallel: bool = False, aspect: float = 1.0) -> "Camera":
        """"+x", "-x", "+y", "-y", "+z", "-z" or "iso", fitting a Mesh, a Renderer or (xmin, xmax, ...) bounds."""
        bounds = mesh.bounds if hasattr(mesh, "bounds") else tuple(mesh)
        return cls(**json.loads(_tetvr.preset_camera(view, list(bounds), bool(parallel), float(aspect))))

    def zoom(self, factor: float) -> "Camera":
        """Magnifies about the focal point, in place (as `--zoom`)."""
        z = json.loads(_tetvr.zoom_camera(self.to_json(), float(factor)))
        self.__init__(**z)
        return self

    def __repr__(self):
        return f"tetvr.Camera({self.to_dict()})"


def transfer_function(tf, scalar_range, diagonal: float, rescale: bool = False) -> dict:
    """A transfer function as render() uses it, from None (the default), a dict (tetvr or ParaView
    preset JSON), a file path, or a colormap name (matplotlib's, or a ParaView preset's name)."""
    lo, hi = float(scalar_range[0]), float(scalar_range[1])
    if tf is None:
        text, source = "", "tf"
    elif isinstance(tf, Mapping) or isinstance(tf, list):
        _finite_json(tf, "tf")
        try:
            text, source = json.dumps(tf, allow_nan=False), "tf"
        except (TypeError, ValueError) as e:
            raise TypeError(f"tf: not JSON numbers, strings and lists ({e})") from None
    elif isinstance(tf, (str, os.PathLike)):
        s = os.fspath(tf)
        if os.path.exists(s) or s.endswith(".json"):
            if not os.path.exists(s):
                raise FileNotFoundError(f"{s}: cannot open (no such file)")
            text, source = _tetvr.load_tf_text(s), s
        else:
            text, source = json.dumps(_colormap_tf(s, lo, hi)), f"colormap '{s}'"
    else:
        raise TypeError(f"tf: expected None, a dict, a path or a colormap name, got {type(tf).__name__}")
    return json.loads(_tetvr.resolve_tf(text, source, lo, hi, float(diagonal), bool(rescale)))


def _finite_json(v, where: str) -> None:
    """A ValueError naming the place of the first NaN or infinity in a JSON-like value (JSON has neither)."""
    if isinstance(v, float) and not np.isfinite(v):
        raise ValueError(f"{where} is {v} (it must be finite)")
    if isinstance(v, Mapping):
        for k, x in v.items():
            _finite_json(x, f"{where}[{k!r}]")
    elif isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            _finite_json(x, f"{where}[{i}]")


# ParaView presets that matplotlib has no name for (their RGB points, from ParaView's presets).
_PARAVIEW = {
    "cool to warm": [[0.0, 0.231373, 0.298039, 0.752941], [0.5, 0.865003, 0.865003, 0.865003],
                     [1.0, 0.705882, 0.0156863, 0.14902]],
    "jet": [[0.0, 0, 0, 0.5625], [0.111111, 0, 0, 1], [0.365079, 0, 1, 1], [0.492063, 0.5, 1, 0.5],
            [0.619048, 1, 1, 0], [0.873016, 1, 0, 0], [1.0, 0.5, 0, 0]],
    "black-body radiation": [[0.0, 0, 0, 0], [0.4, 0.901961, 0, 0], [0.8, 0.901961, 0.901961, 0],
                             [1.0, 1, 1, 1]],
}


def _colormap_tf(name: str, lo: float, hi: float) -> dict:
    if not hi > lo:
        hi = lo + 1.0
    key = name.strip().lower()
    if key.endswith(" (matplotlib)"):
        key = key[: -len(" (matplotlib)")]
    if key in _PARAVIEW:
        pts = _PARAVIEW[key]
        colors = [[lo + (hi - lo) * p[0], p[1], p[2], p[3]] for p in pts]
    else:
        try:
            import matplotlib
        except ImportError:
            raise ValueError(f"tf '{name}': not a file; colormap names need matplotlib (pip install matplotlib)") from None
        cmaps = {n.lower(): n for n in matplotlib.colormaps}
        if key not in cmaps:
            raise ValueError(f"tf '{name}': no such file, and not a matplotlib colormap or a known ParaView preset")
        cmap = matplotlib.colormaps[cmaps[key]]
        colors = [[lo + (hi - lo) * i / 32.0] + [float(c) for c in cmap(i / 32.0)[:3]] for i in range(33)]
    return {"colors": colors, "opacity": [[lo, 0.0], [hi, 1.0]]}


class Image(np.ndarray):
    """A rendered image: a float32 ndarray (H, W, 4) of premultiplied RGBA that shows itself in Jupyter."""

    background = (1.0, 1.0, 1.0)

    def _repr_png_(self):
        import tempfile

        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "img.png")
            to_png(np.asarray(self), p, background=getattr(self, "background", (1.0, 1.0, 1.0)))
            with open(p, "rb") as f:
                return f.read()


_OPTION_NAMES = ("regions", "early_termination", "interleave", "distribution", "buffer_depth", "buffers",
                 "poll_interval", "sync_interval", "band_rows", "simd", "split_cells")


class Renderer:
    """Keeps a mesh for many frames: ``Renderer(mesh, comm=None, threads=None, **options)``.

    `comm`: an mpi4py communicator; then every rank passes its own part of
    the mesh (or rank 0 all of it with ``distribution="round-robin"``, the
    others ``None``) and ``render`` returns the full image on rank 0, None
    elsewhere. Construction, ``render`` and ``set_scalars`` are collective:
    every rank calls them in the same order with the same size, options,
    camera, TF and field; ranks that disagree, or a rank whose arguments are
    wrong, make the call fail on every rank with one message (never a hang
    or a mixed image). Options as the CLI's flags: size=(W, H), regions,
    early_termination, interleave ("scanline", "pixel"), distribution
    ("as-given", "round-robin"), buffer_depth, buffers, poll_interval,
    sync_interval, band_rows, split_cells (split hexahedra, voxels, wedges
    and pyramids into tetrahedra instead of rendering each with its own
    interpolation); field, merge_points, cell_to_point pick the scalar.

    Threads: one Renderer may be shared by several Python threads. Its calls
    are serialised by a lock of its own (each render, set_scalars and
    property read runs whole, one after the other; renders release the GIL,
    so other work goes on meanwhile). Pass ``size=`` to ``render`` when
    threads share a renderer: without it a frame has the size last asked for.
    """

    def __init__(self, mesh: Optional[Mesh], comm=None, threads: Optional[int] = None, field: Optional[str] = None,
                 size=(512, 512), merge_points: bool = False, cell_to_point: bool = False, **options):
        handle = -1
        if comm is not None:
            if not hasattr(comm, "py2f"):
                raise TypeError("comm: expected an mpi4py communicator")
            if not _tetvr.mpi:
                raise ValueError("comm: this build of tetvr has no MPI support")
            handle = comm.py2f()
        self._distributed = comm is not None and comm.Get_size() > 1
        try:
            for k in options:
                if k not in _OPTION_NAMES:
                    raise TypeError(f"Renderer: unknown option '{k}' (expected one of {', '.join(_OPTION_NAMES)})")
            w, h = _size(size)
            opts = dict(options, width=w, height=h)
            if threads is not None:
                opts["threads"] = int(threads)
            if mesh is None:
                tet, arrays = None, {"points": np.zeros((0, 3)), "tets": np.zeros((0, 4), np.int64),
                                     "point_scalars": np.zeros(0), "order": "point-index"}
                if comm is None:
                    raise ValueError("Renderer: no mesh")
            else:
                if not isinstance(mesh, Mesh):
                    raise TypeError(f"Renderer: expected a tetvr.Mesh, got {type(mesh).__name__}")
                tet, arrays = mesh._source(field, merge_points, cell_to_point)
                if self._distributed and tet is None:
                    arrays["order"] = "auto"  # parts of one mesh: ids if given, else exact coordinates
        except Exception as e:
            if handle >= 0:  # the other ranks are constructing: fail with them, not leave them waiting
                _share_failure(lambda msg: _tetvr.fail_renderer_setup(handle, msg), e)
            raise
        self._mesh = mesh
        self._comm = comm
        self._core = _tetvr.Renderer(tet, arrays, opts, handle)
        # A frame reads the renderer's state (range, bounds) for its camera and TF and then draws: one
        # lock around both keeps another thread's set_scalars from falling in between (the core's own
        # lock serialises each core call).
        self._lock = threading.RLock()

    @property
    def bounds(self):
        return tuple(self._core.bounds)

    @property
    def scalar_range(self):
        return tuple(self._core.scalar_range)

    @property
    def field(self) -> str:
        return self._core.field

    @property
    def size(self) -> tuple:
        """(width, height) of the next frame rendered without ``size=``."""
        return tuple(self._core.image_size)

    @property
    def setup(self) -> dict:
        """What building the renderer did on this rank (cells, nodes, threads, ...)."""
        return dict(self._core.setup)

    @property
    def stats(self) -> dict:
        """The last frame's stats as in the stats file (rank 0: the frame with every rank; elsewhere this rank's)."""
        return json.loads(self._core.stats_json)

    def camera(self, view: str = "iso", parallel: bool = False, size=None) -> Camera:
        """A view preset fitted to the mesh, for this renderer's image size or `size` (as the CLI's --view)."""
        w, h = self.size if size is None else _size(size)
        return Camera.preset(view, self, parallel, w / h)

    def render(self, camera=None, tf=None, size=None, view: str = "iso", parallel: bool = False,
               tf_rescale: bool = False, *, depth_in=None, color_in=None, zbuffer=None, clipping_range=None,
               depth_out=None, surfaces=None):
        """One frame. camera: a Camera, a dict (VTK conventions) or None (the `view` preset).

        Opaque surfaces (another renderer's, e.g. PyVista's: see tetvr.pyvista) stop each ray:
        ``depth_in`` (H, W) distances along the rays (from the eye; from the camera plane for a
        parallel camera; inf: no surface), or ``zbuffer`` (H, W) a VTK/OpenGL window z-buffer in
        [0, 1] with ``clipping_range=(near, far)`` of the camera it was drawn with; ``color_in``
        (H, W, 4) their premultiplied RGBA (default opaque black). Rows start at the top, as the
        image's. The volume in front is composited over the surfaces' colour.
        ``depth_out=t`` (an opacity in (0, 1], True: 0.5) returns ``(image, depth)``: depth (H, W)
        float32, the distance along each ray where the accumulated opacity first reaches t (inf:
        never). ``surfaces``: tetvr.Surface objects or (Surface, style) pairs (style: color, opacity,
        ambient, diffuse) that tetvr rasterises for this camera: opaque ones stop the rays (the
        nearer of them and depth_in wins), semi-transparent ones join the merge at their depths.
        Over MPI each rank passes its own surfaces (the nearest wins), and the same t.
        """
        with self._lock:
            return self._render(camera, tf, size, view, parallel, tf_rescale,
                                dict(depth_in=depth_in, color_in=color_in, zbuffer=zbuffer,
                                     clipping_range=clipping_range, depth_out=depth_out, surfaces=surfaces))

    def _render(self, camera, tf, size, view, parallel, tf_rescale, geometry=None):
        try:
            w, h = (0, 0) if size is None else _size(size)
            if camera is None:
                cam = self.camera(view, parallel, None if size is None else (w, h))
            elif isinstance(camera, Camera):
                cam = camera
            elif isinstance(camera, Mapping):
                cam = Camera.from_dict(camera)
            else:
                raise TypeError(f"camera: expected a tetvr.Camera, a dict or None, got {type(camera).__name__}")
            b = self.bounds
            diag = float(np.sqrt((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2))
            tfd = transfer_function(tf, self.scalar_range, diag, tf_rescale)
            geo = _geometry.frame_geometry((w, h) if size is not None else self.size, cam.parallel_projection,
                                           **(geometry or {}))
        except Exception as e:
            if self._distributed:
                _share_failure(lambda msg: self._core.render("", "", 0, 0, msg), e)
            raise
        out = self._core.render(cam.to_json(), json.dumps(tfd), w, h, "", geo)
        if out is None:
            return None
        depth = None
        if isinstance(out, tuple):
            out, depth = out
        img = out.view(Image)
        img.background = tuple(tfd.get("background", (1.0, 1.0, 1.0)))
        return img if depth is None else (img, depth)

    def set_scalars(self, values=None, field: Optional[str] = None, mesh: Optional[Mesh] = None):
        """New values for the same cells (a time step): a point (or cell) array of this rank's part,
        or another field (`field`) of the mesh given at construction, or the same field of `mesh`."""
        with self._lock:
            self._set_scalars(values, field, mesh)

    def _set_scalars(self, values, field, mesh):
        try:
            src = mesh if mesh is not None else self._mesh
            if values is not None:
                a = _column(_numeric(values, "values", _FLOAT_TYPES + _INDEX_TYPES))
                _shape(a, None, "values")
                key = "cell_scalars" if self._core.cell_data else "point_scalars"
                tet, arrays = None, {key: a, "field": field or self.field}
            elif src is None:
                raise ValueError("set_scalars: no values and no mesh")
            else:
                tet, arrays = src._source(field or self.field)
        except Exception as e:
            if self._distributed:
                _share_failure(lambda msg: self._core.set_scalars(None, {}, msg), e)
            raise
        self._core.set_scalars(tet, arrays)


def _share_failure(call, error: Exception) -> None:
    """Takes part in a collective call with this rank's `error`, so every rank fails (the caller re-raises)."""
    try:
        call(f"{type(error).__name__}: {error}")
    except Exception:
        pass


def _size(size):
    try:
        w, h = (int(size[0]), int(size[1]))
    except Exception:
        raise TypeError(f"size: expected (width, height), got {size!r}") from None
    if not (1 <= w <= 32768 and 1 <= h <= 32768):
        raise ValueError(f"size {w}x{h}: each side must lie in [1, 32768]")
    return w, h


def render(mesh: Mesh, field: Optional[str] = None, view: str = "iso", size=(512, 512), parallel: bool = False,
           tf=None, camera=None, threads: Optional[int] = None, zoom: float = 1.0, tf_rescale: bool = False,
           merge_points: bool = False, cell_to_point: bool = False, *, depth_in=None, color_in=None, zbuffer=None,
           clipping_range=None, depth_out=None, surfaces=None, **options):
    """One image of `mesh`: what `tetvr render MESH --field F --view V --size WxH [--parallel]
    [--tf TF] [--camera CAM] [--zoom Z] [--depth-in D.npy --color-in C.npy] [--depth-out]
    --raw out.npy` writes, bit for bit. depth_in, color_in, zbuffer, clipping_range and
    depth_out and surfaces as in Renderer.render (with depth_out: the tuple (image, depth));
    surfaces_from_cli(mesh, ["boundary"]) are --surface boundary's."""
    r = Renderer(mesh, threads=threads, field=field, size=size, merge_points=merge_points,
                 cell_to_point=cell_to_point, **options)
    cam = r.camera(view, parallel) if camera is None else (camera if isinstance(camera, Camera) else Camera.from_dict(camera))
    if zoom != 1.0:
        cam = Camera(**cam.to_dict()).zoom(zoom)
    return r.render(camera=cam, tf=tf, tf_rescale=tf_rescale, depth_in=depth_in, color_in=color_in, zbuffer=zbuffer,
                    clipping_range=clipping_range, depth_out=depth_out, surfaces=surfaces)


def to_png(img, path, background=(1.0, 1.0, 1.0)) -> None:
    """8-bit PNG of the image composited over `background` (as the CLI's --out)."""
    a = np.asarray(img)
    if a.dtype != np.float32:
        a = a.astype(np.float32)
    if a.ndim != 3 or a.shape[2] != 4:
        raise ValueError(f"to_png: expected an image of shape (H, W, 4), got {a.shape}")
    bg = tuple(float(c) for c in background)
    if len(bg) != 3:
        raise ValueError("to_png: background must be (r, g, b)")
    _tetvr.write_png(a, os.fspath(path), bg)


from ._surfaces import Surface, surfaces_from_cli  # noqa: E402  (they use the names above)
