#!/usr/bin/env python3
"""Side by side with VTK (issue 5): renders the same mesh, field, transfer
function and camera with VTK's unstructured-grid volume mappers and with
tetvr (1 and 2 ranks), times them (VTK's first frame apart), scores every
image against the float64 reference integrator (PSNR, max error) and writes
one side-by-side PNG per scene. Each VTK mapper runs in its own process
(this script with --worker), so that its peak memory can be reported beside
tetvr's peak per rank.

Run it through bench/compare_vtk.sh, which creates bench/.venv with the vtk
wheel. Offscreen on a GPU-less machine VTK uses Mesa's EGL with llvmpipe
(VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow).
"""
import argparse, json, os, platform, resource, statistics, subprocess, sys, tempfile, time

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy, numpy_to_vtk

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TETVR = os.path.join(ROOT, "build", "tetvr")
REFERENCE = os.path.join(ROOT, "build", "bench", "tetvr_reference_render")
DATA = os.path.join(ROOT, "..", "shared", "data")
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")

SCENES = {
    "oxygen_post": (os.path.join(DATA, "oxygen_post_tet", "post_tet.vtk"), "velocity_magnitude"),
    "bluntfin": (os.path.join(DATA, "bluntfin_tet", "bluntfin_tet.vtk"), "density"),
    "bluntfin_x2": (os.path.join(DATA, "bluntfin_tet_upsampled_x2", "bluntfin_tet_x2.vtu"), "density"),
    "wing2m": (None, "mach"),
}
MAPPERS = {
    "vtk-raycast": lambda: vtk.vtkUnstructuredGridVolumeRayCastMapper(),
    "vtk-raycast-linear": lambda: linear_raycast(),
    "vtk-zsweep": lambda: vtk.vtkUnstructuredGridVolumeZSweepMapper(),
    "vtk-projected-tetra": lambda: vtk.vtkProjectedTetrahedraMapper(),
}


def linear_raycast():
    m = vtk.vtkUnstructuredGridVolumeRayCastMapper()
    m.SetRayIntegrator(vtk.vtkUnstructuredGridLinearRayIntegrator())
    return m


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def read_npy(path):
    return np.load(path).astype(np.float64)


def tetvr_frames(mesh, field, views, size, ranks, tmp, tag):
    """Renders the views with tetvr at `ranks`; returns (frame times, stats, npy paths)."""
    stats = os.path.join(tmp, f"{tag}.json")
    raw = os.path.join(tmp, f"{tag}.npy")
    # One rank per core where they fit (as bench/mpi_scaling.sh), oversubscribed otherwise.
    bind = ["--bind-to", "core"] if ranks <= (os.cpu_count() or 1) else ["--oversubscribe", "--bind-to", "none"]
    cmd = ["mpiexec", *bind, "-n", str(ranks), TETVR, "render", mesh,
           "--field", field, "--view", ",".join(views), "--size", size, "--out", "", "--raw", raw,
           "--stats", stats, "--no-table"]
    run(cmd)
    j = json.load(open(stats))
    n = len(views)
    npys = [raw if n == 1 else raw.replace(".npy", "_%03d.npy" % i) for i in range(n)]
    return [f["time_s"] for f in j["frames"]], j, npys


def vtk_volume(mesh, field, tf):
    if mesh.endswith(".vtu"):
        r = vtk.vtkXMLUnstructuredGridReader()
    else:
        r = vtk.vtkUnstructuredGridReader()
        r.ReadAllScalarsOn()
    r.SetFileName(mesh)
    r.Update()
    ug = r.GetOutput()
    ug.GetPointData().SetActiveScalars(field)
    tri = vtk.vtkDataSetTriangleFilter()
    tri.SetInputData(ug)
    tri.Update()
    ctf = vtk.vtkColorTransferFunction()
    for s, rr, g, b in tf["colors"]:
        ctf.AddRGBPoint(s, rr, g, b)
    otf = vtk.vtkPiecewiseFunction()
    for s, a in tf["opacity"]:
        otf.AddPoint(s, a)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(tf["unit_distance"])  # tau = a / u, as tetvr
    prop.SetInterpolationTypeToLinear()
    return tri.GetOutput(), prop


