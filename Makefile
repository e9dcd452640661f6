# fracgrasp: the two commands a user needs are `make reproduce` and `make test`.
# Both build .venv from requirements.lock (exact versions) when it is missing or stale.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
NOTEBOOKS := $(sort $(wildcard notebooks/[0-9][0-9]_*.ipynb))
# Batch runs never open windows.
export MPLBACKEND := Agg

.PHONY: venv test unit notebooks reproduce lab lint clean

venv: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

## make test: unit and property tests, then every notebook under nbmake (small-work switch on).
test: $(STAMP)
	FRACGRASP_QUICK=1 $(PY) -m pytest tests
	FRACGRASP_QUICK=1 $(PY) -m pytest --nbmake --nbmake-timeout=600 $(NOTEBOOKS)

unit: $(STAMP)
	FRACGRASP_QUICK=1 $(PY) -m pytest tests

## make reproduce: execute every numbered notebook with papermill (outputs in build/), figures in figures/.
reproduce: $(STAMP)
	$(PY) -m fracgrasp reproduce

lab: $(STAMP)
	$(VENV)/bin/jupyter lab notebooks/

lint: $(STAMP)
	$(PY) -m ruff check fracgrasp tests notebooks benchmarks

clean:
	rm -rf build reports
