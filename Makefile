# arcpath: `make demo` runs the main job, `make test` runs the tests.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: setup demo test bench mutate clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "arcpath needs Python 3.11 or newer")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

demo: setup
	$(BIN)/arcpath demo

test: setup
	$(BIN)/python -m pytest

bench: setup
	$(BIN)/python bench/run.py

# Mutation testing (not part of `make test`): tools/mutate.py applies a fixed
# list of small bugs, one at a time, to a copy of the code and reports the
# ones the tests do not notice. Takes about 15 minutes.
mutate: setup
	$(BIN)/python tools/mutate.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis *.egg-info
