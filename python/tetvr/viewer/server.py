"""The viewer's web server (aiohttp): the page, and one WebSocket per browser tab.

Each tab sends render requests (JSON); the server keeps only each tab's
newest request, so a render never waits behind stale ones, and one render
thread serves the tabs in turn (the renderer, and under MPI every rank,
renders one frame at a time). Frames go back as a JSON header followed by
the image: JPEG while the user drags, PNG for the full-resolution still
frame. The interactive resolution is 1/ratio of the still one in each
direction: a fixed ratio, or by default one that adapts after every
interactive frame so that a frame renders within the interactive budget
(as VTK's desired update rate trades resolution for speed). Every message is checked; a bad one
gets an error message back and changes nothing.
"""
from __future__ import annotations

import asyncio
import io
import itertools
import json
import math
import os
import sys
import threading
import time
from typing import Optional

import numpy as np
from aiohttp import WSMsgType, web

from .. import Camera, _PARAVIEW, _colormap_tf, _tetvr
from .engine import Engine, colormap_names, sample

STATIC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
MAX_SIDE = 4096
MAX_POINTS = 256
MAX_MESSAGE = 1 << 20


class BadRequest(ValueError):
    pass


def _number(v, what, lo=-math.inf, hi=math.inf) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise BadRequest(f"{what}: expected a finite number, got {json.dumps(v)[:40]}")
    if not lo <= v <= hi:
        raise BadRequest(f"{what}: {v} outside [{lo}, {hi}]")
    return float(v)


def _points(v, what, cols):
    if not isinstance(v, list) or not 1 <= len(v) <= MAX_POINTS:
        raise BadRequest(f"{what}: expected a list of 1 to {MAX_POINTS} points")
    out = []
    for p in v:
        if not isinstance(p, list) or len(p) != cols:
            raise BadRequest(f"{what}: each point is a list of {cols} numbers")
        out.append([_number(x, what) for x in p])
    return out


