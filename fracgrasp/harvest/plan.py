"""One crop's harvest plan: everything the crop report shows, computed from its parameters.

:func:`plan_harvest` chains the paper's pipeline for one crop, from the models of its row
(:func:`fracgrasp.crop.models.crop_models` of a :class:`fracgrasp.crop.parameters.CropParameters`):

1. the failure task, eq. (9) (:func:`fracgrasp.failure_wrench`), and, when no
   wrench fails the stem within Δ and Θ, the smallest relaxation that would; with the
   strategies that pull along the stem (:mod:`fracgrasp.harvest.strategies`, issue 18);
2. the skin friction, eq. (10): identified from a rig log with its intervals
   (:func:`fracgrasp.fit_friction`) or taken from the given coefficients, with
   the convexity check of its polar curve;
3. the Q map over candidate grasps, the best grasp of every strategy and the recommended
   strategy and grasp, eq. (14) (:mod:`fracgrasp.grasping.planner`; the choice among
   strategies: :func:`fracgrasp.harvest.strategies.choose_strategy`), its GWS (§IV.B) and
   the least squeeze that delivers the failure wrench against the bruise limit;
4. the arm feasibility of the recommended grasp (:mod:`fracgrasp.robots.models`);
5. optionally, the global sensitivity of the recommendation to the row's uncertain inputs
   (:mod:`fracgrasp.harvest.sensitivity`);
6. warnings in words.

The report notebook (``notebooks/07_crop_report.ipynb``) and the explorer
(``notebooks/08_explore.ipynb``) only display a :class:`HarvestPlan`; its
figures are drawn by :mod:`fracgrasp.reports.plots` (section "crop reports and sweeps"),
so both notebooks draw them the same way.
A piece whose dependency is not available is recorded in
:attr:`HarvestPlan.unavailable` with the reason, never replaced by a made-up number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from ..crop.detachment import strategy_loads
from ..crop.models import (
    ROBOT_OF_GRIPPER,
    SOFT_FINGER_MAP_METHOD,
    CropModels,
    FrictionEstimate,
    TaskResult,
    within_limit,
)
from ..crop.parameters import CropParameters
from ..crop.strategies import scored_tasks
from ..grasping.grasp import Grasp
from ..grasping.planner import MapOptions, QualityMap, Recommendation, quality_map
from ..grasping.quality import ContactForces, contact_forces
from ..grasping.wrench_space import GraspWrenchSpace, grasp_wrench_space
from ..robots.arm import ArmCheck, ArmFeasibility, arm_feasibility
from ..robots.grippers import gripper_robot
from ..robots.models import grasp_frame_from_contacts, load_robot
from .scene_plan import ScenePlan, plan_strategy_in_scene
from .sensitivity import SensitivityOptions, flip_warnings, plan_sensitivity
from .strategies import (
    PAPER_LOADS,
    StrategyScore,
    choose_strategy,
    rank_strategies,
    strategy_candidates,
    strategy_margin,
)

__all__ = ["HarvestPlan", "plan_harvest", "contact_model_comparison", "arm_check"]


@dataclass(frozen=True)
class HarvestPlan:
    """Everything a crop report shows; see :func:`plan_harvest`.

    ``unavailable`` maps a section name (``'q_map'``, ``'arm'``, ...) to the
    reason it could not be computed; those attributes are then None.
    """

    params: CropParameters
    task: TaskResult
    friction: FrictionEstimate
    q_map: QualityMap | None = None
    recommendation: Recommendation | None = None
    grasp: Grasp | None = None
    gws: GraspWrenchSpace | None = None
    squeeze: ContactForces | None = None
    arm: ArmFeasibility | None = None
    warnings: tuple[str, ...] = ()
    unavailable: dict[str, str] = field(default_factory=dict)
    scene: ScenePlan | None = None
    """:class:`fracgrasp.harvest.scene_plan.ScenePlan`: the crop in its scene (or alone), with P(success)."""
    strategies: tuple[StrategyScore, ...] = ()
    """Every failure strategy of the plan, ranked (:mod:`fracgrasp.harvest.strategies`)."""
    sensitivity: dict | None = None
    """The global sensitivity of the recommendation (:func:`fracgrasp.harvest.sensitivity.plan_sensitivity`
    ``.results()``), None when not computed."""

    @property
    def strategy(self) -> str | None:
        return getattr(self.recommendation, "strategy", None)

    @property
    def tasks(self) -> dict[str, np.ndarray]:
        """The failure wrench at O (N, N m) of every strategy with its own task in the map."""
        return {s.strategy: s.wrench for s in self.strategies if s.scored}

    def task_components(self, strategy: str) -> str:
        """The rows the task of ``strategy`` prescribes (``'moment'`` or ``'axial_moment'``)."""
        for s in self.strategies:
            if s.strategy == strategy and s.scored:
                return s.components
        raise KeyError(f"no scored strategy {strategy!r}; the plan scored {list(self.tasks)}")

    def results(self) -> dict[str, object]:
        """The key numbers for the batch index (JSON-ready, SI with units in the names).

        ``stem_model`` is the row's ``failure_model``; on an ``abscission`` row the failure task's
        keys (``failure_mode``, ``task_feasible``, ``relaxation``, ``eq9_*``) are the joint's
        eq. (9) (``strategy_loads(p)["bend_and_twist"]``, the loads the plan scored), not the
        uniform beam's :attr:`task`.
        """
        out: dict[str, object] = {
            "stem_model": self.params.failure_model,
            **_task_results(self.params, self.task),
            "friction_source": self.friction.source,
            "friction_convex": bool(self.friction.convexity.convex),
            "bruise_limit_N": self.params.bruise_limit,
            "strategy": self.strategy,
            "Q": None,
            "squeeze_N": None,
            "squeeze_ok": None,
            "arm_feasible": None,
            "p_success": None,
            "squeeze_95_N": None,
            "unavailable": dict(self.unavailable),
            "F_N": None,
            "strategies": [st.as_dict() for st in self.strategies],
            "sensitivity": self.sensitivity,
        }
        if self.scene is not None:
            out.update(self.scene.results())
        rec = self.recommendation
        if rec is not None:
            out["Q"] = _num(rec.ratio)
            out["grasp"] = {
                "part": rec.part,
                "parameter": rec.parameter,
                "azimuth_deg": math.degrees(rec.azimuth_rad),
                "roll_deg": math.degrees(rec.roll_rad),
                "description": str(rec),
            }
            out["ratios_by_strategy"] = {k: _num(v) for k, v in rec.ratios_by_strategy.items()}
            w = self.tasks[rec.strategy]  # the wrench the recommended grasp applies
            out["M_b_Nm"], out["M_t_Nm"], out["F_N"] = _num(w[3]), _num(w[5]), _num(-w[2])
        sq = self.squeeze
        if sq is not None:
            out["squeeze_N"] = _num(sq.max_normal_force) if sq.status != "slip" else None
            out["squeeze_ok"] = bool(
                sq.status != "slip" and within_limit(sq.max_normal_force, self.params.bruise_limit)
            )
        if self.arm is not None:
            out["arm_feasible"] = bool(self.arm.feasible)
            out["arm_reason"] = self.arm.reason
        return out


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


_JOINT_MODES = {"bend": "bending", "twist": "torsion", "bend_and_twist": "combined"}


def _task_results(p: CropParameters, t: TaskResult) -> dict[str, object]:
    """The failure task's keys of :meth:`HarvestPlan.results`, from the row's stem model."""
    if p.failure_model == "abscission":
        w = strategy_loads(p)["bend_and_twist"]
        return {
            "failure_mode": _JOINT_MODES.get(w.mode or "", w.mode) if w.feasible else "infeasible",
            "task_feasible": bool(w.feasible),
            "relaxation": w.reason,
            "M_b_Nm": _num(w.M_b),
            "M_t_Nm": _num(w.M_t),
            "eq9_M_b_Nm": _num(w.M_b),
            "eq9_M_t_Nm": _num(w.M_t),
        }
    return {
        # the mode of the wrench the report goes on with: eq. (9)'s, or the relaxed task's
        "failure_mode": (
            t.failure.mode
            if t.feasible
            else f"{t.task.mode} (relaxed)"
            if t.task.feasible
            else "infeasible"
        ),
        "task_feasible": t.feasible,
        "relaxation": t.relaxation,
        "M_b_Nm": _num(t.task.M_b),
        "M_t_Nm": _num(t.task.M_t),
        "eq9_M_b_Nm": _num(t.task.M_b),
        "eq9_M_t_Nm": _num(t.task.M_t),
    }


def _task_notes(p: CropParameters, task: TaskResult, friction: FrictionEstimate) -> list[str]:
    """Warnings about the inputs: the rig log, a non-convex friction curve, an infeasible task
    (the row's stem model: eq. 9 on the uniform beam, or on an abscission row the joint's)."""
    notes = [f"rig log: {w}" for w in friction.warnings]
    if not friction.convexity.convex:
        pyramid = (
            "the conservative pyramid is used"
            if p.conservative_cones
            else "the paper's pyramid over-claims friction here"
        )
        notes.append(f"non-convex friction curve: {friction.convexity}; {pyramid}")
    if p.failure_model == "abscission":
        w = strategy_loads(p)["bend_and_twist"]
        if not w.feasible:
            notes.append(
                "infeasible task: no bend and twist fails the abscission joint within Δ and Θ "
                f"({' and '.join(w.active_limits)}); {w.reason}"
            )
    elif not task.feasible:
        notes.append(
            "infeasible task: no wrench fails the stem within Δ and Θ "
            f"({task.failure.active_limit}); {task.relaxation}"
        )
    return notes


def _map_setup(m: CropModels, torsion: float | None = None):
    """The crop's candidate sites, azimuths, rolls and map options; soft fingers of ``torsion``
    (m; None: the gripper file's)."""
    p = m.params
    gamma = m.fingertip_torsion if torsion is None else float(torsion)
    n_stem = max(1, p.map_positions // 3)
    sites = m.fruit.sites(n_stem, max(2, p.map_positions - n_stem))
    azimuths = np.linspace(0.0, math.pi, max(2, p.map_orientations // 2), endpoint=False)
    rolls = np.linspace(0.0, math.pi, p.map_orientations, endpoint=False)
    opts = MapOptions(
        n_sides=p.n_sides,
        conservative_cones=p.conservative_cones,
        method=SOFT_FINGER_MAP_METHOD if gamma > 0 else "auto",
        torsion=gamma,
    )
    return sites, azimuths, rolls, opts


def _best_grasp(m: CropModels, torsion: float | None = None, strategies: str = "all"):
    """The Q map (eq. 14) of every strategy's task over the crop's candidate grasps, the ranked
    strategies, the recommendation and its site and grasp (see :mod:`fracgrasp.harvest.strategies`)."""
    p = m.params
    fmax = m.finger_force_limit
    sites, azimuths, rolls, opts = _map_setup(m, torsion)
    candidates = strategy_candidates(m, strategies)
    scored = [s for s in candidates if s.scored]
    tasks = {s.strategy: s.wrench for s in scored}
    own = tuple((s.strategy, s.components) for s in scored if s.components != opts.components)
    opts = replace(opts, task_components=own or None)
    qmap = quality_map(sites, m.friction.model, tasks, fmax, azimuths, rolls, opts)
    best = {n: qmap.recommend(bruise_limit=p.bruise_limit, strategies=[n]) for n in qmap.task_names}
    ratios = {n: r.ratio for n, r in best.items()}
    feasible = {s.strategy: ratios[s.strategy] for s in candidates if s.scored and s.feasible}
    pool = feasible if any(r > 0 for r in feasible.values()) else ratios
    chosen = choose_strategy(pool, strategy_margin(p.n_sides))
    with_grasps = []
    for s in candidates:
        key = s.strategy if s.scored else s.same_as
        if key in best:
            s = replace(s, ratio=ratios[key], recommendation=best[key])
        with_grasps.append(s)
    ranked = rank_strategies(with_grasps, chosen)
    rec = replace(best[chosen], ratios_by_strategy=ratios)
    site = qmap.sites[rec.index[0]]
    grasp = site.world_grasp(
        m.friction.model, rec.azimuth_rad, rec.roll_rad, **opts.grasp_kwargs(fmax)
    )
    return qmap, ranked, rec, site, grasp


def contact_model_comparison(m: CropModels, torsion_m: float) -> dict:
    """One crop's recommendation with hard point contacts against soft fingers (issue 9 §3).

    The same strategies (eq. 9 and the pulls), friction, candidates and limits of the row's models ``m``
    (:func:`fracgrasp.crop.models.crop_models`); only the fingertips change, to soft
    fingers of torsional coefficient ``torsion_m`` (m, ``|m_n| <= gamma f_n`` in pure torsion).

    Returns
    -------
    dict
        ``crop``, ``torsion_m`` and, for ``point`` and ``soft``: ``strategy_*``, ``Q_*`` (eq. 14
        of the recommended grasp), ``squeeze_*_N`` (the least largest normal force per finger
        that delivers its task, NaN if it slips within the limits).
    """

    gamma = float(torsion_m)
    if not (math.isfinite(gamma) and gamma >= 0):
        raise ValueError(f"torsion_m must be a finite length >= 0 (m), got {torsion_m!r}")
    out: dict[str, object] = {"crop": m.params.crop_name, "torsion_m": gamma}
    for label, g in (("point", 0.0), ("soft", gamma)):
        qmap, _, rec, _, grasp = _best_grasp(m, torsion=g)
        t = qmap.task_names.index(rec.strategy)
        w, rows = qmap.tasks[t], qmap.components_of(rec.strategy)
        sq = contact_forces(grasp, w, objective="max", components=rows)
        out[f"strategy_{label}"] = rec.strategy
        out[f"Q_{label}"] = float(rec.ratio)
        out[f"squeeze_{label}_N"] = float(sq.max_normal_force) if sq.status != "slip" else math.nan
    return out


def _squeeze_notes(m: CropModels, rec, squeeze) -> list[str]:
    """Warnings about the squeeze: a slip, Q < 1, or more force than the bruise limit."""
    notes = []
    if squeeze.status == "slip":
        notes.append(f"the recommended grasp would slip: {squeeze.reason}")
    elif rec.ratio < 1.0:
        notes.append(
            f"the best grasp cannot deliver the failure wrench within {m.finger_force_limit:.3g} N "
            f"per finger (Q = {rec.ratio:.3g}): it needs {squeeze.max_normal_force:.3g} N, "
            "so it would slip at the allowed squeeze"
        )
    p = m.params
    if squeeze.status != "slip" and not within_limit(squeeze.max_normal_force, p.bruise_limit):
        notes.append(
            f"squeeze {squeeze.max_normal_force:.3g} N per finger exceeds the bruise limit "
            f"{p.bruise_limit:.3g} N"
        )
    return notes


def plan_harvest(
    m: CropModels,
    *,
    arm: bool = True,
    scene: bool = False,
    strategies: str = "all",
    sensitivity: bool | SensitivityOptions | None = None,
) -> HarvestPlan:
    """The whole pipeline for one crop (see the module docstring) from its models.

    ``m`` is the crop row read once (:func:`fracgrasp.crop.models.crop_models`): its failure
    task, friction, fruit, gripper and finger limit, which every step below is handed, so
    ``plan_harvest(crop_models(p))`` plans row ``p``.  ``arm=False`` skips the inverse
    kinematics (the explorer's live redraws).  ``scene=True`` also plans the crop in its scene
    with P(success) of the recommended strategy (:func:`fracgrasp.harvest.scene_plan.plan_strategy_in_scene`,
    the same ``strategies``); with ``arm=False``
    it is skipped.  ``strategies``: ``'all'`` scores bend, twist, eq. (9)'s combination and the
    pulls (:mod:`fracgrasp.harvest.strategies`), ``'paper'`` only the paper's three.
    ``sensitivity``: None or False (not computed), True (the default
    :class:`fracgrasp.harvest.sensitivity.SensitivityOptions`, fewer samples under
    ``FRACGRASP_QUICK=1``) or a ``SensitivityOptions``: the Sobol indices of P(success) and of
    the strategy over the row's uncertain inputs, and the flips within its estimates' ranges
    (:func:`fracgrasp.harvest.sensitivity.plan_sensitivity`), in :attr:`HarvestPlan.sensitivity`
    and ``results()["sensitivity"]``; each flip is also a warning.
    """
    p = m.params
    task, friction = m.task, m.friction
    notes = _task_notes(p, task, friction)
    qmap, ranked, rec, site, grasp = _best_grasp(m, strategies=strategies)
    w_task = qmap.tasks[qmap.task_names.index(rec.strategy)]
    rows = qmap.components_of(rec.strategy)
    squeeze = contact_forces(grasp, w_task, objective="max", components=rows)
    notes += _squeeze_notes(m, rec, squeeze)
    unavailable: dict[str, str] = {}
    arm_result = None
    if arm:
        try:
            arm_result = arm_check(m, site, rec, squeeze, w_task)
        except Exception as exc:  # the arm is one section of the report; say why it is missing
            unavailable["arm"] = f"{type(exc).__name__}: {exc}"
        if arm_result is not None and not arm_result.feasible:
            notes.append(f"arm not feasible: {arm_result.reason}")
    else:
        unavailable["arm"] = "skipped (arm=False)"
    scene_result = None
    if arm and scene:  # the scene, its filters and the Monte Carlo
        try:
            own = scored_tasks(ranked)  # the plan's scored tasks, at the pedicel as they are
            scene_result = plan_strategy_in_scene(m, rec.strategy, p.scene, None, strategies, own)
        except Exception as exc:  # one section of the report; say why it is missing
            unavailable["scene"] = f"{type(exc).__name__}: {exc}"
    sens = None
    if sensitivity is not None and sensitivity is not False:
        options = SensitivityOptions() if sensitivity is True else sensitivity
        sens = plan_sensitivity(m, qmap, ranked, options).results()
        notes += [f"sensitivity: {w}" for w in flip_warnings(sens)]
    return HarvestPlan(
        p,
        task,
        friction,
        q_map=qmap,
        recommendation=rec,
        grasp=grasp,
        gws=grasp_wrench_space(grasp, kind="Linf", components="moment"),
        squeeze=squeeze,
        arm=arm_result,
        warnings=tuple(notes),
        unavailable=unavailable,
        scene=scene_result,
        strategies=ranked,
        sensitivity=sens,
    )


@lru_cache(maxsize=2)
def _robot(name: str):

    return load_robot(name)


def arm_check(m: CropModels, site, rec, squeeze, w_task):
    """Arm feasibility (:func:`fracgrasp.robots.arm.arm_feasibility`) of the recommended grasp.

    The crop's O is at ``p.crop_position`` with the object's axes along the
    base's (stem up, fruit hanging below); the gripper approaches horizontally,
    from the robot's side, perpendicular to its closing axis.  The failure
    motion is the rotation about O that bends (about x, limit Δ) or twists
    (about the stem, limit Θ); for a combined task the one closer to its limit
    (:func:`_failure_motion`; a straight pull checks the grasp pose only).
    """
    import pinocchio as pin

    p = m.params
    robot = (
        _robot(ROBOT_OF_GRIPPER[p.gripper])
        if p.gripper in ROBOT_OF_GRIPPER
        else gripper_robot(m.gripper)
    )
    R, t = site.placement(rec.azimuth_rad)
    p1, p2 = site.contacts @ R.T + t
    approach = R[:, 1].copy()
    position = np.asarray(p.crop_position, dtype=float)
    if approach[:2] @ position[:2] < 0:
        approach = -approach
    grasp_pose = grasp_frame_from_contacts(p1, p2, approach)
    placement = pin.SE3(np.eye(3), position)
    axis, angle, limit = _failure_motion(m, rec.strategy)
    wrench = squeeze.wrench if squeeze.status != "slip" else w_task
    opening = 0.5 * float(np.linalg.norm(p1 - p2))
    return arm_feasibility(
        robot, grasp_pose, placement, wrench, (axis, angle, limit), ArmCheck(opening=opening)
    )


def _failure_motion(m: CropModels, strategy: str):
    """``(axis, angle, limit)`` of the recommended strategy's failure motion about O.

    The paper's strategies as before: eq. (9)'s task turns about x (bend, limit Δ) or z (twist,
    Θ), the one closer to its limit for a combined task (on an abscission row the joint's loads
    of the strategy, :data:`fracgrasp.harvest.strategies.PAPER_LOADS`, the ones the plan scored).
    A strategy with a pull turns as its moments do (the twist when it twists, else the bend); a
    straight pull turns nothing (its stretch, ``F l / (E A)``, is a fraction of a millimetre),
    so only its start is checked.
    """
    p, task = m.params, m.task
    limit_bend = p.max_bend_angle if p.max_bend_angle is not None else math.inf
    if strategy in PAPER_LOADS:
        r = task.task if p.failure_model == "uniform" else strategy_loads(p)[PAPER_LOADS[strategy]]
        bend_angle = r.bend_angle or 0.0
        twist = r.twist or 0.0
        use_twist = strategy == "twist" or (
            strategy != "bend" and twist / p.max_twist >= bend_angle / limit_bend
        )
        if use_twist:
            return np.array([0.0, 0.0, 1.0]), twist, p.max_twist
        return np.array([1.0, 0.0, 0.0]), bend_angle, limit_bend
    w = strategy_loads(p)[strategy]
    if w.M_t > 0:
        return np.array([0.0, 0.0, 1.0]), float(w.twist or 0.0), p.max_twist
    if w.M_b > 0:
        return np.array([1.0, 0.0, 0.0]), float(w.bend_angle or 0.0), limit_bend
    return np.array([0.0, 0.0, 1.0]), 0.0, p.max_twist
