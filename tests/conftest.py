"""Shared factories for the paper's objects (Table 1): materials and sections.

Small named fixtures; grasp fixtures for the three objects are added by the
modules that need them.  ``computed`` shares a result that several tests (or
runs) compute alike, such as the agreement study or a failure-motion case.
"""

from __future__ import annotations

import gc
import hashlib
import os
import pickle
import sys
import warnings
from pathlib import Path

# The package and the test modules keep their bytecode (__pycache__, ignored by git) from run to
# run even where PYTHONDONTWRITEBYTECODE=1 (this project's machines set it): without it every
# pytest process compiled the package and rewrote the asserts of every test module it imported
# anew, ~6 s of a make unit shard's ~11 s collection.  The stack's bytecode is compiled at
# install (make venv); this only lets the files of the checkout be cached too.
sys.dont_write_bytecode = False

import _shards  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

import fracgrasp as fg  # noqa: E402
from fracgrasp.core import paths  # noqa: E402
from fracgrasp.friction.rigsim import RIG_LOG_DIR  # noqa: E402
from fracgrasp.reports.batch import code_fingerprint  # noqa: E402
from fracgrasp.robots import models as robots  # noqa: E402

# Property tests run the same examples on every machine (CI included): a
# failure is then reproducible from the commit alone, and a busy 2-core
# machine never turns a slow example into a deadline error.
settings.register_profile("fracgrasp", deadline=None, derandomize=True, print_blob=True)
settings.load_profile("fracgrasp")

# The cyclic collector's full walks visit every object alive, and most are the package's and its
# stack's modules, functions and classes, imported here and while test modules are collected:
# frozen (gc.freeze, here and once collection is done) they stay alive as they would, and are
# no longer walked (shard 0/2 of make unit: its collections 2.3 -> 1.2 s of CPU, load ~3.5).
# Objects the tests make are collected as before.
gc.freeze()


@pytest.hookimpl(trylast=True)
def pytest_collection_finish(session):
    """What collection imported is frozen too (see :func:`gc.freeze` above)."""
    gc.freeze()


def _shard() -> tuple[int | None, dict[str, int] | None]:
    """``FRACGRASP_TEST_SHARD=k/n``: k and each candidate file's shard (None, None without it)."""
    text = os.environ.get("FRACGRASP_TEST_SHARD")
    if not text:
        return None, None
    try:
        k, n = _shards.parse_shard(text)
    except ValueError as exc:
        raise pytest.UsageError(str(exc)) from None
    return k, _shards.assign(_shards.candidate_files(), n, _shards.load_weights(), _shards.SHARED)


SHARD, SHARD_FILES = _shard()
"""This process runs shard SHARD's files (tests/_shards.py) when FRACGRASP_TEST_SHARD is set."""


def pytest_ignore_collect(collection_path, config):
    """A test module of another shard is not even imported (its imports and fixtures cost)."""
    if SHARD_FILES is None:
        return None
    name = _shards.relative(collection_path)
    if name in SHARD_FILES and SHARD_FILES[name] != SHARD:
        return True
    return None


@pytest.hookimpl(trylast=True)  # after -m and -k have deselected theirs
def pytest_collection_modifyitems(config, items):
    """``FRACGRASP_TEST_SHARD=k/n`` keeps the tests of the k-th (0-based) of n sets of files.

    ``make unit`` runs the tier as two such processes at once, one a core: its ~1,200 tests are
    a long tail that no slow mark removes.  Whole files go to a shard (tests/_shards.py, balanced
    by measured seconds), so each module is imported and its fixtures built in one shard only;
    doctests of the package (collected by both) go by their module the same way.  A file that
    is in no table (new since the process started) runs in shard 0.
    """
    if SHARD_FILES is None:
        return
    mine = [SHARD_FILES.get(_shards.relative(t.path) or "", 0) == SHARD for t in items]
    config.hook.pytest_deselected(items=[t for t, m in zip(items, mine, strict=True) if not m])
    items[:] = [t for t, m in zip(items, mine, strict=True) if m]


@pytest.fixture(scope="session")
def materials():
    """Table 1 materials, keyed 'steel', 'wood', 'tomato'."""
    return fg.load_materials()


