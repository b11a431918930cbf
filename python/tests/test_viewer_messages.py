"""The viewer's message handler and its access checks, without a browser
(viewer_harness.py: a real Engine and Viewer on a small mesh). Issue 26:
deeply nested JSON gets an error and the tab stays; the work one message
may ask for is bounded; memory stays bounded over 10,000 messages; only our
Host names, our origin and the session's token are let in; `--port 99999`
is a one-line error.
"""
import gc
import json
import os
import subprocess
import sys
import tracemalloc

import pytest

pytest.importorskip("aiohttp")
pytest.importorskip("PIL")

from viewer_harness import MAX_PIXELS, Harness, RecordingTab  # noqa: E402
from tetvr.viewer.messages import MAX_DEPTH, MAX_MESSAGE  # noqa: E402
from tetvr.viewer.security import Access  # noqa: E402


@pytest.fixture(scope="module")
def h():
    harness = Harness()
    yield harness
    harness.close()


def render_msg(h, **kw):
    hello = h.hello()
    m = {"type": "render", "seq": 1, "camera": hello["camera"], "size": [40, 30]}
    m.update(kw)
    return json.dumps(m)


def last(tab):
    return tab.answers[-1]


def test_a_good_render_gives_a_frame_of_the_size_asked(h):
    tab = h.check([render_msg(h, seq=7)])
    kind, (header, data) = last(tab)
    assert kind == "frame" and header["seq"] == 7 and (header["width"], header["height"]) == (40, 30)


@pytest.mark.parametrize("text", ["[" * 5000 + "]" * 5000, '{"type": "render", "camera": ' + '{"a": ' * 3000 + "1" + "}" * 3001,
                                  "[" * 60000, '{"type": "render", "camera": [[[[[[[0]]]]]]]}'],
                         ids=["array", "object", "unclosed", "just-over"])
def test_deep_nesting_gets_an_error_and_the_tab_stays(h, text):
    assert len(text) <= MAX_MESSAGE
    tab = h.check([text, render_msg(h, seq=2)])
    kinds = [k for k, _ in tab.answers]
    assert kinds == ["error", "frame"], tab.answers
    assert f"nested deeper than {MAX_DEPTH}" in tab.answers[0][1]


@pytest.mark.parametrize("text, says", [
    ("x" * (MAX_MESSAGE + 1), "message over"),
    ('{"type": "render", "seq": 1, "camera": {}, "size": [NaN, 3]}', "NaN is not a JSON number"),
    ('{"type": "render", "size": [1' + "0" * 5000 + ', 3]}', "not JSON"),
    ('{"type": "field", "field": ["linear"]}', "field: no array"),
    ('{"type": "preset", "view": "iso", "parallel": "yes"}', "preset.parallel"),
    ('{"type": "preset", "view": "iso", "aspect": 1e999}', "aspect"),
    ('{"type": "' + "z" * 10000 + '"}', "unknown message type"),
])
def test_hostile_members_are_named_in_the_error(h, text, says):
    tab = h.check([text])
    kind, message = last(tab)
    assert kind == "error" and says in message and len(message) < 400, message


def test_image_area_is_bounded(h):
    hello = h.hello()
    over = h.check([json.dumps({"type": "render", "camera": hello["camera"], "size": [MAX_PIXELS, 2]})])
    assert "size" in last(over)[1]
    huge = h.check([json.dumps({"type": "render", "camera": hello["camera"], "size": [4097, 1]})])
    assert "size" in last(huge)[1]
    # A server for a big --size allows that size, and a 4K screen by default.
    from tetvr.viewer.session import Viewer

    v = Viewer(h.engine, "cube", "linear", (4096, 4096), None)
    assert v.max_pixels == 4096 * 4096
    v2 = Viewer(h.engine, "cube", "linear", (800, 600), None)
    assert v2.max_pixels == 3840 * 2160
    for viewer in (v, v2):
        viewer._executor.shutdown()


def test_requests_of_one_tab_coalesce(h):
    """Ten render requests in a row: the newest is rendered, the older ones superseded, nothing left queued."""
    tab = RecordingTab()
    h.feed(tab, [render_msg(h, seq=s) for s in range(10)])
    frames = [a[0]["seq"] for k, a in tab.answers if k == "frame"]
    assert frames and frames[-1] == 9 and len(frames) < 10, frames
    assert h.viewer.waiting == 0


