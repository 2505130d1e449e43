# The two commands a new user types: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEVSTAMP := $(VENV)/.installed-dev

.PHONY: demo test test-slow test-all bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(BIN)/python requirements.lock pyproject.toml
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

$(DEVSTAMP): $(STAMP) requirements-dev.lock
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements-dev.lock
	touch $@

## demo: install, then certify every system in systems/ (writes proofs/ and reports/); those in
## systems/expected_failures/ must not verify (one run, so that reports/index.html lists them all)
EXPECTED_FAILURES := $(wildcard systems/expected_failures/*.sys)
demo: $(STAMP)
	$(BIN)/certify check systems/ $(if $(EXPECTED_FAILURES),--expect-failure systems/expected_failures/)

## test: install with test tools, lint, type-check the kernel, run the test suite on every core but the
## tests marked slow (each module of certify is exercised; the slow tier is `make test-slow`)
PYTEST := $(BIN)/python -m pytest -q -n auto
test: $(DEVSTAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy certify/kernel
	$(PYTEST) -m "not slow"

## test-slow: the tests marked slow (the demo end to end, the largest certificates generated afresh, the
## reports' layout in a browser); CI runs them after `make test`
test-slow: $(DEVSTAMP)
	$(PYTEST) -m slow

## test-all: every test, as CI runs them
test-all: test test-slow

## bench: certify against SumOfSquares.py on the same SOS problems, its stiff integration against RK45, the clearance check against the integration, the plant scenarios against RK45 with the clearance check's cost (see bench/README.md)
bench: $(STAMP)
	$(BIN)/pip install --quiet --disable-pip-version-check -r bench/requirements.lock
	$(BIN)/python bench/sos_vs_sumofsquares.py
	$(BIN)/python bench/stiff_sim.py
	$(BIN)/python bench/geometry.py
	$(BIN)/python bench/plant_sim.py

clean:
	rm -rf $(VENV) build *.egg-info
