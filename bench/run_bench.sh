#!/usr/bin/env bash
# Single-process benchmark: Oxygen Post at 400x400, six axis views.
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/data.sh
data=$(bench_mesh oxygen_post_tet/post_tet.vtk build/data/oxygen_post_tet/post_tet.vtk)
build/bench/tetvr_bench_render "$data" 400x400 5 velocity_magnitude
