#!/usr/bin/env bash
# The Python package, as a user installs it: a fresh virtual environment
# (build/pyenv), `pip install .` from the repository (scikit-build-core and
# nanobind from PyPI), then pytest (python/tests: the CLI's --raw bit for
# bit, numpy, meshio, PyVista, errors, the GIL, Ctrl-C) and the mpi4py test
# under mpiexec -n 3; the viewer (tetvr view) in Debian's headless Chromium
# driven by Playwright (its screenshots in build/test-output/viewer/). Run by
# `make test`.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
venv=${VENV:-build/pyenv}
py=${PYTHON:-python3}
[ -x "$venv/bin/python" ] || "$py" -m venv "$venv"
pip=("$venv/bin/pip" install -q --disable-pip-version-check)
"${pip[@]}" numpy pytest meshio pyvista matplotlib aiohttp pillow playwright hypothesis
# mpi4py built against this machine's Open MPI (the library tetvr links).
"$venv/bin/python" -c "import mpi4py" 2>/dev/null || "${pip[@]}" --no-binary mpi4py mpi4py
"${pip[@]}" .
TETVR_CLI=$PWD/build/tetvr "$venv/bin/python" -m pytest -q python/tests
# tetvr view --help (the Python viewer) against docs/cli.md, with the other subcommands.
TETVR_PYTHON=$PWD/$venv/bin/python ./scripts/check-cli-docs.sh build/tetvr docs/cli.md
mpiexec -n 3 "$venv/bin/python" python/tests/mpi_check.py
post=../shared/data/oxygen_post_tet/post_tet.vtk
if [ -f "$post" ]; then
  "$venv/bin/python" examples/python/render_views.py "$post" --size 200 --out build/post_views.png
fi
echo "python: the package installed and passed"
