"""A crop row planned in its scene: the map, the collision and reach filters, P(success).

:func:`plan_in_scene` chains :mod:`fracgrasp.scene.plant`, :mod:`fracgrasp.scene.failure_point`,
:mod:`fracgrasp.scene.collisions` and :mod:`fracgrasp.scene.uncertainty` for one crop row (its
``gripper`` a name in ``data/grippers/`` or a path, its scene a name in
``data/scenes/``, a path, or none for the isolated fruit); :meth:`ScenePlan.results`
gives what the crop report and the batch index show.

The scene scores every strategy the harvest plan scores (:mod:`fracgrasp.harvest.strategies`:
the paper's bend, twist and eq. 9, and the pulls), on the row's stem model (the uniform beam
or the abscission joint), at its failure point.  Which strategy its P(success) is for:
:func:`plan_strategy_in_scene` takes the harvest plan's recommended strategy
(:func:`fracgrasp.harvest.plan.plan_harvest` passes it), so that the report's ``strategy``,
``p_success``, ``scene_grasp`` and ``scene_Q`` are of one strategy and one grasp: the plan picks
the strategy (least squeeze, :func:`fracgrasp.harvest.strategies.choose_strategy`), the scene
the grasp of it that survives the scene and succeeds most often.  Without a strategy
(:func:`plan_in_scene`) the scene recommends its best (candidate, strategy) pair by P(success),
as before; ``results()["scene_strategy_rule"]`` says which rule was used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.config import work_size
from ..crop.models import CropModels
from ..grasping.planner import QualityMap
from ..robots.grippers import GripperSpec, gripper_robot
from ..scene.collisions import (
    CandidateFilter,
    CollisionCheck,
    ReachCheck,
    check_candidates,
    check_reach,
)
from ..scene.failure_point import SceneFailure, scene_failure, scene_map
from ..scene.plant import Scene, load_scene, scene_from_dict
from ..scene.uncertainty import (
    MonteCarlo,
    RobustMap,
    crop_sampling,
    crop_uncertainty,
    task_subset,
)

__all__ = [
    "ScenePlan",
    "SceneRun",
    "plan_in_scene",
    "plan_strategy_in_scene",
    "RULES",
]

RULES = {
    "plan": "the harvest plan's recommended strategy",
    "scene": "the scene's best (candidate, strategy) pair by P(success)",
}
"""``results()["scene_strategy_rule"]``: which strategy the scene's P(success) is for."""


