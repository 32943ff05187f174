# Quickstart: `make demo` and `make test` do all set-up themselves (a .venv in this folder).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
OUT    ?= out/paper_cdc2017

.PHONY: demo test lint format bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/ltlabs run specs/paper_cdc2017.yaml --out $(OUT)

lint: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

test: lint
	for f in examples/*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done
	$(BIN)/python -m pytest

format: $(VENV)/.installed-test
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(VENV)/.installed
	$(BIN)/python benchmarks/plan_bench.py
	$(BIN)/python benchmarks/geometry_bench.py
	$(BIN)/python benchmarks/sim_bench.py
	$(BIN)/python benchmarks/startup_bench.py

clean:
	rm -rf $(VENV) out build *.egg-info
