#!/usr/bin/env bash
# Builds the MRPT bridge (build/mrpt_bridge*.so) for one Python interpreter (argument 1, default
# python3), idempotently: nothing happens when the extension exists and was built from the same
# sources for the same interpreter. Needs MRPT 2.5's Debian packages, pybind11, cmake and g++;
# without MRPT it says so and exits 0 (slam_bench runs without the adapter).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="$(command -v "${1:-python3}")"
# absolute (a venv's bin/, not the interpreter it links to): mrpt_slam runs it from a run's folder
PY="$(cd "$(dirname "$PY")" && pwd)/$(basename "$PY")"
BUILD="$HERE/build"
if ! ls /usr/lib/*/cmake/mrpt-slam/mrpt-slam-config.cmake >/dev/null 2>&1 \
   && ! ls /usr/lib/cmake/mrpt-slam/mrpt-slam-config.cmake >/dev/null 2>&1; then
  echo "adapters/mrpt: MRPT 2.5 (libmrpt-slam-dev) not installed: the MRPT bridge is not built" >&2
  exit 0
fi
KEY="$( { cat "$HERE/CMakeLists.txt" "$HERE"/src/*.cpp; echo "$PY"; } | sha256sum | cut -d' ' -f1)"
if [ -f "$BUILD/.built" ] && [ "$(cat "$BUILD/.built")" = "$KEY" ] && ls "$BUILD"/mrpt_bridge*.so >/dev/null 2>&1; then
  exit 0
fi
mkdir -p "$BUILD"
START=$(date +%s)
cmake -S "$HERE" -B "$BUILD" -DPython_EXECUTABLE="$PY" -DCMAKE_BUILD_TYPE=Release >"$BUILD/cmake.log" 2>&1 \
  || { echo "adapters/mrpt: cmake failed, see $BUILD/cmake.log" >&2; exit 1; }
cmake --build "$BUILD" -j "$(nproc)" >"$BUILD/build.log" 2>&1 \
  || { echo "adapters/mrpt: build failed, see $BUILD/build.log" >&2; exit 1; }
echo "$PY" >"$BUILD/python"
echo "$KEY" >"$BUILD/.built"
echo "adapters/mrpt: MRPT bridge built in $(( $(date +%s) - START )) s" >&2
