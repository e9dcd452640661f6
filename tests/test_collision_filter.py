"""The collision filter against an independent reference: every pair with plain coal, every step.

:func:`fracgrasp.scene.collisions.check_candidates` builds the grasp poses of a site at once, asks
coal only for the fixed scene shapes along a failure motion (the gripper and the moving parts
move together) and only where a bounding sphere / capsule comes within the clearance.  The
reference here does none of that: for every candidate it places every gripper shape and every
scene shape with numpy (the grasp pose from :func:`fracgrasp.robots.arm.candidate_grasp_pose`,
one at a time) and calls ``coal.distance`` on every pair, at the grasp pose and at every step of
every motion.
"""

import math

import numpy as np
import pytest

import fracgrasp as fg
from fracgrasp.crop import models
from fracgrasp.crop import table as crops
from fracgrasp.robots.arm import candidate_grasp_pose, candidate_grasp_poses
from fracgrasp.robots.grippers import gripper_geometry, load_gripper
from fracgrasp.robots.models import grasp_frame_from_contacts
from fracgrasp.scene import collisions as co
from fracgrasp.scene import failure_point as fp
from fracgrasp.scene import plant as sc

P = crops.validate_parameters({})
M = models.crop_models(P)
FRUIT = M.fruit


def _distance(g1, R1, t1, g2, R2, t2) -> float:
    import coal

    req = coal.DistanceRequest()
    req.gjk_tolerance = 1e-12
    res = coal.DistanceResult()
    return coal.distance(g1, coal.Transform3s(R1, t1), g2, coal.Transform3s(R2, t2), req, res)


def _closest(scene, geo, grasped: str, pose, motion, fixed_only: bool) -> float:
    """Smallest coal distance of the gripper shapes ``geo`` at ``motion * pose`` to the scene with
    its moving parts at ``motion`` (only the fixed shapes when ``fixed_only``)."""
    (R, t), (Rm, tm) = pose, motion
    moving = set(scene.moving_roles())
    best = math.inf
    for sh, pl, group in zip(geo.shapes, geo.placements, geo.groups, strict=True):
        Rg = Rm @ R @ pl.rotation
        tg = Rm @ (R @ pl.translation + t) + tm
        for s in scene.shapes:
            if group == "fingers" and s.name == grasped:
                continue
            if s.role in moving:
                if fixed_only:
                    continue
                Rs, ts = Rm @ s.rotation, Rm @ s.center + tm
            else:
                Rs, ts = s.rotation, s.center
            best = min(best, _distance(sh, Rg, tg, s.geometry(), Rs, ts))
    return best


def _reference(scene, qmap, gripper, motions, n_steps=4):
    """ok (n_site, n_az, n_roll, n_task), the clearance at the grasp pose, and how many
    (candidate, task) pairs only a motion removed; brute force, every pair at every step."""
    spec = load_gripper(gripper)
    c = scene.clearance
    grasped = fp.grasped_parts(qmap)
    names = list(qmap.task_names)
    ok = np.ones(qmap.Q.shape + (len(names),), bool)
    dmin = np.full(qmap.Q.shape, np.inf)
    origin = np.asarray(scene.origin, float)
    steps = {
        n: [fp.motion_step(mo, a, f, scene.origin) for a, f in fp.motion_points(mo, n_steps)[1:]]
        for n, mo in motions.items()
    }
    rest = (np.eye(3), np.zeros(3))
    by_motion = 0
    for i, site in enumerate(qmap.sites):
        half = float(np.linalg.norm(site.contacts[0] - site.contacts[1]) / 2)
        geo = gripper_geometry(spec, half + c)
        for j, az in enumerate(qmap.azimuths_rad):
            for k, roll in enumerate(qmap.rolls_rad):
                p = candidate_grasp_pose(site, az, roll, (1.0, 0.0, 0.0))
                pose = (p.rotation, p.translation + origin)
                dmin[i, j, k] = _closest(scene, geo, grasped[i], pose, rest, False)
                if dmin[i, j, k] < c:
                    ok[i, j, k] = False
                    continue
                for tk, name in enumerate(names):
                    for Ms in steps[name]:
                        motion = (Ms.rotation, Ms.translation)
                        if _closest(scene, geo, grasped[i], pose, motion, False) < c:
                            ok[i, j, k, tk] = False
                            by_motion += 1
                            break
    return ok, dmin, by_motion


