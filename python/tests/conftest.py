"""Shared fixtures: where the CLI and the data are, and a CLI render to compare with."""
import os
import subprocess

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.environ.get("TETVR_CLI", os.path.join(ROOT, "build", "tetvr"))
# The datasets kept in the repository, and the meshes the C++ build derives
# from them (tests/CMakeLists.txt: tetvr_derived_data).
DATA = os.path.join(ROOT, "data")
DERIVED = os.environ.get("TETVR_DERIVED_DATA", os.path.join(os.path.dirname(CLI), "data"))


@pytest.fixture(scope="session")
def post_path():
    p = os.path.join(DATA, "vtk_post_small", "post.vtk")
    if not os.path.exists(p):
        pytest.fail(f"{p}: missing from the repository")
    return p


@pytest.fixture(scope="session")
def cli():
    if not os.path.exists(CLI):
        pytest.skip(f"{CLI}: build the CLI first (make)")

    def run(args, tmp):
        out = os.path.join(tmp, "cli.npy")
        subprocess.run([CLI, "render", *args, "--raw", out, "--out", "", "--no-table"], check=True,
                       stderr=subprocess.DEVNULL)
        return np.load(out)

    return run


def find_post():
    """post.vtk (legacy binary VTK, so big-endian through meshio) for the scripts run under mpiexec: the
    repository's data/ first, then the shared data; None if neither has it."""
    for p in (os.path.join(ROOT, "data", "vtk_post_small", "post.vtk"), os.path.join(DATA, "vtk_post_small", "post.vtk")):
        if os.path.exists(p):
            return p
    return None
