"""What the arm must do for a failure grasp: statics, arm feasibility, and following the failure motion.

For a candidate grasp of the planner (§V.B.3) and the failure motion of eq.
(9) -- a rotation about the failure point O -- this module

* computes the quasi-static joint torques ``tau = g(q) + J_e^T w`` needed to
  apply a failure wrench (:func:`quasi_static_torques`) and checks them
  against the torque limits,
* follows the failure motion along its path with warm-started IK (never
  jumping to another IK branch, :func:`follow_failure_motion`) and checks it
  against the joint limits and the motion limits Δ and Θ (eq. 9), for one
  candidate (:func:`arm_feasibility`) or a whole planner map
  (:func:`map_feasibility`), and
* sets an experiment's grasp in front of the robot (:func:`place_grasp`) and
  follows its motion step by step with the wrist F/T reading
  (:class:`FailureMotionFollower`), for :mod:`fracgrasp.experiment.simulation`.

The robot models, kinematics and IK are in :mod:`fracgrasp.robots.models`.  SI
units throughout: m, rad, N, N·m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..grasping.quality import contact_forces
from .models import (
    RobotModel,
    frame_placement,
    grasp_frame_from_contacts,
    gripper_opening_configuration,
    hand_jacobian,
    neutral_configuration,
    rotation_about_point,
    solve_ik,
)

__all__ = [
    "wrench_about_point",
    "quasi_static_torques",
    "PATH_SUBSTEPS",
    "follow_failure_motion",
    "ArmFeasibility",
    "ArmCheck",
    "arm_feasibility",
    "MapCheck",
    "FeasibilityMap",
    "candidate_grasp_pose",
    "candidate_grasp_poses",
    "map_feasibility",
    "hand_wrenches",
    "place_grasp",
    "FailureMotionFollower",
]


# ---------------------------------------------------------------------------
# Statics
# ---------------------------------------------------------------------------


def wrench_about_point(
    wrench: np.ndarray, from_point: np.ndarray, to_point: np.ndarray
) -> np.ndarray:
    """Move a wrench (F, M) given about ``from_point`` to ``to_point`` (same axes).

    ``M_to = M_from + (from - to) × F``.

    Examples
    --------
    >>> wrench_about_point(np.array([0, 0, 1.0, 0, 0, 0]), np.array([1.0, 0, 0]), np.zeros(3)).tolist()
    [0.0, 0.0, 1.0, 0.0, -1.0, 0.0]
    """
    w = np.asarray(wrench, dtype=float)
    F, M = w[:3], w[3:]
    return np.concatenate(
        [F, M + np.cross(np.asarray(from_point, float) - np.asarray(to_point, float), F)]
    )


def quasi_static_torques(
    robot: RobotModel,
    q: np.ndarray,
    wrench_world: np.ndarray,
    point: np.ndarray,
    frame: str | None = None,
) -> np.ndarray:
    """Arm joint torques to hold ``q`` while the gripper applies ``wrench_world`` (quasi-static).

    ``tau = g(q) + J_e(q)^T w_e``: ``g`` from ``pinocchio.computeGeneralizedGravity``
    (the arm, sensor and gripper masses), ``J_e`` the ``LOCAL_WORLD_ALIGNED``
    Jacobian of ``frame`` and ``w_e`` the wrench the gripper exerts on the
    object, moved from ``point`` to the frame origin.

    Parameters
    ----------
    wrench_world : array (6,)
        (F, M) exerted by the gripper on the object, world axes, N and N·m,
        moment about ``point``.
    point : array (3,)
        World point about which the moment is given (e.g. the failure point O).

    Returns
    -------
    numpy.ndarray, (n_arm,)
        Arm joint torques, N·m (model order of ``robot.arm_joints``).
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    q = np.asarray(q, dtype=float)
    fid = model.getFrameId(frame or robot.grasp_frame)
    g = pin.computeGeneralizedGravity(model, data, q)
    Jf = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    pin.framesForwardKinematics(model, data, q)
    w_e = wrench_about_point(wrench_world, point, data.oMf[fid].translation)
    tau = g + Jf.T @ w_e
    return tau[robot.arm_v_indices]


