"""The batched robust scene map (one engine call for all samples) against the per-sample calls.

``MonteCarlo(batched=True)`` (:func:`fracgrasp.scene.uncertainty.robust_map`'s default) sends every
sample and candidate to one support-function ray shooting; ``batched=False`` is the path it
replaced (one :func:`fracgrasp.grasping.engine.max_wrench_batch` per sample and site group).  Both
must give the same squeeze, P(success) and recommended grasp to 1e-9; soft fingers are refused by
the batched path and honoured by the one taken instead.
"""

import dataclasses
import math

import numpy as np
import pytest

import fracgrasp as fg
from fracgrasp.crop import models
from fracgrasp.crop import table as crops
from fracgrasp.grasping.planner import GraspSite, MapOptions
from fracgrasp.grasping.robust_map import MapSamples, robust_quality_map
from fracgrasp.harvest.scene_plan import plan_in_scene
from fracgrasp.scene import failure_point as fp
from fracgrasp.scene import plant as sc
from fracgrasp.scene import uncertainty as un

P = crops.validate_parameters({})
M = models.crop_models(P)
ISOLATED = sc.scene_from_dict({"name": "isolated"}, M.fruit)
FAIL = fp.scene_failure(ISOLATED, M, "paper")
FRICTION = M.friction.model
ROLLS = np.linspace(0, math.pi, 3, endpoint=False)


def _both(sampling, u, run):
    new = sampling.robust_map(u, run)
    old = sampling.robust_map(u, dataclasses.replace(run, batched=False))
    return new, old


def _assert_same(new, old):
    assert new.need.shape == old.need.shape and new.rejected == old.rejected
    fin = np.isfinite(old.need)
    np.testing.assert_array_equal(np.isfinite(new.need), fin)
    assert fin.any()
    np.testing.assert_allclose(new.need[fin], old.need[fin], rtol=1e-9)
    hi = old.squeeze_range[1]
    for squeeze in (0.3 * hi, hi):
        np.testing.assert_allclose(new.p_success(squeeze)[0], old.p_success(squeeze)[0], atol=1e-9)
    _assert_same_dict(new.recommend(), old.recommend())


def _assert_same_dict(a: dict, b: dict):
    assert a.keys() == b.keys()
    for k, x in a.items():
        y = b[k]
        if isinstance(x, float) and isinstance(y, float):
            assert x == y or math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12), (k, x, y)
        else:
            assert x == y, (k, x, y)


def test_batched_equals_per_sample_on_an_isolated_fruit_with_every_spread():
    qm = fg.quality_map(M.fruit.sites(1, 2), FRICTION, FAIL.tasks, 20.0, [0.0, 1.2], ROLLS)
    u = un.Uncertainty(friction_cv=0.15, stem_radius_cv=0.1, strength_cv=0.2, fruit_size_cv=0.1)
    sampling = un.crop_sampling(M, ISOLATED, qm)
    new, old = _both(sampling, u, un.MonteCarlo(6, seed=5))
    _assert_same(new, old)
    # the sizes differ per sample, so the whole map did not take robust_quality_map's path
    assert len(np.unique(u.draw((1, 0, 1), 6, 5)["size"])) == 6
    # a few candidates (as plan_in_scene asks), in an order of its own
    few = np.array([[2, 1, 0], [0, 0, 2], [1, 1, 1]])
    new, old = _both(sampling, u, un.MonteCarlo(6, seed=6, candidates=few))
    _assert_same(new, old)
    np.testing.assert_array_equal(new.candidates, few)


def test_batched_equals_per_sample_with_distinct_friction_matrices():
    """Bootstrap-like samples: full matrices M (different pyramids, maybe edge structures)."""
    qm = fg.quality_map(M.fruit.sites(1, 2), FRICTION, FAIL.tasks, 20.0, [0.0, 1.2], ROLLS)
    base = np.array([FRICTION.mxx, FRICTION.mxy, FRICTION.myy])
    rows = base * np.array([[1.0, 1.0, 1.0], [1.2, 0.0, 0.9], [0.8, 2.0, 1.1], [1.0, -1.0, 0.7]])
    u = un.Uncertainty(strength_cv=0.1, friction_samples=rows)
    new, old = _both(un.crop_sampling(M, ISOLATED, qm), u, un.MonteCarlo(8, seed=1))
    _assert_same(new, old)