def vtk_render(grid, prop, mapper_name, cams, W, H, repeats):
    m = MAPPERS[mapper_name]()
    m.SetInputData(grid)
    vol = vtk.vtkVolume()
    vol.SetMapper(m)
    vol.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(vol)
    ren.SetBackground(0, 0, 0)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetAlphaBitPlanes(1)
    win.AddRenderer(ren)
    win.SetSize(W, H)
    images, first, times = [], None, []
    for k, c in enumerate(cams):
        cam = ren.GetActiveCamera()
        cam.SetPosition(*c["position"])
        cam.SetFocalPoint(*c["focal_point"])
        cam.SetViewUp(*c["view_up"])
        cam.SetParallelProjection(bool(c["parallel_projection"]))
        cam.SetParallelScale(c["parallel_scale"])
        cam.SetViewAngle(c["view_angle"])
        ren.ResetCameraClippingRange()
        for rep in range(repeats + (1 if k == 0 else 0)):
            cam.Modified()
            t = time.perf_counter()
            win.Render()
            dt = time.perf_counter() - t
            if k == 0 and rep == 0:
                first = dt  # builds the mapper's structures: reported apart
            else:
                times.append(dt)
        w2i = vtk.vtkWindowToImageFilter()
        w2i.SetInput(win)
        w2i.SetInputBufferTypeToRGBA()
        w2i.ReadFrontBufferOff()
        w2i.Update()
        img = vtk_to_numpy(w2i.GetOutput().GetPointData().GetScalars()).reshape(H, W, 4)[::-1].astype(np.float64) / 255
        images.append(img)
    return first, times, images


def vtk_worker(a):
    """One mapper in this process: renders the cameras, writes the images,
    prints the times and the peak resident memory as JSON."""
    tf = json.load(open(a.tf))
    cams = json.load(open(a.cams))
    W, H = map(int, a.size.split("x"))
    grid, prop = vtk_volume(a.mesh, a.field, tf)
    first, times, imgs = vtk_render(grid, prop, a.worker, cams, W, H, a.repeats)
    for i, im in enumerate(imgs):
        np.save(os.path.join(a.out, f"img{i}.npy"), im)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"first": first, "times": times, "peak_bytes": peak, "cells": grid.GetNumberOfCells()}))


def vtk_in_process(name, mesh, field, tf_path, cams, size, repeats, tmp):
    cams_path = os.path.join(tmp, "cams.json")
    json.dump(cams, open(cams_path, "w"))
    out = tempfile.mkdtemp(dir=tmp)
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", name, "--mesh", mesh, "--field", field,
           "--tf", tf_path, "--cams", cams_path, "--size", size, "--repeats", str(repeats), "--out", out]
    r = json.loads(run(cmd).stdout.strip().splitlines()[-1])
    imgs = [read_npy(os.path.join(out, f"img{i}.npy")) for i in range(len(cams))]
    return r["first"], r["times"], imgs, r["peak_bytes"]


def score(img, ref):
    """PSNR and max error of the colour over black (premultiplied RGB)."""
    d = img[..., :3] - ref[..., :3]
    mse = float(np.mean(d * d))
    return (10 * np.log10(1.0 / mse) if mse > 0 else float("inf")), float(np.max(np.abs(d)))


