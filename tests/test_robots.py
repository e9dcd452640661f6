"""Robot models: the generated URDF, kinematics, hand Jacobian, IK, statics, arm feasibility."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fracgrasp.core import paper
from fracgrasp.robots import arm, lwr_urdf
from fracgrasp.robots import models as robots

_LWR = robots.load_lwr()


@pytest.fixture(scope="module")
def lwr():
    return _LWR


@pytest.fixture(scope="module")
def panda(panda_robot):
    return panda_robot


def _random_q(robot, rng, opening=0.01):
    m = robot.model
    q = rng.uniform(m.lowerPositionLimit, m.upperPositionLimit)
    return robots.gripper_opening_configuration(robot, q, opening)


# --- URDF and limits ---------------------------------------------------------


def test_committed_urdf_equals_generated():
    assert lwr_urdf.lwr_urdf_path().read_text() == lwr_urdf.lwr_urdf(), (
        "data/robots URDF is stale: run fracgrasp.robots.lwr_urdf.write_lwr_urdf()"
    )


def test_urdf_loads_with_the_lwr_limits(lwr):
    m = lwr.model
    assert m.nq == 9 and m.nv == 9
    for i, j in enumerate(lwr.arm_joints):
        jid = m.getJointId(j)
        assert m.joints[jid].shortname().startswith("JointModelR") and m.joints[jid].nq == 1
        iq = lwr.joint_q_index(j)
        lim = math.radians(lwr_urdf.LWR_POSITION_LIMITS_DEG[i])
        assert m.upperPositionLimit[iq] == pytest.approx(lim, abs=1e-9)
        assert m.lowerPositionLimit[iq] == pytest.approx(-lim, abs=1e-9)
    assert [
        round(math.degrees(m.upperPositionLimit[lwr.joint_q_index(j)]), 6) for j in lwr.arm_joints
    ] == [170, 120, 170, 120, 170, 120, 170]
    assert lwr.arm_effort_limits.tolist() == [176, 176, 100, 100, 100, 38, 38]
    for j in lwr.finger_joints:
        assert m.joints[m.getJointId(j)].shortname().startswith("JointModelP")


def test_link_masses_sum_to_the_lwr_mass(lwr):
    assert sum(lwr_urdf.LWR_LINK_MASSES_KG) == pytest.approx(16.0)
    # link0 is welded to the universe; the moving bodies carry links 1-7 and the tool.
    moving = sum(lwr.model.inertias[i].mass for i in range(1, lwr.model.njoints))
    tool = lwr_urdf.ATI_MASS_KG + lwr_urdf.CRS_BODY_MASS_KG + 2 * lwr_urdf.CRS_FINGER_MASS_KG
    assert moving == pytest.approx(sum(lwr_urdf.LWR_LINK_MASSES_KG[1:]) + tool)
    for inertia in lwr.model.inertias[1:]:
        assert np.all(np.linalg.eigvalsh(inertia.inertia) > 0)


def test_zero_pose_flange_height(lwr):
    expected = 0.3105 + 0.40 + 0.39 + 0.078
    M = robots.frame_placement(lwr, pin.neutral(lwr.model), lwr.flange_frame)
    assert M.translation == pytest.approx([0.0, 0.0, expected], abs=1e-12)
    assert robots.flange_height(lwr) == pytest.approx(1.1785, abs=1e-12)


@pytest.mark.parametrize("angle_deg", [-90.0, 35.0, 90.0])
def test_shoulder_rotation_swings_the_flange_on_a_circle(lwr, angle_deg):
    # Closed form: turning A2 (axis y through the shoulder) by theta moves the
    # flange to shoulder + R_y(theta) (0, 0, 0.868).
    q = pin.neutral(lwr.model)
    th = math.radians(angle_deg)
    q[lwr.joint_q_index("lwr_a2_joint")] = th
    p = robots.frame_placement(lwr, q, lwr.flange_frame).translation
    L = 0.40 + 0.39 + 0.078
    assert p == pytest.approx([L * math.sin(th), 0.0, 0.3105 + L * math.cos(th)], abs=1e-12)


def test_ft_sensor_and_load_cell_frames(lwr):
    q = robots.neutral_configuration(lwr, 0.02)
    flange = robots.frame_placement(lwr, q, lwr.flange_frame)
    ft = robots.frame_placement(lwr, q, lwr.ft_frame)
    # The F/T measurement frame is on the sensor's tool face, on the flange axis.
    np.testing.assert_allclose(
        ft.translation, flange.translation + [0, 0, lwr_urdf.ATI_HEIGHT_M], atol=1e-12
    )
    np.testing.assert_allclose(ft.rotation, flange.rotation, atol=1e-12)
    P = robots.contact_positions(lwr, q)
    assert np.linalg.norm(P[0] - P[1]) == pytest.approx(2 * 0.02, abs=1e-12)  # gap = 2 x opening
    for i, (contact, cell) in enumerate(zip(lwr.contact_frames, lwr.load_cell_frames, strict=True)):
        C = robots.frame_placement(lwr, q, contact)
        L = robots.frame_placement(lwr, q, cell)
        inward = (P[1 - i] - P[i]) / np.linalg.norm(P[1 - i] - P[i])
        np.testing.assert_allclose(C.rotation[:, 0], inward, atol=1e-12)  # x = inward normal
        np.testing.assert_allclose(L.rotation[:, 0], inward, atol=1e-12)  # the cell senses along it
        # The cell sits behind the pad: pad plate + half the cell thickness outward.
        behind = lwr_urdf.CRS_PAD_M[0] + lwr_urdf.CRS_LOAD_CELL_M / 2
        np.testing.assert_allclose(L.translation, C.translation - behind * inward, atol=1e-12)


# --- hand Jacobian and transmission -------------------------------------------


def test_crs_layout_reproduces_printed_J_and_T(lwr):
    q = robots.neutral_configuration(lwr, 0.01)
    J = robots.hand_jacobian(lwr, q, reference="contact")
    assert J.shape == (6, 2)
    np.testing.assert_allclose(J, np.array(paper.CRS_JACOBIAN).T, atol=1e-9)
    np.testing.assert_array_equal(lwr.transmission, np.array(paper.CRS_TRANSMISSION))


def test_world_jacobian_with_T_closes_the_gripper(lwr):
    # In world axes the actuator moves contact 1 (on +x) along +x and contact 2
    # along -x: it opens/closes the hand and so actuates the squeeze A of §V.A.
    q = robots.neutral_configuration(lwr, 0.01)
    J = robots.hand_jacobian(lwr, q, reference="world")
    JT = J @ lwr.transmission
    np.testing.assert_allclose(JT.ravel(), [1, 0, 0, -1, 0, 0], atol=1e-9)
    A = np.array(paper.CRS_INTERNAL_FORCE_PRINTED)
    assert abs((JT.T @ A).item()) == pytest.approx(2 * 0.7071, rel=1e-4)
    # The printed J read in those common axes would translate both fingers:
    # the printed squeeze is then in N((J T)^T), i.e. not actuated.
    J_printed = np.array(paper.CRS_JACOBIAN).T
    assert (J_printed @ lwr.transmission).T @ A == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("reference", ["world", "contact"])
def test_jacobian_matches_finite_differences(lwr, seed, reference):
    rng = np.random.default_rng(seed)
    q = _random_q(lwr, rng)
    J = robots.hand_jacobian(lwr, q, reference=reference, joints="all")
    h = 1e-6
    data = lwr.model.createData()
    pin.framesForwardKinematics(lwr.model, data, q)
    rots = [data.oMf[lwr.model.getFrameId(f)].rotation.copy() for f in lwr.contact_frames]
    J_fd = np.zeros_like(J)
    for k in range(lwr.model.nv):
        dq = np.zeros(lwr.model.nv)
        dq[k] = h
        dp = (robots.contact_positions(lwr, q + dq) - robots.contact_positions(lwr, q - dq)) / (
            2 * h
        )
        for i, R in enumerate(rots):
            J_fd[3 * i : 3 * i + 3, k] = dp[i] if reference == "world" else R.T @ dp[i]
    np.testing.assert_allclose(J, J_fd, atol=1e-7)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_world_and_contact_jacobians_differ_by_the_contact_rotations(seed):
    robot = _LWR
    q = _random_q(robot, np.random.default_rng(seed))
    Jw = robots.hand_jacobian(robot, q, reference="world", joints="all")
    Jc = robots.hand_jacobian(robot, q, reference="contact", joints="all")
    for i, f in enumerate(robot.contact_frames):
        R = robots.frame_placement(robot, q, f).rotation
        np.testing.assert_allclose(Jw[3 * i : 3 * i + 3], R @ Jc[3 * i : 3 * i + 3], atol=1e-12)


def test_panda_loads_and_its_coupling_closes_the_hand(panda):
    assert panda.finger_joints == ("panda_finger_joint1", "panda_finger_joint2")
    q = robots.neutral_configuration(panda, 0.02, ready=True)
    P = robots.contact_positions(panda, q)
    assert np.linalg.norm(P[0] - P[1]) == pytest.approx(0.04, abs=1e-9)
    JT = robots.hand_jacobian(panda, q, reference="world") @ panda.transmission
    # Opening moves contact 1 away from contact 2 at twice the actuator rate.
    u = (P[0] - P[1]) / np.linalg.norm(P[0] - P[1])
    assert float(u @ (JT[0:3, 0] - JT[3:6, 0])) == pytest.approx(2.0, abs=1e-9)
    # In contact frames (x = inward normal) opening moves both pads outward.
    Jc = robots.hand_jacobian(panda, q, reference="contact") @ panda.transmission
    assert Jc[[0, 3], 0] == pytest.approx([-1.0, -1.0], abs=1e-9)


def test_grasp_frame_sits_between_the_pads(lwr, panda):
    for robot, opening in ((lwr, 0.01), (panda, 0.02)):
        q = robots.neutral_configuration(robot, opening, ready=True)
        P = robots.contact_positions(robot, q)
        M = robots.frame_placement(robot, q, robot.grasp_frame)
        np.testing.assert_allclose(M.translation, P.mean(axis=0), atol=1e-9)
        expected = robots.grasp_frame_from_contacts(P[0], P[1], M.rotation[:, 2])
        np.testing.assert_allclose(M.rotation, expected.rotation, atol=1e-9)


# --- inverse kinematics ---------------------------------------------------------


@pytest.mark.parametrize("name", ["lwr", "panda"])
def test_ik_reaches_random_reachable_poses(name, lwr, panda):
    robot = lwr if name == "lwr" else panda
    q0 = robots.neutral_configuration(robot, 0.01, ready=True)
    n, successes = 8, 0
    for k, (_, target) in enumerate(robots.random_reachable_targets(robot, n, seed=7)):
        res = robots.solve_ik(robot, target, q0=q0, seed=k)
        if res.success:
            successes += 1
            # Independent check of the returned configuration: FK, limits.
            got = robots.frame_placement(robot, res.q, robot.grasp_frame)
            assert np.linalg.norm(got.translation - target.translation) < robots.IK_POSITION_TOL_M
            assert (
                np.linalg.norm(pin.log3(got.rotation.T @ target.rotation))
                < robots.IK_ROTATION_TOL_RAD
            )
            assert np.all(res.q >= robot.model.lowerPositionLimit - 1e-12)
            assert np.all(res.q <= robot.model.upperPositionLimit + 1e-12)
    assert successes >= n - 1, f"IK reached only {successes}/{n} reachable poses"
    rate = robots.ik_success_rate(robot, n, seed=7)  # the same tries, counted by the package
    assert (rate.n, rate.reached) == (n, successes) and rate.rate == successes / n


@pytest.mark.parametrize("margin, reachable", [(-0.01, True), (0.01, False)])
def test_ik_at_the_edge_of_the_workspace(lwr, margin, reachable):
    # Stretched straight out sideways from the shoulder (A2 at 90 deg), the grasp
    # frame is shoulder-to-flange 0.868 m plus the tool length away, pointing outward.
    # 1 cm inside that sphere the pose is reached; 1 cm outside it must be reported
    # unreachable, not returned 1 cm off.
    q = robots.neutral_configuration(lwr, 0.01)
    q[lwr.joint_q_index("lwr_a2_joint")] = math.pi / 2
    straight = robots.frame_placement(lwr, q, lwr.grasp_frame)
    shoulder = np.array([0.0, 0.0, 0.3105])
    tool = lwr_urdf.ATI_HEIGHT_M + lwr_urdf.CRS_BODY_SIZE_M[2] + lwr_urdf.CRS_FINGER_LENGTH_M
    reach = np.linalg.norm(straight.translation - shoulder)
    assert reach == pytest.approx(0.40 + 0.39 + 0.078 + tool, abs=1e-12)
    target = pin.SE3(straight.rotation, shoulder + (reach + margin) * np.array([1.0, 0.0, 0.0]))
    res = robots.solve_ik(lwr, target, seed=1, restarts=3)
    assert res.success == reachable, res.reason
    if not reachable:
        assert "unreachable" in res.reason and res.position_error >= 0.01 - 1e-6


def test_ik_reports_unreachable_pose_instead_of_a_wrong_one(lwr):
    far = pin.SE3(np.eye(3), np.array([2.5, 0.0, 0.4]))
    res = robots.solve_ik(lwr, far, seed=0, restarts=3)
    assert not res.success
    assert "unreachable" in res.reason
    assert res.position_error > 1.0  # the best it found is far from the target, and says so


# --- statics -----------------------------------------------------------------------


def test_quasi_static_torques_agree_with_rnea_external_forces(lwr):
    rng = np.random.default_rng(3)
    q = _random_q(lwr, rng)
    model, data = lwr.model, lwr.model.createData()
    o_point = np.array([0.4, 0.1, 0.3])
    w = np.array([3.0, -2.0, 5.0, 0.4, -0.2, 0.7])  # exerted by the gripper on the object
    tau = arm.quasi_static_torques(lwr, q, w, o_point)
    # Independent route: RNEA with the object's reaction -w applied to the joint
    # that carries the grasp frame, expressed in that joint's frame.
    fid = model.getFrameId(lwr.grasp_frame)
    jid = model.frames[fid].parentJoint
    pin.forwardKinematics(model, data, q)
    oMj = data.oMi[jid]
    w_j = arm.wrench_about_point(-w, o_point, oMj.translation)
    f_local = pin.Force(oMj.rotation.T @ w_j[:3], oMj.rotation.T @ w_j[3:])
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[jid] = f_local
    tau_rnea = pin.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv), fext)
    np.testing.assert_allclose(tau, tau_rnea[lwr.arm_v_indices], atol=1e-9)


def test_gravity_torque_of_the_horizontal_arm_matches_a_hand_sum(lwr):
    q = pin.neutral(lwr.model)
    q[lwr.joint_q_index("lwr_a2_joint")] = math.pi / 2
    tau = arm.quasi_static_torques(lwr, q, np.zeros(6), np.zeros(3))
    model, data = lwr.model, lwr.model.createData()
    pin.forwardKinematics(model, data, q)
    shoulder = data.oMi[model.getJointId("lwr_a2_joint")].translation
    moment = 0.0
    for jid in range(model.getJointId("lwr_a2_joint"), model.njoints):
        c = data.oMi[jid].act(model.inertias[jid].lever)
        moment += model.inertias[jid].mass * 9.81 * (c[0] - shoulder[0])
    assert abs(tau[1]) == pytest.approx(moment, rel=1e-3)
    assert abs(tau[1]) < lwr_urdf.LWR_EFFORT_LIMITS_NM[1]


# --- arm feasibility ------------------------------------------------------------------


@pytest.fixture(scope="module")
def bench():
    """An object fixed 0.70 m in front of the LWR, beam axis vertical, grasped from the side."""
    origin = pin.SE3(np.eye(3), np.array([0.70, 0.0, 0.30]))
    grasp = robots.grasp_frame_from_contacts(
        np.array([0.0, 0.003, 0.005]), np.array([0.0, -0.003, 0.005]), np.array([1.0, 0.0, 0.0])
    )
    return origin, grasp


def test_feasible_candidate(lwr, bench):
    origin, grasp = bench
    w = np.array([0, 0, 0, 4.0, 0, 0])
    res = arm.arm_feasibility(
        lwr,
        grasp,
        origin,
        w,
        ([1, 0, 0], math.radians(10), math.radians(60)),
        arm.ArmCheck(opening=0.003, n_steps=3),
    )
    assert res.reachable and res.torque_ok and res.motion_ok and res.feasible, res.reason
    assert 0 < res.max_torque_ratio < 1
    placed = robots.frame_placement(lwr, res.q, lwr.grasp_frame)
    np.testing.assert_allclose(placed.translation, (origin * grasp).translation, atol=1e-4)


def test_unreachable_candidate_is_marked(lwr, bench):
    _, grasp = bench
    far = pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.25]))
    res = arm.arm_feasibility(
        lwr, grasp, far, np.zeros(6), ([1, 0, 0], 0.1, 1.0), arm.ArmCheck(opening=0.003)
    )
    assert not res.reachable and not res.feasible
    assert "unreachable" in res.reason


def test_torque_infeasible_candidate_names_the_joint(lwr, bench):
    origin, grasp = bench
    res = arm.arm_feasibility(
        lwr,
        grasp,
        origin,
        np.array([0, 0, 0, 0, 0, 300.0]),
        ([0, 0, 1], 0.0, 1.0),
        arm.ArmCheck(opening=0.003),
    )
    assert res.reachable and not res.torque_ok
    assert "exceeds its limit" in res.reason and "lwr_a" in res.reason
    assert res.max_torque_ratio > 1


def test_motion_beyond_delta_is_marked(lwr, bench):
    origin, grasp = bench
    res = arm.arm_feasibility(
        lwr,
        grasp,
        origin,
        np.zeros(6),
        ([1, 0, 0], math.radians(30), math.radians(20)),
        arm.ArmCheck(opening=0.003, n_steps=2),
    )
    assert res.reachable and not res.motion_ok
    assert "motion limit" in res.reason


def test_failure_motion_is_followed_without_jumping_branches(lwr, bench):
    # The path is followed by warm-started IK only: each checked point stays close
    # in joint space to the previous one (a random restart would land anywhere).
    origin, grasp = bench
    target = origin * grasp
    q0 = robots.solve_ik(lwr, target, q0=robots.neutral_configuration(lwr, 0.003, ready=True)).q
    axis = np.array([1.0, 0.0, 0.0])
    q, why = arm.follow_failure_motion(
        lwr, target, axis, origin.translation, (0.0, math.radians(10)), q0, seed=0
    )
    assert q is not None, why
    moved = robots.rotation_about_point(axis, math.radians(10), origin.translation) * target
    got = robots.frame_placement(lwr, q, lwr.grasp_frame)
    assert np.linalg.norm(got.translation - moved.translation) < robots.IK_POSITION_TOL_M
    # A 10 deg turn of the hand about O (5 mm from the grasp frame) needs no
    # joint to move by more than a few times 10 deg.
    assert np.max(np.abs(q - q0)) < 3 * math.radians(10)


# --- planner maps ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def steel_map():
    import fracgrasp as fg

    beam = fg.Beam("circle", 0.003, 0.05, name="steel")
    tasks = {"bend": [0, 0, 0, 4.67, 0, 0], "twist": [0, 0, 0, 0, 0, 5.39]}
    return fg.quality_map(
        beam.sites(2, max_arm=0.005), 0.2, tasks, 10.0, np.radians([0.0, 90.0, 180.0, 270.0]), [0.0]
    )


def test_candidate_grasp_pose_matches_the_site(steel_map):
    site = steel_map.sites[-1]
    for az in steel_map.azimuths_rad:
        pose = arm.candidate_grasp_pose(site, az, 0.0, toward=(1.0, 0.0, 0.0))
        R, t = site.placement(az)
        p1, p2 = R @ site.contacts[0] + t, R @ site.contacts[1] + t
        np.testing.assert_allclose(pose.translation, (p1 + p2) / 2, atol=1e-12)
        np.testing.assert_allclose(
            pose.rotation[:, 0], (p1 - p2) / np.linalg.norm(p1 - p2), atol=1e-12
        )
        assert abs(pose.rotation[:, 2] @ R[:, 2]) < 1e-12  # side approach at roll 0
        assert pose.rotation[:, 2] @ np.array([1.0, 0.0, 0.0]) >= -1e-12


def test_map_feasibility_marks_the_map_and_agrees_with_single_checks(lwr, steel_map):
    origin = pin.SE3(np.eye(3), np.array([0.65, 0.0, 0.45]))
    motions = {"bend": ((1.0, 0.0, 0.0), 0.002, 1.0), "twist": ((0.0, 0.0, 1.0), 0.002, 1.0)}
    fm = arm.map_feasibility(lwr, steel_map, origin, motions, friction=0.2)
    assert fm.reachable.shape == steel_map.Q.shape and fm.checked.all()
    np.testing.assert_array_equal(np.isnan(fm.Q_feasible), ~fm.checked)
    np.testing.assert_allclose(fm.Q_feasible[fm.feasible], steel_map.Q[fm.feasible])
    assert np.all(fm.Q_feasible[~fm.feasible] == 0)
    assert all(r for r in fm.reasons[~fm.feasible])
    s = fm.summary()
    assert s["checked"] == steel_map.Q.size and s["feasible"] == int(fm.feasible.sum())
    # One candidate by hand: same verdict as the map.
    idx = (1, 1, 0)
    # quality.contact_forces, not fracgrasp.contact_forces (riglogs shadows that name).
    from fracgrasp.grasping.quality import contact_forces

    site = steel_map.sites[idx[0]]
    g = site.world_grasp(0.2, steel_map.azimuths_rad[idx[1]], 0.0)
    task = steel_map.tasks[steel_map.binding[idx]]
    w = contact_forces(g, task, components="moment").wrench
    pose = arm.candidate_grasp_pose(site, steel_map.azimuths_rad[idx[1]], 0.0)
    name = steel_map.task_names[steel_map.binding[idx]]
    check = arm.ArmCheck(opening=0.003, n_steps=3)
    single = arm.arm_feasibility(lwr, pose, origin, w, motions[name], check)
    assert (single.reachable, single.torque_ok, single.motion_ok) == (
        fm.reachable[idx],
        fm.torque_ok[idx],
        fm.motion_ok[idx],
    )
    assert single.max_torque_ratio == pytest.approx(fm.max_torque_ratio[idx], rel=1e-6)


def test_precomputed_hand_wrenches_give_the_same_map(lwr, steel_map):
    origin = pin.SE3(np.eye(3), np.array([0.65, 0.0, 0.45]))
    motions = {"bend": ((1.0, 0.0, 0.0), 0.002, 1.0), "twist": ((0.0, 0.0, 1.0), 0.002, 1.0)}
    every2 = arm.MapCheck(every=2)
    direct = arm.map_feasibility(lwr, steel_map, origin, motions, friction=0.2, check=every2)
    w = arm.hand_wrenches(steel_map, 0.2, every=2)
    # Skipped candidates have no wrench; checked ones carry the least-squeeze force.
    assert np.isnan(w[~direct.checked]).all() and np.isfinite(w[direct.checked]).all()
    assert np.abs(w[direct.checked][:, :3]).max() > 0
    reused = arm.map_feasibility(lwr, steel_map, origin, motions, wrenches=w, check=every2)
    for field in ("reachable", "torque_ok", "motion_ok", "checked"):
        np.testing.assert_array_equal(getattr(reused, field), getattr(direct, field))
    np.testing.assert_array_equal(reused.max_torque_ratio, direct.max_torque_ratio)
    with pytest.raises(ValueError, match="wrenches: expected shape"):
        arm.map_feasibility(lwr, steel_map, origin, motions, wrenches=w[..., :3])


def _reference_ik(robot, target, q0, seed, restarts, max_iterations=300, damping=1e-2):
    """solve_ik as first written (no shortcuts): every iteration of every start is run."""
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(robot.grasp_frame)
    arm_v = robot.arm_v_indices
    arm_q = np.array([robot.joint_q_index(j) for j in robot.arm_joints])
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    rng = np.random.default_rng(seed)
    best, total = None, 0
    for attempt in range(restarts):
        q = np.array(q0, dtype=float)
        if attempt > 0:
            q[arm_q] = rng.uniform(lo[arm_q], hi[arm_q])
        for _ in range(max_iterations):
            total += 1
            pin.framesForwardKinematics(model, data, q)
            dMi = data.oMf[fid].actInv(target)
            err = pin.log6(dMi).vector
            perr, rerr = np.linalg.norm(dMi.translation), np.linalg.norm(err[3:])
            if best is None or perr + 0.1 * rerr < best[1] + 0.1 * best[2]:
                best = (q.copy(), perr, rerr)
            if perr < robots.IK_POSITION_TOL_M and rerr < robots.IK_ROTATION_TOL_RAD:
                return True, q, perr, rerr, total
            Jf = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)[:, arm_v]
            J = -pin.Jlog6(dMi.inverse()) @ Jf
            dq = -J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), err)
            qa = q[arm_q]
            blocked = ((qa <= lo[arm_q] + 1e-9) & (dq < 0)) | ((qa >= hi[arm_q] - 1e-9) & (dq > 0))
            if blocked.any():
                J[:, blocked] = 0.0
                dq = -J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), err)
            step = np.linalg.norm(dq)
            if step > 0.5:
                dq *= 0.5 / step
            v = np.zeros(model.nv)
            v[arm_v] = dq
            q = np.clip(pin.integrate(model, q, v), lo, hi)
            if step < 1e-10:
                break
    return False, best[0], best[1], best[2], total


@pytest.mark.parametrize(
    "axis, degrees, cycles",
    [((0, 1.0, 0), 120, True), ((0, 0, 1.0), 120, True), ((0, 1.0, 0), 90, False)],
)
def test_ik_stopping_a_cycling_start_keeps_its_answer(lwr, axis, degrees, cycles):
    # A warm-started failure-motion step too large for the joint limits: the damped
    # step bounces off a limit in a 2-cycle (as in notebook 06's path checks).
    # solve_ik stops such a start early; success and best residual must be those
    # of the full loop, which runs all 300 iterations.
    O = pin.SE3(np.eye(3), np.array([0.65, 0.0, 0.45]))  # noqa: E741 - the paper's failure point O
    grasp = robots.grasp_frame_from_contacts(
        np.array([0.0, 0.003, 0.005]), np.array([0.0, -0.003, 0.005]), np.array([1.0, 0, 0])
    )
    start = robots.neutral_configuration(lwr, 0.003, ready=True)
    q0 = robots.solve_ik(lwr, O * grasp, q0=start).q
    move = robots.rotation_about_point(np.array(axis), math.radians(degrees), O.translation)
    target = move * (O * grasp)
    ok, q, perr, rerr, total = _reference_ik(lwr, target, q0, 0, 1)
    res = robots.solve_ik(lwr, target, q0=q0, seed=0, restarts=1)
    assert res.success == ok
    assert (res.position_error, res.rotation_error) == (perr, rerr)
    np.testing.assert_array_equal(res.q, q)
    if cycles:
        assert not ok and total == 300 and res.iterations < 100
    else:
        assert ok and res.iterations == total


# --- names moved in issue 12 ---------------------------------------------------------------


ARM_NEW_NAMES = ("follow_failure_motion", "FailureMotionFollower", "hand_wrenches", "place_grasp")
"""Names of fracgrasp.robots.arm that were never in fracgrasp.robots.models."""


def test_robots_exports_no_moved_name_and_unknown_names_still_fail():
    assert not (set(lwr_urdf.__all__) | set(arm.__all__)) & set(robots.__all__)
    assert all(hasattr(robots, n) for n in robots.__all__)
    with pytest.raises(AttributeError, match="no attribute 'solve_ikk'"):
        robots.solve_ikk  # noqa: B018
