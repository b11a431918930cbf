"""One message from a page, checked and handled: the only way a tab's input
reaches the renderer.

`handle(viewer, tab, text)` is a plain coroutine over a Viewer (session.py),
a tab (anything with the coroutines send_json, send_error and send_frame)
and the message's text, so the tests and the fuzz harness drive it without
a browser or a socket. Every message gets exactly one answer: an error that
says what is wrong (and changes nothing), the reply to a question (field,
preset), or, for a render request, a frame later (or an error if the render
fails). Each field is checked for its type, finiteness and range before any
of it reaches the library, which then checks cameras and TFs with the CLI's
own parsers.
"""
from __future__ import annotations

import json
import math
import sys
import traceback

from .. import Camera, _colormap_tf

MAX_MESSAGE = 64 * 1024  # bytes: a TF of 256 colours and 256 opacity points is about 30 KiB
MAX_DEPTH = 6  # JSON nesting: the deepest valid member, tf.colors[i][j], lies at depth 4
MAX_POINTS = 256  # points of a TF's colour or opacity curve
MAX_SIDE = 4096  # pixels per side
VIEWS = ("+x", "-x", "+y", "-y", "+z", "-z", "iso")
MAX_ISOSURFACES = 4  # the surfaces panel's isosurfaces (the CLI's iso colours cycle over four)


class BadRequest(ValueError):
    """A message the server refuses; its text goes back to the tab."""


def _quote(v, n: int = 40) -> str:
    """A short quotation of what the page sent, for an error message (never the whole of a large value)."""
    try:
        text = json.dumps(v)
    except (TypeError, ValueError, RecursionError):
        text = type(v).__name__
    return text if len(text) <= n else text[:n] + "..."


def _number(v, what, lo=-math.inf, hi=math.inf) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise BadRequest(f"{what}: expected a finite number, got {_quote(v)}")
    try:
        f = float(v)
    except OverflowError:  # an integer too large for a double
        raise BadRequest(f"{what}: {_quote(v)} is out of range") from None
    if not math.isfinite(f):
        raise BadRequest(f"{what}: expected a finite number, got {_quote(v)}")
    if not lo <= f <= hi:
        raise BadRequest(f"{what}: {_quote(v)} outside [{lo}, {hi}]")
    return f


def _points(v, what, cols):
    if not isinstance(v, list) or not 1 <= len(v) <= MAX_POINTS:
        raise BadRequest(f"{what}: expected a list of 1 to {MAX_POINTS} points")
    out = []
    for p in v:
        if not isinstance(p, list) or len(p) != cols:
            raise BadRequest(f"{what}: each point is a list of {cols} numbers")
        out.append([_number(x, what) for x in p])
    return out


def _depth(obj) -> int:
    """The nesting depth of parsed JSON (1 for a scalar), walked without recursion."""
    deepest, stack = 0, [(obj, 1)]
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if d > MAX_DEPTH:
            break
        if isinstance(v, dict):
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, list):
            stack.extend((x, d + 1) for x in v)
    return deepest


def _no_constant(name):
    raise BadRequest(f"not JSON: {name} is not a JSON number")


def parse(text) -> dict:
    """The message's JSON object, bounded in size and nesting, with a string 'type'."""
    if not isinstance(text, str):
        raise BadRequest("binary messages are not understood")
    if len(text) > MAX_MESSAGE:
        raise BadRequest(f"message over {MAX_MESSAGE} bytes")
    try:
        msg = json.loads(text, parse_constant=_no_constant)
    except RecursionError:  # the decoder's own guard: refuse rather than drop the tab
        raise BadRequest(f"JSON nested deeper than {MAX_DEPTH} levels") from None
    except BadRequest:
        raise
    except ValueError as e:  # JSONDecodeError, or an integer with too many digits
        raise BadRequest(f"not JSON ({str(e)[:80]})") from None
    if _depth(msg) > MAX_DEPTH:
        raise BadRequest(f"JSON nested deeper than {MAX_DEPTH} levels")
    if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
        raise BadRequest("expected an object with a 'type'")
    return msg


