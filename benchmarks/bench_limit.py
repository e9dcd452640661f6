"""Benchmark: the two-contact map's support functions against the machine's flop rate (issue 21 §5).

The map is the Steel ring map of benchmarks/bench_engine.py (``2 contacts``): 25 sites x 20 rolls
canonical grasps x 20 azimuths = 10,000 candidates x 3 moment directions = 30,000 maximal
wrenches, 15-sided pyramids, 10 N per finger.  Its azimuths are rotations about O, so the engine
sees 500 distinct projected sets with 60 directions each.

**Flops per wrench**, three counts (per set, spread over the wrenches, plus per direction):

* ``model`` -- :func:`fracgrasp.grasping.engine.support_flops`, which the engine's ``'auto'``
  uses: every pyramid edge tested against every point, ``V_i V_j`` edge pairs, ``V_i V_j / 2``
  facets (132 per set here), 6 flops per facet and direction.
* ``executed`` -- what :func:`fracgrasp.grasping.kernels.planar_reach` runs, counted per set
  from :func:`fracgrasp.grasping.kernels.planar_facets` (the same code): its edge loops padded
  to :data:`~fracgrasp.grasping.kernels.LANE`; per pair of contacts and side of the facet test,
  contact j's kept edges sorted and contact i's tested (5 flops an edge), and the edge pairs
  that meet there, contact i's against contact j's padded to LANE (17 flops a pair for its
  normal and height, plus the other contacts' maxima); the facets' divisions, padded; and the
  facets padded to LANE against the directions padded to LANE.
* ``necessary`` -- the same algorithm on the non-redundant objects only: every pyramid edge
  tested once (the polygon is not known before), each kept edge's side of the facet test once,
  the facets' pairs only (every pair the kernel evaluates is one), and per direction 6 flops
  for each facet of the sum that Qhull finds (no padding).  The kernel's facets are checked to
  be Qhull's, set by set (tests/test_planar_facets.py, and in each run here).

**The flop rate** is one core's, measured in each round of this run: the best of three numpy
matmuls of two ``--matmul``-square float64 matrices (``2 n^3`` flops).  The limit of a count is
that many flops at that rate; every time is also given as a multiple of each limit.  Times are
CPU time (``time.process_time``), best of ``--repeat`` calls; the matmul and both paths are timed
in each of ``--rounds`` rounds, one after the other, so each round's multiples use the rate
measured next to them (the shared 2-core machine's rate swings from 18 to 48 GFlop/s between
runs); the summary gives the min and median over the rounds.

* ``support_reach`` -- :func:`fracgrasp.grasping.engine.support_reach` on the points and
  directions the engine passes it (recorded from one engine call), on the compiled path
  (numba, :mod:`fracgrasp.grasping.kernels`) and on the numpy path (``FRACGRASP_NUMBA=0``);
* ``max_wrench_batch`` -- the whole engine call on the 500 grasps (force programs, placed
  directions, set keys, the flat-set check, the support functions), both paths, timed in each
  round beside the others.  This is the issue's "two-contact map of 3·10⁴ maximal wrenches"
  (0.087 s, 2.9 µs per wrench, when the issue was written), whose goal is at most about 0.5 µs
  per wrench; the support functions alone are its inner loop.

With ``--baseline COMMIT`` each round also times the whole call with the package at that commit
(:mod:`baseline`: a child process per round, the same map and repeats, its CPU time), and the
summary gives the whole call's speed-up over it, round by round; the answers are compared too.

Answers of the two paths are compared (largest relative difference; the same infinite and NaN
entries), and the engine's against HiGHS on ``--lp-subset`` candidates.  Exit status 1 if they
differ beyond 1e-9, or if the kernel's facets are not Qhull's::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_limit.py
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
from scipy.spatial import ConvexHull

import fracgrasp as fg
from fracgrasp.grasping import engine, kernels
from fracgrasp.grasping.edge_structure import SPAN_TOL

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baseline import env_with, package_at  # noqa: E402
from bench_engine import TASKS, candidates  # noqa: E402

GOAL = 5.0
"""Issue 21 §5: the support functions within this multiple of their limit (the necessary count)."""
GOAL_US = 0.5
"""Issue 21 §5: the whole two-contact map at most about this many µs per maximal wrench."""


def flop_rate(n: int, repeat: int) -> float:
    """Flops per second of a float64 ``n x n`` matmul, best of ``repeat`` (CPU time)."""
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


def whole_call_child(out: str, repeat: int) -> None:
    """In a child process (the package on its ``PYTHONPATH``): the best CPU time of ``repeat``
    whole engine calls on the map, after one untimed call, and their values, into ``out``."""
    grasps, R, t = candidates(2)
    res = engine.max_wrench_batch(grasps, (R, t), TASKS, "moment")
    best = min(
        _timed(lambda: engine.max_wrench_batch(grasps, (R, t), TASKS, "moment"))[0]
        for _ in range(repeat)
    )
    np.savez(out, seconds=best, values=res.values, origin=str(Path(engine.__file__).parent))


def baseline_whole_call(root: Path, repeat: int) -> tuple[float, np.ndarray, str]:
    """``(seconds, values, where the package came from)`` of :func:`whole_call_child` at ``root``."""
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "whole.npz")
        cmd = [sys.executable, str(Path(__file__).resolve()), "--child", out, str(repeat)]
        subprocess.run(cmd, env=env_with(root), check=True, cwd=tmp)
        with np.load(out) as z:
            return float(z["seconds"]), z["values"], str(z["origin"])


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


def qhull_facets(points) -> np.ndarray:
    """Facets per set of the Minkowski sums ``sum_i conv{0, X_i}`` (Qhull's triangles merged by
    their planes, ``a / h`` equal to 1e-9)."""
    counts = []
    for g in range(points[0].shape[0]):
        total = np.zeros((1, 3))
        for p in points:
            total = (total[:, None, :] + np.vstack([np.zeros(3), p[g]])[None]).reshape(-1, 3)
        eq = ConvexHull(total).equations
        polar = eq[:, :3] / -eq[:, 3:]
        order = np.lexsort(polar.T)
        polar = polar[order]
        step = np.any(~np.isclose(polar[1:], polar[:-1], rtol=1e-9, atol=1e-12), axis=1)
        counts.append(1 + int(np.count_nonzero(step)))
    return np.array(counts)


def _pad(n):
    return -(-n // kernels.LANE) * kernels.LANE


def flop_counts(points, data, n_dirs: int, n_wrench: int):
    """``(model, executed, necessary)`` flops per wrench (module docstring), the kernel's and
    Qhull's facets per set."""
    set_flops, dir_flops = engine.support_flops([p.shape[1] for p in points])
    n_sets = points[0].shape[0]
    model = (set_flops * n_sets + dir_flops * n_wrench) / n_wrench
    P, edges, n_edges = engine.planar_kernel_inputs(points, data)
    # compiled with numba; without it the same functions run as Python (slower, same counts)
    kept, facets, _, met = kernels.planar_facets(P, edges, n_edges, SPAN_TOL)
    V = P.shape[2]
    n_c = len(points)
    pair_flops = 17 + 5 * V * (n_c - 2)  # a = e_i x e_j (9), a . (s_i + s_j) (8), the others' max
    planes = sum(2 * 5 * (n_c - 1) * V for _ in range(n_c))
    pairs_ij = [(i, j) for i in range(n_c) for j in range(i + 1, n_c)]
    executed = necessary = 0.0
    for g in range(n_sets):
        k = kept[g]
        for exe, pad in ((True, _pad), (False, lambda n: n)):
            flops = sum(pad(int(e)) * (12 + 6 * V) for e in n_edges) + planes
            for q, (i, j) in enumerate(pairs_ij):
                sides = met[g, q]
                if exe:  # each side's pass: contact j's edges sorted, contact i's tested
                    flops += sum(5 * (k[j] + (k[i] if n_j > 0 else 0)) for _, n_j in sides)
                else:  # each edge's side once
                    flops += 5 * (k[i] + k[j])
                flops += sum(int(n_i) * pad(int(n_j)) for n_i, n_j in sides) * pair_flops
            if exe:
                executed += (
                    flops + 3 * _pad(int(facets[g])) + 6 * _pad(int(facets[g])) * _pad(n_dirs)
                )
            else:
                necessary += flops + 3 * int(facets[g])
    qhull = qhull_facets(points)
    necessary += 6 * float(np.sum(qhull)) * n_dirs
    return model, executed / n_wrench, necessary / n_wrench, facets, qhull


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="rounds of matmul + both paths")
    ap.add_argument("--repeat", type=int, default=10, help="calls per timing (best kept)")
    ap.add_argument("--matmul", type=int, default=1500, help="matrix size of the flop-rate matmul")
    ap.add_argument("--lp-subset", type=int, default=100, help="HiGHS on the first N candidates")
    ap.add_argument("--baseline", help="a commit: the whole call with its package, each round")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        whole_call_child(args.child[0], int(args.child[1]))
        return
    root = package_at(args.baseline) if args.baseline else None
    print(f"load average before: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    print(f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")
    grasps, R, t = candidates(2)
    points, dirs, data = recorded_support_inputs(grasps, R, t)
    n_sets, n_dirs = dirs.shape[:2]
    n_wrench = len(grasps) * R.shape[1] * len(TASKS)
    model, executed, necessary, facets, qhull = flop_counts(points, data, n_dirs, n_wrench)
    same_facets = bool(np.array_equal(facets, qhull))
    print(
        f"map: {n_wrench} maximal wrenches, {n_sets} distinct sets x {n_dirs} directions; facets "
        f"per set: kernel {facets.mean():.2f}, Qhull {qhull.mean():.2f} (the same on every set: "
        f"{same_facets}), support_flops' model 132"
    )
    counts = {"model": model, "executed": executed, "necessary": necessary}
    print("flops per wrench: " + ", ".join(f"{k} {v:.0f}" for k, v in counts.items()))
    paths = [True, False] if kernels.enabled() else [False]
    names = ["numba" if c else "numpy" for c in paths]
    per_round: dict[str, list] = {n: [] for n in names}
    rates, answers = [], {}
    whole: dict[str, list] = {n: [] for n in names}
    calls = {}
    before: list = []  # (seconds of the baseline's whole call, this round's numba or numpy one)

    def call():
        return engine.max_wrench_batch(grasps, (R, t), TASKS, "moment")

    heads = [f"{n + ' support':>15}" for n in names] + [f"{n + ' whole':>13}" for n in names]
    print(f"{'round':>5} {'GFlop/s':>8} " + " ".join(heads) + "   (us per wrench)")
    for r in range(args.rounds):
        rate = flop_rate(args.matmul, 3)
        rates.append(rate)
        row, row_whole = [], []
        for compiled, name in zip(paths, names, strict=True):
            rep = args.repeat if compiled else max(2, args.repeat // 4)
            sec, s = _on_path(compiled, lambda: engine.support_reach(points, dirs, data), rep)
            answers.setdefault(name, s)
            per_round[name].append((sec / n_wrench, rate))
            row.append(f"{sec / n_wrench * 1e6:15.4f}")
            sec, res = _on_path(compiled, call, max(2, rep // 2))
            calls.setdefault(name, res)
            whole[name].append((sec / n_wrench, rate))
            row_whole.append(f"{sec / n_wrench * 1e6:13.4f}")
        if root is not None:
            sec_b, values_b, origin = baseline_whole_call(root, max(2, args.repeat // 2))
            before.append((sec_b, whole[names[0]][-1][0] * n_wrench))
            row_whole.append(f"  baseline {sec_b / n_wrench * 1e6:.4f}")
        print(f"{r:>5} {rate / 1e9:8.1f} " + " ".join(row + row_whole))
    print(
        f"flop rate over the rounds: min {min(rates) / 1e9:.1f}, median "
        f"{statistics.median(rates) / 1e9:.1f} GFlop/s ({args.matmul}^2 float64 matmul, best of 3)"
    )
    print(
        f"{'what':<14} {'us/wrench min':>13} {'median':>8}  "
        + "  ".join(f"{'x ' + k + ' min':>16} {'median':>6}" for k in counts)
    )
    verdict, verdict_us = {}, {}
    for what, timings in (("support", per_round), ("whole", whole)):
        for name in names:
            us = [sec * 1e6 for sec, _ in timings[name]]
            line = f"{name + ' ' + what:<14} {min(us):13.4f} {statistics.median(us):8.4f}  "
            for k, flops in counts.items():
                mult = [sec * rate / flops for sec, rate in timings[name]]
                line += f"{min(mult):16.2f} {statistics.median(mult):6.2f}  "
                if k == "necessary" and what == "support":
                    verdict[name] = statistics.median(mult)
            if what == "whole":
                verdict_us[name] = statistics.median(us)
            print(line)
    for name, mult in verdict.items():
        ok = "holds" if mult <= GOAL else "does not hold"
        print(
            f"goal {GOAL:g}x the necessary count (support functions), {name} path: "
            f"median {mult:.2f}x, {ok}"
        )
    for name, us in verdict_us.items():
        ok = "holds" if us <= GOAL_US else "does not hold"
        print(
            f"goal {GOAL_US:g} us per wrench (the whole map, method {calls[name].method}), "
            f"{name} path: median {us:.3f} us, {ok}"
        )
    if before:
        gain = [b / n for b, n in before]
        diff = float(np.max(np.abs(values_b - calls[names[0]].values)))
        print(
            f"whole call against {args.baseline} ({origin}), {names[0]} path: "
            f"{min(gain):.2f}-{max(gain):.2f}x faster over the rounds (median "
            f"{statistics.median(gain):.2f}x; baseline median "
            f"{statistics.median(b for b, _ in before) / n_wrench * 1e6:.3f} us per wrench); "
            f"largest absolute difference of the values {diff:.1e}"
        )
    worst = 0.0
    if len(answers) == 2:
        pairs = [(answers["numba"], answers["numpy"])]
        pairs.append((calls["numba"].values, calls["numpy"].values))
        for a, b in pairs:
            if not (
                np.array_equal(np.isinf(a), np.isinf(b))
                and np.array_equal(np.isnan(a), np.isnan(b))
            ):
                worst = np.inf
            fin = np.isfinite(b)
            rel = np.abs(a[fin] - b[fin]) / np.maximum(np.abs(b[fin]), 1e-300)
            worst = max(worst, float(np.max(rel, initial=0.0)))
        print(
            f"numba against numpy (support_reach and the whole call): largest relative difference {worst:.1e}"
        )
    values = calls[names[0]].values
    ref, got = [], []
    for k in range(args.lp_subset):
        g, j = divmod(k, R.shape[1])
        gk = grasps[g].moved(R[g, j], t[g, j])
        ref.append([fg.max_wrench(gk, d, "moment").value for d in TASKS])
        got.append(values[g, j])
    ref_a, got_a = np.array(ref), np.array(got)
    rel = float(np.max(np.abs(got_a - ref_a) / np.maximum(np.abs(ref_a), 1e-12)))
    print(
        f"engine against HiGHS on {args.lp_subset} candidates x 3: largest relative difference {rel:.1e}"
    )
    print(f"load average after: {os.getloadavg()[0]:.2f} (1 min)")
    if max(worst, rel) > 1e-9 or not same_facets:
        print(
            "ANSWERS DIFFER beyond 1e-9" if max(worst, rel) > 1e-9 else "FACETS DIFFER from Qhull's"
        )
        raise SystemExit(1)


if __name__ == "__main__":
    main()
