"""Sections: closed forms, polygon formulas, Saint-Venant torsion, the virtual cylinder."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given
from hypothesis import strategies as st
from scipy.sparse.linalg import spsolve
from tiers import property_tiers

import fracgrasp as fg
from fracgrasp.mechanics.sections import (
    CircularSection,
    PolygonSection,
    RectangularSection,
    SquareSection,
)

lengths = st.floats(1e-4, 1.0)


def _prandtl_rectangle(a: float, b: float, n: int):
    """Independent check: finite-difference Prandtl stress function, lap(phi) = -2, phi = 0 on the edge.

    Returns (J_t, tau_max) for G theta = 1: J_t = 2 int phi dA, tau = |grad phi|.
    """
    nx, ny = n, max(3, round(n * b / a))
    hx, hy = a / (nx + 1), b / (ny + 1)
    ex = np.ones(nx)
    ey = np.ones(ny)
    dxx = sp.diags([ex[:-1], -2 * ex, ex[:-1]], [-1, 0, 1]) / hx**2
    dyy = sp.diags([ey[:-1], -2 * ey, ey[:-1]], [-1, 0, 1]) / hy**2
    lap = sp.kron(sp.identity(ny), dxx) + sp.kron(dyy, sp.identity(nx))
    phi = spsolve(lap.tocsc(), -2.0 * np.ones(nx * ny)).reshape(ny, nx)
    J = 2.0 * phi.sum() * hx * hy
    # Peak |grad phi| is on the edge (middle of the long side): second-order one-sided difference.
    grad_y = (4 * phi[0, :] - phi[1, :]) / (2 * hy)
    grad_x = (4 * phi[:, 0] - phi[:, 1]) / (2 * hx)
    return J, max(grad_y.max(), grad_x.max())


def test_circle_closed_forms():
    s = CircularSection(0.002)
    assert s.I == pytest.approx(math.pi * 0.002**4 / 4, rel=1e-15)
    assert s.P == pytest.approx(2 * s.I, rel=1e-15) == s.torsion_constant
    assert s.max_bending_stress(1.0) == pytest.approx(4 / (math.pi * 0.002**3), rel=1e-14)
    assert s.max_shear_stress(1.0) == pytest.approx(2 / (math.pi * 0.002**3), rel=1e-14)
    assert s.virtual_cylinder() == s


def test_square_values_and_virtual_cylinder(wood_section):
    a = 0.007
    assert wood_section.c == pytest.approx(a / math.sqrt(2), rel=1e-15)
    assert wood_section.I == pytest.approx(a**4 / 12, rel=1e-15)
    assert wood_section.P == pytest.approx(a**4 / 6, rel=1e-15)
    cyl = wood_section.virtual_cylinder()
    assert cyl.I == pytest.approx(math.pi * (a / math.sqrt(2)) ** 4 / 4, rel=1e-14)
    assert cyl.P == pytest.approx(math.pi * (a / math.sqrt(2)) ** 4 / 2, rel=1e-14)


@pytest.mark.parametrize("a, b", [(1.0, 1.0), (2.0, 1.0), (5.0, 1.0)])
def test_saint_venant_series_matches_finite_differences(a, b):
    J_fd, tau_fd = _prandtl_rectangle(a, b, 120)
    r = RectangularSection(a, b)
    assert r.torsion_constant == pytest.approx(J_fd, rel=3e-3)
    # tau_max per unit M_t: tau_fd / J_fd (M_t = G theta J).
    assert r.max_shear_stress(1.0) == pytest.approx(tau_fd / J_fd, rel=3e-2)


def test_thin_strip_limit():
    r = RectangularSection(1.0, 0.01)
    assert r.torsion_constant == pytest.approx(1.0 * 0.01**3 / 3 * (1 - 0.630 * 0.01), rel=1e-4)
    assert r.max_shear_stress(1.0) == pytest.approx(3 / (1.0 * 0.01**2), rel=1e-2)


def test_square_torsion_constant_is_not_the_polar_moment(wood_section):
    assert wood_section.torsion_constant < wood_section.P
    assert wood_section.torsion_constant / wood_section.side**4 == pytest.approx(0.1406, abs=1e-4)


def rectangle_polygon_agree(w, h):
    r = RectangularSection(w, h)
    p = r.as_polygon()
    for name in ("area", "I", "I_y", "P", "c"):
        assert getattr(p, name) == pytest.approx(getattr(r, name), rel=1e-9)
    assert p.I_xy == pytest.approx(0.0, abs=1e-12 * r.P)
    assert p.max_bending_stress(1.0) == pytest.approx(r.max_bending_stress(1.0), rel=1e-9)


# one body in both tiers (tests/tiers.py): its first 25 examples here, all 100 in the slow tier
test_rectangle_polygon_agree, test_rectangle_polygon_agree_100 = property_tiers(
    rectangle_polygon_agree, w=lengths, h=lengths, examples=100, default=25
)


def _regular_polygon(n, radius, centre=(0.0, 0.0), phase=0.0):
    t = phase + 2 * np.pi * np.arange(n) / n
    return PolygonSection(np.c_[centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)])


def test_many_sided_polygon_tends_to_the_circle():
    p = _regular_polygon(2000, 0.003)
    circle = CircularSection(0.003)
    assert p.area == pytest.approx(circle.area, rel=1e-5)
    assert p.I == pytest.approx(circle.I, rel=1e-5)
    assert p.P == pytest.approx(circle.P, rel=1e-5)
    assert p.c == pytest.approx(0.003, rel=1e-12)


def polygon_invariances(n, radius, dx, dy, phase, reverse):
    base = _regular_polygon(n, radius)
    moved = _regular_polygon(n, radius, centre=(dx, dy), phase=phase)
    if reverse:
        moved = PolygonSection(moved.points[::-1])
    # Area, polar moment, and virtual cylinder do not depend on where or how it is turned.
    assert moved.area == pytest.approx(base.area, rel=1e-9)
    assert moved.P == pytest.approx(base.P, rel=1e-7)
    assert moved.c == pytest.approx(base.c, rel=1e-9)
    cx, cy = moved.centroid
    assert (cx, cy) == pytest.approx((dx, dy), abs=1e-9 * (1 + radius))


# one body in both tiers (tests/tiers.py): its first 12 examples here, all 50 in the slow tier
test_polygon_invariances, test_polygon_invariances_50 = property_tiers(
    polygon_invariances,
    n=st.integers(3, 12),
    radius=st.floats(1e-3, 1.0),
    dx=st.floats(-1.0, 1.0),
    dy=st.floats(-1.0, 1.0),
    phase=st.floats(0.0, 2 * np.pi),
    reverse=st.booleans(),
    examples=50,
    default=12,
)


@given(w=lengths, h=lengths)
def test_virtual_cylinder_is_conservative(w, h):
    r = RectangularSection(w, h)
    pts = np.asarray(r.as_polygon().points)
    assert np.hypot(pts[:, 0], pts[:, 1]).max() == pytest.approx(r.c, rel=1e-12)
    ratios = r.conservatism()
    for key in ("bending", "bending_stiffness", "torsion", "torsional_stiffness"):
        assert ratios[key] >= 1.0 - 1e-12


def test_square_conservatism_closed_forms(wood_section):
    ratios = wood_section.conservatism()
    # Virtual: pi c^3 / 4 with c = a / sqrt 2; real face bending: a^3 / 6.
    assert ratios["bending"] == pytest.approx((math.pi / (8 * math.sqrt(2))) / (1 / 6), rel=1e-12)
    assert ratios["torsion"] == pytest.approx((math.pi / (4 * math.sqrt(2))) / 0.2082, rel=1e-3)


def test_diagonal_bending_of_a_square():
    s = SquareSection(0.01)
    # I is the same for any axis, the extreme fibre is the corner.
    assert s.max_bending_stress(1.0, math.pi / 4) == pytest.approx(
        (0.01 / math.sqrt(2)) / s.I, rel=1e-9
    )
    assert s.extreme_fibre(math.pi / 4) == pytest.approx(0.01 / math.sqrt(2), rel=1e-12)


def test_unsymmetric_angle_section_stress_is_at_a_vertex_and_balances_the_moment():
    # An L profile: bending about x of an unsymmetric section (I_xy != 0).
    L = PolygonSection([(0, 0), (0.03, 0), (0.03, 0.005), (0.005, 0.005), (0.005, 0.02), (0, 0.02)])
    assert abs(L.I_xy) > 0
    a, b = L._stress_field(10.0, 0.0)
    # Integrate sigma = a x + b y over a fine raster: M_x = int y sigma, M_y = -int x sigma.
    h = 2e-5
    xs, ys = np.meshgrid(np.arange(h / 2, 0.03, h), np.arange(h / 2, 0.02, h))
    inside = (ys < 0.005) | (xs < 0.005)
    cx, cy = L.centroid
    x, y = xs[inside] - cx, ys[inside] - cy
    sigma = a * x + b * y
    assert (y * sigma).sum() * h * h == pytest.approx(10.0, rel=1e-3)
    assert abs((x * sigma).sum() * h * h) < 1e-3 * 10.0


@pytest.mark.parametrize(
    "make, field, bad",
    [
        (lambda v: CircularSection(v), "radius", 0.0),
        (lambda v: CircularSection(v), "radius", -1e-3),
        (lambda v: CircularSection(v), "radius", math.nan),
        (lambda v: SquareSection(v), "side", -0.007),
        (lambda v: RectangularSection(v, 1.0), "width", 0.0),
        (lambda v: RectangularSection(1.0, v), "height", math.inf),
    ],
)
def test_bad_dimensions_name_field_and_value(make, field, bad):
    with pytest.raises(ValueError) as err:
        make(bad)
    assert field in str(err.value) and repr(bad) in str(err.value)


def test_polygon_validation():
    with pytest.raises(ValueError, match="at least 3 vertices, got 2"):
        PolygonSection([(0, 0), (1, 1)])
    with pytest.raises(ValueError, match="non-zero area"):
        PolygonSection([(0, 0), (1, 1), (2, 2), (3, 3)])
    with pytest.raises(ValueError, match="finite"):
        PolygonSection([(0, 0), (1, 0), (math.nan, 1)])
    with pytest.raises(ValueError, match=r"\(x, y\) pairs"):
        PolygonSection([(0, 0, 0), (1, 0, 0), (1, 1, 0)])


def test_paper_sections():
    s = fg.paper_sections()
    assert s["steel"] == CircularSection(0.003)
    assert s["wood"] == SquareSection(0.007)
    assert s["tomato"] == CircularSection(0.0015)
    with pytest.raises(ValueError, match="'banana'"):
        fg.paper_section("banana")


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: CircularSection(1e300), "radius"),
        (lambda: CircularSection(1e-300), "radius"),
        (lambda: SquareSection(1e100), "side"),
        (lambda: SquareSection(1e-100), "side"),
        (lambda: RectangularSection(1e300, 1e-300), "width, height"),
        (lambda: RectangularSection(1e-3, 1e-200), "width, height"),
        (lambda: PolygonSection([(0, 0), (1e200, 0), (0, 1e200)]), "points"),
        (lambda: PolygonSection([(0, 0), (1e-200, 0), (0, 1e-200)]), "points"),
    ],
)
def test_a_section_out_of_float_range_is_a_value_error_naming_the_field(make, field):
    # Before: CircularSection(1e300).I raised a bare OverflowError and CircularSection(1e-300)
    # had I = 0, so the stresses raised ZeroDivisionError.
    with pytest.raises(ValueError, match=f"^{field}.*out of float range"):
        make()


@given(st.floats(1e-70, 1e70))
def test_sections_in_float_range_have_finite_positive_properties(r):
    for s in (CircularSection(r), SquareSection(r), RectangularSection(r, 2 * r)):
        for value in (s.c, s.area, s.I, s.P, s.torsion_constant):
            assert math.isfinite(value) and value > 0
        assert math.isfinite(s.max_bending_stress(1.0)) and math.isfinite(s.max_shear_stress(1.0))
