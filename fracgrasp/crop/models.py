"""A crop row turned into the planner's models: friction, failure task, fruit, finger limits.

:func:`crop_models` reads a validated row (:class:`fracgrasp.crop.parameters.CropParameters`)
once and builds everything the plans need from it (:class:`CropModels`): the failure task,
eq. (9) (:func:`failure_task`), the skin friction, eq. (10) (:func:`friction_estimate`), the
fruit and stem (:func:`fruit_model`), the per-finger force limit and the fingertips' torsion
from the gripper file (read once); a strategy's task (:class:`StrategyTask`) and a Monte Carlo
sample's failure wrench of one strategy (:func:`strategy_wrench`).  Which strategies a row scores
is :func:`fracgrasp.crop.strategies.strategy_choices`.  The harvest plan (:mod:`fracgrasp.harvest.plan`) and the
scene plan (:mod:`fracgrasp.harvest.scene_plan`) take a :class:`CropModels` and pass it down.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..friction.anisotropic import AnisotropicFriction, ConvexityReport
from ..friction.identification import FrictionFit, fit_friction_table
from ..friction.riglogs import load_rig_logs, sliding_table
from ..grasping.planner import Fruit
from ..mechanics.axial import LIMIT_NAMES, FailureLoad, failure_load
from ..mechanics.failure import FailureWrench, failure_wrench
from ..mechanics.stiffness import motion_box
from ..robots.grippers import GripperSpec, load_gripper
from .detachment import crop_levers, joint_failure_load, strategy_loads
from .parameters import CropParameters

__all__ = [
    "FrictionEstimate",
    "TaskResult",
    "CropModels",
    "crop_models",
    "friction_estimate",
    "failure_task",
    "GRIPPER_FORCE_LIMITS_N",
    "ROBOT_OF_GRIPPER",
    "finger_force_limit",
    "fingertip_torsion",
    "SOFT_FINGER_MAP_METHOD",
    "strategy_tasks",
    "StrategyTask",
    "TASK_STRATEGY_SETS",
    "strategy_wrench",
    "strategy_load",
    "excluded_strategies",
    "fruit_model",
    "within_limit",
]


# -- friction ------------------------------------------------------------------


@dataclass(frozen=True)
class FrictionEstimate:
    """The skin friction a report uses, and where it came from.

    Attributes
    ----------
    model : AnisotropicFriction
        Eq. (10), after ``friction_scale``.
    source : str
        ``'log'`` (identified from a rig log) or ``'coefficients'`` (given).
    fit : FrictionFit or None
        The identification (intervals, R²) when from a log.
    convexity : ConvexityReport
        Whether the polar curve bounds a convex set (§IV.A; the paper's pyramid
        over-claims friction when it does not).
    scale : float
        The ``friction_scale`` applied to M.
    samples : tuple of ndarray or None
        ``(direction_rad, mu)`` of each steady slide segment of the logs (unscaled), for plots.
    warnings : tuple of str
        What loading and fitting the rig logs warned about (implausible units or frames).
    table : pandas.DataFrame or None
        The logs' :func:`fracgrasp.friction.riglogs.sliding_table` (unscaled) that was fitted,
        so the bootstrap of :func:`fracgrasp.scene.uncertainty.crop_uncertainty` does not read
        the logs again; None when given.
    """

    model: AnisotropicFriction
    source: str
    fit: FrictionFit | None
    convexity: ConvexityReport
    scale: float
    samples: tuple | None = None
    warnings: tuple[str, ...] = ()
    table: Any = None

    def intervals(self) -> dict[str, tuple[float, float]] | None:
        """95 % intervals of (mxx, mxy, myy), scaled like the model; None when given."""
        if self.fit is None:
            return None
        iv = np.asarray(self.fit.intervals) * self.scale
        return {k: (float(iv[i, 0]), float(iv[i, 1])) for i, k in enumerate(("mxx", "mxy", "myy"))}


def friction_estimate(p: CropParameters) -> FrictionEstimate:
    """The friction model of a crop: fitted from ``p.friction_log`` or from the coefficients.

    The rig logs are loaded (:func:`fracgrasp.friction.riglogs.load_rig_logs`), reduced to
    one point per steady slide (:func:`fracgrasp.friction.riglogs.sliding_table`, as in
    Fig. 8(a)-(c)) and fitted with relative weighting as notebook 02 does
    (:func:`fracgrasp.friction.identification.fit_friction_table`; segment means scatter
    in proportion to the normal force).  Warnings the loader or the fit raise
    (units that cannot be right) are kept in :attr:`FrictionEstimate.warnings`
    and end up in the report and the batch index, not on a console.
    """

    fit = samples = table = None
    found: list[str] = []
    if p.friction_log is not None:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            table = sliding_table(load_rig_logs(list(p.friction_log)))
            fit = fit_friction_table(table)
        found = [str(w.message) for w in caught] + [str(w) for w in getattr(fit, "warnings", ())]
        samples = (np.radians(table["direction_deg"].to_numpy()), table["mu"].to_numpy())
        base = fit.friction
        source = "log"
    else:
        assert p.friction_coefficients is not None  # validate_parameters gives one or the other
        base = AnisotropicFriction(*p.friction_coefficients)
        source = "coefficients"
    s = p.friction_scale
    model = AnisotropicFriction(base.mxx * s, base.mxy * s, base.myy * s)
    found_once = tuple(dict.fromkeys(found))
    return FrictionEstimate(
        model, source, fit, model.convexity(), s, samples, found_once, table=table
    )


# -- the failure task ----------------------------------------------------------


@dataclass(frozen=True)
class TaskResult:
    """Eq. (9) for the crop, and the task the grasp must deliver.

    Attributes
    ----------
    failure : FailureWrench
        Eq. (9) with the crop's Δ and Θ.
    task : FailureWrench
        ``failure`` when feasible; otherwise the cheaper of the two relaxed
        problems (Δ raised with Θ kept, or Θ raised with Δ kept).
    relaxation : str
        '' when feasible, otherwise the relaxation in words (degrees or mm).
    """

    failure: FailureWrench
    task: FailureWrench
    relaxation: str

    @property
    def feasible(self) -> bool:
        return bool(self.failure.feasible)


def failure_task(p: CropParameters) -> TaskResult:
    """Eq. (9) for the crop's stem; when infeasible, the smallest relaxation and its wrench."""

    material, section = p.material(), p.section()
    limits: dict[str, Any] = dict(p.motion_limits())
    w = failure_wrench(material, section, p.stem_length, **limits)
    if w.feasible:
        return TaskResult(w, w, "")
    options = []
    if w.required_max_twist is not None:
        options.append(
            (
                {**limits, "max_twist": w.required_max_twist * (1 + 1e-9)},
                f"Θ ≥ {math.degrees(w.required_max_twist):.1f}° (with Δ kept)",
            )
        )
    if p.max_deflection is not None and w.required_max_deflection is not None:
        options.append(
            (
                {**limits, "max_deflection": w.required_max_deflection * (1 + 1e-9)},
                f"Δ ≥ {w.required_max_deflection * 1e3:.2f} mm tip deflection (with Θ kept)",
            )
        )
    elif w.required_max_bend_angle is not None:
        options.append(
            (
                {**limits, "max_bend_angle": w.required_max_bend_angle * (1 + 1e-9)},
                f"Δ ≥ {math.degrees(w.required_max_bend_angle):.1f}° (with Θ kept)",
            )
        )
    solved = [
        (failure_wrench(material, section, p.stem_length, **lim), text) for lim, text in options
    ]
    solved = [(r, t) for r, t in solved if r.feasible]
    if not solved:
        return TaskResult(w, w, "no relaxation of Δ or Θ alone makes the task feasible")
    best, text = min(solved, key=lambda rt: rt[0].norm)
    others = [t for r, t in solved if r is not best]
    words = f"needs {text}" + (f"; or {others[0]}" if others else "")
    return TaskResult(w, best, words)


