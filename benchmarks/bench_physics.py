"""Issue 9 §2, issues 17 and 21: the MuJoCo agreement study, its time and its ensemble figures, and
the physics of notebook 09 against the code before issue 21 in the same run.

Every case runs with its perturbation ensemble (:data:`fracgrasp.physics.agreement.STUDY_ENSEMBLE`
reruns with the contacts moved by 1e-9 m); a case counts as agreement only when it is ``ok``.
Run it under ``FRACGRASP_PERTURB=<seed>`` and ``OPENBLAS_CORETYPE=Prescott`` to see another
CPU's round-off: the counts and the median/largest difference must stay within their tolerances.

A. **The second pass** (issue 21, :func:`compare_before`): the slip ramp with its ensemble and the
   failure motion as they were at :data:`BEFORE` (both modules read from git, the old failure
   motion on the old ramp module) and as they are, one process each, and the worker pool's start
   (spawned workers against the fork server's): CPU seconds, ratios, and every field of the
   answers compared (statuses, reasons, numbers, forces, log rows).
0. **The SOCP** (issue 21): the study with its exact-cone solves through cvxpy and through
   Clarabel directly, in the same run: CPU seconds, the ratio, and the two tables compared.
1. **Old against new** (issue 21): the slip ramp (:func:`fracgrasp.physics.simulation.simulate_max_wrench`)
   and the failure motion (:func:`fracgrasp.physics.failure_motion.run_case`) as they were at
   :data:`BASELINE` (read from git, run on today's model builder and planner) and as they are,
   one process each, on the first ``compare`` study cases and the paper's twelve failure-motion
   cases: CPU seconds, their ratio, and the largest difference of the answers.
2. **The study**: :func:`fracgrasp.physics.agreement.agreement_study` on ``n`` seeded grasps with
   ``processes`` workers and, as the in-run baseline, the same study's reference solves alone
   (one SOCP and one LP per case, no simulation).

The machine is shared: report the load average printed beside the times.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_physics.py [n] [processes] [compare]
[before]`` (from a git checkout: the baselines are read with ``git show``); ``before`` study cases
for :func:`compare_before` (default 40; 0 skips it), e.g. ``... bench_physics.py 0 2 0 60`` for it
alone.
"""

from __future__ import annotations

import importlib.util
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from fracgrasp.grasping.conic import socp_max_wrench
from fracgrasp.grasping.quality import max_wrench
from fracgrasp.physics import agreement
from fracgrasp.physics import failure_motion as fm
from fracgrasp.physics import simulation as physics

BASELINE = "c4226a1"
"""The last commit before issue 21's changes to the ramp and the failure motion."""

ROOT = Path(__file__).resolve().parents[1]


BEFORE = "1b124d6"
"""The last commit before issue 21's second pass on the physics (the ramp's Python around MuJoCo's
steps, MjData copies kept per held probe, the failure motion read chunk by chunk, spawned workers)."""


def _baseline(module: str, commit: str = BASELINE):
    """``fracgrasp.physics.<module>`` as it was at ``commit``, as a sibling module (its relative
    imports read today's package)."""
    path = f"fracgrasp/physics/{module}.py"
    source = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{commit}:{path}"],
        check=True, capture_output=True, text=True,
    ).stdout  # fmt: skip
    name = f"fracgrasp.physics._baseline_{commit}_{module}"
    spec = importlib.util.spec_from_loader(name, loader=None)
    assert spec is not None
    mod = importlib.util.module_from_spec(spec)
    mod.__package__ = "fracgrasp.physics"
    sys.modules[name] = mod
    exec(compile(source, f"{commit}:{path}", "exec"), mod.__dict__)
    return mod


def _timed(fn, items):
    t0 = time.process_time()
    out = [fn(x) for x in items]
    return time.process_time() - t0, out


