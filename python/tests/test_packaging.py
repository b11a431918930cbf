"""The installed package as the ecosystem expects it: the version from its one
home (CMakeLists.txt's project(VERSION)), the extension's type stubs and the
PEP 561 marker beside it."""
import importlib.metadata
import os
import re

import tetvr
from conftest import ROOT


def test_version_has_one_home():
    text = open(os.path.join(ROOT, "CMakeLists.txt")).read()
    cmake = re.search(r"project\(tetvr VERSION ([0-9.]+)", text).group(1)
    assert tetvr.__version__ == importlib.metadata.version("tetvr") == cmake


def test_stubs_ship_with_the_module():
    pkg = os.path.dirname(tetvr.__file__)
    stub = os.path.join(pkg, "_tetvr.pyi")
    assert os.path.exists(os.path.join(pkg, "py.typed")), "no py.typed marker in the installed package"
    assert os.path.exists(stub), "no _tetvr.pyi in the installed package"
    text = open(stub).read()
    for name in ("class Renderer", "def render(", "class Grid", "def set_scalars(", "class Surface"):
        assert name in text, f"{name} missing from the stubs"
