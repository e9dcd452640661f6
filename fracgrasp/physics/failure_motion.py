"""The failure motion of §V.B.4 in MuJoCo (issue 9 §4): squeeze, turn the hand about O, break or slip.

The grasped part is a body hinged at the failure point O by three hinges (the object's x, y
and z axes at O) whose springs are the stiffnesses of eq. (7)-(8) read as rotations,
``k_b = M_b / bend_angle`` and ``k_t = M_t / twist`` (:func:`fracgrasp.bend_angle`,
:func:`fracgrasp.twist_angle`); the fingertips are those of :mod:`fracgrasp.physics.simulation`, on
slides mounted on a hand hinged at O and turned by a stiff position servo.  The hand first squeezes with the grasp's
normal-force limit, then turns about the task's moment axis at O, as in Fig. 1 and §V.B.4.
At every step MuJoCo's joint reaction at O (the spring moments ``qfrc_spring``) gives
``M_b = |(M_x, M_y)|`` and ``M_t = M_z`` (the stem along z), and fracgrasp's criterion
(:func:`fracgrasp.fails`) decides whether the object has failed.

Outcomes: ``'broke'`` (the criterion is reached), ``'slipped'`` (the part lags the hand by more
than :data:`SLIP_LAG_FRACTION` of the predicted failure rotation: the grasp turns on the
object), ``'motion_limit'`` (the hand reached ``max_angle`` first).  The prediction of
eq. (14) is ``Q >= 1``: breaks without slipping.

The truss (:func:`truss_case`): a crop in a scene that fails at the peduncle, O₂ (Fig. 4), is
simulated in a frame at O₂ with z along the peduncle, the part hinged there on the peduncle's
springs, the grasped fruit or peduncle as a ``"placed"`` shape with its lever arm from O₂, and
the truss's weight as a constant ``load_moment`` the springs carry from the start.

The fingertips are force controlled, so both hold the commanded squeeze; the planner's Q lets
each normal force be anything up to the limit, so its optimum may push with one finger while the
support at O reacts the push.  :func:`squeeze_quality` is Q with the normal forces held at the
squeeze; where the two differ (a long lever arm), MuJoCo follows it.

Settings: the part's inertia is set so its natural period on the springs is at least
:data:`PERIOD_STEPS` time steps (and at least the fingertips' inertia about O), lightly damped
(:data:`STEM_DAMPING_RATIO`), and the hand turns to the predicted
failure rotation in :data:`TURN_STEPS` steps -- slow against that period, so the motion is
quasi-static as the paper's experiment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.optimize import linprog

from ..crop.models import crop_models, fruit_model, strategy_tasks
from ..crop.table import load_crops
from ..experiment.failurelogs import failure_log_row, header_vector, section_header
from ..experiment.simulation import ExperimentTrace
from ..friction.anisotropic import load_friction_table
from ..friction.elliptic import EllipticFriction
from ..grasping.conic import socp_max_wrench
from ..grasping.grasp import Grasp, antipodal_grasp
from ..grasping.planner import Beam, Fruit
from ..grasping.quality import force_program
from ..harvest.plan import plan_harvest
from ..mechanics import materials as mt
from ..mechanics.failure import moment_index, paper_failure_wrench, paper_motion_limits
from ..mechanics.sections import paper_sections
from ..mechanics.stiffness import bend_angle, twist_angle
from ..scene.failure_point import scene_failure, scene_map
from ..scene.plant import load_scene
from . import simulation as physics

__all__ = [
    "FailureMotion",
    "PERIOD_STEPS",
    "SLIP_LAG_FRACTION",
    "SQUEEZE_STEPS",
    "TRUSS_MAP_SIZE",
    "TURN_STEPS",
    "confusion_table",
    "crop_case",
    "failure_motion_trace",
    "map_cases",
    "paper_case",
    "paper_shape",
    "run_case",
    "run_cases",
    "simulate_failure_motion",
    "squeeze_quality",
    "squeezed",
    "truss_case",
]

HAND_STIFFNESS_RATIO: float = 1e3
"""Stiffness of the hand's position servo about O, relative to the part's springs (its lag is
then 1e-3 of the part's rotation)."""

PERIOD_STEPS: int = 50
"""Natural period of the part on its eq. (7)-(8) springs, in time steps (sets its inertia)."""

TURN_STEPS: int = 2000
"""Time steps for the hand to turn through the predicted failure rotation (quasi-static)."""

STEM_DAMPING_RATIO: float = 0.1
"""Damping ratio of the part on its springs: light, so that the damping moment of the turn,
``2 zeta / (pi TURN_PER_PERIOD)`` of the spring moment (0.6 %), stays out of the contact
forces the log records (critical damping put 3 % there)."""

CRITERION_TOL: float = 1e-6
"""Relative tolerance on the joint reaction when testing the failure criterion: a task on the
boundary of the motion limits (an active Δ or Θ in eq. 9) fails exactly at the limit."""

HOLD_STEPS: int = 200
"""Time steps the hand holds at the motion limit before the run ends as ``'motion_limit'``."""

TURN_PER_PERIOD: float = 10.0
"""At least this many periods of the part's slowest mode for the turn to the failure rotation."""

SQUEEZE_STEPS: int = 400
"""Time steps of the squeeze before the hand turns."""

SLIP_LAG_FRACTION: float = 0.01
"""Lag of the part behind the hand, as a fraction of the predicted failure rotation, beyond
which the grasp has slipped (an elastic contact lags by ~1e-6 of it)."""

LOG_EVERY: int = 20
"""Time steps between logged samples of the trace."""

OUTCOME_CHUNKS: int = 10
"""Chunks of :data:`LOG_EVERY` steps whose outcome (:func:`_first_outcome`) is read at once: once
per chunk, that reading cost as much as the chunk's steps (issue 21).  A run then steps up to
``OUTCOME_CHUNKS - 1`` chunks past its end before going back to it; the outcome, the rows and
the final state are those of reading every chunk."""

OUTCOMES = ("broke", "slipped", "motion_limit")


@dataclass(frozen=True, eq=False)
class FailureMotion:
    """One simulated failure motion.

    Attributes
    ----------
    outcome : str
        ``'broke'``, ``'slipped'`` or ``'motion_limit'``.
    reason : str
    angle : float
        Hand rotation about O when the run ended, rad.
    moment : ndarray (3,)
        MuJoCo's joint reaction at O then (spring moments about x, y, z), N·m.
    predicted_rotation : float
        Rotation at which the task wrench is reached if nothing slips, rad.
    rows : list of dict
        Log samples (:func:`fracgrasp.experiment.failurelogs.failure_log_row`).
    grasp : Grasp
    axis : ndarray (3,)
    """

    outcome: str
    reason: str
    angle: float
    moment: np.ndarray = field(repr=False)
    predicted_rotation: float
    rows: list = field(repr=False)
    grasp: Grasp = field(repr=False)
    axis: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, got {self.outcome!r}")


def _stiffness(material, section, length) -> tuple[float, float]:
    """Rotational stiffnesses at O from eq. (7)-(8), N·m/rad (bending, torsion)."""
    k_b = 1.0 / bend_angle(1.0, material, section, length)
    tw = twist_angle(1.0, material, section, length)
    if tw is None or not math.isfinite(tw) or tw <= 0:
        raise ValueError(
            f"material {material.name!r}: the torsional stiffness of eq. (8) needs a shear "
            "modulus (Poisson's ratio); set it in the material"
        )
    return k_b, 1.0 / tw


def _model(grasp, shape, k_b, k_t, axis, load=None):
    dt = physics.TIMESTEP
    omega = 2 * math.pi / (PERIOD_STEPS * dt)
    # The part is at least as heavy about O as the fingertips that squeeze it (a lighter one on
    # a soft stem is kicked loose by the squeeze), and the servo must beat springs and tips.
    i_tips = physics.BODY_MASS * sum(
        float(np.sum(np.cross(axis, c.position) ** 2)) for c in grasp.contacts
    )
    inertia = max(max(k_b, k_t) / omega**2, i_tips)
    kp = max(HAND_STIFFNESS_RATIO * max(k_b, k_t), omega**2 * i_tips)
    i_h = kp / omega**2
    hand = (axis, i_h, kp, 2 * math.sqrt(kp * (i_h + i_tips)))
    # a constant load on the part (the truss's weight) is carried by the springs at rest: their
    # reference is shifted by -load / k, so the part rests in the grasp's pose with it applied
    # (MJCF reads springref in degrees)
    ref = np.zeros(3) if load is None else -np.asarray(load, dtype=float) / [k_b, k_b, k_t]
    joints = "".join(
        f'<joint name="hinge_{a}" type="hinge" axis="{ax}" pos="0 0 0" stiffness="{k:.17g}" '
        f'springref="{math.degrees(r):.17g}" damping="{2 * STEM_DAMPING_RATIO * math.sqrt(k * inertia):.17g}"/>'
        for a, ax, k, r in zip(
            "xyz", ("1 0 0", "0 1 0", "0 0 1"), (k_b, k_b, k_t), ref, strict=True
        )
    )
    xml = physics.grasp_mjcf(
        grasp, shape, "moment", object_joints=joints, object_inertia=inertia, hand=hand
    )
    base = physics.build_grasp_model(grasp, shape, "moment")  # checks shape, contacts, ellipses
    model = mujoco.MjModel.from_xml_string(xml)
    model.pair_friction[:] = base.model.pair_friction  # pairs in the same order, ellipses aligned
    ids = [
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"tip{i}")
        for i in range(grasp.n_contacts)
    ]
    period = 2 * math.pi * math.sqrt(inertia / min(k_b, k_t)) / dt  # slowest mode, steps
    return period, physics.GraspModel(
        model, grasp, "moment", base.size, tuple(ids), base.object_geoms, np.arange(3),
        base.tangent_angles,
    )  # fmt: skip


