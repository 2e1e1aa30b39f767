#!/usr/bin/env bash
# The benchmark and the gate, as the workflow slam-bench-gate.yml runs them (and
# test/test_ci_example.py runs them here). From the environment: CONFIG (benchmark YAML),
# OUTPUT (results folder to write), BASELINE (results folder to compare with), THRESHOLDS.
# With results in BASELINE: the exit code is the gate's (0 pass, 1 a threshold crossed,
# 2 bad input); the comparison is in OUTPUT/compare/ (compare.md, junit.xml, index.html).
# Without (the first run, or a push to main that makes the next baseline): the benchmark only.
set -euo pipefail
if [ -f "${BASELINE}/results.json" ]; then
  exec slam-bench orchestrate "$CONFIG" --output "$OUTPUT" \
    --baseline "$BASELINE" --thresholds "$THRESHOLDS"
fi
echo "benchmark-gate: no results in '${BASELINE}': benchmark only, nothing gated"
exec slam-bench orchestrate "$CONFIG" --output "$OUTPUT"
