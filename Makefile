# One target per habit. `make test` and `make workbench` install what they need themselves.
VENV   ?= .venv
PYTHON ?= python3
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# the compiled fast path of the control QPs (csrc/ -> ambit_lab/control/fast/_fastqp*.so)
BUILD       := build
DAQP_VERSION := 0.11.0
DAQP        := daqp-$(DAQP_VERSION)
DAQP_SHA256 := 2f27baf18d2acca14186498e651b34e0bed455627e777d3fd8ba655e7e40f920
EXT_STAMP   := $(BUILD)/fastqp/.built
# test processes (pytest-xdist; one test file per process at a time: its fixtures stay shared)
TEST_WORKERS ?= 2

.PHONY: setup ext browser test lint format bench workbench lab clean

setup: $(STAMP) $(EXT_STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[dev]"
	touch $(STAMP)

ext: $(EXT_STAMP)

# g++, cmake and the Python headers from Debian when missing (as root); DAQP's C sources from
# its PyPI sdist (the release the Python path solves with), checked against its hash
PY_HEADERS = $(BIN)/python -c "import os, sysconfig; \
  raise SystemExit(not os.path.exists(sysconfig.get_paths()['include'] + '/Python.h'))"
$(EXT_STAMP): $(STAMP) $(wildcard csrc/*)
	@if ! command -v g++ >/dev/null || ! command -v cmake >/dev/null || ! $(PY_HEADERS); then \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq g++ cmake python3-dev; \
	  else echo "error: the fast path needs g++, cmake and python3-dev (apt-get install them)"; exit 1; fi; \
	fi
	@if [ ! -d $(BUILD)/$(DAQP)/csrc ]; then \
	  mkdir -p $(BUILD) && $(BIN)/pip download --quiet --no-deps --no-binary daqp \
	    daqp==$(DAQP_VERSION) -d $(BUILD) && \
	  echo "$(DAQP_SHA256)  $(BUILD)/$(DAQP).tar.gz" | sha256sum -c --quiet && \
	  tar -xzf $(BUILD)/$(DAQP).tar.gz -C $(BUILD); \
	fi
	cmake -S csrc -B $(BUILD)/fastqp -DCMAKE_BUILD_TYPE=Release \
	  -DPython_EXECUTABLE=$(abspath $(BIN)/python) \
	  -DDAQP_SOURCE_DIR=$(abspath $(BUILD)/$(DAQP)/csrc) \
	  -DAMBIT_OUTPUT_DIR=$(abspath ambit_lab/control/fast) >/dev/null
	cmake --build $(BUILD)/fastqp -j 2
	touch $@

# Debian's chromium for the workbench's browser test (Playwright drives it; no browser download).
# Installed when missing and we are root; otherwise the browser test skips and says why.
browser:
	@if [ ! -x /usr/bin/chromium ]; then \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq chromium; \
	  else echo "note: /usr/bin/chromium missing (apt-get install chromium); the browser test will skip"; fi; \
	fi

test: setup browser
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	AMBIT_REQUIRE_FAST=1 $(BIN)/pytest -n $(TEST_WORKERS) --dist loadfile

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: setup
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

workbench: setup
	$(BIN)/ambit app --robot r1 --data data/r1_demo

# JupyterLab on notebooks/: the jupytext percent scripts (*.py) open as notebooks (jupytext's
# contents manager and lab extension, installed with jupytext); outputs stay out of git
lab: setup
	$(BIN)/jupyter lab --notebook-dir=notebooks $$( [ "$$(id -u)" = 0 ] && echo --allow-root )

clean:
	rm -rf $(VENV) $(BUILD) .pytest_cache .ruff_cache .mypy_cache ambit_lab/control/fast/_fastqp*.so
