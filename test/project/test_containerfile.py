"""The Containerfile against what it must agree with, without building it (a build takes tens of
minutes: scripts/container-proof.sh does that by hand): it installs through
scripts/setup-env.sh on a Debian 12 base that a build argument replaces, its default command is
the Makefile's benchmark command writing into the /results volume, ROS stays on loopback, the
README shows that command, and .dockerignore keeps the host's venv and results out of the image
but nothing the build needs."""

from __future__ import annotations

import fnmatch
import json
import re
import shlex
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) in order, continuation lines joined, comments dropped."""
    text = (REPO / "Containerfile").read_text()
    lines = [ln for ln in text.splitlines() if not ln.lstrip().startswith("#")]
    joined = re.sub(r"\\\n", " ", "\n".join(lines))
    out = []
    for line in joined.splitlines():
        if line.strip():
            word, _, rest = line.strip().partition(" ")
            out.append((word.upper(), " ".join(rest.split())))
    return out


def _one(name: str) -> str:
    found = [args for word, args in _instructions() if word == name]
    assert len(found) == 1, f"expected one {name}, found {found}"
    return found[0]


def _env() -> dict[str, str]:
    return dict(pair.split("=", 1) for pair in shlex.split(_one("ENV")))


def _makefile_benchmark() -> list[str]:
    """The recipe of `make benchmark`, the README's default benchmark."""
    text = (REPO / "Makefile").read_text()
    recipe = re.search(r"^benchmark:.*\n\t(.+)$", text, re.M)
    assert recipe, "Makefile: no benchmark recipe"
    return shlex.split(recipe.group(1))


def test_base_image_is_a_build_argument_defaulting_to_debian_12() -> None:
    steps = _instructions()
    assert steps[0] == ("ARG", "BASE_IMAGE=debian:12")
    assert steps[1] == ("FROM", "${BASE_IMAGE}")


def test_the_project_is_installed_by_setup_env_after_copying_the_repository() -> None:
    steps = _instructions()
    workdir = Path(_one("WORKDIR"))
    copy = steps.index(("COPY", f". {workdir}"))
    setups = [
        i
        for i, (word, args) in enumerate(steps)
        if word == "RUN" and args.startswith("./scripts/setup-env.sh")
    ]
    assert len(setups) == 1 and setups[0] > copy
    assert (REPO / "scripts" / "setup-env.sh").stat().st_mode & 0o111


def test_default_command_is_the_makefiles_benchmark_into_the_results_volume() -> None:
    command = json.loads(_one("CMD"))
    make = _makefile_benchmark()
    # The Makefile names the venv's console script; in the image that venv's bin is on PATH.
    assert make[0] == "$(VENV)/bin/slam-bench"
    venv_bin = Path(_one("WORKDIR")) / ".venv" / "bin"
    assert _env()["PATH"].split(":")[0] == str(venv_bin)
    expected = ["slam-bench"] + [("/results" if arg == "$(OUTPUT)" else arg) for arg in make[1:]]
    assert command == expected
    assert json.loads(_one("VOLUME")) == ["/results"]


def test_ros_discovery_stays_on_loopback_in_the_image() -> None:
    assert _env()["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_readme_runs_the_image_with_mounted_results_and_sequences() -> None:
    readme = (REPO / "README.md").read_text()
    runs = re.findall(r"^(?:podman|docker) run (?:.*\\\n)*.*", readme, re.M)
    assert any(re.search(r'-v "\$PWD/results:/results" slam-bench$', r) for r in runs), runs
    own = [r for r in runs if ":/data:ro" in r]
    assert own and "--output /results" in own[0]
    assert "podman build -t slam-bench ." in readme


def _ignored(path: str, patterns: list[str]) -> bool:
    """Whether the path or a folder above it matches one of the patterns (as .dockerignore
    reads the kinds this file uses: a path from the root, or `**/NAME` at any depth)."""
    parts = path.split("/")
    for prefix in ("/".join(parts[:i]) for i in range(1, len(parts) + 1)):
        for pattern in patterns:
            if pattern.startswith("**/"):
                if fnmatch.fnmatchcase(prefix.rsplit("/", 1)[-1], pattern[3:]):
                    return True
            elif fnmatch.fnmatchcase(prefix, pattern.lstrip("/")):
                return True
    return False


def test_dockerignore_keeps_venv_and_results_out_but_not_what_the_build_needs() -> None:
    lines = (REPO / ".dockerignore").read_text().splitlines()
    patterns = [ln.strip() for ln in lines if ln.strip() and not ln.startswith("#")]
    assert not any(p.startswith("!") for p in patterns)  # _ignored knows no exceptions
    for host_only in (
        ".venv/bin/python",
        "results/results.json",
        ".git",
        "slam_bench/__pycache__/x.pyc",
    ):
        assert _ignored(host_only, patterns), host_only
    needed = [
        "scripts/setup-env.sh",
        "scripts/build-tf2-msgs.sh",
        "setup.py",
        "setup.cfg",
        "package.xml",
        "config/default.yaml",
        "ros_interfaces/tf2_msgs/package.xml",
    ]
    needed += [p.name for p in REPO.glob("requirements*.txt")]
    needed += [str(p.relative_to(REPO)) for p in (REPO / "slam_bench").rglob("*.py")]
    assert not [p for p in needed if _ignored(p, patterns)]
