# Every target builds the virtual environment first when it is missing or stale.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEMO_OUT := demo_output

.PHONY: demo test lint format golden bench docs clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/haulcli validate-model

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check haulcli tests benchmarks
	$(BIN)/ruff format --check haulcli tests benchmarks

format: $(STAMP)
	$(BIN)/ruff format haulcli tests benchmarks
	$(BIN)/ruff check --fix haulcli tests benchmarks

golden: $(STAMP)
	$(BIN)/python tests/make_golden.py

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_analyze.py

docs: $(STAMP)
	$(BIN)/python docs/make_cli_reference.py

clean:
	rm -rf $(VENV) $(DEMO_OUT) .pytest_cache .ruff_cache build *.egg-info
