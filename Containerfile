# slam_bench for headless runs: Debian 12, the project installed by scripts/setup-env.sh (the same
# route as a fresh machine), and the default benchmark as the default command, writing into the
# mounted /results. Build and run (README "Headless runs in a container"):
#   podman build -t slam-bench .            (docker build works the same)
#   podman run --rm -v "$PWD/results:/results" slam-bench
# scripts/container-proof.sh builds the base image from Debian's packages (mmdebstrap) where no
# image registry is reachable, and runs this once.
ARG BASE_IMAGE=debian:12
FROM ${BASE_IMAGE}

# ROS discovery stays on the container's loopback, also for anything started by hand in it (the
# orchestrator sets it for every process it starts as well). No display: the report is written
# as files, nothing opens a window. PATH is spelt out: an imported root file system (podman
# import) brings no environment to extend.
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    DEBIAN_FRONTEND=noninteractive \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PATH=/opt/slam_bench/.venv/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin

# What setup-env.sh expects of a fresh Debian 12 machine: Python 3.11 with venv, and make for the
# README's commands. A bare base image has no CA certificates, which pip needs for HTTPS.
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 python3-venv ca-certificates make \
    && apt-get clean && rm -rf /var/lib/apt/lists/*

# What the image leaves out of setup-env.sh by default, to stay small: the test and lint tools
# (requirements-test.txt: --build-arg SLAM_BENCH_REQUIREMENTS=requirements-test.txt adds them),
# Debian's chromium (only the report's browser tests use it) and MRPT with its bridge
# (config/third-party.yaml's adapter): --build-arg SLAM_BENCH_SKIP_APT=0 installs both.
ARG SLAM_BENCH_REQUIREMENTS=requirements.txt
ARG SLAM_BENCH_SKIP_APT=1

WORKDIR /opt/slam_bench
COPY . /opt/slam_bench
# setup-env.sh runs as root here, so its apt steps need no sudo. It compiles the map metrics'
# kernels ahead of time and fills numba's cache with the SLAMs' kernels (slam/warmup.py), so a
# new container compiles nothing before playback. The compilers and headers the tf2_msgs build
# and the kernels needed are dropped after (without MRPT nothing else needs them), then apt's
# lists and downloaded packages and pip's cache, all in this one layer.
RUN ./scripts/setup-env.sh \
    && if [ "$SLAM_BENCH_SKIP_APT" = 1 ]; then \
         apt-get purge -y -qq --auto-remove cmake g++ \
           "$(python3 -c 'import sys; print("python%d.%d-dev" % sys.version_info[:2])')" \
           >/dev/null; fi \
    && apt-get clean && rm -rf /var/lib/apt/lists/* /root/.cache

# /results: where the benchmark writes (mount a host folder there). Sequences of your own: mount
# a folder with them and its config (e.g. at /data) and name that config instead of the default.
VOLUME ["/results"]
CMD ["slam-bench", "orchestrate", "config/default.yaml", "--output", "/results"]
