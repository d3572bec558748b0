# The two set-up commands of the README: `make run` and `make test`.
# Each creates .venv and installs the package with what it needs.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
CASES  := acceleration acceleration_wear braking braking_wear

.PHONY: run test test-slow lint bench docs sweep clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	@mkdir -p output
	@for c in $(CASES); do $(VENV)/bin/shaftpad run cases/$$c.toml -o output/$$c.nc || exit 1; done
	$(VENV)/bin/shaftpad plot output --kind paper -o output
	$(VENV)/bin/shaftpad run cases/steel_shaft_bronze_bush.toml -o output/steel_shaft_bronze_bush.nc

test: $(STAMP)
	$(VENV)/bin/ruff check src tests cases benchmarks
	$(PY) -m pytest

test-slow: $(STAMP)
	$(PY) -m pytest -m slow

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests cases benchmarks

# the solver speed benchmark (several minutes; not part of `make test`)
bench: $(STAMP)
	$(PY) benchmarks/bench_solvers.py

# the wear / contact-loss sweep (about a minute on 2 cores; not part of `make run`)
sweep: $(STAMP)
	@mkdir -p output
	$(VENV)/bin/shaftpad sweep cases/sweep_wear_contact_loss.toml -o output/sweep_wear_contact_loss.nc --figure output/sweep_wear_contact_loss.png

# regenerate docs/: the paper's figures shown in the README (from the results of `make run`)
# and the pages written from the code (docs/cli/*.md, docs/parameters.md)
docs: run
	$(VENV)/bin/shaftpad plot output --kind paper -o docs
	$(PY) docs/generate.py

clean:
	rm -rf $(VENV) build src/*.egg-info