def simulate_failure_motion(
    grasp: Grasp,
    shape,
    stem: tuple,
    task_moment,
    max_angle: float,
    load_moment=None,
) -> FailureMotion:
    """Squeeze with ``grasp.max_normal_force``, then turn the hand about O until break or slip.

    Parameters
    ----------
    grasp : Grasp
        Contacts relative to O, with the squeeze as ``max_normal_force`` (N).
    shape : dict, Beam or Fruit
        The grasped part (:func:`fracgrasp.physics.simulation.shape_geoms`).
    stem : (material, section, length)
        The stem at O: its Table 1 material, its section, and the gauge length l of eq. 7-8, m.
    task_moment : array_like (3,)
        The failure wrench's moment at O (``w_y[3:]``), N·m: the hand turns about the axis
        ``K^-1 m_y`` that loads the stem with it (``K = diag(k_b, k_b, k_t)``).
    max_angle : float
        Motion limit of the hand, rad (Δ as a bend angle, or Θ).
    load_moment : array_like (3,), optional
        A constant moment at O on the part, N·m (the weight of a truss about O₂, which MuJoCo's
        zero gravity leaves out): applied throughout and carried by the springs from the start,
        so the stem fails when ``load_moment + task_moment`` reaches the criterion.
    """
    if grasp.max_normal_force is None:
        raise ValueError("grasp.max_normal_force must be set: it is the squeeze")
    material, section, length = stem
    m_y = np.asarray(task_moment, dtype=float).reshape(3)
    if not np.all(np.isfinite(m_y)) or np.linalg.norm(m_y) == 0:
        raise ValueError(f"task_moment must be a non-zero 3-vector (N·m), got {task_moment!r}")
    k_b, k_t = _stiffness(material, section, length)
    K = np.array([k_b, k_b, k_t])
    # The hand turns about the axis whose rotation loads the springs with w_y: K^-1 m_y (a
    # combined bend-and-twist task is not turned about its own moment axis, since k_b != k_t).
    theta_f = float(np.linalg.norm(m_y / K))  # rotation at which the part carries w_y
    axis = (m_y / K) / theta_f
    period, gm = _model(grasp, shape, k_b, k_t, axis, load_moment)
    turn_steps = max(TURN_STEPS, int(TURN_PER_PERIOD * period))
    m, d = gm.model, mujoco.MjData(gm.model)
    if load_moment is not None:
        d.xfrc_applied[1, 3:] = np.asarray(load_moment, dtype=float)  # body 1: the part, COM at O
    n_c, squeeze, tips = grasp.n_contacts, grasp.max_normal_force, d.ctrl[: grasp.n_contacts]
    for k in range(1, SQUEEZE_STEPS + 1):
        tips[:] = min(2.0 * k / SQUEEZE_STEPS, 1.0) * squeeze
        mujoco.mj_step(m, d)
    rate = theta_f / turn_steps
    index = moment_index(material, section)  # the criterion, its stresses per unit moment once
    turn = _Turn(m, d, n_c, (rate, max_angle))
    rows: list = []
    while True:
        # OUTCOME_CHUNKS chunks of LOG_EVERY steps (to the next log step), each with only the
        # pose and the joint reaction recorded and its log row; the outcome of every step is then
        # found at once, and the chunk where one is reached is stepped again to it (the same
        # steps, from its saved state, its row and what follows dropped), where the outcome is
        # decided as it always was, one step at a time
        hold, marks, steps = turn.hold, [], []
        for _ in range(OUTCOME_CHUNKS):
            marks.append((turn.save(), turn.position(), len(rows)))
            steps.append(turn.chunk(LOG_EVERY - turn.k % LOG_EVERY))
            turn.hold += int(np.sum(steps[-1][0] >= max_angle))
            rows.append(_log_row(gm, d, d.xmat[1].reshape(3, 3), turn.phi))
        first = _first_outcome(
            index, [np.concatenate(x) for x in zip(*steps, strict=True)], axis, theta_f,
            (max_angle, hold),
        )  # fmt: skip
        if first is None:
            continue
        c = 0
        while first >= len(steps[c][0]):  # the chunk of that step, and the step within it
            first -= len(steps[c][0])
            c += 1
        state, start, n_rows = marks[c]
        del rows[n_rows:]
        turn.restore(state, start)
        for _ in range(first + 1):
            turn.chunk(1)
            hand, moment = float(d.qpos[3]), -d.qfrc_spring[:3].copy()
            rot = d.xmat[1].reshape(3, 3)
            if turn.k % LOG_EVERY == 0:
                rows.append(_log_row(gm, d, rot, turn.phi))
            outcome = _outcome(index, moment, hand, _rotation_about(rot, axis), theta_f)
            if outcome is None and hand >= max_angle:  # at the limit, then held
                turn.hold += 1
                if turn.hold > HOLD_STEPS:
                    outcome = (
                        "motion_limit",
                        f"hand reached {math.degrees(max_angle):.4g} deg before failure",
                    )
            if outcome is not None:
                rows.append(_log_row(gm, d, rot, turn.phi))
                return FailureMotion(
                    outcome[0], outcome[1], hand, moment, theta_f, rows, grasp, axis
                )
        # the fast reading saw an outcome the step-by-step one did not (round-off at a
        # threshold): go on from here


