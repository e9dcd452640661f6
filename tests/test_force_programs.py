"""force_programs and program_stack: the programs of many grasps at once equal force_program's,
one by one; the grasp's cached elliptic flag."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from grasp_factories import crs_world_jacobian
from scipy.spatial.transform import Rotation

import fracgrasp as fg
from fracgrasp.grasping.ellipse_bounds import has_elliptic
from fracgrasp.grasping.grasp import (
    Contact,
    Grasp,
    antipodal_grasp,
    grasp_matrices,
    grasp_matrix,
    pyramid_keys,
)
from fracgrasp.grasping.quality import force_program, force_programs, program_stack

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
    """Stacked, with and without a soft finger in the list (its extra column); with ``exact``,
    grasp_matrix's own products, to the bit."""
    grasps = _mixed_grasps()
    point = [g for g in grasps if not g.soft]
    for group in (point, [g for g in grasps if g.soft]):
        stacked, exact = grasp_matrices(group), grasp_matrices(group, exact=True)
        for g, G, Gx in zip(group, stacked, exact, strict=True):
            np.testing.assert_allclose(G, grasp_matrix(g), rtol=0, atol=1e-16)
            np.testing.assert_array_equal(Gx, grasp_matrix(g))
    # G f is the wrench at O of the contact forces: check one column against the cross product
    g, G = point[1], grasp_matrices(point[:2])[1]
    c = g.contacts[1]
    np.testing.assert_allclose(G[3:, 3:6] @ [0, 0, 1.0], np.cross(c.position, c.normal), atol=1e-16)


def _one_shape_grasps() -> list:
    """Grasps whose programs have one shape (two contacts, 15 sides, a normal limit each) but
    come in several groups of equal pyramids, interleaved, and alone: Tomato (different limit
    values), frictionless, elliptic, one Steel-like grasp of its own."""
    rng = np.random.default_rng(11)
    frictions = [TOMATO, 0.0, fg.EllipticFriction(0.4, 0.2), TOMATO, 0.35]
    out = []
    for k in range(13):
        friction = frictions[k % 4] if k < 12 else frictions[4]
        out.append(
            antipodal_grasp(
                0.004 + 0.02 * rng.random(),
                friction,
                roll_rad=rng.uniform(0, 2 * np.pi),
                center=rng.normal(0, 0.01, 3),
                axis=rng.normal(size=3),
                max_normal_force=rng.uniform(2, 12, 2),
            )
        )
    return out


def _actuated(grasps: list) -> list:
    """The grasps on the CRS fingers (J of §V.A), every third turned with the hand (J's rows
    too), every fourth with a transmission, the two motors' limits finite on one side or both
    (three rows either way): groups of one shape."""
    rot = Rotation.from_rotvec([0.2, 0.5, -0.3]).as_matrix()
    patterns = ([[-2.0, 2.0], [-np.inf, 3.0]], [[-np.inf, 2.5], [-1.0, 3.0]])
    out = []
    for i, g in enumerate(grasps):
        kw: dict = {"jacobian": crs_world_jacobian(), "actuator_limits": patterns[i % 2]}
        if i % 4 == 3:  # two motors coupled (the printed T has one: other limit rows)
            kw["transmission"] = np.array([[1.0, 0.3], [0.0, 1.0]])
        a = g.with_limits(**kw)
        out.append(a.moved(rot, [0.0, 0.01, 0.0]) if i % 3 == 0 else a)
    return out


