#!/usr/bin/env bash
# The span kernels' instruction sets (issue 16): Oxygen Post at 400x400, 16
# views orbiting from +z, mean frame time over the views, one thread pinned to core 0,
# for every path this CPU runs (--simd), alternating over ROUNDS rounds
# (default 5), medians; each path's image checked equal, bit for bit, to
# the scalar path's. Optionally BEFORE=path/to/old/tetvr adds an older
# binary (no --simd) to the rotation.
#   bench/simd_paths.sh
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/data.sh
data=${DATA:-$(bench_mesh oxygen_post_tet/post_tet.vtk build/data/oxygen_post_tet/post_tet.vtk)}
rounds=${ROUNDS:-3}
tetvr=build/tetvr
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
avail=()
for p in scalar sse2 avx2 avx512; do
  "$tetvr" render "$data" --size 8x8 --out '' --no-table --simd "$p" >/dev/null 2>&1 && avail+=("$p")
done
[ -n "${BEFORE:-}" ] && avail+=(before)
. bench/machine.sh; machine_line
echo "mesh: $data, 400x400, 16 views orbiting from +z (mean frame over them), 1 thread on core 0, $rounds rounds, medians"
for r in $(seq "$rounds"); do
  for p in "${avail[@]}"; do
    if [ "$p" = before ]; then cmd=("$BEFORE" render); extra=(); else cmd=("$tetvr" render); extra=(--simd "$p"); fi
    taskset -c 0 "${cmd[@]}" "$data" --view +z --orbit 16 --size 400x400 --threads 1 --out '' --no-table \
      --stats "$out/$p.$r.json" "${extra[@]}" >/dev/null 2>&1
  done
done
python3 - "$out" "$rounds" "${avail[@]}" <<'PY'
import json, statistics, sys
d, rounds, paths = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def mean_frame(f):
    s = json.load(open(f))
    fr = s["frames"]
    return sum(x["time_s"] for x in fr) / len(fr)
base = None
for p in paths:
    t = [mean_frame(f"{d}/{p}.{r}.json") for r in range(1, rounds + 1)]
    m = statistics.median(t)
    base = base or m
    print(f"{p:8} mean frame {m:.4f} s (rounds: {' '.join(f'{x:.4f}' for x in t)}), {base / m:.2f}x the first")
PY
# The images: every path the same, bit for bit.
for p in "${avail[@]}"; do
  [ "$p" = before ] && continue
  "$tetvr" render "$data" --view iso --size 200x200 --out '' --raw "$out/img_$p.npy" --no-table --simd "$p" >/dev/null 2>&1
  "$tetvr" diff "$out/img_scalar.npy" "$out/img_$p.npy" --max-error 0 >/dev/null || { echo "simd $p: image differs from scalar"; exit 1; }
done
echo "images: identical on every path (${avail[*]})"
