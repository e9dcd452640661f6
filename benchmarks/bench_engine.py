"""Benchmark: the batch engine against one HiGHS LP per candidate and direction, for every grasp kind.

Five Q maps of 10,000 candidate grasps x 3 task directions (bend, twist and their sum at O,
moments prescribed) on the Steel beam of §V.B.3 (radius 3 mm, sites up to the 5 mm arm, Table 2
friction, 15-sided pyramids, 10 N per finger):

* ``2 contacts``  -- the CRS two-finger map of Fig. 9 (``fracgrasp.quality_map``);
* ``3 contacts``, ``4 contacts`` -- fingers spaced evenly around the beam (120 / 90 deg);
* ``CRS motor``   -- the two-finger map with the §V.A Jacobian, one motor per finger (T = I;
  the printed T = [1, -1]^T cannot squeeze, see the README) and |t| <= 3 (eq. 12-13);
* ``budget``      -- the two-finger map with a 15 N total normal-force budget;
* ``3 contacts 6D`` -- the three-finger map with all six wrench rows prescribed (a pure couple;
  the batched simplex, since the 6-D hull of three contacts blows up).

and, in general position (issue 21 §4), one grasp of ``n`` tips on a 30 mm sphere (a tomato)
at random heights and azimuths (seeded), Tomato M of Table 2 with random friction axes, in
10,000 random rigid placements (random rotations, translations of 2 cm spread) x the same
3 moment directions -- every placement its own projected set:

* ``sphere 3`` .. ``sphere 6`` -- 3 to 6 tips, 10 N each;
* ``sphere 4 budget`` -- four tips sharing a 20 N total normal force;
* ``sphere CRS`` -- two of the tips on the CRS fingers (the §V.A Jacobian, |t| <= 3).

Each ring map is 25 sites x 20 rolls x 20 azimuths; the engine computes it whole
(``fracgrasp.grasping.engine.max_wrench_batch``), the baseline is one
``scipy.optimize.linprog`` (HiGHS) per candidate and direction through
``fracgrasp.max_wrench``, on ``--lp-subset`` candidates spread evenly over the map, scaled
linearly to it (the output says so).  Both sides run in ``--repeat`` interleaved rounds (the
engine on each path, then HiGHS on the sample), and each keeps its best: the engine its best
round, HiGHS its best round on the sample (so a neighbour's burst on the shared cores, or the
machine's speed changing between cases, meets both sides of a ratio alike); the spread of
HiGHS's round totals (largest / smallest) and the load are printed beside each case.  Times are
CPU time (``time.process_time``).  Answers are compared on every candidate the baseline solved, and the
engine runs twice, with its compiled loops (numba, :mod:`fracgrasp.grasping.kernels`) and
without (``FRACGRASP_NUMBA=0``, the pure numpy path), whose answers are compared too (to 1e-9
relative; on the simplex cases the two paths run different simplexes: the compiled tableau,
and numpy's bounded-variable simplex wherever the limits are per-contact normal forces).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_engine.py
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
from scipy.spatial.transform import Rotation

import fracgrasp as fg
from fracgrasp.grasping import kernels
from fracgrasp.grasping.engine import max_wrench_batch

TASKS = np.array([[0, 0, 0, 1.0, 0, 0], [0, 0, 0, 0, 0, 1.0], [0, 0, 0, 1.0, 0, 1.0]])
N_SITES, N_ROLLS, N_AZ = 25, 20, 20


def ring_grasp(n_fingers: int, radius: float, height: float, roll: float, friction, **kw):
    """``n_fingers`` pads evenly around a round beam (axis z) at ``height``, friction axes rolled by
    ``roll`` about each pad normal (rad); the canonical grasp of one site and roll."""
    contacts = []
    for k in range(n_fingers):
        a = 2 * math.pi * k / n_fingers
        u = np.array([math.cos(a), math.sin(a), 0.0])
        z = np.array([0.0, 0.0, 1.0])
        tangent = math.cos(roll) * z + math.sin(roll) * np.cross(-u, z)
        contacts.append(fg.Contact(radius * u + height * z, -u, tangent, friction))
    return fg.Grasp(contacts, **kw)


def candidates(n_fingers: int, **kw):
    """Canonical grasps (site x roll) and their azimuth placements (rotations about O's z)."""
    friction = fg.load_friction_table()["steel"]
    heights = fg.paper.MAX_ARM_M["steel"] * np.arange(1, N_SITES + 1) / N_SITES
    rolls = np.radians(np.arange(N_ROLLS) * 180.0 / N_ROLLS)
    az = np.radians(np.arange(N_AZ) * 360.0 / N_AZ)
    c, s = np.cos(az), np.sin(az)
    rz = np.zeros((N_AZ, 3, 3))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = c, -s, s, c, 1.0
    grasps = [
        ring_grasp(n_fingers, 0.003, h, r, friction, max_normal_force=10.0, n_sides=15, **kw)
        for h in heights
        for r in rolls
    ]
    R = np.broadcast_to(rz, (len(grasps), N_AZ, 3, 3))
    t = np.zeros((len(grasps), N_AZ, 3))
    return grasps, R, t


def crs_kwargs() -> dict:
    return dict(jacobian=np.array(fg.paper.CRS_JACOBIAN, dtype=float).T, actuator_limits=[3.0, 3.0])


SPHERE_RADIUS, N_PLACEMENTS, SEED = 0.030, 10_000, 21


def sphere_grasp(n_tips: int, seed: int = SEED, **kw) -> fg.Grasp:
    """``n_tips`` tips on a 30 mm sphere centred at O in general position: azimuths evenly spaced
    with a random jitter of a quarter spacing, heights ``z / r`` uniform in [-0.7, 0.7], normals
    to the centre, friction x axes random in the tangent plane, Tomato M (Table 2), 15 sides."""
    rng = np.random.default_rng(seed + n_tips)
    friction = fg.load_friction_table()["tomato"]
    az = 2 * np.pi * (np.arange(n_tips) + rng.uniform(-0.25, 0.25, n_tips)) / n_tips
    z = rng.uniform(-0.7, 0.7, n_tips)
    contacts = []
    for a, zz in zip(az, z, strict=True):
        u = np.array(
            [math.sqrt(1 - zz * zz) * math.cos(a), math.sqrt(1 - zz * zz) * math.sin(a), zz]
        )
        v = rng.normal(size=3)
        v -= (v @ u) * u
        contacts.append(fg.Contact(SPHERE_RADIUS * u, -u, v / np.linalg.norm(v), friction))
    kw.setdefault("max_normal_force", 10.0)
    return fg.Grasp(contacts, n_sides=15, **kw)


def sphere_placements(n: int = N_PLACEMENTS, seed: int = SEED):
    """``n`` seeded random rigid placements: uniform rotations, translations N(0, (2 cm)^2)."""
    R = Rotation.random(n, random_state=seed).as_matrix()
    t = np.random.default_rng(seed).normal(size=(n, 3)) * 0.02
    return R[None], t[None]


CASES = {
    "2 contacts": (2, {}),
    "3 contacts": (3, {}),
    "4 contacts": (4, {}),
    "CRS motor": (2, "crs"),
    "budget": (2, {"max_total_normal_force": 15.0}),
    "3 contacts 6D": (3, "all"),
    "sphere 3": ("sphere", 3, {}),
    "sphere 4": ("sphere", 4, {}),
    "sphere 5": ("sphere", 5, {}),
    "sphere 6": ("sphere", 6, {}),
    "sphere 4 budget": ("sphere", 4, {"max_total_normal_force": 20.0}),
    "sphere CRS": ("sphere", 2, "crs"),
}
"""Case -> (fingers, grasp limits) of a ring map, ``'all'`` prescribing all six rows (the
others the moments); or ``('sphere', tips, limits)``, one grasp in general position."""


def case_batch(name: str):
    """``(grasps, R, t, components)`` of a case."""
    spec = CASES[name]
    if spec[0] == "sphere":
        _, n_tips, kw = spec
        kw = crs_kwargs() if kw == "crs" else kw
        R, t = sphere_placements()
        return [sphere_grasp(n_tips, **kw)], R, t, "moment"
    n_f, kw = spec
    comp = "all" if kw == "all" else "moment"
    kw = crs_kwargs() if kw == "crs" else ({} if kw == "all" else kw)
    grasps, R, t = candidates(n_f, **kw)
    return grasps, R, t, comp


def _engine_once(grasps, R, t, comp, compiled: bool):
    """CPU seconds of one engine run on one path (compiled loops or numpy), and its answer."""
    old = os.environ.get(kernels.ENV_SWITCH)
    os.environ[kernels.ENV_SWITCH] = "1" if compiled else "0"
    try:
        t0 = time.process_time()
        res = max_wrench_batch(grasps, (R, t), TASKS, comp)
        return time.process_time() - t0, res
    finally:
        if old is None:
            os.environ.pop(kernels.ENV_SWITCH)
        else:
            os.environ[kernels.ENV_SWITCH] = old


def lp_sample(n_cand: int, lp_subset: int) -> np.ndarray:
    """The candidates HiGHS solves: ``lp_subset`` of the ``n_cand`` spread evenly over the map
    (flat index grasp * N + placement), so that no one site, roll or placement stands for all."""
    k = min(lp_subset, n_cand)
    return np.unique(np.linspace(0, n_cand - 1, k).round().astype(np.int64))


def _highs_once(grasps, R, t, comp, sample) -> tuple[np.ndarray, np.ndarray]:
    """CPU seconds of one HiGHS LP per direction on each sampled candidate, and their answers."""
    N = R.shape[1]
    secs, ref = np.empty(len(sample)), np.empty((len(sample), len(TASKS)))
    for k, flat in enumerate(sample):
        g, j = divmod(int(flat), N)
        t0 = time.process_time()
        gk = grasps[g].moved(R[g, j], t[g, j])
        prog = fg.force_program(gk)
        ref[k] = [fg.max_wrench(gk, d, comp, program=prog).value for d in TASKS]
        secs[k] = time.process_time() - t0
    return secs, ref


def run_case(name: str, repeat: int, lp_subset: int) -> dict:
    """One case in ``repeat`` interleaved rounds (engine on each path, then HiGHS on the sample,
    so a change of the machine's speed meets every side alike): each side's best round, HiGHS's
    scaled to the map."""
    grasps, R, t, comp = case_batch(name)
    N = R.shape[1]
    n_cand = len(grasps) * N
    paths = [True, False] if kernels.available() else [False]
    for c in paths:  # compile / warm each path's code outside the timed rounds
        _engine_once(grasps, R[:, :10], t[:, :10], comp, c)
    sample = lp_sample(n_cand, lp_subset)
    best = {c: math.inf for c in paths}
    times: dict = {c: [] for c in paths}
    res: dict = {}
    lp_rounds = []
    for _ in range(max(repeat, 1)):
        for c in paths:
            dt, res[c] = _engine_once(grasps, R, t, comp, c)
            times[c].append(dt)
            best[c] = min(best[c], dt)
        secs, ref = _highs_once(grasps, R, t, comp, sample)
        lp_rounds.append(float(secs.sum()))
    fast = paths[0]
    got = res[fast].values.reshape(n_cand, len(TASKS))[sample]
    rel = float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1e-12)))
    got_np = res[False].values.reshape(n_cand, len(TASKS))[sample]
    rel = max(rel, float(np.max(np.abs(got_np - ref) / np.maximum(np.abs(ref), 1e-12))))
    t_lp = min(lp_rounds)
    t_lp_full = t_lp * n_cand / len(sample)
    a, b = res[fast].values, res[False].values
    paths_rel = float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12)))
    return dict(
        name=name,
        method=res[fast].method,
        method_numpy=res[False].method,
        fallback=res[fast].n_fallback,
        n=n_cand,
        t_fast=best[fast],
        t_numpy=best[False],
        times=times[fast],
        n_lp=len(sample),
        t_lp=t_lp,
        t_lp_full=t_lp_full,
        lp_spread=max(lp_rounds) / min(lp_rounds),
        ratio=t_lp_full / best[fast],
        ratio_numpy=t_lp_full / best[False],
        rel=rel,
        paths_rel=paths_rel,
        load=os.getloadavg()[0],
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    ap.add_argument(
        "--repeat", type=int, default=2, help="interleaved rounds of every side (best kept)"
    )
    ap.add_argument(
        "--lp-subset", type=int, default=1000, help="HiGHS on N candidates spread over the map"
    )
    args = ap.parse_args(argv)
    print(f"load average before: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    print(f"compiled loops (numba): {'yes' if kernels.enabled() else 'no'}")
    head = (
        f"{'case':<16} {'method':<8} {'engine s':>9} {'method np':<9} {'numpy s':>8} "
        f"{'HiGHS s':>8} {'ratio':>6} {'ratio np':>8} {'diff HiGHS':>10} {'diff paths':>10} "
        f"{'fallbacks':>9} {'HiGHS spread':>12} {'load':>5}"
    )
    print(head)
    worst, worst_paths, rows = 0.0, 0.0, []
    for name in args.cases.split(","):
        r = run_case(name.strip(), args.repeat, args.lp_subset)
        rows.append(r)
        worst = max(worst, r["rel"], r["paths_rel"])
        worst_paths = max(worst_paths, r["paths_rel"])
        print(
            f"{r['name']:<16} {r['method']:<8} {r['t_fast']:9.3f} {r['method_numpy']:<9} "
            f"{r['t_numpy']:8.3f} {r['t_lp_full']:8.1f} {r['ratio']:5.0f}x {r['ratio_numpy']:7.0f}x "
            f"{r['rel']:10.1e} {r['paths_rel']:10.1e} {r['fallback']:9d} "
            f"{r['lp_spread']:11.2f}x {r['load']:5.1f}",
            flush=True,
        )
    slow = min(rows, key=lambda r: r["ratio"])
    slow_np = min(rows, key=lambda r: r["ratio_numpy"])
    path = "numba" if kernels.available() else "numpy (numba not installed)"
    print(
        f"slowest relative to HiGHS, {path}: {slow['name']} ({slow['ratio']:.0f}x, method "
        f"{slow['method']}); numpy path: {slow_np['name']} ({slow_np['ratio_numpy']:.0f}x, "
        f"method {slow_np['method_numpy']}); HiGHS on {args.lp_subset} candidates x 3 spread over "
        f"each case, scaled to all; every side's time "
        f"the best of {args.repeat} interleaved rounds; CPU seconds"
    )
    print(f"load average after: {os.getloadavg()[0]:.2f} (1 min)")
    print(f"largest relative difference between the numba and numpy paths: {worst_paths:.1e}")
    ok = worst <= 1e-6 and worst_paths <= 1e-9
    print(
        "answers agree to 1e-6 relative (the paths to 1e-9)"
        if ok
        else "ANSWERS DIFFER beyond 1e-6 (HiGHS) or 1e-9 (paths)"
    )
    if not ok:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
