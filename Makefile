# Two entry points: `make demo` and `make test`. Both create .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test format bench clean venv

venv: $(STAMP)

# setup.py builds the two C extensions (synthesis/abstraction/_kernels.c,
# synthesis/examples/_scots_vehicle.c) in place
$(STAMP): pyproject.toml constraints.txt setup.py $(wildcard synthesis/*.h synthesis/*/*.c)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt torch==2.13.0
	$(BIN)/pip install --quiet -c constraints.txt -e ".[rl,dev,video,ray]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/abocd compare ABoCD-Tiles-v0 --budget demo --out runs/demo
	$(BIN)/abocd compare ABoCD-PaperTiles-v0 --budget demo --policies "" --out runs/demo-paper

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest

# the formatter's fixes, then the linter's (make test only checks)
format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python scripts/bench_abstraction.py --example scots-vehicle

clean:
	rm -rf $(VENV) runs .pytest_cache build synthesis/*/*.so
