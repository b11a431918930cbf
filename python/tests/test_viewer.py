"""`tetvr view` in a real browser: Debian's Chromium, headless, driven by
Playwright. The server runs as a user starts it (the CLI, on one process or
under mpiexec -n 2); the page is used with the mouse. Checks: a non-blank
frame arrives; dragging changes the camera and the image; moving an opacity
point changes the image; switching the field; the saved camera and TF make
`tetvr render` reproduce the shown full-resolution frame bit for bit; a
reload, two tabs and a tab that vanishes; malformed messages; pages from
another origin, a foreign Host (DNS rebinding) and a missing token are
refused; Ctrl-C ends every rank. Screenshots go to build/test-output/viewer/.
"""
import asyncio
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
import pytest

from conftest import CLI, ROOT

pytest.importorskip("aiohttp")
PIL = pytest.importorskip("PIL.Image")
sync_api = pytest.importorskip("playwright.sync_api")

CHROMIUM = os.environ.get("TETVR_CHROMIUM", "/usr/bin/chromium")
SHOTS = os.path.join(ROOT, "build", "test-output", "viewer")
SIZE = (320, 224)
EVIL = "evil.example"
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1", "OMPI_MCA_rmaps_base_oversubscribe": "1"}


@pytest.fixture(scope="module")
def bluntfin(tmp_path_factory):
    """The Blunt Fin made from the PLOT3D files in the repository (as make demo does)."""
    out = str(tmp_path_factory.mktemp("bluntfin") / "bluntfin.vtk")
    d = os.path.join(ROOT, "share", "data", "bluntfin")
    subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "plot3d_to_vtk.py"), os.path.join(d, "bluntfinxyz.bin"),
                    os.path.join(d, "bluntfinq.bin"), out], check=True, stdout=subprocess.DEVNULL)
    return out


class Server:
    """`[mpiexec -n P] tetvr view MESH --no-browser ...`, its URL read from its first line."""

    def __init__(self, mesh, ranks=1, extra=()):
        if not os.path.exists(CLI):
            pytest.skip(f"{CLI}: build the CLI first (make)")
        self.ranks = ranks
        cmd = [CLI, "view", mesh, "--no-browser", "--size", f"{SIZE[0]}x{SIZE[1]}", "--tf",
               os.path.join(ROOT, "share", "bluntfin_tf.json"), "--threads", "2", *extra]
        if ranks > 1:
            cmd = ["mpiexec", "-n", str(ranks), *cmd]
        env = dict(os.environ, TETVR_PYTHON=sys.executable, PYTHONUNBUFFERED="1", **MPI_ENV)
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                                     start_new_session=True)
        self.lines = []
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line)
            m = re.search(r"at ((http://127\.0\.0\.1:\d+/)\?token=([\w-]+))", line)
            if m:
                self.url, self.base, self.token = m.groups()  # the page's URL, the server's, the session's token
                self.ws_url = f"{self.base}ws?token={self.token}"
                return
        self.proc.kill()
        raise AssertionError("the viewer did not start:\n" + "".join(self.lines) + self.proc.stdout.read())

    def alive(self):
        return self.proc.poll() is None

    def stop(self):
        """Ctrl-C (SIGINT to the job, as a terminal sends it); every rank must end, soon."""
        t0 = time.monotonic()
        os.killpg(self.proc.pid, signal.SIGINT)
        try:
            rest, _ = self.proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            raise AssertionError("the viewer did not end within 15 s of Ctrl-C")
        self.lines.append(rest)
        return time.monotonic() - t0, self.proc.returncode, "".join(self.lines)


@pytest.fixture(scope="module")
def browser():
    if not os.path.exists(CHROMIUM):
        pytest.fail(f"{CHROMIUM}: Debian's chromium is not installed (scripts/install-deps.sh installs it)")
    profile = tempfile.mkdtemp(prefix="tetvr-chromium-")
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, accept_downloads=True, viewport={"width": 940, "height": 560},
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--no-first-run", "--disable-quic",
                  # A rebinding attacker's name that resolves to this machine (test_foreign_pages_are_refused).
                  f"--host-resolver-rules=MAP {EVIL} 127.0.0.1"])
        yield ctx
        ctx.close()
    shutil.rmtree(profile, ignore_errors=True)


def shot(page, name):
    os.makedirs(SHOTS, exist_ok=True)
    page.screenshot(path=os.path.join(SHOTS, name + ".png"))


def stills(page):
    return page.evaluate("window.tetvr.stills")