@pytest.fixture(scope="session")
def steel(materials):
    """Table 1 Steel: ductile, E = 207 GPa, S_y = 220 MPa."""
    return materials["steel"]


@pytest.fixture(scope="session")
def wood(materials):
    """Table 1 Wood: brittle, E = 8.9 GPa, S_u = 40 MPa."""
    return materials["wood"]


@pytest.fixture(scope="session")
def tomato(materials):
    """Table 1 Tomato stem: brittle, E = 0.7 GPa, S_u = 30 MPa."""
    return materials["tomato"]


@pytest.fixture(scope="session")
def steel_section():
    """Steel round beam, radius 3 mm."""
    return fg.paper_section("steel")


@pytest.fixture(scope="session")
def wood_section():
    """Wood square beam, 7 mm x 7 mm."""
    return fg.paper_section("wood")


@pytest.fixture(scope="session")
def tomato_section():
    """Tomato stem, radius 1.5 mm."""
    return fg.paper_section("tomato")


@pytest.fixture(scope="session")
def shipped_rig_logs_read():
    """The shipped rig logs (``data/rig_logs``) as read once a session (~0.6 s; test_riglogs,
    test_plots and test_rigsim read the same files) and every warning the reading raised:
    ``(logs, warnings)``.  Module fixtures shared them before, so no test changes them."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        logs = fg.load_rig_logs(RIG_LOG_DIR)
    return logs, tuple(caught)


@pytest.fixture(scope="session")
def shipped_rig_logs(shipped_rig_logs_read):
    """The shipped rig logs and their sliding table (:func:`shipped_rig_logs_read`)."""
    logs, _ = shipped_rig_logs_read
    return logs, fg.sliding_table(logs)


@pytest.fixture(scope="session")
def panda_robot():
    """The Franka Panda of ``example-robot-data`` with its contact frames (``load_panda``), loaded
    once a session (~0.65 s of CPU; test_robots and test_grippers use it, and read it only)."""
    return robots.load_panda()


COMPUTED = Path(os.environ.get("FRACGRASP_TEST_CACHE") or paths.BUILD / "test-cache")
"""Where ``computed`` keeps its results between runs (``make clean`` removes it);
``FRACGRASP_TEST_CACHE`` names another folder (an empty one times a fresh clone's run)."""

NUMERIC_ENVIRONMENT = (
    "FRACGRASP_QUICK",
    "FRACGRASP_PERTURB",
    "OPENBLAS_CORETYPE",
    "OMP_NUM_THREADS",
)
"""Variables that change computed numbers besides the code: the small-work switch, the round-off
seed and the BLAS kernels (``make test`` runs some tests under each), and BLAS threads."""


@pytest.fixture(scope="session")
def computed():
    """``computed(name, function, *args, **kwargs)``: ``function(*args, **kwargs)``, computed once.

    Once per session, and once on disk under ``build/test-cache`` for the same code
    (``code_fingerprint``: every package source and ``requirements.lock``), interpreter, the same
    :data:`NUMERIC_ENVIRONMENT`, ``name`` and arguments; a changed source computes it again.
    Each call returns a fresh copy (unpickled), so a test that changes it changes no other test's.
    The fingerprint is taken once a session (other people edit the package while tests run).
    """
    base = hashlib.sha256(f"{code_fingerprint()} {sys.executable} {sys.version}".encode())
    for var in NUMERIC_ENVIRONMENT:
        base.update(f"{var}={os.environ.get(var, '')};".encode())
    memo: dict[str, bytes] = {}

    def get(name, function, *args, **kwargs):
        h = base.copy()
        h.update(repr((name, args, sorted(kwargs.items()))).encode())
        path = COMPUTED / f"{name}-{h.hexdigest()[:20]}.pickle"
        if path.name not in memo:
            try:
                memo[path.name] = path.read_bytes()
                pickle.loads(memo[path.name])  # a file from an interrupted write is computed again
            except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError):
                memo[path.name] = pickle.dumps(function(*args, **kwargs))
                COMPUTED.mkdir(parents=True, exist_ok=True)
                partial = path.with_suffix(f".{os.getpid()}.partial")
                partial.write_bytes(memo[path.name])
                partial.replace(path)  # whole or not at all, also with two runs at once
        return pickle.loads(memo[path.name])

    return get
