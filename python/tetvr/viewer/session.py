"""The viewer's state and its render thread: the engine, each tab's newest
render request, and the frames made from them.

Every call into the engine runs on one thread, the single worker of a
ThreadPoolExecutor (the renderer, and under MPI every rank, renders one frame
at a time); the event loop awaits it through asyncio.wrap_future. Each tab
holds at most one waiting render request: a newer one replaces it, so a
render never waits behind stale ones, and a tab has at most one render in
the executor's queue, so the tabs take turns (first come, first served).
Nothing here grows with the number of messages: the state is one slot per
open tab.

Frames go back as a JSON header followed by the image: JPEG while the user
drags, PNG for the full-resolution still frame. The interactive resolution
is 1/scale of the still one in each direction: a fixed ratio, or by default
one that adapts after every interactive frame so that a frame renders within
the interactive budget (as VTK's desired update rate trades resolution for
speed).
"""
from __future__ import annotations

import asyncio
import io
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Optional

import numpy as np

from .. import _tetvr
from .engine import Engine, colormap_names, sample
from .messages import MAX_SIDE, BadRequest


class Viewer:
    """One served mesh: the engine, the render thread, one request slot per tab."""

    def __init__(self, engine: Engine, title: str, default_field: str, size, ratio: Optional[int], initial_tf=None,
                 initial_camera: Optional[dict] = None, parallel: bool = False, view: str = "iso", fit: bool = True,
                 max_pixels: Optional[int] = None):
        self.engine = engine
        self.title = title
        self.default_field = default_field
        self.size = size
        self.fit = fit
        self.ratio = ratio  # None: adaptive
        self.scale = float(ratio or 2)  # the interactive frame's divisor of the still size
        self.budget_s = 0.1
        self.initial_tf = initial_tf
        self.initial_camera = initial_camera
        self.parallel = parallel
        self.view = view
        # The largest image a tab may ask for: a 4K screen, or the --size given, whichever is larger.
        self.max_pixels = max_pixels or max(3840 * 2160, size[0] * size[1])
        assert self.max_pixels <= MAX_SIDE * MAX_SIDE
        self.colormaps = colormap_names()
        self.frames = 0
        self.internal_errors = 0  # defects met while handling messages (the fuzz harness reads it)
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="tetvr-render")
        self._newest = {}  # tab -> its newest render request not yet started
        self._drains = {}  # tab -> the task that renders its requests in turn

    # --- the render thread --------------------------------------------------------
    async def call(self, fn):
        """fn() on the render thread (every engine call stays on one thread)."""
        return await asyncio.wrap_future(self._executor.submit(fn))

    async def describe(self, field: str) -> dict:
        """The field's range and histogram; the first time, every rank opens its renderer."""
        info = self.engine.field_info.get(field)
        return info if info is not None else await self.call(lambda: self.engine.describe(field))

    def hello(self) -> dict:
        """Render thread: the first message to a tab."""
        f = self.default_field
        info = self.engine.describe(f)
        w, h = self.size
        cam = self.initial_camera or self.engine.preset(f, self.view, self.parallel, w / h)
        return {"type": "hello", "title": self.title, "fields": self.engine.fields, "field": f, "size": [w, h],
                "fit": self.fit, "ratio": self.ratio or "adaptive", "ranks": self.engine.size,
                "colormaps": self.colormaps, "max_pixels": self.max_pixels, "camera": cam,
                "tf": self.engine.resolve_tf(f, self.initial_tf), "field_info": info,
                "iso_fields": self.engine.iso_fields}

    def field_message(self, field: str) -> dict:
        """Render thread: a field's range, histogram and default TF."""
        info = self.engine.describe(field)
        return {"type": "field", "field": field, "field_info": info, "tf": self.engine.resolve_tf(field, None)}

    # --- render requests, one slot per tab ------------------------------------------------
    def submit(self, tab, cmd: dict):
        """Queues a checked render request; it replaces the tab's waiting one, if any."""
        self._newest[tab] = cmd
        if tab not in self._drains:
            self._drains[tab] = asyncio.ensure_future(self._drain(tab))

    def forget(self, tab):
        """The tab went away: drop its waiting request; a render of its in progress is not sent."""
        self._newest.pop(tab, None)
        task = self._drains.pop(tab, None)
        if task is not None:
            task.cancel()

    async def _drain(self, tab):
        try:
            while (cmd := self._newest.pop(tab, None)) is not None:
                try:
                    header, data = await self.call(lambda: self._render(cmd))
                except asyncio.CancelledError:
                    raise
                except Exception as e:  # checked requests fail only as a machine can (memory, a lost rank)
                    await tab.send_error(f"render failed: {str(e)[:300]}")
                    continue
                await tab.send_frame(header, data)  # waits for the socket: one frame in memory per tab
        finally:
            if self._drains.get(tab) is asyncio.current_task():
                del self._drains[tab]

    def _render(self, cmd: dict):
        """Render thread: one frame and its header."""
        t0 = time.perf_counter()
        try:
            img = self.engine.run({k: cmd[k] for k in ("op", "field", "camera", "tf", "size", "surfaces",
                                                       "surface_opacity")})
        except Exception as e:
            if self.engine.size > 1:  # the other ranks may be inside the frame: end the job
                print(f"tetvr view: error: {e} (rank 0)", file=sys.stderr, flush=True)
                self.engine.comm.Abort(3)
            raise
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
                  "camera": cmd["camera"], "tf": cmd["tf"], "surfaces": cmd["surfaces"],
                  "surface_opacity": cmd["surface_opacity"],
                  "legend": sample(cmd["tf"], *self.engine.field_info[cmd["field"]]["range"])}
        return header, data

    async def idle(self):
        """Waits until no tab has a render request queued or in progress (tests, shutdown)."""
        while self._drains:
            await asyncio.gather(*list(self._drains.values()), return_exceptions=True)

    @property
    def waiting(self) -> int:
        """Tabs with a render request queued or in progress (bounded by the open tabs)."""
        return len(self._drains)

    async def close(self):
        """Drops the waiting requests, lets the frame in progress finish, stops every rank."""
        for tab in list(self._drains):
            self.forget(tab)
        await self.call(self.engine.stop)
        self._executor.shutdown(wait=True)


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


__all__ = ["Viewer", "BadRequest", "encode"]