# -- the plan ------------------------------------------------------------------


def within_limit(value: float, limit: float) -> bool:
    """``value <= limit`` up to a relative 1e-9, so a solver's last digit does not flip a verdict."""
    return value <= limit * (1 + 1e-9)


GRIPPER_FORCE_LIMITS_N: dict[str, float | None] = {"crs": None, "panda": 70.0}
"""Default per-finger force limit of each gripper, N, when ``gripper_force_limit_N`` is empty.

Panda: the Franka Hand's continuous grasping force, 70 N (Franka Emika
datasheet).  CRS: the paper gives no force limit for its gripper, so none is
assumed and only the crop's bruise limit bounds the squeeze.
"""

ROBOT_OF_GRIPPER = {"crs": "lwr", "panda": "panda"}
"""Arm that carries each gripper: the paper's CRS gripper on the KUKA LWR IV (§V.A), the Franka Hand on the Panda."""


def finger_force_limit(p: CropParameters) -> float:
    """The normal-force limit per finger the grasp may use: the bruise limit or the gripper's, whichever is lower."""
    spec = None
    if p.gripper_force_limit is None and p.gripper not in GRIPPER_FORCE_LIMITS_N:
        spec = load_gripper(p.gripper)
    return _finger_force_limit(p, spec)


def _finger_force_limit(p: CropParameters, spec: GripperSpec | None) -> float:
    """:func:`finger_force_limit` with the gripper file already loaded (``spec``; read only
    when neither the row nor :data:`GRIPPER_FORCE_LIMITS_N` gives the gripper's limit)."""
    grip: float | None
    if p.gripper_force_limit is not None:
        grip = p.gripper_force_limit
    elif p.gripper in GRIPPER_FORCE_LIMITS_N:
        grip = GRIPPER_FORCE_LIMITS_N[p.gripper]
    else:
        assert spec is not None
        grip = spec.force_limit_N
    return p.bruise_limit if grip is None else min(p.bruise_limit, grip)


