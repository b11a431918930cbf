#!/usr/bin/env bash
# Installs the Debian packages tetvr needs, only those that are missing.
# Used by `make deps` (and so by `make demo` / `make test`) and by .ci/run.
set -euo pipefail
pkgs=(cmake ninja-build pkg-config g++ make
      libopenmpi-dev openmpi-bin
      libpng-dev zlib1g-dev libdeflate-dev libssl-dev nlohmann-json3-dev libcli11-dev libpugixml-dev
      libgtest-dev libbenchmark-dev python3 python3-dev python3-venv python3-matplotlib
      chromium)  # chromium: the viewer's browser tests (Playwright drives Debian's build)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "install-deps: installing ${missing[*]}" >&2
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get install -y --no-install-recommends "${missing[@]}"; then
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
