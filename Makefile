# semipark: `make run` sets up .venv and runs the default job; `make test` is what CI runs.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.semipark-installed
OUT    ?= out
PACKAGES := planner tracker vehicle scenarios

.PHONY: run test lint typecheck pytest notebooks bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,dask,notebooks]"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/semipark track paper-perpendicular --out $(OUT) --gif

test: lint typecheck pytest notebooks

lint: $(STAMP)
	$(BIN)/ruff check $(PACKAGES) tests $(wildcard benchmarks notebooks)

typecheck: $(STAMP)
	$(BIN)/mypy $(PACKAGES)

pytest: $(STAMP)
	$(BIN)/pytest -q

notebooks: $(STAMP)
	CI=$${CI:-1} $(BIN)/python notebooks/run_notebooks.py

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[dev,dask,notebooks,bench]"
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(OUT) .pytest_cache .mypy_cache .ruff_cache
