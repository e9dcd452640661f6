r"""The failure strategies a harvest plan scores: their tasks, the rows they prescribe, the choice.

A stem can be made to fail by bending, twisting or pulling it, or by two or three of these at
once (issue 18).  :func:`strategy_candidates` lists them for one crop row:

* the paper's ``bend``, ``twist`` and ``bend+twist`` (eq. 9 as printed, the moments only:
  :func:`fracgrasp.crop.models.strategy_tasks`), scored with the moment rows prescribed; on a
  row whose ``failure_model`` is ``abscission`` they are the joint's ``bend``, ``twist`` and
  ``bend_and_twist`` of :func:`fracgrasp.crop.detachment.strategy_loads` instead
  (:func:`paper_strategies`), so that one plan rests on one stem model;
* ``pull``, ``twist_and_pull``, ``bend_and_pull`` and ``bend_twist_and_pull``, eq. (9) with the
  axial force (:func:`fracgrasp.crop.detachment.strategy_loads`,
  :func:`fracgrasp.mechanics.axial.failure_load`), scored with the axial force row prescribed
  too (:data:`fracgrasp.grasping.planner.AXIAL_COMPONENTS`).

The two norms
-------------
Within a strategy that mixes a force with a moment, eq. (9)'s norm must weigh them.  The
package's weighting is used: each moment is divided by the lever arm the hand applies it with,

.. math::

    \min \; \|(F,\; M_b / l_b,\; M_t / l_t)\| \quad \text{(N)},

with :math:`l_b` from O to the centre of the fruit and :math:`l_t` the fruit's equatorial radius
(:func:`fracgrasp.crop.detachment.crop_levers`): the objective is the force the hand applies.
The paper's three strategies keep eq. (9) as printed, :math:`\min \|(M_b, M_t)\|`, on a
uniform row; an abscission row has only the weighted norm (its ``bend+twist`` is the joint's).

Across strategies no norm is needed.  The best grasp of strategy :math:`s` has the ratio
:math:`\lambda_s = \|w_s^*\| / \|w_{s,y}\|` (eq. 14): the largest multiple of its failure
wrench the grasp delivers with :math:`f_{\max}` per finger, so it needs

.. math::

    f_s = f_{\max} / \lambda_s \quad \text{(N per finger)}

to break the stem (eq. 15 is linear in :math:`f_{\max}`).  That contact force has the same
unit for a pull and a twist, and :math:`\lambda_s` does not change when forces are weighed
against moments differently (both wrenches lie along one direction).  The plan recommends the
strategy that needs the least squeeze, the largest :math:`\lambda_s` (:func:`choose_strategy`),
with one rule for near ties: ratios within :func:`strategy_margin` of the best,
:math:`1 - \cos(\pi / n_s)` (the most an inscribed :math:`n_s`-sided pyramid under-reads a
friction cone, 2.2 % at 15 sides), are not told apart by the model, and the strategy with
fewer loads among them is kept (the tomato's bend with a 0.015 N pull is its bend).
A strategy whose loads fit within Δ and Θ only after a relaxation (the paper's eq. 9 when it is
infeasible) is scored but recommended only when no feasible strategy has a ratio above 0.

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
its bend+twist on a 4 x 4 map of 8-sided pyramids).
The sensitivity's fast model applies the same rule per sample
(:func:`fracgrasp.harvest.sensitivity.PlanModel`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from ..crop.detachment import strategy_loads
from ..crop.models import CropModels, strategy_tasks
from ..grasping.planner import AXIAL_COMPONENTS, Recommendation

__all__ = [
    "PAPER_STRATEGIES",
    "PULL_STRATEGIES",
    "STRATEGY_SETS",
    "STRATEGY_LOADS",
    "StrategyScore",
    "strategy_candidates",
    "paper_strategies",
    "PAPER_LOADS",
    "strategy_margin",
    "choose_strategy",
    "rank_strategies",
    "load_words",
    "NEGLIGIBLE_PULL",
    "without_pull",
    "negligible_pull",
]

PAPER_STRATEGIES = ("bend", "twist", "bend+twist")
"""The paper's strategies (§V.B.3): pure bending, pure torsion, eq. (9)'s combined optimum."""

PULL_STRATEGIES = ("pull", "twist_and_pull", "bend_and_pull", "bend_twist_and_pull")
"""The strategies with an axial force (:data:`fracgrasp.mechanics.axial.STRATEGIES`)."""

STRATEGY_SETS = {"all": PAPER_STRATEGIES + PULL_STRATEGIES, "paper": PAPER_STRATEGIES}
"""``strategies=`` of :func:`fracgrasp.harvest.plan.plan_harvest`: every strategy, or the paper's."""