# ---------------------------------------------------------------------------
# Arm feasibility of a candidate grasp
# ---------------------------------------------------------------------------

PATH_SUBSTEPS = 4
"""Sub-steps tried between two checked points of the failure motion when the direct warm-started IK fails."""


def follow_failure_motion(robot, target, axis_world, origin, angles, q, seed):
    """Warm-started IK along the motion about O from ``angles = (from, to)`` (rad), without restarts.

    Only the warm start is used (no random restarts), so the configuration is
    followed continuously along the path and never jumps to another IK branch;
    if the direct step fails, it is walked in :data:`PATH_SUBSTEPS` sub-steps.
    Returns ``(q, "")`` or ``(None, reason)``.
    """
    angle_from, angle_to = angles
    for n_sub in (1, PATH_SUBSTEPS):
        q_k, ok, why = q, True, ""
        for a in np.linspace(angle_from, angle_to, n_sub + 1)[1:]:
            ik = solve_ik(
                robot,
                rotation_about_point(axis_world, a, origin) * target,
                q0=q_k,
                seed=seed,
                restarts=1,
            )
            if not ik.success:
                ok, why = False, ik.reason
                break
            q_k = ik.q
        if ok:
            return q_k, ""
    return None, why


@dataclass(frozen=True)
class ArmFeasibility:
    """Whether the arm can take a candidate grasp and perform its failure motion.

    Attributes
    ----------
    reachable : bool
        IK found the grasp pose within joint limits.
    torque_ok : bool
        Quasi-static torques (gravity + failure wrench) within the torque limits
        at every checked step of the motion.
    motion_ok : bool
        The failure motion stays reachable and inside the joint limits along
        its path (followed by warm-started IK, without jumping to another IK
        branch), and its angle is within the motion limit (Δ or Θ).
    reason : str
        '' when feasible, otherwise the first reason it is not.
    q : numpy.ndarray or None
        Configuration at the grasp pose (None if unreachable).
    max_torque_ratio : float
        max_i |tau_i| / tau_max,i over the path (nan if not computed).
    motion_angle : float
        Rotation about O the failure needs, rad.
    """

    reachable: bool
    torque_ok: bool
    motion_ok: bool
    reason: str
    q: np.ndarray | None = None
    max_torque_ratio: float = float("nan")
    motion_angle: float = 0.0

    @property
    def feasible(self) -> bool:
        return self.reachable and self.torque_ok and self.motion_ok


@dataclass(frozen=True, eq=False)
class ArmCheck:
    """How :func:`arm_feasibility` checks a candidate: the fingers' opening, the points along the
    failure motion, the first IK guess and the seed.

    Attributes
    ----------
    opening : float
        Actuator opening, m per finger (>= 0), for the object's width.
    n_steps : int
        Points checked along the motion (warm-started IK; >= 1).
    q0 : numpy.ndarray, optional
        First IK guess (default: the robot's ready configuration).
    seed : int
        Seed of the IK restarts.
    """

    opening: float = 0.0
    n_steps: int = 6
    q0: np.ndarray | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.opening) and self.opening >= 0):
            raise ValueError(f"opening: expected a finite length >= 0 (m), got {self.opening!r}")
        n = self.n_steps
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"n_steps: expected >= 1, got {n!r}")


