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

.PHONY: setup ext browser test lint format bench workbench lab g1-small clean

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

# The G1 replication at the small scale (results/g1/README.md), hours on two cores: 1000 oracle
# episodes, the four models (two at a time), the held-out set, then E4 (3 seeds), E1/E2 and E3.
# Run it again after a stop: the oracle and the experiments resume, trained models are kept.
# Everything goes under runs/ (the held-out set too); results/g1 and data/ change by hand after.
G1_RUN    ?= runs/e0_g1_1000
G1_MODELS ?= runs/models/g1_1000
G1_TRAIN  := --data $(G1_RUN)/oracle --shard $(G1_RUN)/shard --seed 0 --epochs 60 --patience 8 \
             --threads 1 --batch-size 512
G1_EXP    := --robot g1 --scale small --ckpt-dir $(G1_MODELS) --heldout $(G1_RUN)/heldout.json \
             --tuned results/tune/tuned.json --workers 2
g1-small: setup
	$(BIN)/ambit exp run e0 --robot g1 --scale small --out $(G1_RUN) --workers 2
	mkdir -p $(G1_MODELS)
	( test -f $(G1_MODELS)/cvae.pt || $(BIN)/ambit train --model cvae $(G1_TRAIN) --out $(G1_MODELS)/cvae.pt ) & \
	( test -f $(G1_MODELS)/cvae_nopreview.pt || $(BIN)/ambit train --model cvae --no-preview $(G1_TRAIN) \
	    --out $(G1_MODELS)/cvae_nopreview.pt ) & wait
	( test -f $(G1_MODELS)/flow.pt || $(BIN)/ambit train --model flow $(G1_TRAIN) --out $(G1_MODELS)/flow.pt ) & \
	( test -f $(G1_MODELS)/regressor.pt || $(BIN)/ambit train --model regressor $(G1_TRAIN) \
	    --out $(G1_MODELS)/regressor.pt ) & wait
	test -f $(G1_MODELS)/cvae.pt && test -f $(G1_MODELS)/cvae_nopreview.pt && test -f $(G1_MODELS)/flow.pt \
	    && test -f $(G1_MODELS)/regressor.pt
	$(BIN)/ambit exp heldout --data $(G1_RUN)/oracle --ckpt $(G1_MODELS)/cvae.pt --out $(G1_RUN)/heldout.json
	$(BIN)/ambit exp run e4 $(G1_EXP) --seeds 3 --rows ours,nopreview_soft,b1,b1_cap0.25,b1_cap0.4 \
	    --out runs/e4_g1_1000
	$(BIN)/ambit exp run e1e2 --robot g1 --scale small --data $(G1_RUN)/oracle --ckpt-dir $(G1_MODELS) \
	    --out runs/e1e2_g1_1000 --workers 2
	$(BIN)/ambit exp run e3 $(G1_EXP) --out runs/e3_g1_1000

# JupyterLab on notebooks/: the jupytext percent scripts (*.py) open as notebooks (jupytext's
# contents manager and lab extension, installed with jupytext); outputs stay out of git
lab: setup
	$(BIN)/jupyter lab --notebook-dir=notebooks $$( [ "$$(id -u)" = 0 ] && echo --allow-root )

clean:
	rm -rf $(VENV) $(BUILD) .pytest_cache .ruff_cache .mypy_cache ambit_lab/control/fast/_fastqp*.so
