"""Eq. (9) with a pull (fracgrasp.mechanics.axial): closed forms, the envelope solver, invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tiers import property_tiers

from fracgrasp.mechanics.axial import (
    STRATEGIES,
    failure_load,
    twist_and_pull_closed_form,
)
from fracgrasp.mechanics.failure import FailureOptions, failure_index, failure_wrench
from fracgrasp.mechanics.materials import Material
from fracgrasp.mechanics.sections import CircularSection

DUCT = Material("d", "ductile", 300e6, yield_strength=2.2e6, poisson_ratio=0.3)
BRIT = Material("b", "brittle", 1e9, ultimate_strength=16.3e6, poisson_ratio=0.3)
# Shigley's criterion with S_uc = S_u equals the paper's modified Mohr, but has no closed
# form here: failure_load solves it on the envelope, an independent check of the solver.
SHIG = Material("s", "brittle", 1e9, ultimate_strength=16.3e6, poisson_ratio=0.3)
STEM = CircularSection(0.00125)
LENGTH = 0.025
LEVERS = (0.0625, 0.0375)


def _intercepts(m, s=STEM):
    S = m.failure_strength
    tors = S / math.sqrt(3.0) if m.behaviour == "ductile" else S
    return S * s.area, S * s.I / s.c, tors * s.P / s.c


@pytest.mark.parametrize("m", [DUCT, BRIT])
def test_pure_strategies_are_the_intercepts(m):
    F0, A, T0 = _intercepts(m)
    pull = failure_load(m, STEM, LENGTH, "pull")
    bend = failure_load(m, STEM, LENGTH, "bend")
    twist = failure_load(m, STEM, LENGTH, "twist")
    assert (pull.F, pull.M_b, pull.M_t) == (pytest.approx(F0, rel=1e-13), 0.0, 0.0)
    assert (bend.F, bend.M_b, bend.M_t) == (0.0, pytest.approx(A, rel=1e-13), 0.0)
    assert (twist.F, twist.M_b, twist.M_t) == (0.0, 0.0, pytest.approx(T0, rel=1e-13))
    assert pull.objective_unit == "N" and twist.objective_unit == "N·m"
    assert pull.stretch == pytest.approx(m.failure_strength * LENGTH / m.E, rel=1e-13)
    assert pull.wrench.tolist() == [0.0, 0.0, -pull.F, 0.0, 0.0, 0.0]


def test_pure_twist_beyond_theta_is_infeasible_with_the_reason():
    T0 = _intercepts(BRIT)[2]
    k_t = BRIT.R * STEM.P / LENGTH
    theta = 0.5 * T0 / k_t
    w = failure_load(BRIT, STEM, LENGTH, "twist", limits={"max_twist": theta})
    assert not w.feasible and math.isnan(w.M_t) and w.active_limits == ("max_twist",)
    assert "beyond" in w.reason and "Θ" in w.reason


@pytest.mark.parametrize("fraction", [0.2, 0.6, 0.95])
def test_twist_and_pull_von_mises_twists_to_theta_and_pulls_the_rest(fraction):
    F0, _, T0 = _intercepts(DUCT)
    k_t = DUCT.R * STEM.P / LENGTH
    # A long twisting lever makes the twist cheaper than the pull: b = T0 / l_t < a = F0.
    w = failure_load(
        DUCT,
        STEM,
        LENGTH,
        "twist_and_pull",
        limits={"max_twist": fraction * T0 / k_t},
        levers=LEVERS,
    )
    assert w.mode == "twist_and_pull" and w.active_limits == ("max_twist",)
    assert w.M_t == pytest.approx(fraction * T0, rel=1e-12)
    assert w.F == pytest.approx(F0 * math.sqrt(1 - fraction**2), rel=1e-12)
    # On the ellipse (sigma / S_y)^2 + 3 (tau / S_y)^2 = 1.
    g = failure_index(DUCT, 0.0, w.M_t * STEM.c / STEM.P, sigma_axial=w.F / STEM.area)
    assert g == pytest.approx(1.0, rel=1e-12)
    assert w.twist == pytest.approx(fraction * T0 / k_t, rel=1e-12)


def test_twist_and_pull_von_mises_is_a_pull_when_the_pull_is_cheaper():
    F0, _, T0 = _intercepts(DUCT)
    w = failure_load(DUCT, STEM, LENGTH, "twist_and_pull", levers=(1.0, 0.9 * T0 / F0))
    assert w.mode == "pull" and w.F == pytest.approx(F0, rel=1e-13) and w.M_t == 0.0


@pytest.mark.parametrize("lever_t", [0.0375, 0.002, 1e-4])
def test_twist_and_pull_modified_mohr_interior_optimum(lever_t):
    # On sigma = S_u - tau^2 / S_u the cost a^2 f^2 + b^2 t^2 is least at t^2 = 1 - b^2 / (2 a^2).
    F0, _, T0 = _intercepts(BRIT)
    a, b = F0, T0 / lever_t
    w = failure_load(BRIT, STEM, LENGTH, "twist_and_pull", levers=(1.0, lever_t))
    u = max(1.0 - b * b / (2 * a * a), 0.0)
    assert w.M_t == pytest.approx(T0 * math.sqrt(u), rel=1e-13, abs=1e-300)
    assert w.F == pytest.approx(F0 * (1 - u), rel=1e-13)
    assert w.objective == pytest.approx(math.hypot(a * (1 - u), b * math.sqrt(u)), rel=1e-13)
    sigma_a = w.F / STEM.area
    tau = w.M_t * STEM.c / STEM.P
    assert sigma_a / 2 + math.hypot(sigma_a / 2, tau) == pytest.approx(BRIT.S_u, rel=1e-12)
    # The envelope solver (Shigley with S_uc = S_u) finds the same optimum.
    s = failure_load(
        SHIG,
        STEM,
        LENGTH,
        "twist_and_pull",
        levers=(1.0, lever_t),
        criterion="shigley_modified_mohr",
    )
    assert s.objective == pytest.approx(w.objective, rel=1e-12)
    assert s.M_t == pytest.approx(w.M_t, rel=1e-6, abs=1e-9 * T0)
    assert s.F == pytest.approx(w.F, rel=1e-4, abs=1e-9 * F0)


def test_twist_and_pull_modified_mohr_with_a_twist_limit():
    F0, _, T0 = _intercepts(BRIT)
    k_t = BRIT.R * STEM.P / LENGTH
    w = failure_load(
        BRIT, STEM, LENGTH, "twist_and_pull", limits={"max_twist": 0.5 * T0 / k_t}, levers=LEVERS
    )
    assert w.M_t == pytest.approx(0.5 * T0, rel=1e-12) and w.F == pytest.approx(0.75 * F0)
    assert w.active_limits == ("max_twist",)
    s = failure_load(
        SHIG,
        STEM,
        LENGTH,
        "twist_and_pull",
        limits={"max_twist": 0.5 * T0 / k_t},
        levers=LEVERS,
        criterion="shigley_modified_mohr",
    )
    assert (s.F, s.M_t) == (pytest.approx(w.F, rel=1e-10), pytest.approx(w.M_t, rel=1e-10))


@pytest.mark.parametrize("m", [DUCT, BRIT])
def test_bend_and_pull_is_the_foot_of_the_perpendicular(m):
    # On k_a F + k_b M_b = S the least F^2 + (M_b / l_b)^2 is at (F, M_b) = lam (k_a, k_b l_b^2).
    S = m.failure_strength
    k_a, k_b = 1 / STEM.area, STEM.c / STEM.I
    l_b = LEVERS[0]
    lam = S / (k_a**2 + k_b**2 * l_b**2)
    w = failure_load(m, STEM, LENGTH, "bend_and_pull", levers=LEVERS)
    assert w.F == pytest.approx(lam * k_a, rel=1e-12)
    assert w.M_b == pytest.approx(lam * k_b * l_b**2, rel=1e-12)
    assert w.objective < min(
        failure_load(m, STEM, LENGTH, "pull").objective,
        failure_load(m, STEM, LENGTH, "bend", levers=LEVERS).objective,
    )


def test_bend_and_pull_with_the_bend_limit_pulls_the_rest():
    S = BRIT.S_u
    A = S * STEM.I / STEM.c
    EI = BRIT.E * STEM.I
    limit = 0.3 * A * LENGTH / EI  # a bend angle that allows 30 % of the bending moment
    w = failure_load(
        BRIT, STEM, LENGTH, "bend_and_pull", limits={"max_bend_angle": limit}, levers=LEVERS
    )
    assert w.M_b == pytest.approx(0.3 * A, rel=1e-12)
    assert w.F == pytest.approx(0.7 * S * STEM.area, rel=1e-12)
    assert w.active_limits == ("max_bend_angle",)
    assert w.bend_angle == pytest.approx(limit, rel=1e-12)


@pytest.mark.parametrize("m", [DUCT, BRIT])
@pytest.mark.parametrize("levers", [None, LEVERS])
def test_bend_and_twist_is_the_papers_eq9(m, levers):
    weights = None if levers is None else (1 / levers[0], 1 / levers[1])
    for lim in (
        {"max_bend_angle": 0.1, "max_twist": 0.5},
        {"max_bend_angle": 0.01, "max_twist": 0.1},
    ):
        w = failure_load(m, STEM, LENGTH, "bend_and_twist", limits=lim, levers=levers)
        ref = failure_wrench(m, STEM, LENGTH, **lim, options=FailureOptions(weights=weights))
        assert w.feasible == ref.feasible and w.active_limits == ref.active_limits
        if ref.feasible:
            assert (w.F, w.M_b, w.M_t) == (0.0, ref.M_b, ref.M_t)
        else:
            assert math.isnan(w.M_b) and w.reason


def test_mixing_a_force_and_a_moment_needs_levers():
    with pytest.raises(ValueError, match="needs levers"):
        failure_load(BRIT, STEM, LENGTH, "twist_and_pull")
    with pytest.raises(ValueError, match="strategy must be one of"):
        failure_load(BRIT, STEM, LENGTH, "yank")
    with pytest.raises(ValueError, match="unknown keys"):
        failure_load(BRIT, STEM, LENGTH, "pull", limits={"max_bend": 0.1})
    with pytest.raises(ValueError, match="bending lever"):
        failure_load(BRIT, STEM, LENGTH, "bend_and_pull", levers=(0.0, 0.1))
    weak_c = Material("w", "brittle", 1e9, ultimate_strength=16.3e6, compressive_strength=8e6)
    with pytest.raises(ValueError, match="compressive_strength"):
        failure_load(
            weak_c,
            STEM,
            LENGTH,
            "bend_and_pull",
            levers=LEVERS,
            criterion="shigley_modified_mohr",
        )


limit = st.one_of(st.none(), st.floats(0.005, 2.0))


def more_loads_never_cost_more_and_the_optimum_fails_the_stem(m, bend, twist, l_b, l_t):
    lim = {"max_bend_angle": bend, "max_twist": twist}
    out = {s: failure_load(m, STEM, LENGTH, s, limits=lim, levers=(l_b, l_t)) for s in STRATEGIES}
    full = out["bend_twist_and_pull"]
    assert full.feasible
    for name, w in out.items():
        if w.feasible:
            assert full.objective <= w.objective * (1 + 1e-9), name
            sigma = w.F / STEM.area + w.M_b * STEM.c / STEM.I
            g = failure_index(m, 0.0, w.M_t * STEM.c / STEM.P, sigma_axial=sigma)
            assert g == pytest.approx(1.0, rel=1e-9), name
            assert w.M_b <= w.M_b_max * (1 + 1e-9) and w.M_t <= w.M_t_max * (1 + 1e-9)
    assert out["twist_and_pull"].objective <= out["pull"].objective * (1 + 1e-12)


# one body in both tiers (tests/tiers.py): its first 10 examples here, all 30 in the slow tier
(
    test_more_loads_never_cost_more_and_the_optimum_fails_the_stem,
    test_more_loads_never_cost_more_and_the_optimum_fails_the_stem_30,
) = property_tiers(
    more_loads_never_cost_more_and_the_optimum_fails_the_stem,
    st.sampled_from([DUCT, BRIT]),
    limit,
    limit,
    st.floats(0.005, 0.2),
    st.floats(0.002, 0.2),
    examples=30,
    default=10,
)


@pytest.mark.parametrize("m", [DUCT, BRIT])
def test_full_optimum_against_dense_sampling(m):
    # Sample (M_b, M_t) within the limits, with the least F that fails the stem from the
    # closed-form envelopes (von Mises: sigma = sqrt(S^2 - 3 tau^2); modified Mohr:
    # sigma = S - tau^2 / S); none is cheaper than the solver's optimum.
    lim = {"max_bend_angle": 0.05, "max_twist": 0.4}
    w = failure_load(m, STEM, LENGTH, "bend_twist_and_pull", limits=lim, levers=LEVERS)
    k_a, k_b, k_s = 1 / STEM.area, STEM.c / STEM.I, STEM.c / STEM.P
    S = m.failure_strength
    mb, mt = np.meshgrid(
        np.linspace(0.0, min(w.M_b_max, w.pure_bending_moment), 801),
        np.linspace(0.0, min(w.M_t_max, w.pure_torsion_moment), 801),
    )
    tau = k_s * mt
    if m.behaviour == "ductile":
        sigma = np.sqrt(np.maximum(S * S - 3 * tau * tau, 0.0))
    else:
        sigma = S - tau * tau / S
    F = np.maximum(sigma - k_b * mb, 0.0) / k_a
    best = float(np.min(np.sqrt(F**2 + (mb / LEVERS[0]) ** 2 + (mt / LEVERS[1]) ** 2)))
    assert w.objective <= best * (1 + 1e-9)
    assert w.objective >= best * (1 - 1e-3)  # the grid is within 0.1 % of the optimum


@given(
    st.sampled_from(["von_mises", "modified_mohr"]),
    st.floats(0.01, 100.0),
    st.floats(0.01, 100.0),
    st.floats(0.0, 2.0),
)
@settings(max_examples=50, deadline=None)
def test_twist_and_pull_closed_form_against_a_dense_envelope(criterion, a, b, t_max):
    f, t = twist_and_pull_closed_form(criterion, a, b, t_max)
    ts = np.sqrt(np.linspace(0.0, min(1.0, t_max) ** 2, 20001))  # uniform in u = t^2
    fs = np.sqrt(1 - ts**2) if criterion == "von_mises" else 1 - ts**2
    best = float(np.min(np.hypot(a * fs, b * ts)))
    assert t <= min(1.0, t_max) + 1e-15
    assert math.hypot(a * f, b * t) <= best * (1 + 1e-12)
    # A local minimum too: no nearby point of the feasible envelope is cheaper.
    u_max = min(1.0, t_max) ** 2
    for du in (-1e-2, -1e-4, -1e-6, 1e-6, 1e-4, 1e-2):
        u = min(max(t * t + du, 0.0), u_max)
        fu = math.sqrt(1 - u) if criterion == "von_mises" else 1 - u
        assert math.hypot(a * fu, b * math.sqrt(u)) >= math.hypot(a * f, b * t) * (1 - 1e-13)


def full_optimum_against_the_closed_form_envelope_in_one_variable(m, bend, twist, l_b, l_t):
    # With s = sigma / S at the outer fibre: t = M_t / T0 = sqrt(1 - s^2) (von Mises) or
    # sqrt(1 - s) (modified Mohr); sigma's cheapest split is the Lagrange point clipped at B.
    lim = {"max_bend_angle": bend, "max_twist": twist}
    w = failure_load(m, STEM, LENGTH, "bend_twist_and_pull", limits=lim, levers=(l_b, l_t))
    S = m.failure_strength
    F0, _, T0 = _intercepts(m)
    k_a, k_b = 1 / STEM.area, STEM.c / STEM.I
    B, T = w.M_b_max, w.M_t_max
    ductile = m.behaviour == "ductile"

    def cost(s):
        t = np.sqrt(np.maximum(1 - s * s, 0.0)) if ductile else np.sqrt(np.maximum(1 - s, 0.0))
        sigma = s * S
        mb = np.minimum(sigma * (k_b * l_b**2) / (k_a**2 + k_b**2 * l_b**2), B)
        F = (sigma - k_b * mb) / k_a
        ok = T0 * t <= T * (1 + 1e-12)
        return np.where(ok, np.sqrt(F**2 + (mb / l_b) ** 2 + (T0 * t / l_t) ** 2), np.inf)

    s = np.linspace(0.0, 1.0, 200001)
    c = cost(s)
    i = int(np.argmin(c))
    fine = np.linspace(s[max(i - 1, 0)], s[min(i + 1, len(s) - 1)], 200001)
    best = float(np.min(cost(fine)))
    assert w.objective == pytest.approx(best, rel=1e-9)


# one body in both tiers (tests/tiers.py): its first 8 examples here, all 25 in the slow tier
(
    test_full_optimum_against_the_closed_form_envelope_in_one_variable,
    test_full_optimum_against_the_closed_form_envelope_in_one_variable_25,
) = property_tiers(
    full_optimum_against_the_closed_form_envelope_in_one_variable,
    st.sampled_from([DUCT, BRIT]),
    limit,
    limit,
    st.floats(0.005, 0.2),
    st.floats(0.002, 0.2),
    examples=25,
    default=8,
)
