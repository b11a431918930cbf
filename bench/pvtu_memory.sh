#!/usr/bin/env bash
# Peak memory per rank when every rank reads only its pieces: Blunt Fin x2
# (1.5M cells) split into 4 slabs, rendered at P = 4, against the one-process
# peak of the same render from the single file. Prints every rank's peak and
# the ratios the library issue asks for.
#   bench/pvtu_memory.sh [build]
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
"$build/tetvr" split "$data" --pieces 4 --out "$out/fin.pvtu"
args=(--size 512x512 --view +x --no-table --out "")
"$build/tetvr" render "$data" "${args[@]}" --stats "$out/one.json"
mpiexec -n 4 "$build/tetvr" render "$out/fin.pvtu" "${args[@]}" --stats "$out/four.json"
python3 - "$out/one.json" "$out/four.json" <<'PY'
import json, sys
one = json.load(open(sys.argv[1]))["machine"]["peak_memory_bytes_by_rank"][0]
four = json.load(open(sys.argv[2]))["machine"]["peak_memory_bytes_by_rank"]
mib = lambda b: b / 2**20
print(f"one process, single file: peak {mib(one):.1f} MiB")
print("P=4, .pvtu of 4 pieces: " + ", ".join(f"rank {r} {mib(b):.1f} MiB ({b / one:.2f}x)" for r, b in enumerate(four)))
others = sum(four[1:]) / 3
print(f"max rank / one process: {max(four) / one:.2f} (target <= 0.4); rank 0 / mean of the others: {four[0] / others:.2f} (target <= 1.3)")
PY