@dataclass(frozen=True, eq=False)
class ScenePlan:
    """A crop row planned in its scene with uncertainty: what the report and the batch index show.

    Attributes
    ----------
    scene : Scene
    gripper : fracgrasp.robots.grippers.GripperSpec
    failure : SceneFailure
    qmap : fracgrasp.QualityMap
    filter : CandidateFilter
    robust : fracgrasp.scene.uncertainty.RobustMap or None
        None when no candidate survived.
    recommendation : dict
        :meth:`fracgrasp.scene.uncertainty.RobustMap.recommend` of the survivors (``index`` None when none).
    strategy : str or None
        The strategy the Monte Carlo and the recommendation are restricted to (the harvest
        plan's); None: every strategy of the scene, the best pair wins.
    note : str
        Why there is no recommendation, when there is none ('' otherwise).
    """

    scene: Scene
    gripper: GripperSpec
    failure: SceneFailure
    qmap: QualityMap
    filter: CandidateFilter
    robust: RobustMap | None
    recommendation: dict
    strategy: str | None = None
    note: str = ""

    def nominal_ratio(self) -> float | None:
        """Q (eq. 14) of the recommended grasp in the scene's nominal map; None when none survived."""
        r = self.recommendation
        if r.get("index") is None:
            return None
        t = list(self.qmap.task_names).index(r["task"])
        return float(self.qmap.ratios[tuple(r["index"]) + (t,)])

    def grasp_description(self) -> str | None:
        """The recommended grasp in words: scene, site, azimuth, roll (deg) and task; None when none survived."""
        r = self.recommendation
        if r.get("index") is None:
            return None
        i, j, k = r["index"]
        site = self.qmap.sites[i]
        where = (
            f"{site.part} {math.degrees(site.parameter):.0f} deg"
            if site.part == "body"
            else f"{site.part} {site.parameter * 1e3:.1f} mm"
        )
        az = math.degrees(float(self.qmap.azimuths_rad[j]))
        roll = math.degrees(float(self.qmap.rolls_rad[k]))
        return f"{self.scene.name}: {where}, azimuth {az:.0f} deg, roll {roll:.0f} deg, {r['task']}"

    def results(self) -> dict:
        """JSON-ready numbers: removal counts, P(success) with its interval, the squeeze for 95 % (N).

        ``scene_grasp`` names the grasp they are for, ``scene_Q`` is its nominal Q and
        ``scene_strategy`` its strategy (with :attr:`strategy` given, that one: the harvest
        plan's ``strategy``), so the batch index shows Q and P(success) of one grasp of one
        strategy (the isolated planner's ``Q`` is another grasp).  ``scene_strategy_rule`` is
        the rule of :data:`RULES`, ``scene_strategies`` the strategies the scene scored,
        ``scene_stem_model`` its failure section's model and ``scene_note`` why there is no
        recommendation ('' when there is one).
        """
        r = self.recommendation
        s95 = r.get("squeeze_95")
        removed = self.filter.summary()  # one pass over every pair's reason (~50 ms a crop)
        return {
            "scene_strategy": r.get("task") if r.get("index") is not None else self.strategy,
            "scene_strategy_rule": RULES["scene" if self.strategy is None else "plan"],
            "scene_strategies": list(self.qmap.task_names),
            "scene_stem_model": self.failure.stem_model,
            "scene_note": self.note,
            "scene_grasp": self.grasp_description(),
            "scene_Q": self.nominal_ratio(),
            "scene": self.scene.name,
            "failure_point": self.scene.failure_point,
            "gripper": self.gripper.name,
            "candidates_removed": removed["pairs"] - removed["kept"],
            "removed_by": removed,
            "p_success": r.get("p"),
            "p_success_low": r.get("p_low"),
            "p_success_high": r.get("p_high"),
            "squeeze_95_N": s95 if s95 is not None and math.isfinite(s95) else None,
            # Monte Carlo samples used, and those left out as contradicting the plant
            "p_success_samples": None if self.robust is None else self.robust.n_samples,
            "samples_rejected": None if self.robust is None else self.robust.rejected,
        }


@dataclass(frozen=True)
class SceneRun:
    """How :func:`plan_strategy_in_scene` samples and checks (the keywords of :func:`plan_in_scene`).

    Attributes
    ----------
    n_samples : int, optional
        Monte Carlo samples (default ``work_size(300, 40)``).
    seed : int
    reach : bool
        Run the arm's IK on the best survivors (:func:`check_reach`).
    top : int, optional
        Monte Carlo on the ``top`` (default ``work_size(20, 8)``) surviving candidates with the
        largest nominal ratio (a P(success) ranks survivors almost like Q, notebook 10; the cost
        grows with them).
    batched : bool
        The Monte Carlo's engine path (:class:`fracgrasp.scene.uncertainty.MonteCarlo`): all
        samples of a site group in one call (default), or one call per sample (the reference,
        same answers to round-off; ``benchmarks/bench_crop_plan.py`` times both).
    """

    n_samples: int | None = None
    seed: int = 0
    reach: bool = True
    top: int | None = None
    batched: bool = True


def plan_in_scene(
    m: CropModels,
    scene_file=None,
    n_samples: int | None = None,
    seed: int = 0,
    reach: bool = True,
    top: int | None = None,
    batched: bool = True,
) -> ScenePlan:
    """Plan a crop row in its scene: map, collision and reach filters, P(success) on the survivors.

    Every strategy of the row (``strategies='all'``: the paper's and the pulls, on its stem
    model); P(success) of the best (candidate, strategy) pair.  The keywords are those of
    :class:`SceneRun`; :func:`plan_strategy_in_scene` restricts the recommendation to one
    strategy (the harvest plan's) and takes the paper's strategies alone.

    The uncertainty is :func:`fracgrasp.scene.uncertainty.crop_uncertainty` of the row: its
    ``friction_cv``, ``stem_radius_cv``, ``strength_cv`` and ``fruit_size_cv`` columns (what a
    sweep varies), the defaults where empty.

    Parameters
    ----------
    m : CropModels
        The crop row read once (:func:`fracgrasp.crop.models.crop_models`); its ``gripper`` is a
        gripper name (``data/grippers/``) or a path.
    scene_file : str or Path, optional
        A scene name or path; None or '' is the isolated fruit (the target only).
    """
    run = SceneRun(n_samples, seed, reach, top, batched)
    return plan_strategy_in_scene(m, None, scene_file, run)