def test_candidate_grasp_poses_are_the_one_pose_function_to_the_bit():
    """Every azimuth and roll of a site, also approaches perpendicular to ``toward`` (roll 90 deg:
    the sign of a scalar product of round-off size decides the side, as one pose at a time), and
    the frame of grasp_frame_from_contacts where the side is not round-off."""
    rng = np.random.default_rng(3)
    az = np.concatenate([[0.0, math.pi / 2], rng.uniform(0, math.pi, 5)])
    rolls = np.concatenate([[0.0, math.pi / 2], rng.uniform(0, math.pi, 5)])
    for site in FRUIT.sites(2, 3):
        for toward in ((1.0, 0.0, 0.0), (0.6, 0.8, 0.0), tuple(rng.normal(size=3))):
            R, t = candidate_grasp_poses(site, az, rolls, toward)
            for j, a in enumerate(az):
                for k, r in enumerate(rolls):
                    pose = candidate_grasp_pose(site, a, r, toward)
                    assert np.array_equal(R[j, k], pose.rotation)
                    assert np.array_equal(t[j, k], pose.translation)
                    assert np.allclose(R[j, k].T @ R[j, k], np.eye(3), atol=1e-12)
                    # the frame grasp_frame_from_contacts builds from the placed contacts
                    Rs, ts = site.placement(a)
                    p1, p2 = Rs @ site.contacts[0] + ts, Rs @ site.contacts[1] + ts
                    approach = math.cos(r) * Rs[:, 1] + math.sin(r) * Rs[:, 2]
                    if abs(approach @ np.asarray(toward)) > 1e-9:  # its side is not round-off
                        approach *= np.sign(approach @ np.asarray(toward))
                        ref = grasp_frame_from_contacts(p1, p2, approach)
                        assert np.allclose(R[j, k], ref.rotation, rtol=0, atol=1e-15)
                        assert np.allclose(t[j, k], ref.translation, rtol=0, atol=1e-15)


def _small_map(scene):
    failure = fp.scene_failure(scene, M, "paper")
    az = np.linspace(0, math.pi, 3, endpoint=False)
    rolls = np.linspace(0, math.pi, 4, endpoint=False)
    qm = fg.quality_map(FRUIT.sites(2, 2), 0.5, failure.tasks, 20.0, az, rolls)
    return qm, failure


@pytest.mark.slow
def test_filter_of_a_truss_with_fixed_neighbours_is_the_brute_force_one():
    """A truss with a leaf, a wire and a neighbour (fixed shapes the motion can reach): the same
    removals as every pair asked at every step, the clearance at the grasp pose to 1e-9 m."""
    scene = sc.load_scene("truss_neighbours", FRUIT)
    qm, failure = _small_map(scene)
    f = co.check_candidates(scene, qm, "robotiq_2f85", failure.motions)
    ok, dmin, by_motion = _reference(scene, qm, "robotiq_2f85", failure.motions)
    assert np.array_equal(f.ok, ok)
    assert np.allclose(f.clearance_at_grasp, dmin, rtol=0, atol=1e-9)
    assert not ok.all() and ok.any()  # the scene removes some pairs and keeps some
    assert by_motion > 0  # and some of them only along a motion (the path the bound prunes)


def test_filter_of_the_isolated_fruit_is_the_brute_force_one():
    """The fruit alone (everything moves with the grasp): the motion never removes a grasp that
    clears the fruit at its pose, and the flags and clearances are the brute-force ones."""
    scene = sc.scene_from_dict({"name": "isolated"}, FRUIT)
    qm, failure = _small_map(scene)
    f = co.check_candidates(scene, qm, "crs", failure.motions)
    ok, dmin, by_motion = _reference(scene, qm, "crs", failure.motions)
    assert np.array_equal(f.ok, ok)
    assert np.allclose(f.clearance_at_grasp, dmin, rtol=0, atol=1e-9)
    clear = f.clearance_at_grasp >= scene.clearance
    assert np.array_equal(f.ok.all(axis=-1), clear) and by_motion == 0


@pytest.mark.parametrize("seed", [0, 1])
def test_filter_with_random_fixed_neighbours_is_the_brute_force_one(seed):
    """Seeded neighbour fruits (fixed shapes) around the target, some only reached along a
    motion: the same removals as the brute force, every removal with a reason."""
    rng = np.random.default_rng(seed)
    centre = np.asarray(FRUIT.body_center, float)
    neighbours = []
    while len(neighbours) < 3:
        r = float(rng.uniform(0.015, 0.03))
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        c = centre + d * (FRUIT.body_radius + r + rng.uniform(0.03, 0.06))
        if c[2] > -0.01:  # below the knuckle, clear of the pedicel
            continue
        neighbours.append(
            {"name": f"n{len(neighbours)}", "center_mm": (c * 1e3).tolist(), "radius_mm": r * 1e3}
        )
    scene = sc.scene_from_dict({"name": "random", "neighbours": neighbours}, FRUIT)
    qm, failure = _small_map(scene)
    f = co.check_candidates(scene, qm, "crs", failure.motions)
    ok, dmin, by_motion = _reference(scene, qm, "crs", failure.motions)
    assert np.array_equal(f.ok, ok)
    assert np.allclose(f.clearance_at_grasp, dmin, rtol=0, atol=1e-9)
    assert all(r for r in f.reasons[~f.ok]) and not any(r for r in f.reasons[f.ok])
