# Quickstart: `make demo` and `make test` do all set-up themselves (a .venv in this folder).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
OUT    ?= out/paper_cdc2017
# Every package is installed at the version locked for this Python (constraints/py3XY.txt) when a
# lock exists for it; otherwise only the CI gates pinned in pyproject.toml are fixed.
PYVER  := $(shell $(PYTHON) -c 'import sys; print("%d%d" % sys.version_info[:2])')
LOCK   ?= constraints/py$(PYVER).txt
PIN     = $(if $(wildcard $(LOCK)),-c $(LOCK),)

.PHONY: demo test lint format bench clean lock

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml $(wildcard $(LOCK)) | $(BIN)/python
	$(BIN)/python -m pip install --quiet $(PIN) -e .
	$(BIN)/python -m compileall -q ltlabs  # bytecode now: an editable install writes none
	touch $@

$(VENV)/.installed-test: pyproject.toml $(wildcard $(LOCK)) | $(BIN)/python
	$(BIN)/python -m pip install --quiet $(PIN) -e '.[test]'
	$(BIN)/python -m compileall -q ltlabs
	touch $@ $(VENV)/.installed

# The warm-up compiles the numba kernels once into the shared cache (~/.cache/ltlabs, announced;
# a load of it when warm), so that the run itself does not.
demo: $(VENV)/.installed
	$(BIN)/python -m ltlabs.sim.warmup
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

# A new lock for this Python: the newest releases pyproject.toml admits, in a scratch venv.
lock:
	rm -rf .venv-lock && $(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet '.[test,sweep,robots]'
	{ echo "# Lock of every package make installs on CPython $(PYVER) (make applies it with pip -c)."; \
	  echo "# Regenerate: make lock (see README, 'Pins')."; \
	  .venv-lock/bin/python -m pip freeze --exclude-editable | grep -v '^ltlabs'; } > $(LOCK)
	rm -rf .venv-lock

clean:
	rm -rf $(VENV) out build *.egg-info
