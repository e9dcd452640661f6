"""The sensitivity's fast plan model follows the row's failure model (issue 18).

On an abscission row the fast loads are the joint's closed forms (checked against the formulas
written out here and against the full :func:`fracgrasp.crop.detachment.strategy_loads` at random
rows), and the joint's radius and strengths are spread as their calibration says (the covariance
of the fit rebuilt from the model's own map of the inputs).  On a uniform row the fast loads are
the beam's, checked against the full solvers at random rows with the tolerance the module
docstring states: the minimised hand force to 1e-9, the loads to 1e-6 of it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tiers import slow_except

from fracgrasp.crop import models
from fracgrasp.crop import table as crops
from fracgrasp.crop.calibration import fit_with_ratio_if_needed
from fracgrasp.crop.detachment import crop_levers, strategy_loads
from fracgrasp.harvest import plan as harvest
from fracgrasp.harvest import sensitivity as sens
from fracgrasp.harvest.strategies import PAPER_LOADS
from fracgrasp.mechanics.failure import failure_wrench

TINY = {"map_positions": 4, "map_orientations": 4, "n_sides": 8}
SMALL = sens.SensitivityOptions(samples=32, sweep_points=9)
ROWS = {rec.name: rec for rec in crops.read_crop_table()}
JOINT_ROWS = sorted(n for n, r in ROWS.items() if r.validate().failure_model == "abscission")
BEAM_ROWS = sorted(  # the tomato_* rows share the tomato's stem
    n
    for n, r in ROWS.items()
    if r.validate().failure_model == "uniform"
    and r.validate().stem_profile == "circle"
    and not n.startswith("tomato_")
)


def row(name: str, **overrides):
    return crops.validate_parameters({**ROWS[name].validate().raw, **TINY, **overrides})


def _q(p) -> dict:
    """The fast model's parameters (SI, one sample) of a row, written out from its fields."""
    lim = p.motion_limits()
    l_b, l_t = crop_levers(p)
    strength = p.yield_strength if p.behaviour == "ductile" else p.ultimate_strength
    one = np.ones(1)
    q = {
        "c": one * p.section().c, "S": one * strength, "E": one * p.youngs_modulus,
        "nu": one * p.poisson_ratio, "l": one * p.stem_length,
        "delta": one * lim.get("max_deflection", lim.get("max_bend_angle", math.inf)),
        "delta_is_deflection": "max_deflection" in lim,
        "theta": one * lim.get("max_twist", math.inf), "l_b": one * l_b, "l_t": one * l_t,
    }  # fmt: skip
    j = p.abscission_joint()
    if j is not None:
        q.update(aj=one * j.radius, st=one * j.tensile_strength, ts=one * j.shear_strength)
    return q


def _hand_force(w, levers) -> float:
    """||(F, M_b / l_b, M_t / l_t)|| (N) of a wrench [0, 0, -F, M_b, 0, M_t]."""
    return math.hypot(w[2], w[3] / levers[0], w[5] / levers[1])


def _random_rows(names, n, seed, joint: bool):
    """n random variants per row: stem radius, length, E, Δ, Θ (and the joint) within factors ~2."""
    rng = np.random.default_rng(seed)
    for name in names:
        base = ROWS[name].validate().raw
        made = 0
        while made < n:

            def f(spread=0.7):
                return float(np.exp(rng.uniform(-spread, spread)))

            over = {
                "stem_radius_mm": base["stem_radius_mm"] * f(),
                "stem_length_mm": base["stem_length_mm"] * f(),
                "youngs_modulus_MPa": base["youngs_modulus_MPa"] * f(),
                "max_bend_deg": min(89.0, base["max_bend_deg"] * f()),
                "max_twist_deg": min(179.0, base["max_twist_deg"] * f()),
            }
            if joint:
                over["abscission_radius_mm"] = over["stem_radius_mm"] * f(0.3) / 1.35
                over["abscission_tensile_MPa"] = base["abscission_tensile_MPa"] * f(1.5)
                over["abscission_shear_MPa"] = base["abscission_shear_MPa"] * f(1.5)
            p = crops.validate_parameters({**base, **over})
            made += 1
            yield name, p


