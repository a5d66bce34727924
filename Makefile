# legged-manip: install, test, lint, train.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
TORCH_CPU := torch==2.13.0
OSMESA_LIB := libOSMesa
OSMESA_PKG := libosmesa6

.PHONY: install test test-fast lint gl

install: $(STAMP) gl

# Offscreen OpenGL for the rendered videos (MuJoCo's renderer): OSMesa, software GL for a machine without a GPU.
# Installed from the system's package manager when it is missing and this runs as root on Debian or Ubuntu;
# otherwise one line says how to get it (videos then use EGL where it works, else the stick figure).
gl:
	@if ! ldconfig -p 2>/dev/null | grep -q '$(OSMESA_LIB)\.so'; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing $(OSMESA_PKG) (offscreen OpenGL for rendered videos)"; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -q $(OSMESA_PKG) >/dev/null 2>&1 || \
	      { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $(OSMESA_PKG) >/dev/null; } || \
	      echo "could not install $(OSMESA_PKG): rendered videos use EGL where it works, else the stick figure"; \
	  else \
	    echo "no OSMesa ($(OSMESA_LIB).so): rendered videos need it without a GPU, e.g. apt-get install $(OSMESA_PKG)"; \
	  fi; \
	fi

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
# The main job: a small CPU training run that learns (the MuJoCo C backend, 100 iterations of the cpu-mujoco preset;
# timing and its numbers: the README's quick start); leaves logs/<task>/<run>/curves.png.
train: install
	$(PY) -m legged_manip.train widow_go1 --preset cpu-mujoco --agent.max-iterations 100

bench: install
	$(PY) -m legged_manip.bench.physics
