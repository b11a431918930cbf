#!/usr/bin/env bash
# libFuzzer on every reader and parser (ASan + UBSan): builds build-fuzz with
# clang, makes seed corpora (fuzz/seeds plus small files written by the CLI),
# replays every regression file in tests/data/fuzz/<target>/ (each once
# crashed a reader; it must not any more), then fuzzes each target for
# SECONDS seconds (default 20: `make fuzz-smoke`; `make fuzz` runs 1800).
# Findings land in build-fuzz/findings/<target>/; a finding fails the run.
#   scripts/fuzz.sh [target ...]        (targets: vtk vtu off pvtu pvd camera tf npy)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${SECONDS_PER_TARGET:-20}
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(vtk vtu off pvtu pvd camera tf npy)
if ! command -v clang++ >/dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  echo "fuzz: installing clang and its fuzzer runtime" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends clang libclang-rt-14-dev >/dev/null
fi
[ -f build-fuzz/build.ninja ] || cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTETVR_FUZZ=ON -DTETVR_BUILD_TESTS=OFF >/dev/null
cmake --build build-fuzz -j "$(nproc)" >/dev/null
# Seeds written by the CLI (tiny meshes in every encoding it writes).
seeds=build-fuzz/seeds
if [ ! -d "$seeds/vtu" ]; then
  mkdir -p "$seeds"/{vtu,pvtu,npy}
  build/tetvr generate wing --cells 1000 --out "$seeds/vtu/wing.vtu" >/dev/null
  build/tetvr split "$seeds/vtu/wing.vtu" --pieces 2 --out "$seeds/pvtu/wing.pvtu" >/dev/null
  mv "$seeds"/pvtu/wing_*.vtu "$seeds/vtu/"
  build/tetvr render "$seeds/vtu/wing.vtu" --size 4x3 --out '' --no-table --raw "$seeds/npy/img.npy" 2>/dev/null
  cp tests/data/*.vtu "$seeds/vtu/" 2>/dev/null || true
fi
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for t in "${targets[@]}"; do
  corpus=build-fuzz/corpus/$t findings=build-fuzz/findings/$t
  mkdir -p "$corpus" "$findings"
  dirs=("$corpus")
  for d in fuzz/seeds/$t $seeds/$t; do [ -d "$d" ] && dirs+=("$d"); done
  # The regression files first: each must run clean.
  if [ -d tests/data/fuzz/$t ] && [ -n "$(ls tests/data/fuzz/$t)" ]; then
    build-fuzz/fuzz/fuzz_$t tests/data/fuzz/$t/* >/dev/null 2>&1 || { echo "fuzz $t: a regression file fails"; status=1; }
  fi
  if build-fuzz/fuzz/fuzz_$t "${dirs[@]}" -max_total_time="$seconds" -rss_limit_mb=4096 -malloc_limit_mb=2048 \
      -artifact_prefix="$findings/" -print_final_stats=1 > "build-fuzz/$t.log" 2>&1; then
    echo "fuzz $t: ${seconds} s, $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' build-fuzz/$t.log | grep -o '[0-9]*$') runs, no finding"
  else
    echo "fuzz $t: FINDING, see build-fuzz/$t.log and $findings/"
    grep -m3 -E "ERROR|runtime error|==ERROR" "build-fuzz/$t.log" || true
    status=1
  fi
done
exit $status
