# Two commands on a fresh machine: `make demo` and `make test`.
# Both create .venv if it is missing and install the project into it.
# `make bench` runs every benchmark (their --quick modes, under 10 minutes on 2 idle cores) and
# writes the generated table of docs/results.md (benchmarks/collect.py).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_DIR ?= demo-output

.PHONY: demo test test-quick lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/vass demo -o $(DEMO_DIR)

# Tests on every core (pytest-xdist): a module's tests, and tests/batch's, run on one worker
# each (tests/conftest.py groups them, long groups first); every test has a timeout
# (pyproject.toml); the 15 slowest are listed.  PYTEST_WORKERS=0 runs them in one process.
PYTEST_WORKERS ?= auto
PYTEST_XDIST = -n $(PYTEST_WORKERS) --dist loadgroup --no-loadscope-reorder

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -q $(PYTEST_XDIST) --durations=15

test-quick: $(STAMP)
	$(BIN)/python -m pytest -q $(PYTEST_XDIST) -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/lint-imports

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	$(BIN)/python benchmarks/collect.py --quick

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache .ruff_cache
