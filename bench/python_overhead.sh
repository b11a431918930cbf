#!/usr/bin/env bash
# What the Python call costs over the CLI (issue 13): Oxygen Post at 400x400,
# six axis views, the mean frame time of `tetvr render` (from its stats
# file) against the wall time of each `Renderer.render(view=...)` call in
# Python (camera, transfer function, the frame, the image as a numpy array),
# alternating over ROUNDS rounds (default 5), medians. Both use the default
# threads. Needs the package in build/pyenv (scripts/check-python.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/data.sh
data=${DATA:-$(bench_mesh oxygen_post_tet/post_tet.vtk build/data/oxygen_post_tet/post_tet.vtk)}
rounds=${ROUNDS:-5}
py=build/pyenv/bin/python
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
. bench/machine.sh; machine_line "; $($py --version)"
echo "mesh: $data, 400x400, views +x,-x,+y,-y,+z,-z, $rounds alternating rounds, medians"
for r in $(seq "$rounds"); do
  build/tetvr render "$data" --size 400x400 --view +x,-x,+y,-y,+z,-z --out '' --no-table --stats "$out/cli.$r.json" 2>/dev/null
  $py - "$data" "$out/py.$r.txt" <<'PY'
import sys, time
import tetvr
mesh = tetvr.read(sys.argv[1])
r = tetvr.Renderer(mesh, size=(400, 400))
times = []
for v in ["+x", "-x", "+y", "-y", "+z", "-z"]:
    t0 = time.perf_counter()
    img = r.render(view=v)
    times.append(time.perf_counter() - t0)
open(sys.argv[2], "w").write(str(sum(times) / len(times)))
PY
done
python3 - "$out" "$rounds" <<'PY'
import json, statistics, sys
d, rounds = sys.argv[1], int(sys.argv[2])
cli = [statistics.mean(f["time_s"] for f in json.load(open(f"{d}/cli.{r}.json"))["frames"]) for r in range(1, rounds + 1)]
py = [float(open(f"{d}/py.{r}.txt").read()) for r in range(1, rounds + 1)]
c, p = statistics.median(cli), statistics.median(py)
print(f"CLI    mean frame {c:.4f} s   (rounds: {', '.join(f'{x:.4f}' for x in cli)})")
print(f"Python mean call  {p:.4f} s   (rounds: {', '.join(f'{x:.4f}' for x in py)})")
print(f"Python / CLI: {p / c:.3f} ({100 * (p / c - 1):+.1f}%)")
PY
