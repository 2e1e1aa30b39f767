#!/usr/bin/env bash
# Builds the slam-constructor bridge (build/slam_constructor_bridge*.so) for one Python
# interpreter, from OSLL slam-constructor at its pinned commit, idempotently: the build lives in
# a cache outside the clone (adapters/common/originals.sh), keyed by the commit, this adapter's
# bridge sources and the interpreter; a cached build is only linked in. Needs pybind11-dev,
# python3-dev, cmake and g++; without them it says so and exits 0 (slam_bench runs without it).
#   build.sh [--mirror DIR] [PYTHON]     (DIR: a local mirror folder of the originals' tarballs)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ORIG_NAME=slam-constructor
ORIG_REPO=https://github.com/OSLL/slam-constructor
ORIG_COMMIT=d70196c00609ee35e808cc066d700c1c5e2e81b7
ORIG_SHA256=d1bd49856198ed8596d491f446e9b0b630ccbd71e5605916f3cd0997d01dda0d
ORIG_FIRST_BUILD="about 45 s at nice 19 on 2 cores"
# shellcheck source=../common/originals.sh
. "$HERE/../common/originals.sh"
orig_build "$HERE" SLAM_CONSTRUCTOR_SRC "$@"
