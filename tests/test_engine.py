"""The batch engine (issue 11): every method equals one HiGHS LP per placement and direction."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from grasp_factories import crs_transmission, crs_world_jacobian, cylinder_grasp
from scipy.spatial.transform import Rotation

import fracgrasp as fg
from fracgrasp.grasping.engine import max_wrench_batch, support_reach
from fracgrasp.grasping.simplex import simplex_reach
from fracgrasp.grasping.wrench_space import Polytope, minkowski_vertices

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from bench_engine import sphere_grasp  # noqa: E402
from bench_socp_status import random_contact  # noqa: E402


def _grasp(seed: int, n_c: int, limits: str) -> fg.Grasp:
    rng = np.random.default_rng(seed)
    contacts = [random_contact(rng, "cylinder", 0.02, rng.uniform(0.2, 1.0)) for _ in range(n_c)]
    kw = dict(max_normal_force=rng.uniform(5, 15, n_c), n_sides=int(rng.integers(5, 16)))
    if limits == "budget":
        kw["max_total_normal_force"] = 15.0
    if limits == "crs":  # the paper's CRS fingers: J of §V.A, one motor through T
        contacts, kw["max_normal_force"] = contacts[:2], 10.0
        kw.update(jacobian=crs_world_jacobian(), actuator_limits=[2.0, 3.0])
    return fg.Grasp(contacts, **kw)


def _one_lp_each(g, R, t, D, comp):
    return np.array(
        [[fg.max_wrench(g.moved(R[k], t[k]), d, comp).value for d in D] for k in range(len(R))]
    )


@pytest.mark.parametrize(
    "n_c, limits",
    [(2, "normal"), (3, "normal"), (4, "normal"), (6, "normal"), (3, "budget"), (2, "crs")],
)
@pytest.mark.parametrize("comp", ["moment", "force", "all"])
def test_engine_equals_one_highs_lp_per_placement(n_c, limits, comp):
    g = _grasp(10 * n_c + len(limits), n_c, limits)
    rng = np.random.default_rng(n_c)
    R = Rotation.random(4, random_state=n_c).as_matrix()
    t = rng.normal(size=(4, 3)) * 0.02
    W = fg.primitive_wrenches(g)
    D = np.vstack(
        [rng.normal(size=(2, 6)) * [1, 1, 1, 0.03, 0.03, 0.03], (W @ rng.random((W.shape[1], 2))).T]
    )
    ref = _one_lp_each(g, R, t, D, comp)
    for method in ("auto", "simplex"):
        res = max_wrench_batch(g, (R, t), D, comp, method=method)
        assert np.allclose(res.values[0], ref, rtol=1e-9, atol=1e-12), (method, res.method)
    assert fg.fast_max_wrench(g, R, t, D, comp) == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_auto_picks_support_hull_or_simplex_by_the_grasp():
    R, t, D = np.eye(3)[None], np.zeros((1, 3)), [[0, 0, 0, 0, 0, 1.0]]
    # one set, many directions: the support functions' facets serve them all
    many = np.random.default_rng(0).normal(size=(200, 6))
    assert max_wrench_batch(_grasp(1, 3, "normal"), (R, t), many, "moment").method == "support"
    # one set per placement, three directions, six 15-sided contacts: one simplex per LP is cheaper
    Rr = Rotation.random(5, random_state=0).as_matrix()
    tr = np.random.default_rng(1).normal(size=(5, 3)) * 0.02
    three = [[0, 0, 0, 1.0, 0, 0], [0, 0, 0, 0, 1.0, 0], [0, 0, 0, 0, 0, 1.0]]
    assert max_wrench_batch(sphere_grasp(6), (Rr, tr), three, "moment").method == "simplex"
    assert max_wrench_batch(_grasp(1, 2, "normal"), (R, t), D, "all").method == "hull"
    assert max_wrench_batch(_grasp(1, 3, "normal"), (R, t), D, "all").method == "simplex"
    assert max_wrench_batch(_grasp(1, 3, "budget"), (R, t), D, "moment").method == "simplex"
    assert max_wrench_batch(_grasp(1, 2, "crs"), (R, t), D, "moment").method == "simplex"
    with pytest.raises(ValueError, match="normal limits only"):
        max_wrench_batch(_grasp(1, 3, "budget"), (R, t), D, "moment", method="support")
    with pytest.raises(ValueError, match="method"):
        max_wrench_batch(_grasp(1, 3, "normal"), (R, t), D, method="qhull")


def test_support_functions_equal_the_hull_of_the_minkowski_sum():
    """An independent method: Qhull of every sum of vertices (feasible for three contacts)."""
    rng = np.random.default_rng(7)
    pts = [rng.normal(size=(1, 6, 3)) for _ in range(3)]
    poly = Polytope.from_points(
        minkowski_vertices([np.vstack([np.zeros(3), p[0]]) for p in pts], prune_last=False)
    )
    D = rng.normal(size=(50, 3))
    assert support_reach(pts, D[None])[0] == pytest.approx(poly.reach(D), rel=1e-10)


def test_flat_projected_set_is_solved_by_the_simplex_not_guessed():
    """Two fingers on a line through O: their moments span a plane only (nothing about the
    line).  The support method flags it and the simplex gives 0 off the plane, the value on it."""
    g = cylinder_grasp(0.01, 0.5, 10.0, n_sides=8)  # contacts at +-x, O between them
    D = [[0, 0, 0, 1.0, 0, 0], [0, 0, 0, 0, 0, 1.0], [0, 0, 0, 1.0, 0, 1.0]]
    res = max_wrench_batch(g, (np.eye(3)[None], np.zeros((1, 3))), D, "moment")
    ref = [fg.max_wrench(g, d, "moment").value for d in D]
    assert res.values[0, 0] == pytest.approx(ref, abs=1e-12) and ref[0] == 0 and ref[1] > 0


def test_uncertified_lps_go_to_highs_and_still_agree():
    g = _grasp(3, 4, "normal")
    prog = fg.force_program(g)
    rng = np.random.default_rng(3)
    d = rng.normal(size=(20, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    Wr = np.broadcast_to(prog.W[3:], (20,) + prog.W[3:].shape)
    full, n_full = simplex_reach(Wr, prog.A_ub, prog.b_ub, d)
    cut, n_cut = simplex_reach(Wr, prog.A_ub, prog.b_ub, d, max_pivots=2)
    assert n_full == 0 and n_cut > 0
    assert cut == pytest.approx(full, rel=1e-9, abs=1e-12)


def test_crs_with_one_motor_through_t_matches_the_lp():
    """The printed T couples both fingers to one motor (eq. 12); the batch handles that row too."""
    g = cylinder_grasp(
        0.003,
        0.3,
        10.0,
        n_sides=15,
        jacobian=crs_world_jacobian(),
        transmission=crs_transmission(),
        actuator_limits=[1.5],
    )
    R = Rotation.random(3, random_state=1).as_matrix()
    D = np.array([[0, 0, 0, 1.0, 0, 0], [0, 0, 0, 0, 0, 1.0], [0, 0, 0, 1.0, 0, 1.0]])
    res = max_wrench_batch(g, (R, np.zeros((3, 3))), D, "moment")
    assert res.method == "simplex"
    assert np.allclose(
        res.values[0], _one_lp_each(g, R, np.zeros((3, 3)), D, "moment"), rtol=1e-9, atol=1e-12
    )


@pytest.mark.parametrize("n_c", [2, 3])
def test_soft_fingers_need_no_special_case(n_c):
    """Soft fingers (torsion about the normal, issue 9) add generator columns [t, 1, m_n]; the
    engine builds from those columns, so every method still equals the LP."""
    contacts = []
    for k in range(n_c):
        u = np.array([np.cos(2 * np.pi * k / n_c), np.sin(2 * np.pi * k / n_c), 0.0])
        contacts.append(fg.Contact(0.01 * u + [0, 0, 0.004], -u, [0, 0, 1.0], 0.4, torsion=0.002))
    g = fg.Grasp(contacts, max_normal_force=10.0, n_sides=8)
    rng = np.random.default_rng(n_c)
    R, t = Rotation.random(3, random_state=n_c).as_matrix(), rng.normal(size=(3, 3)) * 0.01
    D = rng.normal(size=(3, 6)) * [1, 1, 1, 0.02, 0.02, 0.02]
    for comp in ("moment", "all"):
        ref = _one_lp_each(g, R, t, D, comp)
        for method in ("auto", "simplex"):
            res = max_wrench_batch(g, (R, t), D, comp, method=method)
            assert np.allclose(res.values[0], ref, rtol=1e-9, atol=1e-12), (comp, res.method)


def _soft_pair():
    hard = fg.antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=15)
    contacts = tuple(
        fg.Contact(c.position, c.normal, c.tangent, c.friction, 0.002) for c in hard.contacts
    )
    rng = np.random.default_rng(5)
    R = Rotation.random(2, random_state=7).as_matrix()
    return hard, hard.with_limits(contacts=contacts), R, rng.normal(scale=0.02, size=(2, 3))


def test_auto_sends_soft_fingers_to_the_simplex_and_point_contacts_to_the_support_functions():
    # a soft finger's reachable set in the moment rows is 3-D (many generators per contact), where
    # the support functions enumerate facets from edge pairs: correct, but ~200x slower than the
    # simplex on a soft-finger map (benchmarks/bench_soft_map.py); 'auto' must not pick them
    hard, soft, R, t = _soft_pair()
    D = np.random.default_rng(6).normal(size=(3, 6))
    auto = max_wrench_batch(soft, (R, t), D, "moment")
    assert auto.method == "simplex"
    many = np.random.default_rng(6).normal(size=(20, 6))  # point contacts, many directions a set
    assert max_wrench_batch(hard, (R, t), many, "moment").method == "support"
    # and the soft finger resists the twist about the closing axis that a point pair cannot
    twist_x = max_wrench_batch(
        soft, (np.eye(3)[None], np.zeros((1, 3))), [[0, 0, 0, 1.0, 0, 0]], "moment"
    )
    assert twist_x.values[0, 0, 0] > 0.0
    assert (
        max_wrench_batch(
            hard, (np.eye(3)[None], np.zeros((1, 3))), [[0, 0, 0, 1.0, 0, 0]], "moment"
        ).values[0, 0, 0]
        == 0.0
    )


@pytest.mark.slow
def test_on_soft_fingers_the_simplex_auto_takes_equals_the_support_functions():
    _, soft, R, t = _soft_pair()
    D = np.random.default_rng(6).normal(size=(2, 6))
    auto = max_wrench_batch(soft, (R, t), D, "moment")
    support = max_wrench_batch(soft, (R, t), D, "moment", method="support")
    np.testing.assert_allclose(auto.values, support.values, rtol=1e-9, atol=1e-12)


def test_edge_structure_cached_from_one_grasp_serves_another_with_the_same_pyramids():
    # the cache keys the edges by pyramids and torsions only: a grasp elsewhere on the body (other
    # contact positions, same friction) must get the answers a fresh computation gives
    from fracgrasp.grasping import engine

    f = fg.load_friction_table()["tomato"]
    a = fg.antipodal_grasp(0.01, f, max_normal_force=10.0, n_sides=15)
    b = fg.antipodal_grasp(
        0.004, f, center=(0.0, 0.0, 0.03), axis=(0.6, 0.8, 0.0), max_normal_force=10.0, n_sides=15
    )
    R = Rotation.random(5, random_state=3).as_matrix()
    t = np.random.default_rng(2).normal(scale=0.02, size=(5, 3))
    D = np.random.default_rng(4).normal(size=(3, 6))
    engine._EDGES.clear()  # the support functions, as 'auto' may choose the simplex here
    fresh = max_wrench_batch(b, (R, t), D, "moment", method="support").values
    engine._EDGES.clear()
    max_wrench_batch(a, (R, t), D, "moment", method="support")
    assert len(engine._EDGES) == 1
    warm = max_wrench_batch(b, (R, t), D, "moment", method="support").values
    assert len(engine._EDGES) == 1  # b reused a's entry
    np.testing.assert_allclose(warm, fresh, rtol=1e-12, atol=0)  # edge order: round-off only


@pytest.mark.parametrize("limits", ["normal", "budget"])
def test_repeated_lps_of_azimuth_placements_solved_once(monkeypatch, limits):
    """Placements turned about z leave the twist about z the same to the last bit, so those LPs
    of one set repeat: the engine solves each distinct one once (fewer LPs reach the simplex)
    and every value is still one HiGHS LP per placement and direction."""
    from fracgrasp.grasping import engine

    g = _grasp(4, 3, limits)
    az = np.radians([0.0, 40.0, 95.0, 200.0])
    R = Rotation.from_euler("z", az[:, None]).as_matrix()
    t = np.zeros((len(az), 3))
    D = np.array([[0, 0, 0, 1.0, 0, 0], [0, 0, 0, 0, 0, 1.0], [0.3, 0, 0, 0, 1.0, 1.0]])
    seen = []
    real = engine.simplex_reach
    monkeypatch.setattr(
        engine,
        "simplex_reach",
        lambda E, A, b, d, **kw: seen.append(len(d)) or real(E, A, b, d, **kw),
    )
    res = max_wrench_batch(g, (R, t), D, "all", method="simplex")
    assert sum(seen) == 2 * len(az) + 1  # the twists: one LP for the four placements
    ref = _one_lp_each(g, R, t, D, "all")
    np.testing.assert_allclose(res.values[0], ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
