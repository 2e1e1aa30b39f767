"""ament_python package: `colcon build` puts the executables in lib/slam_bench (for `ros2 run`);
`pip install` puts the same entry points in the environment's bin/."""

import re
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "slam_bench"
NODE_EXECUTABLES = {
    "orchestrate": "slam_bench.cli.main:orchestrate_main",
    "harness": "slam_bench.nodes.harness:main",
    "player": "slam_bench.nodes.player:main",
    "recorder": "slam_bench.nodes.recorder:main",
    "evaluator": "slam_bench.nodes.evaluator:main",
    "monitor": "slam_bench.cli.main:monitor_main",
}


def _builtin_slams() -> list[str]:
    """The built-in SLAMs' names from slam/registry.py, read as text (setup imports nothing
    of the package): each gets a console script of its name, the one parameterised node."""
    text = Path(__file__).with_name(PACKAGE).joinpath("slam", "registry.py").read_text()
    return re.findall(r'BuiltinSlam\(\s*"(\w+)"', text)


NODE_EXECUTABLES.update(dict.fromkeys(_builtin_slams(), "slam_bench.nodes.slam_node:main"))


def _version() -> str:
    """The one version, slam_bench.__version__ (package.xml repeats it for ament; a test
    checks they agree), read as text so setup needs none of the runtime dependencies."""
    text = Path(__file__).with_name(PACKAGE).joinpath("__init__.py").read_text()
    return re.search(r'^__version__ = "([^"]+)"', text, re.M).group(1)


def _requirements() -> list[str]:
    lines = Path(__file__).with_name("requirements.txt").read_text().splitlines()
    return [line for line in lines if line.strip() and not line.startswith("#")]


setup(
    name=PACKAGE,
    version=_version(),
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={
        PACKAGE: ["data/*", "report/assets/*", "service/templates/*", "service/static/*"]
    },
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", [str(p) for p in sorted(Path("config").glob("*.yaml"))]),
    ],
    install_requires=_requirements(),
    zip_safe=False,
    python_requires=">=3.10",
    entry_points={
        "console_scripts": ["slam-bench = slam_bench.cli.main:main"]
        + [f"{name} = {target}" for name, target in NODE_EXECUTABLES.items()],
    },
)
