"""Benchmark: a full-size crop plan per row of ``data/crops.csv``, as the crop report computes it,
against its previous implementations in the same run.

A crop plan is what a report of the batch computes: :func:`fracgrasp.harvest.plan.plan_harvest`
with its scene and sensitivity (the Q map, the arm check, the scene's map, the collision and
reach filters, the Monte Carlo of P(success), 300 samples of friction, stem radius, strength and
fruit size on the 20 best survivors, and the Sobol indices), as ``notebooks/07_crop_report.ipynb``
calls it.  Each row runs in these ways (``--ways``):

* ``new``: the package as it is in this checkout (or at ``--new``, a commit taken out as the
  baseline is: other engineers' unsaved edits, and the numba caches they invalidate, then stay out);
* ``before``: the package at ``--baseline`` (a commit; default :data:`BASELINE`, the last commit
  before issue 21's per-crop plan work), taken out of git into ``build/bench_baseline/<commit>/``
  (``git archive``; the data folder is this checkout's, so both read the same rows) and put first
  on the child's ``PYTHONPATH``;
* ``per_sample``: the package as it is, with the Monte Carlo's per-sample engine calls
  (``SceneRun(batched=False)``: one engine call per sample and site group, each sample's pyramid
  built from its own friction), the reference of the batched path;
* ``old_filter`` (not run unless asked): the package as it is with the collision filter before
  issue 21's rewrite (``benchmarks/bench_collisions.py``'s verbatim copy).

Each (row, way) runs in a fresh process (a report's kernel is one: no pyramid, edge or map memo
carried over), with ``OMP_NUM_THREADS=1``; the time is that process's CPU time
(``time.process_time``) from the row's models to the finished plan (imports excluded, they are
printed apart), and the collision filter's share of it.  Before the rows, one untimed plan of the
first row per package version compiles or loads every numba loop a plan uses, so a cache another
change left stale (or the baseline's first run) is not billed to a row.  The answers are compared with ``new``'s: ``results()`` of the
plans (every number to 1e-9 relative, every string and flag equal: the strategy, the grasps, the
warnings), the squeeze every Monte Carlo sample needs (largest relative difference) and
P(success).  ``--repeat k`` runs every (row, way) k times and prints the medians.  Full size: do
not set ``FRACGRASP_QUICK``::

    .venv/bin/python benchmarks/bench_crop_plan.py            # every row
    .venv/bin/python benchmarks/bench_crop_plan.py tomato tomato_truss_robotiq --repeat 3
"""

from __future__ import annotations

import argparse
import math
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baseline import env_with, package_at  # noqa: E402

GOAL_S = 10.0  # issue 21 §3: a crop plan in at most 10 s of one core

BASELINE = "5c04ffe"
"""The last commit before issue 21's per-crop plan work (the ``before`` way's package)."""


WAYS = ("new", "before", "per_sample", "old_filter")
DEFAULT_WAYS = ("new", "before", "per_sample")


def _child(name: str, way: str, out: str) -> None:
    t0 = time.process_time()
    import functools

    from fracgrasp.crop.models import crop_models
    from fracgrasp.crop.table import read_crop_table
    from fracgrasp.harvest import scene_plan
    from fracgrasp.harvest.plan import plan_harvest

    t_import = time.process_time() - t0
    if way == "old_filter":
        sys.path.insert(0, str(Path(__file__).parent))
        import bench_collisions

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
                "warnings": tuple(plan.warnings),
                "unavailable": dict(plan.unavailable),
            },
            fh,
        )


def _env(way: str, roots: dict) -> dict:
    """The child's environment: one thread, full size, the way's package first on the path."""
    return env_with(roots.get("before" if way == "before" else "new"))


def _run(name: str, way: str, roots: dict) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "plan.pkl")
        cmd = [sys.executable, str(Path(__file__).resolve()), "--child", name, way, out]
        subprocess.run(cmd, env=_env(way, roots), check=True, stderr=subprocess.DEVNULL, cwd=tmp)
        with open(out, "rb") as fh:
            return pickle.load(fh)


def _max_rel(a, b) -> float:
    if a is None or b is None:
        return 0.0 if a is None and b is None else math.inf
    if np.shape(a) != np.shape(b):
        return math.inf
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


def _agrees(new: dict, other: dict) -> bool:
    return (
        _p_same(new, other)
        and _same(new["results"], other["results"])
        and new["warnings"] == other.get("warnings", new["warnings"])
        and new["unavailable"] == other["unavailable"]
    )


