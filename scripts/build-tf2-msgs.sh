#!/usr/bin/env bash
# Generates tf2_msgs (TFMessage) into the venv: it is not on PyPI, but the rosidl/ament wheels
# are, so colcon + the system gcc/cmake build it (~10 s). The wheels' exported CMake files
# hard-code the include dirs of the machine that built them; they are pointed at this venv's
# Python and numpy first. Idempotent: does nothing when tf2_msgs already imports.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${SLAM_BENCH_VENV:-$ROOT/.venv}"
PY="$VENV/bin/python"
if "$PY" -c "import tf2_msgs.msg" >/dev/null 2>&1; then exit 0; fi
# A minimal Debian 12 (a container's base image) lacks the compilers and Python's headers
# (python3.X-dev), which rosidl's Python generator needs (FindPython3 Development.Module).
PYINC="$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
NEED=()
for tool in cmake g++; do command -v "$tool" >/dev/null 2>&1 || NEED+=("$tool"); done
[ -f "$PYINC/Python.h" ] || NEED+=("$("$PY" -c 'import sys; print("python%d.%d-dev" % sys.version_info[:2])')")
if [ "${#NEED[@]}" -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${NEED[@]}" >/dev/null
fi
"$VENV/bin/pip" install -q -r "$ROOT/requirements-build.txt"
NPINC="$("$PY" -c 'import numpy; print(numpy.get_include())')"
grep -rlE "/opt/python/cp3[0-9]+-cp3[0-9]+/(include|lib)" "$VENV/share" --include="*.cmake" 2>/dev/null \
  | xargs -r sed -i -E "s#/opt/python/cp3[0-9]+-cp3[0-9]+/include/python3\.[0-9]+#$PYINC#g; s#/opt/python/cp3[0-9]+-cp3[0-9]+/lib/python3\.[0-9]+/site-packages/numpy/_core/include#$NPINC#g"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cp -r "$ROOT/ros_interfaces" "$WORK/src"
(
  cd "$WORK"
  export PATH="$VENV/bin:$PATH" AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV"
  "$VENV/bin/colcon" --log-base "$WORK/log" build --base-paths src --build-base "$WORK/build" \
    --merge-install --install-base "$VENV" \
    --cmake-args -DPython3_EXECUTABLE="$PY" -DBUILD_TESTING=OFF >"$WORK/build.log" 2>&1 \
    || { tail -40 "$WORK/build.log" >&2; cat "$WORK"/log/latest_build/*/stdout_stderr.log >&2 || true; exit 1; }
)
"$PY" -c "import tf2_msgs.msg" || { echo "build-tf2-msgs: built, but tf2_msgs does not import" >&2; exit 1; }
