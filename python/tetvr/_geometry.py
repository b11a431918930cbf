"""What a frame composites with its volume (issue 24), checked and converted
for the core: opaque surfaces as distances (``depth_in``) or as a VTK/OpenGL
z-buffer with the camera's clipping range (``zbuffer``, ``clipping_range``),
their colour (``color_in``), and the depth-out threshold (``depth_out``).

Every image here has row 0 at the top, as the package's images (and
``pyvista.Plotter.screenshot``) do. Arrays come as any numpy array of
numbers: float32 in native byte order is read in place with its strides (a
stride of 0 from ``np.broadcast_to``, negative ones from ``z[::-1]``); other
float and integer dtypes, and big-endian arrays, are converted to float32
once (the core's type, so a float64 distance is rounded to the nearest
float32). Values are checked here, with the pixel named: NaN anywhere, a
negative distance, a z-buffer outside [0, 1], a colour outside [0, 1].
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np


def _float_image(a, what: str, shape: tuple, size: tuple, integers: bool = True) -> np.ndarray:
    """`a` as a float32 array of `shape` (the core reads its strides as they are)."""
    if not isinstance(a, np.ndarray):
        try:
            a = np.asarray(a)
        except Exception as e:  # ragged lists and the like
            raise TypeError(f"{what}: not an array ({e})") from None
    kinds = "fiu" if integers else "f"
    if a.dtype.kind not in kinds or a.dtype.fields is not None:
        hint = "" if integers else " (for an 8-bit image pass img / 255)"
        raise TypeError(f"{what}: expected {'numbers' if integers else 'floats in [0, 1]'}, got dtype {a.dtype}{hint}")
    if a.shape != shape:
        want = ", ".join(str(n) for n in shape)
        raise ValueError(f"{what}: expected shape ({want}) for a {size[0]}x{size[1]} image, got {a.shape}")
    if a.dtype != np.float32 or not a.dtype.isnative:
        a = a.astype(np.float32)
    if not a.flags.aligned or any(s % a.itemsize for s in a.strides):
        a = np.ascontiguousarray(a)
    return a


def _first(mask: np.ndarray) -> str:
    """'(x=3, y=5)': the first pixel (in row order) where `mask` holds."""
    idx = np.argwhere(mask)[0]
    return f"(x={idx[1]}, y={idx[0]})"


def _finite_range(v, what: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"{what}: expected a number, got {v!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{what} is {x} (it must be finite)")
    return x


def frame_geometry(size: tuple, parallel: bool, depth_in=None, color_in=None, zbuffer=None, clipping_range=None,
                   depth_out=None, surfaces=None) -> Optional[dict]:
    """The core's geometry dict for a frame of `size` (W, H), or None when nothing is given.
    `surfaces`: tetvr.Surface objects or (Surface, style) pairs, rasterised by the core."""
    if surfaces is not None:
        from ._surfaces import styled

        g = frame_geometry(size, parallel, depth_in, color_in, zbuffer, clipping_range, depth_out) or {}
        g["surfaces"] = styled(surfaces)
        return g
    if depth_in is None and zbuffer is None and color_in is None and (depth_out is None or depth_out is False):
        if clipping_range is not None:
            raise ValueError("clipping_range: only with zbuffer (it converts the z-buffer's values)")
        return None
    w, h = size
    g = {}
    if depth_in is not None and zbuffer is not None:
        raise ValueError("depth_in and zbuffer: give one of them (both say where the opaque surfaces are)")
    if depth_in is not None:
        d = _float_image(depth_in, "depth_in", (h, w), size)
        with np.errstate(invalid="ignore"):
            bad = np.isnan(d)
            if bad.any():
                raise ValueError(f"depth_in: NaN at pixel {_first(bad)} (a distance >= 0 along the ray, or inf: no surface)")
            bad = d < 0
            if bad.any():
                raise ValueError(f"depth_in: {float(d[tuple(np.argwhere(bad)[0])])} at pixel {_first(bad)} "
                                 "(distances along the rays must be >= 0, or inf: no surface)")
        g["depth"] = d
    if zbuffer is not None:
        z = _float_image(zbuffer, "zbuffer", (h, w), size)
        bad = ~((z >= 0) & (z <= 1))  # NaN too
        if bad.any():
            raise ValueError(f"zbuffer: {float(z[tuple(np.argwhere(bad)[0])])} at pixel {_first(bad)} "
                             "(a window z-buffer holds values in [0, 1]; 1: nothing drawn)")
        if clipping_range is None:
            raise ValueError("zbuffer: needs clipping_range=(near, far), the camera's clipping range it was drawn with")
        try:
            near, far = clipping_range
        except (TypeError, ValueError):
            raise TypeError(f"clipping_range: expected (near, far), got {clipping_range!r}") from None
        near, far = _finite_range(near, "clipping_range near"), _finite_range(far, "clipping_range far")
        if not (far > near and (near >= 0 if parallel else near > 0)):
            need = "0 <= near < far" if parallel else "0 < near < far (a perspective camera)"
            raise ValueError(f"clipping_range ({near}, {far}): expected {need}")
        g.update(zbuffer=z, near=near, far=far)
    elif clipping_range is not None:
        raise ValueError("clipping_range: only with zbuffer (it converts the z-buffer's values)")
    if color_in is not None:
        if depth_in is None and zbuffer is None:
            raise ValueError("color_in: needs depth_in or zbuffer (where the surfaces are)")
        c = np.asarray(color_in) if not isinstance(color_in, np.ndarray) else color_in
        if c.ndim == 3 and c.shape[:2] == (h, w) and c.shape[2] == 3 and c.dtype.kind == "f":
            c = np.concatenate([c, np.ones((h, w, 1), c.dtype)], axis=2)  # RGB: opaque
        c = _float_image(c, "color_in", (h, w, 4), size, integers=False)
        bad = ~((c >= 0) & (c <= 1)).all(axis=2)
        if bad.any():
            raise ValueError(f"color_in: {c[tuple(np.argwhere(bad)[0])].tolist()} at pixel {_first(bad)} "
                             "(premultiplied RGBA, each in [0, 1])")
        g["color"] = c
    if not (depth_out is None or depth_out is False):
        t = 0.5 if depth_out is True else _finite_range(depth_out, "depth_out")
        if not 0 < t <= 1:
            raise ValueError(f"depth_out {t}: expected an opacity in (0, 1] (or True: 0.5)")
        g["depth_out"] = t
    return g
