"""strategy_loads on an abscission row: eq. (9) with the pull under the joint's quadratic criterion.

Every value is checked against a closed form written out here from the row's columns
(``F = σ_t π a^2``, ``M_t = τ_s π a^3 / 2``, ``M_b = σ_t π a^3 / 4``; the stem's eq. 7-8 for the
motion limits) or against an independent dense scan of the failure surface, never against a
number the code printed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fracgrasp.crop.detachment import (
    ABSCISSION_CRITERION,
    crop_levers,
    detachment_load,
    load_tasks,
    strategy_loads,
)
from fracgrasp.crop.parameters import abscission_values
from fracgrasp.crop.table import read_crop_table
from fracgrasp.mechanics.abscission import AbscissionJoint
from fracgrasp.mechanics.axial import STRATEGIES, failure_load

ROWS = {rec.name: rec for rec in read_crop_table()}
# each row's model from its own columns (a row's whole validation fits its rig log, ~0.6 s, at
# import); every test below validates its row and fails on the other model
MODELS = {n: abscission_values(r.values, r.origin)["failure_model"] for n, r in ROWS.items()}
JOINT_ROWS = sorted(n for n, m in MODELS.items() if m == "abscission")
UNIFORM_ROWS = sorted(n for n, m in MODELS.items() if m == "uniform")
COMBINED = ("twist_and_pull", "bend_and_pull", "bend_and_twist", "bend_twist_and_pull")


def _pure(p):
    """(F_0, M_b0, M_t0) of the row's joint from its columns, by the closed forms."""
    a, s_t, t_s = p.abscission_radius, p.abscission_tensile_strength, p.abscission_shear_strength
    return s_t * math.pi * a**2, s_t * math.pi * a**3 / 4, t_s * math.pi * a**3 / 2


def _box(p):
    """(B, T) (N m): the moments Δ and Θ allow on the row's stem (eq. 7-8, virtual cylinder)."""
    c = p.section().c
    E = p.youngs_modulus
    R = p.shear_modulus if p.shear_modulus is not None else E / (2 * (1 + p.poisson_ratio))
    I, P = math.pi * c**4 / 4, math.pi * c**4 / 2  # noqa: E741 - the paper's symbol
    l = p.stem_length  # noqa: E741 - the paper's symbol
    if p.max_deflection is not None:
        B = p.max_deflection * 2 * E * I / l**2
    else:
        B = p.max_bend_angle * E * I / l
    return B, p.max_twist * R * P / l


def _index(F, M_b, M_t, pure):
    """The quadratic criterion in units of the pure loads, written out (not failure_index)."""
    F0, B0, T0 = pure
    return np.hypot(F / F0 + M_b / B0, M_t / T0)


def _family(strategy, u, v):
    """(f, b, t) in units of the pure loads on the strategy's failure surface, u, v in [0, 1].

    The angle on the quarter circle ``(f + b)^2 + t^2 = 1`` (u) and the share of the normal
    part that bends (v, for bend_twist_and_pull only); bend_and_pull's split is u itself.
    """
    theta = u * math.pi / 2
    zero = np.zeros_like(u)
    if strategy == "twist_and_pull":
        return np.cos(theta), zero, np.sin(theta)
    if strategy == "bend_and_twist":
        return zero, np.cos(theta), np.sin(theta)
    if strategy == "bend_and_pull":
        return 1 - u, u, zero
    s = np.cos(theta)
    return s * (1 - v), s * v, np.sin(theta)


def _scan(strategy, pure, levers, box, n=401):
    """The least hand force on the strategy's failure surface within the box, by brute force.

    A grid of n points in u (n x n in (u, v) for bend_twist_and_pull), then the same grid again
    over the two cells around the best sample, until the cells are below 1e-11.  Returns (cost,
    F, M_b, M_t) of the best sample, cost inf when no sample fits the box.
    """
    F0, B0, T0 = pure
    l_b, l_t = levers
    B, T = box
    two = strategy == "bend_twist_and_pull"
    lo, hi = np.zeros(2), np.ones(2)
    best = (math.inf, math.nan, math.nan, math.nan)
    while (hi - lo).max() > 1e-11 * (n - 1):
        u = np.linspace(lo[0], hi[0], n)
        v = np.linspace(lo[1], hi[1], n) if two else np.zeros(1)
        uu, vv = (a.ravel() for a in np.meshgrid(u, v))
        f, b, t = _family(strategy, uu, vv)
        F, M_b, M_t = f * F0, b * B0, t * T0
        ok = (M_b <= B) & (M_t <= T)
        cost = np.where(ok, np.hypot(np.hypot(F, M_b / l_b), M_t / l_t), np.inf)
        k = int(np.argmin(cost))
        if cost[k] == math.inf:
            return best
        if cost[k] < best[0]:
            best = (float(cost[k]), float(F[k]), float(M_b[k]), float(M_t[k]))
        width = (hi - lo) / (n - 1)
        centre = np.array([uu[k], vv[k]])
        lo, hi = np.maximum(centre - 2 * width, 0.0), np.minimum(centre + 2 * width, 1.0)
    return best


