"""Soft-finger contact (issue 9 §3): torsional friction about the normal, MuJoCo's condim=4 cone."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from fracgrasp.grasping.conic import socp_max_wrench
from fracgrasp.grasping.grasp import Contact, antipodal_grasp, grasp_matrix, primitive_wrenches
from fracgrasp.grasping.quality import max_wrench
from fracgrasp.grasping.wrench_space import force_closure, grasp_wrench_space
from fracgrasp.physics import agreement
from fracgrasp.physics import simulation as physics

CYLINDER = {"kind": "cylinder", "radius": 0.01, "length": 0.04}
GAMMA, MU, F, R = 0.002, 0.5, 10.0, 0.01


def soft_pair(gamma=GAMMA, n_sides=15):
    g = antipodal_grasp(R, MU, max_normal_force=F, n_sides=n_sides)
    soft = tuple(Contact(c.position, c.normal, c.tangent, c.friction, gamma) for c in g.contacts)
    return g.with_limits(contacts=soft)


def coupled_closed_form():
    """Twist about the finger line and about the axis, equal parts: m = r f_b at each finger
    and (f_b / mu)^2 + (m / gamma)^2 = f^2 give f_b = f / sqrt(1/mu^2 + r^2/gamma^2)."""
    f_b = F / math.sqrt(1 / MU**2 + R**2 / GAMMA**2)
    return math.sqrt(2) * 2 * R * f_b


def test_soft_fingers_resist_torque_about_the_line_between_them():
    g = soft_pair()
    d = [0, 0, 0, 1, 0, 0]  # two point contacts can never apply this
    assert socp_max_wrench(g, d) == pytest.approx(2 * GAMMA * F, rel=1e-6)
    assert max_wrench(g, d).value == pytest.approx(2 * GAMMA * F, rel=1e-9)  # poles are exact
    hard = antipodal_grasp(R, MU, max_normal_force=F)
    assert np.linalg.matrix_rank(grasp_matrix(hard)) == 5
    assert np.linalg.matrix_rank(grasp_matrix(g)) == 6


def test_socp_couples_torsion_with_friction_as_the_elliptic_cone():
    g = soft_pair()
    d = [0, 0, 0, 1, 0, 1]
    assert socp_max_wrench(g, d) == pytest.approx(coupled_closed_form(), rel=1e-6)
    # the decoupled box |f_t| <= mu f_n, |m_n| <= gamma f_n would grant min(2 gamma f, 2 mu f r) sqrt 2
    assert coupled_closed_form() < math.sqrt(2) * 2 * GAMMA * F


@pytest.mark.parametrize("seed", range(4))
def test_soft_finger_lp_is_an_inner_polytope_of_the_cone(seed):
    rng = np.random.default_rng(seed)
    g = soft_pair()
    for _ in range(3):
        d = rng.normal(size=6)
        lp, socp = max_wrench(g, d).value, socp_max_wrench(g, d)
        assert lp <= socp * (1 + 1e-6)
        assert lp >= socp * (1 - 0.05)  # 15-gon ring and 22.5 deg latitudes: a few per cent


def test_soft_finger_generators_lie_on_the_cone():
    g = soft_pair()
    for gens in g.pyramids:
        tang = np.linalg.norm(gens[:, :2], axis=1) / MU
        np.testing.assert_array_less((tang**2 + (gens[:, 3] / GAMMA) ** 2), 1 + 1e-12)
    assert primitive_wrenches(g).shape[0] == 6


def test_soft_pair_is_full_6d_force_closure_and_its_gws_6d():
    g = soft_pair(n_sides=6)
    fc = force_closure(g)
    assert fc.closed and fc.full and fc.span_dim == 6
    gws = grasp_wrench_space(g)
    assert gws.dim == 6
    assert gws.reach([0, 0, 0, 1, 0, 0])[0] == pytest.approx(2 * GAMMA * F, rel=1e-9)


def test_negative_torsion_is_refused():
    with pytest.raises(ValueError, match="torsion"):
        Contact([0.01, 0, 0], [-1, 0, 0], [0, 0, 1], 0.5, -0.001)


def test_moved_and_rolled_contacts_keep_their_torsion():
    c = Contact([0.01, 0, 0], [-1, 0, 0], [0, 0, 1], 0.5, GAMMA)
    assert c.rolled(0.3).torsion == GAMMA
    assert c.moved(np.eye(3), [0, 0, 1]).torsion == GAMMA


# the torque coupled with the twist about the normals in the default tier, the other three slow
@pytest.mark.parametrize(
    "direction",
    [
        pytest.param([0, 0, 0, 1, 0, 0], marks=pytest.mark.slow),
        [0, 0, 0, 1, 0, 1],
        pytest.param([0, 0, 0, 1, 0, -2], marks=pytest.mark.slow),
        pytest.param([0, 1, 0, 1, 0, 0], marks=pytest.mark.slow),
    ],
)
def test_mujoco_condim4_agrees_with_the_soft_finger_socp(direction):
    g = soft_pair()
    sim = physics.simulate_max_wrench(g, direction, CYLINDER)
    assert sim.status == "ok"
    assert abs(sim.value / socp_max_wrench(g, direction) - 1) < 1e-3


def test_soft_fingers_never_lower_the_best_ratio_of_a_map():
    import fracgrasp as fg

    beam = fg.Beam("circle", 0.003, 0.005)
    tasks = {"bend": [0, 0, 0, 0.05, 0, 0], "twist": [0, 0, 0, 0, 0, 0.05]}
    r = agreement.soft_finger_ratios(beam.sites(2), 0.3, tasks, 10.0, GAMMA, [0.0], [0.0])
    for task in tasks:
        assert r["soft"][task] >= r["hard"][task] * (1 - 1e-9)
    # closing along x at l = 5 mm above O, bending about x: friction f_b l and torsion m_n share
    # the cone, (f_b / mu)^2 + (m_n / gamma)^2 <= f^2, so each finger gives f sqrt((mu l)^2 + gamma^2)
    # (point contacts: f mu l); the LP's inner polytope reaches it within a few per cent
    arm, mu = 0.005, 0.3
    assert r["hard"]["bend"] == pytest.approx(2 * 10.0 * mu * arm / 0.05, rel=0.03)
    exact = 2 * 10.0 * math.hypot(mu * arm, GAMMA) / 0.05
    assert exact * 0.97 <= r["soft"]["bend"] <= exact * (1 + 1e-9)


@pytest.mark.slow
def test_contact_model_study_soft_fingers_agree_with_mujoco():
    table = agreement.contact_model_study("soft", 2, seed=1)
    assert (table.status == "ok").all()
    assert table.rel_socp.abs().max() < 3e-3


# -- soft fingers through the planner's engine, on the Fig. 9 maps and the crop plans ---------------
SMALL_MAP_TASKS = {
    "bend": [0, 0, 0, 0.05, 0, 0], "twist": [0, 0, 0, 0, 0, 0.05], "mixed": [0, 0, 0, 1, 2, 1],
}  # fmt: skip


@functools.cache
def _small_map(method, torsion=GAMMA):
    """A small steel map; kept for the module (the one-LP-per-candidate maps serve both methods'
    test below, and no test changes a map)."""
    import fracgrasp as fg

    beam = fg.Beam("circle", 0.003, 0.005)
    return fg.quality_map(beam.sites(2), fg.load_friction_table()["steel"], SMALL_MAP_TASKS, 10.0, np.linspace(0, np.pi, 4, endpoint=False), [0.0, 1.0], options=fg.MapOptions(method=method, torsion=torsion))  # fmt: skip


@pytest.mark.parametrize("method", ["simplex", "auto"])
def test_engine_soft_finger_map_equals_one_lp_per_candidate(method):
    fast, lp = _small_map(method), _small_map("lp")
    assert np.all(lp.ratios > 0)
    np.testing.assert_allclose(fast.ratios, lp.ratios, rtol=1e-6)
    point = _small_map("lp", torsion=0.0)  # the map really is soft: no candidate loses, some gain
    assert np.all(lp.ratios >= point.ratios * (1 - 1e-9)) and np.any(lp.ratios > point.ratios * 1.1)


def test_map_candidates_carry_the_torsion_into_their_grasps():
    import fracgrasp as fg

    site = fg.Beam("circle", 0.003, 0.005).sites(1)[0]
    g = site.world_grasp(0.3, 0.4, 0.2, torsion=GAMMA, max_normal_force=10.0)
    assert [c.torsion for c in g.contacts] == [GAMMA, GAMMA]
    assert [c.torsion for c in site.world_grasp(0.3, 0.4, 0.2).contacts] == [0.0, 0.0]


def test_soft_fingers_on_the_fig9_maps_never_lower_a_candidate_and_fill_in_the_steel_map():
    maps = agreement.soft_finger_maps(0.001, 3, 4, 2)
    for pair in maps.values():
        assert pair["soft"].ratios.shape == pair["point"].ratios.shape
        assert np.all(pair["soft"].ratios >= pair["point"].ratios * (1 - 1e-9))
    table = agreement.soft_finger_table(maps)
    steel = table[(table.specimen == "steel") & (table.task == "bend")].iloc[0]
    # bending about x with the fingers closing along x: point contacts give only 2 f mu l (mu is
    # Table 2's steel pad-axis value), soft fingers 2 f sqrt((mu l)^2 + gamma^2), l = 5 mm at most
    assert steel.candidate_max_change > 0.1
    assert (table.candidate_min_change >= -1e-9).all()


def test_soft_finger_maps_refuse_a_non_positive_torsion():
    with pytest.raises(ValueError, match="torsion"):
        agreement.soft_finger_maps(0.0, 2, 2, 1)


def _gripper_file(tmp_path, torsion_line: str):
    from fracgrasp.core.paths import DATA

    text = (DATA / "grippers" / "panda.yaml").read_text()
    path = tmp_path / "soft_panda.yaml"
    path.write_text(text + torsion_line)
    return path


def test_gripper_fingertip_torsion_is_read_and_defaults_to_point_contacts(tmp_path):
    from fracgrasp.robots.grippers import load_gripper

    assert load_gripper("panda").fingertip_torsion_m == 0.0
    assert (
        load_gripper(_gripper_file(tmp_path, "fingertip_torsion_m: 0.002\n")).fingertip_torsion_m
        == 0.002
    )


@pytest.mark.parametrize("bad", ["-0.001", ".nan", "soft"])
def test_gripper_fingertip_torsion_that_is_not_a_length_names_file_and_field(tmp_path, bad):
    from fracgrasp.robots.grippers import GripperFileError, load_gripper

    path = _gripper_file(tmp_path, f"fingertip_torsion_m: {bad}\n")
    with pytest.raises(GripperFileError, match="fingertip_torsion_m") as err:
        load_gripper(path)
    assert err.value.field == "fingertip_torsion_m" and err.value.file == str(path)


def _coarse_tomato(**kw):
    from dataclasses import replace

    from fracgrasp.crop.table import load_crops

    return replace(load_crops()["tomato"], map_positions=6, map_orientations=4, **kw)


def test_crop_plan_uses_the_gripper_files_soft_fingertips(tmp_path):
    from fracgrasp.crop import models
    from fracgrasp.harvest import plan as harvest

    p = _coarse_tomato(gripper=str(_gripper_file(tmp_path, "fingertip_torsion_m: 0.002\n")))
    plan = harvest.plan_harvest(models.crop_models(p), arm=False)
    assert [c.torsion for c in plan.grasp.contacts] == [0.002, 0.002]
    assert plan.q_map.method == models.SOFT_FINGER_MAP_METHOD
    hard = harvest.plan_harvest(models.crop_models(_coarse_tomato(gripper="panda")), arm=False)
    assert [c.torsion for c in hard.grasp.contacts] == [0.0, 0.0]
    assert np.all(plan.q_map.ratios >= hard.q_map.ratios * (1 - 1e-9))


def test_contact_model_comparison_point_against_soft():
    from fracgrasp.crop import models
    from fracgrasp.harvest import plan as harvest

    m = models.crop_models(_coarse_tomato(gripper="panda"))
    row = harvest.contact_model_comparison(m, 0.002)
    plan = harvest.plan_harvest(m, arm=False)  # the point half is exactly the crop plan
    assert row["strategy_point"] == plan.strategy
    assert row["Q_point"] == pytest.approx(plan.recommendation.ratio, rel=1e-12)
    assert row["squeeze_point_N"] == pytest.approx(plan.squeeze.max_normal_force, rel=1e-9)
    assert row["Q_soft"] >= row["Q_point"] * (1 - 1e-9)
    same = harvest.contact_model_comparison(m, 0.0)
    assert same["Q_soft"] == pytest.approx(same["Q_point"], rel=1e-12)
    with pytest.raises(ValueError, match="torsion_m"):
        harvest.contact_model_comparison(m, -1.0)