def test_batched_equals_per_sample_on_a_truss_and_a_flat_grasp_set(monkeypatch):
    """A truss (peduncle and fruit sites, weight in the tasks) and a site whose contacts are in
    line with O: its moments span a plane, the ray shooting gives NaN, the engine decides."""
    scene = sc.load_scene("truss_harvest", M.fruit)
    mt = models.crop_models(crops.validate_parameters({"max_bend_deg": 60, "max_twist_deg": 90}))
    failure = fp.scene_failure(scene, mt, "paper")
    sites, _, _ = fp.truss_sites(scene, 1, 2, [0.0, 1.0])
    qm = fg.quality_map(sites, FRICTION, failure.tasks, 20.0, [0.0], [0.0, 1.5])
    u = un.Uncertainty(friction_cv=0.1, strength_cv=0.1, fruit_size_cv=0.1)
    new, old = _both(un.crop_sampling(mt, scene, qm), u, un.MonteCarlo(6, seed=2))
    _assert_same(new, old)

    flat = GraspSite("stem", 0.0, np.array([[1e-3, 0, 0], [-1e-3, 0, 0]]), np.zeros(3), np.eye(3))
    both = [flat, M.fruit.sites(1, 1)[0]]
    # twist (about z) and tilt (about y) are in the flat site's plane of moments (normal to x)
    tasks = {"twist": np.array([0, 0, 0, 0, 0, 2e-3]), "tilt": np.array([0, 0, 0, 0, 2e-3, 0])}
    qm = fg.quality_map(both, FRICTION, tasks, 20.0, [0.0, 0.7], ROLLS)
    assert np.isfinite(qm.normal_force_needed[0]).all(axis=(0, 1)).any()  # it reaches a task
    run = un.MonteCarlo(5, seed=3, candidates=np.argwhere(np.ones(qm.Q.shape, bool)))
    run = dataclasses.replace(run, squeeze_range=(0.0, 20.0))
    args = (qm, lambda size: both, lambda r, s, z: {k: v * s for k, v in tasks.items()})
    u = un.Uncertainty(friction_cv=0.1, strength_cv=0.1)
    nominal = (FRICTION.mxx, FRICTION.mxy, FRICTION.myy)
    calls = []
    engine = un.max_wrench_batch
    monkeypatch.setattr(un, "max_wrench_batch", lambda *a, **k: calls.append(1) or engine(*a, **k))
    new = un.robust_map(*args, u, nominal, run)
    assert calls  # the flat site's sets went to the engine
    old = un.robust_map(*args, u, nominal, dataclasses.replace(run, batched=False))
    _assert_same(new, old)


def test_soft_fingers_are_refused_by_the_batched_path_and_kept_by_the_one_taken():
    opts = MapOptions(torsion=0.003)
    assert un.batchable(opts) == "soft fingers (torsion = 0.003 m)"
    assert un.batchable(MapOptions(max_total_normal_force=5.0)) is not None
    assert un.batchable(MapOptions(components="all")) is not None
    assert un.batchable(MapOptions()) is None
    sites = M.fruit.sites(1, 1)
    soft = fg.quality_map(sites, FRICTION, FAIL.tasks, 20.0, [0.0, 1.2], ROLLS, opts)
    hard = fg.quality_map(sites, FRICTION, FAIL.tasks, 20.0, [0.0, 1.2], ROLLS)
    need_soft = soft.normal_force_needed.reshape(-1, len(soft.task_names))
    need_hard = hard.normal_force_needed.reshape(-1, len(hard.task_names))
    fin = np.isfinite(need_soft)
    assert not np.allclose(need_soft[fin], need_hard[fin], rtol=1e-3)  # torsion matters here
    nominal = (FRICTION.mxx, FRICTION.mxy, FRICTION.myy)
    for cand in (None, np.array([[0, 1, 2], [1, 0, 1]])):  # the whole map, and a few
        run = un.MonteCarlo(2, candidates=cand, squeeze_range=(0.0, 20.0))
        rm = un.robust_map(
            soft, lambda z: sites, lambda r, s, z: FAIL.tasks, un.Uncertainty(), nominal, run
        )
        expect = (
            need_soft if cand is None else need_soft[np.ravel_multi_index(cand.T, soft.Q.shape)]
        )
        for n in range(2):  # no spread: each sample is the nominal soft-finger map
            np.testing.assert_array_equal(np.isfinite(rm.need[n]), np.isfinite(expect))
            f = np.isfinite(expect)
            np.testing.assert_allclose(rm.need[n][f], expect[f], rtol=1e-9)
    draws = un.Uncertainty().draw(np.array(nominal), 2, 0)
    with pytest.raises(ValueError, match="soft fingers"):
        un._need_batched(soft, np.array([[0, 0, 0]]), lambda z: sites, [FAIL.tasks] * 2, draws)


