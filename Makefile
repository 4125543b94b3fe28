# Two commands set up everything on a fresh clone where only Python exists.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test install bench clean bytecode

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP) bytecode

# Compiled once here, so that every tampkit process (a solve, each run of a sweep, the tests'
# subprocesses) does not compile the package again where Python may not write bytecode
# (PYTHONDONTWRITEBYTECODE); up-to-date files are skipped, edited ones recompiled.
bytecode: $(STAMP)
	$(BIN)/python -m compileall -q tampkit conf > /dev/null

run: $(STAMP) bytecode
	$(BIN)/tampkit run +experiment=unpack_sweep

test: $(STAMP) bytecode
	$(BIN)/python -m pytest -n 2 -q -rs --durations=10   # -rs: why a test was skipped (e.g. no browser); the 10 slowest

bench: $(STAMP)
	$(BIN)/python benchmarks/task_planner.py

clean:
	rm -rf $(VENV) outputs multirun