class _Turn:
    """The hand's turn, step by step: ``phi`` grows by ``rate`` while the hand is short of
    ``max_angle`` (the limit is on the hand's rotation, not the servo's command)."""

    def __init__(self, m, d, n_c: int, schedule) -> None:
        self.m, self.d, self.n_c = m, d, n_c
        self.rate, self.max_angle = schedule
        self.phi, self.k, self.hold, self.hand = 0.0, 0, 0, 0.0
        self.spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self.n_state = mujoco.mj_stateSize(m, self.spec)
        # views into MjData's buffers (they never move)
        self.qpos, self.spring, self.quat = d.qpos, d.qfrc_spring[:3], d.xquat[1]

    def save(self) -> np.ndarray:
        state = np.empty(self.n_state)
        mujoco.mj_getState(self.m, self.d, state, self.spec)
        return state

    def position(self) -> tuple:
        return self.phi, self.k, self.hold, self.hand

    def restore(self, state, position) -> None:
        mujoco.mj_setState(self.m, self.d, state, self.spec)
        self.phi, self.k, self.hold, self.hand = position

    def chunk(self, n: int):
        """``n`` steps; per step the hand's rotation, the joint reaction at O (what the support
        reacts: minus the spring moments) and the part's orientation (quaternion)."""
        hands, moments, quats = np.empty(n), np.empty((n, 3)), np.empty((n, 4))
        m, d, ctrl, qpos, step = self.m, self.d, self.d.ctrl, self.qpos, mujoco.mj_step
        spring, quat, n_c, rate, limit = self.spring, self.quat, self.n_c, self.rate, self.max_angle
        phi, hand = self.phi, self.hand
        for i in range(n):
            if hand < limit:
                phi += rate
            ctrl[n_c] = phi
            step(m, d)
            hand = hands[i] = qpos[3]  # after the part's three hinges
            moments[i] = spring
            quats[i] = quat
        self.phi, self.hand = phi, float(hand)
        self.k += n
        return hands, -moments, quats


