"""Shared validators, and the public constructors swept with extreme floats (issue 13 section 4).

The sweep's claim: whatever float a caller passes, a public constructor or
``failure_wrench`` either returns finite numbers or raises a ``ValueError``
that names a field -- never a bare ``OverflowError``, ``ZeroDivisionError``,
``FloatingPointError`` or a result holding ``inf``/``nan``.
"""

from __future__ import annotations

import math
import re
import warnings

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import fracgrasp as fg
from fracgrasp.core import validation
from fracgrasp.friction.anisotropic import AnisotropicFriction
from fracgrasp.mechanics.failure import failure_wrench
from fracgrasp.mechanics.materials import Material
from fracgrasp.mechanics.sections import (
    CircularSection,
    PolygonSection,
    RectangularSection,
    SquareSection,
)

# Every binary exponent, both signs, the subnormals and the special values.
extreme = st.one_of(
    st.floats(min_value=5e-324, max_value=1.7e308),
    st.floats(max_value=-5e-324, min_value=-1.7e308),
    st.sampled_from([0.0, math.inf, -math.inf, math.nan, 1e300, 1e-300, 5e-324]),
    st.builds(lambda e: 2.0**e, st.integers(-1074, 1023)),
)

FIELDS = (
    "radius",
    "side",
    "width",
    "height",
    "points",
    "youngs_modulus",
    "yield_strength",
    "ultimate_strength",
    "shear_modulus",
    "poisson_ratio",
    "mxx",
    "mxy",
    "myy",
    "positive definite",
    "length",
    "max_deflection",
    "max_bend_angle",
    "max_twist",
    "pure_bending_moment",
    "pure_torsion_moment",
    "E I",
    "k_n",
    "k_t",
)


