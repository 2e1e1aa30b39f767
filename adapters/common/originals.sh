# Shared by the build scripts of the adapters of the original SLAMs (adapters/<name>/build.sh):
# the pinned upstream source, from a local mirror folder or from the upstream repository, and a
# build cache outside the clone. Sourced, not run. A build script sets
#   ORIG_NAME ORIG_REPO ORIG_COMMIT ORIG_SHA256   (the pin: upstream repository, commit, and the
#                                                  sha256 of the mirror's `git archive` tarball)
# (and ORIG_FIRST_BUILD, how long a first build takes, for the progress line), then calls
# `orig_build "$HERE" <CMake variable of the source tree> "$@"` (at the end of this file).
#
# The mirror: `--mirror DIR` or SLAM_BENCH_THIRDPARTY=DIR, holding `<name>-<commit12>.tar.gz`
# (checked against ORIG_SHA256). Without one, the commit is fetched from ORIG_REPO with git
# (git checks the commit's identity; a code host's generated archives are not byte-stable).
# The cache: ${SLAM_BENCH_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/slam_bench}/originals, shared by
# every clone on the machine, so a fresh clone does not rebuild.

orig_parse_args() {
  ORIG_MIRROR="${SLAM_BENCH_THIRDPARTY:-}"
  ORIG_PY=python3
  while [ $# -gt 0 ]; do
    case "$1" in
      --mirror) ORIG_MIRROR="$2"; shift 2 ;;
      --mirror=*) ORIG_MIRROR="${1#--mirror=}"; shift ;;
      -h|--help) echo "usage: $(basename "$0") [--mirror DIR] [PYTHON]"; exit 0 ;;
      *) ORIG_PY="$1"; shift ;;
    esac
  done
  ORIG_PY="$(command -v "$ORIG_PY")" || { echo "$ORIG_NAME: no interpreter '$ORIG_PY'" >&2; exit 1; }
  # absolute (a venv's bin/, not the interpreter it links to): the node runs it from a run folder
  ORIG_PY="$(cd "$(dirname "$ORIG_PY")" && pwd)/$(basename "$ORIG_PY")"
  ORIG_CACHE="${SLAM_BENCH_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/slam_bench}/originals"
  mkdir -p "$ORIG_CACHE/src" "$ORIG_CACHE/build"
}

orig_log() { echo "originals: $ORIG_NAME: $*" >&2; }

# The extracted source of the pinned commit in the cache (ORIG_SRC), fetched once.
orig_source() {
  local short="${ORIG_COMMIT:0:12}"
  ORIG_SRC="$ORIG_CACHE/src/$ORIG_NAME-$short"
  [ -f "$ORIG_SRC/.complete" ] && return 0
  rm -rf "$ORIG_SRC" "$ORIG_SRC.tmp"
  mkdir -p "$ORIG_SRC.tmp"
  if [ -n "$ORIG_MIRROR" ]; then
    local tarball="$ORIG_MIRROR/$ORIG_NAME-$short.tar.gz"
    [ -f "$tarball" ] || { orig_log "the mirror folder has no $ORIG_NAME-$short.tar.gz ($ORIG_MIRROR)"; return 1; }
    local sum
    sum="$(sha256sum "$tarball" | cut -d' ' -f1)"
    if [ "$sum" != "$ORIG_SHA256" ]; then
      orig_log "$tarball: sha256 $sum, expected $ORIG_SHA256 (not the pinned source)"
      return 1
    fi
    tar -xzf "$tarball" -C "$ORIG_SRC.tmp" --strip-components=1
  else
    orig_log "no mirror folder: fetching $ORIG_REPO at $ORIG_COMMIT"
    local git="$ORIG_SRC.git"
    rm -rf "$git"
    git init -q "$git" && git -C "$git" fetch -q --depth 1 "$ORIG_REPO" "$ORIG_COMMIT" \
      || { orig_log "could not fetch $ORIG_COMMIT from $ORIG_REPO"; rm -rf "$git"; return 1; }
    git -C "$git" archive FETCH_HEAD | tar -x -C "$ORIG_SRC.tmp"
    rm -rf "$git"
  fi
  touch "$ORIG_SRC.tmp/.complete"
  mv "$ORIG_SRC.tmp" "$ORIG_SRC"
}

