"""Eq. (15) is continuous in the geometry (issue 17 §5): tips moved 1e-9 to 1e-4 m keep their value.

Two point contacts span five of the six wrench dimensions, so the raw rows of ``G f = s d`` are
dependent; a tip moved off an exact antipodal pair used to leave a tiny dependent row that HiGHS
turned into ``s = 0`` (``pyramid_artefact`` 0 next to an SOCP of 10).  Every value here is checked
against two independent bounds and the batched engine:

* the inscribed ``n``-sided pyramid lies inside the cone ``mu`` and contains the cone
  ``mu cos(pi / n)``, so ``SOCP(mu cos(pi / n)) <= LP <= SOCP(mu)`` (the pyramid's gap).  The
  ratio ``LP / SOCP >= cos(pi / n)`` does not follow (the normal forces do not shrink with the
  friction): the random grasps below reach ``LP / SOCP = 0.97`` with 15 sides;
* :func:`fracgrasp.engine.max_wrench_batch` (its L-inf hull for two tips, its batched simplex on
  the rows of :func:`fracgrasp.grasping.quality.task_rows`) lies in the same gap and equals
  :func:`fracgrasp.max_wrench` to 1e-6 wherever that is ``'ok'``.  The simplex used to return 0
  on every moved pair (its raw rows dependent), with normal limits, a total-force budget or
  actuator limits alike, and the old check (``engine > 0`` only) let it pass.
"""

from __future__ import annotations

import numpy as np
import pytest
from grasp_factories import crs_transmission, crs_world_jacobian
from hypothesis import assume
from hypothesis import strategies as st
from tiers import property_tiers

import fracgrasp as fg
from fracgrasp.grasping.conic import socp_max_wrench
from fracgrasp.grasping.edge_structure import SPAN_TOL
from fracgrasp.grasping.engine import max_wrench_batch
from fracgrasp.physics.agreement import study_case

SHIFTS = (1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4)
"""Tip moves off the exact antipodal pair, m (issue 17 §5: 1e-9 to 1e-4 m)."""

SHIFT_TIERS = [
    pytest.param((1e-9, 1e-7, 1e-4), id="ends"),
    pytest.param((1e-8, 1e-6, 1e-5), id="between", marks=pytest.mark.slow),
]
"""The shifts of a moved-tip test in two tiers, each shift in one: both ends of the range and
1e-7 m in the default tier, the other three in the slow tier (together :data:`SHIFTS`)."""

REL = 1e-6
"""Relative tolerance of the bounds and of the engine agreement (the solvers agree to ~1e-9)."""

REL_INACCURATE = 1e-4
"""Relative tolerance of a bound whose SOCP ended ``'inaccurate'`` (:class:`fracgrasp.conic.ConicWrench`)."""


def _moved(grasp: fg.Grasp, moves) -> fg.Grasp:
    """The grasp with tip ``i`` moved by ``moves[i]`` (m), normals and friction axes kept."""
    contacts = tuple(
        fg.Contact(c.position + np.asarray(m), c.normal, c.tangent, c.friction, c.torsion)
        for c, m in zip(grasp.contacts, moves, strict=True)
    )
    return grasp.with_limits(contacts=contacts)


def _singular_values(grasp: fg.Grasp) -> np.ndarray:
    return np.linalg.svd(fg.grasp_matrix(grasp), compute_uv=False)


def _in_span(grasp: fg.Grasp, direction) -> np.ndarray:
    """``direction`` projected onto the span of ``G`` (numpy's SVD, SPAN_TOL), unit norm."""
    u, sv, _ = np.linalg.svd(fg.grasp_matrix(grasp), full_matrices=False)
    U = u[:, sv > SPAN_TOL * sv[0]]
    d = U @ (U.T @ np.asarray(direction, dtype=float))
    return d / np.linalg.norm(d)


def _with_mu_scaled(grasp: fg.Grasp, factor: float) -> fg.Grasp:
    contacts = tuple(
        fg.Contact(
            c.position,
            c.normal,
            c.tangent,
            fg.AnisotropicFriction.isotropic(c.friction.mxx * factor),
        )
        for c in grasp.contacts
    )
    return grasp.with_limits(contacts=contacts)


def _gap_bounds(grasp: fg.Grasp, d) -> tuple[float, float]:
    """``(SOCP(mu cos(pi / n)), SOCP(mu))`` widened by their tolerance: where the LP must lie."""
    out = []
    for g, side in ((_with_mu_scaled(grasp, np.cos(np.pi / grasp.n_sides)), -1), (grasp, 1)):
        res = socp_max_wrench(g, d, full_output=True)
        assert res.status in ("ok", "inaccurate"), res.reason
        rel = REL if res.status == "ok" else REL_INACCURATE
        out.append(res.value * (1 + side * rel) + side * 1e-12)
    return out[0], out[1]


