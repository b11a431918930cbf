#!/usr/bin/env bash
# Creates bench/.venv with the vtk wheel (PyPI) and Mesa's EGL (Debian), then
# runs bench/compare_vtk.py with the given options (see --help).
set -euo pipefail
cd "$(dirname "$0")/.."
pkgs=(libegl-mesa0 libgl1-mesa-dri libegl1 python3-venv)
missing=()
for p in "${pkgs[@]}"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then apt-get install -y --no-install-recommends "${missing[@]}" || { apt-get update; apt-get install -y --no-install-recommends "${missing[@]}"; }; fi
[ -x bench/.venv/bin/python ] || python3 -m venv bench/.venv
bench/.venv/bin/python -c "import vtk, numpy" 2>/dev/null || bench/.venv/bin/pip install -q vtk numpy
[ -x build/bench/tetvr_reference_render ] || make build
export VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow
exec bench/.venv/bin/python bench/compare_vtk.py "$@"
