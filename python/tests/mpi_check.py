"""Under mpiexec -n 3: tetvr.Renderer on mpi4py's COMM_WORLD and on a split
sub-communicator, each image equal to the one-process image (within 1e-6:
the k-d tree's cuts depend on the rank count), and a frame with an opaque layer
and tetvr's semi-transparent boundary given on rank 0 alone, with depth_out, as
on one process. Prints 'mpi_check: all passed'."""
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
post = find_post()
if post is None:
    if me == 0:
        print("mpi_check: skipped (post.vtk not found)", flush=True)
    sys.exit(0)
mesh = tetvr.read(post)
tets = mesh.tetrahedra("Pressure")
pts, cells, s = tets.points(), tets.tets().astype(np.int64), tets.scalars()
failures = checks = 0


def check(ok, what):
    global failures, checks
    checks += 1
    if not ok:
        failures += 1
        print(f"FAIL (rank {me}): {what}", flush=True)


views = ["+x", "iso"]
want = {v: tetvr.render(mesh, field="Pressure", view=v, size=(64, 48), threads=1) for v in views}

# COMM_WORLD: rank 0 holds the mesh, dealt round robin.
r = tetvr.Renderer(mesh if me == 0 else None, comm=world, field="Pressure", size=(64, 48),
                   distribution="round-robin")
for v in views:
    img = r.render(view=v)
    if me == 0:
        check(img is not None and np.abs(img - want[v]).max() <= 1e-6, f"world, view {v}")
        check(len(r.stats["ranks"]) == P, "stats of every rank on rank 0")
    else:
        check(img is None, "the image only on rank 0")

# Geometry (issue 24): an opaque layer given on rank 0 only, and tetvr's own semi-transparent boundary
# drawn by rank 0: the frame takes the nearest surface over the ranks and every rank's fragments.
cam = r.camera("iso")
h, w = 48, 64
depth = np.full((h, w), np.inf, np.float32)
depth[8:40, 16:48] = np.linalg.norm(np.subtract(cam.position, cam.focal_point))  # through the middle
color = np.zeros((h, w, 4), np.float32)
color[..., :] = (0.25, 0.5, 0.75, 1.0)
wall = tetvr.Surface.boundary(mesh)
one = tetvr.Renderer(mesh, field="Pressure", size=(64, 48), threads=1)
want_img, want_depth = one.render(camera=cam, depth_in=depth, color_in=color, depth_out=0.5,
                                  surfaces=[(wall, {"opacity": 0.4})])
got = r.render(camera=cam, depth_in=depth if me == 0 else None, color_in=color if me == 0 else None, depth_out=0.5,
               surfaces=[(wall, {"opacity": 0.4})] if me == 0 else None)
if me == 0:
    img, d = got
    check(np.abs(img - want_img).max() <= 1e-6, f"world, geometry on rank 0: {np.abs(img - want_img).max()}")
    fin = np.isfinite(want_depth)
    check((np.isfinite(d) == fin).all() and np.allclose(d[fin], want_depth[fin], rtol=1e-5, atol=1e-6),
          "world, depth_out as on one process")
else:
    check(got is None, "the image only on rank 0 (with depth_out too)")

# A split: even ranks and odd ranks, each rank its own slab of cells (no ids:
# interface points are matched by their exact coordinates), two threads each.
sub = world.Split(me % 2, me)
n, k = sub.Get_size(), sub.Get_rank()
order = np.argsort(pts[cells[:, 0], 0], kind="stable")
mine = np.sort(order[k * len(order) // n:(k + 1) * len(order) // n])
used, local = np.unique(cells[mine], return_inverse=True)
part = tetvr.Mesh(pts[used], local.reshape(-1, 4), point_data={"Pressure": s[used]})
rs = tetvr.Renderer(part, comm=sub, size=(64, 48), threads=2)
check(rs.setup["threads"] == 2, f"two threads per rank ({rs.setup['thread_note']})")
for v in views:
    img = rs.render(view=v)  # (the renderer's bounds are the global ones)
    if k == 0:
        check(img is not None and np.abs(img - want[v]).max() <= 1e-6, f"sub-communicator {me % 2} ({n} ranks), view {v}")
sub.Free()

total, count = world.allreduce(failures), world.allreduce(checks)
if me == 0:
    print(f"mpi_check: all passed ({count} checks on {P} ranks)" if total == 0 else f"mpi_check: {total} of {count} failed",
          flush=True)
sys.exit(1 if total else 0)
