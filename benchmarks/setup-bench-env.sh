#!/usr/bin/env bash
# Makes .venv-bench, a venv holding only the peers the metric benchmarks compare against
# (requirements-bench.txt), apart from .venv so their dependencies cannot change slam_bench's.
# Idempotent: re-running after the first install only checks the stamp.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${SLAM_BENCH_BENCH_VENV:-$ROOT/.venv-bench}"
PY="${PYTHON:-python3.11}"
command -v "$PY" >/dev/null 2>&1 || PY=python3
[ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
STAMP="$VENV/.bench-installed"
if [ ! -f "$STAMP" ] || [ "$ROOT/requirements-bench.txt" -nt "$STAMP" ]; then
  "$VENV/bin/pip" install -q -r "$ROOT/requirements-bench.txt"
  touch "$STAMP"
fi
echo "$VENV/bin/python"
