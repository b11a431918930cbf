#!/usr/bin/env python3
"""PLOT3D (one grid, big-endian float32, no record markers: XYZ and Q files)
to a legacy VTK binary file of tetrahedra, with the standard library only.

Each hexahedron of the structured grid becomes 5 tetrahedra, the split
alternating with the cell's parity (i + j + k) so that neighbouring cells
share their face diagonals (a conforming mesh); every tetrahedron is
oriented positively. Point scalars: density, pressure (ideal gas, gamma 1.4),
velocity_magnitude, stagnation_energy, and with --iblank the grid's IBLANK
flags (the int32 block after the coordinates) as the field iblank.

    scripts/plot3d_to_vtk.py bluntfinxyz.bin bluntfinq.bin out.vtk
    scripts/plot3d_to_vtk.py postxyz.bin postq.bin post_tet.vtk --iblank \
        --fields pressure,velocity_magnitude,stagnation_energy,iblank
    scripts/plot3d_to_vtk.py bluntfinxyz.bin bluntfinq.bin bf.vtk --off bf.off --off-field density

--off also writes the classic ASCII .off of the same tetrahedra: line 1
`nverts ntets`, then `x y z s` per vertex (s: --off-field), then four
0-based indices per tetrahedron.
"""
import argparse
import math
import struct
import sys
from array import array

FIELDS = ("density", "pressure", "velocity_magnitude", "stagnation_energy")

GAMMA = 1.4
# Corners 0-7 of a hexahedron: (i, j, k) offsets, VTK's hexahedron order.
CORNERS = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
EVEN = [(0, 1, 3, 4), (1, 2, 3, 6), (1, 4, 5, 6), (3, 4, 6, 7), (1, 3, 4, 6)]
ODD = [(1, 0, 2, 5), (3, 0, 2, 7), (4, 0, 5, 7), (6, 2, 5, 7), (0, 2, 5, 7)]


def floats(data, offset, count, what):
    if len(data) < offset + 4 * count:
        sys.exit(f"plot3d_to_vtk: {what}: {len(data)} bytes, need {offset + 4 * count}")
    a = array("f")
    a.frombytes(data[offset:offset + 4 * count])
    if sys.byteorder == "little":
        a.byteswap()
    return a