STRATEGY_LOADS = {
    "bend": ("M_b",),
    "twist": ("M_t",),
    "bend+twist": ("M_b", "M_t"),
    "pull": ("F",),
    "twist_and_pull": ("F", "M_t"),
    "bend_and_pull": ("F", "M_b"),
    "bend_twist_and_pull": ("F", "M_b", "M_t"),
}
"""The loads each strategy may use (the near-tie rule of :func:`choose_strategy` counts them)."""

_PAPER_MODE = {"bending": "bend", "torsion": "twist"}
_AXIAL_MODE = {"bend_and_twist": "bend+twist"}

NEGLIGIBLE_PULL = 1e-3
"""A pull below this fraction of the stem's pure failure pull F_0 is no part of a strategy (see
the module docstring, "A negligible pull")."""

_WITHOUT_PULL = {"twist_and_pull": "twist", "bend_and_pull": "bend"}


def without_pull(strategy: str, joint: bool) -> str | None:
    """The plan's strategy of ``strategy``'s loads without the pull, or None when there is none.

    On a uniform row the lever-weighted bend and twist is not one of the plan's tasks (its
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
class StrategyScore:
    """One failure strategy of a plan: its failure wrench, whether Δ and Θ allow it, its best grasp.

    Attributes
    ----------
    strategy : str
        A name of :data:`STRATEGY_LOADS`.
    wrench : ndarray (6,)
        ``[0, 0, -F, M_b, 0, M_t]`` at O (N, N m): the failure wrench, or for a strategy that Δ
        or Θ rules out the pure load it would need.
    components : str
        The rows its task prescribes (``'moment'``, or ``'axial_moment'`` with a pull).
    feasible : bool
        Whether its loads fail the stem within Δ and Θ.
    scored : bool
        Whether it has its own task in the plan's map (False: ruled out, or the same task as
        ``same_as``).
    same_as : str or None
        The strategy whose task this one's optimum is (``twist_and_pull`` whose cheapest load is
        a straight pull is the ``pull`` task).
    note : str
        Why it is infeasible, the same as another, or relaxed; '' otherwise.
    ratio : float or None
        Its best grasp's ratio (eq. 14), or that of ``same_as``; None when not scored.
    recommendation : Recommendation or None
        Its best grasp.
    rank : int
        1 for the recommended strategy (0 until ranked).
    """

    strategy: str
    wrench: np.ndarray
    components: str
    feasible: bool
    scored: bool
    same_as: str | None = None
    note: str = ""
    ratio: float | None = None
    recommendation: Recommendation | None = None
    rank: int = 0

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

    def as_dict(self) -> dict:
        """The entry of ``HarvestPlan.results()["strategies"]`` (JSON-ready)."""
        ratio = None if self.ratio is None or not math.isfinite(self.ratio) else float(self.ratio)
        return {
            "strategy": self.strategy,
            "load": load_words(self.wrench),
            "wrench": [float(x) for x in self.wrench],
            "Q": ratio,
            "grasp": None if self.recommendation is None else str(self.recommendation),
            "feasible": bool(self.feasible),
            "rank": int(self.rank),
            "note": self.note,
        }


def load_words(wrench) -> str:
    """A failure wrench in words with units, e.g. ``'F = 24.8 N, M_t = 0.149 N·m'``.

    Examples
    --------
    >>> load_words([0, 0, -24.77, 0, 0, 0.1495])
    'F = 24.8 N, M_t = 0.149 N·m'
    """
    w = np.asarray(wrench, dtype=float)
    parts = []
    if w[2] != 0:
        parts.append(f"F = {-w[2]:.3g} N")
    if w[3] != 0:
        parts.append(f"M_b = {w[3]:.3g} N·m")
    if w[5] != 0:
        parts.append(f"M_t = {w[5]:.3g} N·m")
    return ", ".join(parts) if parts else "none"


def strategy_candidates(m: CropModels, strategies: str = "all") -> tuple[StrategyScore, ...]:
    """Every strategy of ``STRATEGY_SETS[strategies]`` for the crop row ``m``, not yet scored.

    The paper's from the row's stem model (:func:`paper_strategies`); those with a pull from
    :func:`fracgrasp.crop.detachment.strategy_loads` (levers :math:`l_b, l_t`), one task per
    distinct optimum.
    """
    if strategies not in STRATEGY_SETS:
        raise ValueError(f"strategies must be one of {tuple(STRATEGY_SETS)}, got {strategies!r}")
    loads = strategy_loads(m.params)
    out = list(paper_strategies(m, loads))
    if strategies == "paper":
        return tuple(out)
    joint = m.params.failure_model == "abscission"
    for name in PULL_STRATEGIES:
        w = loads[name]
        if not w.feasible:  # a pull has no motion limit, so this is never reached on the table
            wrench = np.array([0.0, 0.0, -w.pure_axial_force, 0.0, 0.0, 0.0])
            out.append(StrategyScore(name, wrench, AXIAL_COMPONENTS, False, False, note=w.reason))
        elif w.mode == name:
            target = _pull_dropped(name, w, out, joint)
            if target is None:
                out.append(StrategyScore(name, w.wrench, AXIAL_COMPONENTS, True, True))
            else:
                why = (
                    f"its pull, F = {w.F:.3g} N, is {w.F / w.pure_axial_force:.2g} of the pull that "
                    f"alone fails the stem (below {NEGLIGIBLE_PULL:g}): the {target} task"
                )
                out.append(
                    StrategyScore(name, w.wrench, AXIAL_COMPONENTS, True, False, target, why)
                )
        else:
            like = str(_AXIAL_MODE.get(w.mode or "", w.mode))
            why = f"its cheapest load is the {like} (the {like} task)"
            if like == "bend+twist" and not joint:
                # the lever-weighted bend and twist: not the paper's eq. (9) optimum, so its own task
                why = "its cheapest load has no pull: a bend and twist weighed by the hand's force"
                out.append(StrategyScore(name, w.wrench, "moment", True, True, note=why))
            else:
                out.append(StrategyScore(name, w.wrench, AXIAL_COMPONENTS, True, False, like, why))
    return _follow_same_as(out)


def _follow_same_as(scores) -> tuple[StrategyScore, ...]:
    """Each ``same_as`` pointed on to a scored task: a strategy whose optimum is another's that a
    negligible pull made the task of a third (the tomato's bend_twist_and_pull, whose optimum is
    its bend_and_pull, is the bend task)."""
    by_name = {s.strategy: s for s in scores}
    out = []
    for s in scores:
        seen = {s.strategy}
        while s.same_as in by_name and not by_name[s.same_as].scored:
            nxt = by_name[s.same_as]
            if nxt.same_as is None or nxt.same_as in seen:
                break
            seen.add(nxt.same_as)
            s = replace(s, same_as=nxt.same_as, note=f"{s.note}; {nxt.strategy}: {nxt.note}")
        out.append(s)
    return tuple(out)


def _pull_dropped(name: str, w, scores, joint: bool) -> str | None:
    """The scored task a strategy with a negligible pull is reported as (None: its own task)."""
    reduced = without_pull(name, joint)
    if reduced is None or not negligible_pull(w.F, w.pure_axial_force):
        return None
    by_name = {s.strategy: s for s in scores}
    target = by_name.get(reduced)
    if target is None or not target.feasible:
        return None
    if target.scored:
        return target.strategy
    return target.same_as if target.same_as in by_name and by_name[target.same_as].scored else None


def paper_strategies(m: CropModels, loads=None) -> tuple[StrategyScore, ...]:
    """The paper's ``bend``, ``twist`` and ``bend+twist`` of the row ``m``, from its stem model.

    On a ``uniform`` row: the row's eq. (9) task as printed (:func:`fracgrasp.crop.models.strategy_tasks`;
    when it is infeasible, only its relaxed optimum, scored but marked infeasible).  On an
    ``abscission`` row: the joint's loads of :func:`fracgrasp.crop.detachment.strategy_loads`
    (``loads``, computed when None), ``bend``, ``twist`` and ``bend_and_twist`` (eq. 9 on the
    joint, weighed by the hand's force), each feasible as its load is; when none of the three is,
    the pure bend and the pure twist are scored but marked infeasible (the joint's relaxation:
    the limit each breaks is in its note), as the beam's relaxed optimum is.
    """
    loads = strategy_loads(m.params) if loads is None else loads
    if m.params.failure_model == "abscission":
        return _joint_strategies(loads)
    task = m.task
    tasks = strategy_tasks(task)
    relaxed = not task.feasible
    out: list[StrategyScore] = []
    for name in PAPER_STRATEGIES:
        if name in tasks:
            note = f"only with a relaxed limit: {task.relaxation}" if relaxed else ""
            out.append(StrategyScore(name, tasks[name], "moment", not relaxed, True, note=note))
        elif name == "bend+twist" and relaxed:
            why = "no bend and twist fails the stem within Δ and Θ (eq. 9)"
            out.append(StrategyScore(name, task.task.wrench, "moment", False, False, note=why))
        elif name == "bend+twist":
            same = _PAPER_MODE[task.failure.mode or ""]
            why = f"eq. (9)'s optimum is the pure {same} (the {same} task)"
            out.append(StrategyScore(name, task.failure.wrench, "moment", True, False, same, why))
        else:
            out.append(_ruled_out(name, loads[name]))
    return tuple(out)


PAPER_LOADS = {"bend": "bend", "twist": "twist", "bend+twist": "bend_and_twist"}
"""The :func:`fracgrasp.crop.detachment.strategy_loads` key of each paper strategy (abscission rows)."""


def _pure_wrench(name: str, w) -> np.ndarray:
    wrench = np.zeros(6)
    if name == "bend":
        wrench[3] = w.pure_bending_moment
    elif name == "twist":
        wrench[5] = w.pure_torsion_moment
    return wrench


def _ruled_out(name: str, w) -> StrategyScore:
    """A paper strategy that Δ or Θ rules out: its pure load (none for bend+twist), its reason."""
    return StrategyScore(name, _pure_wrench(name, w), "moment", False, False, note=w.reason)


def _joint_strategies(loads) -> tuple[StrategyScore, ...]:
    """The paper's three strategies on an abscission row (see :func:`paper_strategies`)."""
    if not any(loads[PAPER_LOADS[n]].feasible for n in PAPER_STRATEGIES):
        out = []
        for name in PAPER_STRATEGIES:
            w = loads[PAPER_LOADS[name]]
            if name == "bend+twist":
                why = f"only with a relaxed limit: {w.reason} (the pure bend and twist are scored)"
                out.append(
                    StrategyScore(name, _pure_wrench(name, w), "moment", False, False, note=why)
                )
            else:
                note = f"only with a relaxed limit: {w.reason}"
                out.append(
                    StrategyScore(name, _pure_wrench(name, w), "moment", False, True, note=note)
                )
        return tuple(out)
    out = []
    for name in PAPER_STRATEGIES:
        w = loads[PAPER_LOADS[name]]
        if not w.feasible:
            out.append(_ruled_out(name, w))
        elif w.mode == PAPER_LOADS[name]:
            out.append(StrategyScore(name, w.wrench, "moment", True, True))
        else:
            same = str(_AXIAL_MODE.get(w.mode or "", w.mode))
            why = f"its cheapest load on the abscission joint is the pure {same} (the {same} task)"
            out.append(StrategyScore(name, w.wrench, "moment", True, False, same, why))
    return tuple(out)


def strategy_margin(n_sides: int) -> float:
    r"""Ratios closer than this (relative) are a near tie: :math:`1 - \cos(\pi / n_s)`.

    The most an inscribed ``n_sides``-sided pyramid under-reads the friction of its cone.

    Examples
    --------
    >>> round(strategy_margin(15), 4)
    0.0219
    """
    if isinstance(n_sides, bool) or not isinstance(n_sides, int | np.integer) or n_sides < 3:
        raise ValueError(f"n_sides must be an integer >= 3, got {n_sides!r}")
    return 1.0 - math.cos(math.pi / int(n_sides))


def choose_strategy(ratios: Mapping[str, float], margin: float) -> str:
    """The strategy of largest ratio, the one with fewest loads among those within ``margin``.

    ``ratios`` maps strategy names (:data:`STRATEGY_LOADS`) to their best grasp's ratio; ties
    in loads go to the larger ratio, then to the order of ``ratios``.

    Examples
    --------
    >>> choose_strategy({"bend": 14.0, "bend_and_pull": 14.1, "twist": 3.0}, 0.02)
    'bend'
    >>> choose_strategy({"bend": 14.0, "bend_and_pull": 15.0}, 0.02)
    'bend_and_pull'
    """
    if not ratios:
        raise ValueError("ratios: expected at least one strategy")
    if not (0.0 <= margin < 1.0):
        raise ValueError(f"margin must be in [0, 1), got {margin!r}")
    names = list(ratios)
    best = max(float(ratios[n]) for n in names)
    near = [n for n in names if float(ratios[n]) >= best * (1.0 - margin)]
    return min(near, key=lambda n: (len(STRATEGY_LOADS[n]), -float(ratios[n]), names.index(n)))


def rank_strategies(scores, chosen: str) -> tuple[StrategyScore, ...]:
    """``scores`` with their ranks, best first: ``chosen`` is 1, then the feasible by ratio (a
    strategy with the task of another right after it), the relaxed ones, the ruled-out ones."""
    scores = list(scores)
    names = [s.strategy for s in scores]
    if chosen not in names:
        raise ValueError(f"chosen must be one of {names}, got {chosen!r}")

    def key(s: StrategyScore):
        group = 0 if s.strategy == chosen else 1 if s.feasible else 2 if s.scored else 3
        ratio = -s.ratio if s.ratio is not None and math.isfinite(s.ratio) else math.inf
        return (group, ratio, s.same_as is not None, names.index(s.strategy))

    ordered = sorted(scores, key=key)
    return tuple(replace(s, rank=r) for r, s in enumerate(ordered, start=1))
