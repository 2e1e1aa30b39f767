# The two commands of the README (benchmark, test), the fast test loop and the lint step. All set
# up the environment first (scripts/setup-env.sh).
VENV ?= .venv
OUTPUT ?= results
# Test files run side by side in this many pytest-xdist workers, each file whole in one worker
# (--dist loadfile): a file's ROS_DOMAIN_IDs and module fixtures are its own. Much of a test's
# time is waiting on ROS processes, so two workers on two cores took the suite from 23 to 17 min.
TEST_WORKERS ?= 2
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: setup benchmark lint test test-fast
setup:
	./scripts/setup-env.sh

benchmark: setup
	$(VENV)/bin/slam-bench orchestrate config/default.yaml --output $(OUTPUT)

# Every check of .pre-commit-config.yaml (merge-conflict markers, end of file, trailing
# whitespace, ruff check and ruff format (rules and why: ruff.toml), mypy (mypy.ini)) must pass on
# the whole tree before any test runs. A hook that fixes files (the formatters) fails here and
# shows its diff, so CI never passes on a tree that differs from what the hooks make of it.
lint: setup
	$(VENV)/bin/pre-commit run --all-files --show-diff-on-failure

# What CI runs (.ci/run): lint, then every test; the 30 slowest are listed (where CI time goes).
test: lint
	$(VENV)/bin/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile --durations=30 test

# The unit group only (no processes, no ROS: test/conftest.py enforces it), for the edit loop.
test-fast: setup
	$(VENV)/bin/python -m pytest -q -m "not e2e" test