def compare_ramp(n: int) -> None:
    old = _baseline("simulation")
    cases = [agreement.study_case(0, i) for i in range(n)]
    for g, shape, d, _ in cases[:1]:  # imports and first-call caches out of the timing
        old.simulate_max_wrench(g, d, shape)
        physics.simulate_max_wrench(g, d, shape)

    def run(module):
        return lambda c: module.simulate_max_wrench(
            c[0], c[2], c[1], run=module.SimulationRun(ensemble=agreement.STUDY_ENSEMBLE)
        )

    t_old, a = _timed(run(old), cases)
    t_new, b = _timed(run(physics), cases)
    same = sum(x.status == y.status for x, y in zip(a, b, strict=True))
    both = [(x.value, y.value) for x, y in zip(a, b, strict=True) if x.status == y.status == "ok"]
    rel = np.array([abs(y / x - 1) for x, y in both])
    socp = np.array([y.bracket[1] for y in b])
    med_old = np.nanmedian(
        [abs(x.value / s - 1) if x.status == "ok" else np.nan for x, s in zip(a, socp, strict=True)]
    )
    med_new = np.nanmedian([abs(y.value / s - 1) if y.status == "ok" else np.nan for y, s in zip(b, socp, strict=True)])  # fmt: skip
    print(
        f"slip ramp with its ensemble, {n} study cases, 1 process: {BASELINE} {t_old:.1f} s CPU, "
        f"now {t_new:.1f} s: {t_old / t_new:.2f} x"
    )
    print(
        f"  same status in {same} of {n}; over the {len(both)} ok in both: largest |new / old - 1| "
        f"{rel.max():.2e}, median {np.median(rel):.2e}; median |sim / SOCP - 1| {med_old:.2e} "
        f"then, {med_new:.2e} now"
    )


REPEATS = 3
"""Alternating runs of the old and the new code in :func:`compare_before` (each side's median
is reported: the shared machine's load moves a single run's CPU by +-20 %)."""


def _timed_pair(old, new, items) -> tuple[float, float, list, list]:
    """Old and new over ``items``, :data:`REPEATS` times alternately: each side's median CPU
    seconds and its answers (of the last run; every run gives the same)."""
    times: dict = {"old": [], "new": []}
    out: dict = {}
    for _ in range(REPEATS):
        for side, fn in (("old", old), ("new", new)):
            t, out[side] = _timed(fn, items)
            times[side].append(t)
    return float(np.median(times["old"])), float(np.median(times["new"])), out["old"], out["new"]


def _same_array(a, b) -> tuple[bool, float]:
    """Whether two optional arrays agree in shape and NaNs, and their largest relative difference."""
    if a is None or b is None:
        return a is None and b is None, 0.0
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or not np.array_equal(np.isnan(a), np.isnan(b)):
        return False, math.inf
    fin = np.isfinite(a)
    rel = np.abs(a[fin] - b[fin]) / np.maximum(np.abs(a[fin]), 1e-300)
    return True, float(rel.max(initial=0.0))


def _same_wrench(x, y) -> tuple[bool, float]:
    """Two SimulatedWrench answers: every text field equal, every number within what is returned."""
    same = (x.status, x.reason, x.squeeze, x.components) == (
        y.status,
        y.reason,
        y.squeeze,
        y.components,
    )
    same &= [s for s, _ in x.ensemble] == [s for s, _ in y.ensemble]
    worst = 0.0
    nums = ("value", "candidate", "spread", "slip_time", "reference")
    arrays = ("forces_local", "torsion", "cone_usage", "commanded_normal_forces")
    pairs = [(getattr(x, f), getattr(y, f)) for f in (*nums, *arrays)]
    pairs += [([c for _, c in x.ensemble], [c for _, c in y.ensemble]), (x.bracket, y.bracket)]
    for a, b in pairs:
        ok, rel = _same_array(a, b)
        same &= ok
        worst = max(worst, rel)
    return bool(same), worst


def _children_cpu() -> float:
    import psutil

    total = 0.0
    for child in psutil.Process().children(recursive=True):
        try:
            t = child.cpu_times()
        except psutil.Error:
            continue
        total += t.user + t.system
    return total


def compare_pool_start() -> None:
    """CPU of two workers' start and first study case: spawned (each imports fracgrasp, MuJoCo,
    scipy) against forked from the fork server (:func:`fracgrasp.physics.simulation.worker_pool`,
    which imported them once)."""
    import multiprocessing

    out = {}
    for kind in ("spawn", "forkserver"):
        context = multiprocessing.get_context(kind)
        if kind == "forkserver":
            context.set_forkserver_preload(list(physics.WORKER_PRELOAD))
        before = _children_cpu()
        pool = context.Pool(2)
        rows = pool.map(agreement._study_row, [(0, 0, 0), (0, 1, 0)], chunksize=1)
        out[kind] = (_children_cpu() - before, rows)
        pool.terminate()
        pool.join()
    same = all(
        a["status"] == b["status"] and (a["simulated"] == b["simulated"] or a["status"] != "ok")
        for a, b in zip(out["spawn"][1], out["forkserver"][1], strict=True)
    )
    print(
        f"two workers' start and a first case each: spawned {out['spawn'][0]:.2f} s CPU, from the "
        f"fork server {out['forkserver'][0]:.2f} s (the server included): "
        f"{out['spawn'][0] / out['forkserver'][0]:.2f} x; the two cases {'identical' if same else 'DIFFERENT'}"
    )


