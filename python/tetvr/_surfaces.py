"""Triangle surfaces tetvr draws itself with the volume (issue 24): a mesh's
boundary, an isosurface of a point array (marching tetrahedra, exact on
linear cells), a surface file (.vtp, .stl, .obj), or triangles given as
arrays; each with a style (colour, opacity, headlight shading).

    body = tetvr.Surface.boundary(mesh)
    iso = tetvr.Surface.isosurface(mesh, "Pressure", 0.5)
    img = tetvr.render(mesh, surfaces=[body, (iso, {"color": "red", "opacity": 0.4})])

A render rasterises them for its camera with the volume's rays (one hit per
ray on a closed surface, at the exact distance): opaque ones stop the rays as
``depth_in`` does, semi-transparent ones join the merge as zero-length
segments, ordered exactly with the volume's. ``surfaces_from_cli`` builds
them from ``tetvr render``'s ``--surface`` specs, with the CLI's colours, so
the image is the CLI's bit for bit.
"""
from __future__ import annotations

import os
from typing import Optional

import numpy as np

from . import _tetvr

# The CLI's colours (apps/tetvr/surface_options.cpp): "bone" for the boundary and files, and the
# isosurfaces' by the place of their --surface in the list.
ISO_COLORS = ((0.95, 0.55, 0.1), (0.2, 0.8, 0.85), (0.8, 0.25, 0.75), (0.2, 0.7, 0.25))
DEFAULT_COLOR = "bone"
_STYLE_KEYS = ("color", "opacity", "ambient", "diffuse")


def _tet_mesh(mesh, field: Optional[str], merge_points: bool, cell_to_point: bool):
    """The library's tetrahedral mesh of a tetvr.Mesh for `field` (its nodes' values)."""
    from . import Mesh

    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a tetvr.Mesh, got {type(mesh).__name__}")
    if mesh._grid is not None:
        return mesh.tetrahedra(field, merge_points, cell_to_point)
    if merge_points:
        raise ValueError("merge_points: only for meshes read or converted from other cell kinds")
    tet, arrays = mesh._source(field, False, cell_to_point) if (mesh.point_data or mesh.cell_data) else (
        None, {"points": mesh.points, "tets": mesh.tets})
    return _tetvr.tet_mesh(arrays)