def _first_outcome(index, steps, axis, theta_f, limit):
    """Index of the first of a chunk's steps at which a run ends (broke, slipped or, held at the
    motion limit past :data:`HOLD_STEPS`), or None: :func:`_outcome` for all of them at once.
    ``steps`` is ``(hands, moments, quaternions)`` of :meth:`_Turn.chunk`; ``limit`` is
    ``(max_angle, steps held there so far)``."""
    hands, moments, quats = steps
    max_angle, hold = limit
    tol = 1 + CRITERION_TOL
    broke = (
        np.asarray(index(np.hypot(moments[:, 0], moments[:, 1]) * tol, np.abs(moments[:, 2]) * tol))
        >= 1.0
    )
    part = 2.0 * np.arctan2(quats[:, 1:] @ axis, quats[:, 0])
    ended = broke | (hands - part > SLIP_LAG_FRACTION * theta_f)
    held = (hands >= max_angle) & ~ended
    ended |= held & (hold + np.cumsum(held) > HOLD_STEPS)
    return int(np.argmax(ended)) if ended.any() else None


def _rotation_about(rot, axis) -> float:
    """Rotation angle of the part about ``axis`` (rad) from its orientation matrix."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    return 2.0 * math.atan2(float(quat[1:] @ axis), float(quat[0]))


def _outcome(index, moment, phi, part, theta_f):
    """``(outcome, reason)`` or None; ``index`` is the stem's failure index g(M_b, M_t)
    (:func:`fracgrasp.mechanics.failure.moment_index`), ``phi`` the hand's rotation, ``part`` the
    part's."""
    M_b, M_t = math.hypot(moment[0], moment[1]), abs(moment[2])
    if index(M_b * (1 + CRITERION_TOL), M_t * (1 + CRITERION_TOL)) >= 1.0:
        return "broke", (
            f"failure criterion reached at {math.degrees(phi):.4g} deg "
            f"(M_b = {M_b:.4g}, M_t = {M_t:.4g} N·m)"
        )
    if phi - part > SLIP_LAG_FRACTION * theta_f:
        return "slipped", (
            f"the part lags the hand by {math.degrees(phi - part):.3g} deg at "
            f"{math.degrees(phi):.4g} deg (M_b = {M_b:.4g}, M_t = {M_t:.4g} N·m)"
        )
    return None


