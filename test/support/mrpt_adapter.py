"""What the MRPT adapter's tests share: where the adapter is, and the skip that applies only on a
machine without MRPT's Debian packages (there the bridge cannot be built; everything else of
slam_bench still runs). With MRPT installed, an unbuilt bridge is a failure, not a skip."""

from __future__ import annotations

import glob
import importlib
import sys
from pathlib import Path
from types import ModuleType

import pytest

ADAPTER = Path(__file__).resolve().parents[2] / "adapters" / "mrpt"
EXECUTABLE = ADAPTER / "mrpt_slam"
MRPT_CMAKE = "/usr/lib/*/cmake/mrpt-slam/mrpt-slam-config.cmake"

needs_mrpt = pytest.mark.skipif(
    not glob.glob(MRPT_CMAKE),
    reason="MRPT 2.5 is not installed (Debian libmrpt-slam-dev, libmrpt-graphslam-dev, "
    "mrpt-common): the MRPT adapter cannot be built here; scripts/setup-env.sh installs it",
)


def import_adapter() -> tuple[ModuleType, ModuleType]:
    """(mrpt_bridge, mrpt_slam_node), imported from the adapter's folder."""
    for p in (str(ADAPTER / "build"), str(ADAPTER)):
        if p not in sys.path:
            sys.path.insert(0, p)
    try:
        bridge = importlib.import_module("mrpt_bridge")
    except ImportError as e:
        pytest.fail(
            f"MRPT is installed but the bridge is not built ({e}): run "
            f"scripts/setup-env.sh or {ADAPTER}/build.sh"
        )
    return bridge, importlib.import_module("mrpt_slam_node")