def _median_run(runs: list[dict]) -> dict:
    """The first run's answers with the median CPU seconds of all runs."""
    out = dict(runs[0])
    for key in ("import", "total", "filter"):
        out[key] = statistics.median(r[key] for r in runs)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rows", nargs="*", help="crop names (default: every row)")
    ap.add_argument("--ways", default=",".join(DEFAULT_WAYS), help=f"some of {', '.join(WAYS)}")
    ap.add_argument("--baseline", default=BASELINE, help="the commit of the 'before' way")
    ap.add_argument(
        "--new",
        default=None,
        help="a commit whose package the other ways run (default: this checkout's files)",
    )
    ap.add_argument("--repeat", type=int, default=1, help="runs per (row, way); medians printed")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(*args.child)
        return 0
    from fracgrasp.crop.table import read_crop_table

    ways = [w.strip() for w in args.ways.split(",") if w.strip()]
    bad = [w for w in ways if w not in WAYS]
    if bad or "new" not in ways:
        ap.error(f"--ways: expected 'new' and some of {WAYS}, got {args.ways!r}")
    others = [w for w in ways if w != "new"]
    roots = {
        "before": package_at(args.baseline) if "before" in ways else None,
        "new": None if args.new is None else package_at(args.new),
    }
    names = args.rows or [r.name for r in read_crop_table()]
    print(f"load at start {os.getloadavg()}  (CPU s of one core per crop plan, full size)")
    for way in dict.fromkeys("before" if w == "before" else "new" for w in ways):
        # compile or load every numba loop a plan uses once per package version, untimed
        warm = _run(names[0], way, roots)
        print(f"warm-up plan of {names[0]} with the {way!r} package: {warm['total']:.2f} s CPU")
    head = f"{'crop':22s} {'new s':>6s} {'(filter)':>8s}"
    for way in others:
        head += f" {way + ' s':>13s} {'ratio':>5s}"
    print(head + f" {'need max rel':>12s} {'answers':>8s}  load")
    worst, over, differ = 0.0, [], []
    totals = dict.fromkeys(ways, 0.0)
    imports = {}
    for name in names:
        runs: dict[str, list] = {w: [] for w in ways}
        for _ in range(max(1, args.repeat)):
            for way in ways:  # interleaved, so a change of load falls on every way alike
                runs[way].append(_run(name, way, roots))
        r = {w: _median_run(v) for w, v in runs.items()}
        new = r["new"]
        diff = max([_max_rel(new["need"], r[w]["need"]) for w in others] or [0.0])
        same = all(_agrees(new, r[w]) for w in others)
        worst = max(worst, diff)
        if new["total"] > GOAL_S:
            over.append(name)
        if not same:
            differ.append(name)
        line = f"{name:22s} {new['total']:6.2f} {new['filter']:8.2f}"
        for way in others:
            line += f" {r[way]['total']:13.2f} {r[way]['total'] / new['total']:5.2f}"
        print(
            line + f" {diff:12.1e} {'same' if same else 'DIFFER':>8s}  {os.getloadavg()[0]:.2f}",
            flush=True,
        )
        for way in ways:
            totals[way] += r[way]["total"]
            imports[way] = r[way]["import"]
        for way in others:
            a, b = r[way]["results"], new["results"]
            keys = [k for k in a.keys() | b.keys() if not _same(a.get(k), b.get(k))]
            for k in sorted(keys):
                print(f"    {way} {k}: {a.get(k)!r}\n    new {k}: {b.get(k)!r}")
            if r[way].get("warnings", new["warnings"]) != new["warnings"]:
                print(f"    {way} warnings: {r[way]['warnings']!r}\n    new: {new['warnings']!r}")
    line = f"{'all rows':22s} {totals['new']:6.2f} {'':8s}"
    for way in others:
        line += f" {totals[way]:13.2f} {totals[way] / totals['new']:5.2f}"
    print(line)
    print(
        "imports of the plan's modules (one fresh process, CPU s): "
        + ", ".join(f"{w} {imports[w]:.2f}" for w in ways)
    )
    print(f"largest relative difference in the squeeze needed: {worst:.1e} (goal <= 1e-9)")
    print(
        f"rows over {GOAL_S:.0f} s of one core (new): {', '.join(over) if over else 'none'}; "
        f"rows whose answers differ: {', '.join(differ) if differ else 'none'}; "
        f"load at end {os.getloadavg()}"
    )
    return 0 if worst <= 1e-9 and not differ else 1


if __name__ == "__main__":
    sys.exit(main())