def plan_strategy_in_scene(
    m: CropModels,
    strategy: str | None,
    scene_file=None,
    run: SceneRun | None = None,
    strategies: str = "all",
    tasks: dict | None = None,
) -> ScenePlan:
    """:func:`plan_in_scene` with P(success) and the recommendation of one ``strategy``.

    ``strategy`` is the harvest plan's recommended strategy (None: the best pair, as
    :func:`plan_in_scene`); the scene's tasks are those of ``strategies`` (``'all'`` or
    ``'paper'``, as the plan's).  The Monte Carlo runs on the ``run.top`` survivors of that
    strategy with the largest nominal ratio, the reach check walks that strategy's survivors,
    and the recommendation is its most successful survivor.  A strategy that has no task at the
    scene's failure point (it does not fail that section within Δ and Θ) or no survivor gives
    no recommendation, with the reason in :attr:`ScenePlan.note`.  ``tasks``: the plan's scored
    tasks (name -> :class:`fracgrasp.crop.models.StrategyTask`: :func:`fracgrasp.crop.strategies.scored_tasks`
    of its ranked strategies), taken as they are at a pedicel
    (:func:`fracgrasp.scene.failure_point.scene_failure`).
    """
    run = SceneRun() if run is None else run
    p = m.params
    target = m.fruit
    plant = (
        load_scene(scene_file, target)
        if scene_file
        else scene_from_dict({"name": "isolated"}, target)
    )
    spec = m.gripper
    failure = scene_failure(plant, m, strategies, tasks)
    qm, grasped, _ = scene_map(
        plant, failure, m.friction.model, m.finger_force_limit, p.map_positions, p.map_orientations
    )
    names = list(qm.task_names)
    if strategy is not None and strategy not in names:
        why = (
            f"the plan's strategy {strategy!r} has no task at the scene's {plant.failure_point} "
            f"(it does not fail that section within Δ and Θ); the scene scored {names}"
        )
        filt0 = check_candidates(plant, qm, spec, failure.motions, grasped, _check(p))
        return ScenePlan(plant, spec, failure, qm, filt0, None, {"index": None}, strategy, why)
    pos = np.asarray(p.crop_position, float)
    filt = check_candidates(plant, qm, spec, failure.motions, grasped, _check(p))
    mine = (
        np.ones(len(names), bool) if strategy is None else np.array([n == strategy for n in names])
    )
    if run.reach:
        score = np.where(mine, qm.ratios, -np.inf)
        rc = ReachCheck(score=score)
        filt = check_reach(plant, qm, filt, gripper_robot(spec), pos, failure.motions, rc)
    ok = filt.ok & mine
    best = np.max(np.where(ok, qm.ratios, -np.inf), axis=-1)
    keep = np.argwhere(np.isfinite(best))
    if not len(keep):
        why = "no candidate survived the scene's filters" + (
            "" if strategy is None else f" for the plan's strategy {strategy!r}"
        )
        return ScenePlan(plant, spec, failure, qm, filt, None, {"index": None}, strategy, why)
    top = work_size(20, 8) if run.top is None else int(run.top)
    keep = keep[np.argsort(-best[tuple(keep.T)], kind="stable")[:top]]
    n = work_size(300, 40) if run.n_samples is None else int(run.n_samples)
    u = crop_uncertainty(m, seed=run.seed)  # the row's CVs (sweepable), else the defaults
    mc = MonteCarlo(n, run.seed, keep, batched=run.batched)
    sampled = qm if strategy is None else task_subset(qm, [strategy])
    robust = crop_sampling(m, plant, sampled).robust_map(u, mc)
    allowed = filt.ok if strategy is None else filt.ok[..., [names.index(strategy)]]
    return ScenePlan(plant, spec, failure, qm, filt, robust, robust.recommend(ok=allowed), strategy)


def _check(p) -> CollisionCheck:
    """The collision check of a row: the gripper approaches horizontally from the robot's side."""
    pos = np.asarray(p.crop_position, float)
    toward = np.array([pos[0], pos[1], 0.0]) / max(float(np.hypot(pos[0], pos[1])), 1e-12)
    return CollisionCheck(toward=tuple(toward))
