#!/usr/bin/env bash
# Installs the Debian packages a target needs, and only those (only the ones
# missing), saying which. Used by the Makefile's targets and by .ci/run.
#   scripts/install-deps.sh [TARGET...]   (default: build)
# Targets:
#   build  the library, the CLI and the tests' C++ (a C++20 compiler, CMake,
#          Ninja, libpng, zlib, libdeflate, OpenSSL (base64), nlohmann-json, CLI11, pugixml, Assimp (.stl, .obj), GoogleTest,
#          Python 3 for the meshes the build derives from data/); with Open
#          MPI unless NOMPI=1 (cmake -DTETVR_MPI=OFF)
#   demo   build (make demo renders with the CLI; Python 3 converts the Blunt Fin)
#   plot   build + matplotlib (tetvr plot)
#   test   build + plot + what the Python package and its tests need (python3-dev,
#          venv) + chromium (the viewer's browser tests: Playwright drives Debian's build)
#          + ccache (the sdist's build reuses the objects of `pip install .`)
#          + Mesa's EGL (tetvr.pyvista's tests: VTK renders off screen, no display, no GPU)
#   bench  build + python3-venv (bench/python_overhead.sh)
# (make fuzz installs clang and its fuzzer runtime itself: scripts/fuzz.sh.)
set -euo pipefail
[ $# -eq 0 ] && set -- build
pkgs=()
add() { pkgs+=("$@"); }
build() {
  add cmake ninja-build pkg-config g++ make libpng-dev zlib1g-dev libdeflate-dev libssl-dev nlohmann-json3-dev libcli11-dev libpugixml-dev libassimp-dev \
      libgtest-dev python3
  [ "${NOMPI:-0}" = 1 ] || add libopenmpi-dev openmpi-bin
}
for target in "$@"; do
  case $target in
    build | demo) build ;;
    plot) build; add python3-matplotlib ;;
    test) build; add python3-matplotlib python3-dev python3-venv chromium ccache libegl1 libegl-mesa0 libgl1-mesa-dri ;;
    bench) build; add python3-dev python3-venv ;;
    *) echo "install-deps: unknown target '$target' (build, demo, plot, test, bench)" >&2; exit 2 ;;
  esac
done
# Unique, in order.
mapfile -t pkgs < <(printf '%s\n' "${pkgs[@]}" | awk '!seen[$0]++')
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps ($*): all ${#pkgs[@]} packages already installed" >&2
  exit 0
fi
echo "install-deps ($*): installing ${missing[*]} (apt-get, with no recommended extras)" >&2
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get install -y --no-install-recommends "${missing[@]}"; then
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
echo "install-deps ($*): installed ${missing[*]}" >&2
