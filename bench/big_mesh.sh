#!/usr/bin/env bash
# Reading a big mesh (issue 23): the wing at CELLS cells (default 1e7, a
# 67 MB .vtu, appended raw + zlib) read by tetvr and by VTK's
# vtkXMLUnstructuredGridReader (pip `vtk`), alternating, ROUNDS rounds each
# (default 3), every read in a process of its own: median read times, their
# ratio, and each reader's peak memory (VmHWM; VTK's after its import is
# shown too); tetvr's decoder at 1 thread (TETVR_THREADS=1) against its
# default (all the cores the affinity mask gives); `tetvr info` end to end.
# Both the file tetvr writes (one zlib block per array) and the same mesh
# rewritten by VTK's writer (32 KiB blocks), when vtk is there. Wall and CPU seconds both: on a shared box the
# wall times carry the other processes' load, the CPU times the work.
#   bench/big_mesh.sh [build]      (CELLS=5e6 ROUNDS=5 VTK_VENV=/path to change)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
cells=${CELLS:-1e7}
rounds=${ROUNDS:-3}
venv=${VTK_VENV:-/tmp/tetvr-vtk-venv}
mesh=${MESH:-/tmp/tetvr_wing_${cells}.vtu}
. bench/machine.sh; machine_line ", $(free -g | awk '/Mem:/ {print $2}') GiB"
for exe in "$build/tetvr" "$build/bench/tetvr_bench_read"; do
  [ -x "$exe" ] || { echo "big_mesh: $exe is missing: build first (cmake --build $build)" >&2; exit 1; }
done
[ -s "$mesh" ] || "$build/tetvr" generate wing --cells "$cells" --out "$mesh"
echo "mesh: $mesh ($(du -m "$mesh" | cut -f1) MB), $rounds alternating rounds, medians"

# VTK from PyPI in a venv of its own: found, installed, or said to be absent.
vtk=""
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import vtkmodules.vtkIOXML" 2>/dev/null; then
  vtk="$venv/bin/python"
elif python3 -m venv "$venv" >/dev/null 2>&1 && "$venv/bin/pip" install -q vtk >/dev/null 2>&1 &&
     "$venv/bin/python" -c "import vtkmodules.vtkIOXML" 2>/dev/null; then
  echo "vtk: installed from PyPI into $venv"
  vtk="$venv/bin/python"
else
  echo "vtk: ABSENT (pip install vtk into $venv failed): VTK's figures are skipped"
fi
[ -n "$vtk" ] && echo "vtk: $("$vtk" -c 'import vtk; print(vtk.vtkVersion.GetVTKVersion())') ($vtk)"

# The same mesh as VTK's writer lays it out (zlib in 32 KiB blocks: the
# files ParaView users have); tetvr's own writer makes one block per array.
files=(tetvr)
if [ -n "$vtk" ]; then
  vmesh=${mesh%.vtu}.vtkwritten.vtu
  [ -s "$vmesh" ] || "$vtk" bench/vtk_rewrite.py "$mesh" "$vmesh"
  files+=(vtk)
fi
path_of() { [ "$1" = tetvr ] && echo "$mesh" || echo "$vmesh"; }

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
threads=$("$build/bench/tetvr_bench_read" --threads)
for r in $(seq "$rounds"); do
  line="round $r:"
  for f in "${files[@]}"; do
    p=$(path_of "$f")
    "$build/bench/tetvr_bench_read" "$p" >>"$out/tetvr_$f"
    [ -n "$vtk" ] && "$vtk" bench/vtk_read.py "$p" >>"$out/vtk_$f"
    TETVR_THREADS=1 "$build/bench/tetvr_bench_read" "$p" >>"$out/t1_$f"
    line+=" [$f-written] tetvr $(tail -1 "$out/tetvr_$f" | cut -d' ' -f1,2)${vtk:+, vtk $(tail -1 "$out/vtk_$f" | cut -d' ' -f1,2)}, tetvr 1 thread $(tail -1 "$out/t1_$f" | cut -d' ' -f1)"
  done
  /usr/bin/time -f "%e %M" -o "$out/info_one" "$build/tetvr" info "$mesh" >/dev/null 2>&1
  cat "$out/info_one" >>"$out/info"
  echo "$line"
done
python3 - "$out" "$threads" "${files[@]}" <<'PY'
import os, statistics, sys
out, threads, files = sys.argv[1], sys.argv[2], sys.argv[3:]
def rows(name):
    p = os.path.join(out, name)
    if not os.path.exists(p):
        return []
    return [dict(kv.split("=") for kv in line.split()) for line in open(p) if line.strip()]
def med(rs, key):
    return statistics.median(float(r[key]) for r in rs)