def test_the_joints_pure_loads_are_its_closed_forms():
    """Without motion limits: F = σ_t π a^2, M_t = τ_s π a^3 / 2, M_b = σ_t π a^3 / 4."""
    a, s_t, t_s = 0.8e-3, 6e6, 3e6
    one = np.ones(1)
    q = {
        "aj": one * a, "st": one * s_t, "ts": one * t_s, "c": one * 1e-3, "E": one * 1e8,
        "nu": one * 0.3, "l": one * 0.02, "delta": one * math.inf, "theta": one * math.inf,
        "l_b": one * 0.05, "l_t": one * 0.03,
    }  # fmt: skip
    got = sens.joint_wrenches(q, ("pull", "twist", "bend"))
    assert got["pull"][1][0] and got["pull"][0][0, 2] == pytest.approx(-s_t * math.pi * a**2)
    assert got["twist"][0][0, 5] == pytest.approx(t_s * math.pi * a**3 / 2, rel=1e-12)
    assert got["bend"][0][0, 3] == pytest.approx(s_t * math.pi * a**3 / 4, rel=1e-12)
    for name, col in (("pull", 2), ("twist", 5), ("bend", 3)):
        assert not np.any(np.delete(got[name][0][0], col)), name
    # twist to Θ, pull the rest: t = 0.6 of the pure twist leaves f = 0.8 (0.6^2 + 0.8^2 = 1),
    # the cheapest twist and pull when the pull costs more than the twist (α > γ)
    T0 = t_s * math.pi * a**3 / 2
    R = 1e8 / 2.6
    theta = 0.6 * T0 * 0.02 / (R * math.pi * 1e-12 / 2)
    w, ok = sens.joint_wrenches({**q, "theta": one * theta}, ("twist_and_pull", "twist"))[
        "twist_and_pull"
    ]
    assert ok[0]
    assert -w[0, 2] == pytest.approx(0.8 * s_t * math.pi * a**2, rel=1e-9)
    assert w[0, 5] == pytest.approx(0.6 * T0, rel=1e-9)
    assert not sens.joint_wrenches({**q, "theta": one * theta}, ("twist",))["twist"][1][0]


@pytest.mark.parametrize("name", JOINT_ROWS)
def test_the_fast_joint_loads_are_strategy_loads_at_random_rows(name):
    """The vectorised closed form against the full path (AbscissionJoint.cheapest_failure through
    strategy_loads): the same feasibility and loads to 1e-9 of the hand's force."""
    checked = 0
    for _, p in _random_rows([name], 25, seed=3, joint=True):
        full = strategy_loads(p)
        got = sens.joint_wrenches(_q(p), list(sens.STRATEGY_LOADS))
        levers = crop_levers(p)
        for strategy, (w, ok) in got.items():
            ref = full[PAPER_LOADS.get(strategy, strategy)]
            assert bool(ok[0]) == ref.feasible, (strategy, p)
            if ref.feasible:
                scale = _hand_force(ref.wrench, levers)
                err = _hand_force(w[0] - ref.wrench, levers)
                assert err <= 1e-9 * scale, (strategy, err / scale)
                checked += 1
    assert checked > 25 * 3  # most strategies fit within the random Δ and Θ


def test_the_fast_beam_loads_are_the_full_solvers_at_random_rows():
    """The beam's grid and golden sections against failure_load (and eq. 9 as printed for
    bend+twist): the same feasibility, the minimised norm to 1e-9, the loads to 1e-6 of it
    (a minimum located by comparing values is located to ~sqrt(round-off); module docstring)."""
    worst_cost = worst_loads = 0.0
    for _, p in _random_rows(BEAM_ROWS, 2, seed=5, joint=False):
        full = strategy_loads(p)
        lim = p.motion_limits()
        eq9 = failure_wrench(p.material(), p.section(), p.stem_length, **lim)
        got = sens.strategy_wrenches(_q(p), p.behaviour == "ductile", list(sens.STRATEGY_LOADS))
        levers = crop_levers(p)
        for strategy, (w, ok) in got.items():
            ref = eq9 if strategy == "bend+twist" else full[strategy]
            assert bool(ok[0]) == ref.feasible, (strategy, p.crop_name)
            if not ref.feasible:
                continue
            if strategy == "bend+twist":  # the paper's norm ||(M_b, M_t)||
                cost, ref_cost = math.hypot(w[0, 3], w[0, 5]), ref.norm
                err = math.hypot(w[0, 3] - ref.wrench[3], w[0, 5] - ref.wrench[5])
            else:
                cost, ref_cost = _hand_force(w[0], levers), _hand_force(ref.wrench, levers)
                err = _hand_force(w[0] - ref.wrench, levers)
            worst_cost = max(worst_cost, abs(cost - ref_cost) / ref_cost)
            worst_loads = max(worst_loads, err / ref_cost)
    assert worst_cost <= 1e-9
    assert worst_loads <= 1e-6