@pytest.mark.parametrize("kind", ["groups", "budget", "actuators"])
def test_program_stack_entries_equal_force_program_one_by_one(kind):
    """Entry g of every stacked array is grasp g's program: W to round-off of |W| (and bitwise
    force_programs' W, the same products), the limit rows to round-off (exactly where they are
    copies), the rest exactly; the grasp matrices too."""
    grasps = _one_shape_grasps()
    if kind == "budget":  # a total-force row after the normal rows
        grasps = [g.with_limits(max_total_normal_force=9.0 + i) for i, g in enumerate(grasps)]
    elif kind == "actuators":  # each grasp's own rows, stacked by groups of one pattern
        grasps = _actuated(grasps)
    stack = program_stack(grasps)
    progs = force_programs(grasps)
    n = len(grasps)
    assert stack.W.shape[0] == stack.b_ub.shape[0] == n and stack.bounded
    for g, (grasp, prog) in enumerate(zip(grasps, progs, strict=True)):
        ref = force_program(grasp)
        np.testing.assert_allclose(
            stack.W[g], ref.W, rtol=0, atol=1e-15 * max(1.0, np.abs(ref.W).max())
        )
        np.testing.assert_array_equal(stack.W[g], prog.W)
        for name in ("normal", "b_ub"):
            np.testing.assert_array_equal(getattr(stack, name)[g], getattr(ref, name), name)
        scale = max(1.0, np.abs(ref.A_ub).max())
        np.testing.assert_allclose(stack.A_ub[g], ref.A_ub, rtol=0, atol=1e-15 * scale)
        np.testing.assert_allclose(stack.G[g], grasp_matrix(grasp), rtol=0, atol=1e-16)
    assert stack.keys == pyramid_keys(grasps)
    idx = [3, 0, n - 1]
    part = stack.take(idx)
    np.testing.assert_array_equal(part.W, stack.W[idx])
    np.testing.assert_array_equal(part.b_ub, stack.b_ub[idx])
    assert part.keys == [stack.keys[g] for g in idx]


def test_program_stack_refuses_programs_of_two_shapes():
    grasps = [antipodal_grasp(0.01, TOMATO, max_normal_force=5.0, n_sides=s) for s in (15, 15, 7)]
    with pytest.raises(ValueError, match="same contacts count, sides and kinds of limits"):
        program_stack(grasps)
    with pytest.raises(ValueError, match="same contacts count"):  # a budget beside none
        program_stack([grasps[0], grasps[1].with_limits(max_total_normal_force=8.0)])


def test_the_elliptic_flag_says_whether_a_contact_has_elliptic_friction():
    """Grasp.elliptic (set when the grasp is made) against the contacts' friction models, on
    grasps that have an elliptic contact, two, or none, and through moved/with_limits/replace."""
    ell = fg.EllipticFriction(0.5, 0.3, 0.4)
    plain = antipodal_grasp(0.01, TOMATO, max_normal_force=5.0)
    both = antipodal_grasp(0.01, ell, max_normal_force=5.0)
    one = Grasp((plain.contacts[0], both.contacts[1]), max_normal_force=5.0)
    rot = Rotation.from_rotvec([0.3, -0.2, 1.0]).as_matrix()
    grasps = [plain, both, one, one.moved(rot, [0.01, 0, 0]), plain.with_limits(n_sides=8)]
    grasps.append(replace(plain, contacts=(plain.contacts[1], both.contacts[0])))
    expected = [False, True, True, True, False, True]
    assert [g.elliptic for g in grasps] == expected
    assert [has_elliptic(g) for g in grasps] == expected
    assert expected == [
        any(isinstance(c.friction, fg.EllipticFriction) for c in g.contacts) for g in grasps
    ]


def test_max_wrench_batch_of_actuated_grasps_in_groups_equals_max_wrench():
    """Actuated grasps whose limit rows program_stack stacks by groups: the engine's values
    are one HiGHS LP at a time."""
    grasps = _actuated(_one_shape_grasps())[:8]
    dirs = np.array([[0, 0, 0, 0, 0, 1.0], [0, 0, 0, 1.0, 0.5, 0], [0, 0, 0, 0.3, -1.0, 0.2]])
    res = fg.max_wrench_batch(grasps, (np.eye(3)[None], np.zeros((1, 3))), dirs, "moment")
    ref = [[fg.max_wrench(g, d, "moment").value for d in dirs] for g in grasps]
    assert res.method == "simplex+ellipse-bounds"  # two are elliptic: values of their pyramids
    np.testing.assert_allclose(res.values[:, 0], ref, rtol=1e-9, atol=1e-12)