def wait_still(page, after, timeout=60000):
    """Waits for a full-resolution frame newer than `after` stills, and for the page to be idle."""
    page.wait_for_function(f"window.tetvr.stills > {after} && !window.tetvr.state.pending && !window.tetvr.state.drag",
                           timeout=timeout)
    # Motion may have queued one more still: wait until the newest request is shown.
    page.wait_for_function("window.tetvr.state.shownSeq === window.tetvr.state.seq", timeout=timeout)
    return page.evaluate("window.tetvr.last")


def download(page, button, path):
    with page.expect_download() as d:
        page.click(button)
    d.value.save_as(path)
    return path


def pixels(path):
    return np.asarray(PIL.open(path).convert("RGB"))


def shown_png(page, tmp, name):
    return pixels(download(page, "#save-png", os.path.join(tmp, name)))


def drag(page, selector, x0, y0, x1, y1, steps=8):
    page.locator(selector).scroll_into_view_if_needed()  # the panel scrolls (a click on Save scrolls it down)
    box = page.locator(selector).bounding_box()
    page.mouse.move(box["x"] + x0, box["y"] + y0)
    page.mouse.down()
    for i in range(1, steps + 1):
        page.mouse.move(box["x"] + x0 + (x1 - x0) * i / steps, box["y"] + y0 + (y1 - y0) * i / steps)
        time.sleep(0.03)
    page.mouse.up()


def cli_render(mesh, ranks, field, size, camera, tf, out):
    cmd = [CLI, "render", mesh, "--field", field, "--size", f"{size[0]}x{size[1]}", "--camera", camera, "--tf", tf,
           "--out", out, "--no-table", "--threads", "2"]
    if ranks > 1:
        cmd = ["mpiexec", "-n", str(ranks), *cmd]
    subprocess.run(cmd, check=True, env=dict(os.environ, **MPI_ENV), stderr=subprocess.PIPE)
    return pixels(out)


def in_thread(coro):
    """Runs an aiohttp client coroutine on a thread of its own (Playwright's sync API holds this thread's loop)."""
    box = {}

    def run():
        try:
            box["value"] = asyncio.run(coro)
        except BaseException as e:  # re-raised below
            box["error"] = e

    t = threading.Thread(target=run)
    t.start()
    t.join()
    if "error" in box:
        raise box["error"]
    return box["value"]


@pytest.mark.parametrize("ranks", [1, 2], ids=["np1", "np2"])
def test_explore_and_reproduce(bluntfin, browser, tmp_path, ranks):
    server = Server(bluntfin, ranks)
    page = browser.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(server.url)
        first = wait_still(page, 0)
        assert first["width"] == SIZE[0] and first["height"] == SIZE[1]
        img0 = shown_png(page, tmp_path, "first.png")
        assert img0.shape == (SIZE[1], SIZE[0], 3)
        assert np.ptp(img0.reshape(-1, 3), axis=0).max() > 60, "the first frame is blank"
        shot(page, f"np{ranks}_1_first")

        # Drag: the camera and the image change; interactive frames come at the lower resolution.
        n = stills(page)
        drag(page, "#view", 200, 200, 290, 240)
        after = wait_still(page, n)
        assert after["camera"]["position"] != first["camera"]["position"]
        assert any(f["quality"] == "interactive" for f in page.evaluate("window.tetvr.latencies"))
        img1 = shown_png(page, tmp_path, "dragged.png")
        assert np.abs(img1.astype(int) - img0).max() > 30, "the image did not change with the camera"
        shot(page, f"np{ranks}_2_dragged")

        # An opacity point moved down to zero: the image changes.
        p = page.evaluate("(() => { const o = window.tetvr.state.tf.opacity; const i = o.length - 2;"
                          " return [editorX(o[i][0]), editorY(o[i][1])]; })()")
        n = stills(page)
        drag(page, "#tf-editor", p[0], p[1], p[0], 150)
        moved = wait_still(page, n)
        assert moved["tf"]["opacity"] != after["tf"]["opacity"]
        img2 = shown_png(page, tmp_path, "opacity.png")
        assert np.abs(img2.astype(int) - img1).max() > 10, "the image did not change with the opacity"
        shot(page, f"np{ranks}_3_opacity")

        # Another field.
        n = stills(page)
        page.select_option("#field", "pressure")
        pressed = wait_still(page, n)
        assert pressed["field"] == "pressure"
        shot(page, f"np{ranks}_4_pressure")

        # The saved camera and TF reproduce the shown frame in batch, bit for bit.
        shown = shown_png(page, tmp_path, "shown.png")
        cam = download(page, "#save-camera", str(tmp_path / "camera.json"))
        tf = download(page, "#save-tf", str(tmp_path / "tf.json"))
        assert json.load(open(cam)) == pressed["camera"] and json.load(open(tf)) == pressed["tf"]
        batch = cli_render(bluntfin, ranks, "pressure", SIZE, cam, tf, str(tmp_path / "batch.png"))
        assert batch.shape == shown.shape
        assert np.array_equal(batch, shown), f"{(batch != shown).any(axis=2).sum()} pixels differ from tetvr render"
        assert not errors, errors
    finally:
        page.close()
        elapsed, code, log = server.stop()
    assert "tetvr view: stopped" in log, log
    assert elapsed < 10, f"Ctrl-C took {elapsed:.1f} s to end {ranks} rank(s)"


