"""One rule decides which strategies a crop row scores: the plan's and the scene's are the same.

:func:`fracgrasp.crop.strategies.strategy_choices` is the only place the choice is made.  At a
pedicel the scene's own choice (no plan given) is the harvest plan's scored set, strategy by
strategy (wrench, rows, feasibility); at a peduncle (the ``truss_harvest`` scene, O₂) it is the
rule's choice on the peduncle's section, the same as a harvest plan of that section would score,
and its negligible pulls are dropped: each checked against the closed-form pure failure pull of
the peduncle, ``S pi r^2``.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from tiers import slow_except

from fracgrasp.crop import models
from fracgrasp.crop import strategies as cs
from fracgrasp.crop import table as crops
from fracgrasp.crop.detachment import strategy_loads
from fracgrasp.harvest.strategies import strategy_candidates
from fracgrasp.scene import failure_point as fp
from fracgrasp.scene import plant as sc

ROWS = {rec.name: rec for rec in crops.read_crop_table()}


@functools.cache
def row_models(name: str) -> models.CropModels:
    return models.crop_models(ROWS[name].validate())


def assert_same_tasks(got: dict, want: dict) -> None:
    """Two scored sets (name -> StrategyTask, in order) equal: names, wrenches, rows, feasibility."""
    assert list(got) == list(want)
    for n, t in want.items():
        assert np.array_equal(got[n].wrench, t.wrench), n
        assert (got[n].components, got[n].feasible) == (t.components, t.feasible), n


def scene_set(f: fp.SceneFailure) -> dict:
    return {
        n: models.StrategyTask(f.strategies[n], f.components[n], f.feasible[n])
        for n in f.strategies
    }


def plan_set(m: models.CropModels, strategies: str) -> dict:
    """The harvest plan's scored tasks (what plan_harvest maps)."""
    return {s.strategy: s.task for s in strategy_candidates(m, strategies) if s.scored}


# every row's whole set in the default tier, and the paper set of an abscission row and a
# beam's; the other rows' paper sets in the slow tier
@pytest.mark.parametrize(
    "strategies, name",
    slow_except(
        [(s, n) for s in ("all", "paper") for n in sorted(ROWS)],
        [("all", n) for n in sorted(ROWS)] + [("paper", "apple"), ("paper", "tomato")],
    ),
)
def test_the_scenes_own_choice_at_a_pedicel_is_the_plans(name, strategies):
    m = row_models(name)
    plain = sc.scene_from_dict({"name": "isolated"}, m.fruit)
    assert plain.failure_point == "pedicel"
    assert_same_tasks(scene_set(fp.scene_failure(plain, m, strategies)), plan_set(m, strategies))


def pure_pull(q) -> float:
    """The pull that alone fails the peduncle, a uniform circle of the row's material: S pi r^2
    (S_u under modified Mohr, S_y under von Mises)."""
    mat = q.material()
    S = mat.S_u if mat.behaviour == "brittle" else mat.S_y
    return S * math.pi * q.stem_radius**2


PEDUNCLE_ROWS = ("apple", "kiwifruit", "strawberry", "tomato")
"""The default tier's rows at a peduncle, one of each kind (the others in the slow tier): a
pull dropped from an abscission row's and from a beam's peduncle, a twist-and-pull whose optimum
is the twist, and none dropped (the tomato)."""


@pytest.mark.parametrize("name", slow_except(sorted(ROWS), PEDUNCLE_ROWS))
def test_the_scene_at_a_peduncle_scores_the_rules_choice_of_its_section(name):
    m = row_models(name)
    truss = sc.load_scene("truss_harvest", m.fruit)
    assert truss.failure_point == "peduncle"
    for strategies in ("paper", "all"):  # "all" last: its set is checked below
        f = fp.scene_failure(truss, m, strategies)
        q = f.params
        assert q.stem_radius == truss.peduncle_radius and q.failure_model == "uniform"
        got = scene_set(f)
        want = cs.scored_tasks(cs.strategy_choices(q, models.failure_task(q), strategies))
        assert_same_tasks(got, want)
        # a harvest plan of the peduncle's section would score the same
        section = dataclasses.replace(m, params=q, task=models.failure_task(q))
        assert_same_tasks(got, plan_set(section, strategies))
    # the negligible-pull rule, from the loads and the closed-form pure pull of the peduncle
    loads = strategy_loads(q)
    F0 = pure_pull(q)
    for n in cs.PULL_STRATEGIES:
        w = loads[n]
        assert w.pure_axial_force == pytest.approx(F0, rel=1e-9)
        if not (w.feasible and w.mode == n):
            continue
        reduced = cs.without_pull(n, joint=False)
        small = w.F < cs.NEGLIGIBLE_PULL * F0
        if small and reduced is not None and f.feasible.get(reduced):
            assert n not in got, n  # dropped: its task is the strategy without the pull
        else:
            assert n in got and got[n].components == "axial_moment", n


def test_the_peduncle_drops_a_negligible_pull_on_some_rows():
    """Not vacuous: rows whose peduncle bend-and-pull pulls with less than 0.1 % of S pi r^2."""
    dropped = []
    for name in sorted(ROWS):
        m = row_models(name)
        f = fp.scene_failure(sc.load_scene("truss_harvest", m.fruit), m)
        w = strategy_loads(f.params)["bend_and_pull"]
        if w.mode == "bend_and_pull" and 0 < w.F < cs.NEGLIGIBLE_PULL * pure_pull(f.params):
            assert "bend_and_pull" not in f.strategies and f.feasible["bend"]
            dropped.append(name)
    assert dropped