def arm_feasibility(
    robot: RobotModel,
    grasp_in_object,
    object_placement,
    failure_wrench: np.ndarray,
    motion: tuple,
    check: ArmCheck | None = None,
) -> ArmFeasibility:
    """Check IK, torques and the failure motion of one candidate grasp (§V.B.3-4, eq. 9).

    Parameters
    ----------
    grasp_in_object : pinocchio.SE3
        Grasp-frame pose in the object frame at the failure point O.
    object_placement : pinocchio.SE3
        World placement of the object frame at O (the object is fixed there).
    failure_wrench : array (6,)
        (F, M) the gripper must exert on the object, object axes, moment about O
        (e.g. ``failure_wrench(...).wrench``), N and N·m.
    motion : (axis, angle, limit)
        The failure motion, as in the ``motions`` of :func:`map_feasibility`: the axis (object
        frame) of the rotation about O that bends or twists, the rotation the failure needs
        (rad; e.g. the angle at failure of the material model, or δ/arm from eq. 7-8), and
        Δ (bending) or Θ (twist) of eq. (9), rad.
    check : ArmCheck, optional
        Opening, points along the motion, first guess and seed (default ``ArmCheck()``).

    Returns
    -------
    ArmFeasibility
    """
    c = ArmCheck() if check is None else check
    motion_axis, motion_angle, motion_limit = motion
    q_init = (
        neutral_configuration(robot, c.opening, ready=True)
        if c.q0 is None
        else gripper_opening_configuration(robot, c.q0, c.opening)
    )
    target = object_placement * grasp_in_object
    ik = solve_ik(robot, target, q0=q_init, seed=c.seed)
    if not ik.success:
        return ArmFeasibility(
            False, False, False, f"grasp pose {ik.reason}", None, float("nan"), motion_angle
        )
    motion_ok = abs(motion_angle) <= motion_limit + 1e-12
    reason = (
        ""
        if motion_ok
        else (
            f"failure motion {math.degrees(motion_angle):.3g} deg exceeds the motion limit {math.degrees(motion_limit):.3g} deg"
        )
    )
    path_ok, path_reason, ratio, torque_reason = _check_motion(
        robot, target, object_placement, failure_wrench, (motion_axis, motion_angle), ik.q, c
    )
    motion_ok = motion_ok and path_ok
    reason = reason or path_reason
    torque_ok = ratio <= 1.0
    if not torque_ok:
        reason = torque_reason if not reason else reason + "; " + torque_reason
    return ArmFeasibility(True, torque_ok, motion_ok, reason, ik.q, ratio, motion_angle)


def _check_motion(robot, target, object_placement, failure_wrench, motion, q, c: ArmCheck):
    """Follow the failure motion ``(axis, angle)`` in ``c.n_steps`` and check the torques at each
    point (see :func:`arm_feasibility`).

    Returns ``(path_ok, path_reason, max_torque_ratio, torque_reason)``.
    """
    import pinocchio as pin

    motion_axis, motion_angle = motion
    n_steps, seed = c.n_steps, c.seed
    R = object_placement.rotation
    w = np.asarray(failure_wrench, dtype=float)
    w_world = np.concatenate([R @ w[:3], R @ w[3:]])
    origin = object_placement.translation
    axis_world = R @ np.asarray(motion_axis, dtype=float)
    limits = robot.arm_effort_limits
    ratio, path_ok, path_reason, torque_reason = 0.0, True, "", ""
    angles = np.linspace(0.0, motion_angle, n_steps + 1)
    for k, angle in enumerate(angles):
        if k > 0:
            q_k, why = follow_failure_motion(
                robot, target, axis_world, origin, (angles[k - 1], angle), q, seed + k
            )
            if q_k is None:
                path_ok = False
                path_reason = f"failure motion leaves the workspace/joint limits at {math.degrees(angle):.3g} deg ({why})"
                break
            q = q_k
        # The wrench turns with the grasped object.
        Rk = pin.AngleAxis(float(angle), axis_world / np.linalg.norm(axis_world)).toRotationMatrix()
        wk = np.concatenate([Rk @ w_world[:3], Rk @ w_world[3:]])
        tau = quasi_static_torques(robot, q, wk, origin)
        r = float(np.max(np.abs(tau) / limits))
        if r > ratio:
            ratio = r
            if r > 1.0 and not torque_reason:
                j = int(np.argmax(np.abs(tau) / limits))
                torque_reason = f"torque {abs(tau[j]):.3g} N·m on {robot.arm_joints[j]} exceeds its limit {limits[j]:.3g} N·m"
    return path_ok, path_reason, ratio, torque_reason