def test_reload_two_tabs_and_a_tab_that_vanishes(bluntfin, browser):
    server = Server(bluntfin)
    try:
        a, b = browser.new_page(), browser.new_page()
        a.goto(server.url)
        b.goto(server.url)
        wait_still(a, 0)
        wait_still(b, 0)
        a.reload()
        wait_still(a, 0)
        # A tab closed while its frame renders: the server and the other tab go on.
        drag(b, "#view", 100, 100, 180, 120, steps=4)
        b.close()
        n = stills(a)
        drag(a, "#view", 100, 100, 60, 160)
        wait_still(a, n)
        shot(a, "reloaded")
        a.close()
        assert server.alive()
    finally:
        elapsed, code, log = server.stop()
    assert code == 0, log


def test_malformed_messages_change_nothing(bluntfin, browser):
    from aiohttp import ClientSession, WSMsgType

    server = Server(bluntfin)
    bad = ["not json", "[1, 2]", '{"type": 3}', '{"type": "nonsense"}', '{"type": "render", "camera": "x"}',
           '{"type": "render", "camera": {"position": [0, 0, 1]}, "size": [100000000, 1]}',
           '{"type": "render", "camera": {"position": [1e400, 0, 0]}}',
           '{"type": "render", "camera": {"position": [0,0,5], "focal_point": [0,0,0], "view_up": [0,1,0]},'
           ' "tf": {"colormap": "nope", "opacity": [[0, 1]], "unit_distance": 1}}',
           '{"type": "render", "camera": {"position": [0,0,5], "focal_point": [0,0,0], "view_up": [0,1,0]},'
           ' "tf": {"colormap": "viridis", "opacity": [[0, 7]], "unit_distance": -1}}',
           '{"type": "render", "field": "no_such_field", "camera": {}}', '{"type": "field", "field": null}',
           '{"type": "preset", "view": "sideways"}', '{"type": "render", "seq": "x", "camera": {}}',
           "[" * 50000, '{"type": "render", "camera": ' + '{"a": ' * 8000 + "1" + "}" * 8001]  # deep nesting, under 64 KiB

    async def hostile():
        async with ClientSession() as s:
            async with s.ws_connect(server.ws_url) as ws:
                hello = json.loads((await ws.receive()).data)
                assert hello["type"] == "hello"
                for m in bad:
                    await ws.send_str(m)
                await ws.send_bytes(b"\x00\x01binary")
                errors = []
                while len(errors) < len(bad) + 1:
                    msg = await asyncio.wait_for(ws.receive(), 30)
                    assert msg.type == WSMsgType.TEXT, msg
                    errors.append(json.loads(msg.data))
                assert all(e["type"] == "error" and e["message"] for e in errors), errors
                # After all that, a good request still renders.
                await ws.send_str(json.dumps({"type": "render", "seq": 1, "camera": hello["camera"], "size": [64, 48]}))
                head = json.loads((await asyncio.wait_for(ws.receive(), 60)).data)
                assert head["type"] == "frame" and head["width"] == 64
                assert (await ws.receive()).type == WSMsgType.BINARY
            # A message over the size limit closes that socket only; one that goes away mid-render too.
            async with s.ws_connect(server.ws_url) as ws:
                await ws.receive()
                await ws.send_str(json.dumps({"type": "render", "camera": hello["camera"]}))
                await ws.send_str("x" * (2 << 20))
                msg = await asyncio.wait_for(ws.receive(), 30)
                assert msg.type in (WSMsgType.CLOSE, WSMsgType.CLOSED, WSMsgType.CLOSING, WSMsgType.TEXT,
                                    WSMsgType.BINARY)
        return len(errors)

    try:
        assert in_thread(hostile()) == len(bad) + 1
        assert server.alive()
        page = browser.new_page()
        page.goto(server.url)
        wait_still(page, 0)  # the server still serves a browser
        page.evaluate("window.tetvr.state.ws.send('{garbage')")
        page.wait_for_function("window.tetvr.errors.length > 0")
        page.close()
    finally:
        elapsed, code, log = server.stop()
    assert code == 0 and "Traceback" not in log, log


