# Two commands set up everything on a fresh clone where only Python exists.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test install bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/tampkit run +experiment=unpack_sweep

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q -rs --durations=10   # -rs: why a test was skipped (e.g. no browser); the 10 slowest

bench: $(STAMP)
	$(BIN)/python benchmarks/task_planner.py

clean:
	rm -rf $(VENV) outputs multirun
