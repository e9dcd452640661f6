"""Benchmark: the engine's compiled kernels against the package at another commit (issue 21 §4-5).

The same inputs go to both sides: this checkout's engine records what it hands
:func:`fracgrasp.grasping.kernels.planar_reach` on the two-contact map of
benchmarks/bench_limit.py (500 sets x 60 directions) and
:func:`fracgrasp.grasping.kernels.simplex_solve` on the sphere cases of
benchmarks/bench_engine.py (``--sphere``: 10,000 placements x 3 directions each, method
``'simplex'``), and saves them.  Then, in each of ``--rounds`` rounds, a child process times each
kernel with this checkout's package and another with the package at ``--baseline`` (the
session's start by default; :mod:`baseline`), one after the other, each the best of ``--repeat``
calls after a warm-up call, or as many as take 0.3 s if more (CPU time).  The summary gives per kernel the median time of each
side, the speed-up (median of the rounds' ratios, and their range), the largest difference of
the answers (the simplex's statuses must agree) and the load.  Exit status 1 if the answers
differ beyond 1e-12 relative, or any status differs::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_kernels.py --baseline c03b10b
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
from baseline import ROOT, env_with, package_at  # noqa: E402


def record(out: Path, spheres: list[int]) -> list[str]:
    """Save each kernel's inputs from this checkout's engine into ``out``; the cases' names."""
    from bench_engine import TASKS, candidates, case_batch
    from bench_limit import recorded_support_inputs

    from fracgrasp.grasping import engine, kernels
    from fracgrasp.grasping.edge_structure import SPAN_TOL

    if not kernels.enabled():
        raise SystemExit("bench_kernels needs numba (the optional dependency 'fast')")
    grasps, R, t = candidates(2)
    points, dirs, data = recorded_support_inputs(grasps, R, t)
    P, edges, n_edges = engine.planar_kernel_inputs(points, data)
    D = np.ascontiguousarray(dirs)  # the same layout on both sides
    np.savez(out / "planar.npz", P=P, edges=edges, n_edges=n_edges, D=D, tol=SPAN_TOL)
    names = ["planar_reach, 2 contacts"]
    seen: list = []
    original = kernels.simplex_solve

    def spy(*args):
        seen.append(args)
        return original(*args)

    for n in spheres:
        seen.clear()
        g, R, t, comp = case_batch(f"sphere {n}")
        kernels.simplex_solve = spy
        try:
            engine.max_wrench_batch(g, (R, t), TASKS, comp, method="simplex")
        finally:
            kernels.simplex_solve = original
        W, A, b, idx, d, max_pivots, tol = seen[0]
        np.savez(out / f"simplex_{n}.npz", W=W, A=A, b=b, idx=idx, d=d, mp=max_pivots, tol=tol)
        names.append(f"simplex_solve, sphere {n}")
    return names


def child(folder: str, repeat: int) -> None:
    """Time each saved kernel input with the package on this process's path; save the results."""
    from fracgrasp.grasping import kernels

    kernels.warm()
    where = Path(folder)
    times, outs = {}, {}
    for path in sorted(where.glob("*.npz")):
        if path.name.startswith("result"):
            continue
        with np.load(path) as z:
            if path.name == "planar.npz":
                args = (z["P"], z["edges"], z["n_edges"], z["D"], float(z["tol"]))
                fn = kernels.planar_reach
            else:
                args = (z["W"], z["A"], z["b"], z["idx"], z["d"], int(z["mp"]), float(z["tol"]))
                fn = kernels.simplex_solve
        res = fn(*args)  # compiles or loads the cache
        t0 = time.process_time()
        fn(*args)
        best = time.process_time() - t0
        for _ in range(max(repeat, int(0.3 / max(best, 1e-6)))):  # a short kernel: 0.3 s of calls
            t0 = time.process_time()
            fn(*args)
            best = min(best, time.process_time() - t0)
        times[path.stem] = best
        outs[path.stem] = res
    np.savez(
        where / f"result_{os.getpid()}.npz",
        **{f"t_{k}": v for k, v in times.items()},
        **{f"s_{k}": v[0] for k, v in outs.items()},
        **{f"b_{k}": v[1] for k, v in outs.items()},
        origin=str(Path(kernels.__file__).parent),
    )


def run_side(folder: Path, root: Path, repeat: int) -> dict:
    """One child with the package at ``root``: ``{name: (seconds, values, statuses)}``."""
    before = set(folder.glob("result_*.npz"))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(folder), str(repeat)]
    subprocess.run(cmd, env=env_with(root), check=True, cwd=folder)
    (new,) = set(folder.glob("result_*.npz")) - before
    with np.load(new) as z:
        keys = [k[2:] for k in z.files if k.startswith("t_")]
        out = {k: (float(z[f"t_{k}"]), z[f"s_{k}"], z[f"b_{k}"]) for k in keys}
        out["origin"] = str(z["origin"])
    new.unlink()
    return out


def _difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative difference of two answers (inf where their non-finite entries differ)."""
    if not np.array_equal(np.isfinite(a), np.isfinite(b)):
        return np.inf
    fin = np.isfinite(a)
    return float(np.max(np.abs(a[fin] - b[fin]) / np.maximum(np.abs(b[fin]), 1e-300), initial=0))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="c03b10b", help="the commit of the other side")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=5, help="calls per timing (best kept)")
    ap.add_argument("--sphere", default="4,6", help="sphere cases' tip counts, comma-separated")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.child[0], int(args.child[1]))
        return
    print(f"load average before: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    old_root = package_at(args.baseline)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        names = record(folder, [int(n) for n in args.sphere.split(",") if n])
        stems = ["planar"] + [f"simplex_{n}" for n in args.sphere.split(",") if n]
        rounds = []
        for r in range(args.rounds):
            new = run_side(folder, ROOT, args.repeat)
            old = run_side(folder, old_root, args.repeat)
            rounds.append((new, old))
            print(
                f"round {r}: "
                + ", ".join(f"{s} {new[s][0] * 1e3:.1f} / {old[s][0] * 1e3:.1f} ms" for s in stems)
                + f"  (this checkout / {args.baseline}; load {os.getloadavg()[0]:.2f})"
            )
    print(f"this checkout: {rounds[0][0]['origin']}; baseline: {rounds[0][1]['origin']}")
    worst = 0.0
    print(
        f"{'kernel':<26} {'now ms':>8} {'before ms':>10} {'speed-up':>9} {'range':>12} {'diff':>8}"
    )
    for name, stem in zip(names, stems, strict=True):
        now = [n[stem][0] for n, _ in rounds]
        before = [o[stem][0] for _, o in rounds]
        gain = [b / a for a, b in zip(now, before, strict=True)]
        new_s, new_b = rounds[0][0][stem][1:]
        old_s, old_b = rounds[0][1][stem][1:]
        diff = _difference(new_s, old_s)
        if not np.array_equal(new_b, old_b):
            diff = np.inf
        worst = max(worst, diff)
        print(
            f"{name:<26} {statistics.median(now) * 1e3:8.2f} {statistics.median(before) * 1e3:10.2f} "
            f"{statistics.median(gain):8.2f}x {min(gain):5.2f}-{max(gain):.2f}x {diff:8.1e}"
        )
    print(f"load average after: {os.getloadavg()[0]:.2f} (1 min)")
    if worst > 1e-12:
        print("ANSWERS DIFFER between the two sides")
        raise SystemExit(1)


if __name__ == "__main__":
    main()
