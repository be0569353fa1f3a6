# Every target builds the virtual environment first when it is missing or stale.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEMO_OUT := demo_output

.PHONY: demo test fuzz lint format samples golden bench docs clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/haulcli analyze sample_logs/cycle.csv --out $(DEMO_OUT) --plot --report
	$(BIN)/haulcli analyze sample_logs/cycle.csv --out $(DEMO_OUT)/oilsand --ground oilsand --plot
	@echo "Outputs are in $(DEMO_OUT)/ (oil-sand run in $(DEMO_OUT)/oilsand/)"

# The whole suite on two worker processes (pytest-xdist; a module's tests on one worker,
# so its module fixtures are made once), then the ten slowest tests. Compiled bytecode is
# written and used again even where the environment says not to (PYTHONDONTWRITEBYTECODE):
# else every worker rewrites and compiles every test module, and every haulcli process a
# test starts compiles haulcli, on every run.
test: $(STAMP)
	env -u PYTHONDONTWRITEBYTECODE $(BIN)/python -m pytest -q -n 2 --dist loadfile --durations=10

# The fuzz tests and the haul-cycle properties with many more cases than make test runs
# (random ones, not the suite's fixed 20 a property); HAULCLI_FUZZ_EXAMPLES scales them
# (tests/helpers.py:cases).
fuzz: $(STAMP)
	HAULCLI_FUZZ_EXAMPLES=$${HAULCLI_FUZZ_EXAMPLES:-2000} $(BIN)/python -m pytest -q \
		tests/test_fuzz.py \
		tests/test_learned_levels.py::test_scaled_or_offset_pressures_give_the_same_cycles \
		tests/test_learned_levels.py::test_trucks_heavier_or_lighter_empty_have_every_cycle \
		--hypothesis-show-statistics

lint: $(STAMP)
	$(BIN)/ruff check haulcli tests benchmarks docs
	$(BIN)/ruff format --check haulcli tests benchmarks docs
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format haulcli tests benchmarks docs
	$(BIN)/ruff check --fix haulcli tests benchmarks docs

samples: $(STAMP)
	$(BIN)/haulcli sample --duration 1000 --seed 7 --out sample_logs/cycle.csv
	$(BIN)/haulcli sample --duration 1000 --seed 7 --out sample_logs/cycle_parquet.parquet
	$(BIN)/haulcli sample --duration 1000 --seed 7 --layout long --out sample_logs/cycle_long.csv
	$(BIN)/haulcli sample --duration 1000 --seed 7 --fault all --out sample_logs/cycle_faulty.csv
	$(BIN)/haulcli sample --duration 6000 --seed 7 --layout trend --out sample_logs/cycle_trend.csv

golden: $(STAMP)
	$(BIN)/python tests/make_golden.py

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_analyze.py
	$(BIN)/python benchmarks/bench_threads.py
	$(BIN)/python benchmarks/bench_batch.py
	$(BIN)/python benchmarks/bench_dask.py
	$(BIN)/python benchmarks/bench_rerun.py

# haulcli batch on a dask cluster (a scheduler and two single-threaded workers started as
# docs/scaling.md says, or SCHEDULER=tcp://HOST:8786) beside --jobs 1 and --jobs 2.
.PHONY: bench-dask
bench-dask: $(STAMP)
	$(BIN)/python benchmarks/bench_dask.py $(if $(SCHEDULER),--scheduler $(SCHEDULER))

# A re-run of haulcli batch over LOGS short day logs (1000 unless given) of which one
# changed, against a from-scratch build of the fleet tables (see docs/scaling.md).
.PHONY: bench-rerun
bench-rerun: $(STAMP)
	$(BIN)/python benchmarks/bench_rerun.py $(if $(LOGS),--logs $(LOGS))

docs: $(STAMP)
	$(BIN)/python docs/make_cli_reference.py

clean:
	rm -rf $(VENV) $(DEMO_OUT) .pytest_cache .ruff_cache build *.egg-info
