"""A negligible pull is no part of a strategy (harvest/strategies.py, "A negligible pull").

A strategy with a pull whose optimum pulls with less than NEGLIGIBLE_PULL of the stem's pure
failure pull F_0 is reported as the strategy without the pull when that one is feasible and
scored; the share F / F_0 is checked from the joint's and the beam's closed forms here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fracgrasp.crop import models
from fracgrasp.crop import table as crops
from fracgrasp.crop.detachment import strategy_loads
from fracgrasp.harvest import plan as harvest
from fracgrasp.harvest import sensitivity as sens
from fracgrasp.harvest import strategies as strat

TINY = {"map_positions": 4, "map_orientations": 4, "n_sides": 8}
ROWS = {rec.name: rec for rec in crops.read_crop_table()}
SMALL = sens.SensitivityOptions(samples=32, sweep_points=9)


def row(name: str | None = None, **overrides):
    raw = ROWS[name].validate().raw if name else {}
    return crops.validate_parameters({**raw, **TINY, **overrides})


def test_the_rule_names_the_strategy_without_the_pull_and_its_threshold():
    assert strat.without_pull("twist_and_pull", False) == "twist"
    assert strat.without_pull("bend_and_pull", True) == "bend"
    assert strat.without_pull("bend_twist_and_pull", True) == "bend+twist"
    assert strat.without_pull("bend_twist_and_pull", False) is None  # no such task on the beam
    assert strat.without_pull("pull", False) is None and strat.without_pull("bend", True) is None
    with pytest.raises(ValueError, match="strategy must be one of"):
        strat.without_pull("shake", True)
    F0 = 8.0
    below, above = strat.NEGLIGIBLE_PULL * F0 * (1 - 1e-9), strat.NEGLIGIBLE_PULL * F0 * (1 + 1e-9)
    assert strat.negligible_pull(below, F0) and not strat.negligible_pull(above, F0)
    assert list(strat.negligible_pull(np.array([below, above]), F0)) == [True, False]


def test_the_cherrys_bend_twist_and_pull_is_its_bend_and_twist():
    """The joint's bend_twist_and_pull pulls with F / (σ_t π a^2) ~ 1e-5: the bend+twist task."""
    p = row("cherry")
    w = strategy_loads(p)["bend_twist_and_pull"]
    F0 = p.abscission_tensile_strength * math.pi * p.abscission_radius**2
    assert w.feasible and w.mode == "bend_twist_and_pull" and 0 < w.F < 1e-4 * F0
    plan = harvest.plan_harvest(models.crop_models(p), arm=False)
    by = {s.strategy: s for s in plan.strategies}
    btp, bt = by["bend_twist_and_pull"], by["bend+twist"]
    assert not btp.scored and btp.same_as == "bend+twist" and bt.scored and bt.feasible
    assert f"is {w.F / F0:.2g} of the pull that alone fails the stem" in btp.note
    assert btp.ratio == bt.ratio and "bend_twist_and_pull" not in plan.q_map.task_names
    assert np.array_equal(btp.wrench, w.wrench)  # it still says what its own optimum is
    entry = next(e for e in plan.results()["strategies"] if e["strategy"] == "bend_twist_and_pull")
    assert entry["Q"] == bt.ratio and entry["note"] == btp.note


def test_a_pull_that_carries_part_of_the_failure_stays_its_own_strategy():
    """The apple's twist and pull (Θ stops the twist short, the pull tops it up: F / F_0 ~ 0.6)."""
    p = row("apple")
    w = strategy_loads(p)["twist_and_pull"]
    assert w.F / w.pure_axial_force > 0.1
    plan = harvest.plan_harvest(models.crop_models(p), arm=False)
    tp = next(s for s in plan.strategies if s.strategy == "twist_and_pull")
    assert tp.scored and tp.same_as is None and "twist_and_pull" in plan.q_map.task_names


def test_a_negligible_pull_stays_when_the_strategy_without_it_does_not_fit():
    """The tomato's bend just beyond Δ (pure bending needs a tip slope S_u l / (E c)): the bend is
    ruled out, so the bend with its tiny pull is its own task.  On the line f + b = 1 the least
    hand force (α f)^2 + (β b)^2 (α = F_0, β = M_b0 / l_b) is at f = β^2 / (α^2 + β^2), ~7e-5,
    short of Δ's clip at b = 1 - 1e-5."""
    base = row()
    slope = base.ultimate_strength * base.stem_length / (base.youngs_modulus * base.stem_radius)
    p = row(max_bend_deg=math.degrees(slope) * (1 - 1e-5))
    loads = strategy_loads(p)
    bp = loads["bend_and_pull"]
    assert not loads["bend"].feasible and bp.feasible
    alpha, beta = bp.pure_axial_force, bp.pure_bending_moment / bp.levers[0]
    f = beta**2 / (alpha**2 + beta**2)
    assert bp.F / bp.pure_axial_force == pytest.approx(f, rel=1e-6)
    assert 1e-5 < f < strat.NEGLIGIBLE_PULL
    scores = {s.strategy: s for s in strat.strategy_candidates(models.crop_models(p))}
    assert scores["bend_and_pull"].scored and scores["bend_and_pull"].same_as is None
    # with the bend inside Δ the same tiny pull is the bend's task
    ok = {s.strategy: s for s in strat.strategy_candidates(models.crop_models(row()))}
    assert ok["bend"].scored and ok["bend_and_pull"].same_as == "bend"
    # and bend_twist_and_pull, whose optimum is that bend_and_pull, points on to the bend task
    assert strategy_loads(row())["bend_twist_and_pull"].mode == "bend_and_pull"
    assert ok["bend_twist_and_pull"].same_as == "bend" and not ok["bend_twist_and_pull"].scored


def test_the_fast_model_applies_the_rule_per_sample():
    """At the nominal inputs the fast model's bend_twist_and_pull is the plan's (its bend+twist's
    ratio), and across samples whose pull stays negligible the two ratios are equal."""
    p = row("cherry")
    m = models.crop_models(p)
    plan = harvest.plan_harvest(m, arm=False)
    inputs = sens.crop_inputs(m, SMALL)
    model = sens.PlanModel(m, plan.q_map, plan.strategies, inputs)
    out = model({i.name: np.array([i.nominal]) for i in inputs})
    assert out["ratio:bend_twist_and_pull"][0] == out["ratio:bend+twist"][0]
    bt = next(s for s in plan.strategies if s.strategy == "bend+twist")
    assert out["ratio:bend+twist"][0] == pytest.approx(bt.ratio, rel=1e-7)
    assert out["choice"][0] == plan.strategy