@pytest.mark.parametrize("name", JOINT_ROWS)
def test_pure_loads_are_the_joints_closed_forms(name):
    p = ROWS[name].validate()
    loads = strategy_loads(p)
    F0, B0, T0 = _pure(p)
    B, T = _box(p)
    assert list(loads) == list(STRATEGIES)
    pull = loads["pull"]
    assert pull.feasible and (pull.F, pull.M_b, pull.M_t) == (pytest.approx(F0, rel=1e-12), 0, 0)
    for w in loads.values():
        assert w.criterion == ABSCISSION_CRITERION
        assert (w.pure_axial_force, w.pure_bending_moment, w.pure_torsion_moment) == pytest.approx(
            (F0, B0, T0), rel=1e-12
        )
        assert (w.M_b_max, w.M_t_max) == pytest.approx((B, T), rel=1e-12)
        assert w.levers == crop_levers(p)
    # a one-moment strategy is feasible exactly when its pure moment fits the stem's box
    for strategy, pure, limit, field in (("bend", B0, B, "M_b"), ("twist", T0, T, "M_t")):
        w = loads[strategy]
        assert w.feasible == (pure <= limit)
        if w.feasible:
            assert getattr(w, field) == pytest.approx(pure, rel=1e-12) and w.mode == strategy
        else:
            assert "abscission joint" in w.reason and f"{pure:.4g}" in w.reason


def test_the_apple_and_cherry_rows_cover_both_pure_moments():
    # the pure-load test above sees a feasible bend (apple) and a feasible twist (cherry)
    apple, cherry = (
        strategy_loads(ROWS["apple"].validate()),
        strategy_loads(ROWS["cherry"].validate()),
    )
    assert apple["bend"].feasible and not apple["twist"].feasible
    assert cherry["twist"].feasible and not cherry["bend"].feasible


@pytest.mark.parametrize("name", JOINT_ROWS)
@pytest.mark.parametrize("strategy", COMBINED)
def test_combined_loads_lie_on_the_criterion_and_are_the_least(name, strategy):
    p = ROWS[name].validate()
    w = strategy_loads(p)[strategy]
    pure, levers, box = _pure(p), crop_levers(p), _box(p)
    assert w.feasible
    assert _index(w.F, w.M_b, w.M_t, pure) == pytest.approx(1.0, rel=1e-12)
    assert w.M_b <= box[0] * (1 + 1e-12) and w.M_t <= box[1] * (1 + 1e-12)
    used = set(STRATEGIES[strategy])
    for load, value in (("F", w.F), ("M_b", w.M_b), ("M_t", w.M_t)):
        assert value >= 0 and (load in used or value == 0)
    cost = math.hypot(w.F, w.M_b / levers[0], w.M_t / levers[1])
    assert w.objective == pytest.approx(cost, rel=1e-12)
    best = _scan(strategy, pure, levers, box)[0]
    assert cost <= best * (1 + 1e-9)  # no sample of the surface is cheaper
    assert cost >= best * (1 - 1e-6)  # (a feasible load, so this checks the scan)


@settings(max_examples=40, deadline=None)
@given(
    strategy=st.sampled_from(COMBINED),
    radius=st.floats(0.3e-3, 3e-3),
    s_t=st.floats(0.5e6, 50e6),
    t_s=st.floats(0.5e6, 50e6),
    l_b=st.floats(0.01, 0.1),
    l_t=st.floats(0.005, 0.05),
    b_frac=st.floats(0.05, 2.0),
    t_frac=st.floats(0.05, 2.0),
)
def test_any_joint_optimum_is_the_scans(strategy, radius, s_t, t_s, l_b, l_t, b_frac, t_frac):
    j = AbscissionJoint(radius, s_t, t_s)
    pure = (s_t * math.pi * radius**2, s_t * math.pi * radius**3 / 4, t_s * math.pi * radius**3 / 2)
    box = (b_frac * pure[1], t_frac * pure[2])
    found = j.cheapest_failure(STRATEGIES[strategy], (l_b, l_t), box)
    best = _scan(strategy, pure, (l_b, l_t), box, n=101)[0]
    if found is None:  # only a bend and twist can miss the box: b^2 + t^2 = 1 needs a corner
        assert strategy == "bend_and_twist" and b_frac**2 + t_frac**2 < 1
        assert best == math.inf
        return
    F, M_b, M_t = found
    assert _index(F, M_b, M_t, pure) == pytest.approx(1.0, rel=1e-12)
    assert j.failure_index(F, M_b, M_t) == pytest.approx(1.0, rel=1e-12)
    assert M_b <= box[0] * (1 + 1e-12) and M_t <= box[1] * (1 + 1e-12)
    cost = math.hypot(F, M_b / l_b, M_t / l_t)
    assert cost <= best * (1 + 1e-9)  # no sample of the surface is cheaper
    assert cost >= best * (1 - 1e-6)  # (a feasible load, so this checks the scan)


