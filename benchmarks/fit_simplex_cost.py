"""Measurement behind ``fracgrasp.grasping.engine.SIMPLEX_FLOP_COST``: the time of one simplex flop
in units of one support-function flop, on the compiled and the numpy path.

For the ring maps of benchmarks/bench_engine.py (2 and 4 contacts: 500 sets x 60 directions) and
its sphere cases (3-6 tips: 10,000 sets x 3 directions), the engine runs with each method forced
('support', 'simplex'), on each path, CPU time best of ``--repeat``.  Each time is divided by its
flop count (:func:`fracgrasp.grasping.engine.support_flops` per set and direction,
:func:`fracgrasp.grasping.engine.simplex_flops` per LP), and the ratio of the two is the factor
'auto' weighs the simplex's flops by.  The script prints each case's factor, the method 'auto'
picks, the faster one measured, and per path the geometric mean of the factors and the interval
of constants for which 'auto' picks the faster method in every case (the constant is set to
its geometric middle: the choice only matters near the crossover, where the factors differ).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/fit_simplex_cost.py
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

import fracgrasp as fg
from fracgrasp.grasping import engine, kernels
from fracgrasp.grasping.engine import max_wrench_batch, simplex_flops, support_flops

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_engine import TASKS, case_batch  # noqa: E402

CASES = ("2 contacts", "4 contacts", "sphere 3", "sphere 4", "sphere 5", "sphere 6")


def _time(batch, method: str, repeat: int) -> tuple[float, object]:
    grasps, R, t, comp = batch
    max_wrench_batch(grasps, (R[:, :10], t[:, :10]), TASKS, comp, method=method)  # compile
    best, res = math.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        res = max_wrench_batch(grasps, (R, t), TASKS, comp, method=method)
        best = min(best, time.process_time() - t0)
    return best, res


def _flops(batch) -> tuple[float, float]:
    """Support flops of the batch (its distinct sets and directions) and simplex flops (per LP)."""
    grasps, R, t, _ = batch
    prog = fg.force_program(grasps[0])
    G, N = R.shape[:2]
    gidx = np.repeat(np.arange(G), N)
    t_c = np.einsum("gnji,gnj->gni", R, t).reshape(-1, 3)
    # the moment rows of a placement are the canonical grasp's about R^T t: one set per (g, R^T t)
    n_sets = len(np.unique(np.column_stack([gidx, np.round(t_c, 12)]), axis=0))
    p, m = prog.A_ub.shape
    blocks = [m // p] * p
    set_f, dir_f = support_flops(blocks)
    n_lp = G * N * len(TASKS)
    return n_sets * set_f + n_lp * dir_f, n_lp * simplex_flops(3, p, m)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--cases", default=",".join(CASES))
    args = ap.parse_args(argv)
    print(f"load average before: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    paths = ["compiled", "numpy"] if kernels.available() else ["numpy"]
    print(
        f"{'case':<12} {'path':<9} {'support s':>9} {'simplex s':>9} {'factor':>7} "
        f"{'auto':<8} {'faster':<8} {'diff':>8}"
    )
    factors: dict = {p: [] for p in paths}
    bounds: dict = {p: [0.0, math.inf] for p in paths}  # constants that pick the faster method
    for name in args.cases.split(","):
        batch = case_batch(name.strip())
        f_sup, f_sim = _flops(batch)
        for path in paths:
            os.environ[kernels.ENV_SWITCH] = "1" if path == "compiled" else "0"
            t_sup, r_sup = _time(batch, "support", args.repeat)
            t_sim, r_sim = _time(batch, "simplex", args.repeat)
            auto = max_wrench_batch(batch[0], batch[1:3], TASKS, batch[3]).method
            factor = (t_sim / f_sim) / (t_sup / f_sup)
            factors[path].append(factor)
            a, b = r_sup.values, r_sim.values
            diff = float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12)))
            faster = "support" if t_sup < t_sim else "simplex"
            # auto takes the support functions when f_sup <= cost * f_sim
            if faster == "support":
                bounds[path][0] = max(bounds[path][0], f_sup / f_sim)
            else:
                bounds[path][1] = min(bounds[path][1], f_sup / f_sim)
            print(
                f"{name:<12} {path:<9} {t_sup:9.3f} {t_sim:9.3f} {factor:7.2f} {auto:<8} "
                f"{faster:<8} {diff:8.1e}",
                flush=True,
            )
    os.environ.pop(kernels.ENV_SWITCH, None)
    for path in paths:
        f = np.array(factors[path])
        lo, hi = bounds[path]
        print(
            f"{path}: factor geometric mean {math.exp(np.log(f).mean()):.2f} "
            f"(range {f.min():.2f}-{f.max():.2f}); 'auto' picks the faster method in every "
            f"case for a constant in [{lo:.2f}, {hi:.2f}) (geometric middle "
            f"{math.sqrt(lo * hi):.2f}); SIMPLEX_FLOP_COST now {engine.SIMPLEX_FLOP_COST[path]}"
        )
    print(f"load average after: {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