class Viewer:
    """The server's state: the engine, the tabs, the newest request of each."""

    def __init__(self, engine: Engine, title: str, default_field: str, size, ratio: Optional[int], initial_tf=None,
                 initial_camera: Optional[dict] = None, parallel: bool = False, view: str = "iso", fit: bool = True):
        self.engine = engine
        self.fit = fit
        self.title = title
        self.default_field = default_field
        self.size = size
        self.ratio = ratio  # None: adaptive
        self.scale = float(ratio or 2)  # the interactive frame's divisor of the still size
        self.budget_s = 0.1
        self.initial_tf = initial_tf
        self.initial_camera = initial_camera
        self.parallel = parallel
        self.view = view
        self.colormaps = colormap_names()
        self._cond = threading.Condition()
        self._pending = {}  # tab -> newest request
        self._order = []  # tabs in turn
        self._stopping = False
        self._thread = None
        self.loop = None
        self.frames = 0
        self._calls = itertools.count()

    # --- requests, checked ---------------------------------------------------------
    def tf_from_spec(self, field: str, spec) -> dict:
        if spec is None:
            return self.engine.resolve_tf(field, self.initial_tf)
        if not isinstance(spec, dict):
            raise BadRequest("tf: expected an object")
        lo, hi = self.engine.field_info[field]["range"]
        if "colors" in spec:  # the loaded TF's own colours
            colors = _points(spec["colors"], "tf.colors", 4)
        else:
            name = spec.get("colormap", "viridis")
            if not isinstance(name, str) or name not in self.colormaps:
                raise BadRequest(f"tf.colormap: expected one of {', '.join(self.colormaps)}")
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
            return self.engine.resolve_tf(field, tf)
        except ValueError as e:
            raise BadRequest(str(e)) from None

    def check_render(self, msg: dict) -> dict:
        field = msg.get("field", self.default_field)
        if field not in self.engine.fields:
            raise BadRequest(f"field: no array '{field}' (the mesh has: {', '.join(self.engine.fields)})")
        quality = msg.get("quality", "still")
        if quality not in ("still", "interactive"):
            raise BadRequest("quality: expected 'still' or 'interactive'")
        size = msg.get("size", list(self.size))
        if not isinstance(size, list) or len(size) != 2:
            raise BadRequest("size: expected [width, height]")
        w, h = (int(_number(v, "size", 1, MAX_SIDE)) for v in size)
        if quality == "interactive":
            w, h = max(1, round(w / self.scale)), max(1, round(h / self.scale))
        try:
            cam = Camera.from_dict(msg["camera"]).to_dict() if isinstance(msg.get("camera"), dict) else None
        except (ValueError, TypeError) as e:
            raise BadRequest(f"camera: {e}") from None
        if cam is None:
            raise BadRequest("camera: expected an object (VTK conventions)")
        seq = msg.get("seq", 0)
        if isinstance(seq, bool) or not isinstance(seq, int):
            raise BadRequest("seq: expected an integer")
        return {"op": "render", "field": field, "camera": cam, "tf": self.tf_from_spec(field, msg.get("tf")),
                "size": [w, h], "quality": quality, "seq": seq}

    def hello(self) -> dict:
        f = self.default_field
        info = self.engine.describe(f)
        w, h = self.size
        cam = self.initial_camera or self.engine.preset(f, self.view, self.parallel, w / h)
        return {"type": "hello", "title": self.title, "fields": self.engine.fields, "field": f, "size": [w, h],
                "fit": self.fit, "ratio": self.ratio or "adaptive", "ranks": self.engine.size, "colormaps": self.colormaps, "camera": cam,
                "tf": self.engine.resolve_tf(f, self.initial_tf), "field_info": info}

    def field_message(self, field: str) -> dict:
        if field not in self.engine.fields:
            raise BadRequest(f"field: no array '{field}'")
        info = self.engine.describe(field)
        return {"type": "field", "field": field, "field_info": info, "tf": self.engine.resolve_tf(field, None)}

    # --- the render thread ---------------------------------------------------------
    def submit(self, tab, request: dict):
        with self._cond:
            self._pending[tab] = request  # supersedes the tab's older request, if any
            if tab not in self._order:
                self._order.append(tab)
            self._cond.notify()

    def forget(self, tab):
        with self._cond:
            self._pending.pop(tab, None)
            if tab in self._order:
                self._order.remove(tab)

    def _next(self):
        with self._cond:
            while not self._stopping:
                for i, tab in enumerate(self._order):
                    if tab in self._pending:
                        self._order.append(self._order.pop(i))  # the others go first next time
                        return tab, self._pending.pop(tab)
                self._cond.wait()
            return None, None

    def start(self, loop):
        self.loop = loop
        self._thread = threading.Thread(target=self._render_loop, name="tetvr-render", daemon=True)
        self._thread.start()

    def stop(self):
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join()
        self.engine.stop()

    def run_on_render_thread(self, fn):
        """Runs fn() on the render thread (every engine call stays on one thread); returns a future."""
        fut = self.loop.create_future()

        def done(ok, value):
            if not fut.done():
                (fut.set_result if ok else fut.set_exception)(value)

        self.submit(("call", next(self._calls)), {"call": fn, "done": done})
        return fut

    def _render_loop(self):
        while True:
            tab, req = self._next()
            if tab is None:
                return
            if "call" in req:
                try:
                    value, ok = req["call"](), True
                except Exception as e:
                    value, ok = e, False
                self.loop.call_soon_threadsafe(req["done"], ok, value)
                continue
            cmd = req  # checked by handle()
            t0 = time.perf_counter()
            try:
                img = self.engine.run({k: cmd[k] for k in ("op", "field", "camera", "tf", "size")})
            except Exception as e:  # checked requests fail only as a machine can (memory, a lost rank)
                if self.engine.size > 1:  # the other ranks may be inside the frame: end the job
                    print(f"tetvr view: error: {e} (rank 0)", file=sys.stderr, flush=True)
                    self.engine.comm.Abort(3)
                self.loop.call_soon_threadsafe(tab.send_error, f"render failed: {e}")
                continue
            t_render = time.perf_counter() - t0
            if self.ratio is None and cmd["quality"] == "interactive":
                # Time grows with the pixels, about as 1/scale^2: step towards the budget, gently.
                step = min(1.25, max(0.8, math.sqrt(t_render / self.budget_s)))
                self.scale = min(8.0, max(1.0, self.scale * step))
            rgb = _tetvr.composite_rgb8(img, tuple(cmd["tf"].get("background", (1, 1, 1))), "", "", 0.0, 0.0)
            data, fmt = encode(np.asarray(rgb), cmd["quality"] == "still")
            self.frames += 1
            header = {"type": "frame", "seq": cmd["seq"], "quality": cmd["quality"], "format": fmt,
                      "width": cmd["size"][0], "height": cmd["size"][1], "field": cmd["field"],
                      "render_s": t_render, "encode_s": time.perf_counter() - t0 - t_render,
                      "camera": cmd["camera"], "tf": cmd["tf"],
                      "legend": sample(cmd["tf"], *self.engine.field_info[cmd["field"]]["range"])}
            self.loop.call_soon_threadsafe(tab.send_frame, header, data)


