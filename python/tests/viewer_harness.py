"""The viewer's message handler without a browser: a real Engine and Viewer
over a small mesh (two fields), a tab that records what it is sent, and the
checks every answer must pass. Used by test_viewer_messages.py and the fuzz
harness test_viewer_fuzz.py.
"""
import asyncio
import io
import json

import numpy as np

import tetvr
from tetvr.viewer.engine import Engine
from tetvr.viewer.messages import handle
from tetvr.viewer.session import Viewer

SIZE = (48, 32)
MAX_PIXELS = 64 * 64  # small, so that fuzzed renders stay cheap; the limit itself is one of the checks
MAX_ERROR = 400  # characters of an error message


def small_mesh() -> tetvr.Mesh:
    """A unit cube cut into five tetrahedra, with a linear and a quadratic field."""
    p = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    tets = np.array([[0, 1, 2, 4], [1, 3, 2, 7], [1, 4, 5, 7], [2, 4, 6, 7], [1, 2, 4, 7]])
    return tetvr.Mesh(p, tets, point_data={"linear": p.sum(axis=1), "quadratic": (p ** 2).sum(axis=1) - 0.5})


class RecordingTab:
    """A tab that keeps counts and the last few answers (bounded, for the 10,000-message test)."""

    def __init__(self, keep: int = 64):
        self.keep = keep
        self.answers = []
        self.counts = {"error": 0, "json": 0, "frame": 0}

    def _add(self, kind, item):
        self.counts[kind] += 1
        self.answers.append((kind, item))
        if len(self.answers) > self.keep:
            del self.answers[: len(self.answers) - self.keep]

    async def send_error(self, message):
        self._add("error", message)

    async def send_json(self, obj):
        json.dumps(obj, allow_nan=False)  # what goes to the page must be strict JSON
        self._add("json", obj)

    async def send_frame(self, header, data):
        json.dumps(header, allow_nan=False)
        self._add("frame", (header, data))

    @property
    def total(self):
        return sum(self.counts.values())


class Harness:
    """One Viewer on its own event loop; feeds messages and checks the answers."""

    def __init__(self, max_pixels: int = MAX_PIXELS):
        self.engine = Engine(small_mesh(), None, threads=1)
        self.viewer = Viewer(self.engine, "cube", "linear", SIZE, None, max_pixels=max_pixels)
        self.loop = asyncio.new_event_loop()
        self.messages = 0

    def close(self):
        self.loop.run_until_complete(self.viewer.close())
        self.loop.close()

    def feed(self, tab, texts):
        """Handles the messages in order, then waits for the renders they asked for."""

        async def go():
            for t in texts:
                await handle(self.viewer, tab, t)
            await self.viewer.idle()

        self.loop.run_until_complete(go())
        self.messages += len(texts)

    def hello(self):
        return self.loop.run_until_complete(self.viewer.call(self.viewer.hello))

    def check(self, texts, tab=None):
        """Feeds `texts` to a fresh tab and checks the invariants of the answers; returns the tab."""
        tab = tab or RecordingTab(keep=len(texts) + 4)
        errors_before = self.viewer.internal_errors
        self.feed(tab, texts)
        assert self.viewer.internal_errors == errors_before, f"an internal error on {texts!r:.300}"
        assert self.viewer.waiting == 0 and not self.viewer._newest, "a render request was left behind"
        # One answer per message, except that a newer render request may supersede an older one.
        renders = sum(1 for t in texts if _is_render(t))
        least = len(texts) - max(0, renders - 1)
        assert least <= tab.total <= len(texts), (len(texts), renders, tab.counts, tab.answers[-3:])
        for kind, a in tab.answers:
            if kind == "error":
                assert isinstance(a, str) and 0 < len(a) <= MAX_ERROR, a
            elif kind == "frame":
                check_frame(self.viewer, *a)
        return tab


def _is_render(text) -> bool:
    try:
        m = json.loads(text)
    except (ValueError, RecursionError, TypeError):
        return False
    return isinstance(m, dict) and m.get("type") == "render"


def check_frame(viewer, header, data):
    from PIL import Image

    w, h = header["width"], header["height"]
    assert 1 <= w and 1 <= h and w * h <= viewer.max_pixels, header
    im = Image.open(io.BytesIO(data))
    assert im.format.lower() == header["format"] and im.size == (w, h), (im.format, im.size, header)
    assert header["field"] in viewer.engine.fields
    json.dumps(header["camera"], allow_nan=False)