@dataclass(frozen=True, eq=False)
class FeasibilityMap:
    """Arm feasibility of the candidates of a :class:`fracgrasp.QualityMap` (same indexing).

    Attributes
    ----------
    reachable, torque_ok, motion_ok : numpy.ndarray of bool, (n_site, n_az, n_roll)
        ``False`` also where a candidate was not checked (see ``checked``).
    checked : numpy.ndarray of bool
        Candidates evaluated (``every`` may skip some).
    max_torque_ratio : numpy.ndarray of float
    reasons : numpy.ndarray of object (str)
    Q_feasible : numpy.ndarray of float
        The map's Q where the arm can do the job, 0 where it cannot, NaN where unchecked.
    """

    reachable: np.ndarray
    torque_ok: np.ndarray
    motion_ok: np.ndarray
    checked: np.ndarray
    max_torque_ratio: np.ndarray
    reasons: np.ndarray
    Q_feasible: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        return self.reachable & self.torque_ok & self.motion_ok

    def summary(self) -> dict:
        """Counts over the checked candidates."""
        c = self.checked
        return {
            "checked": int(c.sum()),
            "reachable": int((self.reachable & c).sum()),
            "torque_ok": int((self.torque_ok & c).sum()),
            "motion_ok": int((self.motion_ok & c).sum()),
            "feasible": int((self.feasible & c).sum()),
        }


def candidate_grasp_pose(site, azimuth_rad: float, roll_rad: float, toward=(1.0, 0.0, 0.0)):
    """Grasp-frame pose (in the object frame at O) of a planner candidate.

    x along the closing axis (finger 1 on +x, as in the CRS layout), z (the
    approach) perpendicular to the closing axis and to the pad reference axis
    (so roll 0 is a side approach), turned by the roll about the closing axis,
    with the sign that points along ``toward`` (from the robot to the object).
    """
    import pinocchio as pin

    R, t = candidate_grasp_poses(site, [azimuth_rad], [roll_rad], toward)
    return pin.SE3(R[0, 0], t[0, 0])


def candidate_grasp_poses(site, azimuths_rad, rolls_rad, toward=(1.0, 0.0, 0.0)):
    """:func:`candidate_grasp_pose` of every azimuth and roll of a site at once, as arrays.

    Returns ``(R, t)``: rotations (n_az, n_roll, 3, 3) and origins (n_az, n_roll, 3) of the grasp
    frames (in the object frame at O), those of
    :func:`fracgrasp.robots.models.grasp_frame_from_contacts` (to round-off).  The scalar
    products are written out (:func:`_dot3`), not BLAS's, so a pose is the same to the bit
    whichever azimuths and rolls it is computed with and whatever BLAS kernel runs (the
    approach's side is decided by the sign of one of them, which is round-off when the
    approach is perpendicular to ``toward``).
    """
    rolls = [float(r) for r in np.atleast_1d(rolls_rad)]
    cos = np.array([math.cos(r) for r in rolls])[:, None]
    sin = np.array([math.sin(r) for r in rolls])[:, None]
    tw = np.asarray(toward, dtype=float)
    azs = np.atleast_1d(np.asarray(azimuths_rad, dtype=float))
    R_out = np.empty((azs.size, len(rolls), 3, 3))
    t_out = np.empty((azs.size, len(rolls), 3))
    for j, az in enumerate(azs):
        R, t = site.placement(float(az))
        approach = cos * R[:, 1] + sin * R[:, 2]  # (n_roll, 3)
        approach = np.where((_dot3(approach, tw) < 0)[:, None], -approach, approach)
        p1 = R @ site.contacts[0] + t
        p2 = R @ site.contacts[1] + t
        R_out[j], t_out[j] = _frames_from_contacts(p1, p2, approach)
    return R_out, t_out


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Scalar products over the last axis of length 3, in a fixed order (no BLAS kernel)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _frames_from_contacts(p1: np.ndarray, p2: np.ndarray, approaches: np.ndarray):
    """:func:`fracgrasp.robots.models.grasp_frame_from_contacts` of one contact pair and many
    approaches (n, 3): rotations (n, 3, 3) and the common origin broadcast to (n, 3)."""
    x = p1 - p2
    nx = math.sqrt(float(_dot3(x, x)))
    if nx < 1e-9:
        raise ValueError("p1, p2: the two contact points coincide")
    x = x / nx
    z = approaches - _dot3(approaches, x)[:, None] * x
    nz = np.sqrt(_dot3(z, z))
    if np.any(nz < 1e-9):
        bad = approaches[int(np.argmax(nz < 1e-9))]
        raise ValueError(f"approach: {bad} is parallel to the closing line")
    z = z / nz[:, None]
    y = np.empty_like(z)  # cross(z, x)
    y[:, 0] = z[:, 1] * x[2] - z[:, 2] * x[1]
    y[:, 1] = z[:, 2] * x[0] - z[:, 0] * x[2]
    y[:, 2] = z[:, 0] * x[1] - z[:, 1] * x[0]
    R = np.stack([np.broadcast_to(x, z.shape), y, z], axis=-1)
    return R, np.broadcast_to(0.5 * (p1 + p2), z.shape)


