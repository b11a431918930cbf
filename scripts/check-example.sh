#!/usr/bin/env bash
# Installs tetvr into a prefix, builds examples/insitu against the installed
# CMake package (find_package(tetvr)) and runs it at 3 ranks.
set -euo pipefail
cd "$(dirname "$0")/.."
prefix=${1:-build/install}
cmake --install build --prefix "$prefix" > /dev/null
cmake -S examples/insitu -B build/example -G Ninja -DCMAKE_PREFIX_PATH="$PWD/$prefix" > /dev/null
cmake --build build/example
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
(cd build/example && mpiexec -n 3 ./insitu 3 insitu)
echo "example: built against the installed package and ran"
