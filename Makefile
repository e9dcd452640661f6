# fracgrasp: the two commands a user needs are `make reproduce` and `make test`;
# `make docs` builds the documentation site and `make lab` opens JupyterLab.
# All build .venv from requirements.lock (exact versions) when it is missing or stale.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
NOTEBOOKS := $(sort $(wildcard notebooks/[0-9][0-9]_*.ipynb))
LINT_PATHS := fracgrasp tests notebooks benchmarks docs $(wildcard tools)
# The docs show each notebook as executed under the small-work switch; a copy is
# re-executed when its notebook, the package or the data change.  Sphinx rereads every page
# (-E): pages that include README.md and the like would otherwise go stale.
DOCS_EXECUTED := build/docs-notebooks/.executed
PACKAGE_FILES := $(shell find fracgrasp -name "*.py" -not -path "*/__pycache__/*") $(shell find data -type f 2>/dev/null)
SPHINX := $(PY) -m sphinx -b html -E -W --keep-going -q -d build/docs-doctrees docs build/docs
# JupyterLab refuses to start as root without --allow-root; root is the usual user in containers.
LAB_ARGS ?=
ALLOW_ROOT := $(if $(filter 0,$(shell id -u)),--allow-root,)
# No MPLBACKEND here: without a display matplotlib picks Agg by itself, and
# an exported Agg would stop papermill kernels from drawing figures inline.

.PHONY: venv numba-cache browser test test-slow unit notebooks reproduce reproduce-notebooks reproduce-batch docs docs-site lab lint bench clean \
	lint-ruff lint-format lint-types lint-structure

venv: $(STAMP)

# uv installs the lock's exact versions as pip would, downloading and compiling to bytecode in
# parallel: on a fresh clone ~1 min against pip's ~4 min.  pip only installs uv itself, at a pinned
# version.  The bytecode is compiled at install, as pip does, since an environment that sets
# PYTHONDONTWRITEBYTECODE=1 (this project's machines do) would otherwise compile every module it
# imports from source in every process: 9.4 s against 3.2 s to import the stack.
UV_VERSION := 0.13.15
UV := $(VENV)/bin/uv

$(STAMP): requirements.lock pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet uv==$(UV_VERSION)
	$(UV) pip install --quiet --python $(PY) --compile-bytecode -r requirements.lock
	$(UV) pip install --quiet --python $(PY) --no-deps --no-build-isolation -e .
	touch $(STAMP)

# numba compiles the engine's loops (fracgrasp.grasping.kernels) on first use and caches them on disk
# next to the package; compiled once here, before steps and workers start several processes at once
# that would each compile them (tens of seconds each).  Without numba it does nothing.  A stamp
# records that the cache is as new as the loops and the environment, so that make unit, make
# reproduce and make test-slow do not start a process to find that out (~4 s before their steps).
# (A cache deleted by hand costs speed, not results: each process then compiles the loops it uses.)
NUMBA_CACHE := build/numba-cache.stamp
numba-cache: $(NUMBA_CACHE)
$(NUMBA_CACHE): fracgrasp/grasping/kernels.py $(STAMP)
	@$(PY) -c "from fracgrasp.grasping import kernels; print(f'numba cache: {kernels.warm():.1f} s')"
	@mkdir -p $(@D) && touch $@

# The browser tests (meshcat pages, the docs site, JupyterLab) drive Debian's chromium headless,
# through its headless-only build when that is installed too (chromium-headless-shell: the same
# Chromium, the docs pages for 0.55-0.7x the CPU; tests/chromium.py).  As root both are installed when
# one is missing, one apt-get each (a Debian without the shell still gets chromium); without the
# shell the tests run in chromium, only slower.
BROWSER_PACKAGES := chromium chromium-headless-shell
browser:
	@command -v chromium >/dev/null 2>&1 && command -v chromium-headless-shell >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian's $(BROWSER_PACKAGES) for the page tests"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium-headless-shell >/dev/null; \
	  fi; \
	  command -v chromium >/dev/null 2>&1 || { echo "chromium is missing: run 'sudo apt-get install $(BROWSER_PACKAGES)' (needed by the browser tests)" >&2; exit 1; }; \
	  command -v chromium-headless-shell >/dev/null 2>&1 || echo "chromium-headless-shell is missing: the browser tests run in chromium, slower ('sudo apt-get install chromium-headless-shell')"; }

