r"""Which failure strategies a crop row scores, with which failure wrench and rows: the one rule.

A stem can be made to fail by bending, twisting or pulling it, or by two or three of these at
once (issue 18).  :func:`strategy_choices` decides, for one crop row and its eq. (9) task, which
of them are candidates, which fail the stem within Δ and Θ, which have a task of their own in a
Q map (the others are the task of another, ``same_as``), and each one's failure wrench at O and
the rows its task prescribes.  It is the only place this is decided: the harvest plan scores and
ranks its choices (:func:`fracgrasp.harvest.strategies.strategy_candidates`), and the scene scores
the same ones at its failure section (:func:`scored_strategy_tasks`, used by
:func:`fracgrasp.scene.failure_point.row_failure`; at a pedicel the scene takes the plan's tasks,
which are this rule's).

* The paper's ``bend``, ``twist`` and ``bend+twist`` (:func:`paper_choices`): on a ``uniform``
  row eq. (9) as printed, the moments only (:func:`fracgrasp.crop.models.strategy_tasks`; when
  it is infeasible only its relaxed optimum, scored but not feasible), with the ``'moment'``
  rows prescribed; on an ``abscission`` row the joint's ``bend``, ``twist`` and
  ``bend_and_twist`` of :func:`fracgrasp.crop.detachment.strategy_loads` (eq. 9 on the joint,
  weighed by the hand's force), so that one plan rests on one stem model.
* ``pull``, ``twist_and_pull``, ``bend_and_pull`` and ``bend_twist_and_pull``: eq. (9) with the
  axial force (:func:`fracgrasp.crop.detachment.strategy_loads`,
  :func:`fracgrasp.mechanics.axial.failure_load`), with the axial force row prescribed too
  (:data:`fracgrasp.grasping.planner.AXIAL_COMPONENTS`); a strategy whose cheapest load is
  another's is that one's task, except that on a uniform row the lever-weighted bend and twist
  (no pull) is not the paper's eq. (9) optimum and is scored as its own ``'moment'`` task.

A negligible pull
-----------------
A strategy with a pull whose optimum pulls with less than :data:`NEGLIGIBLE_PULL` (0.1 %) of the
stem's pure failure pull :math:`F_0` (``pure_axial_force``: :math:`F / F_0` is the pull's share of
the failure stress at the outer fibre, :math:`σ_{axial} / S` on the beam, :math:`σ / σ_t` on the
joint) is reported as the strategy without it (:func:`without_pull`, ``same_as``), when that one
is feasible and scored: the cherry's ``bend_twist_and_pull`` with :math:`F = 7 \cdot 10^{-5}`
N (:math:`F / F_0 \approx 10^{-5}`) is its ``bend+twist``, the tomato's ``bend_and_pull`` with
0.015 N its ``bend``.  Such a pull carries less of the failure than any input is known to (the
strengths' spreads are 10 % and more), and the rest of the load fails the stem within
:math:`F / F_0` of the failure surface; yet scored as its own task it asks the grasp to deliver
that pull as well (a force row of the task), so its Q differs from the pure strategy's by the
cost of a load that does nothing, percents when the moments are small (the cherry's, 2 % below
its bend+twist on a 4 x 4 map of 8-sided pyramids).  ``same_as`` chains are followed to a scored
task (the tomato's ``bend_twist_and_pull``, whose optimum is its ``bend_and_pull``, is the
``bend`` task).  The sensitivity's fast model applies the same rule per sample
(:class:`fracgrasp.harvest.sensitivity.PlanModel`, with :func:`negligible_pull`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..grasping.planner import AXIAL_COMPONENTS
from .detachment import strategy_loads
from .models import TASK_STRATEGY_SETS, StrategyTask, TaskResult, strategy_tasks
from .parameters import CropParameters

__all__ = [
    "PAPER_STRATEGIES",
    "PULL_STRATEGIES",
    "STRATEGY_SETS",
    "STRATEGY_LOADS",
    "PAPER_LOADS",
    "NEGLIGIBLE_PULL",
    "without_pull",
    "negligible_pull",
    "StrategyChoice",
    "strategy_choices",
    "paper_choices",
    "scored_tasks",
    "scored_strategy_tasks",
]

STRATEGY_SETS = TASK_STRATEGY_SETS
"""``strategies=``: every strategy (``'all'``) or the paper's (``'paper'``), each in order."""

PAPER_STRATEGIES = STRATEGY_SETS["paper"]
"""The paper's strategies (§V.B.3): pure bending, pure torsion, eq. (9)'s combined optimum."""

