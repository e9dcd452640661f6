"""Benchmark: the two-contact map's support functions against the machine's flop rate (issue 21 §5).

The map is the Steel ring map of benchmarks/bench_engine.py (``2 contacts``): 25 sites x 20 rolls
canonical grasps x 20 azimuths = 10,000 candidates x 3 moment directions = 30,000 maximal
wrenches, 15-sided pyramids, 10 N per finger.  Its azimuths are rotations about O, so the engine
sees 500 distinct projected sets with 60 directions each.

* **flops per wrench** -- :func:`fracgrasp.grasping.engine.support_flops` counts the operations of
  the support-function path: per set, the two polygons' edges, the facet normals of edge
  pairs scaled by ``1 / h``, the polygons' planes; per direction, ``a_j . d`` and the running
  maximum over the facets.  Per wrench: ``set_flops * sets / wrenches + direction_flops``.
  The count assumes ``V_i V_j / 2`` facets per set; the map's sets have fewer (counted here from
  Qhull's facets of each sum), so the benchmark also gives the limit of the flops executed.
* **flop rate** -- one core's, measured in this run: the best of ``--repeat`` numpy matmuls of
  two ``--matmul``-square float64 matrices (``2 n^3`` flops).
* **the limit** -- flops per wrench at that rate; every time below is also given as a multiple
  of it.  Every time here, the matmul's too, is CPU time (``time.process_time``: all threads,
  none of the time another process has the core, which on the shared 2-core machine made the
  wall-clock flop rate swing from 18 to 48 GFlop/s between runs).  Times are the best of
  ``--repeat`` (``support_reach``: of ``4 --repeat``):

  - ``support_reach`` -- :func:`fracgrasp.grasping.engine.support_reach` on the points and
    directions the engine passes it (recorded from one engine call), on the compiled path
    (numba, :mod:`fracgrasp.grasping.kernels`) and on the numpy path (``FRACGRASP_NUMBA=0``);
  - ``max_wrench_batch`` -- the whole engine call on the 500 grasps (force programs, placed
    directions, set keys, the flat-set check), both paths.

Answers of the two paths are compared (largest relative difference), and the engine's against
HiGHS on ``--lp-subset`` candidates.  Exit status 1 if they differ beyond 1e-9::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_limit.py
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

import fracgrasp as fg
from fracgrasp.grasping import engine, kernels

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_engine import TASKS, candidates  # noqa: E402


def flop_rate(n: int, repeat: int) -> float:
    """Flops per second of a float64 ``n x n`` matmul, best of ``repeat``."""
    rng = np.random.default_rng(0)
    a, b = rng.random((n, n)), rng.random((n, n))
    a @ b  # warm the BLAS
    best = min(_timed(lambda: a @ b)[0] for _ in range(repeat))
    return 2.0 * n**3 / best


def _timed(fn):
    t0 = time.process_time()
    out = fn()
    return time.process_time() - t0, out


def _on_path(compiled: bool, fn, repeat: int):
    """Best time of ``repeat`` calls of ``fn`` with the compiled loops on or off, and its answer."""
    old = os.environ.get(kernels.ENV_SWITCH)
    os.environ[kernels.ENV_SWITCH] = "1" if compiled else "0"
    try:
        runs = [_timed(fn) for _ in range(repeat)]
    finally:
        if old is None:
            os.environ.pop(kernels.ENV_SWITCH)
        else:
            os.environ[kernels.ENV_SWITCH] = old
    return min(t for t, _ in runs), runs[0][1]


def recorded_support_inputs(grasps, R, t):
    """The ``(points, directions, data)`` the engine hands :func:`support_reach` for this map."""
    seen = []
    original = engine.support_reach

    def record(points, directions, data=None):
        seen.append((points, directions, data))
        return original(points, directions, data)

    engine.support_reach = record
    try:
        engine.max_wrench_batch(grasps, (R, t), TASKS, "moment", method="support")
    finally:
        engine.support_reach = original
    (points, directions, data) = seen[0]
    return points, directions, data


def facets_per_set(points) -> float:
    """Mean number of facets of the sets' Minkowski sums ``sum_i conv{0, X_i}`` (Qhull, coplanar
    triangles merged by their rounded planes): the facets the support functions keep."""
    counts = []
    for g in range(points[0].shape[0]):
        total = np.zeros((1, 3))
        for p in points:
            total = (total[:, None, :] + np.vstack([np.zeros(3), p[g]])[None]).reshape(-1, 3)
        eq = ConvexHull(total).equations
        eq = eq / np.abs(eq[:, 3:]).clip(1e-300)
        counts.append(len(np.unique(np.round(eq, 6), axis=0)))
    return float(np.mean(counts))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="repetitions of each timing (best kept)")
    ap.add_argument("--matmul", type=int, default=1500, help="matrix size of the flop-rate matmul")
    ap.add_argument("--lp-subset", type=int, default=100, help="HiGHS on the first N candidates")
    args = ap.parse_args(argv)
    print(f"load average before: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    print(f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")
    rate = flop_rate(args.matmul, args.repeat)
    print(
        f"flop rate: {rate / 1e9:.1f} GFlop/s ({args.matmul}^2 float64 matmul, best of {args.repeat})"
    )

    grasps, R, t = candidates(2)
    points, dirs, data = recorded_support_inputs(grasps, R, t)
    n_sets, n_dirs = dirs.shape[:2]
    n_wrench = len(grasps) * R.shape[1] * len(TASKS)
    set_flops, dir_flops = engine.support_flops([p.shape[1] for p in points])
    per_wrench = (set_flops * n_sets + dir_flops * n_wrench) / n_wrench
    limit_us = per_wrench / rate * 1e6
    print(
        f"map: {n_wrench} maximal wrenches, {n_sets} distinct sets x {n_dirs} directions; "
        f"{set_flops} flops per set + {dir_flops} per direction = {per_wrench:.0f} flops per "
        f"wrench; limit {limit_us * 1e3:.1f} ns per wrench"
    )
    n_fac = facets_per_set(points)
    counted_facets = dir_flops // 6  # support_flops: 6 flops per facet and direction
    executed = per_wrench - dir_flops + 6 * 4 * math.ceil(n_fac / 4)  # facets padded to fours
    limit_exec_us = executed / rate * 1e6
    print(
        f"facets per set: {n_fac:.1f} on average (Qhull), {counted_facets} counted; the flops "
        f"executed are about {executed:.0f} per wrench, limit {limit_exec_us * 1e3:.1f} ns"
    )
    paths = [True, False] if kernels.available() else [False]
    rows, answers = [], {}
    for compiled in paths:
        name = "numba" if compiled else "numpy"
        t_s, s = _on_path(
            compiled, lambda: engine.support_reach(points, dirs, data), 4 * args.repeat
        )
        t_b, res = _on_path(
            compiled,
            lambda: engine.max_wrench_batch(grasps, (R, t), TASKS, "moment"),
            max(2, args.repeat // 2),
        )
        answers[name] = (s, res.values)
        for what, sec in (("support_reach", t_s), ("max_wrench_batch", t_b)):
            us = sec / n_wrench * 1e6
            rows.append((name, what, sec, us, us / limit_us, us / limit_exec_us, res.method))
    print(
        f"{'path':<6} {'timed':<17} {'CPU s':>8} {'us/wrench':>10} {'x limit':>8} "
        f"{'x executed':>10}  method"
    )
    for name, what, sec, us, mult, mult_exec, method in rows:
        print(f"{name:<6} {what:<17} {sec:8.4f} {us:10.3f} {mult:8.1f} {mult_exec:10.1f}  {method}")
    worst = 0.0
    if len(answers) == 2:
        for k in range(2):
            a, b = answers["numba"][k], answers["numpy"][k]
            fin = np.isfinite(b)
            worst = max(
                worst, float(np.max(np.abs(a[fin] - b[fin]) / np.maximum(np.abs(b[fin]), 1e-300)))
            )
        print(f"numba against numpy: largest relative difference {worst:.1e}")
    values = answers["numba" if len(answers) == 2 else "numpy"][1]
    ref, got = [], []
    for k in range(args.lp_subset):
        g, j = divmod(k, R.shape[1])
        gk = grasps[g].moved(R[g, j], t[g, j])
        ref.append([fg.max_wrench(gk, d, "moment").value for d in TASKS])
        got.append(values[g, j])
    ref, got = np.array(ref), np.array(got)
    rel = float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1e-12)))
    print(
        f"engine against HiGHS on {args.lp_subset} candidates x 3: largest relative difference {rel:.1e}"
    )
    print(f"load average after: {os.getloadavg()[0]:.2f} (1 min)")
    if max(worst, rel) > 1e-9:
        print("ANSWERS DIFFER beyond 1e-9")
        raise SystemExit(1)


if __name__ == "__main__":
    main()
