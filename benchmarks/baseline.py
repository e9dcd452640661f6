"""The package at an earlier commit, for a benchmark's ``before`` side in the same run.

``package_at(commit)`` takes ``fracgrasp/`` out of git (``git archive``) into
``build/bench_baseline/<commit>/`` once, with a link to this checkout's ``data/`` (so both sides read
the same rows); a child process with that folder first on ``PYTHONPATH`` imports the old package.
Its numba cache stays in that folder, so only the first run compiles the old loops.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def package_at(commit: str) -> Path:
    """The folder that holds ``fracgrasp/`` as it was at ``commit`` (made once)."""
    full = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--verify", f"{commit}^{{commit}}"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    where = ROOT / "build" / "bench_baseline" / full[:12]
    if not (where / "fracgrasp" / "__init__.py").exists():
        where.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", full, "fracgrasp"], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
    if not (where / "data").exists():
        (where / "data").symlink_to(ROOT / "data")
    return where


def env_with(root: Path | None) -> dict:
    """This process's environment for a child: one thread, full size, ``root`` first on the path."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env.pop("FRACGRASP_QUICK", None)
    if root is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(root)] + [p for p in [os.environ.get("PYTHONPATH")] if p]
        )
    return env
