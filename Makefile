# One-command set-up: every target creates .venv and installs the pinned package if needed.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
CORES  ?= 2

.PHONY: run test test-all lint report synth verify benchmark clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/snakemake --cores $(CORES)

# the default suite on $(CORES) pytest-xdist workers (tests are independent of order and of each other's files)
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(CORES)

# static checks of the Python code (pyproject.toml [tool.ruff], [tool.mypy]) and of the rules' formatting
lint: $(STAMP)
	$(BIN)/ruff format --check src tests workflow/scripts benchmarks
	$(BIN)/ruff check src tests workflow/scripts benchmarks
	$(BIN)/mypy
	$(BIN)/snakefmt --check workflow/Snakefile workflow/rules

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m ''

# The report reads the results and the front page (rule summarize_findings): bring them up to date first.
report: $(STAMP)
	$(BIN)/snakemake --cores $(CORES)
	$(BIN)/snakemake --cores $(CORES) --report results/report.html

synth: $(STAMP)
	$(BIN)/cardiocal synth

verify: $(STAMP)
	$(BIN)/cardiocal verify

clean:
	rm -rf results .snakemake
