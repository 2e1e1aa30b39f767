"""What the tests of the original SLAMs' adapters (adapters/<name>/, built from the originals'
sources by their build.sh) share: where an adapter is, importing its bridge and node, and the
skip that applies only on a machine without the build tools (pybind11-dev, cmake, g++; there the
bridges cannot be built, everything else of slam_bench still runs), and for Cartographer without
the Debian packages of its dependencies. With them installed, an unbuilt bridge is a failure, not
a skip."""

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


# What adapters/cartographer/build.sh needs besides the build tools (Debian's packages of the
# library's dependencies; scripts/setup-env.sh installs them).
CARTOGRAPHER_DEPENDENCIES = (
    "/usr/include/ceres/ceres.h",
    "/usr/include/absl/base/config.h",
    "/usr/include/google/protobuf/message.h",
    "/usr/bin/protoc",
    "/usr/include/lua5.3/lua.h",
    "/usr/include/cairo/cairo.h",
    "/usr/include/boost/iostreams/filtering_stream.hpp",
    "/usr/include/gflags/gflags.h",
    "/usr/include/glog/logging.h",
    "/usr/include/gmock/gmock.h",
)
needs_cartographer_packages = pytest.mark.skipif(
    not all(Path(p).exists() for p in CARTOGRAPHER_DEPENDENCIES),
    reason="the Debian packages Cartographer is built against (libceres-dev libabsl-dev "
    "libprotobuf-dev protobuf-compiler liblua5.3-dev libcairo2-dev libboost-iostreams-dev "
    "libgflags-dev libgoogle-glog-dev libgmock-dev) are not installed: adapters/cartographer "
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