class Surface:
    """A triangle mesh to draw with the volume: ``Surface(points (n, 3), triangles (m, 3))``, or
    ``Surface.boundary``, ``Surface.isosurface``, ``Surface.read``, ``Surface.from_pyvista``."""

    kind = "arrays"

    def __init__(self, points, triangles, source: str = "arrays"):
        from . import _FLOAT_TYPES, _INDEX_TYPES, _numeric

        self._core = _tetvr.Surface.from_arrays(_numeric(points, "points", _FLOAT_TYPES),
                                                _numeric(triangles, "triangles", _INDEX_TYPES), str(source))

    @classmethod
    def _wrap(cls, core, kind: str) -> "Surface":
        s = cls.__new__(cls)
        s._core = core
        s.kind = kind
        return s

    @classmethod
    def boundary(cls, mesh, field: Optional[str] = None, value: Optional[float] = None, range=None,
                 merge_points: bool = False, cell_to_point: bool = False) -> "Surface":
        """The faces of `mesh` used by one cell only (the CLI's ``--surface boundary``), matched by
        their corners' exact coordinates, wound outwards. With `field` and `value` (or `range`:
        (lo, hi)), a wall (``boundary:FIELD=VALUE``, ``boundary:FIELD=LO..HI``): for a point array
        the boundary faces whose every corner has that value (within 1e-6 of the field's range, or
        in the range), for a cell array the boundary of the region of the cells that have it."""
        if field is None:
            if value is not None or range is not None:
                raise ValueError("boundary: value and range select by a field (pass field=)")
            return cls._wrap(_tetvr.Surface.boundary(_tet_mesh(mesh, None, merge_points, False)), "boundary")
        if (value is None) == (range is None):
            raise ValueError("boundary: with a field, give value= or range=(lo, hi)")
        t = _tet_mesh(mesh, field, merge_points, cell_to_point)
        if value is not None:
            lo = float(value)
            if not np.isfinite(lo):
                raise ValueError(f"boundary value {lo}: must be finite")
            core = _tetvr.Surface.boundary(t, "value", lo, lo)
        else:
            try:
                lo, hi = (float(x) for x in range)
            except (TypeError, ValueError):
                raise TypeError(f"boundary range: expected (lo, hi), got {range!r}") from None
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise ValueError(f"boundary range ({lo}, {hi}): expected finite lo <= hi")
            core = _tetvr.Surface.boundary(t, "range", lo, hi)
        return cls._wrap(core, "boundary")

    @classmethod
    def isosurface(cls, mesh, field: str, value: float, merge_points: bool = False,
                   cell_to_point: bool = False) -> "Surface":
        """The isosurface `value` of the point array `field` (``--surface iso:FIELD=VALUE``); a cell
        array needs ``cell_to_point=True`` (as the CLI's --cell-to-point)."""
        v = float(value)
        if not np.isfinite(v):
            raise ValueError(f"isosurface value {v}: must be finite")
        t = _tet_mesh(mesh, field, merge_points, cell_to_point)
        if t.cell_data:
            raise ValueError(f"isosurface: '{field}' is a cell array: an isosurface needs point values "
                             "(pass cell_to_point=True)")
        return cls._wrap(_tetvr.Surface.isosurface(t, v), "iso")

    @classmethod
    def read(cls, path) -> "Surface":
        """A surface file: .vtp (VTK XML PolyData), .stl (ASCII or binary) or .obj."""
        p = os.fspath(path)
        if not os.path.exists(p):
            raise FileNotFoundError(f"{p}: cannot open (no such file)")
        return cls._wrap(_tetvr.Surface.read(p), "file")

    @classmethod
    def from_pyvista(cls, surface) -> "Surface":
        """A pyvista.PolyData (or any dataset PyVista can extract a surface from), triangulated."""
        if not hasattr(surface, "faces"):
            surface = surface.extract_surface()
        tri = surface.triangulate()
        faces = np.asarray(tri.faces).reshape(-1, 4)
        return cls(np.asarray(tri.points), faces[:, 1:], source="PyVista surface")

    @property
    def points(self) -> np.ndarray:
        return self._core.points()

    @property
    def triangles(self) -> np.ndarray:
        return self._core.triangles()

    @property
    def n_triangles(self) -> int:
        return self._core.n_triangles

    @property
    def bounds(self) -> tuple:
        return tuple(self._core.bounds)

    def __repr__(self):
        return f"tetvr.Surface({self._core.source!r}, {self._core.n_points} points, {self.n_triangles} triangles)"


def _color(c, where: str):
    if isinstance(c, str):
        return tuple(_tetvr.surface_color(c, where))
    try:
        t = tuple(float(x) for x in c)
    except (TypeError, ValueError):
        raise TypeError(f"{where}: expected a colour name, #rrggbb or (r, g, b), got {c!r}") from None
    if len(t) != 3 or not all(np.isfinite(t)) or not all(0 <= x <= 1 for x in t):
        raise ValueError(f"{where}: expected (r, g, b) each in [0, 1], got {c!r}")
    return t


