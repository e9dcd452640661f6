"""One plan, one stem model: an abscission row's plan scores the joint's loads for every strategy.

The paper's ``bend``, ``twist`` and ``bend+twist`` on an ``abscission`` row come from
:func:`fracgrasp.crop.detachment.strategy_loads` (the joint), as the pulls do; their wrenches are
checked against the joint's closed forms written out here from the row's columns
(``M_b = σ_t π a^3 / 4``, ``M_t = τ_s π a^3 / 2``) and against ``strategy_loads``; a uniform row's
plan is checked against its paper strategies built here from eq. (9) of the crop models
(:func:`fracgrasp.crop.models.strategy_tasks`), the uniform path written out.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from fracgrasp.crop import models
from fracgrasp.crop import strategies as crop_strategies
from fracgrasp.crop import table as crops
from fracgrasp.crop.detachment import strategy_loads
from fracgrasp.crop.parameters import abscission_values
from fracgrasp.harvest import plan as harvest
from fracgrasp.harvest import strategies as strat
from fracgrasp.harvest.strategies import PAPER_LOADS, PAPER_STRATEGIES, StrategyScore

TINY = {"map_positions": 4, "map_orientations": 4, "n_sides": 8}
ROWS = {rec.name: rec for rec in crops.read_crop_table()}
# the rows' model from their columns (a whole validation fits a rig log's row, ~0.6 s, at import)
JOINT_ROWS = sorted(
    n for n, r in ROWS.items() if abscission_values(r.values)["failure_model"] == "abscission"
)


def row(name: str, **overrides):
    return crops.validate_parameters({**ROWS[name].validate().raw, **TINY, **overrides})


def load_key(name: str) -> str:
    return PAPER_LOADS.get(name, name)


def test_the_table_has_the_abscission_rows_this_file_tests():
    assert {"apple", "cherry"} <= set(JOINT_ROWS)
    assert all(ROWS[n].validate().failure_model == "abscission" for n in JOINT_ROWS)


def uniform_paper_strategies(p, task, loads=None):
    """The paper's three strategies of a uniform row, from eq. (9) of the crop models."""
    assert task.feasible  # the rows this is used on
    loads = strategy_loads(p) if loads is None else loads
    tasks = models.strategy_tasks(task)
    out = []
    for name in PAPER_STRATEGIES:
        if name in tasks:
            out.append(StrategyScore(name, tasks[name], "moment", True, True))
        elif name == "bend+twist":
            same = {"bending": "bend", "torsion": "twist"}[task.failure.mode]
            why = f"eq. (9)'s optimum is the pure {same} (the {same} task)"
            out.append(StrategyScore(name, task.failure.wrench, "moment", True, False, same, why))
        else:
            w = loads[name]
            wrench = np.zeros(6)
            wrench[3 if name == "bend" else 5] = (
                w.pure_bending_moment if name == "bend" else w.pure_torsion_moment
            )
            out.append(StrategyScore(name, wrench, "moment", False, False, note=w.reason))
    return tuple(out)


@pytest.mark.parametrize("strategies", ["all", "paper"])
def test_a_uniform_rows_plan_is_the_uniform_path(monkeypatch, strategies):
    p = crops.validate_parameters(TINY)  # the tomato
    assert p.failure_model == "uniform"
    m = models.crop_models(p)
    got = harvest.plan_harvest(m, arm=False, strategies=strategies)
    monkeypatch.setattr(crop_strategies, "paper_choices", uniform_paper_strategies)
    want = harvest.plan_harvest(m, arm=False, strategies=strategies)
    assert got.results() == want.results()
    assert got.warnings == want.warnings
    assert got.results()["stem_model"] == "uniform"


@pytest.mark.parametrize("name", JOINT_ROWS)
def test_every_scored_strategy_of_an_abscission_row_is_the_joints_load(name):
    p = row(name)
    loads = strategy_loads(p)
    plan = harvest.plan_harvest(models.crop_models(p), arm=False)
    assert {s.strategy for s in plan.strategies} == set(strat.STRATEGY_LOADS)
    scored = [s for s in plan.strategies if s.scored]
    assert scored
    for s in plan.strategies:
        w = loads[load_key(s.strategy)]
        if s.strategy in PAPER_STRATEGIES:
            assert s.feasible == w.feasible, s.strategy
        if s.scored:
            assert np.array_equal(s.wrench, w.wrench), s.strategy  # one source
            t = plan.q_map.task_names.index(s.strategy)
            assert np.array_equal(plan.q_map.tasks[t], w.wrench), s.strategy  # the map's task
        elif s.same_as is not None:
            assert s.same_as in plan.tasks  # points to a scored task
            if load_key(s.same_as) != w.mode:  # a negligible pull dropped (strat.NEGLIGIBLE_PULL)
                assert 0 < w.F < strat.NEGLIGIBLE_PULL * w.pure_axial_force, s.strategy
                continue
            assert load_key(s.same_as) == w.mode, s.strategy
            assert np.array_equal(plan.tasks[s.same_as], w.wrench)
    res = plan.results()
    first = next(s for s in plan.strategies if s.rank == 1)
    assert first.strategy == res["strategy"] == plan.strategy
    assert res["Q"] == first.ratio
    assert res["stem_model"] == "abscission"
    # the failure task keys are the joint's eq. (9), the loads the plan scored
    w = loads["bend_and_twist"]
    assert res["task_feasible"] == w.feasible
    assert res["eq9_M_b_Nm"] == w.M_b and res["eq9_M_t_Nm"] == w.M_t


