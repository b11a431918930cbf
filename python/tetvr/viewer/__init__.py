"""tetvr's interactive viewer: `tetvr view MESH` (or `python -m tetvr.viewer MESH`).

Serves a page on 127.0.0.1 that shows the volume and turns it with the
mouse; under `mpiexec -n P tetvr view MESH` rank 0 serves and every rank
renders. See docs/viewer.md.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import os
import signal
import sys
import threading

__all__ = ["main", "serve"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tetvr view", description="Interactive volume rendering in the browser: "
                                "drag to orbit, wheel to zoom, shift- or right-drag to pan, double-click to reset.")
    p.add_argument("mesh", help="Mesh file (.vtk, .vtu, .pvtu, .off, or a PLOT3D grid with --q)")
    p.add_argument("--q", help="PLOT3D solution file of a PLOT3D grid")
    p.add_argument("--field", help="Point or cell array shown first (default: the first point array)")
    p.add_argument("--fields", help="Arrays the page offers, comma-separated (default: all)")
    p.add_argument("--tf", help="Initial transfer function JSON (tetvr or ParaView preset format)")
    p.add_argument("--camera", help="Initial camera JSON (VTK conventions)")
    p.add_argument("--view", default="iso", help="Initial view preset: +x -x +y -y +z -z iso (default: iso)")
    p.add_argument("--parallel", action="store_true", help="Orthographic projection for the initial view")
    p.add_argument("--size", default="fit",
                   help="Image size WxH, or 'fit' for the page's size (default: fit)")
    p.add_argument("--interactive-ratio", type=int, default=None,
                   help="While dragging, render at 1/N of the resolution in each direction "
                        "(default: adaptive, to keep each frame within --interactive-ms)")
    p.add_argument("--interactive-ms", type=float, default=100.0,
                   help="Render-time budget of an interactive frame, for the adaptive ratio (default: 100)")
    p.add_argument("--threads", type=int, help="Threads per rank (default: the CPUs this process may run on)")
    p.add_argument("--cell-to-point", action="store_true", help="Average cell arrays onto the points")
    p.add_argument("--merge-points", action="store_true", help="Merge coincident points")
    p.add_argument("--split-cells", action="store_true",
                   help="Split hexahedra, voxels, wedges and pyramids into tetrahedra (default: their own interpolation)")
    p.add_argument("--host", default="127.0.0.1", help="Address to listen on (default: 127.0.0.1, this machine only)")
    p.add_argument("--port", type=_port, default=0, help="Port (default: a free one)")
    p.add_argument("--no-browser", action="store_true", help="Do not open a browser; only print the URL")
    return p


def _size(text: str):
    if text == "fit":
        return None
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise SystemExit(f"tetvr view: error: --size '{text}': expected WxH or fit") from None
    if not (1 <= w <= 4096 and 1 <= h <= 4096):
        raise SystemExit(f"tetvr view: error: --size {text}: each side must lie in [1, 4096]")
    return w, h


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a port number") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"{port} outside [0, 65535] (0: a free one)")
    return port


def _world():
    """mpi4py's COMM_WORLD when this process is one of several MPI ranks, else None.

    MPI itself says how many ranks there are (whatever started them: mpiexec,
    srun, a batch system). Without mpi4py there is one process, unless a
    launcher's variables say there are more: then each rank would serve on
    its own, so that is an error."""
    try:
        from mpi4py import MPI
    except ImportError:
        sizes = (os.environ.get(v, "") for v in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE"))
        if any(n.isdigit() and int(n) > 1 for n in sizes):
            raise SystemExit("tetvr view: error: under mpiexec the viewer needs mpi4py (pip install mpi4py)") from None
        return None
    return MPI.COMM_WORLD if MPI.COMM_WORLD.Get_size() > 1 else None


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.interactive_ratio is not None and not 1 <= args.interactive_ratio <= 16:
        print("tetvr view: error: --interactive-ratio must lie in [1, 16]", file=sys.stderr)
        return 2
    if not 1 <= args.interactive_ms <= 10000:
        print("tetvr view: error: --interactive-ms must lie in [1, 10000]", file=sys.stderr)
        return 2
    size = _size(args.size)
    comm = _world()
    rank = comm.Get_rank() if comm is not None else 0
    stopping = threading.Event()

    def on_signal(signum, frame):
        stopping.set()

    # Followers: SIGINT / SIGTERM (Ctrl-C, or mpiexec ending the job) let the
    # leader say quit, then end without it.
    if rank != 0:
        signal.signal(signal.SIGINT, on_signal)
        signal.signal(signal.SIGTERM, on_signal)
    try:
        return serve(args, size, comm, stopping)
    except SystemExit:
        raise
    except (ValueError, TypeError, FileNotFoundError, OSError) as e:
        where = f" (rank {rank})" if comm is not None else ""
        print(f"tetvr view: error: {e}{where}", file=sys.stderr, flush=True)
        if comm is not None:
            comm.Abort(2)
        return 2


def serve(args, size, comm, stopping) -> int:
    from .. import Camera, read
    from .engine import Engine

    rank = comm.Get_rank() if comm is not None else 0
    mesh = None
    error = None
    initial_tf = initial_camera = None
    if rank == 0:
        try:
            mesh = read(args.mesh, args.field, q=args.q)
            if args.tf:
                with open(args.tf) as f:
                    initial_tf = json.load(f)
            if args.camera:
                initial_camera = Camera.load(args.camera).to_dict()
            if args.view not in ("+x", "-x", "+y", "-y", "+z", "-z", "iso"):
                raise ValueError(f"unknown view '{args.view}' (expected +x, -x, +y, -y, +z, -z or iso)")
        except (ValueError, OSError) as e:
            error = str(e)
    if comm is not None:
        error = comm.bcast(error, root=0)
    if error:
        if rank == 0:
            print(f"tetvr view: error: {error}", file=sys.stderr, flush=True)
        return 2
    fields = [f for f in args.fields.split(",") if f] if args.fields else None
    engine = Engine(mesh, comm, threads=args.threads, cell_to_point=args.cell_to_point,
                    merge_points=args.merge_points, fields=fields, split_cells=args.split_cells)
    if rank != 0:
        engine.follow(stopping.is_set)
        return 0
    default_field = args.field or engine.fields[0]
    if default_field not in engine.fields:
        print(f"tetvr view: error: --field '{default_field}' is not among --fields", file=sys.stderr)
        engine.stop()
        return 2
    return asyncio.run(_serve(args, size, engine, default_field, initial_tf, initial_camera))


async def _serve(args, size, engine, default_field, initial_tf, initial_camera) -> int:
    from aiohttp import web

    from .security import Access
    from .server import make_app
    from .session import Viewer

    viewer = Viewer(engine, os.path.basename(args.mesh), default_field, size or (800, 600), args.interactive_ratio,
                    initial_tf, initial_camera, args.parallel, args.view, fit=size is None)
    viewer.budget_s = args.interactive_ms / 1000.0
    loop = asyncio.get_running_loop()
    try:  # the first tab's hello, once: a bad --tf or --camera is an error now, not on every tab
        await viewer.call(viewer.hello)
    except ValueError as e:
        print(f"tetvr view: error: {e}", file=sys.stderr, flush=True)
        await viewer.close()
        return 2
    access = Access(args.host)
    runner = web.AppRunner(make_app(viewer, access), handle_signals=False, access_log=None)
    await runner.setup()
    try:
        site = web.TCPSite(runner, args.host, args.port)
        await site.start()
    except (OSError, OverflowError) as e:
        print(f"tetvr view: error: cannot listen on {args.host}:{args.port} ({getattr(e, 'strerror', None) or e})",
              file=sys.stderr)
        await runner.cleanup()
        await viewer.close()
        return 4
    access.bind(runner.addresses[0][1])
    url = access.url()
    print(f"tetvr view: serving {args.mesh} on {engine.size} rank(s) at {url} (Ctrl-C to stop)", flush=True)
    if not args.no_browser:
        import webbrowser

        threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
    done = asyncio.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(s, done.set)
    await done.wait()
    print("tetvr view: stopping", flush=True)
    await runner.cleanup()
    await viewer.close()
    print(f"tetvr view: stopped after {viewer.frames} frames", flush=True)
    return 0
