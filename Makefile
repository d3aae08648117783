# Quick start: `make report` and `make test`. Each creates .venv when missing.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.docs-installed
CONFIG ?=
RATE ?=

.PHONY: install test test-slow report bench lint docs clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(PY) -m pip install --quiet -e '.[dev,docs]'
	touch $(DOCS_STAMP)

# One BLAS thread per process: the matrices are small, and two test workers (or the
# simulator's batch threads) already use both cores.
export OPENBLAS_NUM_THREADS ?= 1

# pytest keeps each test module's rewritten bytecode between runs unless the shell
# forbids bytecode files (PYTHONDONTWRITEBYTECODE): then every run rewrites all of them
# again, several seconds of processor time per test worker. The test targets allow it.
PYTEST := env -u PYTHONDONTWRITEBYTECODE $(PY) -m pytest

# The suite without the slow validation runs (what a change is checked with first).
test: $(STAMP)
	$(PYTEST) -q -n 2 --dist loadgroup -m "not slow" tests

# The slow validation runs (long simulations, whole-document builds); CI runs both.
test-slow: $(STAMP)
	$(PYTEST) -q -n 2 --dist loadgroup -m slow tests

report: $(STAMP)
	$(PY) -m reports.build $(if $(CONFIG),--config=$(CONFIG),) $(if $(RATE),--rate=$(RATE),) \
		$(if $(MAX_TIME),--max-time=$(MAX_TIME),)

bench: $(STAMP)
	$(PY) -m benchmarks.run

# The documentation site (docs/_build/html): offline, warnings are errors, the examples
# gallery runs and the performance page is generated from benchmarks/results/*.json.
docs: $(DOCS_STAMP)
	$(PY) -m sphinx -W --keep-going -b html docs docs/_build/html

# ruff, and the import contracts of pyproject.toml (the floors of toolkit/; also a test)
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/lint-imports

clean:
	rm -rf reports/out .pytest_cache docs/_build docs/api docs/gallery docs/performance.md
