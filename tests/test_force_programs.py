"""force_programs: the programs of many grasps at once equal force_program's, one by one."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_factories import crs_world_jacobian

import fracgrasp as fg
from fracgrasp.grasping.grasp import Contact, Grasp, antipodal_grasp, grasp_matrices, grasp_matrix
from fracgrasp.grasping.quality import force_program, force_programs

TOMATO = fg.AnisotropicFriction(0.1749, 0.0272, 0.3322)


def _mixed_grasps() -> list:
    """Grasps of every kind one map or a planner hands the engine, interleaved: equal pyramids
    with different limit values, a budget, a frictionless and an elliptic contact, soft fingers,
    actuator limits, other sides."""
    rng = np.random.default_rng(7)
    out = []
    for k in range(24):
        kind = k % 8
        r = 0.005 + 0.02 * rng.random()
        roll = rng.uniform(0, 2 * np.pi)
        center = rng.normal(0, 0.01, 3)
        kw: dict = {"roll_rad": roll, "center": center, "n_sides": 15}
        if kind == 0:
            kw["max_normal_force"] = 10.0
        elif kind == 1:
            kw["max_normal_force"] = rng.uniform(2, 12, 2)
        elif kind == 2:
            kw.update(max_normal_force=8.0, max_total_normal_force=12.0)
        elif kind == 3:
            kw.update(max_total_normal_force=12.0)
        elif kind == 4:
            kw.update(max_normal_force=10.0, n_sides=7)
        elif kind == 5:
            kw.update(max_normal_force=10.0, jacobian=crs_world_jacobian(), actuator_limits=[2.0])
        friction = {6: 0.0, 7: fg.EllipticFriction(0.4, 0.2)}.get(kind, TOMATO)
        if kind == 6:
            kw["max_normal_force"] = 5.0
        g = antipodal_grasp(r, friction, **kw)
        if kind == 7:  # one soft finger: 4 columns for it
            soft = Contact(
                *(getattr(g.contacts[0], a) for a in ("position", "normal", "tangent")),
                friction,
                0.003,
            )
            g = Grasp((soft, g.contacts[1]), max_normal_force=6.0, n_sides=15)
        out.append(g)
    return out


def test_force_programs_equal_force_program_one_by_one():
    grasps = _mixed_grasps()
    progs = force_programs(grasps)
    assert len(progs) == len(grasps)
    for g, p in zip(grasps, progs, strict=True):
        ref = force_program(g)
        assert p.W.shape == ref.W.shape
        # the same products summed by a stacked matmul: equal to round-off of |W| ~ 0.03
        np.testing.assert_allclose(p.W, ref.W, rtol=0, atol=1e-15 * max(1.0, np.abs(ref.W).max()))
        for name in ("to_local", "normal", "A_ub", "b_ub"):
            np.testing.assert_array_equal(getattr(p, name), getattr(ref, name), err_msg=name)
        assert p.limit_names == ref.limit_names
        assert p.pyramid == ref.pyramid


def test_force_programs_share_read_only_rows_within_a_group():
    """Placements of one canonical grasp share one set of coordinates and limit rows, which no
    caller can then change under another's feet."""
    grasps = [antipodal_grasp(0.01, TOMATO, roll_rad=a, max_normal_force=10.0) for a in (0, 1, 2)]
    progs = force_programs(grasps)
    assert progs[0].A_ub is progs[2].A_ub and progs[0].to_local is progs[1].to_local
    with pytest.raises(ValueError, match="read-only"):
        progs[1].A_ub[0, 0] = 2.0
    # the W differ (each grasp's own placement) and belong to each grasp
    assert not np.allclose(progs[0].W, progs[1].W)
    np.testing.assert_allclose(progs[1].W, force_program(grasps[1]).W, rtol=0, atol=1e-15)


def test_max_wrench_batch_unchanged_by_how_programs_are_built():
    """The engine on grasps whose programs come in groups equals max_wrench one LP at a time."""
    rng = np.random.default_rng(3)
    grasps = [
        antipodal_grasp(
            0.004,
            TOMATO,
            roll_rad=rng.uniform(0, 6),
            center=rng.normal(0, 0.002, 3),
            max_normal_force=rng.uniform(5, 10, 2),
        )
        for _ in range(6)
    ]
    dirs = np.array([[0, 0, 0, 0, 0, 1.0], [0, 0, 0, 1.0, 0.5, 0], [0, 0, 0, 0.3, -1.0, 0.2]])
    res = fg.max_wrench_batch(grasps, (np.eye(3)[None], np.zeros((1, 3))), dirs, "moment")
    ref = [[fg.max_wrench(g, d, "moment").value for d in dirs] for g in grasps]
    np.testing.assert_allclose(res.values[:, 0], ref, rtol=1e-9, atol=1e-12)


def test_grasp_matrices_equal_grasp_matrix_one_by_one():
    """Stacked, with and without a soft finger in the list (its extra column)."""
    grasps = _mixed_grasps()
    point = [g for g in grasps if not g.soft]
    for group in (point, [g for g in grasps if g.soft]):
        stacked = grasp_matrices(group)
        for g, G in zip(group, stacked, strict=True):
            np.testing.assert_allclose(G, grasp_matrix(g), rtol=0, atol=1e-16)
    # G f is the wrench at O of the contact forces: check one column against the cross product
    g, G = point[1], grasp_matrices(point[:2])[1]
    c = g.contacts[1]
    np.testing.assert_allclose(G[3:, 3:6] @ [0, 0, 1.0], np.cross(c.position, c.normal), atol=1e-16)
