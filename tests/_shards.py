"""Which test files a shard of ``make unit`` runs (``FRACGRASP_TEST_SHARD=k/n``, tests/conftest.py).

Whole files go to a shard, so that a shard imports (collects) only its own test modules and
builds each module's fixtures once: with every other test to each shard, both shards imported
every test module and built every module fixture, ~50 s of CPU more than one process.  The files
are shared out longest first, each to the shard with the least work so far (LPT), by their
seconds in :data:`WEIGHTS_FILE`; a file missing there counts as the median file of its folder.
The weights only balance the shards: stale ones make one shard longer, never leave a test out.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Iterable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
"""The repository root: the files are named relative to it (``tests/test_x.py``)."""

WEIGHTS_FILE = Path(__file__).with_name("shard_weights.json")
"""Seconds of each file's selected tests in one process at low load; regenerate with
``pytest tests fracgrasp --doctest-modules -m "not slow and not browser and not notebook"
--durations=0 > d.txt`` and ``python tests/_shards.py d.txt``."""


SHARED = (
    ("tests/test_riglogs.py", "tests/test_plots.py", "tests/test_rigsim.py"),
    ("tests/test_robots.py", "tests/test_grippers.py"),
    ("tests/test_conic_data.py", "tests/test_quality.py", "tests/test_planner.py"),
)
"""Files that share a session's one-off work, each group to one shard so that it is done once:
the shipped rig logs (``shipped_rig_logs_read``, tests/conftest.py, ~0.6 s), the Panda model
(``panda_robot``, ~0.6 s), and cvxpy (the files that check cones through it; its import is
~0.7 s, which a rig-log fit with a PD constraint pays in other files too)."""


def parse_shard(text: str) -> tuple[int, int]:
    """``"k/n"`` as ``(k, n)``, 0 <= k < n; anything else is refused with the variable named."""
    try:
        k, n = (int(x) for x in text.split("/"))
    except ValueError:
        k, n = -1, 0
    if not 0 <= k < n:
        raise ValueError(f"FRACGRASP_TEST_SHARD must be k/n with 0 <= k < n, got {text!r}")
    return k, n


def load_weights(path: Path = WEIGHTS_FILE) -> dict[str, float]:
    """The weights table, or an empty one when the file is missing."""
    if not path.is_file():
        return {}
    return {str(k): float(v) for k, v in json.loads(path.read_text()).items()}


def assign(
    files: Iterable[str], n: int, weights: dict[str, float], groups: Iterable[Iterable[str]] = ()
) -> dict[str, int]:
    """Each file's shard (0 .. n-1): longest first to the least loaded shard (ties: lowest k).

    The files of one of ``groups`` (those among ``files``) go together, as one file of their
    summed weight.

    >>> assign(["a", "b", "c", "d"], 2, {"a": 5.0, "b": 3.0, "c": 2.0, "d": 1.0})
    {'a': 0, 'b': 1, 'c': 1, 'd': 0}
    >>> assign(["a", "b", "c", "d"], 2, {"a": 5.0, "b": 3.0, "c": 2.0, "d": 1.0}, [("b", "d")])
    {'a': 0, 'b': 1, 'c': 1, 'd': 1}
    """
    names = sorted(set(files))
    w = {f: weights.get(f, default_weight(f, weights)) for f in names}
    unit_of = {f: (f,) for f in names}
    for group in groups:
        members = tuple(sorted({f for f in group if f in w}))
        twice = [f for f in members if len(unit_of[f]) > 1]
        if twice:
            raise ValueError(f"groups: {twice} in more than one group")
        unit_of.update((f, members) for f in members)
    units = sorted(set(unit_of.values()), key=lambda u: (-sum(w[f] for f in u), u))
    load = [0.0] * n
    shard: dict[str, int] = {}
    for unit in units:
        k = min(range(n), key=lambda i: (load[i], i))
        shard.update((f, k) for f in unit)
        load[k] += sum(w[f] for f in unit)
    return {f: shard[f] for f in names}


def default_weight(name: str, weights: dict[str, float]) -> float:
    """The weight of a file missing from the table: the median of its folder's files there
    (a test file added since, or a package module without doctests), 1 when there are none.

    >>> default_weight("tests/new.py", {"tests/a.py": 1.0, "tests/b.py": 3.0, "pkg/m.py": 0.0})
    2.0
    """
    top = name.split("/")[0]
    same = [v for f, v in weights.items() if f.split("/")[0] == top]
    return statistics.median(same) if same else 1.0


def candidate_files(root: Path = ROOT) -> list[str]:
    """Every file a unit run collects: the test modules and the package's modules (doctests)."""
    tests = sorted((root / "tests").glob("test_*.py"))
    package = sorted((root / "fracgrasp").rglob("*.py"))
    return [p.relative_to(root).as_posix() for p in tests + package]


def relative(path: Path, root: Path = ROOT) -> str | None:
    """``path`` relative to the root as the table names it, or None outside the root."""
    try:
        return Path(path).resolve().relative_to(root).as_posix()
    except ValueError:
        return None


def weights_from_profile(text: str) -> dict[str, float]:
    """Per-file seconds from pytest's ``--durations=0`` lines (``1.23s call tests/x.py::t``).

    >>> weights_from_profile("1.50s call tests/a.py::t1\\n0.25s setup tests/a.py::t2\\nnoise")
    {'tests/a.py': 1.75}
    """
    out: dict[str, float] = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) < 2 or "::" not in parts[-1]:
            continue
        try:
            seconds = float(parts[0].removesuffix("s"))
        except ValueError:
            continue
        name = parts[-1].split("::")[0]
        out[name] = out.get(name, 0.0) + seconds
    return {k: round(v, 2) for k, v in sorted(out.items())}


if __name__ == "__main__":
    import sys

    table = weights_from_profile(Path(sys.argv[1]).read_text())
    WEIGHTS_FILE.write_text(json.dumps(table, indent=1) + "\n")
    print(f"{len(table)} files, {sum(table.values()):.1f} s of CPU -> {WEIGHTS_FILE}")