def test_the_apples_bend_is_the_joints_pure_bending_moment():
    p = row("apple")
    m = models.crop_models(p)
    plan = harvest.plan_harvest(m, arm=False)
    a, s_t = p.abscission_radius, p.abscission_tensile_strength
    M_b = s_t * math.pi * a**3 / 4
    bend = plan.tasks["bend"]
    assert bend[3] == pytest.approx(M_b, rel=1e-9) and not np.any(np.delete(bend, 3))
    # the beam's pure bending moment is not what the plan scores
    assert m.task.failure.pure_bending_moment > 2 * M_b
    assert plan.results()["eq9_M_b_Nm"] == pytest.approx(M_b, rel=1e-9)
    # the failure motion of the bend is the stem's tip slope under the joint's moment (eq. 7)
    axis, angle, limit = harvest._failure_motion(m, "bend")
    c, E = p.section().c, p.youngs_modulus
    assert np.array_equal(axis, [1.0, 0.0, 0.0])
    assert angle == pytest.approx(M_b * p.stem_length / (E * math.pi * c**4 / 4), rel=1e-9)
    assert limit == p.max_bend_angle


def test_the_cherrys_twist_is_scored_and_fits_within_theta():
    p = row("cherry")
    m = models.crop_models(p)
    plan = harvest.plan_harvest(m, arm=False)
    a, t_s = p.abscission_radius, p.abscission_shear_strength
    M_t = t_s * math.pi * a**3 / 2
    R = p.youngs_modulus / (2 * (1 + p.poisson_ratio))
    twist_angle = M_t * p.stem_length / (R * math.pi * p.section().c ** 4 / 2)
    assert twist_angle < p.max_twist  # eq. (8) on the stem: Θ allows the joint's pure twist
    twist = next(s for s in plan.strategies if s.strategy == "twist")
    assert twist.scored and twist.feasible
    assert twist.wrench[5] == pytest.approx(M_t, rel=1e-9)
    assert twist.ratio is not None and math.isfinite(twist.ratio) and twist.ratio > 0
    assert plan.results()["ratios_by_strategy"]["twist"] == twist.ratio
    # twist_and_pull's cheapest load is the twist: it points to the scored twist task
    tp = next(s for s in plan.strategies if s.strategy == "twist_and_pull")
    assert tp.same_as == "twist" and tp.ratio == twist.ratio
    # the joint's bend and twist fit within Δ and Θ, so no infeasible-task warning from the beam
    assert not any(w.startswith("infeasible task") for w in plan.warnings)
    axis, angle, limit = harvest._failure_motion(m, "twist")
    assert np.array_equal(axis, [0.0, 0.0, 1.0]) and limit == p.max_twist
    assert angle == pytest.approx(twist_angle, rel=1e-9)


def test_the_near_tie_rule_sees_the_joints_strategies():
    # the chosen strategy is the one choose_strategy picks among the feasible scored ratios
    for name in JOINT_ROWS:
        p = row(name)
        plan = harvest.plan_harvest(models.crop_models(p), arm=False)
        feasible = {s.strategy: s.ratio for s in plan.strategies if s.scored and s.feasible}
        margin = strat.strategy_margin(p.n_sides)
        assert plan.strategy == strat.choose_strategy(feasible, margin)
        best = max(feasible.values())
        assert plan.recommendation.ratio >= best * (1 - margin)


def test_a_joint_that_no_bend_or_twist_fails_is_scored_relaxed_on_its_pure_loads():
    p = row("apple", max_bend_deg=1.0, max_twist_deg=1.0)
    loads = strategy_loads(p)
    assert not any(loads[PAPER_LOADS[n]].feasible for n in PAPER_STRATEGIES)
    plan = harvest.plan_harvest(models.crop_models(p), arm=False, strategies="paper")
    by = {s.strategy: s for s in plan.strategies}
    a, s_t, t_s = p.abscission_radius, p.abscission_tensile_strength, p.abscission_shear_strength
    assert by["bend"].wrench[3] == pytest.approx(s_t * math.pi * a**3 / 4, rel=1e-9)
    assert by["twist"].wrench[5] == pytest.approx(t_s * math.pi * a**3 / 2, rel=1e-9)
    for name in ("bend", "twist"):
        assert by[name].scored and not by[name].feasible and "relaxed" in by[name].note
    assert not by["bend+twist"].scored
    res = plan.results()
    assert res["task_feasible"] is False and res["failure_mode"] == "infeasible"
    assert any("abscission joint" in w for w in plan.warnings if w.startswith("infeasible task"))
    # with the pulls, a feasible strategy (a pull has no motion limit) is recommended
    full = harvest.plan_harvest(models.crop_models(p), arm=False)
    assert "pull" in full.strategy and next(s for s in full.strategies if s.rank == 1).feasible


def test_a_uniform_model_of_the_same_row_scores_the_beam():
    # the switch is the row's failure_model: the same apple as a uniform beam scores eq. (9)
    p = replace(row("apple"), failure_model="uniform")
    m = models.crop_models(p)
    plan = harvest.plan_harvest(m, arm=False, strategies="paper")
    for name, w in models.strategy_tasks(m.task).items():
        assert np.array_equal(plan.tasks[name], w)
    assert plan.results()["stem_model"] == "uniform"
