"""Under mpiexec -n 3: collective calls whose arguments differ between ranks
(image size at construction or per call, camera, TF, field, options), or
that fail on one rank only, fail on every rank with one message (never a
crash, a hang or a mixed image), and the renderer works afterwards. Prints
'mpi_agree: all passed'. (check-python.sh runs it under a timeout.)"""
import os
import sys

import numpy as np
from mpi4py import MPI

import tetvr

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from conftest import find_post  # noqa: E402

world = MPI.COMM_WORLD
me, P = world.Get_rank(), world.Get_size()
assert P >= 2, "run under mpiexec -n 2 or more"
post = find_post()
if post is None:
    if me == 0:
        print("mpi_agree: skipped (post.vtk not found)", flush=True)
    sys.exit(0)
mesh = tetvr.read(post)
t = mesh.tetrahedra("Pressure")
pts, cells, s = t.points(), t.tets().astype(np.int64), t.scalars()
# Each rank its slab of cells, two fields.
order = np.argsort(pts[cells[:, 0], 0], kind="stable")
mine = np.sort(order[me * len(order) // P:(me + 1) * len(order) // P])
used, local = np.unique(cells[mine], return_inverse=True)
part = tetvr.Mesh(pts[used], local.reshape(-1, 4), point_data={"Pressure": s[used], "twice": 2 * s[used] + 1})
SIZE = (48, 40)
want = tetvr.render(tetvr.Mesh(pts, cells, point_data={"Pressure": s}), view="+x", size=SIZE, threads=1)
failures = checks = 0


def check(ok, what):
    global failures, checks
    checks += 1
    if not ok:
        failures += 1
        print(f"FAIL (rank {me}): {what}", flush=True)


def fails_everywhere(name, call, words, local_type=None):
    """`call` must raise on every rank; the message has `words` (rank-independent: the same on every rank unless
    one rank failed by itself, when that rank raises `local_type` and the others name it)."""
    try:
        call()
        msg = None
    except Exception as e:  # noqa: BLE001
        msg = (type(e).__name__, str(e))
    msgs = world.allgather(msg)
    if me == 0:
        check(all(m is not None for m in msgs), f"{name}: raised on every rank ({msgs})")
        got = [m for m in msgs if m is not None]
        check(all(all(w in m[1] for w in words) for m in got), f"{name}: {words} in every message ({msgs})")
        check(not any("std::" in m[1] for m in got), f"{name}: no std:: text ({msgs})")
        if local_type is None:
            check(len(set(msgs)) == 1, f"{name}: one message on every rank ({msgs})")


def renders_right(r, name):
    img = r.render(view="+x", size=SIZE)
    if me == 0:
        check(img is not None and np.abs(img - want).max() <= 1e-6, f"{name}: the renderer still draws the image")


# Different image sizes at construction.
fails_everywhere("construction size",
                 lambda: tetvr.Renderer(part, comm=world, field="Pressure", size=SIZE if me else (64, 64)),
                 ["disagree", "image size"])
# Different options at construction.
fails_everywhere("construction options",
                 lambda: tetvr.Renderer(part, comm=world, field="Pressure", size=SIZE, regions=2 + (me == 1)),
                 ["disagree", "render options"])
# An error on one rank only, before the construction's collectives.
fails_everywhere("construction error on rank 1",
                 lambda: tetvr.Renderer(part, comm=world, size=SIZE, **({"colour": 1} if me == 1 else {})),
                 ["unknown option 'colour'"], local_type=TypeError)

r = tetvr.Renderer(part, comm=world, field="Pressure", size=SIZE, threads=1)
renders_right(r, "first frame")
fails_everywhere("render size", lambda: r.render(view="+x", size=SIZE if me else (32, 32)), ["disagree", "image size"])
renders_right(r, "after the size")
fails_everywhere("camera", lambda: r.render(view="+x" if me != 1 else "-x", size=SIZE), ["disagree", "camera"])
renders_right(r, "after the camera")
fails_everywhere("tf", lambda: r.render(view="+x", size=SIZE, tf="viridis" if me == 2 % P else None),
                 ["disagree", "transfer function"])
renders_right(r, "after the tf")
fails_everywhere("bad camera on one rank",
                 lambda: r.render(camera={"position": [np.nan, 0, 0], "focal_point": [0, 0, 0]} if me == P - 1 else
                                  tetvr.Camera.preset("+x", r, aspect=SIZE[0] / SIZE[1]), size=SIZE),
                 ['"position"'], local_type=ValueError)
renders_right(r, "after the bad camera")
r.set_scalars(field="twice" if me == 0 else "Pressure")
fails_everywhere("field", lambda: r.render(view="+x", size=SIZE), ["disagree", "field"])
r.set_scalars(field="Pressure")
renders_right(r, "after the field")
fails_everywhere("bad values on one rank",
                 lambda: r.set_scalars(np.zeros(3, complex) if me == 0 else part.point_data["Pressure"]),
                 ["values"], local_type=TypeError)
renders_right(r, "after the bad values")

total, count = world.allreduce(failures), world.allreduce(checks)
if me == 0:
    print(f"mpi_agree: all passed ({count} checks on {P} ranks)" if total == 0 else f"mpi_agree: {total} of {count} failed",
          flush=True)
sys.exit(1 if total else 0)
