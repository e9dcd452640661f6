"""Which guess a recommendation rests on (issue 18 §7): Sobol indices, the fast plan model, flips."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fracgrasp.crop import models
from fracgrasp.crop import table as crops
from fracgrasp.crop.detachment import crop_levers
from fracgrasp.harvest import plan as harvest
from fracgrasp.harvest import sensitivity as sens
from fracgrasp.mechanics.axial import failure_load
from fracgrasp.mechanics.failure import failure_wrench

TINY = {"map_positions": 4, "map_orientations": 4, "n_sides": 8}
SMALL = sens.SensitivityOptions(samples=32, sweep_points=9)


def _plan(**overrides):
    m = models.crop_models(crops.validate_parameters({**TINY, **overrides}))
    return m, harvest.plan_harvest(m, arm=False)


def test_sobol_indices_of_an_additive_model_are_its_variance_shares():
    """Y = sum a_i X_i with independent inputs: S1_i = ST_i = a_i^2 Var X_i / sum_j a_j^2 Var X_j,
    here with one input of each kind, so the inverse CDFs are checked by their variances too:
    a lognormal factor (CV 0.3: Var = (0.3 x0)^2), a uniform on [2, 5] (9 / 12) and a
    log-uniform on [1, 4] (E X^2 - (E X)^2 with E X = 3 / ln 4, E X^2 = 15 / (2 ln 4))."""
    inputs = [
        sens.UncertainInput("x1", "paper", 2.0, "", "lognormal", (0.3,), "x1"),
        sens.UncertainInput("x2", "estimate", 3.0, "", "uniform", (2.0, 5.0), "x2"),
        sens.UncertainInput("x3", "estimate", 2.0, "", "loguniform", (1.0, 4.0), "x3"),
    ]
    a = np.array([1.0, 2.0, -1.5])
    var = np.array(
        [(0.3 * 2.0) ** 2, 9.0 / 12.0, 15.0 / (2 * math.log(4)) - (3.0 / math.log(4)) ** 2]
    )
    expected = a**2 * var / np.sum(a**2 * var)

    def model(X):
        return {"y": sum(ai * X[f"x{i + 1}"] for i, ai in enumerate(a))}

    res = sens.sobol_indices(model, inputs, 4096, seed=1)
    assert res["n"] == 4096 * 5
    assert res["y"]["variance"] == pytest.approx(np.sum(a**2 * var), rel=0.03)
    assert np.allclose(res["y"]["S1"], expected, atol=0.03)
    assert np.allclose(res["y"]["ST"], expected, atol=0.03)


def test_an_output_that_does_not_vary_has_zero_indices():
    inputs = [sens.UncertainInput("x", "estimate", 1.0, "", "uniform", (0.0, 2.0), "x")]
    res = sens.sobol_indices(lambda X: {"y": np.ones_like(X["x"])}, inputs, 16)
    assert res["y"]["variance"] == 0.0 and np.all(res["y"]["S1"] == 0)


def test_sources_are_read_from_the_src_text():
    assert sens.input_source("paper Table 1") == "paper"
    assert sens.input_source("estimate: pedicel length (apple)") == "estimate"
    assert sens.input_source(None) == "estimate"  # no source: a guess
    assert sens.input_source("Wirch et al. 2009, FM004") == "measured"
    with pytest.raises(ValueError, match="samples must be a power of two"):
        sens.SensitivityOptions(samples=100)


def _q(p, n=1):
    lim = p.motion_limits()
    l_b, l_t = crop_levers(p)
    strength = p.yield_strength if p.behaviour == "ductile" else p.ultimate_strength
    full = np.ones(n)
    return {
        "c": full * p.section().c, "S": full * strength, "E": full * p.youngs_modulus,
        "nu": full * p.poisson_ratio, "l": full * p.stem_length,
        "delta": full * lim.get("max_deflection", lim.get("max_bend_angle", math.inf)),
        "delta_is_deflection": "max_deflection" in lim,
        "theta": full * lim.get("max_twist", math.inf), "l_b": full * l_b, "l_t": full * l_t,
    }  # fmt: skip


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"max_bend_deg": 5.0, "max_twist_deg": 10.0},
        {"max_bend_deg": 12.0, "max_twist_deg": 41.0},
        {"behaviour": "ductile", "yield_strength_MPa": 20.0, "max_twist_deg": 20.0},
        {"stem_radius_mm": 0.6, "stem_length_mm": 40.0, "max_bend_deg": 30.0},
    ],
)
def test_vectorised_loads_are_eq9_and_its_pulls(overrides):
    """The envelope minimisation along tau against the package's solvers: eq. (9) as printed
    (failure_wrench) for bend+twist, failure_load (Brent on the envelope angle) for the pulls."""
    p = crops.validate_parameters({**TINY, **overrides})
    got = sens.strategy_wrenches(_q(p), p.behaviour == "ductile", list(sens.STRATEGY_LOADS))
    lim = p.motion_limits()
    eq9 = failure_wrench(p.material(), p.section(), p.stem_length, **lim)
    for name, (w, ok) in got.items():
        if name == "bend+twist":
            ref_ok, ref = eq9.feasible, eq9.wrench
        else:
            r = failure_load(
                p.material(), p.section(), p.stem_length, name, limits=lim, levers=crop_levers(p)
            )
            ref_ok, ref = r.feasible, r.wrench
        assert bool(ok[0]) == ref_ok, name
        if ref_ok:
            assert np.allclose(w[0], ref, rtol=1e-5, atol=1e-6 * np.abs(ref).max()), name


def test_the_plan_model_at_the_nominal_inputs_is_the_plan():
    """The LP rebuilt per sample (contacts on the resized fruit, generators scaled by the friction
    factor) at the nominal inputs gives each strategy's ratio of the planner's map."""
    m, plan = _plan()
    inputs = sens.crop_inputs(m, SMALL)
    model = sens.PlanModel(m, plan.q_map, plan.strategies, inputs)
    out = model({i.name: np.array([i.nominal]) for i in inputs})
    assert out["choice"][0] == plan.strategy and out["strategy"][0] == 1.0
    assert out["p_success"][0] == 1.0  # Q > 1 at the finger limit
    for s in plan.strategies:
        if s.scored and s.feasible:
            assert out[f"ratio:{s.strategy}"][0] == pytest.approx(s.ratio, rel=1e-7), s.strategy
    # twice the friction: a grasp on the equator bends and twists by friction alone
    if plan.recommendation.part == "body" and plan.recommendation.parameter == 0.0:
        doubled = {i.name: np.array([2.0 if i.name == "friction" else i.nominal]) for i in inputs}
        r2 = model(doubled)[f"ratio:{plan.strategy}"][0]
        assert r2 == pytest.approx(2 * plan.recommendation.ratio, rel=1e-7)


def test_a_wide_guess_of_the_bruise_limit_drives_p_success():
    """Every input a 'paper' value (the uncertainty module's 10-20 % CVs) but the bruise limit,
    an estimate within a factor 30: the squeeze the grasp needs, f_max / Q = 20 N / 14.7, is
    inside that range, so P(success) is mostly the bruise limit's (the stem radius, whose c^3
    moves the squeeze by 30 %, acts with it near the threshold), and with bending well ahead
    of the rest the strategy never changes."""
    m, plan = _plan(max_twist_deg=90.0, max_bend_deg=60.0)
    sources = {c: "paper (test)" for c in crops.read_crop_table()[0].sources}
    sources["bruise_limit_N"] = "estimate: test"
    opts = sens.SensitivityOptions(samples=256, sources=sources, estimate_factor=30.0)
    res = sens.plan_sensitivity(m, plan.q_map, plan.strategies, opts).results()
    top = res["top_inputs"]
    assert len(top) == 3 and top[0]["input"] == "bruise_limit_N"
    assert top[0]["source"] == "estimate" and top[1]["source"] == "paper"
    assert top[0]["ST"] > 0.8 and top[0]["S1"] > 0.7
    assert top[0]["ST"] > 2 * top[1]["ST"] and max(t["S1"] for t in top[1:]) < 0.1
    assert res["driven_by"] == ["p_success"] and res["strategy_kept"] == 1.0
    need = m.finger_force_limit / plan.recommendation.ratio
    p_expected = math.log(20.0 * 30 / need) / math.log(900.0)  # log-uniform on [20/30, 600] N
    assert res["p_success_mean"] == pytest.approx(p_expected, abs=0.12)
    json.dumps(res, allow_nan=False)


def test_a_flip_where_bending_stops_fitting_within_delta():
    """Pure bending fails the stem at M = S_u pi c^3 / 4 and bends it by M l / (E I), within Δ
    while l <= Δ E c / S_u (12.2 mm for the tomato's 20 deg, 700 MPa, 1.5 mm and 30 MPa): the
    estimated stem length (10 mm, within 5-20 mm) flips the bend there."""
    m, plan = _plan()
    p = m.params
    l_star = p.max_bend_angle * p.youngs_modulus * p.stem_radius / p.ultimate_strength * 1e3
    assert plan.strategy == "bend" and 5.0 < l_star < 20.0
    res = sens.plan_sensitivity(m, plan.q_map, plan.strategies, SMALL).results()
    flips = [f for f in res["flips"] if f["input"] == "stem_length_mm"]
    assert flips and flips[0]["strategy_low"] == "bend" and flips[0]["unit"] == "mm"
    assert flips[0]["low"] <= l_star * (1 + 1e-3) and flips[0]["high"] >= l_star * (1 - 1e-3)
    assert flips[0]["high"] - flips[0]["low"] < 0.01 * l_star
    words = sens.flip_warnings(res)
    assert any("from bend to" in w and "stem_length_mm" in w for w in words)
    # and the plan says so among its warnings when asked for the sensitivity
    full = harvest.plan_harvest(m, arm=False, sensitivity=SMALL)
    assert full.results()["sensitivity"]["flips"] == res["flips"]
    assert any(w.startswith("sensitivity: the recommended strategy changes") for w in full.warnings)


def test_results_without_sensitivity_say_none():
    _, plan = _plan()
    assert plan.results()["sensitivity"] is None


def test_a_uniform_row_says_its_fast_model_is_the_beam():
    """(An abscission row's fast model is its joint: tests/test_sensitivity_models.py.)"""
    _, tomato = _plan()
    m_t = models.crop_models(tomato.params)
    r_t = sens.plan_sensitivity(m_t, tomato.q_map, tomato.strategies, SMALL).results()
    assert r_t["model"] == sens.MODEL == sens.MODELS["uniform"]
    assert r_t["stem_model"] == "uniform" and r_t["warnings"] == []
    assert "ultimate_strength_MPa" in r_t["inputs"]
