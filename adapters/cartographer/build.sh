#!/usr/bin/env bash
# Builds the Cartographer bridge (build/cartographer_bridge*.so) for one Python interpreter, from
# Google Cartographer (the C++ library) at its pinned commit, idempotently, in two cached steps
# outside the clone (adapters/common/originals.sh):
#   1. the library itself, `libcartographer.a` and its generated protobuf headers, with its own
#      CMakeLists (only its target `cartographer`: no tests, no tools), keyed by the commit, the
#      compiler and the versions of the Debian packages it is built against; the long step
#      (about 10-15 min at nice 19 on 2 cores);
#   2. the bridge on it (src/bridge.cpp), keyed by step 1's key, this folder's CMakeLists.txt and
#      src/, and the interpreter (about 1-2 min).
# Needs Debian's libceres-dev libabsl-dev libprotobuf-dev protobuf-compiler liblua5.3-dev
# libcairo2-dev libboost-iostreams-dev libeigen3-dev libgflags-dev libgoogle-glog-dev
# libgmock-dev (the library's CMakeLists requires GMock even when its tests are not built),
# pybind11-dev, python3-dev, cmake, g++; without them it says which are missing and exits 0.
#   build.sh [--mirror DIR] [PYTHON]     (DIR: a local mirror folder of the originals' tarballs)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ORIG_NAME=cartographer
ORIG_REPO=https://github.com/cartographer-project/cartographer
ORIG_COMMIT=877157a0d91788a7700221d87232d412cb3c1ef4
ORIG_SHA256=c2d4b12fee9a62f6e91fcf48df87ede1e12ebf4d2adcfd5153116cf9a78666cc
ORIG_FIRST_BUILD="about 1-2 min for the bridge"
# The Debian packages the library is built against (their versions are part of step 1's key).
CARTO_DEBS="libceres-dev libabsl-dev libprotobuf-dev protobuf-compiler liblua5.3-dev libcairo2-dev
libboost-iostreams-dev libeigen3-dev libgflags-dev libgoogle-glog-dev libgmock-dev"
# shellcheck source=../common/originals.sh
. "$HERE/../common/originals.sh"
orig_parse_args "$@"

# shellcheck disable=SC2086
if ! command -v dpkg-query >/dev/null || ! dpkg-query -W $CARTO_DEBS >/dev/null 2>&1; then
  missing=""
  for p in $CARTO_DEBS; do
    dpkg-query -W -f '${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing="$missing $p"
  done
  orig_log "Debian packages not installed:$missing: the library is not built"
  exit 0
fi
if ! command -v cmake >/dev/null || ! command -v g++ >/dev/null; then
  orig_log "cmake or g++ not installed: the library is not built"
  exit 0
fi

orig_source
LIB_ARGS=(-DCMAKE_BUILD_TYPE=Release -DBUILD_GRPC=OFF -DBUILD_PROMETHEUS=OFF)
# shellcheck disable=SC2086
LIB_KEY="$( { echo "$ORIG_COMMIT"; echo "${LIB_ARGS[*]}"; g++ --version | head -1
  dpkg-query -W -f '${Package} ${Version}\n' $CARTO_DEBS; } | sha256sum | cut -d' ' -f1)"
LIB="$ORIG_CACHE/build/cartographer-lib-$LIB_KEY"
if [ -f "$LIB/.complete" ]; then
  orig_log "cached library ($LIB)"
else
  for d in "$ORIG_CACHE/build/cartographer-lib-"*; do  # earlier builds that did not finish
    [ -d "$d" ] && [ ! -f "$d/.complete" ] && rm -rf "$d"
  done
  mkdir -p "$LIB"
  orig_log "building the library (first build about 10-15 min at nice 19 on 2 cores; log in $LIB)"
  start=$(date +%s)
  nice -n 19 cmake -S "$ORIG_SRC" -B "$LIB/cmake" "${LIB_ARGS[@]}" >"$LIB/cmake.log" 2>&1 \
    || { orig_log "the library's cmake failed, see $LIB/cmake.log"; exit 1; }
  nice -n 19 cmake --build "$LIB/cmake" --target cartographer -j 2 >"$LIB/build.log" 2>&1 \
    || { orig_log "the library's build failed, see $LIB/build.log"; exit 1; }
  touch "$LIB/.complete"
  orig_log "library built in $(( $(date +%s) - start )) s"
fi

ORIG_KEY_EXTRA="$LIB_KEY"
ORIG_CMAKE_ARGS=(-DCARTOGRAPHER_BUILD="$LIB/cmake")
orig_build "$HERE" CARTOGRAPHER_SRC "$@"
