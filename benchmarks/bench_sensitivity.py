"""Benchmark: the plan sensitivity (Sobol indices and flips) of every row of ``data/crops.csv``.

For each row: its full-size plan (:func:`fracgrasp.harvest.plan.plan_harvest`, no arm, no scene;
the baseline), then :func:`fracgrasp.harvest.sensitivity.plan_sensitivity` on that plan at the
full size (256 Saltelli base samples, ``256 (D + 2)`` evaluations, 17-point sweeps) and the
quick size (32, 9 points; what ``FRACGRASP_QUICK=1`` takes).  Printed per row: the wall and CPU
seconds of each, the sensitivity's time as a multiple of the plan's, and what calling the
planner once per sample would cost (the plan's time times the evaluations), and the fast
model's stem (``beam``, or ``joint`` on an abscission row: the joint's closed forms and its
calibrated inputs, :func:`fracgrasp.harvest.sensitivity.joint_inputs`).  The goal is at
most 3 s per row at full size (issue 18 §7's ceiling is 30 s); the load is printed before and
after, since the machine is shared.  Run it at full size (do not set ``FRACGRASP_QUICK``)::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_sensitivity.py            # every row
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_sensitivity.py tomato apple
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

GOAL_S = 3.0
SIZES = {"full": (256, 17), "quick": (32, 9)}


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("crops", nargs="*", help="row names (default: every row)")
    args = parser.parse_args()
    t0 = time.perf_counter()
    from fracgrasp.crop.models import crop_models
    from fracgrasp.crop.table import read_crop_table
    from fracgrasp.harvest.plan import plan_harvest
    from fracgrasp.harvest.sensitivity import SensitivityOptions, plan_sensitivity

    print(f"imports {time.perf_counter() - t0:.2f} s; load {os.getloadavg()}")
    rows = [r for r in read_crop_table() if not args.crops or r.name in args.crops]
    print(
        f"{'crop':22s} {'plan s':>7s} | {'size':5s} {'evals':>6s} {'wall s':>7s} {'cpu s':>6s}"
        f" {'x plan':>7s} {'planner/sample s':>16s} | model, top input, flips"
    )
    worst = 0.0
    for rec in rows:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = crop_models(rec.validate())
            plan_harvest(m, arm=False)  # warm the caches and the compiled kernels once
            plan, plan_s, _ = _timed(lambda m=m: plan_harvest(m, arm=False))
            for size, (n, points) in SIZES.items():
                opts = SensitivityOptions(samples=n, sweep_points=points)
                res, wall, cpu = _timed(
                    lambda o=opts, m=m, p=plan: plan_sensitivity(m, p.q_map, p.strategies, o)
                )
                r = res.results()
                if size == "full":
                    worst = max(worst, wall)
                top = r["top_inputs"][0]["input"] if r["top_inputs"] else "-"
                stem = "joint" if r["stem_model"] == "abscission" else "beam"
                print(
                    f"{rec.name:22s} {plan_s:7.2f} | {size:5s} {r['samples']:6d} {wall:7.2f}"
                    f" {cpu:6.2f} {wall / plan_s:7.1f} {plan_s * r['samples']:16.0f} |"
                    f" {stem}, {top}, {len(r['flips'])}"
                )
    print(f"slowest full-size row {worst:.2f} s (goal {GOAL_S:g} s); load {os.getloadavg()}")


if __name__ == "__main__":
    main()
