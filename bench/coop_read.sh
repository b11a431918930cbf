#!/usr/bin/env bash
# One .vtu read by every rank (issue 23 item 3, docs/parallel.md): the wing
# at CELLS cells (default 1e7, made as bench/big_mesh.sh makes it) read
# from one .vtu at P = 1 and P = 4, alternating, ROUNDS rounds (default 3),
# with tetvr_bench_coop_read (readMeshShare, as `tetvr render` reads):
# median read times (the slowest rank's wall time, and the CPU time of all
# ranks together) against P = 1, and every rank's
# peak memory (VmHWM), rank 0's against the largest of the others (target:
# at most 1.3x). Both the file tetvr writes (one zlib block per array: each
# rank inflates the blocks as a stream up to its share) and the same mesh
# rewritten by VTK's writer (32 KiB blocks: each rank decodes only its
# blocks) and inline (base64, 32 KiB zlib blocks), when bench/big_mesh.sh's
# VTK venv is there.
# With RENDER=1, also once: a whole `tetvr render` (iso 200x200, one
# thread a rank) of the VTK-written file (else tetvr's) at P = 1 and P = 4,
# each rank's peak (/usr/bin/time %M): reading and the renderer's set-up.
# On a shared 2-core box 4 ranks are oversubscribed: read times carry the
# load; the peaks do not.
#   bench/coop_read.sh [build]      (CELLS=3e6 ROUNDS=5 MESH=... to change)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
cells=${CELLS:-1e7}
rounds=${ROUNDS:-3}
mesh=${MESH:-/tmp/tetvr_wing_${cells}.vtu}
vmesh=${mesh%.vtu}.vtkwritten.vtu
venv=${VTK_VENV:-/tmp/tetvr-vtk-venv}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_mpi_yield_when_idle=1
. bench/machine.sh; machine_line ", $(free -g | awk '/Mem:/ {print $2}') GiB, load $(cut -d' ' -f1 /proc/loadavg)"
exe=$build/bench/tetvr_bench_coop_read
[ -x "$exe" ] || { echo "coop_read: $exe is missing: build first (cmake --build $build)" >&2; exit 1; }
[ -s "$mesh" ] || "$build/tetvr" generate wing --cells "$cells" --out "$mesh"
files=("$mesh")
if [ ! -s "$vmesh" ] && [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import vtkmodules.vtkIOXML" 2>/dev/null; then
  "$venv/bin/python" bench/vtk_rewrite.py "$mesh" "$vmesh"
fi
[ -s "$vmesh" ] && files+=("$vmesh") || echo "vtk-written file: ABSENT (no VTK venv at $venv; bench/big_mesh.sh makes one)"
# The same mesh inline (base64, zlib blocks: DataMode Binary, as meshio and
# VTK's inline writers lay it out).
imesh=${mesh%.vtu}.inline.vtu
if [ ! -s "$imesh" ] && [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import vtkmodules.vtkIOXML" 2>/dev/null; then
  "$venv/bin/python" - "$mesh" "$imesh" <<'PY'
import sys
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader, vtkXMLUnstructuredGridWriter
r = vtkXMLUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update()
w = vtkXMLUnstructuredGridWriter(); w.SetInputData(r.GetOutput()); w.SetFileName(sys.argv[2])
w.SetDataModeToBinary(); w.SetCompressorTypeToZLib(); w.SetHeaderTypeToUInt64()
sys.exit(0 if w.Write() else f"{sys.argv[2]}: VTK could not write it")
PY
fi
[ -s "$imesh" ] && files+=("$imesh")
echo "mpiexec: $(mpiexec --version | head -1); $rounds alternating rounds, medians"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for r in $(seq "$rounds"); do
  for i in "${!files[@]}"; do
    for np in 1 4; do
      mpiexec -n $np "$exe" "${files[$i]}" >"$out/run_${i}_${np}_$r"
      echo "round $r: $(basename "${files[$i]}") P=$np: $(head -1 "$out/run_${i}_${np}_$r")"
    done
  done
done
if [ "${RENDER:-0}" = 1 ]; then
  f=${files[-1]}
  for np in 1 4; do
    mpiexec -n $np sh -c 'exec /usr/bin/time -f "%M %e" -o "$0.$OMPI_COMM_WORLD_RANK" "$@"' "$out/render_$np" \
      "$build/tetvr" render "$f" --view iso --size 200x200 --threads 1 --no-table --out "" >/dev/null 2>&1
    line="render $(basename "$f") at P = $np, peak per rank:"
    for r in $(seq 0 $((np - 1))); do line+=" rank $r $(($(cut -d' ' -f1 "$out/render_$np.$r") / 1024)) MiB"; done
    echo "$line (wall $(cut -d' ' -f2 "$out/render_$np.0") s)"
  done
fi
python3 - "$out" "$rounds" "${files[@]}" <<'PY'
import os, re, statistics, sys
out, rounds, files = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
mib = lambda b: b / 2**20
def parse(i, np, r):
    lines = open(os.path.join(out, f"run_{i}_{np}_{r}")).read().split("\n")
    head = dict(kv.split("=") for kv in lines[0].split())
    ranks = [dict(kv.split("=") for kv in l.split()) for l in lines if l.startswith("rank=")]
    return float(head["read_s"]), int(float(head["cells"])), ranks, float(head["cpu_s"])
for i, f in enumerate(files):
    print(f"{os.path.basename(f)} ({os.path.getsize(f) / 1e6:.0f} MB):")
    t1 = statistics.median(parse(i, 1, r)[0] for r in range(1, rounds + 1))
    t4 = statistics.median(parse(i, 4, r)[0] for r in range(1, rounds + 1))
    c1 = statistics.median(parse(i, 1, r)[3] for r in range(1, rounds + 1))
    c4 = statistics.median(parse(i, 4, r)[3] for r in range(1, rounds + 1))
    cells = parse(i, 1, 1)[1]
    print(f"  read at P = 1: {t1:.2f} s wall, {c1:.2f} CPU-s; at P = 4: {t4:.2f} s wall ({t4 / t1:.2f}x P = 1), "
          f"{c4:.2f} CPU-s all ranks ({c4 / c1:.2f}x); {cells} cells")
    one = [float(parse(i, 1, r)[2][0]["peak_bytes"]) for r in range(1, rounds + 1)]
    print(f"  peak at P = 1: {mib(statistics.median(one)):.0f} MiB ({statistics.median(one) / cells:.0f} B/cell)")
    peaks = [[float(x["peak_bytes"]) for x in parse(i, 4, r)[2]] for r in range(1, rounds + 1)]
    per = [statistics.median(p[k] for p in peaks) for k in range(4)]
    cellsOf = [int(float(x["cells"])) for x in parse(i, 4, 1)[2]]
    print("  peak per rank at P = 4: " + ", ".join(f"rank {k} {mib(v):.0f} MiB ({cellsOf[k]} cells)" for k, v in enumerate(per)))
    print(f"  rank 0 against the largest other rank: {per[0] / max(per[1:]):.2f}x (target <= 1.3); "
          f"largest rank against P = 1: {max(per) / statistics.median(one):.2f}")
PY