def test_memory_is_bounded_over_ten_thousand_messages(h):
    """Issue 26.6: nothing may be kept per message (it was an ordering key per call, forever)."""
    tab = RecordingTab(keep=0)
    hello = h.hello()
    kinds = [render_msg(h, seq=1, size=[8, 6]), json.dumps({"type": "preset", "view": "+x", "aspect": 1.5}),
             json.dumps({"type": "field", "field": "quadratic"}), json.dumps({"type": "nonsense"}), "{bad json",
             json.dumps({"type": "render", "camera": hello["camera"], "field": "quadratic", "size": [6, 4],
                         "quality": "interactive"})]
    batch = [kinds[i % len(kinds)] for i in range(500)]
    h.feed(tab, batch * 4)  # warm: every field open, every cache and free list filled
    gc.collect()
    objects0 = len(gc.get_objects())
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(20):
        h.feed(tab, batch)
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(s.size_diff for s in after.compare_to(before, "filename"))
    top = "\n".join(str(s) for s in after.compare_to(before, "lineno")[:8])
    del before, after
    gc.collect()
    print(f"10,000 messages: {grown} bytes more, {len(gc.get_objects()) - objects0} more objects")
    assert 20 * len(batch) >= 10000 and tab.counts["json"] + tab.counts["error"] >= 20 * len(batch) * 4 // 6
    # The old ordering key cost about 90 bytes and 2 objects a message: 900 KiB here.
    assert grown < 128 * 1024, f"{grown} bytes more after 10,000 messages:\n{top}"
    assert len(gc.get_objects()) - objects0 < 1000
    assert h.viewer.waiting == 0 and not h.viewer._newest and h.viewer._executor._work_queue.qsize() == 0


# --- who may connect ----------------------------------------------------------------------
def test_only_our_host_names_are_served():
    a = Access("127.0.0.1", token="t0k")
    assert not a.host_ok("127.0.0.1:8000"), "nothing is served before the port is known"
    a.bind(8000)
    for ok in ("127.0.0.1:8000", "localhost:8000", "LOCALHOST:8000", "[::1]:8000"):
        assert a.host_ok(ok), ok
    for bad in ("evil.example:8000", "127.0.0.1:8001", "127.0.0.1", "localhost", "evil.example", "", None,
                "127.0.0.1:8000.evil.example", "localhost.evil.example:8000", "10.0.0.1:8000", "0.0.0.0:8000",
                "user@127.0.0.1:8000"):
        assert not a.host_ok(bad), bad
    named = Access("myhost.lan")
    named.bind(80)
    assert named.host_ok("myhost.lan") and named.host_ok("myhost.lan:80") and named.host_ok("localhost")
    assert not named.host_ok("other.lan")
    anywhere = Access("0.0.0.0")
    anywhere.bind(9000)
    assert anywhere.host_ok("10.1.2.3:9000") and anywhere.host_ok("[fe80::1]:9000")
    assert not anywhere.host_ok("evil.example:9000") and not anywhere.host_ok("10.1.2.3:9001")


def test_only_our_origin_and_token():
    a = Access("127.0.0.1", token="s3cret")
    a.bind(8000)
    assert a.origin_ok(None, "127.0.0.1:8000") and a.origin_ok("http://127.0.0.1:8000", "127.0.0.1:8000")
    for bad in ("null", "http://evil.example", "http://127.0.0.1:8001", "http://localhost:8000", "file://", ""):
        assert not a.origin_ok(bad, "127.0.0.1:8000"), bad
    assert a.token_ok("s3cret")
    for bad in (None, "", "s3cre", "s3cret ", "S3CRET", ["s3cret"]):
        assert not a.token_ok(bad), bad
    assert a.url() == "http://127.0.0.1:8000/?token=s3cret"
    assert len(Access("127.0.0.1").token) >= 40 and Access("::1").token != Access("::1").token


@pytest.mark.parametrize("port", ["99999", "-1", "http"])
def test_a_bad_port_is_a_one_line_error(port):
    r = subprocess.run([sys.executable, "-m", "tetvr.viewer", "nonexistent.vtu", "--port", port, "--no-browser"],
                       capture_output=True, text=True, timeout=60, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "--port" in r.stderr and port in r.stderr, r.stderr
