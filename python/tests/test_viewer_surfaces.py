"""The viewer's surfaces panel (issue 24.5): the boundary on and off, isosurfaces
with a value slider, one opacity. Without a browser (viewer_harness.py): bad
surface members get an error naming them and change nothing, and a good
request's frame says which CLI specs it drew. In Debian's headless Chromium:
each control changes the image, and Save's command line (`--surface boundary
--surface iso:F=V --surface-opacity A`) with the saved camera and TF makes
`tetvr render` reproduce the shown frame bit for bit."""
import json
import os
import re
import subprocess

import numpy as np
import pytest

pytest.importorskip("aiohttp")
pytest.importorskip("PIL")

from viewer_harness import Harness  # noqa: E402
# The browser, the Blunt Fin and the server as test_viewer.py starts them (its fixtures, shared).
from test_viewer import (CLI, MPI_ENV, SIZE, Server, bluntfin, browser, download, pixels, shot,  # noqa: E402,F401
                         shown_png, stills, wait_still)


@pytest.fixture(scope="module")
def h():
    harness = Harness()
    yield harness
    harness.close()


def render_msg(h, **kw):
    m = {"type": "render", "seq": 1, "camera": h.hello()["camera"], "size": [40, 30]}
    m.update(kw)
    return json.dumps(m)


@pytest.mark.parametrize("surfaces, says", [
    ("boundary", "surfaces: expected an object"),
    ({"boundary": 1}, "surfaces.boundary: expected true or false"),
    ({"iso": {"field": "linear"}}, "surfaces.iso: expected a list of at most 4"),
    ({"iso": [{"field": "linear", "value": 1}] * 5}, "at most 4"),
    ({"iso": [3]}, "each isosurface is an object"),
    ({"iso": [{"field": "nope", "value": 1}]}, "surfaces.iso.field: no point array \"nope\""),
    ({"iso": [{"field": "linear"}]}, "surfaces.iso.value: expected a finite number"),
    ({"iso": [{"field": "linear", "value": "1"}]}, "surfaces.iso.value"),
    ({"boundary": True, "opacity": 0}, "surfaces.opacity: must lie in (0, 1]"),
    ({"boundary": True, "opacity": 1.5}, "surfaces.opacity"),
])
def test_bad_surfaces_are_named(h, surfaces, says):
    tab = h.check([render_msg(h, surfaces=surfaces)])
    kind, message = tab.answers[-1]
    assert kind == "error" and says in message, message


def test_range_of_an_isosurface_field(h):
    tab = h.check([json.dumps({"type": "range", "field": "quadratic"}), json.dumps({"type": "range", "field": 3})])
    (k1, a1), (k2, a2) = tab.answers
    assert k1 == "json" and a1["type"] == "range" and a1["field"] == "quadratic"
    assert a1["range"] == [-0.5, 2.5]  # (x^2 + y^2 + z^2) - 0.5 over the unit cube's corners
    assert k2 == "error" and "range.field" in a2


def test_frames_say_what_they_drew(h):
    tab = h.check([render_msg(h, surfaces={"boundary": True, "iso": [{"field": "quadratic", "value": 0.75}],
                                           "opacity": 0.5})])
    kind, (header, data) = tab.answers[-1]
    assert kind == "frame"
    assert header["surfaces"] == ["boundary", "iso:quadratic=0.75"] and header["surface_opacity"] == 0.5
    plain = h.check([render_msg(h, seq=2)])
    _, (h2, d2) = plain.answers[-1]
    assert h2["surfaces"] == [] and d2 != data  # the surfaces are in the picture


# --- in the browser -------------------------------------------------------------------------
def test_panel_changes_the_image_and_save_reproduces_it(bluntfin, browser, tmp_path):
    mesh = bluntfin
    server = Server(mesh)
    page = browser.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(server.url)
        wait_still(page, 0)
        img0 = shown_png(page, tmp_path, "s0.png")

        n = stills(page)
        page.check("#surface-boundary")
        wait_still(page, n)
        img1 = shown_png(page, tmp_path, "s1.png")
        assert page.evaluate("window.tetvr.state.lastFrame.surfaces") == ["boundary"]
        assert np.abs(img1.astype(int) - img0).max() > 30, "the boundary did not show"
        shot(page, "surfaces_1_boundary")

        n = stills(page)
        page.evaluate("""(() => { const s = document.getElementById('surface-opacity'); s.value = '0.4';
            s.dispatchEvent(new Event('input')); s.dispatchEvent(new Event('change')); })()""")
        wait_still(page, n)
        assert page.evaluate("window.tetvr.state.lastFrame.surface_opacity") == 0.4
        img15 = shown_png(page, tmp_path, "s15.png")
        assert np.abs(img15.astype(int) - img1).max() > 10, "the opacity did not change the image"

        n = stills(page)
        page.click("#iso-add")
        wait_still(page, n)
        specs = page.evaluate("window.tetvr.state.lastFrame.surfaces")
        assert len(specs) == 2 and specs[1].startswith("iso:"), specs
        img2 = shown_png(page, tmp_path, "s2.png")
        # The value slider: three quarters of the field's range.
        n = stills(page)
        page.evaluate("""(() => { const s = document.querySelector('.iso-value');
            s.value = String(+s.min + 0.75 * (s.max - s.min));
            s.dispatchEvent(new Event('input')); s.dispatchEvent(new Event('change')); })()""")
        wait_still(page, n)
        moved = page.evaluate("window.tetvr.state.lastFrame.surfaces")
        assert moved[1] != specs[1], (moved, specs)
        img3 = shown_png(page, tmp_path, "s3.png")
        assert np.abs(img3.astype(int) - img2).max() > 10, "the isosurface's value did not change the image"
        last = page.evaluate("window.tetvr.last")
        shot(page, "surfaces_2_iso_opacity")

        # Save: the command line's surface options, the camera and the TF reproduce the frame.
        command = page.evaluate("window.tetvr.command")
        opts = re.findall(r"--surface(?:-opacity)? \S+", command)
        assert opts[0] == "--surface boundary" and opts[1].startswith("--surface iso:") and \
            opts[2] == "--surface-opacity 0.4", command
        shown = shown_png(page, tmp_path, "shown.png")
        cam = download(page, "#save-camera", str(tmp_path / "camera.json"))
        tf = download(page, "#save-tf", str(tmp_path / "tf.json"))
        out = str(tmp_path / "batch.png")
        words = " ".join(opts).split()
        subprocess.run([CLI, "render", mesh, "--field", last["field"], "--size", f"{SIZE[0]}x{SIZE[1]}", "--camera", cam,
                        "--tf", tf, *words, "--out", out, "--no-table", "--threads", "2"], check=True,
                       env=dict(os.environ, **MPI_ENV), stderr=subprocess.PIPE)
        batch = pixels(out)
        assert np.array_equal(batch, shown), f"{(batch != shown).any(axis=2).sum()} pixels differ from tetvr render"

        # Boundary off, isosurface removed: the plain volume again.
        n = stills(page)
        page.uncheck("#surface-boundary")
        page.click(".iso-remove")
        wait_still(page, n)
        assert page.evaluate("window.tetvr.state.lastFrame.surfaces") == []
        assert "--surface" not in page.evaluate("window.tetvr.command")
        assert not errors, errors
    finally:
        page.close()
        elapsed, code, log = server.stop()
    assert code == 0 and "Traceback" not in log, log