def styled(surfaces) -> list:
    """The core's list of (surface, (r, g, b), opacity, ambient, diffuse) from Surfaces or
    (Surface, style dict) pairs; default colours as the CLI's (by the place in the list)."""
    if isinstance(surfaces, (Surface, tuple)):
        surfaces = [surfaces]
    out = []
    for i, item in enumerate(surfaces):
        s, style = (item if isinstance(item, tuple) else (item, {}))
        where = f"surfaces[{i}]"
        if not isinstance(s, Surface):
            raise TypeError(f"{where}: expected a tetvr.Surface or (Surface, style), got {type(s).__name__}")
        if not isinstance(style, dict):
            raise TypeError(f"{where}: the style is a dict ({', '.join(_STYLE_KEYS)}), got {type(style).__name__}")
        for k in style:
            if k not in _STYLE_KEYS:
                raise TypeError(f"{where}: unknown style key '{k}' (expected {', '.join(_STYLE_KEYS)})")
        color = _color(style["color"], f"{where} color") if "color" in style else (
            ISO_COLORS[i % 4] if s.kind == "iso" else _color(DEFAULT_COLOR, where))
        vals = []
        for k, default, lo in (("opacity", 1.0, 0.0), ("ambient", 0.25, -1.0), ("diffuse", 0.75, -1.0)):
            v = float(style.get(k, default))
            if not np.isfinite(v) or not (v > lo if k == "opacity" else v >= 0) or v > 1:
                raise ValueError(f"{where} {k} {v}: must lie in {'(0, 1]' if k == 'opacity' else '[0, 1]'}")
            vals.append(v)
        if s.n_triangles:
            out.append((s._core, color, *vals))
    return out


def surfaces_from_cli(mesh, specs, opacity=None, cache: Optional[dict] = None, merge_points: bool = False,
                      cell_to_point: bool = False) -> list:
    """What ``tetvr render MESH --surface S ... --surface-opacity A`` draws, as render()'s surfaces:
    specs ``boundary``, ``iso:FIELD=VALUE`` or a file path, each may end in ``:COLOR``; `opacity`
    one value for all or one per spec. `cache` (a dict) keeps each spec's mesh for the next call."""
    specs = [specs] if isinstance(specs, str) else list(specs)
    if opacity is None:
        alphas = [1.0] * len(specs)
    elif isinstance(opacity, (int, float)):
        alphas = [float(opacity)] * len(specs)
    else:
        alphas = [float(a) for a in opacity]
        if len(alphas) not in (1, len(specs)):
            raise ValueError(f"surface opacity: {len(alphas)} values for {len(specs)} surfaces (give one, or one per surface)")
        alphas = alphas * len(specs) if len(alphas) == 1 else alphas
    out = []
    for i, text in enumerate(specs):
        what = f"--surface '{text}'"
        body, color = text, None
        head, sep, tail = text.rpartition(":")
        if sep and tail:
            try:
                color = tuple(_tetvr.surface_color(tail, what))
                body = head
            except ValueError:
                pass  # not a colour: the colon belongs to the spec
        if not body:
            raise ValueError(f"{what}: empty surface")
        key = (body, merge_points, cell_to_point)  # (the spec without its colour: the mesh)
        s = cache.get(key) if cache is not None else None
        if s is None:
            if body == "boundary":
                s = Surface.boundary(mesh, merge_points=merge_points)
            elif body.startswith("iso:"):
                field, eq, value = body[4:].partition("=")
                if not eq or not field or not value:
                    raise ValueError(f"{what}: expected FIELD=VALUE after the colon")
                if ".." in value:
                    raise ValueError(f"{what}: an isosurface takes one value, not a range")
                try:
                    v = float(value)
                except ValueError:
                    raise ValueError(f"{what}: '{value}' is not a finite number") from None
                s = Surface.isosurface(mesh, field, v, merge_points, cell_to_point)
            elif body.startswith("boundary:"):
                field, eq, value = body[9:].partition("=")
                if not eq or not field or not value:
                    raise ValueError(f"{what}: expected FIELD=VALUE or FIELD=LO..HI after the colon")
                try:
                    if ".." in value:
                        a, _, b = value.partition("..")
                        s = Surface.boundary(mesh, field, range=(float(a), float(b)), merge_points=merge_points,
                                             cell_to_point=cell_to_point)
                    else:
                        s = Surface.boundary(mesh, field, value=float(value), merge_points=merge_points,
                                             cell_to_point=cell_to_point)
                except ValueError as e:
                    raise ValueError(f"{what}: {e}") from None
            else:
                s = Surface.read(body)
            if cache is not None:
                cache[key] = s
        style = {"opacity": alphas[i]}
        style["color"] = color if color is not None else (ISO_COLORS[i % 4] if s.kind == "iso" else DEFAULT_COLOR)
        out.append((s, style))
    return out