@dataclass(frozen=True)
class MapCheck:
    """How :func:`map_feasibility` goes over a planner map: which candidates, and each one's
    :class:`ArmCheck`.

    Attributes
    ----------
    every : int
        Check every ``every``-th candidate (C order; >= 1), to keep maps quick.
    opening : float, optional
        Actuator opening, m per finger (default: half the candidate's contact distance).
    seed : int
        Seed of the IK restarts.
    n_steps : int
        Points checked along each failure motion (>= 1).
    """

    every: int = 1
    opening: float | None = None
    seed: int = 0
    n_steps: int = 3

    def __post_init__(self) -> None:
        e = self.every
        if isinstance(e, bool) or not isinstance(e, int | np.integer) or e < 1:
            raise ValueError(f"every: expected a whole number >= 1, got {e!r}")
        ArmCheck(0.0 if self.opening is None else self.opening, self.n_steps)  # the same checks

    def arm_check(self, opening: float) -> ArmCheck:
        """The :class:`ArmCheck` of a candidate whose half contact distance is ``opening`` (m)."""
        op = opening if self.opening is None else self.opening
        return ArmCheck(op, self.n_steps, None, self.seed)


def map_feasibility(
    robot: RobotModel,
    qmap,
    object_placement,
    motions: dict,
    friction=None,
    wrenches: np.ndarray | None = None,
    check: MapCheck | None = None,
) -> FeasibilityMap:
    """Run :func:`arm_feasibility` over the candidates of a planner map (binding task of each).

    Parameters
    ----------
    qmap : fracgrasp.QualityMap
    object_placement : pinocchio.SE3
        Object frame at O in the world.
    motions : dict task name -> (axis, angle, limit)
        The failure motion of each task: rotation axis (object frame), the
        angle it needs (rad) and its limit Δ or Θ (rad).
    friction : optional
        Friction of the contacts, to compute the full hand wrench (the moment
        of the task plus the force that the least-squeeze contact forces come
        with, which the arm must push with too).  Without it only the task
        wrench is used.
    wrenches : numpy.ndarray, optional
        The hand wrench of each candidate, ``hand_wrenches(qmap, friction)``:
        pass it to check one map with several robots without solving the
        least-squeeze programs again (``friction`` is then not used).
    check : MapCheck, optional
        Which candidates (``every``), the opening, seed and points along each motion
        (default ``MapCheck()``).
    """
    mc = MapCheck() if check is None else check
    every = mc.every
    shape = qmap.Q.shape
    if wrenches is not None and np.shape(wrenches) != shape + (6,):
        raise ValueError(f"wrenches: expected shape {shape + (6,)}, got {np.shape(wrenches)}")
    reach = np.zeros(shape, bool)
    tq = np.zeros(shape, bool)
    mo = np.zeros(shape, bool)
    checked = np.zeros(shape, bool)
    ratio = np.full(shape, np.nan)
    reasons = np.full(shape, "", dtype=object)
    toward = object_placement.translation.copy()
    toward[2] = 0.0
    toward_obj = object_placement.rotation.T @ (toward / max(np.linalg.norm(toward), 1e-12))
    for n, idx in enumerate(np.ndindex(shape)):
        if n % every or int(qmap.binding[idx]) < 0:
            continue
        i, j, k = idx
        site = qmap.sites[i]
        b = int(qmap.binding[idx])
        axis, angle, limit = motions[qmap.task_names[b]]
        wrench = _hand_wrench(qmap, idx, b, friction) if wrenches is None else wrenches[idx]
        pose = candidate_grasp_pose(site, qmap.azimuths_rad[j], qmap.rolls_rad[k], toward_obj)
        half = float(np.linalg.norm(site.contacts[0] - site.contacts[1]) / 2)
        res = arm_feasibility(
            robot, pose, object_placement, wrench, (axis, angle, limit), mc.arm_check(half)
        )
        checked[idx] = True
        reach[idx], tq[idx], mo[idx] = res.reachable, res.torque_ok, res.motion_ok
        ratio[idx] = res.max_torque_ratio
        reasons[idx] = res.reason
    Qf = np.where(checked, np.where(reach & tq & mo, qmap.Q, 0.0), np.nan)
    return FeasibilityMap(reach, tq, mo, checked, ratio, reasons, Qf)


