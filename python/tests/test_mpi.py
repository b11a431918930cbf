"""The mpi4py checks (mpi_check.py, mpi_agree.py) under `mpiexec -n 3`, each
under a timeout (a hang fails). Skipped, saying why, where the build has no
MPI or mpi4py / mpiexec are missing (the rest of the package still works)."""
import os
import shutil
import subprocess
import sys

import pytest

from conftest import find_post
from tetvr import _tetvr

HERE = os.path.dirname(os.path.abspath(__file__))


def mpi_ready():
    if not _tetvr.mpi:
        return "this build of tetvr has no MPI (built without MPI)"
    try:
        import mpi4py  # noqa: F401
    except ImportError:
        return "mpi4py is not installed"
    if shutil.which("mpiexec") is None:
        return "mpiexec is not on PATH"
    if find_post() is None:
        return "post.vtk not found"
    return None


@pytest.mark.parametrize("script,ok", [("mpi_check.py", "mpi_check: all passed"), ("mpi_agree.py", "mpi_agree: all passed")])
def test_mpi4py(script, ok):
    why = mpi_ready()
    if why:
        pytest.skip(f"mpi4py checks skipped: {why}")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    try:
        p = subprocess.run(["mpiexec", "-n", "3", sys.executable, os.path.join(HERE, script)], env=env,
                           capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"{script} under mpiexec -n 3 did not finish in 300 s (a hang):\n{e.stdout}\n{e.stderr}")
    assert p.returncode == 0 and ok in p.stdout, f"{script}: exit {p.returncode}\n{p.stdout}\n{p.stderr[-3000:]}"