## make test: lint (ruff, format, mypy, structure), unit/property tests and doctests, every notebook
## executed once (its copy feeds the docs), the docs with warnings as errors, the browser tiers (docs
## pages, JupyterLab), then the physics tests and notebook 09 under two round-off seeds and the
## BLAS-deciding tests under another OpenBLAS core type.  Every step runs even when an earlier one
## failed (make -k), so one run shows every failure; make test fails if any step did.  The steps run
## two at a time (TEST_JOBS, the machine's two cores; each step's output whole when it ends, -Otarget)
## and each prints its wall time and the clock when it ended ("[step: N s, ended HH:MM:SS]").
## make test-slow: the slow tier, the long cross-checks (the agreement study of 200 grasps, whole maps,
## batch runs, every hypothesis example), each of which has a representative in make test's default
## tier, under another OpenBLAS core type.  CI (.ci/run) runs make test, then make test-slow.

# make test runs in three phases, two jobs at a time:
#   1. the environment; then numba compiles the engine's loops (one core) while lint runs, and
#      chromium is installed if it is missing;
#   2. the notebooks (test-notebooks), two at a time, longest first;
#   3. two lanes of about equal length, each its steps one after another: TEST_LANE_PAGES (the docs
#      from phase 2's executed notebooks, then their pages in Chromium) and TEST_LANE_CHECKS.
# The phases are explicit because make's own -j order is not: with every step in one make -j2, it
# started Sphinx only after all the other steps had started, and the docs' chain (Sphinx, then
# test-browser) ended alone on one core, 60 s after the rest.  The lanes' lengths are the steps'
# seconds in a fresh-clone make test (each step prints its own); rebalance them when those change.
# A lane's steps run one make each, in order; steps joined by + share one make (test-docs and
# test-browser both need the site: one make builds it once).
TEST_LANE_PAGES := test-docs+test-browser test-lab test-perturbed-2
TEST_LANE_CHECKS := test-unit test-coretype-default test-perturbed-1
TEST_STEPS := lint test-notebooks $(subst +, ,$(TEST_LANE_PAGES) $(TEST_LANE_CHECKS))
TEST_JOBS ?= 2
# Another CPU changes the last digits of every number (BLAS kernels, SIMD paths).  The physics
# tests and notebook 09 run again with every MuJoCo input moved by 1e-9 relative under each seed of
# PERTURB_SEEDS (FRACGRASP_PERTURB, fracgrasp.core.config), the k-th seed with the k-th of
# OTHER_CORETYPES's OpenBLAS kernels, and the slow tier and the BLAS-deciding files run with the
# first of them: a claim that holds under these holds on a user's CPU.  (Prescott and SandyBridge
# run on any x86-64 made since 2011 and change the last digits of BLAS results.)
PERTURB_SEEDS ?= 1 2
OTHER_CORETYPES ?= Prescott SandyBridge
OTHER_CORETYPE := $(firstword $(OTHER_CORETYPES))
PHYSICS_TESTS := tests/test_physics.py tests/test_soft_finger.py tests/test_elliptic_friction.py
# The slow tier (make test-slow: the long cross-checks, each with a representative in the default
# tier, which test-unit runs with the machine's own kernels) runs only under OTHER_CORETYPE, so it
# costs no test run of its own with the machine's kernels.  Of the
# default tier it repeats the files whose code takes a decision from BLAS results, where another
# kernel's last digit could flip it: rank and span from an SVD (quality.task_rows, the agreement
# study's projected directions, the engine's projected sets, the simplex's pivots); MuJoCo against
# those LPs (PHYSICS_TESTS) runs under both other kernels in the round-off runs.  The other
# default-tier files compare numbers with tolerances far above round-off, or test formats, files,
# processes and pages; repeating them (~30 s) would find nothing.
CORETYPE_TESTS := tests/test_quality.py tests/test_max_wrench_continuity.py \
	tests/test_engine.py tests/test_engine_elliptic.py tests/test_engine_robust.py \
	tests/test_bounded_simplex.py
CORETYPE := OPENBLAS_CORETYPE=$(OTHER_CORETYPE) FRACGRASP_QUICK=1 OMP_NUM_THREADS=1
# pytest without the plugins that only nbmake's notebook runs and async tests would use (nbmake,
# anyio: ~0.7 s of CPU a process to load); the runs that execute notebooks through nbmake keep them
PYTEST := $(PY) -m pytest -p no:nbmake -p no:anyio
# $(call timed,COMMAND): echo COMMAND, run it, print the step's wall time whatever it returns.
timed = @t0=$$(date +%s); trap 'echo "[$@: $$(( $$(date +%s) - t0 )) s, ended $$(date +%T)]"' EXIT; echo '$(1)'; $(1)
# The environment and the browser install at the same time (pip and apt-get both wait on the network),
# then numba compiles the engine's loops once (numba-cache) before the steps start several processes;
# lint needs neither, so it runs beside them.  Without the environment nothing else can run.
test:
	@status=0; \
	$(MAKE) --no-print-directory -k -j$(TEST_JOBS) -Otarget numba-cache browser lint || status=1; \
	test -f $(STAMP) || exit 1; \
	$(MAKE) --no-print-directory -k -j$(TEST_JOBS) -Otarget test-notebooks || status=1; \
	$(MAKE) --no-print-directory -k -j$(TEST_JOBS) test-lane-pages test-lane-checks || status=1; \
	exit $$status