def strategy_tasks(task: TaskResult) -> dict[str, np.ndarray]:
    """The alternative failure wrenches at O the planner compares (each fails the stem on its own).

    ``bend``: pure bending at the failure moment, if Δ allows it; ``twist``: pure
    torsion, if Θ allows it; ``bend+twist``: the eq. (9) optimum when it is
    combined.  When the task is infeasible, only the relaxed optimum.
    """
    w = task.failure
    if not task.feasible:
        r = task.task
        name = {"bending": "bend", "torsion": "twist"}.get(r.mode or "", "bend+twist")
        return {name: np.asarray(r.wrench, dtype=float)}
    tasks: dict[str, np.ndarray] = {}
    if within_limit(w.pure_bending_moment, w.M_b_max):
        tasks["bend"] = np.array([0, 0, 0, w.pure_bending_moment, 0, 0], dtype=float)
    if within_limit(w.pure_torsion_moment, w.M_t_max):
        tasks["twist"] = np.array([0, 0, 0, 0, 0, w.pure_torsion_moment], dtype=float)
    if w.mode == "combined" or not tasks:
        tasks["bend+twist"] = np.asarray(w.wrench, dtype=float)
    return tasks


_PAPER_TASKS = ("bend", "twist", "bend+twist")
_PULL_TASKS = ("pull", "twist_and_pull", "bend_and_pull", "bend_twist_and_pull")
_JOINT_KEYS = {"bend": "bend", "twist": "twist", "bend+twist": "bend_and_twist"}
"""The :func:`fracgrasp.crop.detachment.strategy_loads` key of each paper strategy (abscission rows)."""

