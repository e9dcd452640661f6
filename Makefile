# fracgrasp: the two commands a user needs are `make reproduce` and `make test`.
# Both build .venv from requirements.lock (exact versions) when it is missing or stale.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
NOTEBOOKS := $(sort $(wildcard notebooks/[0-9][0-9]_*.ipynb))
# No MPLBACKEND here: without a display matplotlib picks Agg by itself, and
# an exported Agg would stop papermill kernels from drawing figures inline.

.PHONY: venv browser test unit notebooks reproduce lab lint bench clean

venv: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

# The meshcat page test renders in a real headless browser (Debian's chromium).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian's chromium for the page test"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "chromium is missing: run 'sudo apt-get install chromium' (needed by tests/test_viewing.py)" >&2; exit 1; fi; }

## make test: lint, unit/property tests and doctests, then every notebook under nbmake (small-work switch on).
test: $(STAMP) browser
	$(PY) -m ruff check fracgrasp tests notebooks benchmarks
	FRACGRASP_QUICK=1 $(PY) -m pytest tests fracgrasp --doctest-modules
	FRACGRASP_QUICK=1 $(PY) -m pytest --nbmake --nbmake-timeout=600 $(NOTEBOOKS)

unit: $(STAMP)
	FRACGRASP_QUICK=1 $(PY) -m pytest tests

## make reproduce: execute every numbered notebook with papermill (outputs in build/), figures in figures/,
## then the crop batch: one HTML report per row of data/crops.csv and reports/index.html.
reproduce: $(STAMP)
	$(PY) -m fracgrasp reproduce
	$(PY) -m fracgrasp batch data/crops.csv --out reports/

## make bench: the Q-map fast path against one HiGHS LP and one cvxpy solve per candidate and direction.
bench: $(STAMP)
	OMP_NUM_THREADS=1 $(PY) benchmarks/bench_qmap.py

lab: $(STAMP)
	$(VENV)/bin/jupyter lab notebooks/

lint: $(STAMP)
	$(PY) -m ruff check fracgrasp tests notebooks benchmarks

clean:
	rm -rf build reports
