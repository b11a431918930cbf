# Sourced by the benchmarks: where their meshes come from. The large derived
# files of ../shared/data (beside the repository) when they are there, else
# the repository's own: build/data, which the build derives from data/ (the
# PLOT3D originals; tests/CMakeLists.txt), or a generated mesh. Each call
# says on stderr which one it took.
#   . bench/data.sh; mesh=$(bench_mesh oxygen_post_tet/post_tet.vtk build/data/oxygen_post_tet/post_tet.vtk)
bench_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bench_mesh() {  # REL (under ../shared/data) FALLBACK (a path in the repository or its build)
  local shared=$bench_root/../shared/data/$1
  if [ -f "$shared" ]; then
    echo "bench: $1 from $(cd "$(dirname "$shared")" && pwd)/$(basename "$shared") (beside the repository)" >&2
    echo "$shared"
  else
    echo "bench: no ../shared/data/$1 beside the repository; the repository's $2" >&2
    [ -f "$2" ] || { echo "bench: $2 is missing: build first (make build)" >&2; return 1; }
    echo "$2"
  fi
}