# The cache key of a build: the pinned commit, the bridge (its CMakeLists.txt and src/) and the
# interpreter's ABI (its real executable and extension suffix; not the venv, so every clone's venv
# of one Python shares the build), and ORIG_KEY_EXTRA when a build script sets it (the key of a
# library it built first, adapters/cartographer).
orig_key() {
  { echo "$ORIG_COMMIT"
    echo "${ORIG_KEY_EXTRA:-}"
    cat "$@"
    "$ORIG_PY" -c 'import os, sys, sysconfig; print(os.path.realpath(sys.executable)); print(sysconfig.get_config_var("EXT_SUFFIX"))'
  } | sha256sum | cut -d' ' -f1
}

# ORIG_BUILD: the cache folder of this key. Returns 0 when it holds a finished build.
orig_build_dir() {
  ORIG_BUILD="$ORIG_CACHE/build/$ORIG_NAME-$(orig_key "$@")"
  [ -f "$ORIG_BUILD/.complete" ]
}

# Links the adapter's build/ to the cached build and records the interpreter the node runs with
# and the source tree (whose config files the node reads).
orig_install() {
  local here="$1"
  mkdir -p "$here/build"
  find "$here/build" -maxdepth 1 -name '*.so' -delete
  cp "$ORIG_BUILD"/*.so "$here/build/"
  echo "$ORIG_PY" >"$here/build/python"
  echo "$ORIG_SRC" >"$here/build/source"
}

# The whole build of an adapter's bridge: `orig_build HERE SRC_VAR "$@"` after setting the pin.
# HERE is the adapter's folder (its CMakeLists.txt and everything under src/ are the bridge), SRC_VAR the
# CMake variable that names the original's source tree. Without the build tools it says so and
# returns 0 (slam_bench runs without the adapter); a failed build returns 1. ORIG_CMAKE_ARGS (an
# array, optional) adds arguments to the bridge's cmake.
orig_build() {
  local here="$1" src_var="$2"
  shift 2
  orig_parse_args "$@"
  [ -n "${ORIG_CMAKE_ARGS+set}" ] || ORIG_CMAKE_ARGS=()
  if ! command -v cmake >/dev/null || ! command -v g++ >/dev/null \
     || ! ls /usr/lib/cmake/pybind11/pybind11Config.cmake >/dev/null 2>&1; then
    orig_log "cmake, g++ or pybind11-dev not installed: the bridge is not built"
    return 0
  fi
  local inputs
  mapfile -t inputs < <(find "$here/src" -type f | LC_ALL=C sort)
  if orig_build_dir "$here/CMakeLists.txt" "${inputs[@]}"; then
    orig_source || return 1
    orig_install "$here"
    orig_log "cached build ($ORIG_BUILD)"
    return 0
  fi
  orig_source || return 1
  orig_log "building (first build ${ORIG_FIRST_BUILD:-a few minutes}; log in $ORIG_BUILD)"
  local start
  start=$(date +%s)
  local d  # earlier builds of this original that did not finish
  for d in "$ORIG_CACHE/build/$ORIG_NAME"-*; do
    [ -d "$d" ] && [ ! -f "$d/.complete" ] && rm -rf "$d"
  done
  mkdir -p "$ORIG_BUILD"
  nice -n 19 cmake -S "$here" -B "$ORIG_BUILD/cmake" -DPython_EXECUTABLE="$ORIG_PY" \
    -D"$src_var"="$ORIG_SRC" -DCMAKE_BUILD_TYPE=Release "${ORIG_CMAKE_ARGS[@]}" \
    >"$ORIG_BUILD/cmake.log" 2>&1 \
    || { orig_log "cmake failed, see $ORIG_BUILD/cmake.log"; return 1; }
  nice -n 19 cmake --build "$ORIG_BUILD/cmake" -j 2 >"$ORIG_BUILD/build.log" 2>&1 \
    || { orig_log "build failed, see $ORIG_BUILD/build.log"; return 1; }
  cp "$ORIG_BUILD"/cmake/*.so "$ORIG_BUILD/"
  touch "$ORIG_BUILD/.complete"
  orig_install "$here"
  orig_log "built in $(( $(date +%s) - start )) s"
}
