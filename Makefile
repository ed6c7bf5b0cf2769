# The two commands of the README: `make demo` and `make test`. Both create ./.venv on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test bench clean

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

bench: $(STAMP)
	$(BIN)/python bench/parse.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
