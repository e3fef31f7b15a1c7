# Two commands on a fresh machine: `make demo` and `make test`.
# Both create .venv if it is missing and install the project into it.
# `make bench` runs every benchmark (their --quick modes, under 10 minutes on 2 idle cores) and
# writes the generated table of docs/results.md (benchmarks/collect.py).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_DIR ?= demo-output

.PHONY: install demo test test-quick lint bench clean

# pip is upgraded only when it is older than 22 (PEP 660 editable installs need 21.3; Debian 12's
# venv has 23.0).  --no-compile: the packages' byte code is written when a module is first
# imported, so only what the tests import is compiled (half of pip's CPU time otherwise).
PIP_INSTALL := $(BIN)/python -m pip install --quiet --no-compile --disable-pip-version-check

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -c 'import pip, sys; sys.exit(int(pip.__version__.split(".")[0]) < 22)' \
		|| $(PIP_INSTALL) --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(PIP_INSTALL) -e '.[test]'
	touch $(STAMP)

# The venv and the project in it, and nothing else (.ci/run installs it while apt works).
install: $(STAMP)

demo: $(STAMP)
	$(BIN)/vass demo -o $(DEMO_DIR)

# Tests on every core (pytest-xdist): a module's tests, and tests/campaign's, run on one worker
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
	$(PIP_INSTALL) -e '.[test,bench]'
	$(BIN)/python benchmarks/collect.py --quick

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache .ruff_cache
