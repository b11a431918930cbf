"""Three views of one field and a second field of NASA's Oxygen Post, in one figure.

    python examples/python/render_views.py [MESH] [--out post_views.png]

MESH defaults to build/data/oxygen_post_tet/post_tet.vtk, which the build
makes from the PLOT3D originals in data/oxygen_post_tet (or make it by hand:
scripts/plot3d_to_vtk.py data/oxygen_post_tet/postxyz.bin
data/oxygen_post_tet/postq.bin post_tet.vtk --iblank). Needs the tetvr
package (pip install .) and matplotlib.
"""
import argparse
import os
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import tetvr

here = os.path.dirname(os.path.abspath(__file__))
default = os.path.join(here, "..", "..", "build", "data", "oxygen_post_tet", "post_tet.vtk")
ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("mesh", nargs="?", default=default)
ap.add_argument("--out", default="post_views.png")
ap.add_argument("--size", type=int, default=400)
a = ap.parse_args()

mesh = tetvr.read(a.mesh)
print(mesh)
r = tetvr.Renderer(mesh, field="velocity_magnitude", size=(a.size, a.size))
panels = []
for view in ("+x", "+z", "iso"):
    t0 = time.perf_counter()
    img = r.render(view=view, tf="viridis")
    panels.append((f"velocity_magnitude, {view}", img, time.perf_counter() - t0))
r.set_scalars(field="pressure")  # another field of the same cells: nothing is redistributed
t0 = time.perf_counter()
img = r.render(view="iso", tf="Cool to Warm")
panels.append(("pressure, iso", img, time.perf_counter() - t0))

fig, axes = plt.subplots(2, 2, figsize=(8, 8.4))
for ax, (title, img, secs) in zip(axes.flat, panels):
    rgb = img[..., :3] + (1 - img[..., 3:4]) * 1.0  # premultiplied RGBA over white
    ax.imshow(np.clip(rgb, 0, 1))
    ax.set_title(f"{title}  ({secs * 1000:.0f} ms)", fontsize=9)
    ax.axis("off")
fig.suptitle(f"{os.path.basename(a.mesh)}: {r.setup['total_cells']} cells, {r.setup['threads']} threads", fontsize=10)
fig.tight_layout()
fig.savefig(a.out, dpi=100)
print("wrote", a.out)