def _engine(grasp: fg.Grasp, d, method: str) -> float:
    res = max_wrench_batch(grasp, (np.eye(3)[None], np.zeros((1, 3))), [d], method=method)
    return float(res.values[0, 0, 0])


def _check(grasp: fg.Grasp, d, methods=("auto",)) -> fg.MaxWrench:
    """max_wrench and the engine (each of ``methods``) inside the pyramid's gap of the SOCP, and
    equal where max_wrench is ``'ok'``."""
    res = fg.max_wrench(grasp, d)
    assert res.status in ("ok", "zero", "pyramid_artefact"), res.reason
    lo, hi = _gap_bounds(grasp, d)
    assert lo <= res.value <= hi, (lo, res.value, hi)
    for method in methods:
        engine = _engine(grasp, d, method)
        assert lo <= engine <= hi, (method, lo, engine, hi)
        if res.status == "ok":
            assert engine == pytest.approx(res.value, rel=REL), method
    return res


# 15 sides (y between two generators, the case that read 2.2e-7) in the default tier; 4 (y a
# generator) and 64 (the dense pyramid) in the slow tier.
@pytest.mark.parametrize(
    "n_sides",
    [pytest.param(4, marks=pytest.mark.slow), 15, pytest.param(64, marks=pytest.mark.slow)],
)
@pytest.mark.parametrize("shifts", SHIFT_TIERS)
def test_antipodal_pair_with_a_moved_tip_keeps_its_value(n_sides, shifts):
    """Issue 17 §5: one tip of ``antipodal_grasp(0.01, 0.5)`` moved along z, force along y.

    At the exact pair the y force is friction at both tips, ``2 mu f = 10`` N in the cone and
    ``10 cos(pi / n) / cos(phi - pi / n)`` in the pyramid (``phi`` the angle of y past the last
    generator); a move of ``h`` tilts the line of the tips by ``h / 0.02`` rad and changes the
    value by at most about ``h / 0.01`` relative (the squeeze along the tilted line costs
    friction: exactly that much when y is a generator, a pyramid vertex)."""
    g0 = fg.antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=n_sides)
    step = 2 * np.pi / n_sides
    phi = (np.pi / 2) % step
    exact = 10.0 * np.cos(np.pi / n_sides) / np.cos(phi - np.pi / n_sides)
    assert fg.max_wrench(g0, [0, 1.0, 0, 0, 0, 0]).value == pytest.approx(exact, rel=1e-9)
    for h in shifts:
        g = _moved(g0, [[0, 0, h], [0, 0, 0]])
        # the engine's L-inf hull (its method for two tips) of two 64-gons takes seconds a call
        res = _check(g, _in_span(g, [0, 1.0, 0, 0, 0, 0]), () if n_sides > 16 else ("auto",))
        assert res.status == "ok", (h, res.reason)
        assert abs(res.value - exact) <= exact * 2 * h / 0.01, (h, res.value)


@pytest.mark.parametrize("shifts", SHIFT_TIERS)
def test_study_case_zero_with_a_moved_tip_keeps_its_value_or_says_why(shifts):
    """Study case 0 (two tips) with its first tip moved ``h`` along a fixed oblique axis.

    The direction projected onto the moved grasp's span keeps the unmoved value to ``h / size``;
    the unmoved direction either still lies in the span (within SPAN_TOL, then the same bounds
    hold) or is an exact zero whose reason names the span, for the LP and the SOCP alike."""
    g0, _, d0, _ = study_case(0, 0)
    base = _check(g0, d0)
    assert base.status == "ok" and base.value > 0
    size = max(np.linalg.norm(c.position) for c in g0.contacts)
    axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
    for h in shifts:
        moves = np.zeros((g0.n_contacts, 3))
        moves[0] = h * axis
        g = _moved(g0, moves)
        res = _check(g, _in_span(g, d0))
        assert res.status == "ok" and abs(res.value - base.value) <= base.value * h / size
        raw = fg.max_wrench(g, d0)
        if raw.status == "ok":
            _check(g, d0)
        else:
            assert raw.status == "zero" and raw.value == 0 and "span of G" in raw.reason
            assert socp_max_wrench(g, d0) == 0.0


