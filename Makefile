# arcpath: `make demo` runs the main job, `make test` runs the tests,
# `make check` lints, checks the format and type-checks.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: setup demo test check wheel-check bench mutate clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "arcpath needs Python 3.11 or newer")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,dev]'
	@touch $(STAMP)

demo: setup
	$(BIN)/arcpath demo

test: setup
	$(BIN)/python -m pytest --strict-skips

# mypy runs on the package as installed (tools/typecheck.py builds that layout out of
# links), so that the types crossing arcpath.planner, arcpath.sim, ... are checked too.
check: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python tools/typecheck.py

# Build the wheel a user installs, install it into a fresh venv and use it from
# another folder (tests/test_wheel.py, which `make test` runs too).
wheel-check: setup
	$(BIN)/python -m pytest tests/test_wheel.py

bench: setup
	$(BIN)/python bench/run.py

# Mutation testing (not part of `make test`): tools/mutate.py applies a fixed
# list of small bugs, one at a time, to a copy of the code and reports the
# ones the tests do not notice (105 mutations: about 45 minutes on 2 cores; select
# with `python tools/mutate.py -k TEXT,TEXT`). A stale mutation is an error.
mutate: setup
	$(BIN)/python tools/mutate.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis *.egg-info