TASK_STRATEGY_SETS = {"all": _PAPER_TASKS + _PULL_TASKS, "paper": _PAPER_TASKS}
"""The strategies of each set, in order (:data:`fracgrasp.crop.strategies.STRATEGY_SETS`)."""

_MOMENT = "moment"


@dataclass(frozen=True, eq=False)
class StrategyTask:
    """One strategy's failure task at O, in the stem's axes, and the rows a map prescribes for it.

    Attributes
    ----------
    wrench : ndarray (6,)
        ``[0, 0, -F, M_b, 0, M_t]`` (N, N m) in the frame of :class:`fracgrasp.Fruit` (the stem
        along z, the fruit below O): a pull on the fruit is ``-F e_z``.
    components : str
        ``'moment'`` (no pull) or ``'axial_moment'`` (a pull: its force row prescribed too;
        :data:`fracgrasp.grasping.planner.AXIAL_COMPONENTS`).
    feasible : bool
        Whether its loads fail the stem within Δ and Θ (False: a relaxed task, scored as the plan
        scores it, that no Monte Carlo sample counts as a success).
    """

    wrench: np.ndarray
    components: str
    feasible: bool


def strategy_wrench(
    p: CropParameters, name: str, components: str, task: TaskResult | None = None, loads=None
) -> np.ndarray | None:
    """The failure wrench (stem axes, as :class:`StrategyTask`) of strategy ``name`` on row ``p``
    when it fails the stem within Δ and Θ, else None: a Monte Carlo sample's task.

    ``task`` (:func:`failure_task`) and ``loads`` (:func:`fracgrasp.crop.detachment.strategy_loads`)
    of ``p`` are computed when None.  The paper's strategies on a uniform row are
    :func:`strategy_tasks` of a feasible ``task`` (a ``bend+twist`` whose optimum has turned into a
    pure load is absent, as before); every other strategy is its load's optimum when feasible,
    whatever loads it uses (a ``twist_and_pull`` that a sample fails by a straight pull is that
    pull).  A wrench with a pull on a ``'moment'`` task is None: the map's grasp prescribes no
    force along the stem, so it is not counted as failing the stem.
    """
    if name in _PAPER_TASKS and p.failure_model != "abscission":
        task = failure_task(p) if task is None else task
        if not task.feasible:
            return None
        got = strategy_tasks(task).get(name)
        return None if got is None else np.asarray(got, dtype=float)
    key = _JOINT_KEYS.get(name, name)
    if name not in TASK_STRATEGY_SETS["all"]:
        raise ValueError(f"no strategy {name!r}; the strategies are {TASK_STRATEGY_SETS['all']}")
    w = strategy_load(p, key) if loads is None else loads[key]
    if not w.feasible:
        return None
    wrench = np.asarray(w.wrench, dtype=float)
    if components == _MOMENT and wrench[2] != 0.0:
        return None
    return wrench


def strategy_load(p: CropParameters, key: str) -> FailureLoad:
    """``strategy_loads(p)[key]`` (:func:`fracgrasp.crop.detachment.strategy_loads`) alone: one
    strategy's load on the row's stem model, for a Monte Carlo sample that needs one (the
    combined strategies cost ~10 ms each; all seven ~25 ms)."""
    material, section, limits = p.material(), p.section(), p.motion_limits()
    if p.failure_model == "abscission":
        joint = p.abscission_joint()
        if joint is None:
            return strategy_loads(p)[key]  # its error names the missing columns
        full = {k: math.inf if limits.get(k) is None else float(limits[k]) for k in LIMIT_NAMES}
        box = motion_box(material, section, p.stem_length, full, "virtual")
        return joint_failure_load(joint, key, box, p)
    return failure_load(material, section, p.stem_length, key, limits=limits, levers=crop_levers(p))