# A lane's steps one after another, in its order, each in its own make, every one even when an
# earlier one failed.  (In one make, -k and a step still waiting on another's prerequisite let
# make start the next step instead: it ran test-lab and test-perturbed-2 before test-browser.
# A sub-make with -j1 would keep the order but interleave its lines with the other lane's.  The
# + marks the recipe as make's own, so the steps get the jobserver and -Otarget holds: without it
# make did not see the $(MAKE) inside $(call) and the two lanes' lines interleaved.)
lane = +@status=0; for step in $(1); do \
	$(MAKE) --no-print-directory -k -Otarget $$(echo $$step | tr + ' ') || status=1; done; exit $$status
test-lane-pages:
	$(call lane,$(TEST_LANE_PAGES))
test-lane-checks:
	$(call lane,$(TEST_LANE_CHECKS))

test-slow: numba-cache
	@$(MAKE) --no-print-directory -k -j$(TEST_JOBS) -Otarget $(SLOW_STEPS)

# One seed a job, so that make runs the two at once; physics tests and notebook 09 in one pytest,
# seed k under the k-th kernel of OTHER_CORETYPES (seed 1 under Prescott, seed 2 under SandyBridge).
test-perturbed: $(addprefix test-perturbed-,$(PERTURB_SEEDS))
$(addprefix test-perturbed-,$(PERTURB_SEEDS)): test-perturbed-%: $(STAMP)
	$(call timed,FRACGRASP_PERTURB=$* OPENBLAS_CORETYPE=$(word $*,$(OTHER_CORETYPES)) FRACGRASP_QUICK=1 $(PY) -m pytest -q -m "not slow" $(PHYSICS_TESTS) --nbmake --nbmake-timeout=600 notebooks/09_physics_check.ipynb)

# The slow tier as two jobs of about equal length: its batch files (processes and kernels:
# SLOW_BATCH_TESTS) and its other files.
SLOW_STEPS := test-coretype-slow test-coretype-slow-batch
SLOW_BATCH_TESTS := tests/test_batch.py tests/test_batch_faults.py
test-coretype-slow: $(STAMP)
	$(call timed,$(CORETYPE) $(PYTEST) tests -q -m "slow and not browser and not notebook" $(addprefix --ignore=,$(SLOW_BATCH_TESTS)))
test-coretype-slow-batch: $(STAMP)
	$(call timed,$(CORETYPE) $(PYTEST) -q -m "slow and not browser and not notebook" $(SLOW_BATCH_TESTS))
test-coretype-default: $(STAMP)
	$(call timed,$(CORETYPE) $(PYTEST) -q -m "not slow and not browser and not notebook" $(CORETYPE_TESTS))

# the default and notebook tiers and the doctests, with this machine's kernels (slow: make test-slow);
# make unit runs the same without the notebook tier, in two processes (make test's steps already
# keep both cores busy, so here it is one process: no module is imported or set up twice)
test-unit: $(STAMP)
	$(call timed,FRACGRASP_QUICK=1 OMP_NUM_THREADS=1 $(PYTEST) tests fracgrasp --doctest-modules -m "not browser and not slow")

# Each notebook runs once, into build/docs-notebooks: that it ran is the check, and its executed
# copy is the docs page.
test-notebooks: $(DOCS_EXECUTED)
	@echo "every numbered notebook ran (quick mode) into build/docs-notebooks"

test-docs: docs

# the site as sphinx left it (--keep-going writes every page even when a warning fails the build);
# the files that hold browser tests, by name: `pytest tests -m browser` would import every test
# module (and what they import) to keep a few (collection 11 s -> 4 s of CPU)
BROWSER_TESTS := $(filter-out tests/test_lab.py,$(shell grep -l "mark.browser" tests/test_*.py))
test-browser: docs-site
	$(call timed,FRACGRASP_QUICK=1 $(PY) -m pytest -m browser $(BROWSER_TESTS))

test-lab: $(STAMP)
	$(call timed,FRACGRASP_QUICK=1 $(PY) -m pytest tests/test_lab.py -m browser)

