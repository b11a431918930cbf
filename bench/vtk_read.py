"""Times VTK's vtkXMLUnstructuredGridReader on one .vtu (bench/big_mesh.sh runs
it once per round, in a process of its own). Prints one line like
bench_read.cpp's: read_s=... cpu_s=... cells=... points=... peak_bytes=... before_bytes=...
(before: the resident memory after importing vtk, before reading)."""
import sys
import time


def status_bytes(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key):
                return int(line.split()[1]) * 1024
    return 0


def main():
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

    before = status_bytes("VmRSS:")
    c0 = time.process_time()
    t0 = time.perf_counter()
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(sys.argv[1])
    r.Update()
    s = time.perf_counter() - t0
    cpu = time.process_time() - c0
    g = r.GetOutput()
    if g.GetNumberOfCells() == 0:
        sys.exit(f"{sys.argv[1]}: VTK read no cells")
    print(f"read_s={s:.3f} cpu_s={cpu:.3f} cells={g.GetNumberOfCells()} points={g.GetNumberOfPoints()} "
          f"peak_bytes={status_bytes('VmHWM:')} before_bytes={before}")


main()
