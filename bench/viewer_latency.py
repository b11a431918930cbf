#!/usr/bin/env python3
"""Latency of `tetvr view` in a real browser (issue 14): from a mouse move to
the new frame shown, measured by the page itself (performance.now() at the
pointer event, then after the frame is drawn), while Playwright drags the
view in Debian's headless Chromium.

    build/pyenv/bin/python bench/viewer_latency.py [MESH] [--size 800x600]
        [--ratio 2] [--moves 60] [--rounds 3] [--ranks 1] [--hz 60]

Prints the machine, the interactive resolution, the median and the 90th
percentile of the latency of the interactive frames over all rounds, the
server's render time per frame, and the still frames' latency. Run it on an
idle machine (it measures whatever else the cores do).
"""
import argparse
import os
import platform
import re
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
from playwright.sync_api import sync_playwright

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mesh", nargs="?", default=os.path.join(ROOT, "..", "shared", "data", "oxygen_post_tet", "post_tet.vtk"))
    ap.add_argument("--field", default=None)
    ap.add_argument("--size", default="800x600")
    ap.add_argument("--ratio", type=int, default=None, help="fixed interactive ratio (default: the viewer's adaptive one)")
    ap.add_argument("--budget-ms", type=float, default=None, help="the viewer's --interactive-ms")
    ap.add_argument("--moves", type=int, default=60, help="pointer moves per drag")
    ap.add_argument("--hz", type=float, default=60, help="pointer moves per second")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--threads", type=int, default=None)
    a = ap.parse_args()
    cli = os.environ.get("TETVR_CLI", os.path.join(ROOT, "build", "tetvr"))
    cmd = [cli, "view", a.mesh, "--no-browser", "--size", a.size]
    if a.ratio:
        cmd += ["--interactive-ratio", str(a.ratio)]
    if a.budget_ms:
        cmd += ["--interactive-ms", str(a.budget_ms)]
    if a.field:
        cmd += ["--field", a.field]
    if a.threads:
        cmd += ["--threads", str(a.threads)]
    if a.ranks > 1:
        cmd = ["mpiexec", "-n", str(a.ranks), *cmd]
    env = dict(os.environ, TETVR_PYTHON=sys.executable, PYTHONUNBUFFERED="1", OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_rmaps_base_oversubscribe="1")
    server = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                              start_new_session=True)
    url = None
    for line in server.stdout:
        m = re.search(r"at (http://127\.0\.0\.1:\d+/\?token=[\w-]+)", line)
        if m:
            url = m.group(1)
            break
    if not url:
        sys.exit("viewer_latency: the viewer did not start")
    w, h = (int(v) for v in a.size.split("x"))
    print(f"machine: {cpu_name()}, {os.cpu_count()} cores; browser: Debian chromium (headless), Playwright")
    print(f"mesh: {a.mesh}; still {w}x{h}, interactive ratio {a.ratio or 'adaptive'}"
          f"{'' if a.ratio else f' (budget {a.budget_ms or 100:g} ms)'}; "
          f"{a.ranks} rank(s); {a.rounds} drags of {a.moves} moves at {a.hz:g} Hz")
    inter, still, render, sizes = [], [], [], []
    try:
        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(
                tempfile.mkdtemp(prefix="tetvr-bench-"), executable_path="/usr/bin/chromium", headless=True,
                viewport={"width": w + 300, "height": h},
                args=["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                      "--disable-sync", "--no-first-run", "--disable-quic"])
            page = ctx.new_page()
            page.goto(url)
            page.wait_for_function("window.tetvr.stills > 0", timeout=120000)
            box = page.locator("#view").bounding_box()
            for r in range(a.rounds):
                page.evaluate("window.tetvr.latencies = []")
                n = page.evaluate("window.tetvr.stills")
                x0, y0 = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                page.mouse.move(x0, y0)
                page.mouse.down()
                t = time.perf_counter()
                for i in range(1, a.moves + 1):  # a steady orbit, one move per 1/hz s
                    page.mouse.move(x0 + 120 * np.sin(i / 9.0) + i, y0 + 40 * np.sin(i / 5.0))
                    t += 1.0 / a.hz
                    time.sleep(max(0.0, t - time.perf_counter()))
                page.mouse.up()
                page.wait_for_function(f"window.tetvr.stills > {n} && window.tetvr.state.shownSeq === window.tetvr.state.seq",
                                       timeout=120000)
                lat = page.evaluate("window.tetvr.latencies")
                inter += [f["ms"] for f in lat if f["quality"] == "interactive"]
                still += [f["ms"] for f in lat if f["quality"] == "still"]
                render += [f["render_ms"] for f in lat if f["quality"] == "interactive"]
                sizes += [f["size"] for f in lat if f["quality"] == "interactive"]
            ctx.close()
    finally:
        os.killpg(server.pid, signal.SIGINT)
        server.wait(timeout=30)
    if not inter:
        sys.exit("viewer_latency: no interactive frame was shown")
    q = lambda v, p: float(np.percentile(v, p))
    print(f"interactive frames shown: {len(inter)} (of {a.rounds * a.moves} moves; newer moves supersede older ones)")
    print(f"latency, mouse move -> frame shown: median {q(inter, 50):.1f} ms, 90th percentile {q(inter, 90):.1f} ms")
    print(f"server render per interactive frame: median {q(render, 50):.1f} ms; interactive sizes: "
          f"median {int(np.median([s[0] for s in sizes]))}x{int(np.median([s[1] for s in sizes]))}, "
          f"from {min(s[0] for s in sizes)}x{min(s[1] for s in sizes)} to {max(s[0] for s in sizes)}x{max(s[1] for s in sizes)}")
    if still:
        print(f"still frame after the drag ({w}x{h}, PNG): median {q(still, 50):.1f} ms")


if __name__ == "__main__":
    main()