def check_field(viewer, msg: dict) -> str:
    field = msg.get("field", viewer.default_field)
    if not isinstance(field, str) or field not in viewer.engine.fields:
        raise BadRequest(f"field: no array {_quote(field)} (the mesh has: {', '.join(viewer.engine.fields)})")
    return field


def check_tf(viewer, field: str, spec) -> dict:
    """The page's TF spec as the renderer takes it (the field's range is known: describe() ran)."""
    if spec is None:
        return viewer.engine.resolve_tf(field, viewer.initial_tf)
    if not isinstance(spec, dict):
        raise BadRequest("tf: expected an object")
    lo, hi = viewer.engine.field_info[field]["range"]
    if "colors" in spec:  # the loaded TF's own colours
        colors = _points(spec["colors"], "tf.colors", 4)
    else:
        name = spec.get("colormap", "viridis")
        if not isinstance(name, str) or name not in viewer.colormaps:
            raise BadRequest(f"tf.colormap: expected one of {', '.join(viewer.colormaps)}")
        crange = _points([spec.get("range", [lo, hi])], "tf.range", 2)[0]
        if not crange[1] > crange[0]:
            crange = [crange[0], crange[0] + 1.0]
        colors = _colormap_tf(name, crange[0], crange[1])["colors"]
    tf = {"colors": colors, "opacity": _points(spec.get("opacity"), "tf.opacity", 2)}
    if any(a < 0 or a > 1 for _, a in tf["opacity"]):
        raise BadRequest("tf.opacity: each opacity must lie in [0, 1]")
    tf["opacity"].sort(key=lambda p: p[0])
    tf["unit_distance"] = _number(spec.get("unit_distance"), "tf.unit_distance", 1e-300)
    if "background" in spec:
        tf["background"] = [_number(c, "tf.background", 0, 1) for c in _points([spec["background"]], "tf.background", 3)[0]]
    try:
        return viewer.engine.resolve_tf(field, tf)
    except ValueError as e:
        raise BadRequest(f"tf: {e}") from None


def check_size(viewer, msg: dict, quality: str):
    size = msg.get("size", list(viewer.size))
    if not isinstance(size, list) or len(size) != 2:
        raise BadRequest("size: expected [width, height]")
    w, h = (int(_number(v, "size", 1, MAX_SIDE)) for v in size)
    if w * h > viewer.max_pixels:
        raise BadRequest(f"size: {w}x{h} is over this server's limit of {viewer.max_pixels} pixels")
    if quality == "interactive":
        w, h = max(1, round(w / viewer.scale)), max(1, round(h / viewer.scale))
    return [w, h]


def check_camera(v) -> dict:
    if not isinstance(v, dict):
        raise BadRequest("camera: expected an object (VTK conventions)")
    for k in ("position", "focal_point", "view_up"):  # named here; the library then checks the geometry
        if k in v:
            _points([v[k]], f"camera.{k}", 3)
    for k in ("view_angle", "parallel_scale"):
        if k in v:
            _number(v[k], f"camera.{k}")
    if not isinstance(v.get("parallel_projection", False), bool):
        raise BadRequest("camera.parallel_projection: expected true or false")
    try:
        return Camera.from_dict(v).to_dict()
    except (ValueError, TypeError) as e:
        raise BadRequest(f"camera: {str(e)[:200]}") from None