@pytest.mark.parametrize("name", JOINT_ROWS)
def test_the_joints_inputs_carry_the_calibrations_covariance(name):
    """ln(a, σ_t, τ_s) of the fast model is M (ln x - ln x0): the model's own map, read column by
    column (one input moved by one log unit), rebuilds M diag(D^2) M^T = the fit's covariance."""
    p = row(name)
    m = models.crop_models(p)
    fit = fit_with_ratio_if_needed(p)
    inputs = {i.name: i for i in sens.crop_inputs(m, SMALL)}
    names = ("abscission_radius_mm", "abscission_tensile_MPa", "abscission_shear_MPa")
    assert all(inputs[n].kind == "median_lognormal" for n in names)
    assert "ultimate_strength_MPa" not in inputs and "yield_strength_MPa" not in inputs
    plan = harvest.plan_harvest(m, arm=False)
    model = sens.PlanModel(m, plan.q_map, plan.strategies, list(inputs.values()))
    base = model.params({}, 1)
    cols = []
    for n in names:
        q = model.params({n: np.array([inputs[n].nominal * math.e])}, 1)
        cols.append([math.log(q[k][0] / base[k][0]) for k in ("aj", "st", "ts")])
    M = np.array(cols).T
    D2 = np.diag([inputs[n].spread[0] ** 2 for n in names])
    order = [fit.names.index(k) for k in ("radius", "tensile_strength", "shear_strength")]
    C = fit.log_cov[np.ix_(order, order)]
    assert np.allclose(M @ D2 @ M.T, C, rtol=1e-9, atol=1e-12)
    # the radius comes first: its plausible range is the fit's 95 % interval
    lo, hi = fit.interval("radius")
    r_lo, r_hi = inputs["abscission_radius_mm"].plausible_range
    assert (r_lo, r_hi) == pytest.approx((lo * 1e3, hi * 1e3), rel=1e-9)
    # nominal values are the row's
    assert base["aj"][0] == p.abscission_radius and base["ts"][0] == p.abscission_shear_strength


def test_a_radius_swept_alone_keeps_the_apples_measured_pull_and_twist():
    """The apple's pull fixes σ_t a^2 and its twist τ_s a^3 (calibration): moving the radius alone
    moves the strengths with it, so the joint's pull and twist do not change, its bend does (∝ a)."""
    p = row("apple")
    m = models.crop_models(p)
    inputs = sens.crop_inputs(m, SMALL)
    plan = harvest.plan_harvest(m, arm=False)
    model = sens.PlanModel(m, plan.q_map, plan.strategies, inputs)
    radius = next(i for i in inputs if i.name == "abscission_radius_mm")
    values = np.array(radius.plausible_range)
    q = model.params({radius.name: values}, 2)
    pull = q["st"] * math.pi * q["aj"] ** 2
    twist = q["ts"] * math.pi * q["aj"] ** 3 / 2
    assert np.allclose(pull, p.abscission_joint().pull_force(), rtol=1e-9)
    assert np.allclose(twist, p.abscission_joint().twist_moment(), rtol=1e-9)
    bend = q["st"] * math.pi * q["aj"] ** 3 / 4
    assert np.allclose(bend / p.abscission_joint().bending_moment(), values / radius.nominal)


# the apple's plan in the default tier, the other joint rows' in the slow tier
@pytest.mark.parametrize("name", slow_except(JOINT_ROWS, ["apple"]))
def test_the_plan_model_of_an_abscission_row_at_the_nominal_inputs_is_the_plan(name):
    p = row(name)
    m = models.crop_models(p)
    plan = harvest.plan_harvest(m, arm=False, sensitivity=SMALL)
    res = plan.results()["sensitivity"]
    assert res["stem_model"] == "abscission" and res["model"] == sens.MODELS["abscission"]
    assert res["warnings"] == []  # calibrated: the fast model is the plan's
    assert not any("fast model" in w for w in plan.warnings)
    inputs = sens.crop_inputs(m, SMALL)
    model = sens.PlanModel(m, plan.q_map, plan.strategies, inputs)
    out = model({i.name: np.array([i.nominal]) for i in inputs})
    assert out["choice"][0] == plan.strategy
    for s in plan.strategies:
        if s.scored and s.feasible:
            assert out[f"ratio:{s.strategy}"][0] == pytest.approx(s.ratio, rel=1e-7), s.strategy


def test_a_joint_no_calibration_describes_is_spread_by_its_sources_and_says_so():
    """A joint far outside the apple's fitted intervals: each column on its own (the radius an
    estimate within a factor 2, the strengths measured with the default CV), and a warning."""
    p = row("apple", abscission_tensile_MPa=100.0)
    m = models.crop_models(p)
    inputs = {i.name: i for i in sens.crop_inputs(m, SMALL)}
    assert inputs["abscission_radius_mm"].kind == "loguniform"
    assert inputs["abscission_radius_mm"].spread == pytest.approx((0.625, 2.5))
    assert inputs["abscission_tensile_MPa"].kind == "lognormal"
    assert all(not i.given for i in inputs.values())
    plan = harvest.plan_harvest(m, arm=False)
    sens_res = sens.plan_sensitivity(m, plan.q_map, plan.strategies, SMALL).results()
    assert len(sens_res["warnings"]) == 1 and "no calibration" in sens_res["warnings"][0]
    assert sens.flip_warnings(sens_res)[0] == sens_res["warnings"][0]


def test_a_uniform_model_of_an_abscission_row_varies_the_beams_strength():
    p = replace(row("apple"), failure_model="uniform")
    m = models.crop_models(p)
    names = {i.name for i in sens.crop_inputs(m, SMALL)}
    assert "ultimate_strength_MPa" in names and not any(n.startswith("abscission") for n in names)