# The unit tier and the package's doctests (as test-unit runs them, without the notebook tier)
# as two pytest processes at once, one a core, each a set of whole files (FRACGRASP_TEST_SHARD,
# tests/conftest.py, balanced by the seconds in tests/shard_weights.json): in one process the tier
# takes ~110 s of CPU (1,200 tests, none above ~5 s: a long tail, not a few slow tests to mark).
# Whole files, so that each test module is imported and its fixtures built in one shard only.
UNIT_SHARDS := 0 1
unit: numba-cache
	@$(MAKE) --no-print-directory -j2 -Otarget $(addprefix unit-shard-,$(UNIT_SHARDS))

$(addprefix unit-shard-,$(UNIT_SHARDS)): unit-shard-%: $(STAMP)
	FRACGRASP_TEST_SHARD=$*/$(words $(UNIT_SHARDS)) FRACGRASP_QUICK=1 OMP_NUM_THREADS=1 $(PYTEST) tests fracgrasp --doctest-modules -m "not slow and not browser and not notebook"

# here, below the names they use (.PHONY expands its list where it stands); static pattern rules,
# since make looks for no implicit rule of a phony target
.PHONY: $(TEST_STEPS) test-lane-pages test-lane-checks $(SLOW_STEPS) $(addprefix test-perturbed-,$(PERTURB_SEEDS)) \
	$(addprefix unit-shard-,$(UNIT_SHARDS))

## make reproduce: execute every numbered notebook with papermill (outputs in build/), figures in figures/,
## and the crop batch: one HTML report per row of data/crops.csv and reports/index.html.
## The two are independent, so they run at the same time; their lines stream as they come (a line
## as each notebook starts and ends, and as each crop's report ends), and a failure is printed once,
## as it happens, in one line; make reproduce fails if either does.
reproduce: numba-cache
	$(MAKE) --no-print-directory -j2 reproduce-notebooks reproduce-batch

reproduce-notebooks: $(STAMP)
	$(PY) -m fracgrasp reproduce

reproduce-batch: $(STAMP)
	$(PY) -m fracgrasp batch data/crops.csv --out reports/

## make bench: the Q-map fast path against one HiGHS LP and one cvxpy solve per candidate and direction.
bench: $(STAMP)
	OMP_NUM_THREADS=1 $(PY) benchmarks/bench_qmap.py

## make docs: the documentation site in build/docs, offline (notebooks executed in quick mode first).
docs: docs-site
	@exit $$(cat build/docs-sphinx.status)
	@echo "documentation site: build/docs/index.html"

# sphinx's exit status is kept, so that test-browser checks the pages that a warning did not stop
docs-site: $(STAMP) $(DOCS_EXECUTED)
	rm -rf build/docs  # no page of a removed module or notebook survives
	@t0=$$(date +%s); echo '$(SPHINX)'; $(SPHINX); echo $$? > build/docs-sphinx.status; \
	echo "[sphinx: $$(( $$(date +%s) - t0 )) s, ended $$(date +%T)]"

# The notebooks run in one process, TEST_JOBS at a time, longest first, in warm kernels (the stack
# imported once a worker, not once a notebook); after a change only the notebooks whose copy is out
# of date: all of them when the package, the data or the environment changed ($? holds one of
# them), else the notebooks edited since the last complete run.  A run with a failure leaves the
# stamp as it was, so the next run executes the same notebooks again.
$(DOCS_EXECUTED): $(NOTEBOOKS) $(PACKAGE_FILES) $(STAMP)
	@mkdir -p $(@D)
	FRACGRASP_QUICK=1 $(PY) docs/run_notebooks.py --workers $(TEST_JOBS) $(@D) \
	  $(if $(filter-out $(NOTEBOOKS),$?),$(NOTEBOOKS),$?)
	@touch $@

## make lab: JupyterLab on notebooks/ (as root too); e.g. make lab LAB_ARGS="--ip=0.0.0.0 --no-browser"
lab: $(STAMP)
	$(VENV)/bin/jupyter lab --ServerApp.root_dir=notebooks $(ALLOW_ROOT) $(LAB_ARGS)

## make lint: ruff check, ruff format --check, mypy on the package, and the structure measures.
lint: lint-ruff lint-format lint-types lint-structure

lint-ruff: $(STAMP)
	$(PY) -m ruff check $(LINT_PATHS)

lint-format: $(STAMP)
	$(PY) -m ruff format --check $(LINT_PATHS)

lint-types: $(STAMP)
	$(PY) -m mypy

# tools/structure.py checks the floors of issue 19 (imports only go down, no cycles) and reports sizes
lint-structure: $(STAMP)
	@if [ -f tools/structure.py ]; then echo "$(PY) tools/structure.py"; $(PY) tools/structure.py; \
	else echo "tools/structure.py not found: structure measures skipped"; fi

clean:
	rm -rf build reports docs/api docs/notebooks docs/figures
