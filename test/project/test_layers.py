"""The package layout of slam_bench/__init__.py, checked on every import statement.

Every module is parsed with `ast` (nothing is imported), so function-level imports count as
much as top-level ones: a lazy import is still a dependency.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import slam_bench

PACKAGE = Path(slam_bench.__file__).resolve().parent

FOUNDATION = {"errors", "protocol"}
# What each part may import of slam_bench (besides itself). Keep in step with __init__.py.
ALLOWED: dict[str, set[str]] = {
    "protocol": set(),
    "errors": set(),
    "core": FOUNDATION,
    "results": {"core"} | FOUNDATION,
    "datasets": {"core", "results"} | FOUNDATION,
    "slam": {"core"} | FOUNDATION,
    "metrics": {"core", "datasets", "results"} | FOUNDATION,
    "report": {"core", "datasets", "metrics", "results"} | FOUNDATION,
    "compare": {"core", "report", "results"} | FOUNDATION,
    "nodes": {"core", "datasets", "metrics", "slam", "results"} | FOUNDATION,
    "orchestration": {"core", "datasets", "metrics", "report", "results"} | FOUNDATION,
    "service": {"core", "datasets", "report", "results", "orchestration"} | FOUNDATION,
    "cli": {
        "core",
        "datasets",
        "metrics",
        "report",
        "results",
        "orchestration",
        "slam",
        "compare",
        "service",
    }
    | FOUNDATION,
    "__main__": {"cli"},
}
# The exceptions, each for a reason: `slam-bench monitor` runs the monitor node, and the monitor
# node reads the registry of running benchmarks that the orchestrator writes (a ROS-free file
# format both sides must agree on); the orchestrator's built-in commands read the registry of
# built-in SLAMs (names and capabilities only: it imports no SLAM core).
ALLOWED_MODULES = {
    ("cli/monitor_cmd.py", "nodes.monitor"),
    ("nodes/monitor.py", "orchestration.live_registry"),
    ("orchestration/builtins.py", "slam.registry"),
}
# ROS client library and message packages: only nodes/ may import them.
ROS_PACKAGES = {
    "rclpy",
    "std_msgs",
    "nav_msgs",
    "sensor_msgs",
    "geometry_msgs",
    "rosgraph_msgs",
    "tf2_msgs",
    "builtin_interfaces",
}


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _part(path: Path) -> str:
    rel = path.relative_to(PACKAGE).parts
    return rel[0] if len(rel) > 1 else rel[0].removesuffix(".py")


def _imports(path: Path, package: str | None = None) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in the file, at any depth; relative imports
    are resolved against `package` (by default the file's own package)."""
    out: list[tuple[int, str]] = []
    if package is None:
        package = ".".join(("slam_bench", *path.relative_to(PACKAGE).parent.parts))
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{parent}.{base}" if base else parent
            out.append((node.lineno, base))
            if base == "slam_bench":  # `from slam_bench import protocol`
                out += [(node.lineno, f"slam_bench.{a.name}") for a in node.names]
    return out


def _violations() -> list[str]:
    found = []
    for path in _modules():
        found += _file_violations(path, _part(path), path.relative_to(PACKAGE).as_posix())
    return found


def _file_violations(path: Path, part: str, rel: str, package: str | None = None) -> list[str]:
    found = []
    for line, name in _imports(path, package):
        top = name.split(".")[0]
        if top in ROS_PACKAGES and part != "nodes":
            found.append(f"{rel}:{line}: imports {name} (ROS only in nodes/)")
        if top != "slam_bench" or name == "slam_bench":
            continue
        target = name.split(".")[1]
        if target == part or target == "__version__":
            continue
        inner = name.removeprefix("slam_bench.")
        if (rel, inner) in ALLOWED_MODULES:
            continue
        if target not in ALLOWED.get(part, set()):
            found.append(f"{rel}:{line}: {part} imports {name}")
    return found


def test_every_part_of_the_package_has_a_rule() -> None:
    parts = {_part(p) for p in _modules()} - {"__init__"}
    assert parts <= set(ALLOWED), f"no layer rule for {sorted(parts - set(ALLOWED))}"


def test_imports_follow_the_layers() -> None:
    assert _violations() == []


def test_the_checker_sees_function_level_and_relative_imports(tmp_path: Path) -> None:
    """A lazy import inside a function and a relative import are found and judged like any
    other (the package itself has no relative imports, so only this test runs that branch)."""
    module = tmp_path / "lazy.py"
    module.write_text(
        "def f():\n"
        "    from ..orchestration import run\n"
        "    from . import sibling\n"
        "    from .. import protocol\n"
        "    import rclpy\n"
    )
    names = [name for _, name in _imports(module, package="slam_bench.slam")]
    assert names == [
        "slam_bench.orchestration",
        "slam_bench.slam",
        "slam_bench",
        "slam_bench.protocol",
        "rclpy",
    ]
    found = _file_violations(module, "slam", "slam/lazy.py", package="slam_bench.slam")
    assert found == [
        "slam/lazy.py:2: slam imports slam_bench.orchestration",
        "slam/lazy.py:5: imports rclpy (ROS only in nodes/)",
    ]


def test_the_layer_rules_are_the_ones_documented() -> None:
    """Each part named in the package docstring lists exactly what ALLOWED allows."""
    doc = slam_bench.__doc__ or ""
    for part, allowed in ALLOWED.items():
        if part in FOUNDATION or part == "__main__":
            continue
        entry = re.search(rf"^- {part}/(.*?)(?=^- |\Z)", doc, re.M | re.S)
        assert entry, f"{part}/ is not described in slam_bench/__init__.py"
        named = set(
            re.findall(
                r"\b(core|datasets|metrics|report|results|slam|orchestration|"
                r"nodes|errors|protocol)\b",
                entry.group(1).split(":")[-1],
            )
        )
        if part == "cli":
            continue  # "everything above" + the monitor exception, checked by the walk
        assert named == allowed, f"{part}/: docstring says {sorted(named)}, rule {sorted(allowed)}"


@pytest.mark.parametrize("text", [Path("package.xml")])
def test_one_version(text: Path) -> None:
    """__version__ is the version; package.xml (for ament) must repeat it, not drift."""
    repo = PACKAGE.parent
    xml = (repo / text).read_text()
    assert f"<version>{slam_bench.__version__}</version>" in xml
