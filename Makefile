# legged-manip: install, test, lint, train.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
TORCH_CPU := torch==2.13.0

.PHONY: install test test-fast lint

install: $(STAMP)

# A CUDA build of torch is several GB: keep whatever torch is importable, else take the CPU 2.13.0 build first.
$(STAMP): setup.py
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip -q
	$(PY) -c "import torch" 2>/dev/null || $(PY) -m pip install -q $(TORCH_CPU)
	$(PY) -m pip install -q -e ".[dev]"
	touch $(STAMP)

test: install
	$(PY) -m pytest tests

# The edit loop: unit, maths and contract tests, without the tests marked slow (simulator, training, processes).
test-fast: install
	$(PY) -m pytest tests -m "not slow"

lint: install
	$(VENV)/bin/ruff check .

.PHONY: train bench
# The main job: a small CPU training run (timing: README, "Timing on 2 CPU cores"); leaves logs/<task>/<run>/curves.png.
train: install
	$(PY) -m legged_manip.train widow_go1

bench: install
	$(PY) -m legged_manip.bench.physics
