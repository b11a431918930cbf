"""The viewer's rendering engine: one mesh, a renderer per field, on one
process or on every rank of an MPI job.

Rank 0 (the leader) serves the browser and validates each request; every
rank then executes the same command in the same order. The followers wait
for commands on a duplicate of the communicator by polling with a short
sleep (a yielding wait, so an oversubscribed machine keeps its cores for
rendering).
"""
from __future__ import annotations

import json
import sys
import time
from typing import Optional

import numpy as np

from .. import Camera, Mesh, Renderer, _tetvr, transfer_function

_CONTROL_TAG = 7301
HISTOGRAM_BINS = 64


class Engine:
    """Renders commands; the same object on every rank (mesh only on rank 0 under MPI)."""

    def __init__(self, mesh: Optional[Mesh], comm=None, threads: Optional[int] = None, cell_to_point: bool = False,
                 merge_points: bool = False, fields=None, **options):
        self.comm = comm
        self.rank = comm.Get_rank() if comm is not None else 0
        self.size = comm.Get_size() if comm is not None else 1
        self._control = comm.Dup() if comm is not None else None
        self.mesh = mesh
        self._kw = dict(threads=threads, cell_to_point=cell_to_point, merge_points=merge_points, **options)
        if self.size > 1:
            self._kw.setdefault("distribution", "round-robin")
        self._renderers = {}
        info = None
        if self.rank == 0:
            names = list(fields) if fields else mesh.fields
            if not names:
                raise ValueError("the mesh has no point or cell data to view")
            for n in names:
                if n not in mesh.fields:
                    raise ValueError(f"no point or cell array '{n}' (the mesh has: {', '.join(mesh.fields)})")
            # Isosurfaces need point values (the CLI's rule: a cell array only with --cell-to-point);
            # names with ':' or '=' cannot be written in an iso:FIELD=VALUE spec.
            iso = [n for n in names if (n in mesh.point_data or cell_to_point) and not set(n) & set(":=")]
            info = {"fields": names, "iso_fields": iso}
        if comm is not None:
            info = comm.bcast(info, root=0)
        self.fields = info["fields"]
        self.iso_fields = info["iso_fields"]
        self.field_info = {}  # rank 0: field -> range, histogram
        self._surfaces = SurfaceCache()  # rank 0: spec -> Surface (the boundary kept, the newest isosurfaces)

    # --- every rank ---------------------------------------------------------------
    def renderer(self, field: str) -> Renderer:
        r = self._renderers.get(field)
        if r is None:
            r = Renderer(self.mesh if self.rank == 0 else None, comm=self.comm, field=field, size=(64, 64), **self._kw)
            self._renderers[field] = r
        return r

    def execute(self, cmd: dict):
        """One command, on every rank alike; returns the image on rank 0."""
        op = cmd["op"]
        if op == "open":
            self.renderer(cmd["field"])
            return None
        if op == "render":
            r = self.renderer(cmd["field"])
            # Rank 0 draws every surface (of the whole mesh, which it holds); the others none: the frame
            # takes the nearest opaque surface over the ranks and every rank's fragments.
            surfaces = self.surfaces(cmd.get("surfaces", []), cmd.get("surface_opacity", 1.0)) if self.rank == 0 else None
            return r.render(camera=cmd["camera"], tf=cmd["tf"], size=tuple(cmd["size"]), surfaces=surfaces or None)
        raise ValueError(f"unknown command {op}")

    # --- the leader ---------------------------------------------------------------
    def run(self, cmd: dict):
        """Leader: sends `cmd` to every follower, then executes it here."""
        if self._control is not None and self.size > 1:
            reqs = [self._control.isend(cmd, dest=r, tag=_CONTROL_TAG) for r in range(1, self.size)]
            for q in reqs:
                q.wait()
        return self.execute(cmd)

    def describe(self, field: str) -> dict:
        """Leader: the field's range and histogram (opens its renderer on every rank)."""
        if field not in self.field_info:
            self.run({"op": "open", "field": field})
            r = self._renderers[field]
            lo, hi = r.scalar_range
            values = self._values(field)
            top = hi if hi > lo else lo + 1.0
            counts, _ = np.histogram(values, bins=HISTOGRAM_BINS, range=(lo, top)) if values is not None else (
                np.zeros(HISTOGRAM_BINS, int), None)
            b = r.bounds
            self.field_info[field] = {"range": [lo, hi], "histogram": counts.tolist(), "bounds": list(b),
                                      "diagonal": float(np.sqrt((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2))}
        return self.field_info[field]

    def surfaces(self, specs, opacity: float):
        """Rank 0: the styled surfaces of `tetvr render --surface S... --surface-opacity A`, each mesh
        built once per spec."""
        from .. import surfaces_from_cli

        if not specs:
            return []
        return surfaces_from_cli(self.mesh, specs, opacity, cache=self._surfaces,
                                 merge_points=self._kw["merge_points"], cell_to_point=self._kw["cell_to_point"])

    def iso_range(self, field: str) -> list:
        """Rank 0: the range of a point array (an isosurface's value slider), without a renderer."""
        if field in self.field_info:
            return list(self.field_info[field]["range"])
        if self.mesh._grid is not None:
            t = self.mesh.tetrahedra(field, self._kw["merge_points"], self._kw["cell_to_point"])
            return [float(v) for v in t.scalar_range]
        v = self._values(field)
        return [float(v.min()), float(v.max())] if v is not None and len(v) else [0.0, 1.0]

    def _values(self, field: str):
        m = self.mesh
        try:
            if m._grid is not None:
                return np.asarray(m.tetrahedra(field, self._kw["merge_points"], self._kw["cell_to_point"]).scalars())
            v = m.point_data.get(field, m.cell_data.get(field))
            return v if v.ndim == 1 else np.linalg.norm(v, axis=1)
        except Exception:  # the histogram is a guide; the renderer has the values
            return None

    def preset(self, field: str, view: str, parallel: bool, aspect: float) -> dict:
        return Camera.preset(view, self._renderers[field], parallel, aspect).to_dict()

    def resolve_tf(self, field: str, spec) -> dict:
        """A TF as `tetvr render --tf` reads it, from the page's spec (validated here, on the leader)."""
        info = self.field_info[field]
        return transfer_function(spec, info["range"], info["diagonal"])

    def stop(self):
        """Leader: ends every follower's loop."""
        if self._control is not None and self.size > 1:
            reqs = [self._control.isend({"op": "quit"}, dest=r, tag=_CONTROL_TAG) for r in range(1, self.size)]
            for q in reqs:
                q.wait()

    # --- the followers ------------------------------------------------------------
    def follow(self, stopping=lambda: False, grace_s: float = 3.0):
        """Follower: executes the leader's commands until it says quit (or, once
        `stopping()` is true, the leader stays silent for `grace_s`)."""
        from mpi4py import MPI

        since = None
        while True:
            if not self._control.Iprobe(source=0, tag=_CONTROL_TAG):
                if stopping():
                    since = since or time.monotonic()
                    if time.monotonic() - since > grace_s:
                        return
                time.sleep(0.002)
                continue
            cmd = self._control.recv(source=0, tag=_CONTROL_TAG)
            if cmd["op"] == "quit":
                return
            try:
                self.execute(cmd)
            except Exception as e:  # the leader validated it: this rank alone failed, so end the job
                print(f"tetvr view: error: {e} (rank {self.rank})", file=sys.stderr, flush=True)
                MPI.COMM_WORLD.Abort(1)


class SurfaceCache:
    """The surfaces' meshes by spec, bounded: every value a slider passes is a new isosurface, so
    only the newest `isosurfaces` of them are kept (the boundary always)."""

    def __init__(self, isosurfaces: int = 8):
        from collections import OrderedDict

        self.most = isosurfaces
        self._items = OrderedDict()

    def get(self, key):
        v = self._items.get(key)
        if v is not None:
            self._items.move_to_end(key)
        return v

    def __setitem__(self, key, value):
        self._items[key] = value
        self._items.move_to_end(key)
        iso = [k for k in self._items if str(k[0]).startswith("iso:")]
        for k in iso[: max(0, len(iso) - self.most)]:
            del self._items[k]

    def __len__(self):
        return len(self._items)


def colormap_names():
    """The colormap chooser's names: ParaView's presets first, then matplotlib's (if installed)."""
    from .. import _PARAVIEW

    names = ["Cool to Warm", "Jet", "Black-Body Radiation"]
    try:
        import matplotlib

        picks = ["viridis", "plasma", "inferno", "magma", "cividis", "turbo", "coolwarm", "RdBu_r", "Spectral_r",
                 "hot", "gray", "bone", "jet", "rainbow", "twilight", "hsv"]
        names += [n for n in picks if n in matplotlib.colormaps]
    except ImportError:
        pass
    assert all(n.lower() in _PARAVIEW for n in names[:3])
    return names


def sample(tf: dict, lo: float, hi: float, n: int = 256) -> list:
    """(r, g, b, opacity) at n points of [lo, hi] (the page's legend and editor)."""
    a = _tetvr.sample_tf(json.dumps(tf), float(lo), float(hi if hi > lo else lo + 1.0), int(n))
    return np.round(np.asarray(a), 5).tolist()
