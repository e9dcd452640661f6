"""Benchmark: a full-size crop plan per row of ``data/crops.csv``, as the crop report computes it,
against its previous implementations in the same run.

A crop plan is what a report of the batch computes: :func:`fracgrasp.harvest.plan.plan_harvest`
with its scene and sensitivity (the Q map, the arm check, the scene's map, the collision and
reach filters, the Monte Carlo of P(success), 300 samples of friction, stem radius, strength and
fruit size on the 20 best survivors, and the Sobol indices), as ``notebooks/07_crop_report.ipynb``
calls it.  Each row runs three ways:

* ``new``: the package as it is;
* ``old filter``: the collision filter before issue 21's rewrite
  (``benchmarks/bench_collisions.py``'s verbatim copy, every pair at every step, one pose at a
  time) in place of :func:`fracgrasp.scene.collisions.check_candidates`;
* ``per-sample MC``: the Monte Carlo with one engine call per sample and site group
  (``SceneRun(batched=False)``) instead of one per site group.

Each (row, way) runs in a fresh process (a report's kernel is one: no pyramid or edge cache
carried over), with ``OMP_NUM_THREADS=1``; the time is that process's CPU time
(``time.process_time``) from the row's models to the finished plan (imports excluded, they are
printed apart), and the collision filter's share of it.  The answers are compared:
``results()`` of the plans (every number to 1e-9 relative), the squeeze every sample needs
(largest relative difference) and P(success).  Full size: do not set ``FRACGRASP_QUICK``::

    .venv/bin/python benchmarks/bench_crop_plan.py            # every row
    .venv/bin/python benchmarks/bench_crop_plan.py tomato tomato_truss_robotiq
"""

from __future__ import annotations

import argparse
import math
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

GOAL_S = 10.0  # issue 21 §3: a crop plan in at most 10 s of one core


WAYS = ("new", "old_filter", "per_sample")


def _child(name: str, way: str, out: str) -> None:
    t0 = time.process_time()
    import functools

    from fracgrasp.crop.models import crop_models
    from fracgrasp.crop.table import read_crop_table
    from fracgrasp.harvest import scene_plan
    from fracgrasp.harvest.plan import plan_harvest

    sys.path.insert(0, str(Path(__file__).parent))
    import bench_collisions

    t_import = time.process_time() - t0
    if way == "old_filter":
        scene_plan.check_candidates = bench_collisions.old_check_candidates
    elif way == "per_sample":
        scene_plan.SceneRun = functools.partial(scene_plan.SceneRun, batched=False)
    spent = {"filter": 0.0}
    check = scene_plan.check_candidates

    def timed(*a, **k):
        t = time.process_time()
        try:
            return check(*a, **k)
        finally:
            spent["filter"] += time.process_time() - t

    scene_plan.check_candidates = timed
    rows = {r.name: r for r in read_crop_table()}
    t0 = time.process_time()
    m = crop_models(rows[name].validate())
    plan = plan_harvest(m, scene=True, sensitivity=True)
    t1 = time.process_time()
    sp = plan.scene
    robust = None if sp is None else sp.robust
    with open(out, "wb") as fh:
        pickle.dump(
            {
                "import": t_import,
                "total": t1 - t0,
                "filter": spent["filter"],
                "need": None if robust is None else robust.need,
                "p": None if robust is None else robust.p_success()[0],
                "results": plan.results(),
                "unavailable": dict(plan.unavailable),
            },
            fh,
        )


def _run(name: str, way: str) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env.pop("FRACGRASP_QUICK", None)
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "plan.pkl")
        cmd = [sys.executable, __file__, "--child", name, way, out]
        subprocess.run(cmd, env=env, check=True, stderr=subprocess.DEVNULL)
        with open(out, "rb") as fh:
            return pickle.load(fh)


def _max_rel(a, b) -> float:
    if a is None or b is None:
        return 0.0 if a is None and b is None else math.inf
    fa, fb = np.isfinite(a), np.isfinite(b)
    if not np.array_equal(fa, fb):
        return math.inf
    if not fa.any():
        return 0.0
    return float(np.max(np.abs(a[fa] - b[fa]) / np.abs(b[fa])))


TIMINGS = {"seconds"}
"""Keys of ``results()`` that are run times, not answers (the sensitivity's ``seconds``)."""


def _same(x, y) -> bool:
    """Equal JSON-like values, floats to 1e-9 relative (run times left out)."""
    if isinstance(x, dict) and isinstance(y, dict):
        return x.keys() == y.keys() and all(
            _same(v, y[k]) for k, v in x.items() if k not in TIMINGS
        )
    if isinstance(x, list | tuple) and isinstance(y, list | tuple):
        return len(x) == len(y) and all(_same(a, b) for a, b in zip(x, y, strict=True))
    if isinstance(x, float) and isinstance(y, float):
        return x == y or math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12)
    return bool(x == y)


def _p_same(a: dict, b: dict) -> bool:
    if a["p"] is None or b["p"] is None:
        return a["p"] is None and b["p"] is None
    return bool(np.all(np.abs(np.asarray(a["p"]) - np.asarray(b["p"])) <= 1e-9))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rows", nargs="*", help="crop names (default: every row)")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(*args.child)
        return 0
    from fracgrasp.crop.table import read_crop_table

    names = args.rows or [r.name for r in read_crop_table()]
    print(f"load at start {os.getloadavg()}  (CPU s of one core per crop plan, full size)")
    print(
        f"{'crop':22s} {'new s':>6s} {'(filter)':>8s} {'old filter s':>12s} {'(filter)':>8s} "
        f"{'ratio':>5s} {'per-sample MC s':>15s} {'ratio':>5s} {'need max rel':>12s} "
        f"{'results':>8s}  load"
    )
    worst, over, differ = 0.0, [], []
    for name in names:
        r = {way: _run(name, way) for way in WAYS}
        new, of, ps = r["new"], r["old_filter"], r["per_sample"]
        diff = max(_max_rel(new["need"], of["need"]), _max_rel(new["need"], ps["need"]))
        same = all(_p_same(new, o) and _same(new["results"], o["results"]) for o in (of, ps))
        worst = max(worst, diff)
        if new["total"] > GOAL_S:
            over.append(name)
        if not same:
            differ.append(name)
        print(
            f"{name:22s} {new['total']:6.2f} {new['filter']:8.2f} {of['total']:12.2f} "
            f"{of['filter']:8.2f} {of['total'] / new['total']:5.2f} {ps['total']:15.2f} "
            f"{ps['total'] / new['total']:5.2f} {diff:12.1e} {'same' if same else 'DIFFER':>8s}"
            f"  {os.getloadavg()[0]:.2f}",
            flush=True,
        )
        for way in ("old_filter", "per_sample"):
            a, b = r[way]["results"], new["results"]
            keys = [k for k in a.keys() | b.keys() if not _same(a.get(k), b.get(k))]
            for k in sorted(keys):
                print(f"    {way} {k}: {a.get(k)!r}\n    new {k}: {b.get(k)!r}")
    print(f"imports of the plan's modules (one fresh process): {new['import']:.2f} s CPU")
    print(f"largest relative difference in the squeeze needed: {worst:.1e} (goal <= 1e-9)")
    print(
        f"rows over {GOAL_S:.0f} s of one core (new): {', '.join(over) if over else 'none'}; "
        f"rows whose answers differ: {', '.join(differ) if differ else 'none'}; "
        f"load at end {os.getloadavg()}"
    )
    return 0 if worst <= 1e-9 and not differ else 1


if __name__ == "__main__":
    sys.exit(main())