def _log_row(gm, d, rot, phi) -> dict:

    local, _ = physics.tip_forces(gm, d, rot)
    return failure_log_row(d.time, phi, "load", local, status="ok")


def failure_motion_trace(result: FailureMotion, material: str = "", section=None):
    """The run as an :class:`fracgrasp.experiment.failurelogs.ExperimentTrace` marked simulated (MuJoCo), to
    write with :func:`fracgrasp.experiment.failurelogs.write_failure_log` in the format of
    ``data/experiment_logs``."""
    import pandas as pd

    meta = {
        "simulated": "yes",
        "simulator": f"mujoco {mujoco.__version__} (fracgrasp.physics.failure_motion)",
        "material": material,
        "mode": "twist" if abs(result.axis[2]) > 0.5 else "bend",
        "axis_object": header_vector(result.axis),
        "n_contacts": str(result.grasp.n_contacts),
        "components": "moment",
        "outcome": result.outcome,
    }
    for i, c in enumerate(result.grasp.contacts, start=1):
        meta[f"contact{i}_position_m"] = header_vector(c.position)
        meta[f"contact{i}_normal"] = header_vector(c.normal)
        meta[f"contact{i}_tangent"] = header_vector(c.tangent)
    if section is not None:
        meta.update(section_header(section))
    data = pd.DataFrame(result.rows)
    data = data[[c for c in data.columns if not (c.startswith("ft_") or c.startswith("tau_"))]]
    return ExperimentTrace(
        data=data, metadata=meta, true_moment=np.zeros(len(data)), status=("ok",) * len(data),
        slipped=result.outcome == "slipped", reason=result.reason,
    )  # fmt: skip


# -- the paper's cases and the confusion table --------------------------------------------------
PAPER_GRASPS = {
    "steel": (0.003, (0.0, 0.0, 0.005)),
    "wood": (0.0035, (0.0, 0.0, 0.030)),
    "tomato": (0.035, (0.0, 0.0, -0.045)),
}
"""Half-width (m) and centre (m, from O) of the CRS grasp of each paper object (§V.B.3-4): Steel
5 mm and Wood 30 mm above O, the Tomato across its body's equator (stem 10 mm, data/crops.csv)."""


def paper_shape(name: str):
    """The planner's object of a paper case: Steel/Wood beams, the Tomato fruit."""

    if name == "steel":
        return Beam("circle", 0.003, 0.005, "steel")
    if name == "wood":
        return Beam("square", 0.007, 0.030, "wood")
    if name == "tomato":
        return Fruit(0.035, 0.0015, 0.010)
    raise ValueError(f"name must be 'steel', 'wood' or 'tomato', got {name!r}")


def paper_case(name: str, quality: float, grasp_center=None) -> dict:
    """A paper object grasped by the CRS fingers, squeezed so that the predicted Q is ``quality``.

    MuJoCo cannot express Table 2's ``u^T M u`` model, so prediction and simulation both use
    the ellipse through its pad-axis values, ``EllipticFriction(mxx, myy)`` (``mxy`` dropped,
    |mxy| <= 0.027), on the collider's contact axes.  Q is linear in the squeeze, so the
    normal force is ``quality ||w_y|| / s_1`` with ``s_1`` the exact-cone maximal wrench at 1 N.
    """

    table = load_friction_table()[name]
    half, centre = PAPER_GRASPS[name]
    centre = centre if grasp_center is None else grasp_center
    friction = EllipticFriction(table.mxx, table.myy, 0.0)
    g1 = antipodal_grasp(half, friction, center=centre, max_normal_force=1.0)
    wy = paper_failure_wrench(name)
    s1 = socp_max_wrench(g1, wy.wrench, "moment")
    delta, theta = paper_motion_limits(name)
    return {
        "case": f"{name} Q={quality:g}",
        "object": name,
        "Q": float(quality),
        "grasp": g1.with_limits(max_normal_force=quality * wy.norm / s1),
        "shape": paper_shape(name),
        "material": mt.load_materials()[name],
        "section": paper_sections()[name],
        "length": wy.length,
        "task_moment": wy.wrench[3:],
        "max_angle": theta if wy.mode == "torsion" else delta,
    }


