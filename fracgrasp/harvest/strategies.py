r"""The failure strategies a harvest plan scores: their tasks, the rows they prescribe, the choice.

A stem can be made to fail by bending, twisting or pulling it, or by two or three of these at
once (issue 18).  Which of them a crop row scores, with which failure wrench and rows, is decided
once, on the crop floor, by :func:`fracgrasp.crop.strategies.strategy_choices` (the paper's
``bend``, ``twist`` and ``bend+twist`` on the row's stem model, the uniform beam or the abscission
joint; ``pull``, ``twist_and_pull``, ``bend_and_pull`` and ``bend_twist_and_pull`` with the axial
force row prescribed; a negligible pull dropped, :data:`NEGLIGIBLE_PULL`): the scene scores the
same choices (:func:`fracgrasp.crop.strategies.scored_strategy_tasks`).  Here each becomes a
:class:`StrategyScore` (:func:`strategy_candidates`), gets its best grasp in the plan's map, and
the plan ranks them and chooses (:func:`choose_strategy`, :func:`rank_strategies`).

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
stem's pure failure pull is reported as the strategy without it (``same_as``): why, and the
cherry's and the tomato's cases, in :mod:`fracgrasp.crop.strategies`.  The sensitivity's fast
model applies the same rule per sample (:class:`fracgrasp.harvest.sensitivity.PlanModel`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace

import numpy as np

from ..crop.models import CropModels
from ..crop.strategies import (
    NEGLIGIBLE_PULL,
    PAPER_LOADS,
    PAPER_STRATEGIES,
    PULL_STRATEGIES,
    STRATEGY_LOADS,
    STRATEGY_SETS,
    StrategyChoice,
    negligible_pull,
    paper_choices,
    strategy_choices,
    without_pull,
)
from ..grasping.planner import Recommendation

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


@dataclass(frozen=True, eq=False)
class StrategyScore(StrategyChoice):
    """One failure strategy of a plan: the crop row's choice (:class:`fracgrasp.crop.strategies.StrategyChoice`:
    its failure wrench, rows, whether Δ and Θ allow it, whether it has its own task) and its best grasp.

    Attributes
    ----------
    strategy, wrench, components, feasible, scored, same_as, note
        As :class:`fracgrasp.crop.strategies.StrategyChoice` (:func:`fracgrasp.crop.strategies.strategy_choices`).
    ratio : float or None
        Its best grasp's ratio (eq. 14), or that of ``same_as``; None when not scored.
    recommendation : Recommendation or None
        Its best grasp.
    rank : int
        1 for the recommended strategy (0 until ranked).
    """

    ratio: float | None = None
    recommendation: Recommendation | None = None
    rank: int = 0

    @classmethod
    def of(cls, choice: StrategyChoice) -> StrategyScore:
        """A choice not yet scored (its fields as they are)."""
        return cls(**{f.name: getattr(choice, f.name) for f in fields(StrategyChoice)})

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
    """Every strategy of ``STRATEGY_SETS[strategies]`` for the crop row ``m``, not yet scored:
    :func:`fracgrasp.crop.strategies.strategy_choices` of its row and eq. (9) task (which are
    candidates, feasible, scored, their wrench and rows, a negligible pull dropped)."""
    return tuple(map(StrategyScore.of, strategy_choices(m.params, m.task, strategies)))


def paper_strategies(m: CropModels, loads=None) -> tuple[StrategyScore, ...]:
    """The paper's ``bend``, ``twist`` and ``bend+twist`` of the row ``m``, from its stem model
    (:func:`fracgrasp.crop.strategies.paper_choices`; ``loads``, the row's
    :func:`fracgrasp.crop.detachment.strategy_loads`, computed when None)."""
    return tuple(map(StrategyScore.of, paper_choices(m.params, m.task, loads)))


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
