# semipark: `make run` sets up .venv and runs the default job; `make test` is what CI runs.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.semipark-installed
OUT    ?= out
PACKAGES := planner tracker vehicle scenarios

.PHONY: run test lint typecheck pytest notebooks docs bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,dask,notebooks,docs]"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/semipark track paper-perpendicular --out $(OUT) --gif

test: lint typecheck pytest notebooks docs

lint: $(STAMP)
	$(BIN)/ruff check $(PACKAGES) tests $(wildcard benchmarks notebooks)

typecheck: $(STAMP)
	$(BIN)/mypy $(PACKAGES)

# one worker per core; whole files per worker, so a module's planned fixtures are built once;
# the slowest tests are listed, to keep the suite within its budget
pytest: $(STAMP)
	$(BIN)/pytest -q -n auto --dist loadfile --durations=15

notebooks: $(STAMP)
	CI=$${CI:-1} $(BIN)/python notebooks/run_notebooks.py

# the site (MkDocs Material, API reference by mkdocstrings) into build/site; warnings fail it
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[dev,dask,notebooks,docs,bench]"
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(OUT) build/site .pytest_cache .mypy_cache .ruff_cache
