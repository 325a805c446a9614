# The two commands: `make demo` and `make test`. Both set up .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint format samples bench picture clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,dev]"
	@touch $(STAMP)

demo: $(STAMP)
	$(BIN)/rotosynth demo

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile  # both cores; a module's tests on one

lint: $(STAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check . && $(BIN)/lint-imports

format: $(STAMP)
	$(BIN)/ruff format . && $(BIN)/ruff check --fix .

samples: $(STAMP)
	$(BIN)/python -m pipeline.film.samples

picture: demo
	$(BIN)/python docs/picture.py demo_out -o docs/before_after.png

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[bench]"
	$(BIN)/python benchmarks/render.py

clean:
	rm -rf $(VENV) demo_out
