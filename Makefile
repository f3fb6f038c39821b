# Two commands do all set-up on a fresh machine:
#   make demo   creates .venv, installs, flies the baseline transition flight, writes a Rerun
#               recording and a video, prints a summary
#   make test   installs if needed and runs the test suite (the slow end-to-end tests too: CI runs this)
#   make docs   builds the API reference into site/ (MkDocs + mkdocstrings, from the docstrings)
#   make wheel  builds the wheel into dist/ (pip install dist/tailsitter-*.whl)
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install test test-fast docs wheel demo bench clean

# the compiled aerodynamics (a MuJoCo engine plugin, gcc against the mujoco wheel's headers) are
# built by the install; editing their C sources rebuilds them
NATIVE := setup.py $(wildcard envs/physics/native/*.c envs/physics/native/*.h)

$(STAMP): pyproject.toml $(NATIVE)
	@if [ -f .ci/system-deps.sh ]; then bash .ci/system-deps.sh; fi
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# torch is pinned (RL extra) to the CPU build; an unpinned torch pulls a multi-GB CUDA build
	$(PY) -m pip install --quiet -e ".[dev,rl,ray,docs]"
	@touch $(STAMP)

install: $(STAMP)

# the whole suite, each test once: the fast tests on every core (pytest-xdist), then the
# end-to-end ones marked slow, one after the other (they start Ray, build a wheel)
test: $(STAMP)
	$(PY) -m pytest -n auto
	$(PY) -m pytest -m slow

# the fast tests only (pytest's default: -m "not slow" in pyproject.toml)
test-fast: $(STAMP)
	$(PY) -m pytest

docs: $(STAMP)
	$(VENV)/bin/mkdocs build --strict

wheel: $(STAMP)
	$(PY) -m pip wheel --no-deps -w dist .

demo: $(STAMP)
	$(PY) -m tailsitter.scripts.demo --overwrite

bench: $(STAMP)
	$(PY) -m tailsitter.scripts.bench_throughput

clean:
	rm -rf $(VENV) build dist *.egg-info out site envs/physics/_aero*.so