mib = lambda b: b / 2**20
for f in files:
    t, v, t1 = rows(f"tetvr_{f}"), rows(f"vtk_{f}"), rows(f"t1_{f}")
    cells = int(t[0]["cells"])
    print(f"{f}-written file: {cells} cells, {t[0]['points']} points")
    print(f"  tetvr readMesh ({threads} threads): {med(t, 'read_s'):.2f} s wall, {med(t, 'cpu_s'):.2f} s CPU, "
          f"peak {mib(med(t, 'peak_bytes')):.0f} MiB ({med(t, 'peak_bytes') / cells:.0f} bytes per cell)")
    if v:
        print(f"  VTK vtkXMLUnstructuredGridReader: {med(v, 'read_s'):.2f} s wall, {med(v, 'cpu_s'):.2f} s CPU, "
              f"peak {mib(med(v, 'peak_bytes')):.0f} MiB ({mib(med(v, 'before_bytes')):.0f} MiB of it python + vtk before reading)")
        print(f"  ratio tetvr / VTK: {med(t, 'read_s') / med(v, 'read_s'):.2f} wall (target <= 1), "
              f"{med(t, 'cpu_s') / med(v, 'cpu_s'):.2f} CPU")
    print(f"  tetvr 1 thread: {med(t1, 'read_s'):.2f} s wall; {threads} threads: {med(t, 'read_s'):.2f} s wall "
          f"(speed-up {med(t1, 'read_s') / med(t, 'read_s'):.2f})")
info = [line.split() for line in open(os.path.join(out, "info")) if line.strip()]
print(f"tetvr info on the tetvr-written file (read + tetrahedralize + report): "
      f"{statistics.median(float(a) for a, _ in info):.2f} s wall, peak {statistics.median(float(b) for _, b in info) / 1024:.0f} MiB")
PY

# Time to first image and memory per cell (issue 23, items 2 and 4): one
# process renders the mesh, iso, 800x800 (--stats: read_s, setup_s and the
# frame; the peak of each stage), against VTK's median read time above; the
# cost per segment (frame seconds x threads / segments) at CELLS against the
# wing at 0.5M cells; then bench/pvtu_memory.sh (P = 2, 4, 8 from pieces).
# FIRST_IMAGE=0 skips this part, PIECES=0 the pieces.
if [ "${FIRST_IMAGE:-1}" = 1 ]; then
  small=${SMALL_MESH:-/tmp/tetvr_wing_5e5.vtu}
  [ -s "$small" ] || "$build/tetvr" generate wing --cells 5e5 --out "$small" >/dev/null
  "$build/tetvr" render "$mesh" --view iso --size 800x800 --no-table --out "$out/first.png" --stats "$out/first.json" 2>/dev/null
  "$build/tetvr" render "$small" --view iso --size 800x800 --no-table --out "" --stats "$out/small.json" 2>/dev/null
  python3 - "$out" <<'PY'
import json, os, statistics, sys
out = sys.argv[1]
def load(name):
    return json.load(open(os.path.join(out, name)))
big, small = load("first.json"), load("small.json")
vtk = os.path.join(out, "vtk_tetvr")
vtk_read = statistics.median(float(dict(kv.split("=") for kv in l.split())["read_s"]) for l in open(vtk) if l.strip()) if os.path.exists(vtk) else None
def frame(d):
    f = d["frames"][0]
    return f["time_s"], f["segments"], d["settings"]["threads"]
ft, seg, thr = frame(big)
first = big["read_s"] + big["setup_s"] + ft
print(f"time to first image ({big['cells']} cells, iso 800x800, {thr} threads): {first:.2f} s = read {big['read_s']:.2f} "
      f"+ set-up {big['setup_s']:.2f} + frame {ft:.2f}")
print("  set-up parts: " + ", ".join(f"{k} {v:.2f}" for k, v in big["setup"].items() if k.endswith("_s")))
if vtk_read:
    print(f"  against VTK's read alone ({vtk_read:.2f} s): {first / vtk_read:.2f}x (target <= 2)")
m = big["memory"]
for st in ("read", "setup", "frame"):
    print(f"  {st} peak {m[st + '_peak_bytes_max'] / 2**20:.0f} MiB ({m[st + '_bytes_per_cell_by_rank'][0]:.1f} bytes per cell)")
print(f"  run peak: {m['peak_bytes_per_cell']:.1f} bytes per tetrahedron (target <= 80)")
sft, sseg, sthr = frame(small)
a, b = ft * thr / seg * 1e9, sft * sthr / sseg * 1e9
print(f"cost per segment per thread: {a:.0f} ns at {big['cells']} cells, {b:.0f} ns at {small['cells']} cells: {a / b:.2f}x (target <= 1.2)")
PY
  if [ "${PIECES:-1}" = 1 ]; then bash bench/pvtu_memory.sh "$build"; fi
fi