def test_a_joint_between_the_two_criteria_is_in_neither():
    # a joint whose σ_t, τ_s and a equal the beam's S_u and c is the von Mises ellipse in
    # (F, M_t) shape but not the beam's modified-Mohr parabola: pull with twist differ
    j = AbscissionJoint(0.00125, 16.3e6, 16.3e6)
    F0, _, T0 = j.pull_force(), j.bending_moment(), j.twist_moment()
    F, _, M_t = j.cheapest_failure(("F", "M_t"), (0.0625, 0.0375), (math.inf, 0.6 * T0))
    # the twist costs less than the pull (T0 / l_t < F0), so twist to Θ and pull the rest
    assert (F / F0, M_t / T0) == pytest.approx((0.8, 0.6), rel=1e-12)


@pytest.mark.parametrize("name", UNIFORM_ROWS)
def test_a_uniform_row_is_the_beams_failure_load_bit_for_bit(name):
    p = ROWS[name].validate()
    assert p.failure_model == MODELS[name] == "uniform"
    loads = strategy_loads(p)
    for strategy in STRATEGIES:
        beam = failure_load(
            p.material(),
            p.section(),
            p.stem_length,
            strategy,
            limits=p.motion_limits(),
            levers=crop_levers(p),
        )
        # repr: equal to the last bit, NaN (an infeasible strategy's loads) included
        assert repr(loads[strategy]) == repr(beam)


@pytest.mark.parametrize("name", JOINT_ROWS)
def test_one_source_for_the_pull_twist_and_bend(name):
    p = ROWS[name].validate()
    loads = strategy_loads(p)
    pull, twist, bend = (detachment_load(name, s) for s in ("pull", "twist", "bend"))
    assert pull.value == loads["pull"].F  # the same function, so exactly equal
    assert twist.value == loads["twist"].pure_torsion_moment
    assert bend.value * crop_levers(p)[0] == pytest.approx(loads["bend"].pure_bending_moment)
    # detachment_load's within-limits is strategy_loads' feasibility (the stem's Δ, Θ)
    assert twist.within_limits == loads["twist"].feasible
    assert bend.within_limits == loads["bend"].feasible
    # and its motion is the optimum's (eq. 7-8 on the stem)
    if loads["twist"].feasible:
        assert loads["twist"].twist == pytest.approx(twist.motion, rel=1e-12)
    if loads["bend"].feasible:
        assert loads["bend"].bend_angle == pytest.approx(bend.motion, rel=1e-12)
    assert loads["pull"].stretch == pytest.approx(pull.motion, rel=1e-12)


@pytest.mark.parametrize("name", JOINT_ROWS)
def test_the_joints_tasks_are_its_loads(name):
    p = ROWS[name].validate()
    loads = strategy_loads(p)
    tasks = load_tasks(loads)
    assert set(tasks) == {n for n, w in loads.items() if w.feasible and w.mode == n}
    for strategy, wrench in tasks.items():
        w = loads[strategy]
        assert wrench.tolist() == [0.0, 0.0, -w.F, w.M_b, 0.0, w.M_t]


def test_the_apple_pull_is_the_joints_not_the_beams():
    # the apple: the beam's S_u pi c^2 (S_u from the measured torque) against the joint
    p = ROWS["apple"].validate()
    beam = failure_load(p.material(), p.section(), p.stem_length, "pull")
    F0 = _pure(p)[0]
    assert strategy_loads(p)["pull"].F == pytest.approx(F0, rel=1e-12)
    assert beam.F == pytest.approx(p.ultimate_strength * math.pi * p.stem_radius**2, rel=1e-12)
    assert F0 < beam.F / 3
