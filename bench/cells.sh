#!/usr/bin/env bash
# Native cells (issue 22): accuracy against the float64 cell reference and
# against the split into tetrahedra, and the frame time of native cells
# against the same mesh split (--split-cells), on the PLOT3D datasets as
# hexahedra: six axis views at 400x400 and iso at 800x800, mean frame over
# the views, alternating native and split rounds, medians; the cost per
# segment (frame time x threads / segments) and the peak memory per cell.
#   bench/cells.sh [BUILD] [ROUNDS] [PARTS] [CROP_CELLS]
# PARTS: all (default), accuracy or speed; CROP_CELLS: the most cells of a
# PLOT3D crop the reference renders (default 400).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
rounds=${2:-3}
parts=${3:-all}
crop_cells=${4:-400}
. bench/machine.sh
machine_line
T=$build/tetvr
bf=(share/data/bluntfin/bluntfinxyz.bin share/data/bluntfin/bluntfinq.bin)
op=(data/oxygen_post_tet/postxyz.bin data/oxygen_post_tet/postq.bin)
cb=(data/combustor_tet/combxyz.bin data/combustor_tet/combq.bin)
if [ "$parts" != speed ]; then
  echo "== accuracy (iso, perspective; PLOT3D: a crop of at most $crop_cells cells around the middle; Density, the Oxygen Post's velocity magnitude)"
  TETVR_CROP_CELLS=$crop_cells "$build/bench/tetvr_cell_accuracy" 48 "${bf[@]}" "${op[@]}" "${cb[@]}"
fi
[ "$parts" = accuracy ] && exit 0
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
frame() {  # NAME XYZ Q SPLIT? FIELD -> "mean_frame_s segments threads peak_bytes cells"
  local name=$1 xyz=$2 q=$3 split=$4 field=$5 extra=()
  [ "$split" = 1 ] && extra=(--split-cells)
  "$T" render "$xyz" --q "$q" --field "$field" --view +x,-x,+y,-y,+z,-z --size 400x400 --out "" --no-table \
    "${extra[@]}" --stats "$out/a.json" >/dev/null
  "$T" render "$xyz" --q "$q" --field "$field" --view iso --size 800x800 --out "" --no-table \
    "${extra[@]}" --stats "$out/b.json" >/dev/null
  python3 - "$out/a.json" "$out/b.json" <<'PY'
import json, sys
frames, segs, peak, threads, cells = [], 0, 0, 1, 0
for p in sys.argv[1:]:
    d = json.load(open(p))
    for f in d["frames"]:
        frames.append(f["time_s"])
        segs += f["segments"]
    peak = max(peak, d.get("peak_memory_bytes_rank0", 0))
    cells = d.get("cells", 0)
    threads = d["settings"]["threads"]
print(sum(frames) / len(frames), segs / len(frames), threads, peak, cells)
PY
}
echo "== speed (mean frame over +x -x +y -y +z -z at 400x400 and iso at 800x800)"
# (The Oxygen Post's Density is constant: its velocity magnitude instead.)
for ds in ${CELLS_DATASETS:-bluntfin oxygen_post}; do
  case $ds in
    bluntfin) files=("${bf[@]}") field=Density ;;
    oxygen_post) files=("${op[@]}") field=VelocityMagnitude ;;
  esac
  echo "$ds: field $field"
  nat=() spl=()
  for ((r = 0; r < rounds; ++r)); do
    nat+=("$(frame $ds "${files[@]}" 0 $field)")
    spl+=("$(frame $ds "${files[@]}" 1 $field)")
  done
  python3 - "$ds" "${#nat[@]}" "${nat[@]}" "${spl[@]}" <<'PY'
import statistics, sys
name, n = sys.argv[1], int(sys.argv[2])
rows = [list(map(float, r.split())) for r in sys.argv[3:]]
nat, spl = rows[:n], rows[n:]
def med(rs, i): return statistics.median(r[i] for r in rs)
tn, ts = med(nat, 0), med(spl, 0)
sn, ss = med(nat, 1), med(spl, 1)
th = nat[0][2]
print(f"{name}: native {nat[0][4]:.0f} cells, {tn:.4f} s/frame, {sn:.0f} segments/frame, "
      f"{tn * th / sn * 1e9:.0f} ns/segment/thread, peak {med(nat, 3) / nat[0][4]:.0f} B/cell")
print(f"{name}: split  {spl[0][4]:.0f} cells, {ts:.4f} s/frame, {ss:.0f} segments/frame, "
      f"{ts * th / ss * 1e9:.0f} ns/segment/thread, peak {med(spl, 3) / spl[0][4]:.0f} B/cell")
print(f"{name}: native / split frame time {tn / ts:.2f} (median of {n} alternating rounds)")
PY
done
