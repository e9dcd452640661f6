"""Eq. (10)-(11): the anisotropic friction model, its convexity and its pyramids."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fracgrasp.core import paths
from fracgrasp.friction.anisotropic import (
    CONVEXITY_RATIO_LIMIT,
    AnisotropicFriction,
    FrictionPyramid,
    _hull_worst_ratio,
    as_friction,
    friction_pyramid,
    hull_radial_function,
    load_friction_table,
    pyramid_overclaim,
)

DENSE = np.linspace(0.0, 2.0 * np.pi, 20001)

models = st.builds(
    AnisotropicFriction.from_principal,
    mu_max=st.floats(0.05, 2.0),
    mu_min=st.just(1.0),
    max_direction_rad=st.floats(-math.pi, math.pi),
)


@st.composite
def pd_models(draw, max_ratio=4.0):
    mu_min = draw(st.floats(0.02, 1.5))
    ratio = draw(st.floats(1.0, max_ratio))
    angle = draw(st.floats(-math.pi, math.pi))
    return AnisotropicFriction.from_principal(mu_min * ratio, mu_min, angle)


@pytest.fixture(scope="module")
def table2():
    return load_friction_table()


def _curvature_numerator(f: AnisotropicFriction, phi):
    """``r^2 + 2 r'^2 - r r''`` of the polar curve r = mu(phi), derivatives in closed form."""
    c, s = np.cos(2 * phi), np.sin(2 * phi)
    d = 0.5 * (f.mxx - f.myy)
    r = 0.5 * (f.mxx + f.myy) + d * c + f.mxy * s
    r1 = -2 * d * s + 2 * f.mxy * c
    r2 = -4 * d * c - 4 * f.mxy * s
    return r * r + 2 * r1 * r1 - r * r2


# -- the model ------------------------------------------------------------------------------
def test_mu_is_vectorised_and_matches_the_quadratic_form():
    f = AnisotropicFriction(0.3, -0.05, 0.2)
    phi = np.linspace(-3, 3, 12).reshape(3, 4)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    expected = np.einsum("...i,ij,...j->...", u, f.matrix, u)
    assert f.mu(phi).shape == (3, 4)
    np.testing.assert_allclose(f.mu(phi), expected, rtol=1e-14)


def test_mu_is_symmetric_under_reversal():
    f = AnisotropicFriction(0.3, 0.07, 0.2)
    np.testing.assert_allclose(f.mu(DENSE), f.mu(DENSE + np.pi), rtol=1e-12)


@given(pd_models())
def test_principal_coefficients_are_the_eigenvalues_and_the_extremes(f):
    lo, hi = f.principal_coefficients
    np.testing.assert_allclose([lo, hi], np.linalg.eigvalsh(f.matrix), rtol=1e-9, atol=1e-12)
    phi_min, phi_max = f.principal_directions
    assert f.mu(phi_max) == pytest.approx(hi, rel=1e-9)
    assert f.mu(phi_min) == pytest.approx(lo, rel=1e-9)
    vals = f.mu(DENSE)
    assert vals.max() <= hi * (1 + 1e-12) and vals.min() >= lo * (1 - 1e-12)
    assert abs(((phi_max - phi_min) % np.pi) - np.pi / 2) < 1e-12


def test_positive_definiteness_check():
    assert AnisotropicFriction(0.2, 0.1, 0.3).is_positive_definite
    assert AnisotropicFriction.isotropic(0.0).mu(1.0) == 0.0  # frictionless: the one PSD M allowed


@pytest.mark.parametrize(
    "mxx, mxy, myy", [(0.1, 0.5, 0.1), (0.2, 0.3, 0.3), (0.2, -0.2, 0.2), (0.3, 0.0, 0.0)]
)
def test_a_matrix_that_is_not_positive_definite_is_refused(mxx, mxy, myy):
    # Before: AnisotropicFriction(0.1, 0.5, 0.1).mu(135 deg) returned -0.4, a negative friction.
    lo = 0.5 * (mxx + myy) - math.hypot(0.5 * (mxx - myy), mxy)
    assert lo <= 0.0  # the closed-form smallest eigenvalue: not positive definite
    with pytest.raises(ValueError, match=r"positive definite .* mxy=") as info:
        AnisotropicFriction(mxx, mxy, myy)
    assert f"mxx={mxx!r}" in str(info.value)
    with pytest.raises(ValueError, match="positive definite"):
        AnisotropicFriction.from_matrix([[mxx, mxy], [mxy, myy]])


