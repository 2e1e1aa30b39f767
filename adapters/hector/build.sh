#!/usr/bin/env bash
# Builds the Hector SLAM bridge (build/hector_bridge*.so) for one Python interpreter, from
# hector_slam's hector_slam_lib at its pinned commit, idempotently: the build lives in a cache
# outside the clone (adapters/common/originals.sh), keyed by the commit, this adapter's bridge
# sources and the interpreter; a cached build is only linked in. Needs pybind11-dev,
# libeigen3-dev, python3-dev, cmake and g++; without them it says so and exits 0.
#   build.sh [--mirror DIR] [PYTHON]     (DIR: a local mirror folder of the originals' tarballs)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ORIG_NAME=hector_slam
ORIG_REPO=https://github.com/tu-darmstadt-ros-pkg/hector_slam
ORIG_COMMIT=b7d19bfee3c2848d611e8da142445b896790d7fb
ORIG_SHA256=1940681e9826740536c533481af010e88a99c695cf3244f31375ed0e8fa23846
ORIG_FIRST_BUILD="about 1 min at nice 19 on 2 cores"
# shellcheck source=../common/originals.sh
. "$HERE/../common/originals.sh"
orig_build "$HERE" HECTOR_SRC "$@"
