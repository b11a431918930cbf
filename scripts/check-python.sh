#!/usr/bin/env bash
# The Python package, as a user installs it: a fresh virtual environment
# (build/pyenv), `pip install .` from the repository (scikit-build-core and
# nanobind from PyPI), then pytest (python/tests: the CLI's --raw bit for
# bit, numpy arrays of every layout, meshio, PyVista, errors, the GIL,
# Ctrl-C, threads, and the mpi4py checks under mpiexec -n 3, skipped with the
# reason in the summary where there is no MPI); the viewer (tetvr view) in
# Debian's headless Chromium driven by Playwright (its screenshots in
# build/test-output/viewer/). Then the sdist: `python -m build --sdist`,
# installed in a second fresh environment (build/sdistenv), its stubs and
# version checked and the README's Python example run from it. Run by
# `make test`; TETVR_SDIST_CHECK=0 skips the sdist part.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
# ccache where there is one (CMake takes the launcher from the environment),
# with paths relative to the repository: the sdist, unpacked under
# build/sdist-tmp, then compiles the same relative paths with the same flags
# as `pip install .` and takes its objects from the cache.
if command -v ccache >/dev/null; then export CMAKE_CXX_COMPILER_LAUNCHER=ccache CCACHE_BASEDIR=$PWD; fi
venv=${VENV:-build/pyenv}
py=${PYTHON:-python3}
[ -x "$venv/bin/python" ] || "$py" -m venv "$venv"
pip=("$venv/bin/pip" install -q --disable-pip-version-check)
"${pip[@]}" numpy pytest meshio pyvista matplotlib aiohttp pillow playwright build hypothesis
# mpi4py built against this machine's Open MPI (the library tetvr links);
# without MPI the extension builds without it and the mpi4py checks skip.
if command -v mpicc >/dev/null; then
  "$venv/bin/python" -c "import mpi4py" 2>/dev/null || "${pip[@]}" --no-binary mpi4py mpi4py
else
  echo "python: no MPI on this machine: the package builds without it, the mpi4py checks are skipped"
fi
"${pip[@]}" .
TETVR_CLI=$PWD/build/tetvr "$venv/bin/python" -m pytest -q -rs python/tests
# tetvr view --help (the Python viewer) against docs/cli.md, with the other subcommands.
TETVR_PYTHON=$PWD/$venv/bin/python ./scripts/check-cli-docs.sh build/tetvr docs/cli.md
post=build/data/oxygen_post_tet/post_tet.vtk
if [ -f "$post" ]; then
  "$venv/bin/python" examples/python/render_views.py "$post" --size 200 --out build/post_views.png
fi

if [ "${TETVR_SDIST_CHECK:-1}" != 0 ]; then
  rm -rf build/dist
  "$venv/bin/python" -m build --sdist --outdir build/dist . >/dev/null
  sdist=$(ls build/dist/tetvr-*.tar.gz)
  sdistenv=build/sdistenv
  rm -rf "$sdistenv" build/sdist-tmp && "$py" -m venv "$sdistenv" && mkdir -p build/sdist-tmp
  # pip unpacks the sdist under TMPDIR: inside the repository (CCACHE_BASEDIR).
  TMPDIR=$PWD/build/sdist-tmp \
    "$sdistenv/bin/pip" install -q --disable-pip-version-check "$sdist"
  (cd build && "$OLDPWD/$sdistenv/bin/python" - "$OLDPWD" <<'PY'
import importlib.metadata, os, re, sys
import tetvr
root = sys.argv[1]
pkg = os.path.dirname(tetvr.__file__)
assert not pkg.startswith(os.path.join(root, "python")), f"tetvr imported from the source tree: {pkg}"
for f in ("_tetvr.pyi", "py.typed"):
    assert os.path.exists(os.path.join(pkg, f)), f"the wheel from the sdist lacks {f}"
cmake = re.search(r"project\(tetvr VERSION ([0-9.]+)", open(os.path.join(root, "CMakeLists.txt")).read()).group(1)
assert tetvr.__version__ == importlib.metadata.version("tetvr") == cmake, (tetvr.__version__, cmake)
# The README's Python example, its relative paths taken from the repository root.
readme = open(os.path.join(root, "README.md")).read()
code = next(b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "import tetvr" in b)
code = re.sub(r'"([^"]+)"', lambda m: repr(os.path.join(root, m.group(1)))
              if os.path.exists(os.path.join(root, m.group(1))) else m.group(0), code)
print("python: the README example from the sdist:")
exec(compile(code, "README.md", "exec"), {})
print(f"python: the sdist {tetvr.__version__} installed in a fresh venv, stubs and version checked")
PY
  )
fi
echo "python: the package installed and passed"
