"""Failure task (eq. 3-9): closed forms, exact eq. (9) vs dense boundary sampling, invariants."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from tiers import property_tiers

import fracgrasp as fg
from fracgrasp.core import validation
from fracgrasp.mechanics.failure import (
    FailureOptions,
    _shigley_index,
    bending_stress,
    failure_boundary,
    failure_index,
    failure_wrench,
    principal_stresses,
    pure_bending_moment,
    pure_torsion_moment,
    shear_stress,
    von_mises_stress,
)
from fracgrasp.mechanics.materials import Material
from fracgrasp.mechanics.sections import CircularSection, SquareSection
from fracgrasp.mechanics.stiffness import (
    bend_angle,
    bending_stiffness,
    tip_deflection,
    torsional_stiffness,
    twist_angle,
)

stress = st.floats(-1e9, 1e9)

# The property tests below draw materials and motion limits from the maths, not from a
# person's typing, so strengths above E and limits above 180 deg are expected there; the
# warnings themselves are tested on their own (here and in test_materials.py).
pytestmark = [
    pytest.mark.filterwarnings("ignore:.*above 180 deg:UserWarning"),
    pytest.mark.filterwarnings("ignore:.*exceeds youngs_modulus:UserWarning"),
]


# --------------------------------------------------------------------------- closed forms


@pytest.mark.parametrize("c", [0.0015, 0.003, 0.02])
def test_pure_bending_and_torsion_closed_forms(c):
    s = CircularSection(c)
    duct = Material("d", "ductile", 200e9, yield_strength=250e6, poisson_ratio=0.3)
    brit = Material("b", "brittle", 10e9, ultimate_strength=40e6, poisson_ratio=0.3)
    assert pure_bending_moment(duct, s) == pytest.approx(250e6 * math.pi * c**3 / 4, rel=1e-13)
    assert pure_torsion_moment(duct, s) == pytest.approx(
        250e6 * math.pi * c**3 / (2 * math.sqrt(3)), rel=1e-13
    )
    assert pure_torsion_moment(brit, s) == pytest.approx(40e6 * math.pi * c**3 / 2, rel=1e-13)
    assert pure_bending_moment(brit, s) == pytest.approx(40e6 * math.pi * c**3 / 4, rel=1e-13)
    # The same numbers come out of eq. (9) without limits.
    w = failure_wrench(duct, s, 0.05)
    assert (w.mode, w.M_t) == ("bending", 0.0)
    assert w.M_b == pytest.approx(250e6 * math.pi * c**3 / 4, rel=1e-13)


def test_steel_rod_pure_bending_yield_moment(steel, steel_section):
    # S_y pi c^3 / 4 with Table 1: 220 MPa, c = 3 mm.
    assert pure_bending_moment(steel, steel_section) == pytest.approx(
        220e6 * math.pi * 0.003**3 / 4, rel=1e-13
    )


def test_square_uses_its_virtual_cylinder(wood, wood_section):
    c = 0.007 / math.sqrt(2)
    assert pure_bending_moment(wood, wood_section) == pytest.approx(
        40e6 * math.pi * c**3 / 4, rel=1e-13
    )
    assert bending_stress(1.0, wood_section) == pytest.approx(4 / (math.pi * c**3), rel=1e-13)
    assert shear_stress(1.0, wood_section) == pytest.approx(2 / (math.pi * c**3), rel=1e-13)


@given(sigma=stress, tau=stress)
def test_von_mises_of_principal_stresses(sigma, tau):
    sa, sb = principal_stresses(sigma, tau)
    assert sa >= sb
    assert sa + sb == pytest.approx(sigma, abs=1e-6 * (abs(sigma) + abs(tau)) + 1e-300)
    # hypot: sigma**2 would underflow for the tiny stresses hypothesis tries
    assert von_mises_stress(sa, sb) == pytest.approx(
        math.hypot(sigma, math.sqrt(3) * tau), rel=1e-9, abs=1e-300
    )


@given(sigma=stress, tau=stress, ratio=st.floats(1.0, 5.0))
def test_shigley_reduces_to_the_paper_with_equal_strengths(sigma, tau, ratio):
    equal = Material("m", "brittle", 1e9, ultimate_strength=50e6)
    stronger = Material(
        "m", "brittle", 1e9, ultimate_strength=50e6, compressive_strength=ratio * 50e6
    )
    g_paper = failure_index(equal, sigma, tau)
    assert failure_index(equal, sigma, tau, "shigley_modified_mohr") == pytest.approx(
        g_paper, rel=1e-12, abs=1e-300
    )
    # A stronger compressive side can only delay failure, never below the tension cut-off sA / S_u.
    g_s = failure_index(stronger, sigma, tau, "shigley_modified_mohr")
    sa = principal_stresses(abs(sigma), tau)[0]
    assert sa / 50e6 * (1 - 1e-12) <= g_s <= g_paper * (1 + 1e-12) + 1e-300


def test_shigley_second_quadrant_branch():
    m = Material("m", "brittle", 1e9, ultimate_strength=100e6, compressive_strength=300e6)
    # sA = 10, sB = -50 (|sB/sA| > 1): (S_uc - S_ut) sA / (S_uc S_ut) - sB / S_uc.
    sigma, tau = -40.0e6, math.sqrt(500.0) * 1e6
    sa, sb = principal_stresses(sigma, tau)
    assert (sa, sb) == pytest.approx((10e6, -50e6), rel=1e-12)
    expected = (300e6 - 100e6) * 10e6 / (300e6 * 100e6) + 50e6 / 300e6
    assert float(_shigley_index(sa, sb, 100e6, 300e6)) == pytest.approx(expected, rel=1e-12)
    # The index takes the worse of both outer fibres: +40 MPa gives sA = 50, sB = -10 -> 50 / 100.
    assert failure_index(m, sigma, tau, "shigley_modified_mohr") == pytest.approx(0.5, rel=1e-12)


def test_stiffness_closed_forms(steel, wood, wood_section):
    s = CircularSection(0.003)
    I_c, P_c = math.pi * 0.003**4 / 4, math.pi * 0.003**4 / 2
    assert bending_stiffness(steel, s, 0.02) == pytest.approx(2 * 207e9 * I_c / 0.02**2, rel=1e-14)
    assert torsional_stiffness(steel, s, 0.02) == pytest.approx(steel.R * P_c / 0.02, rel=1e-14)
    # Real stiffness of the circle is the virtual one; the square is softer than its cylinder.
    assert bending_stiffness(steel, s, 0.02, "real") == bending_stiffness(steel, s, 0.02)
    assert bending_stiffness(wood, wood_section, 0.03, "real") < bending_stiffness(
        wood, wood_section, 0.03
    )
    assert torsional_stiffness(wood, wood_section, 0.03, "real") < torsional_stiffness(
        wood, wood_section, 0.03
    )


@given(M=st.floats(0.0, 100.0), length=st.floats(1e-3, 1.0))
def test_tip_deflection_is_half_the_slope_times_length(steel, M, length):
    s = CircularSection(0.003)
    assert tip_deflection(M, steel, s, length) == pytest.approx(
        bend_angle(M, steel, s, length) * length / 2, rel=1e-12, abs=1e-300
    )
    assert twist_angle(M, steel, s, length) == pytest.approx(
        M * length / (steel.R * s.P), rel=1e-12, abs=1e-300
    )


# --------------------------------------------------------------------------- eq. (9)


@st.composite
def problems(draw):
    """A random material, criterion, circle and beam length."""
    criterion = draw(st.sampled_from(["von_mises", "modified_mohr", "shigley_modified_mohr"]))
    strength = draw(st.floats(1e6, 1e9))
    E = draw(st.floats(1e8, 3e11))
    nu = draw(st.floats(0.0, 0.5))
    if criterion == "von_mises":
        m = Material("m", "ductile", E, yield_strength=strength, poisson_ratio=nu)
    else:
        ratio = draw(st.floats(0.5, 4.0)) if criterion == "shigley_modified_mohr" else 1.0
        m = Material(
            "m",
            "brittle",
            E,
            ultimate_strength=strength,
            compressive_strength=ratio * strength,
            poisson_ratio=nu,
        )
    s = CircularSection(draw(st.floats(5e-4, 2e-2)))
    length = draw(st.floats(1e-3, 0.5))
    return m, s, length, criterion


@st.composite
def tasks(draw):
    """A random problem and box of motion limits (as fractions of the boundary intercepts)."""
    m, s, length, criterion = draw(problems())
    A = pure_bending_moment(m, s, criterion)
    At = pure_torsion_moment(m, s, criterion)
    beta = draw(st.one_of(st.none(), st.floats(0.0, 1.5)))
    gamma = draw(st.one_of(st.none(), st.floats(0.0, 1.5)))
    limits = {}
    if beta is not None:
        limits["max_bend_angle"] = bend_angle(beta * A, m, s, length)
    if gamma is not None:
        limits["max_twist"] = twist_angle(gamma * At, m, s, length)
    return m, s, length, criterion, limits


@st.composite
def infeasible_tasks(draw):
    """A bending limit below pure bending and a twist limit below what it then needs."""
    m, s, length, criterion = draw(problems())
    A = pure_bending_moment(m, s, criterion)
    delta = bend_angle(draw(st.floats(0.0, 0.95)) * A, m, s, length)
    needed = failure_wrench(
        m, s, length, max_bend_angle=delta, options=FailureOptions(criterion=criterion)
    ).twist
    theta = draw(st.floats(0.0, 0.95)) * needed
    return m, s, length, criterion, {"max_bend_angle": delta, "max_twist": theta}


def _sampled_optimum(m, s, criterion, B, T, weights=(1.0, 1.0), n=40001):
    psi = np.linspace(0.0, np.pi / 2, n)
    mb, mt = failure_boundary(m, s, psi, criterion)
    ok = (mb <= B * (1 + 1e-12)) & (mt <= T * (1 + 1e-12))
    if not ok.any():
        return None
    norms = np.hypot(weights[0] * mb, weights[1] * mt)[ok]
    return float(norms.min())


def exact_optimum_matches_dense_sampling(task, weights):
    m, s, length, criterion, limits = task
    w = failure_wrench(
        m, s, length, **limits, options=FailureOptions(criterion=criterion, weights=weights)
    )
    sampled = _sampled_optimum(m, s, criterion, w.M_b_max, w.M_t_max, w.weights)
    if sampled is None:
        # Either truly infeasible, or the feasible arc is narrower than the sampling step.
        if w.feasible:
            assert w.M_b <= w.M_b_max * (1 + 1e-9) and w.M_t <= w.M_t_max * (1 + 1e-9)
    else:
        assert w.feasible
        assert w.objective <= sampled * (1 + 1e-9)
        assert w.objective >= sampled * (1 - 1e-3)


# one body in both tiers (tests/tiers.py): its first 40 examples here, all 150 in the slow tier
test_exact_optimum_matches_dense_sampling, test_exact_optimum_matches_dense_sampling_150 = (
    property_tiers(
        exact_optimum_matches_dense_sampling,
        task=tasks(),
        weights=st.one_of(st.none(), st.tuples(st.floats(0.1, 10.0), st.floats(0.1, 10.0))),
        examples=150,
        default=40,
    )
)


def result_lies_on_the_failure_boundary_inside_the_box(task):
    m, s, length, criterion, limits = task
    w = failure_wrench(m, s, length, **limits, options=FailureOptions(criterion=criterion))
    if not w.feasible:
        assert math.isnan(w.M_b) and math.isnan(w.M_t) and w.mode is None
        return
    g = failure_index(m, bending_stress(w.M_b, s), shear_stress(w.M_t, s), criterion)
    assert g == pytest.approx(1.0, rel=1e-9)
    assert 0.0 <= w.M_b <= w.M_b_max * (1 + 1e-9)
    assert 0.0 <= w.M_t <= w.M_t_max * (1 + 1e-9)
    assert w.wrench.tolist() == [0.0, 0.0, 0.0, w.M_b, 0.0, w.M_t]


test_result_lies_on_the_failure_boundary_inside_the_box, test_result_lies_on_the_boundary_150 = (
    property_tiers(
        result_lies_on_the_failure_boundary_inside_the_box,
        task=tasks(),
        examples=150,
        default=40,
    )
)


def closed_form_and_boundary_solver_agree(task):
    m, s, length, criterion, limits = task
    assume(criterion != "shigley_modified_mohr")
    a = failure_wrench(
        m, s, length, **limits, options=FailureOptions(criterion=criterion, method="closed_form")
    )
    b = failure_wrench(
        m, s, length, **limits, options=FailureOptions(criterion=criterion, method="boundary")
    )
    assert a.feasible == b.feasible
    if a.feasible:
        assert (b.M_b, b.M_t) == pytest.approx((a.M_b, a.M_t), rel=1e-8, abs=1e-10 * a.norm)
        assert a.mode == b.mode
    else:
        assert b.required_max_bend_angle == pytest.approx(a.required_max_bend_angle, rel=1e-8)
        assert b.required_max_twist == pytest.approx(a.required_max_twist, rel=1e-8)


test_closed_form_and_boundary_solver_agree, test_closed_form_and_boundary_solver_agree_100 = (
    property_tiers(closed_form_and_boundary_solver_agree, task=tasks(), examples=100, default=25)
)


def homogeneity(task, k, s_geo):
    """Scaling strengths and moduli by k scales the wrench by k; scaling c and length by s, by s^3."""
    m, s, length, criterion, limits = task
    w = failure_wrench(m, s, length, **limits, options=FailureOptions(criterion=criterion))

    def scaled(v):
        return None if v is None else v * k

    m_k = Material(
        "m",
        m.behaviour,
        m.E * k,
        yield_strength=scaled(m.yield_strength),
        ultimate_strength=scaled(m.ultimate_strength),
        shear_modulus=m.R * k,
        compressive_strength=scaled(m.compressive_strength),
    )
    w_k = failure_wrench(m_k, s, length, **limits, options=FailureOptions(criterion=criterion))
    w_s = failure_wrench(
        m,
        CircularSection(s.c * s_geo),
        length * s_geo,
        **limits,
        options=FailureOptions(criterion=criterion),
    )
    assert w_k.feasible == w.feasible == w_s.feasible
    if w.feasible:
        # abs: where the bending limit meets the boundary next to its M_b intercept, M_t grows like
        # sqrt(A - M_b) (von Mises: M_t = sqrt(4/3 (A^2 - M_b^2))), so rounding of ~1e-15 in M_b
        # shows as ~1e-7 of the norm in M_t; 1e-6 leaves room for that and nothing more.
        assert (w_k.M_b, w_k.M_t) == pytest.approx(
            (k * w.M_b, k * w.M_t), rel=1e-7, abs=1e-6 * k * w.norm
        )
        f = s_geo**3
        assert (w_s.M_b, w_s.M_t) == pytest.approx(
            (f * w.M_b, f * w.M_t), rel=1e-7, abs=1e-6 * f * w.norm
        )


test_homogeneity, test_homogeneity_60 = property_tiers(
    homogeneity,
    task=tasks(),
    k=st.floats(0.1, 10.0),
    s_geo=st.floats(0.2, 5.0),
    examples=60,
    default=15,
)


def _norm(w):
    return w.norm if w.feasible else math.inf


def monotone_in_delta_and_theta(task, factors):
    m, s, length, criterion, limits = task
    A = pure_bending_moment(m, s, criterion)
    At = pure_torsion_moment(m, s, criterion)
    base_delta = bend_angle(A, m, s, length)
    base_theta = twist_angle(At, m, s, length)
    factors = sorted(factors)
    theta = limits.get("max_twist")
    norms = [
        _norm(
            failure_wrench(
                m,
                s,
                length,
                max_bend_angle=f * base_delta,
                max_twist=theta,
                options=FailureOptions(criterion=criterion),
            )
        )
        for f in factors
    ]
    assert all(b <= a * (1 + 1e-9) for a, b in zip(norms, norms[1:], strict=False))
    delta = limits.get("max_bend_angle")
    norms = [
        _norm(
            failure_wrench(
                m,
                s,
                length,
                max_bend_angle=delta,
                max_twist=f * base_theta,
                options=FailureOptions(criterion=criterion),
            )
        )
        for f in factors
    ]
    assert all(b <= a * (1 + 1e-9) for a, b in zip(norms, norms[1:], strict=False))


test_monotone_in_delta_and_theta, test_monotone_in_delta_and_theta_60 = property_tiers(
    monotone_in_delta_and_theta,
    task=tasks(),
    factors=st.lists(st.floats(0.05, 3.0), min_size=2, max_size=5),
    examples=60,
    default=15,
)


def required_relaxation_is_the_smallest(task):
    m, s, length, criterion, limits = task
    w = failure_wrench(m, s, length, **limits, options=FailureOptions(criterion=criterion))
    assume(not w.feasible)
    delta, theta = limits["max_bend_angle"], limits["max_twist"]
    d_req, t_req = w.required_max_bend_angle, w.required_max_twist
    assert d_req > delta and t_req > theta
    assert failure_wrench(
        m,
        s,
        length,
        max_bend_angle=d_req * (1 + 1e-7),
        max_twist=theta,
        options=FailureOptions(criterion=criterion),
    ).feasible
    assert not failure_wrench(
        m,
        s,
        length,
        max_bend_angle=d_req * (1 - 1e-5),
        max_twist=theta,
        options=FailureOptions(criterion=criterion),
    ).feasible
    assert failure_wrench(
        m,
        s,
        length,
        max_bend_angle=delta,
        max_twist=t_req * (1 + 1e-7),
        options=FailureOptions(criterion=criterion),
    ).feasible
    assert not failure_wrench(
        m,
        s,
        length,
        max_bend_angle=delta,
        max_twist=t_req * (1 - 1e-5),
        options=FailureOptions(criterion=criterion),
    ).feasible
    # The deflection reading of the same requirement: delta = slope * length / 2.
    assert w.required_max_deflection == pytest.approx(d_req * length / 2, rel=1e-12)


test_required_relaxation_is_the_smallest, test_required_relaxation_is_the_smallest_80 = (
    property_tiers(
        required_relaxation_is_the_smallest, task=infeasible_tasks(), examples=80, default=20
    )
)


def test_deflection_and_bend_angle_readings_agree(steel):
    s, length = CircularSection(0.003), 0.1
    a = failure_wrench(steel, s, length, max_bend_angle=0.01)
    d = failure_wrench(steel, s, length, max_deflection=0.01 * length / 2)
    assert (d.M_b, d.M_t) == pytest.approx((a.M_b, a.M_t), rel=1e-12)
    assert a.active_limits == ("max_bend_angle",) and d.active_limits == ("max_deflection",)
    assert d.deflection == pytest.approx(0.01 * length / 2, rel=1e-9)


def test_modes_and_active_limits(tomato, tomato_section):
    length = 0.01
    A = pure_bending_moment(tomato, tomato_section)
    w = failure_wrench(tomato, tomato_section, length, max_bend_angle=0.0)
    assert (w.mode, w.M_b, w.active_limits) == ("torsion", 0.0, ("max_bend_angle",))
    assert w.M_t == pytest.approx(30e6 * math.pi * 0.0015**3 / 2, rel=1e-13)
    half = bend_angle(A / 2, tomato, tomato_section, length)
    w = failure_wrench(tomato, tomato_section, length, max_bend_angle=half)
    assert w.mode == "combined" and w.active_limit == "max_bend_angle"
    # On the modified-Mohr parabola M_t^2 = 4 A (A - M_b).
    assert w.M_b == pytest.approx(A / 2, rel=1e-12)
    assert w.M_t == pytest.approx(2 * math.sqrt(A * A / 2), rel=1e-12)
    assert w.bend_angle == pytest.approx(half, rel=1e-12)
    # A zero twist limit does not bind a pure-bending optimum; it makes a limited one infeasible.
    w = failure_wrench(tomato, tomato_section, length, max_twist=0.0)
    assert (w.mode, w.active_limits) == ("bending", ())
    assert not failure_wrench(
        tomato, tomato_section, length, max_bend_angle=half, max_twist=0.0
    ).feasible


def test_von_mises_ellipse_bending_always_wins(steel, steel_section):
    """M_b^2 + (3/4) M_t^2 = A^2: the smallest norm is pure bending unless Delta forbids it."""
    A = pure_bending_moment(steel, steel_section)
    psi = np.linspace(0, np.pi / 2, 1001)
    mb, mt = failure_boundary(steel, steel_section, psi)
    assert np.allclose(mb**2 + 0.75 * mt**2, A**2, rtol=1e-12)
    assert np.all(np.diff(np.hypot(mb, mt)) > 0)


def real_section_envelope_lies_inside_the_virtual_one(wood, w, h):
    from fracgrasp.mechanics.sections import RectangularSection

    r = RectangularSection(w, h)
    psi = np.linspace(0, np.pi / 2, 91)
    vb, vt = failure_boundary(wood, r, psi)
    rb, rt = failure_boundary(wood, r, psi, real=True)
    assert np.all(np.hypot(rb, rt) <= np.hypot(vb, vt) * (1 + 1e-12))


# one body in both tiers (tests/tiers.py): its first 25 examples here, all 100 in the slow tier
(
    test_real_section_envelope_lies_inside_the_virtual_one,
    test_real_section_envelope_lies_inside_the_virtual_one_100,
) = property_tiers(
    real_section_envelope_lies_inside_the_virtual_one,
    w=st.floats(1e-3, 0.05),
    h=st.floats(1e-3, 0.05),
    examples=100,
    default=25,
)


def test_real_envelope_of_a_circle_is_the_virtual_one(steel, steel_section):
    psi = np.linspace(0, np.pi / 2, 31)
    assert np.allclose(
        failure_boundary(steel, steel_section, psi, real=True),
        failure_boundary(steel, steel_section, psi),
        rtol=1e-14,
    )
    with pytest.raises(ValueError, match="critical_point_stresses"):
        failure_boundary(steel, fg.PolygonSection([(0, 0), (1e-3, 0), (0, 1e-3)]), psi, real=True)


def test_infeasible_tomato_reports_relaxations(tomato, tomato_section):
    # Long stem: 20 deg bending and 40 deg twist are both too little (see notebook 01).
    w = fg.paper_failure_wrench("tomato", length=0.05)
    assert not w.feasible and w.mode is None
    assert set(w.active_limits) == {"max_bend_angle", "max_twist"}
    assert w.required_max_bend_angle > math.radians(20) and w.required_max_twist > math.radians(40)


def test_paper_tasks_are_pure_bending_for_short_beams():
    for name in ("steel", "wood", "tomato"):
        w = fg.paper_failure_wrench(name)
        assert w.feasible and w.mode == "bending"
        assert w.M_b == pytest.approx(w.pure_bending_moment, rel=1e-15)


def test_real_stiffness_is_more_restrictive(wood, wood_section):
    A = pure_bending_moment(wood, wood_section)
    delta = bend_angle(0.5 * A, wood, wood_section, 0.03)
    v = failure_wrench(wood, wood_section, 0.03, max_bend_angle=delta)
    r = failure_wrench(
        wood,
        wood_section,
        0.03,
        max_bend_angle=delta,
        options=FailureOptions(stiffness_section="real"),
    )
    assert r.M_b_max == pytest.approx(
        v.M_b_max * wood_section.I / wood_section.virtual_cylinder().I, rel=1e-12
    )
    assert r.norm > v.norm


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(length=0.0), "length"),
        (dict(length=-0.1), "length"),
        (dict(length=math.nan), "length"),
        (dict(max_bend_angle=-0.1), "max_bend_angle"),
        (dict(max_bend_angle=math.nan), "max_bend_angle"),
        (dict(max_deflection=-1e-3), "max_deflection"),
        (dict(max_twist=math.nan), "max_twist"),
        (dict(criterion="tresca"), "criterion"),
        (dict(stiffness_section="imaginary"), "stiffness_section"),
        (dict(method="sampling"), "method"),
    ],
)
def test_bad_arguments(steel, kwargs, field):
    """A bad limit is refused by failure_wrench, a bad option by FailureOptions; both name it."""
    with pytest.raises(ValueError, match=field):
        if field in ("criterion", "stiffness_section", "method"):
            FailureOptions(**kwargs)
        else:
            failure_wrench(steel, CircularSection(0.003), **{"length": 0.1, **kwargs})


def test_missing_data_errors():
    m = Material("m", "ductile", 1e9, yield_strength=1e6)  # no shear modulus
    with pytest.raises(ValueError, match="shear_modulus"):
        failure_wrench(m, CircularSection(0.01), 0.1, max_twist=0.1)
    with pytest.raises(ValueError, match="ultimate_strength"):
        failure_wrench(
            m, CircularSection(0.01), 0.1, options=FailureOptions(criterion="modified_mohr")
        )
    with pytest.raises(ValueError, match="closed form"):
        failure_wrench(
            fg.load_materials()["wood"],
            SquareSection(0.007),
            0.1,
            options=FailureOptions(criterion="shigley_modified_mohr", method="closed_form"),
        )


def test_lever_arm_weights_favour_torsion_for_a_long_fruit_lever(tomato, tomato_section):
    """Weights (1/l, 1/r_fruit) minimise the contact force instead of the moment norm."""
    length, r_fruit = 0.005, 0.035
    moment = failure_wrench(tomato, tomato_section, length)
    force = failure_wrench(
        tomato, tomato_section, length, options=FailureOptions(weights=(1 / length, 1 / r_fruit))
    )
    assert moment.mode == "bending"
    assert force.M_t > 10 * force.M_b > 0
    # Never worse in force than either pure mode.
    assert force.objective <= min(moment.M_b / length, force.pure_torsion_moment / r_fruit)
    with pytest.raises(ValueError, match="weights"):
        failure_wrench(tomato, tomato_section, length, options=FailureOptions(weights=(1.0, -1.0)))
    with pytest.raises(ValueError, match="equal weights"):
        failure_wrench(
            tomato,
            tomato_section,
            length,
            options=FailureOptions(weights=(1.0, 2.0), method="closed_form"),
        )


def test_result_is_frozen(steel, steel_section):
    w = failure_wrench(steel, steel_section, 0.1)
    with pytest.raises(AttributeError):
        w.M_b = 1.0


@pytest.mark.parametrize("field", ["max_bend_angle", "max_twist"])
def test_an_angle_limit_above_180_degrees_warns_naming_the_field(steel, field):
    # Before: max_twist=60 (degrees typed as radians) was read as 60 rad, quietly.
    with pytest.warns(validation.PlausibilityWarning, match=f"{field} = 60.0 rad is above 180 deg"):
        w = failure_wrench(steel, CircularSection(0.003), 0.005, **{field: 60.0})
    assert w.feasible
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        failure_wrench(steel, CircularSection(0.003), 0.005, **{field: math.pi})


@pytest.mark.parametrize(
    "material, section, field",
    [
        (dict(yield_strength=1e300), CircularSection(1e70), "pure_bending_moment"),
        (dict(yield_strength=1e-300), CircularSection(1e-70), "pure_bending_moment"),
        (dict(youngs_modulus=1e300, yield_strength=1e6), CircularSection(1e40), "E I"),
        (dict(youngs_modulus=1e-300, yield_strength=1e-301), CircularSection(1e-3), "E I"),
    ],
)
def test_overflow_and_underflow_give_a_value_error_naming_the_quantity(material, section, field):
    # Before: inf/0 moments gave NaN results or a bare ZeroDivisionError.
    kwargs = {"youngs_modulus": 2e11, "poisson_ratio": 0.3, **material}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a strength above E warns: tested in test_materials
        m = Material("x", "ductile", kwargs.pop("youngs_modulus"), **kwargs)
    with pytest.raises(ValueError, match=f"{field} = .* out of float range"):
        failure_wrench(m, section, 0.01, max_bend_angle=0.5, max_twist=0.5)


# --------------------------------------------------------------------------- axial force (issue 18)


_DUCT = Material("d", "ductile", 200e9, yield_strength=250e6, poisson_ratio=0.3)
_BRIT = Material("b", "brittle", 10e9, ultimate_strength=40e6, poisson_ratio=0.3)


@pytest.mark.parametrize("c", [0.0006, 0.00125, 0.003, 0.02])
def test_pure_axial_yield_at_strength_times_area(c):
    from fracgrasp.mechanics.failure import axial_stress, fails, pure_axial_force

    s = CircularSection(c)
    area = math.pi * c**2
    assert axial_stress(1.0, s) == pytest.approx(1.0 / area, rel=1e-14)
    assert pure_axial_force(_DUCT, s) == pytest.approx(250e6 * area, rel=1e-13)
    assert pure_axial_force(_BRIT, s) == pytest.approx(40e6 * area, rel=1e-13)
    shigley = Material("s", "brittle", 10e9, ultimate_strength=40e6, compressive_strength=90e6)
    assert pure_axial_force(shigley, s, "shigley_modified_mohr") == pytest.approx(
        40e6 * area, rel=1e-13
    )
    F = 250e6 * area
    assert fails(_DUCT, s, 0.0, 0.0, F=F * (1 + 1e-9))
    assert not fails(_DUCT, s, 0.0, 0.0, F=F * (1 - 1e-9))


def axial_and_torsion_on_the_von_mises_ellipse(psi):
    # (sigma_axial / S_y)^2 + 3 (tau / S_y)^2 = 1, sigma_axial = S_y cos psi, tau = S_y sin psi / sqrt 3.
    S_y = _DUCT.S_y
    sigma_a, tau = S_y * math.cos(psi), S_y * math.sin(psi) / math.sqrt(3.0)
    g = failure_index(_DUCT, 0.0, tau, sigma_axial=sigma_a)
    assert g == pytest.approx(1.0, rel=1e-13)
    # The same point in loads: F = sigma_a A, M_t = tau P / c.
    s = CircularSection(0.002)
    F, M_t = sigma_a * s.area, tau * s.P / s.c
    assert fg.fails(_DUCT, s, 0.0, M_t * (1 + 1e-9), F=F * (1 + 1e-9))
    assert not fg.fails(_DUCT, s, 0.0, M_t * (1 - 1e-9), F=F * (1 - 1e-9))


# one body in both tiers (tests/tiers.py): its first 25 examples here, all 100 in the slow tier
(
    test_axial_and_torsion_on_the_von_mises_ellipse,
    test_axial_and_torsion_on_the_von_mises_ellipse_100,
) = property_tiers(
    axial_and_torsion_on_the_von_mises_ellipse,
    st.floats(0.0, math.pi / 2),
    examples=100,
    default=25,
)


@given(st.floats(0.0, 1e9), st.floats(0.0, 1e9))
def test_modified_mohr_axial_and_shear_principal_stress(sigma_a, tau):
    # Brittle: failure when sigma_A = sigma/2 + sqrt((sigma/2)^2 + tau^2) reaches S_u.
    sa = sigma_a / 2 + math.hypot(sigma_a / 2, tau)
    g = failure_index(_BRIT, 0.0, tau, sigma_axial=sigma_a)
    assert g == pytest.approx(sa / _BRIT.S_u, rel=1e-13, abs=1e-300)
    # A compressive axial stress (a push) fails at sigma_B = -S_u, the same magnitude.
    assert failure_index(_BRIT, 0.0, tau, sigma_axial=-sigma_a) == pytest.approx(g, rel=1e-13)


@pytest.mark.parametrize("criterion", ["von_mises", "modified_mohr", "shigley_modified_mohr"])
@pytest.mark.parametrize("split", [0.0, 0.3, 0.7, 1.0])
def test_axial_and_bending_add_at_the_outer_fibre(criterion, split):
    # F / A + M_b c / I = S fails the stem whatever the split between the two.
    m = _DUCT if criterion == "von_mises" else _BRIT
    S = m.S_y if criterion == "von_mises" else m.S_u
    s = CircularSection(0.0015)
    F = split * S * s.area
    M_b = (1.0 - split) * S * s.I / s.c
    assert bending_stress(M_b, s, F=F) == pytest.approx(S, rel=1e-13)
    g = failure_index(m, bending_stress(M_b, s), 0.0, criterion, sigma_axial=F / s.area)
    assert g == pytest.approx(1.0, rel=1e-13)
    assert fg.fails(m, s, M_b * (1 + 1e-9), 0.0, criterion, F=F * (1 + 1e-9))
    assert not fg.fails(m, s, M_b * (1 - 1e-9), 0.0, criterion, F=F * (1 - 1e-9))


@given(stress, stress)
@settings(max_examples=50)
def test_zero_axial_force_leaves_every_index_unchanged(sigma, tau):
    shigley = Material("s", "brittle", 10e9, ultimate_strength=40e6, compressive_strength=90e6)
    for m, crit in ((_DUCT, None), (_BRIT, None), (shigley, "shigley_modified_mohr")):
        old = failure_index(m, sigma, tau, crit)
        assert failure_index(m, sigma, tau, crit, sigma_axial=0.0) == old
        assert _fibre_index_via_axial(m, sigma, tau, crit) == pytest.approx(old, rel=1e-13)


def _fibre_index_via_axial(m, sigma, tau, crit):
    """The two-fibre path (a vanishing axial stress forces it) for the same loads."""
    tiny = 1e-300
    return failure_index(m, sigma, tau, crit, sigma_axial=tiny)