def excluded_strategies(task: TaskResult) -> dict[str, str]:
    """Pure bending or pure torsion left out of :func:`strategy_tasks`, with the reason in words."""
    w = task.failure
    out: dict[str, str] = {}
    if not task.feasible:
        return out
    if not within_limit(w.pure_bending_moment, w.M_b_max):
        out["bend"] = (
            f"pure bending fails the stem at {w.pure_bending_moment:.4g} N·m, "
            f"beyond the {w.M_b_max:.4g} N·m that Δ allows"
        )
    if not within_limit(w.pure_torsion_moment, w.M_t_max):
        out["twist"] = (
            f"pure torsion fails the stem at {w.pure_torsion_moment:.4g} N·m, "
            f"beyond the {w.M_t_max:.4g} N·m that Θ allows"
        )
    return out


def fruit_model(p: CropParameters):
    """The planner's object: the fruit body hanging from a stem of the virtual-cylinder radius."""

    return Fruit(p.fruit_radius, p.section().c, p.stem_length, body_polar=p.fruit_length / 2.0)


SOFT_FINGER_MAP_METHOD: str = "simplex"
"""Engine method of a soft-finger Q map: the batched simplex, which ``'auto'`` also picks for soft
fingers.  The support functions would be exact but slow: a soft finger's generators (107 per
contact at 15 sides) span a 3-D set whose facets they enumerate from edge pairs
(``benchmarks/bench_soft_map.py``, 576 candidates x 3 tasks, load ~3.4: the simplex 21.6x faster
than one HiGHS LP each, the support functions 16x slower, all equal to 5e-14)."""


def fingertip_torsion(p: CropParameters) -> float:
    """Soft-finger coefficient ``gamma`` of the crop's gripper, m: ``fingertip_torsion_m`` of its
    file (:mod:`fracgrasp.robots.grippers`; 0, point contacts, when the file gives none)."""
    return load_gripper(p.gripper).fingertip_torsion_m


@dataclass(frozen=True)
class CropModels:
    """One crop row's models, built once by :func:`crop_models` and passed down to the plans.

    Attributes
    ----------
    params : CropParameters
    task : TaskResult
        Eq. (9) and its relaxation.
    friction : FrictionEstimate
        Eq. (10), identified or given.
    fruit : Fruit
        The planner's object (:func:`fruit_model`).
    gripper : GripperSpec
        The gripper file of ``params.gripper`` (:func:`fracgrasp.robots.grippers.load_gripper`).
    finger_force_limit : float
        Normal-force limit per finger, N (:func:`finger_force_limit`).
    fingertip_torsion : float
        Soft-finger coefficient gamma, m (:func:`fingertip_torsion`).
    """

    params: CropParameters
    task: TaskResult
    friction: FrictionEstimate
    fruit: Fruit
    gripper: GripperSpec
    finger_force_limit: float
    fingertip_torsion: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.finger_force_limit) and self.finger_force_limit > 0):
            raise ValueError(
                f"finger_force_limit must be a positive force (N), got {self.finger_force_limit!r}"
            )
        if not (math.isfinite(self.fingertip_torsion) and self.fingertip_torsion >= 0):
            raise ValueError(
                f"fingertip_torsion must be a finite length >= 0 (m), got {self.fingertip_torsion!r}"
            )

    @property
    def tasks(self) -> dict[str, np.ndarray]:
        """:func:`strategy_tasks` of the row's task."""
        return strategy_tasks(self.task)


def crop_models(p: CropParameters) -> CropModels:
    """Read a crop row once into its :class:`CropModels` (the gripper file is loaded once)."""
    task, friction = failure_task(p), friction_estimate(p)
    spec = load_gripper(p.gripper)
    return CropModels(
        params=p,
        task=task,
        friction=friction,
        fruit=fruit_model(p),
        gripper=spec,
        finger_force_limit=_finger_force_limit(p, spec),
        fingertip_torsion=float(spec.fingertip_torsion_m),
    )