def _build(make, *args):
    """``make(*args)``, or None when it raised a ValueError naming one of :data:`FIELDS`."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", validation.PlausibilityWarning)
            return make(*args)
    except ValueError as exc:
        assert any(f in str(exc) for f in FIELDS), str(exc)
        return None


def _finite(*values) -> bool:
    return all(v is None or math.isfinite(v) for v in values)


# Each property below runs its first DEFAULT_EXAMPLES examples in the default tier and all its
# examples (300 or 400) in the slow tier: the same property, the same assertions.
DEFAULT_EXAMPLES = 60


@given(extreme)
@settings(max_examples=DEFAULT_EXAMPLES)
def test_sections_refuse_any_float_whose_properties_leave_float_range(x):
    sections_refuse_any_float_whose_properties_leave_float_range(x)


@pytest.mark.slow
@given(extreme)
@settings(max_examples=300)
def test_sections_refuse_any_float_whose_properties_leave_float_range_300_examples(x):
    sections_refuse_any_float_whose_properties_leave_float_range(x)


def sections_refuse_any_float_whose_properties_leave_float_range(x):
    for make, args in (
        (CircularSection, (x,)),
        (SquareSection, (x,)),
        (RectangularSection, (x, 0.002)),
        (RectangularSection, (0.002, x)),
        (PolygonSection, ([(0, 0), (x, 0), (0, 0.003)],)),
    ):
        s = _build(make, *args)
        if s is not None:
            assert _finite(s.c, s.area, s.I, s.P, s.torsion_constant) and s.I > 0 and s.P > 0
            assert math.isfinite(s.max_bending_stress(1.0)) and s.max_bending_stress(1.0) > 0


@given(extreme, extreme)
@settings(max_examples=DEFAULT_EXAMPLES)
def test_materials_refuse_any_float_that_is_not_a_usable_modulus_or_strength(e, s):
    materials_refuse_any_float_that_is_not_a_usable_modulus_or_strength(e, s)


@pytest.mark.slow
@given(extreme, extreme)
@settings(max_examples=300)
def test_materials_refuse_any_float_that_is_not_a_usable_modulus_or_strength_300_examples(e, s):
    materials_refuse_any_float_that_is_not_a_usable_modulus_or_strength(e, s)


def materials_refuse_any_float_that_is_not_a_usable_modulus_or_strength(e, s):
    for args in ((e, 1e6, None, 0.3), (2e11, s, None, 0.3), (e, s, None, None), (e, s, e, 0.3)):
        m = _build(
            lambda a, b, c, d: Material("x", "ductile", a, b, shear_modulus=c, poisson_ratio=d),
            *args,
        )
        if m is not None:
            assert _finite(m.E, m.S_y, m.R) and m.E > 0 and m.S_y > 0


@given(extreme, extreme, extreme)
@settings(max_examples=DEFAULT_EXAMPLES)
def test_friction_accepts_only_finite_positive_definite_matrices(mxx, mxy, myy):
    friction_accepts_only_finite_positive_definite_matrices(mxx, mxy, myy)


@pytest.mark.slow
@given(extreme, extreme, extreme)
@settings(max_examples=300)
def test_friction_accepts_only_finite_positive_definite_matrices_300_examples(mxx, mxy, myy):
    friction_accepts_only_finite_positive_definite_matrices(mxx, mxy, myy)


def friction_accepts_only_finite_positive_definite_matrices(mxx, mxy, myy):
    f = _build(AnisotropicFriction, mxx, mxy, myy)
    if f is not None:
        lo, hi = f.principal_coefficients
        assert math.isfinite(lo) and math.isfinite(hi) and (lo > 0 or hi == 0)


FAILURE_WRENCH_INPUTS = (
    st.one_of(st.floats(1e-6, 1e3), st.floats(min_value=5e-324, max_value=1.7e308)),
    extreme,
    st.sampled_from(["length", "max_bend_angle", "max_twist", "max_deflection"]),
    st.sampled_from(["steel", "wood", "tomato"]),
)


@given(*FAILURE_WRENCH_INPUTS)
@settings(max_examples=DEFAULT_EXAMPLES)
def test_failure_wrench_returns_finite_numbers_or_a_value_error(scale, x, field, name):
    failure_wrench_returns_finite_numbers_or_a_value_error(scale, x, field, name)


@pytest.mark.slow
@given(*FAILURE_WRENCH_INPUTS)
@settings(max_examples=400)
def test_failure_wrench_returns_finite_numbers_or_a_value_error_400_examples(scale, x, field, name):
    failure_wrench_returns_finite_numbers_or_a_value_error(scale, x, field, name)


def failure_wrench_returns_finite_numbers_or_a_value_error(scale, x, field, name):
    """A Table 1 material with E, R and strengths times ``scale``; one argument set to ``x``."""
    base = fg.load_materials()[name]
    material = _build(
        lambda k: Material(
            "x",
            base.behaviour,
            base.E * k,
            yield_strength=base.S_y * k,
            ultimate_strength=None if base.S_u is None else base.S_u * k,
            shear_modulus=base.R * k,
        ),
        scale,
    )
    if material is None:
        return
    args = {"length": 0.01, "max_bend_angle": 0.3, "max_twist": 0.5, field: x}
    w = _build(lambda: failure_wrench(material, fg.paper_section(name), **args))
    event("refused with a ValueError" if w is None else "solved" if w.feasible else "infeasible")
    if w is None:
        return
    assert _finite(w.pure_bending_moment, w.pure_torsion_moment)
    if w.feasible:
        assert _finite(w.M_b, w.M_t, w.deflection, w.bend_angle, w.twist, w.norm)
        assert w.M_b >= 0 and w.M_t >= 0 and w.norm > 0
    else:  # the smallest relaxations that would make it feasible
        assert not math.isnan(w.M_b_max) and not math.isnan(w.M_t_max)
        assert _finite(w.required_max_bend_angle, w.required_max_twist)


# -- the validators themselves ----------------------------------------------------------------


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x", None, True, 1e-310])
def test_positive_names_the_field_and_the_value(bad):
    with pytest.raises(ValueError, match="^stem_radius"):
        validation.positive("stem_radius", bad)


def test_positive_lets_none_through_when_optional():
    assert validation.positive("x", None, optional=True) is None
    assert validation.positive("x", "2.5") == 2.5


@pytest.mark.parametrize("value, power", [(1e300, 4), (1e-300, 4), (1e155, 2), (1e-155, 2)])
def test_representable_refuses_a_value_whose_power_leaves_float_range(value, power):
    with pytest.raises(ValueError, match=re.escape(f"radius = {value!r} is out of float range")):
        validation.representable("radius", value, power=power, what="I")
    assert validation.representable("radius", 1e70, power=4, what="I") == 1e70


def test_non_negative_and_finite():
    assert validation.non_negative("x", 0) == 0.0
    with pytest.raises(ValueError, match="x must be a non-negative"):
        validation.non_negative("x", -1e-300)
    with pytest.raises(ValueError, match="mxy must be finite"):
        validation.finite("mxy", math.inf)


# -- issue 20: a bool is not a number -------------------------------------------------------

_STEEL = Material("steel", "ductile", 207e9, yield_strength=220e6, poisson_ratio=0.292)


@pytest.mark.parametrize(
    "limit", [{"max_twist": True}, {"max_bend_angle": False}, {"max_deflection": True}]
)
def test_failure_wrench_refuses_a_bool_motion_limit(limit):
    """``failure_wrench(max_twist=True)`` used to be taken as 1 rad."""
    (name,) = limit
    with pytest.raises(ValueError, match=rf"{name} must be a number, got (True|False)"):
        failure_wrench(_STEEL, CircularSection(0.003), 0.1, **limit)


def test_failure_wrench_refuses_bool_weights_and_length():
    from fracgrasp.mechanics.failure import FailureOptions

    with pytest.raises(ValueError, match="weights"):
        FailureOptions(weights=(True, 1.0))
    with pytest.raises(ValueError, match="length"):
        failure_wrench(_STEEL, CircularSection(0.003), True, max_twist=0.5)


def test_number_refuses_bools_and_numpy_bools_but_takes_numbers():
    import numpy as np

    assert validation.number("x", 1) == 1.0 and validation.number("x", np.float64(0.5)) == 0.5
    for bad in (True, False, np.bool_(True)):
        with pytest.raises(ValueError, match="a bool is not a number"):
            validation.number("x", bad)