# A script a foreign page runs: opens the viewer's WebSocket (with the right token, which an
# attacker would not even have) and reports whether anything came back.
PROBE = """async (url) => await new Promise((done) => {
  const ws = new WebSocket(url);
  ws.onmessage = (e) => done("message: " + String(e.data).slice(0, 40));
  ws.onclose = (e) => done("closed " + e.code);
  setTimeout(() => done("timeout"), 20000);
})"""


def test_foreign_pages_are_refused(bluntfin, browser, tmp_path):
    """Issue 26.2: only our origin, our Host names and the session's token get in."""
    from aiohttp import ClientSession, WSServerHandshakeError

    server = Server(bluntfin)
    port = server.base.rsplit(":", 1)[1].strip("/")
    (tmp_path / "index.html").write_text("<!doctype html><title>elsewhere</title><p>another site</p>")
    other = subprocess.Popen([sys.executable, "-u", "-m", "http.server", "0", "--bind", "127.0.0.1", "--directory", str(tmp_path)],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    async def by_hand():
        statuses = {}
        async with ClientSession() as s:
            for name, url, headers in [
                    ("page", server.url, {}), ("no token", server.base, {}), ("wrong token", server.base + "?token=x", {}),
                    ("foreign Host", server.url, {"Host": f"{EVIL}:{port}"}),
                    ("foreign Host, script", server.base + "static/viewer.js", {"Host": f"{EVIL}:{port}"}),
                    ("foreign Origin", server.url, {"Origin": f"http://{EVIL}"})]:
                async with s.get(url, headers=headers) as r:
                    statuses[name] = r.status
            for name, url, kw in [("ws", server.ws_url, {}), ("ws evil origin", server.ws_url, {"origin": f"http://{EVIL}"}),
                                  ("ws null origin", server.ws_url, {"origin": "null"}),
                                  ("ws other port", server.ws_url, {"origin": "http://127.0.0.1:1"}),
                                  ("ws no token", server.base + "ws", {}),
                                  ("ws foreign Host", server.ws_url, {"headers": {"Host": f"{EVIL}:{port}"}})]:
                try:
                    async with s.ws_connect(url, **kw) as ws:
                        statuses[name] = json.loads((await ws.receive()).data)["type"]
                except WSServerHandshakeError as e:
                    statuses[name] = e.status
            # At most 16 tabs at once, all clients together: the 17th is refused, the 16 keep working.
            sockets = [await s.ws_connect(server.ws_url) for _ in range(16)]
            for ws in sockets:
                assert json.loads((await ws.receive()).data)["type"] == "hello"
            try:
                async with s.ws_connect(server.ws_url):
                    statuses["17th tab"] = "accepted"
            except WSServerHandshakeError as e:
                statuses["17th tab"] = e.status
            await sockets[0].send_str('{"type": "nonsense"}')
            statuses["16th tab answers"] = json.loads((await sockets[0].receive()).data)["type"]
            for ws in sockets:
                await ws.close()
        return statuses

    page = browser.new_page()
    try:
        got = in_thread(by_hand())
        assert got == {"page": 200, "no token": 403, "wrong token": 403, "foreign Host": 403, "foreign Host, script": 403,
                       "foreign Origin": 403, "ws": "hello", "ws evil origin": 403, "ws null origin": 403,
                       "ws other port": 403, "ws no token": 403, "ws foreign Host": 403, "17th tab": 503,
                       "16th tab answers": "error"}, got
        # In the browser: a page of another origin (another port), and one with the opaque origin "null".
        line = other.stdout.readline()
        other_port = re.search(r"port (\d+)", line).group(1)
        page.goto(f"http://127.0.0.1:{other_port}/")
        assert page.evaluate(PROBE, server.ws_url) == "closed 1006"
        page.goto("about:blank")
        assert page.evaluate(PROBE, server.ws_url) == "closed 1006"
        # DNS rebinding: evil.example resolves to 127.0.0.1, but its Host is refused, the page and the socket.
        r = page.goto(f"http://{EVIL}:{port}/?token={server.token}")
        assert r.status == 403 and "tetvr view: refused" in page.content()
        assert page.evaluate(PROBE, f"ws://{EVIL}:{port}/ws?token={server.token}") == "closed 1006"
        # Our own page without its token: refused, and it says what to open.
        r = page.goto(server.base)
        assert r.status == 403 and "token" in page.content()
        # With it: served.
        page.goto(server.url)
        wait_still(page, 0)
        assert server.alive()
    finally:
        page.close()
        other.terminate()
        other.wait(timeout=10)
        elapsed, code, log = server.stop()
    assert code == 0 and "Traceback" not in log, log