def squeeze_quality(grasp: Grasp, task_moment) -> float:
    """Q (eq. 14) with every normal force held at the squeeze ``grasp.max_normal_force``, as the
    failure motion's force-controlled fingertips hold it (N): the largest ``s`` with
    ``G f = s m_y / ||m_y||`` on the moment rows and each ``f_n`` equal to its squeeze, in a dense
    conservative pyramid (:data:`fracgrasp.physics.simulation.REFERENCE_SIDES` sides, within 0.12 % of the
    exact cones), over ``||m_y||``.  The planner's Q lets each normal force take any value up to
    the limit, so one finger may push the part while the support at O reacts the force; a long
    lever arm (a truss grasped far from O₂) makes that push worth much more than friction.
    """

    if grasp.max_normal_force is None:
        raise ValueError("grasp.max_normal_force must be set: it is the squeeze")
    squeeze = np.broadcast_to(np.asarray(grasp.max_normal_force, dtype=float), (grasp.n_contacts,))
    m_y = np.asarray(task_moment, dtype=float).reshape(3)
    dense = grasp.with_limits(n_sides=physics.REFERENCE_SIDES, conservative_cones=True)
    prog = force_program(dense)
    n_a = prog.W.shape[1]
    c = np.zeros(n_a + 1)
    c[-1] = -1.0
    a_eq = np.vstack([
        np.hstack([prog.W[3:], -(m_y / np.linalg.norm(m_y))[:, None]]),
        np.hstack([prog.normal, np.zeros((prog.normal.shape[0], 1))]),
    ])  # fmt: skip
    b_eq = np.concatenate([np.zeros(3), squeeze])
    res = linprog(c, A_eq=a_eq, b_eq=b_eq, bounds=[(0, None)] * (n_a + 1), method="highs")
    return float(res.x[-1]) / float(np.linalg.norm(m_y)) if res.status == 0 else 0.0


def run_case(case: dict) -> dict:
    """:func:`simulate_failure_motion` of a :func:`paper_case`, as a row of the confusion table."""
    stem = (case["material"], case["section"], case["length"])
    res = simulate_failure_motion(
        case["grasp"], case["shape"], stem, case["task_moment"], case["max_angle"],
        case.get("load_moment"),
    )  # fmt: skip
    # eq. (9) infeasible within the motion limits: the planner reports it, and no grasp can break
    # the stem before the limit, whatever Q says about the grasp's strength
    feasible = case.get("task_feasible", True)
    predicted = "motion_limit" if not feasible else ("broke" if case["Q"] >= 1.0 else "slipped")
    q_eq = squeeze_quality(case["grasp"], case["task_moment"])
    return {
        "case": case["case"], "object": case["object"], "Q": case["Q"], "predicted": predicted,
        "simulated": res.outcome, "agree": predicted == res.outcome, "reason": res.reason,
        "Q_equal_squeeze": q_eq, "result": res,
    }  # fmt: skip


def run_cases(cases: list, processes: int = 1) -> list:
    """:func:`run_case` of every case, in order; ``processes`` > 1 spreads them over that many
    worker processes (:func:`fracgrasp.physics.simulation.worker_pool`: the agreement study's).
    The crop cases run up to ~6 s each (a motion limit reached), so ``make reproduce``, where
    notebook 09 ends last and alone, gains a core."""
    if processes > 1 and len(cases) > 1:
        return physics.worker_pool(processes).map(run_case, cases, chunksize=1)
    return [run_case(c) for c in cases]


def confusion_table(rows, band=(0.9, 1.1)):
    """Prediction (Q >= 1: breaks; an infeasible eq. (9): motion limit) against the simulated
    outcome, and the accuracy outside ``band``.

    Returns ``(table, accuracy, disagreements)``: a pandas crosstab, the fraction of cases with
    Q outside ``band`` whose outcome was predicted, and the rows that disagree.
    """
    import pandas as pd

    df = pd.DataFrame([{k: v for k, v in r.items() if k != "result"} for r in rows])
    table = pd.crosstab(df.predicted, df.simulated)
    outside = df[(df.Q < band[0]) | (df.Q > band[1])]
    accuracy = float(outside.agree.mean()) if len(outside) else float("nan")
    return table, accuracy, df[~df.agree]