@given(pd_models(), st.floats(-7, 7))
def test_every_accepted_model_gives_positive_friction(f, phi):
    assert f.mu(phi) >= f.min_eigenvalue * (1 - 1e-9) > 0


@given(pd_models(), st.floats(-7, 7), st.floats(-7, 7))
def test_rotated_frame_is_R_T_M_R(f, alpha, phi):
    g = f.rotated(alpha)
    assert g.mu(phi) == pytest.approx(f.mu(phi + alpha), rel=1e-9, abs=1e-12)
    np.testing.assert_allclose(g.principal_coefficients, f.principal_coefficients, rtol=1e-9)
    back = g.rotated(-alpha)
    np.testing.assert_allclose(back.matrix, f.matrix, atol=1e-12)


def test_isotropic_is_a_special_case():
    f = AnisotropicFriction.isotropic(0.4)
    np.testing.assert_allclose(f.mu(DENSE), 0.4, rtol=1e-14)
    assert as_friction(0.4) == f
    assert as_friction(f) is f
    assert f.convexity().convex and f.anisotropy_ratio == pytest.approx(1.0)
    gens = f.pyramid(15)
    np.testing.assert_allclose(np.hypot(gens[:, 0], gens[:, 1]), 0.4, rtol=1e-14)
    assert f.rotated(0.7).matrix == pytest.approx(f.matrix)
    with pytest.raises(TypeError, match="friction must be"):
        as_friction("0.4")
    with pytest.raises(ValueError, match="mu must be non-negative"):
        AnisotropicFriction.isotropic(-0.1)


def test_from_matrix_rejects_non_symmetric():
    with pytest.raises(ValueError, match="symmetric"):
        AnisotropicFriction.from_matrix([[0.2, 0.1], [0.0, 0.3]])


# -- convexity ------------------------------------------------------------------------------
@given(pd_models(max_ratio=3.0))
def test_convexity_threshold_matches_the_curvature_of_the_polar_curve(f):
    assume(abs(f.anisotropy_ratio - CONVEXITY_RATIO_LIMIT) > 1e-3)
    curvature_ok = _curvature_numerator(f, DENSE).min() >= 0
    assert f.convexity().convex == curvature_ok


def test_convexity_at_the_threshold_is_marginal():
    f = AnisotropicFriction.from_principal(1.5, 1.0, 0.3)  # a = 5 b exactly
    assert f.convexity().convex
    assert _curvature_numerator(f, DENSE).min() >= -1e-12
    # ... and the curvature vanishes at the low-friction direction: (a - b)(a - 5 b) = 0.
    assert _curvature_numerator(f, f.principal_directions[0]) == pytest.approx(0.0, abs=1e-12)


def test_table2_steel_and_wood_convex_tomato_not(table2):
    for name in ("steel", "wood"):
        assert table2[name].convexity().convex, name
    rep = table2["tomato"].convexity()
    lo, hi = np.linalg.eigvalsh(table2["tomato"].matrix)
    assert not rep.convex
    assert rep.ratio == pytest.approx(hi / lo, rel=1e-12)
    assert rep.ratio > CONVEXITY_RATIO_LIMIT
    assert rep.hull_overclaim > 1
    assert "NOT convex" in str(rep)


@pytest.mark.slow
@given(pd_models(max_ratio=4.0))
@settings(max_examples=25, deadline=None)
def test_hull_overclaim_closed_form_is_the_limit_of_inscribed_pyramids(f):
    rep = f.convexity()
    dense = friction_pyramid(f, 1000)
    # Inscribed pyramids lie inside the hull of the curve and approach it.
    assert dense.paper_overclaim <= rep.hull_overclaim * (1 + 1e-9)
    assert dense.paper_overclaim == pytest.approx(rep.hull_overclaim, rel=2e-5)
    if not rep.convex:
        assert f.mu(rep.worst_direction_rad) == pytest.approx(
            f.principal_coefficients[0], rel=1e-12
        )


# -- pyramids -------------------------------------------------------------------------------
def test_pyramid_shape_and_unit_normal_component(table2):
    for f in table2.values():
        for conservative in (False, True):
            g = f.pyramid(15, conservative=conservative)
            assert g.shape == (15, 3)
            np.testing.assert_array_equal(g[:, 2], 1.0)