def main(xyz_path, q_path, out_path, fields=FIELDS, iblank=False, off_path=None, off_field="density"):
    xb = open(xyz_path, "rb").read()
    qb = open(q_path, "rb").read()
    ni, nj, nk = struct.unpack(">3i", xb[:12])
    if min(ni, nj, nk) < 2 or ni * nj * nk > 50_000_000:
        sys.exit(f"plot3d_to_vtk: {xyz_path}: grid {ni}x{nj}x{nk} is not a single PLOT3D grid")
    n = ni * nj * nk
    if struct.unpack(">3i", qb[:12]) != (ni, nj, nk):
        sys.exit(f"plot3d_to_vtk: {q_path}: its grid size differs from {xyz_path}'s")
    xyz = floats(xb, 12, 3 * n, xyz_path)
    blank = None
    if iblank:
        if len(xb) < 12 + 16 * n:
            sys.exit(f"plot3d_to_vtk: {xyz_path}: {len(xb)} bytes, no IBLANK block (need {12 + 16 * n})")
        blank = array("i")
        blank.frombytes(xb[12 + 12 * n:12 + 16 * n])
        if sys.byteorder == "little":
            blank.byteswap()
    q = floats(qb, 28, 5 * n, q_path)  # after ni nj nk and fsmach, alpha, re, time
    pts = array("f", [0.0]) * (3 * n)
    for c in range(3):
        pts[c::3] = xyz[c * n:(c + 1) * n]
    rho, mx, my, mz, e = (q[c * n:(c + 1) * n] for c in range(5))
    vmag = array("f", [0.0]) * n
    pres = array("f", [0.0]) * n
    for p in range(n):
        r = rho[p]
        u2 = (mx[p] * mx[p] + my[p] * my[p] + mz[p] * mz[p]) / (r * r)
        vmag[p] = math.sqrt(u2)
        pres[p] = (GAMMA - 1.0) * (e[p] - 0.5 * r * u2)

    def index(i, j, k):
        return (k * nj + j) * ni + i

    def volume(t):
        a, b, c, d = (pts[3 * v:3 * v + 3] for v in t)
        u = [b[x] - a[x] for x in range(3)]
        v = [c[x] - a[x] for x in range(3)]
        w = [d[x] - a[x] for x in range(3)]
        return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
                u[2] * (v[0] * w[1] - v[1] * w[0]))

    cells = array("i")
    for i in range(ni - 1):  # i slowest, k fastest (as numpy's meshgrid with indexing='ij')
        for j in range(nj - 1):
            for k in range(nk - 1):
                v = [index(i + a, j + b, k + c) for a, b, c in CORNERS]
                for tet in (EVEN if (i + j + k) % 2 == 0 else ODD):
                    t = [v[x] for x in tet]
                    if volume(t) < 0:
                        t[1], t[2] = t[2], t[1]
                    cells.extend((4, *t))
    m = len(cells) // 5
    big = lambda a: (a.byteswap() or a).tobytes() if sys.byteorder == "little" else a.tobytes()
    with open(out_path, "wb") as o:
        o.write(b"# vtk DataFile Version 3.0\n")
        o.write(f"tetrahedra from PLOT3D {xyz_path.split('/')[-1]} + {q_path.split('/')[-1]} (5-tet split)\n".encode())
        o.write(b"BINARY\nDATASET UNSTRUCTURED_GRID\n")
        o.write(f"POINTS {n} float\n".encode() + big(array("f", pts)) + b"\n")
        o.write(f"CELLS {m} {len(cells)}\n".encode() + big(array("i", cells)) + b"\n")
        o.write(f"CELL_TYPES {m}\n".encode() + big(array("i", [10]) * m) + b"\n")
        o.write(f"POINT_DATA {n}\n".encode())
        arrays = {"density": rho, "pressure": pres, "velocity_magnitude": vmag, "stagnation_energy": e}
        if blank is not None:
            arrays["iblank"] = array("f", blank)
        for name in fields:
            if name not in arrays:
                sys.exit(f"plot3d_to_vtk: field '{name}': expected one of {', '.join(arrays)}")
        for name, a in ((name, arrays[name]) for name in fields):
            o.write(f"SCALARS {name} float 1\nLOOKUP_TABLE default\n".encode() + big(array("f", a)) + b"\n")
    print(f"plot3d_to_vtk: wrote {out_path}: {ni}x{nj}x{nk} grid, {n} points, {m} tetrahedra")
    if off_path:
        if off_field not in arrays:
            sys.exit(f"plot3d_to_vtk: --off-field '{off_field}': expected one of {', '.join(arrays)}")
        s = arrays[off_field]
        with open(off_path, "w") as o:
            o.write(f"{n} {m}\n")
            o.writelines(f"{pts[3 * p]:.7g} {pts[3 * p + 1]:.7g} {pts[3 * p + 2]:.7g} {s[p]:.7g}\n" for p in range(n))
            o.writelines(f"{cells[5 * c + 1]} {cells[5 * c + 2]} {cells[5 * c + 3]} {cells[5 * c + 4]}\n"
                         for c in range(m))
        print(f"plot3d_to_vtk: wrote {off_path}: {n} vertices ({off_field}), {m} tetrahedra")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("xyz")
    ap.add_argument("q")
    ap.add_argument("out")
    ap.add_argument("--fields", default=",".join(FIELDS), help="point fields to write, comma-separated")
    ap.add_argument("--iblank", action="store_true", help="the XYZ file has an IBLANK block: read it (field iblank)")
    ap.add_argument("--off", help="also write this classic ASCII .off file")
    ap.add_argument("--off-field", default="density", help="the .off file's vertex scalar")
    a = ap.parse_args()
    main(a.xyz, a.q, a.out, a.fields.split(","), a.iblank, a.off, a.off_field)
