"""The memos of :func:`fracgrasp.scene.uncertainty.crop_sampling` (sites per fruit size, tasks per
draw) and the one-comparison fruit match of :func:`fracgrasp.scene.failure_point.scaled_truss_sites`.

A repeated call gives an equal but independent answer (the caller may change it), equal to a
fresh sampler's; another input gives another answer.
"""

import numpy as np
import pytest

import fracgrasp as fg
from fracgrasp.crop import models
from fracgrasp.crop import table as crops
from fracgrasp.grasping.planner import GraspSite
from fracgrasp.scene import failure_point as fp
from fracgrasp.scene import plant as sc
from fracgrasp.scene import uncertainty as un

MT = models.crop_models(crops.validate_parameters({"max_bend_deg": 60, "max_twist_deg": 90}))
TRUSS = sc.load_scene("truss_harvest", MT.fruit)
FAILURE = fp.scene_failure(TRUSS, MT, "paper")
SITES, _, _ = fp.truss_sites(TRUSS, 1, 2, [0.0, 1.0])
QMAP = fg.quality_map(SITES, MT.friction.model, FAILURE.tasks, 20.0, [0.0], [0.0, 1.5])


def _fruit_of(site, scene):
    """The reference match: the one fruit whose centre np.allclose finds at the site's centre."""
    fruits = scene.shapes_with(("target_fruit", "truss_fruit"))
    on = [f for f in fruits if np.allclose(f.center - scene.origin, site.center, atol=1e-12)]
    assert len(on) == 1
    return on[0]


def test_truss_sites_follow_their_fruit_and_repeat_independently():
    sampling = un.crop_sampling(MT, TRUSS, QMAP)
    a = sampling.sites(1.1)
    scaled = sc.scaled_fruits(TRUSS, 1.1)
    moved = {s.name: s for s in scaled.shapes}
    assert any(s.part == "body" for s in SITES) and any(s.part != "body" for s in SITES)
    for old, new in zip(SITES, a, strict=True):
        if old.part != "body":
            assert new is old
            continue
        fruit = _fruit_of(old, TRUSS)
        k = moved[fruit.name].size[0] / fruit.size[0]
        assert k == pytest.approx(1.1, rel=1e-12)  # scaled_fruits scales every fruit alike
        np.testing.assert_allclose(new.contacts, old.contacts * 1.1, rtol=1e-12)
        np.testing.assert_allclose(new.center, moved[fruit.name].center - scaled.origin, atol=1e-15)
    b = sampling.sites(1.1)
    assert b is not a
    a.clear()  # a caller changing its list leaves the memo's
    fresh = un.crop_sampling(MT, TRUSS, QMAP).sites(1.1)
    assert len(b) == len(sampling.sites(1.1)) == len(fresh) == len(SITES)
    for x, y in zip(b, fresh, strict=True):
        np.testing.assert_array_equal(x.contacts, y.contacts)
        np.testing.assert_array_equal(x.center, y.center)
    c = sampling.sites(0.9)
    body = [i for i, s in enumerate(SITES) if s.part == "body"]
    for i in body:
        np.testing.assert_allclose(c[i].contacts, SITES[i].contacts * 0.9, rtol=1e-12)
        assert not np.allclose(c[i].contacts, b[i].contacts)


def test_a_site_on_no_fruit_is_still_refused():
    stray = GraspSite("body", 0.0, SITES[-1].contacts, np.array([5.0, 5.0, 5.0]), np.eye(3))
    with pytest.raises(ValueError, match="on no single fruit"):
        fp.scaled_truss_sites([stray], TRUSS, sc.scaled_fruits(TRUSS, 1.1))


def test_tasks_repeat_independently_and_follow_the_draw():
    sampling = un.crop_sampling(MT, TRUSS, QMAP)
    a = sampling.tasks(1.0, 1.0, 1.0)
    assert a and set(a) <= set(QMAP.task_names)
    b = sampling.tasks(1.0, 1.0, 1.0)
    assert b is not a and set(b) == set(a)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])
        a[name][:] = np.nan  # a caller changing its arrays leaves the memo's
    c = sampling.tasks(1.0, 1.0, 1.0)
    fresh = un.crop_sampling(MT, TRUSS, QMAP).tasks(1.0, 1.0, 1.0)
    for name in b:
        np.testing.assert_array_equal(c[name], b[name])
        np.testing.assert_array_equal(fresh[name], b[name])
    # the nominal draw's tasks are the map's (scene_failure's, the same row and scene)
    for name in b:
        np.testing.assert_allclose(b[name], FAILURE.tasks[name], rtol=1e-12, atol=1e-15)
    # a weaker peduncle fails under smaller loads: the pure moments scale with the strength
    weak = sampling.tasks(1.0, 0.9, 1.0)
    assert weak is not None
    for name in set(weak) & set(b):
        assert not np.allclose(weak[name], b[name])