PULL_STRATEGIES = tuple(n for n in STRATEGY_SETS["all"] if n not in PAPER_STRATEGIES)
"""The strategies with an axial force (:data:`fracgrasp.mechanics.axial.STRATEGIES`)."""

STRATEGY_LOADS = {
    "bend": ("M_b",),
    "twist": ("M_t",),
    "bend+twist": ("M_b", "M_t"),
    "pull": ("F",),
    "twist_and_pull": ("F", "M_t"),
    "bend_and_pull": ("F", "M_b"),
    "bend_twist_and_pull": ("F", "M_b", "M_t"),
}
"""The loads each strategy may use (the near-tie rule of
:func:`fracgrasp.harvest.strategies.choose_strategy` counts them)."""

PAPER_LOADS = {"bend": "bend", "twist": "twist", "bend+twist": "bend_and_twist"}
"""The :func:`fracgrasp.crop.detachment.strategy_loads` key of each paper strategy (abscission rows)."""

NEGLIGIBLE_PULL = 1e-3
"""A pull below this fraction of the stem's pure failure pull F_0 is no part of a strategy (see
the module docstring, "A negligible pull")."""

_PAPER_MODE = {"bending": "bend", "torsion": "twist"}
_AXIAL_MODE = {"bend_and_twist": "bend+twist"}
_WITHOUT_PULL = {"twist_and_pull": "twist", "bend_and_pull": "bend"}
_MOMENT = "moment"


def without_pull(strategy: str, joint: bool) -> str | None:
    """The strategy of ``strategy``'s loads without the pull, or None when there is none.

    On a uniform row the lever-weighted bend and twist is not one of the paper's tasks (its
    ``bend+twist`` is eq. 9 as printed), so ``bend_twist_and_pull`` has none there.

    Examples
    --------
    >>> without_pull("twist_and_pull", False), without_pull("bend_twist_and_pull", True)
    ('twist', 'bend+twist')
    >>> without_pull("bend_twist_and_pull", False) is None, without_pull("pull", True) is None
    (True, True)
    """
    if strategy not in STRATEGY_LOADS:
        raise ValueError(f"strategy must be one of {tuple(STRATEGY_LOADS)}, got {strategy!r}")
    if strategy == "bend_twist_and_pull":
        return "bend+twist" if joint else None
    return _WITHOUT_PULL.get(strategy)


def negligible_pull(force, pure_pull):
    """Whether a pull ``force`` (N) is below :data:`NEGLIGIBLE_PULL` of ``pure_pull`` F_0 (N); arrays too.

    Examples
    --------
    >>> bool(negligible_pull(7.03e-5, 8.175)), bool(negligible_pull(0.02, 8.175))
    (True, False)
    """
    return np.asarray(force) < NEGLIGIBLE_PULL * np.asarray(pure_pull)


@dataclass(frozen=True, eq=False)
class StrategyChoice:
    """One failure strategy of a crop row: its failure wrench, its rows, whether it is scored.

    Attributes
    ----------
    strategy : str
        A name of :data:`STRATEGY_LOADS`.
    wrench : ndarray (6,)
        ``[0, 0, -F, M_b, 0, M_t]`` at O (N, N m) in the frame of :class:`fracgrasp.Fruit` (the
        stem along z, the fruit below O: a pull on the fruit is ``-F e_z``): the failure wrench,
        or for a strategy that Δ or Θ rules out the pure load it would need.
    components : str
        The rows its task prescribes (``'moment'``, or ``'axial_moment'`` with a pull).
    feasible : bool
        Whether its loads fail the stem within Δ and Θ.
    scored : bool
        Whether it has its own task in a map (False: ruled out, or the same task as ``same_as``).
    same_as : str or None
        The scored strategy whose task this one's optimum is (``twist_and_pull`` whose cheapest
        load is a straight pull is the ``pull`` task).
    note : str
        Why it is infeasible, the same as another, or relaxed; '' otherwise.
    """

    strategy: str
    wrench: np.ndarray
    components: str
    feasible: bool
    scored: bool
    same_as: str | None = None
    note: str = ""

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGY_LOADS:
            raise ValueError(
                f"strategy must be one of {tuple(STRATEGY_LOADS)}, got {self.strategy!r}"
            )
        w = np.asarray(self.wrench, dtype=float).reshape(-1)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise ValueError(f"wrench must be a finite 6-vector (N, N·m), got {self.wrench!r}")
        object.__setattr__(self, "wrench", w)

    @property
    def n_loads(self) -> int:
        return len(STRATEGY_LOADS[self.strategy])

    @property
    def task(self) -> StrategyTask:
        """Its task in a map (:class:`fracgrasp.crop.models.StrategyTask`)."""
        return StrategyTask(np.asarray(self.wrench, dtype=float), self.components, self.feasible)


