#!/usr/bin/env python3
"""The renderer's memory estimate (estimateMeshBytes + estimateImageBytes,
checked before the cells are dealt) against what building the renderer and
rendering its first frame really add to the process's peak (VmHWM), on one
rank, for each mesh given (default: three of ../shared/data beside the
repository when it is there, else the meshes the build derives in build/data).

    build/pyenv/bin/python bench/memory_estimate.py [MESH ...] [--size 800x800]
"""
import argparse
import os
import re
import sys

import tetvr
from tetvr import _tetvr

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(ROOT, "..", "shared", "data")
DERIVED = os.path.join(ROOT, "build", "data")


def default_meshes():
    """../shared/data's when present (said so), else the build's (the x2 mesh has no fallback)."""
    rels = ("bluntfin_tet/bluntfin_tet.vtk", "oxygen_post_tet/post_tet.vtk", "bluntfin_tet_upsampled_x2/bluntfin_tet_x2.vtu")
    if os.path.isdir(SHARED):
        print(f"meshes from {os.path.abspath(SHARED)} (beside the repository)")
        return [os.path.join(SHARED, r) for r in rels]
    print(f"no ../shared/data beside the repository: the meshes of {DERIVED}")
    return [os.path.join(DERIVED, r) for r in rels[:2]]


def status(key):
    return int(re.search(key + r":\s+(\d+)", open("/proc/self/status").read()).group(1)) * 1024


def measure(path, w, h):
    """In a child process (a fresh peak each time): (tets, estimate, peak growth) in bytes."""
    r, wfd = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        mesh = tetvr.read(path)
        tets = mesh.tetrahedra(None)
        n = int(len(tets.tets()))
        before = status("VmHWM")  # the reader's own peak
        held = status("VmRSS")
        rend = tetvr.Renderer(mesh, size=(w, h), threads=2)
        rend.render()
        grown = status("VmHWM") - held
        os.write(wfd, f"{n} {_tetvr.estimate_bytes(n, w, h, 1, True)} {grown}".encode())
        os._exit(0)
    os.close(wfd)
    out = os.read(r, 200).decode().split()
    os.waitpid(pid, 0)
    return tuple(int(v) for v in out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="*")
    ap.add_argument("--size", default="800x800")
    a = ap.parse_args()
    a.meshes = a.meshes or default_meshes()
    w, h = (int(v) for v in a.size.split("x"))
    print(f"one rank, 2 threads, image {w}x{h}; growth = VmHWM after the first frame - VmRSS once the mesh is read")
    print(f"{'mesh':32} {'tets':>9} {'estimate MiB':>13} {'measured MiB':>13} {'estimate/measured':>18}")
    for m in a.meshes:
        n, est, got = measure(m, w, h)
        print(f"{os.path.basename(m):32} {n:9d} {est / 2**20:13.1f} {got / 2**20:13.1f} {est / max(got, 1):18.2f}")


if __name__ == "__main__":
    sys.exit(main())