def compare_before(n: int) -> None:
    """Issue 21's second pass: :data:`BEFORE`'s ramp and failure motion against today's, one
    process, CPU seconds and every field of the answers (the old failure motion runs on the old
    ramp module, whose contact-force reader it uses for its log)."""
    old_sim = _baseline("simulation", BEFORE)
    old_fm = _baseline("failure_motion", BEFORE)
    old_fm.physics = old_sim
    cases = [agreement.study_case(0, i) for i in range(n)]
    for g, shape, d, _ in cases[:1]:  # imports and first-call caches out of the timing
        old_sim.simulate_max_wrench(g, d, shape)
        physics.simulate_max_wrench(g, d, shape)

    def ramp(module):
        return lambda ic: module.simulate_max_wrench(
            ic[1][0], ic[1][2], ic[1][1],
            run=module.SimulationRun(ensemble=agreement.STUDY_ENSEMBLE, ensemble_seed=ic[0]),
        )  # fmt: skip

    t_old, t_new, a, b = _timed_pair(ramp(old_sim), ramp(physics), list(enumerate(cases)))
    checks = [_same_wrench(x, y) for x, y in zip(a, b, strict=True)]
    print(
        f"slip ramp with its ensemble, {n} study cases, 1 process, median of {REPEATS}: {BEFORE} {t_old:.2f} s CPU, now "
        f"{t_new:.2f} s: {t_old / t_new:.2f} x; every field the same in {sum(c[0] for c in checks)} "
        f"of {n}, largest relative difference of a number {max(c[1] for c in checks):.1e}"
    )
    fm_cases = [fm.paper_case(name, q) for name in ("steel", "wood", "tomato") for q in (0.3, 0.95, 1.05, 3.0)]  # fmt: skip
    for name in ("steel", "wood", "tomato"):
        fm_cases += fm.map_cases(name, 5, 0)
    t_old, t_new, a, b = _timed_pair(old_fm.run_case, fm.run_case, fm_cases)
    same, worst = 0, 0.0
    for x, y in zip(a, b, strict=True):
        rx, ry = x["result"], y["result"]
        ok = (x["simulated"], x["reason"], x["Q_equal_squeeze"]) == (
            y["simulated"],
            y["reason"],
            y["Q_equal_squeeze"],
        )
        ok &= rx.angle == ry.angle and len(rx.rows) == len(ry.rows)
        for u, v in [(rx.moment, ry.moment)] + [
            ([p[k] for k in p if k != "phase" and k != "grasp_status"], [q[k] for k in q if k != "phase" and k != "grasp_status"])
            for p, q in zip(rx.rows, ry.rows, strict=False)
        ]:  # fmt: skip
            eq, rel = _same_array(u, v)
            ok &= eq
            worst = max(worst, rel)
        same += bool(ok)
    print(
        f"failure motion, {len(fm_cases)} cases (the paper's and Fig. 9 sites), 1 process, median of {REPEATS}: {BEFORE} "
        f"{t_old:.2f} s CPU, now {t_new:.2f} s: {t_old / t_new:.2f} x; outcome, reason, final "
        f"rotation, joint reaction and log the same in {same} of {len(fm_cases)}, largest relative "
        f"difference {worst:.1e}"
    )
    compare_pool_start()


def compare_failure_motion() -> None:
    old = _baseline("failure_motion")
    cases = [fm.paper_case(name, q) for name in ("steel", "wood", "tomato") for q in (0.3, 0.95, 1.05, 3.0)]  # fmt: skip
    t_old, a = _timed(old.run_case, cases)
    t_new, b = _timed(fm.run_case, cases)
    same = sum(x["simulated"] == y["simulated"] for x, y in zip(a, b, strict=True))
    angle = max(abs(x["result"].angle - y["result"].angle) for x, y in zip(a, b, strict=True))
    moment = max(
        float(np.max(np.abs(x["result"].moment - y["result"].moment)))
        for x, y in zip(a, b, strict=True)
    )
    rows = sum(len(x["result"].rows) == len(y["result"].rows) for x, y in zip(a, b, strict=True))
    print(
        f"failure motion, the paper's {len(cases)} cases, 1 process: {BASELINE} {t_old:.1f} s CPU, "
        f"now {t_new:.1f} s: {t_old / t_new:.2f} x"
    )
    print(
        f"  same outcome in {same} of {len(cases)}, same log length in {rows}; largest difference "
        f"of the final rotation {angle:.1e} rad, of the joint reaction {moment:.1e} N m"
    )