def _mujoco_friction(grasp: Grasp, shape) -> Grasp:
    """The grasp with friction MuJoCo can express: isotropic as it is; an eq. (10) model as the
    ellipse through its values on the collider's contact tangents (MuJoCo fixes that frame)."""

    if all(c.friction.mxy == 0 and c.friction.mxx == c.friction.myy for c in grasp.contacts):
        return grasp
    angles = physics.mujoco_tangent_angles(grasp, shape, "moment")
    contacts = []
    for c, a in zip(grasp.contacts, angles, strict=True):
        f = c.friction
        ell = EllipticFriction(float(f.mu(a)), float(f.mu(a + math.pi / 2)), float(a))
        contacts.append(type(c)(c.position, c.normal, c.tangent, ell, c.torsion))
    return grasp.with_limits(contacts=tuple(contacts))


def _rotation_limit(p, axis) -> float:
    """Largest hand rotation about ``axis`` (rad) within the crop's Δ (bend angle) and Θ."""
    lim = p.motion_limits()
    bend = lim.get("max_bend_angle")
    if bend is None and lim.get("max_deflection") is not None:
        bend = 2.0 * lim["max_deflection"] / p.stem_length  # slope of a constant-moment beam
    out = math.inf
    a_b, a_t = math.hypot(axis[0], axis[1]), abs(axis[2])
    if bend is not None and a_b > 1e-12:
        out = min(out, bend / a_b)
    if lim.get("max_twist") is not None and a_t > 1e-12:
        out = min(out, lim["max_twist"] / a_t)
    return out


def crop_case(name: str, crops: dict | None = None) -> dict:
    """A row of ``data/crops.csv``: its recommended grasp at the crop's finger limit, the
    recommended strategy's task, and the predicted Q with the friction MuJoCo simulates
    (exact cones, :func:`fracgrasp.socp_max_wrench`).  Only a row whose stem is the uniform beam
    (``failure_model = 'uniform'``): the simulated stem breaks by that criterion.  ``crops`` is
    the table of :func:`fracgrasp.crop.table.load_crops` (read here when not given; a caller
    with many rows reads it once: it checks every row's rig logs, ~0.4 s)."""

    p = (load_crops() if crops is None else crops)[name]
    if p.failure_model != "uniform":
        raise ValueError(
            f"crop {name!r}: its stem is an {p.failure_model} joint (failure_model), and the failure "
            "motion breaks the stem by the uniform beam's criterion only (mechanics.failure)"
        )
    plan = plan_harvest(crop_models(p), arm=False, strategies="paper")  # moment tasks only
    if plan.grasp is None:
        raise ValueError(f"crop {name!r}: no recommended grasp ({plan.unavailable})")
    assert plan.strategy is not None and plan.recommendation is not None  # set with the grasp
    shape = fruit_model(p)
    grasp = _mujoco_friction(plan.grasp, shape)
    w = strategy_tasks(plan.task)[plan.strategy]
    q = socp_max_wrench(grasp, w, "moment") / float(np.linalg.norm(w[3:]))
    axis = w[3:] / np.linalg.norm(w[3:])
    return {
        "case": f"crop {name} ({plan.strategy})", "object": name, "Q": float(q),
        "Q_planner": float(plan.recommendation.ratio), "grasp": grasp, "shape": shape,
        "task_feasible": bool(plan.task.feasible),
        "material": p.material(), "section": p.section(), "length": p.stem_length,
        "task_moment": w[3:], "max_angle": _rotation_limit(p, axis),
    }  # fmt: skip


def map_cases(name: str, n: int, seed: int = 0, q_range=(0.2, 5.0)) -> list:
    """A stratified sample of Fig. 9 candidates of a paper object: ``n`` sites along the beam (or
    the Tomato's stem and equator), each squeezed to a Q drawn log-uniformly within its own
    stratum of ``q_range``."""

    rng = np.random.default_rng(seed)
    shape = paper_shape(name)
    if isinstance(shape, Beam):
        centres = [(0.0, 0.0, float(z)) for z in shape.length * np.arange(1, n + 1) / n]
    else:
        centres = [PAPER_GRASPS["tomato"][1]] * n
    edges = np.geomspace(q_range[0], q_range[1], n + 1)
    out = []
    for i, c in enumerate(centres):
        q = float(np.exp(rng.uniform(np.log(edges[i]), np.log(edges[i + 1]))))
        case = paper_case(name, q, grasp_center=c)
        case["case"] = f"{name} Fig. 9 site {i + 1} (z = {1e3 * c[2]:.1f} mm) Q={q:.3g}"
        out.append(case)
    return out


# -- the truss: failure at the peduncle, O2 (Fig. 4) ------------------------------------------------
TRUSS_MAP_SIZE: tuple = (6, 4)
"""``(n_positions, n_orientations)`` of the truss map the truss case picks its grasp from (coarse:
the full crop map of a truss has ~3e4 candidates, 35 s here)."""


