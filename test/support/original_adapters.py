"""What the tests of the original SLAMs' adapters (adapters/<name>/, built from the originals'
sources by their build.sh) share: where an adapter is, importing its bridge and node, and the
skip that applies only on a machine without the build tools (pybind11-dev, cmake, g++; there the
bridges cannot be built, everything else of slam_bench still runs). With the tools installed,
an unbuilt bridge is a failure, not a skip."""

from __future__ import annotations

import importlib
import shutil
import sys
from pathlib import Path
from types import ModuleType

import pytest

ADAPTERS = Path(__file__).resolve().parents[2] / "adapters"
PYBIND11_CMAKE = Path("/usr/lib/cmake/pybind11/pybind11Config.cmake")

needs_build_tools = pytest.mark.skipif(
    not (PYBIND11_CMAKE.is_file() and shutil.which("cmake") and shutil.which("g++")),
    reason="pybind11-dev, cmake or g++ is not installed: the adapters of the original SLAMs "
    "cannot be built here; scripts/setup-env.sh installs them",
)


def executable(adapter: str) -> Path:
    return ADAPTERS / adapter / f"{adapter}_slam"


def import_adapter(adapter: str, bridge: str, node: str) -> tuple[ModuleType, ModuleType]:
    """(bridge, node), imported from adapters/<adapter>/."""
    folder = ADAPTERS / adapter
    for p in (str(folder / "build"), str(folder)):
        if p not in sys.path:
            sys.path.insert(0, p)
    try:
        b = importlib.import_module(bridge)
    except ImportError as e:
        pytest.fail(
            f"the build tools are installed but {bridge} is not built ({e}): run "
            f"scripts/setup-env.sh or {folder}/build.sh"
        )
    return b, importlib.import_module(node)
