#!/usr/bin/env bash
# Proves that the Containerfile builds and that its default command runs the default benchmark
# headless, on a machine that reaches Debian's and PyPI's package servers but no image registry:
#   1. mmdebstrap makes a Debian 12 root file system from Debian's packages,
#   2. podman imports it as the base image,
#   3. podman builds the Containerfile on it (--build-arg BASE_IMAGE), with the host's network
#      for apt and pip,
#   4. podman runs the image's default command with no network at all (--network none: only the
#      container's own loopback, so ROS traffic cannot leave it) and a results folder mounted.
# Too slow for CI (tens of minutes on 2 cores); run it by hand:
#   sudo scripts/container-proof.sh [RESULTS_DIR]
# It prints the build time, the image size and the benchmark's summary. Everything it makes is
# under $CONTAINER_PROOF_DIR (default /tmp/slam_bench-container-proof), podman's storage
# included, so it never touches other images on the machine; remove that folder to clean up.
#
# Podman options and why (what a sandboxed VM without the usual container plumbing needs; each
# is harmless on an ordinary host):
#   --storage-driver overlay   (CONTAINER_PROOF_STORAGE=vfs where overlay mounts are refused:
#                              vfs copies every layer, so it needs several times the disk and
#                              spends minutes copying and deleting them)
#   --runtime runc             crun refuses cgroup v1/v2 hybrid hierarchies
#   --cgroup-manager cgroupfs  no systemd
#   --events-backend file      no journald
#   --ulimit nofile/nproc      podman's defaults are above what a process may set in such a VM:
#                              the host's own open-files limit, and at most 32768 processes
#                              (a sandbox here refused even the host's own 96352 for runc)
#   --network host (build)     apt and pip reach the package servers as the host does
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WORK="${CONTAINER_PROOF_DIR:-/tmp/slam_bench-container-proof}"
RESULTS="$(mkdir -p "${1:-$WORK/results}" && cd "${1:-$WORK/results}" && pwd)"
BASE=localhost/slam-bench-base:debian12
IMAGE=localhost/slam-bench:proof

if [ "$(id -u)" -ne 0 ]; then
  echo "container-proof: run as root (mmdebstrap and rootful podman)" >&2
  exit 2
fi
if ! command -v mmdebstrap >/dev/null 2>&1 || ! command -v podman >/dev/null 2>&1 \
    || ! command -v runc >/dev/null 2>&1; then
  apt-get -o DPkg::Lock::Timeout=900 update -qq
  DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=900 install -y -qq \
    mmdebstrap podman runc >/dev/null
fi

mkdir -p "$WORK"
PODMAN=(podman --root "$WORK/storage" --runroot "$WORK/run"
        --storage-driver "${CONTAINER_PROOF_STORAGE:-overlay}"
        --runtime runc --cgroup-manager cgroupfs --events-backend file)
NPROC="$(ulimit -Hu)"; { [ "$NPROC" = unlimited ] || [ "$NPROC" -gt 32768 ]; } && NPROC=32768
LIMITS=(--ulimit "nofile=$(ulimit -Sn):$(ulimit -Hn)" --ulimit "nproc=$NPROC:$NPROC")

echo "== 1. Debian 12 root file system (mmdebstrap, minbase)"
start=$SECONDS
if [ ! -s "$WORK/rootfs.tar" ]; then
  # --format: the name ends in .part, from which mmdebstrap would guess a directory
  mmdebstrap --quiet --variant=minbase --format=tar bookworm "$WORK/rootfs.tar.part"
  mv "$WORK/rootfs.tar.part" "$WORK/rootfs.tar"
fi
echo "rootfs: $((SECONDS - start)) s, $(du -h "$WORK/rootfs.tar" | cut -f1)"

echo "== 2. import as $BASE"
"${PODMAN[@]}" import --quiet "$WORK/rootfs.tar" "$BASE" >/dev/null

echo "== 3. build $IMAGE"
# The host's CA bundle, for pip only and only while building (a bind mount is not part of the
# image): where HTTPS passes through an intercepting proxy, Debian's own bundle cannot verify it.
BUILD_CA=()
if [ -s /etc/ssl/certs/ca-certificates.crt ]; then
  printf '[global]\ncert = /run/slam-bench-build-ca.crt\n' >"$WORK/pip.conf"
  BUILD_CA=(--volume /etc/ssl/certs/ca-certificates.crt:/run/slam-bench-build-ca.crt:ro
            --volume "$WORK/pip.conf:/etc/pip.conf:ro")
fi
start=$SECONDS
"${PODMAN[@]}" build --network host "${LIMITS[@]}" "${BUILD_CA[@]}" \
  --build-arg BASE_IMAGE="$BASE" -t "$IMAGE" -f "$ROOT/Containerfile" "$ROOT"
echo "build: $((SECONDS - start)) s wall (load: $(cut -d' ' -f1-3 /proc/loadavg))"
"${PODMAN[@]}" image ls

echo "== 4. default command, no network, results in $RESULTS"
start=$SECONDS
"${PODMAN[@]}" run --rm --network none "${LIMITS[@]}" -v "$RESULTS:/results" "$IMAGE"
echo "benchmark: $((SECONDS - start)) s wall (load: $(cut -d' ' -f1-3 /proc/loadavg))"
ls "$RESULTS/report/index.html"
