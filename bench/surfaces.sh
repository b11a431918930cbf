#!/usr/bin/env bash
# Opaque surfaces make the frame cheaper (issue 24): Oxygen Post
# (post_tet.vtk, derived by the build), the iso view, frames with no surface
# against frames with an opaque plane through the mesh's centre facing the
# camera (--depth-in: it hides the half of the volume behind it). Alternating
# rounds, medians of the frame time; the ratio, and the segments and cells
# culled behind the surface (the stats' segments_behind_surface,
# cells_behind_surface), and the processes' user CPU time.
#   bench/surfaces.sh [BUILD] [ROUNDS] [SIZE] [THREADS]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
rounds=${2:-5}
size=${3:-512x512}
threads=${4:-1}
. bench/machine.sh
machine_line ", --threads $threads, $size"
T=$build/tetvr
mesh=$build/data/oxygen_post_tet/post_tet.vtk
[ -f "$mesh" ] || { echo "bench/surfaces.sh: no $mesh (the build derives it: cmake --build $build)"; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
run=("$T" render "$mesh" --view iso --size "$size" --threads "$threads" --out "" --no-table)
"${run[@]}" --stats "$out/cam.json" >/dev/null 2>&1
# The plane's distances along each pixel's ray (the camera contract of
# docs/rendering_model.md), written as float32 NPY.
python3 - "$out/cam.json" "$size" "$out/depth.npy" <<'PY'
import json, math, struct, sys
cam = json.load(open(sys.argv[1]))["frames"][0]["camera"]
W, H = map(int, sys.argv[2].split("x"))
sub = lambda a, b: [a[i] - b[i] for i in range(3)]
dot = lambda a, b: sum(a[i] * b[i] for i in range(3))
cross = lambda a, b: [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
unit = lambda a: [x / math.sqrt(dot(a, a)) for x in a]
E, F = cam["position"], cam["focal_point"]
f = unit(sub(F, E)); r = unit(cross(f, cam["view_up"])); u = cross(r, f)
t = math.tan(math.radians(cam["view_angle"]) / 2); aspect = W / H
vals = []
for j in range(H):
    for i in range(W):
        nx, ny = 2 * (i + 0.5) / W - 1, 1 - 2 * (j + 0.5) / H
        d = unit([f[k] + nx * t * aspect * r[k] + ny * t * u[k] for k in range(3)])
        vals.append(dot(f, sub(F, E)) / dot(f, d))  # the plane through F, normal f
header = "{'descr': '<f4', 'fortran_order': False, 'shape': (%d, %d), }" % (H, W)
header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
with open(sys.argv[3], "wb") as o:
    o.write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode())
    o.write(struct.pack("<%df" % len(vals), *vals))
PY
for ((k = 0; k < rounds; ++k)); do
  /usr/bin/time -f %U -o "$out/plain_$k.cpu" "${run[@]}" --stats "$out/plain_$k.json" >/dev/null 2>&1
  /usr/bin/time -f %U -o "$out/plane_$k.cpu" "${run[@]}" --depth-in "$out/depth.npy" --stats "$out/plane_$k.json" >/dev/null 2>&1
done
python3 - "$out" "$rounds" <<'PY'
import json, statistics, sys
d, n = sys.argv[1], int(sys.argv[2])
def load(kind):
    rows = []
    for k in range(n):
        f = json.load(open(f"{d}/{kind}_{k}.json"))["frames"][0]
        c = lambda key: sum(r["counters"].get(key, 0) for r in f["ranks"])
        cpu = float(open(f"{d}/{kind}_{k}.cpu").read().split()[-1])
        rows.append((f["time_s"], f["segments"], c("segments_behind_surface"), c("cells_behind_surface"), c("cells_projected"), cpu))
    return rows
plain, plane = load("plain"), load("plane")
tp, tq = statistics.median(r[0] for r in plain), statistics.median(r[0] for r in plane)
print(f"no surface:    median frame {tp:.4f} s over {n} rounds, {plain[0][1]} segments integrated, {plain[0][4]} cells")
print(f"opaque plane:  median frame {tq:.4f} s, {plane[0][1]} segments integrated, "
      f"{plane[0][2]} segments culled behind the surface, {plane[0][3]} cells culled whole")
print(f"ratio (plane / none): {tq / tp:.3f}   (frame times: none {[round(r[0], 4) for r in plain]}, plane {[round(r[0], 4) for r in plane]})")
# On a shared machine the wall time also holds the waits for a CPU: the
# process's user CPU time (reading the mesh included, the same in both) too.
cp, cq = statistics.median(r[5] for r in plain), statistics.median(r[5] for r in plane)
print(f"user CPU per run (read + set-up + frame): none {cp:.2f} s, plane {cq:.2f} s, ratio {cq / cp:.3f}")
PY
