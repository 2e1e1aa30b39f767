"""The package builds with colcon (ament_python) and its executables land where `ros2 run`
looks for them: <install>/slam_bench/lib/slam_bench/<exe>. Built from a copy, so the source
tree is never touched; run from the sourced install, so nothing comes from the source tree."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.e2e

REPO = Path(__file__).resolve().parents[2]
PACKAGE_FILES = (
    "package.xml",
    "setup.py",
    "setup.cfg",
    "requirements.txt",
    "resource",
    "config",
    "slam_bench",
)


def _colcon() -> list[str]:
    exe = Path(sys.executable).with_name("colcon")
    if exe.is_file():
        return [str(exe)]
    if shutil.which("colcon"):
        return ["colcon"]
    pytest.skip("colcon is not installed")


@pytest.fixture(scope="module")
def install(tmp_path_factory: pytest.TempPathFactory) -> Path:
    ws = tmp_path_factory.mktemp("colcon_ws")
    src = ws / "src" / "slam_bench"
    src.mkdir(parents=True)
    for name in PACKAGE_FILES:
        path = REPO / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        elif path.exists():
            shutil.copy2(path, src / name)
    proc = subprocess.run(
        [
            *_colcon(),
            "build",
            "--base-paths",
            str(ws / "src"),
            "--build-base",
            str(ws / "build"),
            "--install-base",
            str(ws / "install"),
        ],
        cwd=ws,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return ws / "install"


def _run_installed(install: Path, exe: str, *args: str) -> subprocess.CompletedProcess:
    path = install / "slam_bench" / "lib" / "slam_bench" / exe
    assert path.is_file() and os.access(path, os.X_OK), f"{path} missing or not executable"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    script = f'. "{install / "setup.sh"}" && exec "{path}" "$@"'
    return subprocess.run(
        ["bash", "-c", script, exe, *args],
        cwd=install.parent,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_ament_index_and_package_xml_installed(install: Path) -> None:
    share = install / "slam_bench" / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "slam_bench").is_file()
    assert (share / "slam_bench" / "package.xml").is_file()


@pytest.mark.parametrize("exe", ["player", "recorder", "evaluator"])
def test_node_executables_start(install: Path, exe: str) -> None:
    proc = _run_installed(install, exe, "--help")
    assert proc.returncode == 0, proc.stderr[-1500:]
    assert "usage:" in proc.stdout


def test_orchestrate_entry_point(install: Path) -> None:
    proc = _run_installed(install, "orchestrate", "--help")
    assert proc.returncode == 0, proc.stderr[-1500:]
    assert "usage:" in proc.stdout and "orchestrate" in proc.stdout
