"""Benchmark: the numpy path's batched simplex against the package at an earlier commit.

The cases are benchmarks/bench_engine.py's tips in general position (issue 21 §4): ``sphere 3``
.. ``sphere 6``, one grasp of 3 to 6 tips on a 30 mm sphere in 10,000 random placements x 3
moment directions (30,000 LPs), which the engine solves by the batched simplex; on the numpy
path (``FRACGRASP_NUMBA=0``) per-contact normal limits go to the bounded-variable simplex
(:func:`fracgrasp.grasping.simplex._bounded_chunk`); ``sphere 4 budget`` (a 20 N total) and
``sphere CRS`` (actuator limits) to the tableau (:func:`fracgrasp.grasping.simplex._simplex_chunk`).  Each side is the whole
:func:`fracgrasp.grasping.engine.max_wrench_batch` call on the numpy path, in a child process of
its own (:mod:`baseline`: ``--baseline COMMIT``'s package first on the path, or this checkout's),
its best CPU time (``time.process_time``) of ``--repeat`` calls after one untimed call.  Each of
``--rounds`` rounds runs both sides of every case one after the other (the order alternating
from round to round), so a neighbour's burst on the shared cores meets both sides of a ratio
alike; the summary gives each case's speed-up (baseline / this checkout) round by round and its
median, the answers' largest relative difference (finite entries; the infinite and NaN ones
must be the same) and the load.  Exit status 1 if the answers differ beyond 1e-13::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_bounded_simplex.py --baseline 9ffe946
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baseline import env_with, package_at  # noqa: E402

CASES = ("sphere 3", "sphere 4", "sphere 5", "sphere 6", "sphere 4 budget", "sphere CRS")
TOL = 1e-13
"""Largest relative difference of the answers allowed (round-off of a reordered operation)."""


def child(out: str, name: str, repeat: int) -> None:
    """In a child process: the best CPU time of ``repeat`` numpy-path engine calls on case
    ``name`` (after one untimed call), its answers and the package's folder, into ``out``."""
    from bench_engine import TASKS, case_batch

    from fracgrasp.grasping import engine, kernels

    assert not kernels.enabled(), "the child runs the numpy path (FRACGRASP_NUMBA=0)"
    grasps, R, t, comp = case_batch(name)
    res = engine.max_wrench_batch(grasps, (R, t), TASKS, comp)
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        engine.max_wrench_batch(grasps, (R, t), TASKS, comp)
        best = min(best, time.process_time() - t0)
    np.savez(out, seconds=best, values=res.values, origin=str(Path(engine.__file__).parent))


def run_side(root: Path | None, name: str, repeat: int) -> tuple[float, np.ndarray, str]:
    """``(seconds, values, package folder)`` of :func:`child` with the package at ``root`` (None:
    this checkout's)."""
    env = env_with(root)
    env["FRACGRASP_NUMBA"] = "0"
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "side.npz")
        cmd = [sys.executable, str(Path(__file__).resolve()), "--child", out, name, str(repeat)]
        subprocess.run(cmd, env=env, check=True, cwd=tmp)
        with np.load(out) as z:
            return float(z["seconds"]), z["values"], str(z["origin"])


def largest_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative difference of the finite entries; inf when the non-finite ones differ."""
    fin = np.isfinite(a)
    if not np.array_equal(fin, np.isfinite(b)) or not np.array_equal(np.isnan(a), np.isnan(b)):
        return float("inf")
    if not np.array_equal(a[~fin & ~np.isnan(a)], b[~fin & ~np.isnan(b)]):
        return float("inf")
    if not fin.any():
        return 0.0
    scale = np.maximum(np.abs(a[fin]), 1e-300)
    return float(np.max(np.abs(a[fin] - b[fin]) / scale))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="the commit whose package is the baseline (required)")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of both sides of every case")
    ap.add_argument("--repeat", type=int, default=3, help="calls per timing (best kept)")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated bench_engine cases")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.child[0], args.child[1], int(args.child[2]))
        return 0
    if not args.baseline:
        ap.error("--baseline COMMIT is required")
    root = package_at(args.baseline)
    cases = args.cases.split(",")
    print(f"load average before: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    print(f"numpy path (FRACGRASP_NUMBA=0), whole engine call, best of {args.repeat} per side")
    gains: dict[str, list] = {c: [] for c in cases}
    worst = 0.0
    for rnd in range(args.rounds):
        for name in cases:
            sides = [root, None] if rnd % 2 == 0 else [None, root]
            got = {str(s): run_side(s, name, args.repeat) for s in sides}
            (sec_b, val_b, where_b), (sec_n, val_n, where_n) = got[str(root)], got["None"]
            diff = largest_difference(val_b, val_n)
            worst = max(worst, diff)
            gains[name].append(sec_b / sec_n)
            print(
                f"round {rnd + 1} {name:15s} baseline {sec_b:.3f} s  this {sec_n:.3f} s  "
                f"speed-up {sec_b / sec_n:.3f}  largest difference {diff:.1e}  "
                f"load {os.getloadavg()[0]:.2f}",
                flush=True,
            )
    print(f"baseline {args.baseline} from {where_b}; this checkout from {where_n}")
    for name in cases:
        g = gains[name]
        print(
            f"{name:15s} speed-up median {statistics.median(g):.3f} (rounds: "
            + ", ".join(f"{v:.3f}" for v in g)
            + ")"
        )
    print(f"answers' largest relative difference {worst:.1e} (allowed {TOL:.0e})")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0 if worst <= TOL else 1


if __name__ == "__main__":
    sys.exit(main())