def test_robust_quality_map_keeps_soft_finger_torsion():
    opts = MapOptions(torsion=0.003)
    sites = M.fruit.sites(1, 1)
    soft = fg.quality_map(sites, FRICTION, FAIL.tasks, 20.0, [0.0, 1.2], ROLLS, opts)
    rq = robust_quality_map(soft, FRICTION, MapSamples(n=2))
    np.testing.assert_allclose(rq.Q[0], soft.Q, rtol=1e-9)
    np.testing.assert_allclose(rq.Q[1], soft.Q, rtol=1e-9)


@pytest.mark.slow
def test_a_real_crop_row_plans_the_same_batched_and_per_sample():
    """tomato_truss_robotiq: a truss with neighbours, a Robotiq hand, every default spread."""
    rows = {r.name: r for r in crops.read_crop_table()}
    m = models.crop_models(rows["tomato_truss_robotiq"].validate())
    new = plan_in_scene(m, m.params.scene)
    old = plan_in_scene(m, m.params.scene, batched=False)
    _assert_same(new.robust, old.robust)
    _assert_same_dict(new.recommendation, old.recommendation)
    _assert_same_dict(new.results(), old.results())


def test_recommend_does_not_pick_between_mirror_grasps_by_round_off():
    """Two candidates whose needs differ by round-off tie; the first in candidate order wins."""
    rng = np.random.default_rng(0)
    base = rng.uniform(1.0, 4.0, (30, 1, 1))
    cand = np.array([[0, 0, 0], [0, 0, 1]])
    for eps in (1e-15, -1e-15):
        need = np.concatenate([base, base * (1 + eps)], axis=1)
        rm = un.RobustMap(cand, ("twist",), need, 5.0, (0.0, 5.0), 0)
        assert rm.recommend()["index"] == (0, 0, 0)
    # a real difference still decides: the second needs 1 % less, so its median ratio is larger
    rm = un.RobustMap(
        cand, ("twist",), np.concatenate([base, base * 0.99], axis=1), 5.0, (0, 5.0), 0
    )
    assert rm.recommend()["index"] == (0, 0, 1)


def test_batched_equals_per_sample_with_bootstrap_rows_times_a_factor():
    """Bootstrap rows times a friction_cv factor: the batched path builds one pyramid per row and
    scales it per sample; the per-sample path builds each sample's pyramid from its own M."""
    qm = fg.quality_map(M.fruit.sites(1, 2), FRICTION, FAIL.tasks, 20.0, [0.0, 1.2], ROLLS)
    base = np.array([FRICTION.mxx, FRICTION.mxy, FRICTION.myy])
    rows = base * np.array([[1.0, 1.0, 1.0], [1.2, 0.0, 0.9], [0.8, 2.0, 1.1]])
    u = un.Uncertainty(friction_cv=0.2, strength_cv=0.1, fruit_size_cv=0.1, friction_samples=rows)
    assert np.unique(u.draw(base, 8, 4)["friction_factor"]).size == 8  # every sample scaled
    new, old = _both(un.crop_sampling(M, ISOLATED, qm), u, un.MonteCarlo(8, seed=4))
    _assert_same(new, old)