def hand_wrenches(qmap, friction=None, every: int = 1) -> np.ndarray:
    """Hand wrench (N, N·m, object axes, about O) of each candidate that :func:`map_feasibility` checks.

    The binding task's wrench plus, with ``friction``, the force that its
    least-squeeze contact forces come with; NaN where a candidate is skipped
    (``every``) or has no binding task.  Shape ``qmap.Q.shape + (6,)``.
    """
    out = np.full(qmap.Q.shape + (6,), np.nan)
    for n, idx in enumerate(np.ndindex(qmap.Q.shape)):
        b = int(qmap.binding[idx])
        if n % every == 0 and b >= 0:
            out[idx] = _hand_wrench(qmap, idx, b, friction)
    return out


def _hand_wrench(qmap, idx, b: int, friction) -> np.ndarray:
    """Task ``b``'s wrench at candidate ``idx``, plus the force its least-squeeze contact forces come with."""

    wrench = np.asarray(qmap.tasks[b], dtype=float)
    if friction is None:
        return wrench
    site = qmap.sites[idx[0]]
    g = site.world_grasp(friction, qmap.azimuths_rad[idx[1]], qmap.rolls_rad[idx[2]])
    cf = contact_forces(g, wrench, components=qmap.components)
    return np.asarray(cf.wrench, dtype=float) if cf.status != "slip" else wrench


def place_grasp(robot: RobotModel, grasp, axis, opening: float, position, seed: int = 0):
    """Set a two-finger grasp of an object fixed at ``position`` in front of the robot (the §V.B.4 bench).

    The object frame at O has x away from the robot and z up, and the gripper
    approaches along +x: a grasp closing along the object's x would point the
    fingers at the robot, so the grasp and the motion ``axis`` are turned by
    90° about z (fingers closing along y).  When IK reaches the grasp pose, the
    grasp gets the robot's hand Jacobian (world axes turned into the
    object's) and transmission, so that it reports the gripper's actuator
    effort (eq. 12-13).

    Parameters
    ----------
    grasp : fracgrasp.Grasp
        Contacts in the object frame at O.
    axis : array (3,)
        Motion axis, object frame.
    opening : float
        Actuator opening, m per finger.
    position : array (3,)
        O in the robot's base frame, m.

    Returns
    -------
    grasp, axis, object_placement, grasp_in_object
        The turned grasp and axis, the object frame (``pinocchio.SE3``) and
        the grasp-frame pose in it.
    """
    import pinocchio as pin

    placement = pin.SE3(np.eye(3), np.asarray(position, dtype=float))
    Rz = pin.AngleAxis(math.pi / 2, np.array([0.0, 0.0, 1.0])).toRotationMatrix()
    grasp = grasp.moved(Rz, np.zeros(3))
    axis = tuple(Rz @ np.asarray(axis))
    p1, p2 = (np.array(c_.position) for c_ in grasp.contacts)
    g_pose = grasp_frame_from_contacts(p1, p2, np.array([1.0, 0.0, 0.0]))
    ik = solve_ik(
        robot,
        placement * g_pose,
        q0=neutral_configuration(robot, opening, ready=True),
        seed=seed,
    )
    if ik.success:
        J = np.kron(np.eye(2), placement.rotation.T) @ hand_jacobian(robot, ik.q, reference="world")
        grasp = grasp.with_limits(jacobian=J, transmission=robot.transmission)
    return grasp, axis, placement, g_pose