def encode(rgb: np.ndarray, lossless: bool):
    """PNG (lossless: the still frame, as `tetvr render --out` writes its pixels) or JPEG."""
    from PIL import Image as PILImage

    im = PILImage.fromarray(rgb, "RGB")
    out = io.BytesIO()
    if lossless:
        im.save(out, format="PNG", compress_level=1)
        return out.getvalue(), "png"
    im.save(out, format="JPEG", quality=85)
    return out.getvalue(), "jpeg"


class Tab:
    """One browser tab's WebSocket."""

    def __init__(self, ws: web.WebSocketResponse):
        self.ws = ws
        self.closed = False
        self._sending = asyncio.Lock()

    def send_error(self, message: str):
        self._spawn(self._send([json.dumps({"type": "error", "message": message})]))

    def send_json(self, obj):
        self._spawn(self._send([json.dumps(obj)]))

    def send_frame(self, header, data):
        self._spawn(self._send([json.dumps(header), data]))

    def _spawn(self, coro):
        if self.closed:
            coro.close()
            return
        asyncio.ensure_future(coro)

    async def _send(self, parts):
        async with self._sending:  # a frame's header and image stay together
            try:
                for p in parts:
                    if self.closed or self.ws.closed:
                        return
                    if isinstance(p, bytes):
                        await self.ws.send_bytes(p)
                    else:
                        await self.ws.send_str(p)
            except (ConnectionError, RuntimeError):  # the tab went away
                self.closed = True


def make_app(viewer: Viewer) -> web.Application:
    app = web.Application(client_max_size=MAX_MESSAGE)

    async def index(request):
        return web.FileResponse(os.path.join(STATIC, "index.html"), headers={"Cache-Control": "no-store"})

    async def websocket(request):
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE, heartbeat=30)
        await ws.prepare(request)
        tab = Tab(ws)
        request.app["tabs"].add(tab)
        try:
            tab.send_json(await viewer.run_on_render_thread(viewer.hello))
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    await handle(viewer, tab, msg.data)
                elif msg.type == WSMsgType.BINARY:
                    tab.send_error("binary messages are not understood")
                elif msg.type == WSMsgType.ERROR:
                    break
        finally:
            tab.closed = True
            viewer.forget(tab)
            request.app["tabs"].discard(tab)
        return ws

    async def on_shutdown(app):
        for tab in list(app["tabs"]):
            tab.closed = True
            await tab.ws.close()

    app["tabs"] = set()
    app.router.add_get("/", index)
    app.router.add_get("/ws", websocket)
    app.router.add_static("/static/", STATIC)
    app.on_shutdown.append(on_shutdown)
    return app


async def handle(viewer: Viewer, tab: Tab, text: str):
    try:
        msg = json.loads(text)
    except ValueError:
        tab.send_error("not JSON")
        return
    if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
        tab.send_error("expected an object with a 'type'")
        return
    kind = msg["type"]
    try:
        if kind == "render":
            field = msg.get("field", viewer.default_field)
            if field in viewer.engine.fields and field not in viewer.engine.field_info:
                await viewer.run_on_render_thread(lambda: viewer.engine.describe(field))  # every rank opens it
            viewer.submit(tab, viewer.check_render(msg))  # supersedes the tab's older request
        elif kind == "field":
            tab.send_json(await viewer.run_on_render_thread(lambda: viewer.field_message(msg.get("field"))))
        elif kind == "preset":
            view, parallel = msg.get("view"), bool(msg.get("parallel", False))
            aspect = _number(msg.get("aspect", 1.0), "aspect", 1e-3, 1e3)
            field = msg.get("field", viewer.default_field)
            if view not in ("+x", "-x", "+y", "-y", "+z", "-z", "iso") or field not in viewer.engine.fields:
                raise BadRequest("preset: expected a view (+x -x +y -y +z -z iso) and a field")
            def preset():
                viewer.engine.describe(field)
                return viewer.engine.preset(field, view, parallel, aspect)

            cam = await viewer.run_on_render_thread(preset)
            tab.send_json({"type": "camera", "camera": cam, "view": view})
        else:
            tab.send_error(f"unknown message type '{kind[:40]}'")
    except (BadRequest, ValueError, TypeError) as e:
        tab.send_error(str(e))