def write_png(path, rows):
    """rows: list of lists of HxWx3 float images; written as one PNG grid."""
    grid = np.concatenate([np.concatenate(r, axis=1) for r in rows], axis=0)
    h, w = grid.shape[:2]
    arr = (np.clip(grid, 0, 1) * 255).astype(np.uint8)[::-1].reshape(-1, 3).copy()
    im = vtk.vtkImageData()
    im.SetDimensions(w, h, 1)
    im.GetPointData().SetScalars(numpy_to_vtk(arr))
    wr = vtk.vtkPNGWriter()
    wr.SetFileName(path)
    wr.SetInputData(im)
    wr.Write()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", default="oxygen_post,bluntfin,bluntfin_x2,wing2m")
    ap.add_argument("--sizes", default="400x400,1024x1024")
    ap.add_argument("--views", default="+x,-x,+y,-y,+z,-z,iso")
    ap.add_argument("--mappers", default=",".join(MAPPERS))
    ap.add_argument("--repeats", type=int, default=1, help="timed renders per view after the first")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "compare_vtk"))
    for opt in ("--worker", "--mesh", "--field", "--tf", "--cams", "--size"):
        ap.add_argument(opt, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        return vtk_worker(a)
    os.makedirs(a.out, exist_ok=True)
    views = a.views.split(",")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; VTK {vtk.vtkVersion.GetVTKVersion()}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene in a.scenes.split(","):
            mesh, field = SCENES[scene]
            if mesh is None:
                mesh = os.path.join(a.out, "wing2m.vtu")
                if not os.path.exists(mesh):
                    run([TETVR, "generate", "wing", "--cells", "2000000", "--out", mesh])
            for size in a.sizes.split(","):
                W, H = map(int, size.split("x"))
                t1, stats, npys = tetvr_frames(mesh, field, views, size, 1, tmp, f"{scene}_{size}_p1")
                t2, stats2, _ = tetvr_frames(mesh, field, views, size, 2, tmp, f"{scene}_{size}_p2")
                cells = stats["cells"]
                peak = lambda j: max(r["counters"]["peak_memory_bytes"] for f in j["frames"] for r in f["ranks"])
                mem1, mem2 = peak(stats), peak(stats2)
                tf = stats["transfer_function"]
                cams = [f["camera"] for f in stats["frames"]]
                tf_path = os.path.join(tmp, "tf.json")
                json.dump(tf, open(tf_path, "w"))
                refs = []
                for i, c in enumerate(cams):
                    cp = os.path.join(tmp, f"cam{i}.json")
                    json.dump(c, open(cp, "w"))
                    rp = os.path.join(tmp, f"ref_{scene}_{size}_{i}.npy")
                    run([REFERENCE, mesh, field, cp, tf_path, size, rp])
                    refs.append(read_npy(rp))
                tet_imgs = [read_npy(p) for p in npys]
                med1, med2 = statistics.median(t1), statistics.median(t2)
                ps = [score(im, rf) for im, rf in zip(tet_imgs, refs)]
                psnr, err = min(p[0] for p in ps), max(p[1] for p in ps)
                rows.append(("tetvr 1 rank", scene, size, med1, None, psnr, err, med1 / med2, mem1, cells))
                rows.append(("tetvr 2 ranks", scene, size, med2, None, psnr, err, 1.0, mem2, cells))
                pics = [[r[..., :3] for r in refs], [im[..., :3] for im in tet_imgs]]
                for name in a.mappers.split(","):
                    first, times, imgs, mem = vtk_in_process(name, mesh, field, tf_path, cams, size, a.repeats, tmp)
                    ps = [score(im, rf) for im, rf in zip(imgs, refs)]
                    med = statistics.median(times)
                    rows.append((name, scene, size, med, first, min(p[0] for p in ps), max(p[1] for p in ps), med / med2,
                                 mem, cells))
                    pics.append([im[..., :3] for im in imgs])
                write_png(os.path.join(a.out, f"{scene}_{size}.png"), pics)
                print(f"  {scene} {size}: wrote {a.out}/{scene}_{size}.png (rows: reference, tetvr, {a.mappers})", flush=True)
    print(f"\n{'mapper':22s} {'mesh':12s} {'size':10s} {'median s/frame':>14s} {'first s':>8s} {'x tetvr(2)':>10s} "
          f"{'min PSNR':>9s} {'max err':>8s} {'peak MiB':>9s} {'B/cell':>7s}")
    for name, scene, size, med, first, psnr, err, ratio, mem, cells in rows:
        fs = f"{first:8.3f}" if first is not None else " " * 8
        print(f"{name:22s} {scene:12s} {size:10s} {med:14.4f} {fs} {ratio:10.1f} {psnr:9.1f} {err:8.4f} "
              f"{mem / 2**20:9.1f} {mem / cells:7.0f}")
    print("(peak memory: the largest rank for tetvr, the whole process for VTK, both including the file reader)")


if __name__ == "__main__":
    main()
