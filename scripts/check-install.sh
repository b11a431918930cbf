#!/usr/bin/env bash
# The installed package on its own (ctest install.prefix): cmake --install
# into a fresh temporary prefix, which is then moved (nothing may point back
# at where it was installed, nor at the build or source tree); then, from
# another folder and with an environment that names neither tree: the
# prefix holds the CLI, the library, the headers, the CMake package,
# share/tetvr and the docs; `tetvr render`, `simulate` and `plot` (the
# prefix's plot_stats.py) run; and the find_package example is built from the
# prefix's copy (share/doc/tetvr/examples/insitu) and run at 3 ranks (built
# without MPI: a small find_package(tetvr) program instead).
#   scripts/check-install.sh BUILD_DIR
set -euo pipefail
build=$(cd "${1:?usage: check-install.sh BUILD_DIR}" && pwd)
src=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tetvr-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check-install: FAILED: $*"; exit 1; }
cmake --install "$build" --prefix "$tmp/staged" > "$tmp/install.log" || fail "cmake --install: $(tail -3 "$tmp/install.log")"
mv "$tmp/staged" "$tmp/prefix"
p=$tmp/prefix
with_mpi=$(sed -n 's/^set(tetvr_WITH_MPI \(.*\))$/\1/p' "$p"/lib*/cmake/tetvr/tetvrConfig.cmake)
echo "check-install: installed into a temporary prefix, moved to $p (MPI: $with_mpi)"
for f in bin/tetvr "lib*/libtetvr.a" include/tetvr/renderer.hpp "lib*/cmake/tetvr/tetvrConfig.cmake" \
         "lib*/cmake/tetvr/tetvrConfigVersion.cmake" "lib*/cmake/tetvr/tetvrTargets.cmake" share/tetvr/plot_stats.py \
         share/tetvr/wing_tf.json share/tetvr/bluntfin_camera.json share/doc/tetvr/README.md share/doc/tetvr/cli.md \
         share/doc/tetvr/examples/insitu/CMakeLists.txt; do
  # shellcheck disable=SC2086
  ls "$p"/$f > /dev/null 2>&1 || fail "the prefix lacks $f"
done
if [ "$with_mpi" = ON ]; then
  ls "$p"/lib*/libtetvr_mpi.a "$p"/include/tetvr/mpi.hpp > /dev/null || fail "built with MPI, but no tetvr::mpi installed"
fi
# The package's CMake files point only into the prefix.
if grep -rlF -e "$build" -e "$src" "$p"/lib*/cmake; then fail "the CMake package names the build or source tree"; fi

mkdir "$tmp/run"
cd "$tmp/run"
run() {
  env -i PATH="$p/bin:/usr/local/bin:/usr/bin:/bin" HOME="$tmp/run" LANG=C.UTF-8 \
      OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 "$@"
}
[ "$(run sh -c 'command -v tetvr')" = "$p/bin/tetvr" ] || fail "tetvr is not the prefix's"
run tetvr generate wing --cells 20000 --out wing.vtu > /dev/null
run tetvr render wing.vtu --tf "$p/share/tetvr/wing_tf.json" --camera "$p/share/tetvr/wing_camera.json" \
    --size 96x64 --legend --no-table --out wing.png --stats stats.json 2> render.log || fail "render: $(cat render.log)"
for f in wing.png stats.json; do [ -s "$f" ] || fail "render wrote no $f"; done
[ "$(head -c 4 wing.png | tail -c 3)" = PNG ] || fail "wing.png is not a PNG"
run tetvr simulate wing.vtu --ranks 1,4 --size 96x64 > simulate.txt 2>&1 || fail "simulate: $(cat simulate.txt)"
grep -q . simulate.txt || fail "simulate printed nothing"
run tetvr plot stats.json --out plots > plot.log 2>&1 || fail "plot: $(cat plot.log)"
[ -s plots/per_rank_breakdown.png ] || fail "plot made no per_rank_breakdown.png: $(cat plot.log)"
echo "check-install: render, simulate and plot ran from the prefix"

if [ "$with_mpi" = ON ]; then
  run cmake -S "$p/share/doc/tetvr/examples/insitu" -B example -G Ninja -DCMAKE_PREFIX_PATH="$p" > example.log 2>&1 ||
    fail "configure the example: $(tail -5 example.log)"
  run cmake --build example >> example.log 2>&1 || fail "build the example: $(tail -20 example.log)"
  (cd example && run mpiexec -n 3 ./insitu 2 insitu) > insitu.log 2>&1 || fail "the example: $(tail -5 insitu.log)"
  [ -s example/insitu_000.png ] || fail "the example wrote no image: $(tail -5 insitu.log)"
  echo "check-install: the find_package example (examples/insitu) built against the prefix and ran at 3 ranks"
else
  mkdir consumer
  cat > consumer/CMakeLists.txt <<'CMAKE'
cmake_minimum_required(VERSION 3.21)
project(consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(tetvr REQUIRED)
if(TARGET tetvr::mpi)
  message(FATAL_ERROR "tetvr::mpi in a package built without MPI")
endif()
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE tetvr::tetvr)
CMAKE
  cat > consumer/consumer.cpp <<'CPP'
#include <cstdio>
#include "tetvr/generate.hpp"
int main() { std::printf("consumer: %zu cells\n", tetvr::generateWing(2000).cells.size()); }
CPP
  run cmake -S consumer -B consumer/build -G Ninja -DCMAKE_PREFIX_PATH="$p" > example.log 2>&1 ||
    fail "configure the consumer: $(tail -5 example.log)"
  run cmake --build consumer/build >> example.log 2>&1 || fail "build the consumer: $(tail -20 example.log)"
  grep -q "cells" <<<"$(run consumer/build/consumer)" || fail "the consumer did not run"
  echo "check-install: built without MPI: a find_package(tetvr) program (tetvr::tetvr, no tetvr::mpi) built and ran"
fi
echo "check-install: passed"