# ---------------------------------------------------------------------------
# Following the failure motion of an experiment
# ---------------------------------------------------------------------------


class FailureMotionFollower:
    """IK along the failure motion of an experiment, with the wrist F/T reading and the joint torques.

    Used by :func:`fracgrasp.experiment.simulation.run_failure_experiment`: at each step
    the grasp pose turns by ``phi`` about ``axis`` (object frame) through O;
    the first step searches with seeded restarts, later ones are warm-started
    from the previous configuration.

    Parameters
    ----------
    robot : fracgrasp.robots.models.RobotModel
    object_placement : pinocchio.SE3
        Object frame at O in the world.
    grasp_in_object : pinocchio.SE3
        Grasp-frame pose in the object frame.
    axis : array (3,)
        Motion axis, object frame (unit).
    opening : float
        Actuator opening, m per finger.
    seed : int
        Seed of the IK restarts.
    """

    def __init__(self, robot, object_placement, grasp_in_object, axis, opening, seed):
        if object_placement is None or grasp_in_object is None:
            raise ValueError("object_placement and grasp_in_object are needed with a robot")
        self.robot = robot
        self.O = object_placement
        self.target0 = object_placement * grasp_in_object
        self.axis_world = object_placement.rotation @ axis
        self.seed = seed
        self.q = None
        self.opening = opening
        self.last_reason = ""

    def follow(self, phi: float, wrench_object):
        """Configuration, F/T reading (sensor frame), arm torques, torque ratio and success at rotation ``phi``.

        ``wrench_object`` is the hand's wrench on the object at O, object axes (N, N·m).
        Returns ``(q, ft, tau, ratio, ok)``; ``ok`` False (and ``last_reason``) when IK fails.
        """
        robot = self.robot
        motion = rotation_about_point(self.axis_world, phi, self.O.translation)
        target = motion * self.target0
        q0 = (
            self.q if self.q is not None else neutral_configuration(robot, self.opening, ready=True)
        )
        ik = solve_ik(robot, target, q0=q0, seed=self.seed, restarts=1 if self.q is not None else 8)
        if not ik.success:
            self.last_reason = ik.reason
            return None, None, None, np.nan, False
        self.q = ik.q
        # Hand wrench at O: object frame -> world, turned with the grasped part.
        R = motion.rotation @ self.O.rotation
        w_world = np.concatenate([R @ wrench_object[:3], R @ wrench_object[3:]])
        tau = quasi_static_torques(robot, ik.q, w_world, self.O.translation)
        ratio = float(np.max(np.abs(tau) / robot.arm_effort_limits))
        ft = np.full(6, np.nan)
        if robot.ft_frame:
            # Tool gravity compensated (as a sensor with a tool-load model reports):
            # the tool pushes on the sensor with the object's reaction, -w.
            S = frame_placement(robot, ik.q, robot.ft_frame)
            w_s = wrench_about_point(-w_world, self.O.translation, S.translation)
            ft = np.concatenate([S.rotation.T @ w_s[:3], S.rotation.T @ w_s[3:]])
        return ik.q, ft, tau, ratio, True
