# Quick start: `make explore` runs the main job, `make test` the test suite.
# Both create the virtual environment .venv on first use and install tslp into it (editable).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.tslp-installed

.PHONY: explore test test-all duplicates bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet torch==2.13.0  # the CPU wheel; an unpinned torch pulls CUDA
	$(BIN)/python -m pip install --quiet -e '.[dev,ray]'
	touch $(STAMP)

explore: $(STAMP)
	$(BIN)/tslp explore --sampler antipodal --prior gqcnn

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m ''

duplicates: $(STAMP)  # repeated blocks of code (pylint's similarity checker, set up in pyproject.toml)
	$(BIN)/python -m pylint tslp_core plugins examples

bench: $(STAMP)
	for script in benchmarks/*.py; do $(BIN)/python $$script || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info