def strategy_choices(
    p: CropParameters, task: TaskResult, strategies: str = "all", loads=None
) -> tuple[StrategyChoice, ...]:
    """Every strategy of ``STRATEGY_SETS[strategies]`` for the crop row ``p``, in order (see the
    module docstring): the paper's from the row's stem model (:func:`paper_choices`), those with a
    pull from :func:`fracgrasp.crop.detachment.strategy_loads` (levers :math:`l_b, l_t`), one task
    per distinct optimum, a negligible pull dropped.

    ``task`` is the row's eq. (9) task (:func:`fracgrasp.crop.models.failure_task`), ``loads``
    its :func:`fracgrasp.crop.detachment.strategy_loads` (computed when None).
    """
    if strategies not in STRATEGY_SETS:
        raise ValueError(f"strategies must be one of {tuple(STRATEGY_SETS)}, got {strategies!r}")
    loads = strategy_loads(p) if loads is None else loads
    out = list(paper_choices(p, task, loads))
    if strategies == "paper":
        return tuple(out)
    joint = p.failure_model == "abscission"
    for name in PULL_STRATEGIES:
        w = loads[name]
        if not w.feasible:  # a pull has no motion limit, so this is never reached on the table
            wrench = np.array([0.0, 0.0, -w.pure_axial_force, 0.0, 0.0, 0.0])
            out.append(StrategyChoice(name, wrench, AXIAL_COMPONENTS, False, False, note=w.reason))
        elif w.mode == name:
            target = _pull_dropped(name, w, out, joint)
            if target is None:
                out.append(StrategyChoice(name, w.wrench, AXIAL_COMPONENTS, True, True))
            else:
                why = (
                    f"its pull, F = {w.F:.3g} N, is {w.F / w.pure_axial_force:.2g} of the pull that "
                    f"alone fails the stem (below {NEGLIGIBLE_PULL:g}): the {target} task"
                )
                out.append(
                    StrategyChoice(name, w.wrench, AXIAL_COMPONENTS, True, False, target, why)
                )
        else:
            like = str(_AXIAL_MODE.get(w.mode or "", w.mode))
            why = f"its cheapest load is the {like} (the {like} task)"
            if like == "bend+twist" and not joint:
                # the lever-weighted bend and twist: not the paper's eq. (9) optimum, so its own task
                why = "its cheapest load has no pull: a bend and twist weighed by the hand's force"
                out.append(StrategyChoice(name, w.wrench, _MOMENT, True, True, note=why))
            else:
                out.append(StrategyChoice(name, w.wrench, AXIAL_COMPONENTS, True, False, like, why))
    return _follow_same_as(out)


def _follow_same_as(choices) -> tuple[StrategyChoice, ...]:
    """Each ``same_as`` pointed on to a scored task: a strategy whose optimum is another's that a
    negligible pull made the task of a third (the tomato's bend_twist_and_pull, whose optimum is
    its bend_and_pull, is the bend task)."""
    by_name = {s.strategy: s for s in choices}
    out = []
    for s in choices:
        seen = {s.strategy}
        while s.same_as in by_name and not by_name[s.same_as].scored:
            nxt = by_name[s.same_as]
            if nxt.same_as is None or nxt.same_as in seen:
                break
            seen.add(nxt.same_as)
            s = replace(s, same_as=nxt.same_as, note=f"{s.note}; {nxt.strategy}: {nxt.note}")
        out.append(s)
    return tuple(out)


def _pull_dropped(name: str, w, choices, joint: bool) -> str | None:
    """The scored task a strategy with a negligible pull is reported as (None: its own task)."""
    reduced = without_pull(name, joint)
    if reduced is None or not negligible_pull(w.F, w.pure_axial_force):
        return None
    by_name = {s.strategy: s for s in choices}
    target = by_name.get(reduced)
    if target is None or not target.feasible:
        return None
    if target.scored:
        return target.strategy
    return target.same_as if target.same_as in by_name and by_name[target.same_as].scored else None