async def check_surfaces(viewer, v):
    """The surfaces panel's state as `tetvr render`'s options: (["boundary", "iso:F=V", ...], opacity).

    The spec texts are the CLI's (docs/surfaces.md), built here, in the order the CLI takes them (the
    boundary first), so the frame header's copy is what Save writes and what reproduces the frame."""
    if v is None:
        return [], 1.0
    if not isinstance(v, dict):
        raise BadRequest("surfaces: expected an object")
    specs = []
    boundary = v.get("boundary", False)
    if not isinstance(boundary, bool):
        raise BadRequest("surfaces.boundary: expected true or false")
    if boundary:
        specs.append("boundary")
    iso = v.get("iso", [])
    if not isinstance(iso, list) or len(iso) > MAX_ISOSURFACES:
        raise BadRequest(f"surfaces.iso: expected a list of at most {MAX_ISOSURFACES} isosurfaces")
    for s in iso:
        if not isinstance(s, dict):
            raise BadRequest("surfaces.iso: each isosurface is an object with a field and a value")
        field = s.get("field")
        if not isinstance(field, str) or field not in viewer.engine.iso_fields:
            raise BadRequest(f"surfaces.iso.field: no point array {_quote(field)} (isosurfaces of: "
                             f"{', '.join(viewer.engine.iso_fields) or 'none'})")
        value = _number(s.get("value"), "surfaces.iso.value")
        specs.append(f"iso:{field}={value!r}")
    opacity = _number(v.get("opacity", 1.0), "surfaces.opacity", 0.0, 1.0)
    if not opacity > 0:
        raise BadRequest("surfaces.opacity: must lie in (0, 1]")
    return specs, opacity


async def check_render(viewer, msg: dict) -> dict:
    field = check_field(viewer, msg)
    quality = msg.get("quality", "still")
    if quality not in ("still", "interactive"):
        raise BadRequest("quality: expected 'still' or 'interactive'")
    size = check_size(viewer, msg, quality)
    cam = check_camera(msg.get("camera"))
    seq = msg.get("seq", 0)
    if isinstance(seq, bool) or not isinstance(seq, int) or abs(seq) > 2 ** 53:
        raise BadRequest("seq: expected an integer")
    await viewer.describe(field)  # the field's range (the TF's check needs it), on every rank
    surfaces, opacity = await check_surfaces(viewer, msg.get("surfaces"))
    return {"op": "render", "field": field, "camera": cam, "tf": check_tf(viewer, field, msg.get("tf")),
            "size": size, "quality": quality, "seq": seq, "surfaces": surfaces, "surface_opacity": opacity}


async def _preset(viewer, msg: dict) -> dict:
    view, parallel = msg.get("view"), msg.get("parallel", False)
    if view not in VIEWS:
        raise BadRequest(f"preset: expected a view ({' '.join(VIEWS)}), got {_quote(view)}")
    if not isinstance(parallel, bool):
        raise BadRequest("preset.parallel: expected true or false")
    aspect = _number(msg.get("aspect", 1.0), "aspect", 1e-3, 1e3)
    field = check_field(viewer, msg)
    await viewer.describe(field)
    cam = await viewer.call(lambda: viewer.engine.preset(field, view, parallel, aspect))
    return {"type": "camera", "camera": cam, "view": view}


async def handle(viewer, tab, text) -> None:
    """Checks and acts on one message; never raises (a fault of the server's own is logged and answered)."""
    try:
        msg = parse(text)
        kind = msg["type"]
        if kind == "render":
            viewer.submit(tab, await check_render(viewer, msg))  # supersedes the tab's older request
        elif kind == "field":
            field = check_field(viewer, msg)
            await tab.send_json(await viewer.call(lambda: viewer.field_message(field)))
        elif kind == "preset":
            await tab.send_json(await _preset(viewer, msg))
        elif kind == "range":  # an isosurface's field: its range, for the value slider
            field = msg.get("field")
            if not isinstance(field, str) or field not in viewer.engine.iso_fields:
                raise BadRequest(f"range.field: no point array {_quote(field)}")
            lo_hi = await viewer.call(lambda: viewer.engine.iso_range(field))
            await tab.send_json({"type": "range", "field": field, "range": lo_hi})
        else:
            raise BadRequest(f"unknown message type {_quote(kind)}")
    except BadRequest as e:
        await tab.send_error(str(e))
    except ValueError as e:  # the library refused a checked value (its message says why)
        await tab.send_error(str(e)[:300])
    except Exception as e:  # a defect: say so to the tab and the log, keep serving
        viewer.internal_errors += 1
        print(f"tetvr view: internal error on a message: {e!r}", file=sys.stderr, flush=True)
        traceback.print_exc(file=sys.stderr)
        await tab.send_error(f"internal error: {type(e).__name__}")
