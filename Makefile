# The two commands of the README: `make demo` and `make test`. Both create ./.venv on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test fuzz bench bench-deps clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[all]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/vrtool info fixtures/scenes/valid/constructs.vrscene
	$(BIN)/vrtool info fixtures/scenes/valid/includes/root.vrscene
	$(BIN)/vrtool verify fixtures/scenes/valid/*.vrscene fixtures/scenes/valid/includes/root.vrscene
	$(BIN)/vrtool fmt --check fixtures/scenes/valid/includes/materials.vrscene
	$(BIN)/vrtool schema RenderView
	$(BIN)/vrtool lint --exit-zero --statistics fixtures/scenes/valid
	$(BIN)/vrtool lint --exit-zero fixtures/scenes/valid/payloads.vrscene
	$(BIN)/vrtool demo vrtool_demo

test: $(STAMP)
	$(BIN)/python -m pytest

# the long fuzzing run (the suite runs a short one): every fuzzer with FUZZ_EXAMPLES examples each,
# random (not derandomized), under a 4 GB address-space cap so that a memory bomb fails its example
FUZZ_EXAMPLES ?= 5000
fuzz: $(STAMP)
	ulimit -v 4194304; VRTOOL_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/python -m pytest tests/fuzz -x

bench: $(STAMP)
	$(BIN)/python bench/parse.py

# what the other benchmarks need beyond the tests: Mitsuba 3 and pyinstrument in .venv, and the
# Mitsuba 3.5.2 venv that runs llvm_ad_rgb on this machine's LLVM (see bench/render.py)
bench-deps: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[all,bench]'
	$(PYTHON) -m venv bench/_data/mitsuba35
	bench/_data/mitsuba35/bin/python -m pip install --quiet mitsuba==3.5.2 drjit==0.4.6 numpy

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
