# The two commands of the README (benchmark, test), the fast test loop and the lint step. All set
# up the environment first (scripts/setup-env.sh).
VENV ?= .venv
OUTPUT ?= results
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: setup benchmark lint test test-fast
setup:
	./scripts/setup-env.sh

benchmark: setup
	$(VENV)/bin/slam-bench orchestrate config/default.yaml --output $(OUTPUT)

# ruff (rules and why: ruff.toml) and mypy (mypy.ini) must be clean before any test runs.
lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy

# What CI runs (.ci/run): lint, then every test; the 30 slowest are listed (where CI time goes).
test: lint
	$(VENV)/bin/python -m pytest -q --durations=30 test

# The unit group only (no processes, no ROS: test/conftest.py enforces it), for the edit loop.
test-fast: setup
	$(VENV)/bin/python -m pytest -q -m "not e2e" test
