#!/usr/bin/env bash
# Builds the GMapping bridge (build/gmapping_bridge*.so) for one Python
# interpreter, from openslam_gmapping at its pinned commit, idempotently: the build lives in
# a cache outside the clone (adapters/common/originals.sh), keyed by the commit, this adapter's
# bridge sources and the interpreter; a cached build is only linked in. Needs pybind11-dev,
# python3-dev, cmake and g++; without them it says so and exits 0 (slam_bench runs without it).
#   build.sh [--mirror DIR] [PYTHON]     (DIR: a local mirror folder of the originals' tarballs)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ORIG_NAME=openslam_gmapping
ORIG_REPO=https://github.com/ros-perception/openslam_gmapping
ORIG_COMMIT=5105476edb125bd3e05df3583b5817c486238dec
ORIG_SHA256=ea401c70c09dc60f8bbe1370396933c0993f886057e45757cf7d1484c47a6466
ORIG_FIRST_BUILD="about 1 min at nice 19 on 2 cores"
# shellcheck source=../common/originals.sh
. "$HERE/../common/originals.sh"
orig_build "$HERE" GMAPPING_SRC "$@"