def test_paper_pyramid_generators_lie_on_the_curve(table2):
    f = table2["tomato"]
    g = f.pyramid(15)
    phi = np.arctan2(g[:, 1], g[:, 0])
    np.testing.assert_allclose(np.hypot(g[:, 0], g[:, 1]), f.mu(phi), rtol=1e-12)
    np.testing.assert_allclose(np.mod(phi, 2 * np.pi), 2 * np.pi * np.arange(15) / 15, atol=1e-12)


# the paper's 15 sides in the default tier; 5 and 7 sides (the same check) in the slow tier
@pytest.mark.parametrize(
    "n", [pytest.param(5, marks=pytest.mark.slow), pytest.param(7, marks=pytest.mark.slow), 15]
)
def test_exact_edge_check_agrees_with_a_dense_grid(table2, n):
    for f in table2.values():
        pyr = friction_pyramid(f, n)
        grid = pyr.overclaim(np.linspace(0, 2 * np.pi, 400001)).max()
        assert grid <= pyr.paper_overclaim * (1 + 1e-12)
        assert grid == pytest.approx(pyr.paper_overclaim, rel=1e-8)


def test_tomato_paper_pyramid_overclaims_and_conservative_does_not(table2):
    f = table2["tomato"]
    paper, cons = f.friction_pyramid(15), f.friction_pyramid(15, conservative=True)
    assert paper.kind == "paper" and cons.kind == "conservative"
    assert paper.paper_overclaim > 1.0 and not paper.conservative
    assert cons.conservative
    worst = pyramid_overclaim(f, 15, DENSE)
    assert DENSE[np.argmax(worst)] % np.pi == pytest.approx(
        paper.worst_direction_rad % np.pi, abs=1e-3
    )
    assert pyramid_overclaim(f, 15, DENSE, conservative=True).max() <= 1 + 1e-9
    # Conservative only gives up friction where it must: some generators stay on the curve.
    assert np.any(cons.shrink == 1.0) and np.all(cons.shrink <= 1.0)
    assert np.all(cons.radial(DENSE) <= paper.radial(DENSE) * (1 + 1e-12))


@pytest.mark.slow
@given(pd_models(max_ratio=4.0), st.integers(3, 40))
@settings(max_examples=40, deadline=None)
def test_conservative_hull_never_exceeds_the_model(f, n_sides):
    pyr = friction_pyramid(f, n_sides, conservative=True)
    exact, _ = _hull_worst_ratio(f, pyr.generators[:, :2])
    assert exact <= 1 + 1e-9
    assert pyr.overclaim(DENSE).max() <= 1 + 1e-9


@given(pd_models(max_ratio=CONVEXITY_RATIO_LIMIT), st.integers(3, 40))
@settings(max_examples=40, deadline=None)
def test_paper_equals_conservative_when_convex(f, n_sides):
    paper = friction_pyramid(f, n_sides)
    cons = friction_pyramid(f, n_sides, conservative=True)
    assert paper.paper_overclaim == 1.0
    np.testing.assert_array_equal(paper.generators, cons.generators)


def test_hull_radial_function_of_a_regular_polygon():
    n = 6
    ang = 2 * np.pi * np.arange(n) / n
    pts = np.column_stack([np.cos(ang), np.sin(ang)])
    # Edge midpoints of a regular hexagon are at the apothem cos(pi / n).
    assert hull_radial_function(pts, np.pi / n) == pytest.approx(math.cos(math.pi / n))
    np.testing.assert_allclose(hull_radial_function(pts, ang), 1.0)


def test_pyramid_rejects_bad_input():
    with pytest.raises(ValueError, match="n_sides"):
        AnisotropicFriction.isotropic(0.3).pyramid(2)
    with pytest.raises(ValueError, match="kind"):
        FrictionPyramid(
            AnisotropicFriction.isotropic(0.3), 3, "other", np.ones((3, 3)), np.ones(3), 1.0, 0.0
        )


def test_pyramid_generators_are_read_only(table2):
    pyr = table2["steel"].friction_pyramid(15)
    with pytest.raises(ValueError):
        pyr.generators[0, 0] = 1.0
    table2["steel"].pyramid(15)[0, 0] = 5.0  # a copy: the cached pyramid is untouched
    assert table2["steel"].friction_pyramid(15).generators[0, 0] != 5.0


def test_load_friction_table_matches_the_csv():
    df = pd.read_csv(paths.data_path("friction_table2.csv"), comment="#")
    table = load_friction_table()
    assert set(table) == set(df["material"])
    for row in df.itertuples():
        assert table[row.material] == AnisotropicFriction(row.mxx, row.mxy, row.myy)
    assert df["source"].str.contains("Tab. 2").all()
