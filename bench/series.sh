#!/usr/bin/env bash
# What a time step costs beyond its frame: Oxygen Post (513K cells) as a
# five-step .pvd (the same file each step, so every step re-reads and
# re-sends the values), one view at 400x400, at 1 and 2 ranks. The CLI
# prints the mean per-step read time and setScalars time; the stats file
# has each step's.
#   bench/series.sh [build]
set -euo pipefail
build=${1:-build}
. "$(dirname "$0")/data.sh"
data=$(bench_mesh oxygen_post_tet/post_tet.vtk "$build/data/oxygen_post_tet/post_tet.vtk")
data=$(cd "$(dirname "$data")" && pwd)/$(basename "$data")
out=$build/bench_series
mkdir -p "$out"
{
  echo '<?xml version="1.0"?><VTKFile type="Collection" version="0.1"><Collection>'
  for t in 0 1 2 3 4; do echo "<DataSet timestep=\"$t\" file=\"$data\"/>"; done
  echo '</Collection></VTKFile>'
} > "$out/post.pvd"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
. "$(dirname "$0")/machine.sh"; machine_line
for np in 1 2; do
  echo "P=$np:"
  mpiexec -n $np "$build/tetvr" render "$out/post.pvd" --view +x --size 400x400 --out "" --no-table 2>&1 | grep "tetvr:"
  "$build/tetvr" render "$data" --view +x --size 400x400 --out "" --no-table --stats "$out/setup$np.json" > /dev/null 2>&1
done
