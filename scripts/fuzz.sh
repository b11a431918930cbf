#!/usr/bin/env bash
# libFuzzer on every reader and parser (ASan + UBSan): builds build-fuzz with
# clang, makes seed corpora (fuzz/seeds plus small files written by the CLI),
# (the pvtu and pvd targets read an index and the files it lists, packed in
# one input: fuzz/multi_file_input.hpp; fuzz/<target>.dict holds their XML
# words), replays every regression file in tests/data/fuzz/<target>/ (each once
# crashed a reader; it must not any more), then fuzzes each target for
# SECONDS_PER_TARGET wall seconds (default 20; `make fuzz-smoke` runs 10), or,
# with CPU_SECONDS_PER_TARGET set, until the harness has used that much CPU
# time (`make fuzz` runs 1800: the 30 CPU-minutes of #15, whatever else the
# machine is doing; `nice` it to fuzz in the background).
# Findings land in build-fuzz/findings/<target>/; a finding fails the run.
#   scripts/fuzz.sh [target ...]        (targets: vtk vtu off pvtu pvd camera tf npy plot3d)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${SECONDS_PER_TARGET:-20}
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(vtk vtu off pvtu pvd camera tf npy plot3d)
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
  # The pvtu and pvd targets take an index and its files in one input, cut
  # at lines "#FILE#" (fuzz/multi_file_input.hpp).
  mkdir -p "$seeds/pvd"
  { sed 's/wing_\([0-9]\)\.vtu/p\1.vtu/' "$seeds/pvtu/wing.pvtu"
    for i in 0 1; do printf '\n#FILE#\n'; cat "$seeds/vtu/wing_$i.vtu"; done; } > "$seeds/pvtu/wing.set"
  rm "$seeds/pvtu/wing.pvtu"
  { printf '<?xml version="1.0"?>\n<VTKFile type="Collection"><Collection>\n<DataSet timestep="1" file="w.pvtu"/>\n<DataSet timestep="0" file="w.pvtu"/>\n</Collection></VTKFile>\n#FILE#\nname:w.pvtu\n'
    cat "$seeds/pvtu/wing.set"; } > "$seeds/pvd/wing.set"
  build/tetvr render "$seeds/vtu/wing.vtu" --size 4x3 --out '' --no-table --raw "$seeds/npy/img.npy" 2>/dev/null
  cp tests/data/*.vtu "$seeds/vtu/" 2>/dev/null || true
fi
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# The harnesses hand each input to the readers as a file: on tmpfs where
# there is one (on disk, writing them costs the fuzzers half their time).
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
# One harness run. With a CPU budget the fuzzer runs without a wall limit and
# gets SIGINT (libFuzzer then prints its final stats and exits 0) once its
# user + system time, read from /proc, reaches the budget; libFuzzer exits 72
# when interrupted.
run_target() {
  local t=$1; shift
  local flags=(-rss_limit_mb=4096 -malloc_limit_mb=2048 -artifact_prefix="build-fuzz/findings/$t/" -print_final_stats=1)
  [ -f "fuzz/$t.dict" ] && flags+=(-dict="fuzz/$t.dict")
  if [ -z "${CPU_SECONDS_PER_TARGET:-}" ]; then
    build-fuzz/fuzz/fuzz_$t "$@" -max_total_time="$seconds" "${flags[@]}" > "build-fuzz/$t.log" 2>&1
    return
  fi
  build-fuzz/fuzz/fuzz_$t "$@" "${flags[@]}" > "build-fuzz/$t.log" 2>&1 &
  local pid=$! tick interrupted=0 rc=0
  tick=$(getconf CLK_TCK)
  while kill -0 "$pid" 2>/dev/null; do
    local used
    used=$(awk -v k="$tick" '{ sub(/^.*\) /, ""); print int(($12 + $13) / k) }' "/proc/$pid/stat" 2>/dev/null || echo 0)
    echo "$used" > "build-fuzz/$t.cpu"
    if [ "$used" -ge "$CPU_SECONDS_PER_TARGET" ]; then kill -INT "$pid" 2>/dev/null; interrupted=1; fi
    sleep 5
  done
  wait "$pid" || rc=$?
  [ "$interrupted" = 1 ] && [ "$rc" = 72 ] && rc=0
  return "$rc"
}
cpu_seconds_of_log() {
  if [ -n "${CPU_SECONDS_PER_TARGET:-}" ]; then echo "$(cat "build-fuzz/$1.cpu") CPU s"; else echo "$seconds s"; fi
}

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
  if run_target "$t" "${dirs[@]}"; then
    echo "fuzz $t: $(cpu_seconds_of_log "$t"), $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' build-fuzz/$t.log | grep -o '[0-9]*$') runs, no finding"
  else
    echo "fuzz $t: FINDING, see build-fuzz/$t.log and $findings/"
    grep -m3 -E "ERROR|runtime error|==ERROR" "build-fuzz/$t.log" || true
    status=1
  fi
done
exit $status