def paper_choices(p: CropParameters, task: TaskResult, loads=None) -> tuple[StrategyChoice, ...]:
    """The paper's ``bend``, ``twist`` and ``bend+twist`` of the row ``p``, from its stem model.

    On a ``uniform`` row: eq. (9) ``task`` as printed (:func:`fracgrasp.crop.models.strategy_tasks`;
    when it is infeasible, only its relaxed optimum, scored but marked infeasible; a pure load
    that Δ or Θ rules out has the reason of ``loads``).  On an ``abscission`` row: the joint's
    loads of :func:`fracgrasp.crop.detachment.strategy_loads` (``loads``, computed when None),
    ``bend``, ``twist`` and ``bend_and_twist`` (eq. 9 on the joint, weighed by the hand's force),
    each feasible as its load is; when none of the three is, the pure bend and the pure twist are
    scored but marked infeasible (the joint's relaxation: the limit each breaks is in its note),
    as the beam's relaxed optimum is.
    """
    loads = strategy_loads(p) if loads is None else loads
    if p.failure_model == "abscission":
        return _joint_choices(loads)
    tasks = strategy_tasks(task)
    relaxed = not task.feasible
    out: list[StrategyChoice] = []
    for name in PAPER_STRATEGIES:
        if name in tasks:
            note = f"only with a relaxed limit: {task.relaxation}" if relaxed else ""
            out.append(StrategyChoice(name, tasks[name], _MOMENT, not relaxed, True, note=note))
        elif name == "bend+twist" and relaxed:
            why = "no bend and twist fails the stem within Δ and Θ (eq. 9)"
            out.append(StrategyChoice(name, task.task.wrench, _MOMENT, False, False, note=why))
        elif name == "bend+twist":
            same = _PAPER_MODE[task.failure.mode or ""]
            why = f"eq. (9)'s optimum is the pure {same} (the {same} task)"
            out.append(StrategyChoice(name, task.failure.wrench, _MOMENT, True, False, same, why))
        else:
            out.append(_ruled_out(name, loads[name]))
    return tuple(out)


def _pure_wrench(name: str, w) -> np.ndarray:
    wrench = np.zeros(6)
    if name == "bend":
        wrench[3] = w.pure_bending_moment
    elif name == "twist":
        wrench[5] = w.pure_torsion_moment
    return wrench


def _ruled_out(name: str, w) -> StrategyChoice:
    """A paper strategy that Δ or Θ rules out: its pure load (none for bend+twist), its reason."""
    return StrategyChoice(name, _pure_wrench(name, w), _MOMENT, False, False, note=w.reason)


def _joint_choices(loads) -> tuple[StrategyChoice, ...]:
    """The paper's three strategies on an abscission row (see :func:`paper_choices`)."""
    if not any(loads[PAPER_LOADS[n]].feasible for n in PAPER_STRATEGIES):
        out = []
        for name in PAPER_STRATEGIES:
            w = loads[PAPER_LOADS[name]]
            if name == "bend+twist":
                why = f"only with a relaxed limit: {w.reason} (the pure bend and twist are scored)"
                out.append(
                    StrategyChoice(name, _pure_wrench(name, w), _MOMENT, False, False, note=why)
                )
            else:
                note = f"only with a relaxed limit: {w.reason}"
                out.append(
                    StrategyChoice(name, _pure_wrench(name, w), _MOMENT, False, True, note=note)
                )
        return tuple(out)
    out = []
    for name in PAPER_STRATEGIES:
        w = loads[PAPER_LOADS[name]]
        if not w.feasible:
            out.append(_ruled_out(name, w))
        elif w.mode == PAPER_LOADS[name]:
            out.append(StrategyChoice(name, w.wrench, _MOMENT, True, True))
        else:
            same = str(_AXIAL_MODE.get(w.mode or "", w.mode))
            why = f"its cheapest load on the abscission joint is the pure {same} (the {same} task)"
            out.append(StrategyChoice(name, w.wrench, _MOMENT, True, False, same, why))
    return tuple(out)


def scored_tasks(choices) -> dict[str, StrategyTask]:
    """The scored ones of ``choices`` (:class:`StrategyChoice`, or the plan's scores), in order,
    as tasks (name -> :class:`fracgrasp.crop.models.StrategyTask`)."""
    return {s.strategy: s.task for s in choices if s.scored}


def scored_strategy_tasks(
    p: CropParameters, task: TaskResult, strategies: str = "all"
) -> dict[str, StrategyTask]:
    """The strategies of ``STRATEGY_SETS[strategies]`` that have a task of their own on the row
    ``p`` (eq. 9 ``task``), in order: :func:`scored_tasks` of :func:`strategy_choices`, the
    scene's tasks (:func:`fracgrasp.scene.failure_point.row_failure`)."""
    return scored_tasks(strategy_choices(p, task, strategies))