def compare_socp(n: int) -> None:
    """The agreement study in one process with its SOCPs through cvxpy (the path before issue 21,
    :func:`fracgrasp.grasping.conic.socp_max_wrench_cvxpy`) and through Clarabel directly (today's
    :func:`fracgrasp.grasping.conic.socp_max_wrench`): CPU seconds, the ratio, and every column of
    the two tables compared (statuses equal, numbers to the last bit)."""
    import fracgrasp.grasping.conic as conic

    agreement.agreement_study(1)  # imports and first-call caches out of the timing
    conic.socp_max_wrench_cvxpy(*agreement.study_case(0, 0)[::2])
    direct = physics.socp_max_wrench
    t0 = time.process_time()
    try:
        physics.socp_max_wrench = conic.socp_max_wrench_cvxpy
        old = agreement.agreement_study(n)
    finally:
        physics.socp_max_wrench = direct
    t1 = time.process_time()
    new = agreement.agreement_study(n)
    t2 = time.process_time()
    num = [c for c in old.columns if old[c].dtype.kind == "f"]
    same_text = all((old[c] == new[c]).all() for c in old.columns if c not in num)
    a, b = old[num].to_numpy(), new[num].to_numpy()
    both = np.isfinite(a) & np.isfinite(b)
    diff = float(np.max(np.abs(a[both] - b[both]) / np.maximum(np.abs(a[both]), 1e-300)))
    print(
        f"agreement study, {n} cases, 1 process: SOCP through cvxpy {t1 - t0:.1f} s CPU, Clarabel "
        f"directly {t2 - t1:.1f} s: {(t1 - t0) / (t2 - t1):.2f} x; statuses and text "
        f"{'identical' if same_text else 'DIFFERENT'}, NaNs {'in the same places' if (np.isnan(a) == np.isnan(b)).all() else 'DIFFERENT'}, "
        f"largest relative difference of a number {diff:.1e}; load {os.getloadavg()}"
    )


def main(n: int = 200, processes: int = 2, compare: int = 40, before: int = 40) -> None:
    print(f"load average (1, 5, 15 min) before the runs: {os.getloadavg()}")
    if before > 0:
        compare_before(before)
        print(f"load average after the second pass's comparisons: {os.getloadavg()}")
    if compare > 0:
        compare_socp(compare)
        compare_ramp(compare)
        compare_failure_motion()
        print(f"load average after the comparisons: {os.getloadavg()}")
    if n <= 0:
        return
    t0 = time.perf_counter()
    for i in range(n):
        grasp, _, d, _ = agreement.study_case(0, i)
        socp_max_wrench(grasp, d)
        max_wrench(grasp, d)
    t_ref = time.perf_counter() - t0
    t0 = time.perf_counter()
    table = agreement.agreement_study(n, seed=0, processes=processes)
    t_study = time.perf_counter() - t0
    ok = table[table.status == "ok"]
    rel = ok.rel_socp.abs()
    print(f"load average (1, 5, 15 min) after the runs: {os.getloadavg()}")
    print(f"reference solves only (SOCP + LP, 1 process): {t_ref:.1f} s")
    print(
        f"agreement study, {n} grasps, {processes} processes: {t_study:.1f} s "
        f"({t_study / t_ref:.2f} x the reference solves); target < 120 s"
    )
    print(table.status.value_counts().to_string())
    print("start squeeze (physics.simulation.SimulatedWrench.squeeze):")
    print(table.groupby(["squeeze", "status"]).size().to_string())
    bad = table[table.status != "ok"]
    print(bad[["case", "shape", "n_contacts", "status", "candidate", "socp", "reason"]].to_string())
    print(
        f"ok {len(ok)} of {len(table)}; |sim / socp - 1| over them: median {rel.median():.2e}, "
        f"max {rel.max():.2e}; ensemble spread max {ok.spread.max():.2e}; "
        f"FRACGRASP_PERTURB={os.environ.get('FRACGRASP_PERTURB', '')!r} "
        f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '')!r}"
    )


if __name__ == "__main__":
    main(*[int(a) for a in sys.argv[1:]])
