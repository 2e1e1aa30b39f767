# The two commands of the README. Both set up the environment first (scripts/setup-env.sh).
VENV ?= .venv
OUTPUT ?= results
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: setup benchmark test
setup:
	./scripts/setup-env.sh

benchmark: setup
	$(VENV)/bin/slam-bench orchestrate config/default.yaml --output $(OUTPUT)

test: setup
	$(VENV)/bin/python -m pytest -q test
