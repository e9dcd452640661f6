"""The batch engine's projected sets and placed directions: the shortcuts for maps whose grasps
are each one set (rotations about O) give what the general path gives, and the maps' values are
one HiGHS LP per candidate."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import fracgrasp as fg
from fracgrasp.grasping import engine
from fracgrasp.grasping.engine import max_wrench_batch
from fracgrasp.grasping.grasp import antipodal_grasp

TOMATO = fg.AnisotropicFriction(0.1749, 0.0272, 0.3322)
MOMENTS, FORCES = [3, 4, 5], [0, 1, 2]


def _unique_rows(key):
    """``(keys, inverse, first)`` of np.unique over the rows, the reference _set_keys claims."""
    keys, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return keys, inverse.reshape(-1), first


@pytest.mark.parametrize("translations", ["none", "per grasp", "random", "repeated"])
@pytest.mark.parametrize("rows", [MOMENTS, FORCES])
def test_set_keys_equal_np_unique_of_the_grasp_and_translation(translations, rows):
    rng = np.random.default_rng(5)
    G, N = 7, 6
    gidx = np.repeat(np.arange(G), N)
    t_c = {
        "none": np.zeros((G * N, 3)),
        "per grasp": np.repeat(rng.normal(size=(G, 3)), N, axis=0),
        "random": rng.normal(size=(G * N, 3)),
        "repeated": rng.normal(size=(3, 3))[rng.integers(0, 3, G * N)],
    }[translations]
    key = np.column_stack([gidx, np.round(t_c, 12)]) if rows == MOMENTS else gidx[:, None] * 1.0
    for got, ref in zip(engine._set_keys(t_c, rows, gidx), _unique_rows(key), strict=True):
        np.testing.assert_array_equal(got, ref)


def test_placement_of_rotations_about_o_and_broadcast_operands():
    """t_c = R^T t per placement: zero for rotations about O, and from broadcast rotations (the
    same azimuths for every grasp) as its definition."""
    R = np.broadcast_to(Rotation.random(5, random_state=2).as_matrix(), (3, 5, 3, 3))
    gidx, t_c = engine._placement(R, np.zeros((3, 5, 3)))
    np.testing.assert_array_equal(gidx, np.repeat(np.arange(3), 5))
    np.testing.assert_array_equal(t_c, 0.0)
    t = np.random.default_rng(2).normal(size=(3, 5, 3))
    _, t_c = engine._placement(R, t)
    np.testing.assert_allclose(t_c, np.einsum("gnij,gni->gnj", R, t).reshape(-1, 3), atol=1e-15)


@pytest.mark.parametrize("rows", [MOMENTS, FORCES, list(range(6))])
def test_placed_directions_from_broadcast_operands_equal_the_full_product(rows):
    rng = np.random.default_rng(4)
    G, N, n_t = 4, 5, 3
    R = np.broadcast_to(Rotation.random(N, random_state=4).as_matrix(), (G, N, 3, 3))
    t = rng.normal(size=(G, N, 3)) * 0.01
    D = np.broadcast_to(rng.normal(size=(n_t, 6)), (G, N, n_t, 6))
    metric = np.linspace(1.0, 2.0, len(rows))
    got = engine._placed_directions(R, t, D, rows, metric)
    ref = engine._placed_directions(*(np.array(x) for x in (R, t, D)), rows, metric)
    assert got.shape == (G, N, n_t, len(rows))
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-15 * np.abs(ref).max())
    # R^T d against its definition, one placement
    d = D[1, 2, 0]
    m = d[3:] - np.cross(t[1, 2], d[:3])
    full = np.concatenate([R[1, 2].T @ d[:3], R[1, 2].T @ m])
    expect = full * metric if len(rows) == 6 else R[1, 2].T @ d[rows] * metric
    np.testing.assert_allclose(got[1, 2, 0], expect, rtol=1e-14, atol=1e-16)


def _ring_map(n_grasps: int = 4, n_az: int = 5):
    """Canonical two-finger grasps (radii, rolls, limits) turned about O's z: each grasp is one
    projected set of the moment rows, as in a quality map's azimuths."""
    rng = np.random.default_rng(9)
    grasps = [
        antipodal_grasp(
            0.004 + 0.004 * rng.random(),
            TOMATO,
            center=(0.0, 0.0, 0.002 * (k + 1)),
            roll_rad=rng.uniform(0, np.pi),
            max_normal_force=rng.uniform(5, 12, 2),
        )
        for k in range(n_grasps)
    ]
    R = Rotation.from_euler(
        "z", np.linspace(0, 2 * np.pi, n_az, endpoint=False)[:, None]
    ).as_matrix()
    return grasps, np.broadcast_to(R, (n_grasps, n_az, 3, 3)), np.zeros((n_grasps, n_az, 3))


def test_a_map_of_rotations_about_o_equals_one_highs_lp_per_candidate():
    """The support functions on whole grasps as sets (no slots to fill) and the simplex, on
    the same map, against HiGHS one candidate and direction at a time."""
    grasps, R, t = _ring_map()
    D = np.array([[0, 0, 0, 1.0, 0, 0], [0, 0, 0, 0, 0, 1.0], [0, 0, 0, 1.0, 0.4, 1.0]])
    ref = np.array(
        [
            [
                [fg.max_wrench(g.moved(R[i, j], t[i, j]), d, "moment").value for d in D]
                for j in range(R.shape[1])
            ]
            for i, g in enumerate(grasps)
        ]
    )
    for method in ("support", "simplex"):
        res = max_wrench_batch(grasps, (R, t), D, "moment", method=method)
        np.testing.assert_allclose(res.values, ref, rtol=1e-9, atol=1e-12, err_msg=method)


def test_a_ring_map_without_and_with_a_translated_placement_agree():
    """Each grasp one set (the directions need no slots) and, with a translated placement added
    to every grasp, two sets of unequal counts (slots filled): the azimuths' values agree."""
    grasps, R, t = _ring_map(3, 4)
    D = np.array([[0, 0, 0, 0.2, 1.0, 0.0], [0, 0, 0, 0, 0, 1.0]])
    whole = max_wrench_batch(grasps, (R, t), D, "moment", method="support").values
    R2 = np.concatenate([R, np.broadcast_to(np.eye(3), (3, 1, 3, 3))], axis=1)
    t2 = np.concatenate([t, np.broadcast_to([0.001, 0.0, 0.0], (3, 1, 3))], axis=1)
    more = max_wrench_batch(grasps, (R2, t2), D, "moment", method="support").values
    np.testing.assert_allclose(more[:, :4], whole, rtol=1e-13, atol=0)
    moved = [g.moved(np.eye(3), [0.001, 0.0, 0.0]) for g in grasps]  # the added placement
    alone = max_wrench_batch(moved, (np.eye(3)[None], np.zeros((1, 3))), D, "moment").values
    np.testing.assert_allclose(more[:, 4], alone[:, 0], rtol=1e-9, atol=1e-12)


def test_unique_rows_equal_np_unique_with_repeats_and_signed_zeros():
    """The distinct LPs of a ring map's sets (set, direction) and the sets themselves: what
    np.unique over the rows gives, -0.0 and 0.0 the same row."""
    rng = np.random.default_rng(8)
    for n, c in ((1, 1), (7, 2), (300, 4)):
        key = rng.integers(-1, 2, (n, c)) * 0.5
        key[rng.random((n, c)) < 0.2] = -0.0
        for got, ref in zip(engine._unique_rows(key), _unique_rows(key), strict=True):
            np.testing.assert_array_equal(got, ref)
