#!/usr/bin/env bash
# Peak memory per rank when every rank reads only its pieces (issue 23, item
# 4): Blunt Fin x2 (1.5M cells) split into P = 2, 4, 8 slabs, in both kinds
# of split: `tetvr split` (with global point ids) and the same slabs with
# the ids taken out (duplicated points, ordered by coordinates); rendered at
# P ranks against the one-process peak of the same render from the single
# file. Every run uses the same settings (SETTINGS, default: --threads 1
# --view iso --size 400x400, the issue's manual run): the one-process peak is
# the ratio's denominator, and its image buffers and the threads' bins are
# part of it, so comparing runs with other settings compares other things
# (docs/performance.md "Big meshes"). Prints every rank's peak of each stage
# (reading, set-up, frame), its ratio to the one-process peak, and what
# is proportional to the rank's share (bytes per cell it draws) and what is not.
#   bench/pvtu_memory.sh [build]      (RANKS="2 4 8" SETTINGS="..." to change)
set -euo pipefail
build=${1:-build}
out=$build/bench_pvtu
mkdir -p "$out"
# Without ../shared/data: a generated mesh of the same size (1.5M cells).
. "$(dirname "$0")/data.sh"
if [ ! -f "$bench_root/../shared/data/bluntfin_tet_upsampled_x2/bluntfin_tet_x2.vtu" ] && [ ! -f "$out/wing_1.5M.vtu" ]; then
  "$build/tetvr" generate wing --cells 1500000 --out "$out/wing_1.5M.vtu"
fi
data=$(bench_mesh bluntfin_tet_upsampled_x2/bluntfin_tet_x2.vtu "$out/wing_1.5M.vtu")
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
read -r -a args <<<"${SETTINGS:---threads 1 --view iso --size 400x400}"
args+=(--no-table --out "")
. "$(dirname "$0")/machine.sh"; machine_line ""
echo "settings: ${args[*]}"
"$build/tetvr" render "$data" "${args[@]}" --stats "$out/one.json" 2>/dev/null
for P in ${RANKS:-2 4 8}; do
  "$build/tetvr" split "$data" --pieces "$P" --out "$out/ids$P.pvtu" >/dev/null
  # The same slabs without ids: the id array renamed (same length: the
  # appended data stays where it is) and the GlobalIds flag blanked.
  for f in "$out/ids$P.pvtu" "$out"/ids${P}_*.vtu; do
    g=${f/ids$P/noids$P}
    rename=(); [ "${f%.pvtu}" != "$f" ] && rename=(-e "s/ids${P}_/noids${P}_/g")  # (the index only)
    LC_ALL=C sed -e 's/ GlobalIds="GlobalNodeIds"/                          /' -e 's/Name="GlobalNodeIds"/Name="GlobalNodeIdz"/' \
      "${rename[@]}" "$f" >"$g"
  done
  for kind in ids noids; do
    mpiexec -n "$P" "$build/tetvr" render "$out/$kind$P.pvtu" "${args[@]}" --stats "$out/$kind$P.json" 2>/dev/null
  done
done
python3 - "$out" ${RANKS:-2 4 8} <<'PY'
import json, os, sys
out, Ps = sys.argv[1], [int(p) for p in sys.argv[2:]]
load = lambda n: json.load(open(os.path.join(out, n)))
mib = lambda b: b / 2**20
one = load("one.json")
m1 = one["memory"]
peak1 = one["machine"]["peak_memory_bytes_by_rank"][0]
print(f"one process, single file: peak {mib(peak1):.1f} MiB; read {mib(m1['read_peak_bytes_max']):.1f}, "
      f"set-up {mib(m1['setup_peak_bytes_max']):.1f}, frame {mib(m1['frame_peak_bytes_max']):.1f} MiB; {one['cells']} cells")
for P in Ps:
    for kind in ("ids", "noids"):
        d = load(f"{kind}{P}.json")
        peaks = d["machine"]["peak_memory_bytes_by_rank"]
        m = d["memory"]
        print(f"P={P}, slabs {'with ids' if kind == 'ids' else 'without ids (coordinates)'}: max rank / one process "
              f"{max(peaks) / peak1:.2f}" + (" (target <= 0.35)" if P == 4 else "") +
              f"; rank 0 / mean of the others {peaks[0] / (sum(peaks[1:]) / (P - 1)):.2f}")
        for r in range(P):
            st = [m[f"{s}_peak_bytes_by_rank"][r] for s in ("read", "setup", "frame")]
            pc = [m[f"{s}_bytes_per_cell_by_rank"][r] for s in ("read", "setup", "frame")]
            print(f"  rank {r}: peak {mib(peaks[r]):.1f} MiB ({peaks[r] / peak1:.2f}x); read {mib(st[0]):.1f}, "
                  f"set-up {mib(st[1]):.1f}, frame {mib(st[2]):.1f} MiB; per cell {pc[0]:.0f} / {pc[1]:.0f} / {pc[2]:.0f} bytes")
PY