LIMITS = {
    "normal": {},
    "budget": {"max_total_normal_force": 15.0},
    "actuators": {"jacobian": crs_world_jacobian(), "actuator_limits": [2.0, 3.0]},
    "one motor": {
        "jacobian": crs_world_jacobian(),
        "transmission": crs_transmission(),
        "actuator_limits": [1.5],
    },
}
"""Limits beside 10 N per tip: a 15 N total budget, the §V.A CRS Jacobian with |t| <= 2, 3 N·m
(one motor per finger), and the printed T with one motor at 1.5 N·m (tests/test_engine.py)."""


# the budget at 15 sides (simplex and auto) in the default tier; the other cases in the slow tier
@pytest.mark.parametrize("n_sides", [pytest.param(4, marks=pytest.mark.slow), 15])
@pytest.mark.parametrize(
    "limits", [k if k == "budget" else pytest.param(k, marks=pytest.mark.slow) for k in LIMITS]
)
@pytest.mark.parametrize("shifts", SHIFT_TIERS)
def test_batched_simplex_keeps_the_value_of_a_moved_antipodal_pair(limits, n_sides, shifts):
    """The engine's batched simplex (``method='simplex'``, and ``'auto'``, which picks it for a
    budget or actuator limits) on the pair of the test above, a tip moved 1e-9..1e-4 m along z:
    inside the SOCP's pyramid gap (so never 0 next to a cone of 10 N or 2 N·m) and equal to
    max_wrench to 1e-6; before the task rows it gave 0.0 at every shift."""
    g0 = fg.antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=n_sides, **LIMITS[limits])
    base = fg.max_wrench(g0, [0, 1.0, 0, 0, 0, 0])
    assert base.status == "ok" and base.value > 1.0
    methods = ("simplex",) if limits == "normal" else ("simplex", "auto")
    for h in shifts:
        g = _moved(g0, [[0, 0, h], [0, 0, 0]])
        res = _check(g, _in_span(g, [0, 1.0, 0, 0, 0, 0]), methods)
        assert res.status == "ok" and abs(res.value - base.value) <= base.value * 2 * h / 0.01


def test_batched_simplex_gives_an_exact_zero_outside_the_span():
    """A torque about the tips' tilted line is outside the span of G: 0 for max_wrench, the SOCP
    and the simplex alike, by the one SPAN_TOL decision (no LP solved)."""
    g0 = fg.antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=8, **LIMITS["budget"])
    for h in SHIFTS:
        g = _moved(g0, [[0, 0, h], [0, 0, 0]])
        line = g.contacts[0].position - g.contacts[1].position
        d = np.concatenate([np.zeros(3), line / np.linalg.norm(line)])
        res = fg.max_wrench(g, d)
        assert res.status == "zero" and "span of G" in res.reason
        assert _engine(g, d, "simplex") == 0.0 and socp_max_wrench(g, d) == 0.0


def random_grasps_with_moved_tips_stay_in_the_pyramid_gap_and_agree_with_the_engine(
    seed, index, exponents, axes
):
    """The agreement study's 2- to 4-tip grasps, each tip moved 1e-9 to 1e-4 m, the study's
    direction projected onto the moved grasp's span (skipped when a singular value of ``G`` lies
    within a factor 10 of SPAN_TOL, where rounding could change the span)."""
    g0, _, d0, _ = study_case(seed, index)
    n = g0.n_contacts
    moves = [
        10.0**x * np.asarray(a) / np.linalg.norm(a) for x, a in zip(exponents, axes, strict=False)
    ]
    g = _moved(g0, moves[:n])
    ratio = _singular_values(g) / _singular_values(g)[0]
    assume(not np.any((ratio > SPAN_TOL / 10) & (ratio < SPAN_TOL * 10)))
    _check(g, _in_span(g, d0))


# one body in both tiers (tests/tiers.py): its first 10 examples here, all 30 in the slow tier
(
    test_random_grasps_with_moved_tips_stay_in_the_pyramid_gap_and_agree_with_the_engine,
    test_random_grasps_with_moved_tips_stay_in_the_pyramid_gap_and_agree_with_the_engine_30,
) = property_tiers(
    random_grasps_with_moved_tips_stay_in_the_pyramid_gap_and_agree_with_the_engine,
    examples=30,
    default=10,
    seed=st.integers(0, 10_000),
    index=st.integers(0, 299),
    exponents=st.lists(st.floats(-9.0, -4.0), min_size=4, max_size=4),
    axes=st.lists(
        st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
        min_size=4,
        max_size=4,
    ),
)


def test_the_two_tiers_of_shifts_are_every_shift_once():
    tiers = [s for p in SHIFT_TIERS for s in p.values[0]]
    assert sorted(tiers) == sorted(SHIFTS) and len(set(tiers)) == len(tiers)