def _beam_frame(axis) -> np.ndarray:
    """Rows of a right-handed frame with z along the peduncle ``axis`` (the hinges' frame at O₂;
    bending is isotropic about z, so x is any direction across it)."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-9 else np.array([1.0, 0.0, 0.0])
    return np.array([x, np.cross(z, x), z])


def _truss_part(plant, name: str, R) -> dict:
    """The grasped scene shape, in the frame at O₂ with rows ``R``, as a ``"placed"`` shape."""
    shape = next(s for s in plant.shapes if s.name == name)
    if shape.kind == "cylinder":  # the peduncle: centred on its axis
        geom = {"type": "cylinder", "size": [shape.size[0], shape.size[1] / 2]}
    elif shape.kind in ("sphere", "ellipsoid"):
        geom = {"type": shape.kind, "size": list(shape.size)}
    else:
        raise ValueError(f"truss part {name!r}: a {shape.kind} is not a graspable part here")
    geom["pos"] = (R @ (np.asarray(shape.center) - plant.origin)).tolist()
    geom["zaxis"] = (R @ shape.rotation[:, 2]).tolist()  # its local z (an ellipsoid: a = b)
    return {"kind": "placed", "geoms": [geom]}


def truss_case(name: str, scene_name: str = "truss_harvest", quality=None, **changes) -> dict:
    """A crop row in a truss scene that fails at the peduncle, O₂ (Fig. 4), for the confusion table.

    Eq. (9) at O₂ with the peduncle's section and lever (:func:`fracgrasp.scene.failure_point.scene_failure`,
    the crop's material and limits, ``changes`` replacing crop fields first, e.g. ``max_twist``
    in rad); the best grasp of the truss map (:data:`TRUSS_MAP_SIZE`; the peduncle and every fruit,
    lever arms from O₂) at the crop's finger limit, or squeezed so that the predicted Q is
    ``quality``.  In MuJoCo the grasped part is hinged at O₂ on the peduncle's eq. (7)-(8)
    springs, and the truss's weight is the constant ``load_moment`` at O₂, so the hand supplies
    the scene task ``M_b b + M_t t - M_g`` as the planner assumes.  Frames: z along the peduncle.
    """
    import dataclasses

    p = dataclasses.replace(load_crops()[name], **changes)
    m = crop_models(p)
    plant = load_scene(scene_name, m.fruit)
    if plant.failure_point != "peduncle":
        raise ValueError(f"scene {scene_name!r} fails at the {plant.failure_point}, not at O2")
    failure, friction, fmax = scene_failure(plant, m), m.friction.model, m.finger_force_limit
    qmap, grasped, labels = scene_map(plant, failure, friction, fmax, *TRUSS_MAP_SIZE)
    rec = qmap.recommend(bruise_limit=p.bruise_limit)
    site, R = qmap.sites[rec.index[0]], _beam_frame(plant.peduncle_axis)
    world = site.world_grasp(friction, rec.azimuth_rad, rec.roll_rad, max_normal_force=1.0)
    shape = _truss_part(plant, grasped[rec.index[0]], R)
    g1 = _mujoco_friction(world.moved(R, np.zeros(3)), shape)
    w = np.concatenate([np.zeros(3), R @ failure.tasks[rec.strategy][3:]])
    s1 = socp_max_wrench(g1, w, "moment") / float(np.linalg.norm(w[3:]))  # Q at 1 N
    force = fmax if quality is None else float(quality) / s1
    q = s1 * force
    tag = "" if quality is None else f" Q={q:.3g}"
    return {
        "case": f"truss {name} at O2 ({rec.strategy}, {labels[rec.index[0]]}){tag}", "object": name,
        "Q": float(q), "Q_planner": float(rec.ratio), "grasp": g1.with_limits(max_normal_force=force),
        "shape": shape, "task_feasible": bool(failure.task.feasible),
        "relaxation": failure.task.relaxation,
        "material": failure.params.material(), "section": failure.params.section(),
        "length": failure.params.stem_length, "task_moment": w[3:],
        "load_moment": R @ plant.gravity_moment(),
        "max_angle": _rotation_limit(failure.params, w[3:] / np.linalg.norm(w[3:])),
    }  # fmt: skip


def squeezed(case: dict, quality: float) -> dict:
    """A case with its squeeze scaled so that the predicted Q is ``quality`` (Q is linear in the
    squeeze when the only limits are the normal forces): the same grasp, task and part."""
    q = float(quality)
    if not (math.isfinite(q) and q > 0):
        raise ValueError(f"quality must be a positive number, got {quality!r}")
    grasp = case["grasp"]
    force = np.asarray(grasp.max_normal_force, dtype=float) * q / case["Q"]
    name = case["case"].split(" Q=")[0]
    return {
        **case,
        "case": f"{name} Q={q:g}",
        "Q": q,
        "grasp": grasp.with_limits(max_normal_force=force),
    }
