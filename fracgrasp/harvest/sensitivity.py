r"""Which guess a crop's recommendation rests on: Sobol indices of P(success) and of the strategy.

:func:`plan_sensitivity` varies a crop row's uncertain inputs together and asks what drives two
outputs of its plan (issue 18 §7):

* **P(success)**: whether the recommended grasp, squeezed at most to the finger limit, still
  fails the stem with the recommended strategy, :math:`Y_p = 1[\text{feasible}_{s^*}(x)\ \wedge\
  f_{\max,0} / \lambda_{s^*}(x) \le f_{\lim}(x)]`, whose mean is P(success);
* **the strategy choice**: whether the best strategy at :math:`x` (eq. 14's ratios of each
  strategy's best nominal grasp, :func:`fracgrasp.harvest.strategies.choose_strategy`) is still
  the recommended one, :math:`Y_s = 1[s(x) = s^*]`.

Both are 0/1, so their variances are comparable; the indices reported per input are the
variance-weighted ones of the two (:math:`S = \sum_k V_k S_k / \sum_k V_k`, the aggregated index
of Gamboa, Janon, Klein and Lagnoux, *Electron. J. Statist.* 8 (2014) 575-603), with each
output's own in ``by_output``.  First-order and total indices come from SALib's Saltelli
sampling and estimators (:func:`SALib.sample.sobol.sample`, :func:`SALib.analyze.sobol.analyze`),
``N (D + 2)`` plan evaluations for ``D`` inputs.

The inputs and their distributions
----------------------------------
Each numeric column of the row that the plan uses is an input; its ``_src`` says what it is
(:func:`input_source`):

* ``estimate: ...``: log-uniform over ``[x / k, k x]`` (:attr:`SensitivityOptions.estimate_factor`,
  k = 2: a guess is a guess within a factor two), the Poisson ratio uniform within 0.15 of its
  value (in [0.05, 0.49]);
* ``paper ...`` and measured values: the uncertainty module's lognormal factors of mean 1
  (:func:`fracgrasp.scene.uncertainty.lognormal_factors`) with its CVs
  (:func:`fracgrasp.scene.uncertainty.crop_uncertainty`: the strength's from
  ``data/strength_variation.csv``, 10 % for the stem radius, the fruit size and the friction
  without rig logs), a measured value citing a row of ``data/field_measurements.csv``
  (``FM012``) its reported spread (an SD as the CV, a range as log-uniform bounds), a friction
  identified from rig logs the spread of its fit's 95 % intervals;
* an abscission row's joint (``abscission_radius_mm``, ``abscission_tensile_MPa``,
  ``abscission_shear_MPa``): its calibration's lognormal with the fit's correlations
  (:func:`joint_inputs`), the beam's strength left out.  The joint's radius and the stem's are
  separate inputs: the stem's sets the stiffness that turns Δ and Θ into moments, the joint's
  its failure loads (the apple's and the cherry's are one estimate, varied here independently).

The fast model
--------------
The full planner is not called per sample.  Each sample's failure loads come from closed forms
on the virtual cylinder (:func:`strategy_wrenches`: the pure loads, the motion box of eq. 7-8,
and eq. (9) and its pulls as a one-dimensional minimisation along the failure envelope, the
same problem as :func:`fracgrasp.mechanics.axial.failure_load`), and its grasp capacity from
the LP of eq. (15) at each strategy's best nominal grasp, rebuilt for the sample's friction
and fruit (contacts on the resized body, friction generators scaled by the friction factor),
all samples in one batch of :func:`fracgrasp.grasping.simplex.simplex_reach`.  The best grasp
of a strategy may move when the inputs change; this model keeps the nominal one (as the robust
map's candidates do), so it is a sensitivity of the plan as recommended.

The fast model's stem is the row's (``failure_model``, :data:`MODELS`).  On a ``uniform`` row
it is the beam above.  On an ``abscission`` row the loads are the joint's
(:func:`joint_wrenches`: the closed form of
:meth:`fracgrasp.mechanics.abscission.AbscissionJoint.cheapest_failure`, vectorised, the loads
:func:`fracgrasp.crop.detachment.strategy_loads` gives the plan), the beam's strength is not an
input, and the joint's radius, σ_t and τ_s are, spread as their calibration says
(:func:`joint_inputs`: the fit's lognormal, its correlations kept by conditioning in the order
a, σ_t, τ_s); the stem's radius, E, ν and l still set the box that Δ and Θ allow (eq. 7-8).

How close the fast loads are to the full ones (``tests/test_sensitivity_models.py``, random
rows): the joint's to round-off (a closed form both ways, <= 1e-9 relative); the beam's
minimised hand force to <= 1e-9 relative, and its loads to about 1e-6 of that force, since a
minimum located by comparing costs is located only to about the square root of the cost's
round-off (the cost is flat there: a shift δ along the envelope changes it by O(δ^2)).
A negligible pull is dropped per sample as the plan drops it
(:func:`fracgrasp.harvest.strategies.negligible_pull`).

Flips
-----
A strategy that changes inside an estimate's plausible range is a warning the report should
carry: each estimated input is swept alone across its range (the others nominal) and every
change of the recommended strategy is bracketed by bisection (:attr:`PlanSensitivity.flips`).
"""

from __future__ import annotations

import csv
import math
import re
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.stats import norm

from ..core import paths
from ..core.config import work_size
from ..crop.calibration import Calibration, fit_with_ratio_if_needed
from ..crop.detachment import ABSCISSION_MODEL
from ..crop.models import CropModels
from ..crop.parameters import ABSCISSION_COLUMNS, CropParameters
from ..crop.table import read_crop_table
from ..grasping.planner import QualityMap, quality_map
from ..grasping.quality import force_program, task_rows
from ..grasping.simplex import simplex_reach
from ..grasping.wrench_space import components_rows
from ..scene.uncertainty import DEFAULT_CV, crop_uncertainty, lognormal_factors
from .strategies import (
    STRATEGY_LOADS,
    StrategyScore,
    choose_strategy,
    negligible_pull,
    strategy_margin,
    without_pull,
)

__all__ = [
    "FIELD_MEASUREMENTS",
    "SensitivityOptions",
    "UncertainInput",
    "PlanSensitivity",
    "PlanModel",
    "input_source",
    "crop_inputs",
    "strategy_wrenches",
    "joint_inputs",
    "joint_calibration",
    "joint_wrenches",
    "MODELS",
    "sobol_indices",
    "plan_sensitivity",
    "flip_warnings",
]

FIELD_MEASUREMENTS = paths.DATA / "field_measurements.csv"
"""Published measurements (issue 18 §1); a measured crop-table value cites a row by its id."""

OUTPUTS = ("p_success", "strategy")

MODEL = "uniform beam (virtual cylinder)"
"""The stem model of the fast plan model on a ``uniform`` row (:func:`strategy_wrenches`)."""

MODELS = {"uniform": MODEL, "abscission": ABSCISSION_MODEL}
"""The fast plan model's stem for each ``failure_model``: the beam, or the row's abscission joint
(:func:`joint_wrenches`; the name :func:`fracgrasp.crop.detachment.detachment_load` gives it)."""


@dataclass(frozen=True)
class SensitivityOptions:
    """How much work a plan's sensitivity does, and what it calls a guess.

    Attributes
    ----------
    samples : int
        Saltelli base samples N (a power of two), ``N (D + 2)`` evaluations;
        ``work_size(256, 32)``.
    seed : int
    estimate_factor : float
        An estimate ``x`` is log-uniform on ``[x / k, k x]`` (> 1).
    sweep_points : int
        Points of each estimate's one-at-a-time sweep for flips (>= 2); ``work_size(17, 9)``.
    bisections : int
        Bisection steps that bracket each flip.
    sources : mapping, optional
        Column -> its ``_src`` text; None: the crop table's row of the same name (every column
        an estimate when the table has none).
    """

    samples: int = field(default_factory=lambda: work_size(256, 32))
    seed: int = 0
    estimate_factor: float = 2.0
    sweep_points: int = field(default_factory=lambda: work_size(17, 9))
    bisections: int = 6
    sources: Mapping[str, str] | None = None

    def __post_init__(self) -> None:
        n = self.samples
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2 or n & (n - 1):
            raise ValueError(f"samples must be a power of two >= 2, got {n!r}")
        if not (math.isfinite(self.estimate_factor) and self.estimate_factor > 1.0):
            raise ValueError(f"estimate_factor must be > 1, got {self.estimate_factor!r}")
        if isinstance(self.sweep_points, bool) or self.sweep_points < 2:
            raise ValueError(f"sweep_points must be a whole number >= 2, got {self.sweep_points!r}")
        if isinstance(self.bisections, bool) or self.bisections < 0:
            raise ValueError(f"bisections must be a whole number >= 0, got {self.bisections!r}")


# -- the inputs ------------------------------------------------------------------------------


@dataclass(frozen=True)
class UncertainInput:
    """One uncertain input of a plan: a crop-table column, its source and its distribution.

    Attributes
    ----------
    name : str
        The column (``stem_radius_mm``; ``friction`` for the friction matrix as one factor).
    source : {'measured', 'estimate', 'paper'}
    nominal : float
        The row's value in the column's unit.
    unit : str
    kind : {'lognormal', 'median_lognormal', 'loguniform', 'uniform'}
    spread : tuple of float
        ``(cv,)`` for a lognormal factor of mean 1, ``(log_sd,)`` for a lognormal of median
        :attr:`nominal` (a calibrated parameter, whose fit is in logarithms), ``(low, high)`` in
        the column's unit otherwise.
    key : str
        The parameter of the fast model it sets (``c``, ``S``, ``friction``, ...), as a factor
        of its nominal value (``nu`` as a value).
    given : tuple of (str, float)
        ``(input name, exponent)`` pairs of earlier inputs this one is conditional on: the
        model's parameter is ``x Π (x_k / x_k0)^e_k`` (x this input's value, x_k those inputs'),
        so that independent inputs carry a correlated joint distribution
        (:func:`joint_inputs`); empty for an input on its own.
    """

    name: str
    source: str
    nominal: float
    unit: str
    kind: str
    spread: tuple
    key: str
    given: tuple = ()

    def __post_init__(self) -> None:
        if self.source not in ("measured", "estimate", "paper"):
            raise ValueError(f"source must be measured, estimate or paper, got {self.source!r}")
        if self.kind not in _KINDS:
            raise ValueError(f"kind must be one of {_KINDS}, got {self.kind!r}")

    def values(self, u) -> np.ndarray:
        """The input at probabilities ``u`` in (0, 1) (inverse CDF), in the column's unit."""
        u = np.clip(np.asarray(u, dtype=float), 1e-12, 1.0 - 1e-12)
        if self.kind == "lognormal":
            return self.nominal * lognormal_factors(_Quantiles(u), float(self.spread[0]), u.size)
        if self.kind == "median_lognormal":
            return self.nominal * np.exp(float(self.spread[0]) * norm.ppf(u))
        lo, hi = self.spread
        if self.kind == "loguniform":
            return lo * (hi / lo) ** u
        return lo + (hi - lo) * u

    @property
    def plausible_range(self) -> tuple[float, float]:
        """The 2.5 and 97.5 % points (the bounds of a uniform or log-uniform input); of a
        conditional input (:attr:`given`), with the inputs it is conditional on at their nominal."""
        lognormal = self.kind in ("lognormal", "median_lognormal")
        lo, hi = self.values(np.array([0.025, 0.975])) if lognormal else self.spread
        return float(lo), float(hi)


_KINDS = ("lognormal", "median_lognormal", "loguniform", "uniform")


class _Quantiles:
    """Stands in for a generator in :func:`fracgrasp.scene.uncertainty.lognormal_factors`: its
    'standard normal draws' are the normal quantiles of the Sobol points, so the inputs follow the
    uncertainty module's lognormal exactly."""

    def __init__(self, u: np.ndarray) -> None:
        self._z = norm.ppf(u).reshape(-1)

    def standard_normal(self, n: int) -> np.ndarray:
        if n != self._z.size:
            raise ValueError(f"expected {self._z.size} draws, asked for {n}")
        return self._z


def input_source(src: str | None) -> str:
    """``'estimate'``, ``'paper'`` or ``'measured'`` from a ``_src`` text (none: an estimate).

    Examples
    --------
    >>> input_source("paper Table 1"), input_source("estimate: as tomato"), input_source("FM004")
    ('paper', 'estimate', 'measured')
    """
    text = (src or "").strip().lower()
    if not text or text.startswith("estimate") or text.startswith("template default"):
        return "estimate"
    if text.startswith("paper"):
        return "paper"
    return "measured"


def _field_spread(src: str) -> tuple[str, tuple] | None:
    """The spread of the field measurement a source cites (``FM012``): ``('lognormal', (cv,))``
    for an SD, ``('loguniform', (low / value, high / value))`` for a range; None without one."""
    found = re.search(r"\bFM\d{3}\b", src or "")
    if found is None or not FIELD_MEASUREMENTS.exists():
        return None
    with open(FIELD_MEASUREMENTS, newline="", encoding="utf-8") as fh:
        rows = {r["id"]: r for r in csv.DictReader(line for line in fh if not line.startswith("#"))}
    row = rows.get(found.group(0))
    if row is None:
        return None
    try:
        value = float(row["value"])
    except (TypeError, ValueError):
        return None
    kind = (row.get("spread_type") or "").strip().lower()
    if kind in ("sd", "se") and row.get("spread") and value > 0:
        return "lognormal", (min(float(row["spread"]) / value, 1.99),)
    if kind == "range" and row.get("range_low") and row.get("range_high") and value > 0:
        lo, hi = float(row["range_low"]) / value, float(row["range_high"]) / value
        if 0 < lo < hi:
            return "loguniform", (lo, hi)
    return None


def _row_sources(m: CropModels, options: SensitivityOptions) -> dict[str, str]:
    if options.sources is not None:
        return dict(options.sources)
    try:
        records = read_crop_table()
    except Exception:  # the table is optional here: without it every column is a guess
        return {}
    for rec in records:
        if rec.name == m.params.crop_name:
            return dict(rec.sources)
    return {}


_STEM_COLUMN = {
    "circle": "stem_radius_mm",
    "square": "stem_width_mm",
    "rectangle": "stem_width_mm",
    "polygon": "stem_points_mm",
}


def crop_inputs(
    m: CropModels, options: SensitivityOptions | None = None
) -> tuple[UncertainInput, ...]:
    """The uncertain inputs of a crop row's plan, with their sources and distributions."""
    opts = SensitivityOptions() if options is None else options
    p = m.params
    sources = _row_sources(m, opts)
    unc = crop_uncertainty(m, n_bootstrap=1) if m.friction.table is None else None
    k = opts.estimate_factor
    ductile = p.behaviour == "ductile"
    lim = p.motion_limits()
    given_length = bool(p.raw and p.raw.get("fruit_length_mm") is not None) or (
        "fruit_length_mm" in sources
    )
    strength = p.yield_strength if ductile else p.ultimate_strength
    assert strength is not None  # validate_parameters gives the behaviour's strength
    strength_cv = (
        unc.strength_cv if unc is not None else crop_uncertainty(m, n_bootstrap=2).strength_cv
    )
    friction_cv = unc.friction_cv if unc is not None else _log_friction_cv(m)
    joint = p.failure_model == "abscission"
    rows = [  # (column, key, nominal in the column's unit, unit, the uncertainty module's CV)
        (_STEM_COLUMN[p.stem_profile], "c", p.section().c * 1e3, "mm", DEFAULT_CV),
        ("stem_length_mm", "l", p.stem_length * 1e3, "mm", DEFAULT_CV),
        ("fruit_radius_mm", "a", p.fruit_radius * 1e3, "mm", DEFAULT_CV),
        ("youngs_modulus_MPa", "E", p.youngs_modulus / 1e6, "MPa", DEFAULT_CV),
        ("poisson_ratio", "nu", p.poisson_ratio, "", DEFAULT_CV),
        (
            "yield_strength_MPa" if ductile else "ultimate_strength_MPa",
            "S",
            strength / 1e6,
            "MPa",
            strength_cv,
        ),
        ("bruise_limit_N", "f_lim", p.bruise_limit, "N", DEFAULT_CV),
    ]
    if joint:  # the joint's strengths fail it; the beam's strength is not used
        rows = [r for r in rows if r[1] != "S"]
    if given_length:
        rows.append(("fruit_length_mm", "h", p.fruit_length * 1e3, "mm", DEFAULT_CV))
    if "max_deflection" in lim:
        rows.append(("max_deflection_mm", "delta", lim["max_deflection"] * 1e3, "mm", DEFAULT_CV))
    elif "max_bend_angle" in lim:
        rows.append(
            ("max_bend_deg", "delta", math.degrees(lim["max_bend_angle"]), "deg", DEFAULT_CV)
        )
    if "max_twist" in lim:
        rows.append(("max_twist_deg", "theta", math.degrees(lim["max_twist"]), "deg", DEFAULT_CV))
    out = []
    for col, key, nominal, unit, cv in rows:
        if nominal is None or not (math.isfinite(nominal) and nominal > 0):
            continue
        src = sources.get(col)
        out.append(_input(col, key, float(nominal), unit, (input_source(src), src, cv), k))
    if joint:
        out += joint_inputs(p, sources, k)
    if m.friction.table is None:
        cols = ("friction_mxx", "friction_mxy", "friction_myy")
        kinds = [input_source(sources.get(c)) for c in cols]
        kind = "estimate" if "estimate" in kinds else "paper" if "paper" in kinds else "measured"
        text = "; ".join(sources.get(c, "") for c in cols)
        out.append(_input("friction", "friction", 1.0, "×", (kind, text, friction_cv), k))
    else:  # identified from rig logs: measured, with the fit's spread
        out.append(
            UncertainInput(
                "friction_log", "measured", 1.0, "×", "lognormal", (friction_cv,), "friction"
            )
        )
    return tuple(out)


_JOINT_INPUTS = (  # (column, key of the fast model, the calibration's parameter, SI -> unit)
    ("abscission_radius_mm", "aj", "radius", 1e3),
    ("abscission_tensile_MPa", "st", "tensile_strength", 1e-6),
    ("abscission_shear_MPa", "ts", "shear_strength", 1e-6),
)


def joint_inputs(
    p: CropParameters, sources: Mapping[str, str], estimate_factor: float = 2.0
) -> tuple[UncertainInput, ...]:
    r"""The uncertain inputs of a row's abscission joint: its radius a, σ_t and τ_s.

    When :func:`fracgrasp.crop.calibration.fit_with_ratio_if_needed` calibrates the row (its
    crop has measured detachment loads) and the row's three values lie within the fit's 95 %
    intervals, the inputs follow the fit: ``ln θ = ln(a, σ_t, τ_s)`` is normal with the fit's
    covariance C (the profile intervals of :meth:`fracgrasp.crop.calibration.Calibration.interval`
    are its marginals), centred on the row's values.  Its correlations are strong (a pull fixes
    ``σ_t a^2``, so a larger radius means a weaker joint), and Sobol indices need independent
    inputs, so the joint normal is written in the order a, σ_t, τ_s as independent conditional
    parts (the Rosenblatt transformation, as in Mara, Tarantola and Annoni, "Non-parametric
    methods for global sensitivity analysis of model output with dependent inputs", *Environ.
    Model. Softw.* 72 (2015) 173-183, https://hal.archives-ouvertes.fr/hal-01182302):
    with ``C = L L^T`` (Cholesky), ``D = diag L`` and ``M = L D^{-1}`` (unit lower triangular),

    .. math::  \ln θ - \ln θ_0 = M (\ln x - \ln θ_0),

    x independent lognormals of median θ_0 and log-SD D: a (its prior, the row's stem radius),
    σ_t given a, τ_s given a and σ_t (:attr:`UncertainInput.given` holds M's exponents; for the
    apple ``σ_t ∝ a^{-2}`` and ``τ_s ∝ a^{-3}``, the measured pull and twist held).  An index
    of the radius thus includes what it moves through the strengths fitted with it, and a flip
    sweep of the radius keeps the measured loads.

    Otherwise (no measurement of the crop, or a row the fit does not describe) each column is
    an input on its own by its ``_src``, as every other column is (:func:`crop_inputs`).
    """
    joint = p.abscission_joint()
    if joint is None:
        raise ValueError(
            f"crop {p.crop_name!r}: failure_model 'abscission' needs {list(ABSCISSION_COLUMNS)}"
        )
    nominal = {
        "radius": joint.radius,
        "tensile_strength": joint.tensile_strength,
        "shear_strength": joint.shear_strength,
    }
    kinds = {col: input_source(sources.get(col)) for col, *_ in _JOINT_INPUTS}
    fit = joint_calibration(p)
    if fit is None:
        return tuple(
            _input(
                col,
                key,
                nominal[par] * k,
                _UNITS[col],
                (kinds[col], sources.get(col), DEFAULT_CV),
                estimate_factor,
            )
            for col, key, par, k in _JOINT_INPUTS
        )
    order = [fit.names.index(par) for _, _, par, _ in _JOINT_INPUTS]
    L = np.linalg.cholesky(fit.log_cov[np.ix_(order, order)])
    D = np.diag(L)
    M = L / D[None, :]
    out = []
    for i, (col, key, par, k) in enumerate(_JOINT_INPUTS):
        given = tuple(
            (_JOINT_INPUTS[j][0], float(M[i, j])) for j in range(i) if abs(M[i, j]) > 1e-12
        )
        out.append(
            UncertainInput(
                col,
                kinds[col],
                nominal[par] * k,
                _UNITS[col],
                "median_lognormal",
                (float(D[i]),),
                key,
                given,
            )  # fmt: skip
        )
    return tuple(out)


_JOINT_KEYS = tuple(key for _, key, _, _ in _JOINT_INPUTS)

_UNITS = {
    "abscission_radius_mm": "mm",
    "abscission_tensile_MPa": "MPa",
    "abscission_shear_MPa": "MPa",
}


def joint_calibration(p: CropParameters) -> Calibration | None:
    """The row's calibrated joint (:func:`fracgrasp.crop.calibration.fit_with_ratio_if_needed`),
    if its crop has measured detachment loads and the row's joint (radius, σ_t, τ_s) lies within
    the fit's 95 % intervals; None otherwise (no joint, no measurement, a row the fit does not
    describe)."""
    joint = p.abscission_joint()
    if joint is None:
        return None
    try:
        fit = fit_with_ratio_if_needed(p)
    except (ValueError, OSError):  # no measurement of the crop, or no table to read
        return None
    nominal = {
        "radius": joint.radius,
        "tensile_strength": joint.tensile_strength,
        "shear_strength": joint.shear_strength,
    }
    for name, value in nominal.items():
        lo, hi = fit.interval(name)
        if not lo <= value <= hi:
            return None
    return fit


def _input(col, key, nominal, unit, source, k) -> UncertainInput:
    kind_src, text, cv = source
    if kind_src == "estimate":
        if key == "nu":
            lo, hi = max(0.05, nominal - 0.15), min(0.49, nominal + 0.15)
            return UncertainInput(col, kind_src, nominal, unit, "uniform", (lo, hi), key)
        hi = nominal * k
        if unit == "deg":
            hi = min(hi, 180.0)
        return UncertainInput(col, kind_src, nominal, unit, "loguniform", (nominal / k, hi), key)
    spread = _field_spread(text or "") if kind_src == "measured" else None
    if spread is not None and spread[0] == "loguniform":
        lo, hi = spread[1]
        return UncertainInput(
            col, kind_src, nominal, unit, "loguniform", (nominal * lo, nominal * hi), key
        )
    cv_used = spread[1][0] if spread is not None else cv
    return UncertainInput(col, kind_src, nominal, unit, "lognormal", (float(cv_used),), key)


def _log_friction_cv(m: CropModels) -> float:
    """The CV of a rig-log friction: the mean relative half-width of its fit's 95 % intervals / 1.96."""
    iv = m.friction.intervals()
    fm = m.friction.model
    if iv is None:
        return DEFAULT_CV
    rel = [
        (hi - lo) / 2.0 / 1.96 / abs(v)
        for (lo, hi), v in zip(iv.values(), (fm.mxx, fm.mxy, fm.myy), strict=True)
        if v != 0
    ]
    return float(np.mean(rel)) if rel else DEFAULT_CV


# -- the fast model: loads ------------------------------------------------------------------------


def _envelope(tau, S, ductile):
    """The normal stress on the failure envelope at shear ``tau`` (Pa): modified Mohr
    ``sigma = S - tau^2 / S`` (eq. 4, sigma >= 0), von Mises ``sqrt(S^2 - 3 tau^2)`` (eq. 3)."""
    if ductile:
        return np.sqrt(np.maximum(S * S - 3.0 * tau * tau, 0.0))
    return np.maximum(S - tau * tau / S, 0.0)


def strategy_wrenches(q: Mapping[str, np.ndarray], ductile: bool, strategies) -> dict:
    r"""Eq. (9) and its pulls, vectorised over samples: the failure wrench of each strategy.

    ``q`` holds arrays (SI) of the stem's virtual-cylinder radius ``c``, strength ``S``, Young's
    modulus ``E``, Poisson ratio ``nu``, length ``l``, the limits ``B`` and ``T`` come from
    ``delta`` (a bend angle in rad, or with ``delta_is_deflection`` a tip deflection in m) and
    ``theta`` (rad), and the levers ``l_b``, ``l_t`` (m).  The stresses at the outer fibre are
    :math:`\sigma = F / A + M_b c / I`, :math:`\tau = M_t c / P`; a strategy's cheapest loads
    minimise the paper's :math:`\|(M_b, M_t)\|` (``bend+twist``) or the hand's force
    :math:`\|(F, M_b / l_b, M_t / l_t)\|` (those with a pull) along the envelope, here by a grid
    over :math:`\tau` refined by golden sections (the loads agree with
    :func:`fracgrasp.mechanics.axial.failure_load` to about 1e-6).

    Returns
    -------
    dict
        name -> ``(wrench (n, 6), feasible (n,) bool)``.
    """
    c, S = q["c"], q["S"]
    A, I = math.pi * c**2, math.pi * c**4 / 4.0  # noqa: E741 - the paper's symbol
    P = 2.0 * I
    B, T = _motion_box(q)
    k_a, k_b, k_s = 1.0 / A, c / I, c / P
    tau0 = S / math.sqrt(3.0) if ductile else S
    out = {}
    n = c.size
    for name in strategies:
        used = STRATEGY_LOADS[name]
        w = np.zeros((n, 6))
        if used == ("M_b",):
            w[:, 3] = S / k_b
            out[name] = (w, w[:, 3] <= B * (1 + 1e-9))
            continue
        if used == ("M_t",):
            w[:, 5] = tau0 / k_s
            out[name] = (w, w[:, 5] <= T * (1 + 1e-9))
            continue
        if used == ("F",):
            w[:, 2] = -S / k_a
            out[name] = (w, np.ones(n, bool))
            continue
        weights = (
            (np.ones(n), np.ones(n), np.ones(n))
            if name == "bend+twist"
            else (np.ones(n), 1.0 / q["l_b"], 1.0 / q["l_t"])
        )
        hi = np.minimum(tau0, T / P * c * (1 + 1e-12)) if "M_t" in used else np.zeros(n)
        lo = np.zeros(n)
        if "F" not in used:  # all the normal stress is bending: sigma(tau) <= k_b B
            s_max = k_b * B
            if ductile:
                lo = np.sqrt(np.maximum(S * S - s_max * s_max, 0.0) / 3.0)
            else:
                lo = np.sqrt(np.maximum(S * (S - s_max), 0.0))
        ok = lo <= hi * (1 + 1e-12)
        col = {
            "S": S[:, None], "ka": k_a[:, None], "kb": k_b[:, None], "ks": k_s[:, None],
            "B": B[:, None], "wf": weights[0][:, None], "wb": weights[1][:, None],
            "wt": weights[2][:, None],
        }  # fmt: skip

        def loads(tau, used=used, col=col):  # tau (n, g) -> F, M_b, M_t (n, g)
            sigma = _envelope(tau, col["S"], ductile)
            ka, kb, wf, wb = col["ka"], col["kb"], col["wf"], col["wb"]
            if "F" in used and "M_b" in used:
                m = np.minimum(sigma * (kb / wb**2) / (ka**2 / wf**2 + kb**2 / wb**2), col["B"])
            elif "M_b" in used:
                m = sigma / kb
            else:
                m = np.zeros_like(sigma)
            return (sigma - kb * m) / ka, m, tau / col["ks"]

        def cost(tau, loads=loads, col=col):
            f, m, t = loads(tau)
            return np.sqrt((col["wf"] * f) ** 2 + (col["wb"] * m) ** 2 + (col["wt"] * t) ** 2)

        best = _minimise(cost, lo, np.maximum(hi, lo))[:, None]
        f, m, t = (x[:, 0] for x in loads(best))
        w[:, 2], w[:, 3], w[:, 5] = -f, m, t
        out[name] = (w, ok)
    return out


def _motion_box(q: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(B, T)`` (N m): the largest M_b and M_t that Δ and Θ allow on the stem's virtual
    cylinder (eq. 7-8, :func:`fracgrasp.mechanics.stiffness.motion_box`), per sample."""
    c, length = q["c"], q["l"]
    I = math.pi * c**4 / 4.0  # noqa: E741 - the paper's symbol
    R = q["E"] / (2.0 * (1.0 + q["nu"]))
    EI = q["E"] * I
    if q.get("delta_is_deflection"):
        B = 2.0 * EI * q["delta"] / length**2
    else:
        B = q["delta"] * EI / length
    return B, q["theta"] * R * (2.0 * I) / length


def joint_wrenches(q: Mapping[str, np.ndarray], strategies) -> dict:
    r"""Each strategy's failure wrench on an abscission joint, vectorised over samples.

    :meth:`fracgrasp.mechanics.abscission.AbscissionJoint.cheapest_failure` per sample, its closed
    form term by term: the joint's pure loads :math:`F_0 = σ_t π a^2`,
    :math:`M_{b0} = σ_t π a^3 / 4`, :math:`M_{t0} = τ_s π a^3 / 2` (``q``: ``aj`` = a in m,
    ``st`` = σ_t and ``ts`` = τ_s in Pa), the least hand force :math:`\|(F, M_b / l_b, M_t /
    l_t)\|` on the quarter circle :math:`(f + b)^2 + t^2 = 1` within the box ``M_b <= B``,
    ``M_t <= T`` that Δ and Θ allow through the stem's stiffness (:func:`_motion_box`, the
    keys of :func:`strategy_wrenches`), taken at the best of the closed form's candidate points
    (the ends of the twist's range, the kink of the bend's clip, the stationary point past it).
    Every strategy weighs by the hand's force, ``bend+twist`` too (the joint's
    ``bend_and_twist``, as the plan scores it).

    Returns
    -------
    dict
        name -> ``(wrench (n, 6), feasible (n,) bool)``, as :func:`strategy_wrenches`.
    """
    a, sig, tau = q["aj"], q["st"], q["ts"]
    F0 = sig * math.pi * a**2
    B0 = sig * math.pi * a**3 / 4.0
    T0 = tau * math.pi * a**3 / 2.0
    B, T = _motion_box(q)
    alpha, beta, gamma = F0, B0 / q["l_b"], T0 / q["l_t"]
    n = a.size
    out = {}
    for name in strategies:
        used = STRATEGY_LOADS[name]
        pull = "F" in used
        b_max = B / B0 if "M_b" in used else np.zeros(n)
        t_max = T / T0 if "M_t" in used else np.zeros(n)
        with np.errstate(invalid="ignore"):  # inf limits: inf * inf, 1 - inf
            s_low = np.sqrt(np.maximum(1.0 - t_max * t_max, 0.0))
        s_high = np.ones(n) if pull else np.minimum(1.0, b_max)
        ok = ~(s_low > s_high * (1.0 + _JOINT_REL_TOL))
        s_low = np.minimum(s_low, s_high)
        share = alpha**2 / (alpha**2 + beta**2) if pull else np.ones(n)

        def loads(s, share=share, b_max=b_max, t_max=t_max, pull=pull):
            b = np.minimum(s * share, b_max)
            f = s - b if pull else np.zeros_like(s)
            t = np.minimum(np.sqrt(np.maximum(1.0 - s * s, 0.0)), t_max)
            return f, b, t

        def cost(s, loads=loads):
            f, b, t = loads(s)
            return np.hypot(np.hypot(alpha * f, beta * b), gamma * t)

        finite = (b_max > 0.0) & np.isfinite(b_max)
        with np.errstate(divide="ignore", invalid="ignore"):
            kink = np.where(finite, b_max / share, np.nan)
            stationary = np.where(
                finite & pull & (alpha > gamma), alpha**2 * b_max / (alpha**2 - gamma**2), np.nan
            )
        best = s_high
        for cand in (s_low, kink, stationary):  # in cheapest_failure's order: the first least
            inside = (s_low <= cand) & (cand <= s_high)  # False at NaN
            c_safe = np.where(inside, cand, best)
            best = np.where(inside & (cost(c_safe) < cost(best)), c_safe, best)
        f, b, t = loads(best)
        w = np.zeros((n, 6))
        w[:, 2], w[:, 3], w[:, 5] = -f * F0, b * B0, t * T0
        w[~ok] = 0.0
        out[name] = (w, ok)
    return out


_JOINT_REL_TOL = 1e-9
"""A pure load within this fraction beyond its motion limit is on it (as in mechanics.abscission)."""


def _minimise(cost, lo, hi, n_grid: int = 33, iterations: int = 32):
    """The minimiser of ``cost`` (on (n, g) arrays) on ``[lo, hi]`` per sample: a grid, then
    golden sections on the grid point's two neighbours (0.618^32 ~ 2e-7 of a grid step)."""
    grid = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, n_grid)[None, :]
    j = np.argmin(cost(grid), axis=1)
    rows = np.arange(lo.size)
    a = grid[rows, np.maximum(j - 1, 0)]
    b = grid[rows, np.minimum(j + 1, n_grid - 1)]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    x = np.stack([b - g * (b - a), a + g * (b - a)], axis=1)
    fx = cost(x)
    for _ in range(iterations):
        left = fx[:, 0] <= fx[:, 1]
        a, b = np.where(left, a, x[:, 0]), np.where(left, x[:, 1], b)
        x = np.stack([b - g * (b - a), a + g * (b - a)], axis=1)
        fx = cost(x)
    ends = np.stack([lo, hi, 0.5 * (a + b)], axis=1)  # an optimum on a bound
    return ends[rows, np.argmin(cost(ends), axis=1)]


# -- the fast model: the grasps --------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Grasp:
    """A strategy's best nominal grasp, ready to be rebuilt for a sample's fruit and friction."""

    name: str
    rows: tuple
    part: str
    parameter: float
    frame: np.ndarray  # (3, 3), the site's frame at azimuth 0
    Rz: np.ndarray  # (3, 3), the azimuth's turn about the stem
    contacts: np.ndarray  # (2, 3) canonical, nominal
    col_contact: np.ndarray  # (m,) the contact of each generator
    fn: np.ndarray  # (3, m) normal part of each generator's force, canonical
    ft: np.ndarray  # (3, m) friction part
    own: np.ndarray  # (3, m) a soft finger's moment about its contact
    A: np.ndarray
    b: np.ndarray


def _grasp_of(qmap: QualityMap, m: CropModels, name: str, index, rows: str) -> _Grasp:
    i, j, k = index
    site = qmap.sites[i]
    opts = qmap.options
    assert opts is not None  # the plan's maps carry their options
    g0 = site.canonical_grasp(
        m.friction.model, float(qmap.rolls_rad[k]), **opts.grasp_kwargs(qmap.max_normal_force)
    )
    prog = force_program(g0)
    col = np.argmax(prog.normal, axis=0)
    normals = np.array([c.normal for c in g0.contacts])[col].T  # (3, m)
    f0 = prog.W[:3]
    fn = np.sum(f0 * normals, axis=0) * normals
    pos = np.array([c.position for c in g0.contacts])
    own = prog.W[3:] - np.cross(pos[col].T, f0, axis=0)
    Rz = site.placement(float(qmap.azimuths_rad[j]))[0] @ site.frame.T
    return _Grasp(
        name, components_rows(rows), site.part, float(site.parameter), site.frame, Rz, pos,
        col, fn, f0 - fn, own, prog.A_ub, prog.b_ub,
    )  # fmt: skip


def _ratios(g: _Grasp, wrench: np.ndarray, geom: Mapping[str, np.ndarray], nominal) -> np.ndarray:
    """Eq. (15) of one grasp per sample: the ratio ``||w*|| / ||w_y||`` for each sample's wrench.

    ``geom``: the friction factor ``k``, stem length ``l``, fruit radius ``a`` and polar semi-axis
    ``h`` (m) per sample; ``nominal`` their values in the plan.  A stem site moves with the stem's
    length (its distance from O scales with l), a body site with the body (the pads touch the
    spheroid where its normal is the closing axis).
    """
    n = wrench.shape[0]
    l0, a0, h0 = nominal
    R = g.Rz @ g.frame  # the placement's rotation
    if g.part == "stem":
        center = np.zeros((n, 3))
        center[:, 2] = -g.parameter * geom["l"] / l0
        local = np.broadcast_to(g.contacts, (n, 2, 3))
    else:
        beta = g.parameter
        u = np.array([math.cos(beta), 0.0, math.sin(beta)])
        Ediag = np.stack([geom["a"] ** 2, geom["a"] ** 2, geom["h"] ** 2], axis=1)
        x = Ediag * u / np.sqrt(Ediag @ (u * u))[:, None]  # (n, 3) at azimuth 0
        p = x @ g.frame  # frame^T x, canonical
        local = np.stack([p, -p], axis=1)
        center = np.zeros((n, 3))
        center[:, 2] = -(geom["l"] + geom["h"])
    pos = local @ R.T + (center @ g.Rz.T)[:, None, :]  # (n, 2, 3) world
    forces = np.einsum("ij,njm->nim", R, g.fn[None] + geom["k"][:, None, None] * g.ft[None])
    moments = np.cross(pos[:, g.col_contact].transpose(0, 2, 1), forces, axis=1) + (R @ g.own)[None]
    W = np.concatenate([forces, moments], axis=1)[:, list(g.rows)]  # (n, r, m)
    d = wrench[:, list(g.rows)]
    norm_d = np.linalg.norm(d, axis=1)
    out = np.zeros(n)
    live = norm_d > 0
    if not live.any():
        return out
    d = d[live] / norm_d[live, None]
    P, U, _ = task_rows(W[live])
    inside = np.linalg.norm(d - np.einsum("nrq,nq->nr", U, np.einsum("nrq,nr->nq", U, d)), axis=1)
    e = np.einsum("nqr,nr->nq", P, d)
    e_norm = np.linalg.norm(e, axis=1)
    ok = (inside <= 1e-9) & (e_norm > 0)
    if ok.any():
        E = np.einsum("nqr,nrm->nqm", P[ok], W[live][ok])
        val, _ = simplex_reach(E, g.A, g.b, e[ok] / e_norm[ok, None])
        res = np.zeros(int(live.sum()))
        res[ok] = val / e_norm[ok]
        out[live] = res
    out[live] = out[live] / norm_d[live]  # s is along the unit direction: ratio = s / ||w_y||
    return out


class PlanModel:
    """A crop's plan as a function of its inputs: each sample's strategy and its success.

    Built from the plan's models, map and ranked strategies and the inputs of
    :func:`crop_inputs`; calling it with ``{input name: values}`` (the inputs' units, absent ones
    nominal) gives ``p_success`` and ``strategy`` (0/1), ``margin`` (``ln(f_lim / need)``),
    ``choice`` (the strategy names) and ``ratio:<strategy>`` (eq. 14 at its grasp, 0 where its
    loads do not fit within Δ and Θ).
    """

    def __init__(self, m: CropModels, qmap: QualityMap, ranked, inputs) -> None:
        p = m.params
        self.m, self.qmap = m, qmap
        self.ductile = p.behaviour == "ductile"
        self.chosen = next(s.strategy for s in ranked if s.rank == 1)
        self.names = tuple(s.strategy for s in ranked)
        self.margin = strategy_margin(p.n_sides)
        lim = p.motion_limits()
        strength = p.yield_strength if self.ductile else p.ultimate_strength
        self.si = {
            "c": p.section().c, "l": p.stem_length, "a": p.fruit_radius, "h": p.fruit_length / 2.0,
            "E": p.youngs_modulus, "nu": p.poisson_ratio, "S": strength,
            "delta": lim.get("max_deflection", lim.get("max_bend_angle", math.inf)),
            "theta": lim.get("max_twist", math.inf), "friction": 1.0, "f_lim": p.bruise_limit,
        }  # fmt: skip
        self.joint = p.failure_model == "abscission"
        if self.joint:
            j = p.abscission_joint()
            assert j is not None  # validate_parameters: an abscission row has its joint
            self.si.update(aj=j.radius, st=j.tensile_strength, ts=j.shear_strength)
        self.deflection = "max_deflection" in lim
        self.grip = m.finger_force_limit if m.finger_force_limit < p.bruise_limit else math.inf
        self.inputs = {i.name: i for i in inputs}
        self.grasps = self._grasps(ranked)

    def _grasps(self, ranked) -> dict:
        by_name = {s.strategy: s for s in ranked}
        out = {}
        missing = {}
        for s in ranked:
            src = s if s.recommendation is not None else by_name.get(s.same_as or "")
            if src is not None and src.recommendation is not None:
                out[s.strategy] = _grasp_of(
                    self.qmap, self.m, s.strategy, src.recommendation.index, s.components
                )
            else:  # ruled out at the nominal inputs: its pure load's best grasp
                missing[s.strategy] = s
        for name, s in missing.items():
            # no load at the nominal inputs (a joint's relaxed bend+twist): its pure loads together
            if not np.any(s.wrench):
                pure = [
                    by_name[k].wrench
                    for k, used in STRATEGY_LOADS.items()
                    if len(used) == 1 and used[0] in STRATEGY_LOADS[name] and k in by_name
                ]
                s = replace(s, wrench=np.sum(pure, axis=0))
            out[name] = self._best_of(s)
        return out

    def _best_of(self, s: StrategyScore) -> _Grasp:
        """The best grasp of a strategy ruled out at the nominal inputs, on a coarser grid of the
        map's azimuths and rolls (at most 6 of each): a what-if candidate, not the plan's."""
        q = self.qmap
        step_a = max(1, len(q.azimuths_rad) // 6)
        step_r = max(1, len(q.rolls_rad) // 6)
        sub = _map_of(q, self.m, s, step_a, step_r)
        i, j, k = np.unravel_index(int(np.argmax(sub)), sub.shape)
        index = (int(i), int(j) * step_a, int(k) * step_r)
        return _grasp_of(q, self.m, s.strategy, index, s.components)

    def params(self, X: Mapping[str, np.ndarray], n: int) -> dict:
        """The model's SI arrays from input values (column units); absent inputs nominal."""
        q: dict[str, Any] = {k: np.full(n, float(v)) for k, v in self.si.items()}
        for name, inp in self.inputs.items():
            if name in X:
                v = np.asarray(X[name], dtype=float)
                q[inp.key] = v if inp.key == "nu" else self.si[inp.key] * v / inp.nominal
        for inp in self.inputs.values():  # conditional inputs (joint_inputs)
            for other, exponent in inp.given:
                if other in X:
                    ratio = np.asarray(X[other], dtype=float) / self.inputs[other].nominal
                    q[inp.key] = q[inp.key] * ratio**exponent
        if "h" not in {i.key for i in self.inputs.values()}:
            q["h"] = self.si["h"] * q["a"] / self.si["a"]  # a sphere, or a fruit of one shape
        q["l_b"], q["l_t"] = q["l"] + q["h"], q["a"]
        q["delta_is_deflection"] = self.deflection
        q["k"] = q["friction"]
        return q

    def __call__(self, X: Mapping[str, np.ndarray]) -> dict:
        n = len(next(iter(X.values())))
        q = self.params(X, n)
        if self.joint:
            loads = joint_wrenches(q, self.names)
        else:
            loads = strategy_wrenches(q, self.ductile, self.names)
        nominal = (self.si["l"], self.si["a"], self.si["h"])
        ratio = {}
        for name in self.names:
            w, ok = loads[name]
            r = np.zeros(n)
            if ok.any():
                r[ok] = _ratios(self.grasps[name], w[ok], {k: q[k][ok] for k in "klah"}, nominal)
            ratio[name] = r
        # a negligible pull is no part of a strategy (strategies.negligible_pull): its ratio is
        # that of the strategy without it, which the near-tie rule then prefers (fewer loads)
        pure_pull = (
            q["st"] * math.pi * q["aj"] ** 2 if self.joint else q["S"] * math.pi * q["c"] ** 2
        )
        for name in self.names:
            reduced = without_pull(name, self.joint)
            if reduced in ratio:
                w, ok = loads[name]
                drop = ok & negligible_pull(-w[:, 2], pure_pull) & (ratio[reduced] > 0)
                ratio[name] = np.where(drop, ratio[reduced], ratio[name])
        choice = []
        for i in range(n):
            live = {k: float(v[i]) for k, v in ratio.items() if v[i] > 0}
            choice.append(choose_strategy(live, self.margin) if live else "none")
        f_max = float(self.qmap.max_normal_force)
        r_star = ratio[self.chosen]
        f_lim = np.minimum(q["f_lim"], self.grip)
        with np.errstate(divide="ignore"):
            need = np.where(r_star > 0, f_max / np.where(r_star > 0, r_star, 1.0), np.inf)
        out = {
            "p_success": (need <= f_lim * (1 + 1e-9)).astype(float),
            "strategy": np.array([c == self.chosen for c in choice], dtype=float),
            "margin": np.log(np.maximum(f_lim / need, 1e-300)),
            "choice": np.array(choice, dtype=object),
        }
        out.update({f"ratio:{k}": v for k, v in ratio.items()})
        return out


def _map_of(q: QualityMap, m: CropModels, s: StrategyScore, step_a: int, step_r: int):
    """The ratios of one more task (a strategy ruled out in the plan) over every site of a plan's
    map and every ``step_a``-th azimuth and ``step_r``-th roll."""
    assert q.options is not None  # the plan's maps carry their options
    opts = replace(q.options, components=s.components, task_components=None)
    az, rolls = q.azimuths_rad[::step_a], q.rolls_rad[::step_r]
    task = {s.strategy: s.wrench}
    return quality_map(q.sites, m.friction.model, task, q.max_normal_force, az, rolls, opts).ratios[
        ..., 0
    ]


# -- Sobol indices and flips ------------------------------------------------------------------------


def sobol_indices(model, inputs, samples: int, seed: int = 0) -> dict:
    """First-order and total Sobol indices of each output of ``model`` over ``inputs``.

    ``model`` maps ``{input name: values}`` (arrays in the inputs' units) to ``{output: (n,)
    floats}``; ``inputs`` are :class:`UncertainInput` (their inverse CDFs turn SALib's Sobol
    points into values).  Saltelli's design with ``samples`` base points (a power of two),
    ``samples (D + 2)`` evaluations, no second order.

    Returns
    -------
    dict
        ``'Y'`` (the outputs), ``'n'`` (evaluations), and per output ``{'S1': (D,), 'ST': (D,),
        'S1_conf', 'ST_conf', 'variance'}`` (indices 0 for an output that does not vary).
    """
    from SALib.analyze import sobol as sobol_analyze  # type: ignore[import-untyped]
    from SALib.sample import sobol as sobol_sample  # type: ignore[import-untyped]

    inputs = list(inputs)
    D = len(inputs)
    if D == 0:
        raise ValueError("inputs: expected at least one uncertain input")
    problem = {"num_vars": D, "names": [i.name for i in inputs], "bounds": [[0.0, 1.0]] * D}
    U = sobol_sample.sample(
        problem, int(samples), calc_second_order=False, scramble=True, seed=seed
    )
    X = {inp.name: inp.values(U[:, d]) for d, inp in enumerate(inputs)}
    Y = model(X)
    out: dict = {"Y": Y, "n": int(U.shape[0])}
    for name, y in Y.items():
        y = np.asarray(y)
        if y.dtype == object or name.startswith("ratio:"):
            continue
        var = float(np.var(y))
        if not (var > 1e-300 and np.all(np.isfinite(y))):
            zero = np.zeros(D)
            out[name] = {"S1": zero, "ST": zero, "S1_conf": zero, "ST_conf": zero, "variance": 0.0}
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            si = sobol_analyze.analyze(
                problem, y.astype(float), calc_second_order=False, num_resamples=100, seed=seed
            )
        out[name] = {
            "S1": np.asarray(si["S1"], float),
            "ST": np.asarray(si["ST"], float),
            "S1_conf": np.asarray(si["S1_conf"], float),
            "ST_conf": np.asarray(si["ST_conf"], float),
            "variance": var,
        }
    return out


@dataclass(frozen=True, eq=False)
class PlanSensitivity:
    """The sensitivity of one crop's recommendation (see the module docstring).

    Attributes
    ----------
    inputs : tuple of UncertainInput
    indices : dict
        Output (``p_success``, ``strategy``; ``margin`` when neither varies) -> ``S1``, ``ST``
        (arrays over :attr:`inputs`) and ``variance``.
    aggregate : dict
        ``S1`` and ``ST`` weighted by the outputs' variances (Gamboa et al. 2014).
    driven_by : str
        The outputs the aggregate is of.
    flips : tuple of dict
        ``input``, ``low``, ``high`` (the bracket, the input's unit), ``unit``,
        ``strategy_low``, ``strategy_high``, ``range`` (the estimate's plausible range).
    samples : int
        Plan evaluations of the Sobol design.
    seconds : float
    strategy : str
        The recommended strategy at the nominal inputs.
    p_success_mean, strategy_kept : float
        Means of the two 0/1 outputs over the design.
    stem_model : str
        The row's ``failure_model``, the fast model's too (:data:`MODELS`).
    """

    inputs: tuple
    indices: dict
    aggregate: dict
    driven_by: tuple
    flips: tuple
    samples: int
    seconds: float
    strategy: str
    p_success_mean: float
    strategy_kept: float
    stem_model: str = "uniform"

    @property
    def model(self) -> str:
        """The fast model's stem model in words (:data:`MODELS`)."""
        return MODELS[self.stem_model]

    @property
    def warnings(self) -> tuple[str, ...]:
        """Why the indices may not describe the plan: an abscission row whose joint is not spread
        by its calibration (no measurement of the crop, or values outside the fit's intervals)."""
        if self.stem_model != "abscission":
            return ()
        loose = [
            i.name for i in self.inputs if i.key in _JOINT_KEYS and not i.kind == "median_lognormal"
        ]
        if not loose:
            return ()
        return (
            f"no calibration describes this row's abscission joint ({', '.join(loose)} outside "
            "the fit's 95 % intervals, or no measurement of the crop): the sensitivity spreads "
            "them by their sources, without the correlations a fit would give",
        )

    def top_inputs(self, n: int = 3) -> list[dict]:
        """The ``n`` inputs of largest total index, most influential first."""
        st, s1 = self.aggregate["ST"], self.aggregate["S1"]
        order = sorted(range(len(self.inputs)), key=lambda d: (-st[d], -s1[d], d))[:n]
        return [
            {
                "input": self.inputs[d].name,
                "S1": float(s1[d]),
                "ST": float(st[d]),
                "source": self.inputs[d].source,
            }
            for d in order
        ]

    def results(self) -> dict:
        """``HarvestPlan.results()["sensitivity"]``, as ``helpers/iface.md`` has it (JSON-ready)."""
        names = [i.name for i in self.inputs]
        return {
            "outputs": list(OUTPUTS),
            "top_inputs": self.top_inputs(3),
            "flips": [{k: v for k, v in f.items() if k != "range"} for f in self.flips],
            "samples": int(self.samples),
            "seconds": float(self.seconds),
            "driven_by": list(self.driven_by),
            "model": self.model,
            "stem_model": self.stem_model,
            "warnings": list(self.warnings),
            "p_success_mean": float(self.p_success_mean),
            "strategy_kept": float(self.strategy_kept),
            "by_output": {
                out: {
                    name: {"S1": float(v["S1"][d]), "ST": float(v["ST"][d])}
                    for d, name in enumerate(names)
                }
                for out, v in self.indices.items()
            },
            "inputs": {
                i.name: {
                    "source": i.source,
                    "nominal": i.nominal,
                    "unit": i.unit,
                    "range": list(i.plausible_range),
                    "kind": i.kind,
                    "given": {name: e for name, e in i.given},
                }
                for i in self.inputs
            },  # fmt: skip
        }


def _flips(model: PlanModel, inputs, options: SensitivityOptions) -> tuple:
    """Each estimate swept alone across its range (the others nominal), every change of strategy
    bracketed by bisection; the sweeps, and each round of bisections, are one model call."""
    inputs = list(inputs)
    est = [i for i in inputs if i.source == "estimate"]
    if not est:
        return ()

    def run(points):  # [(input, value)] -> the strategy at each, the others nominal
        X = {i.name: np.full(len(points), i.nominal) for i in inputs}
        for n, (inp, v) in enumerate(points):
            X[inp.name][n] = v
        return model(X)["choice"]

    grids = []
    for inp in est:
        lo, hi = inp.plausible_range
        spaced = np.linspace if inp.kind == "uniform" else np.geomspace
        grids.append((inp, spaced(lo, hi, options.sweep_points)))
    choice = run([(inp, v) for inp, g in grids for v in g])
    open_, at = [], 0
    for inp, g in grids:
        c = choice[at : at + len(g)]
        at += len(g)
        open_ += [
            (inp, float(g[j]), c[j], float(g[j + 1]), c[j + 1])
            for j in range(len(g) - 1)
            if c[j] != c[j + 1]
        ]
    for _ in range(options.bisections):
        if not open_:
            break
        mids = [0.5 * (a + b) for _, a, _, b, _ in open_]
        cm = run([(br[0], v) for br, v in zip(open_, mids, strict=True)])
        nxt = []
        for (inp, a, ca, b, cb), mid, c in zip(open_, mids, cm, strict=True):
            if c == ca:
                nxt.append((inp, mid, ca, b, cb))
            elif c == cb:
                nxt.append((inp, a, ca, mid, cb))
            else:  # a third strategy in between: two changes
                nxt += [(inp, a, ca, mid, c), (inp, mid, c, b, cb)]
        open_ = nxt
    return tuple(
        {
            "input": inp.name,
            "low": float(f"{a:.4g}"),
            "high": float(f"{b:.4g}"),
            "unit": inp.unit,
            "strategy_low": str(ca),
            "strategy_high": str(cb),
            "range": inp.plausible_range,
        }
        for inp, a, ca, b, cb in sorted(open_, key=lambda br: (inputs.index(br[0]), br[1]))
    )


def plan_sensitivity(
    m: CropModels, qmap: QualityMap, ranked, options: SensitivityOptions | None = None
) -> PlanSensitivity:
    """Sobol indices of a crop plan's P(success) and strategy over its uncertain inputs, and flips.

    ``qmap`` and ``ranked`` are the plan's map and ranked strategies
    (:attr:`fracgrasp.harvest.plan.HarvestPlan.q_map`, ``.strategies``); ``m`` its models.
    """
    opts = SensitivityOptions() if options is None else options
    start = time.perf_counter()
    inputs = crop_inputs(m, opts)
    model = PlanModel(m, qmap, ranked, inputs)
    res = sobol_indices(model, inputs, opts.samples, opts.seed)
    used = tuple(o for o in OUTPUTS if res[o]["variance"] > 0)
    if not used:  # neither 0/1 output varies: what would move P(success) first is its margin
        used = ("margin",)
    total = sum(res[o]["variance"] for o in used)
    agg = {
        key: sum(res[o]["variance"] * res[o][key] for o in used) / total
        if total > 0
        else np.zeros(len(inputs))
        for key in ("S1", "ST")
    }
    flips = _flips(model, inputs, opts)
    Y = res["Y"]
    return PlanSensitivity(
        inputs=tuple(inputs),
        indices={o: res[o] for o in OUTPUTS + ("margin",) if o in res},
        aggregate=agg,
        driven_by=used,
        flips=flips,
        samples=res["n"],
        seconds=time.perf_counter() - start,
        strategy=model.chosen,
        p_success_mean=float(np.mean(Y["p_success"])),
        strategy_kept=float(np.mean(Y["strategy"])),
        stem_model=m.params.failure_model,
    )


def flip_warnings(results: Mapping | None) -> list[str]:
    """One warning in words per flip of ``PlanSensitivity.results()`` (none for None), after its
    own ``warnings`` (an abscission joint spread without its calibration)."""
    if not results:
        return []
    out = list(results.get("warnings") or ())
    for f in results.get("flips", []):
        rng = (results.get("inputs") or {}).get(f["input"], {}).get("range")
        where = f" (plausible {rng[0]:.3g}-{rng[1]:.3g} {f['unit']}" if rng else " ("
        nominal = (results.get("inputs") or {}).get(f["input"], {}).get("nominal")
        row = f"; the row has {nominal:.4g})" if nominal is not None else ")"
        out.append(
            f"the recommended strategy changes from {f['strategy_low']} to {f['strategy_high']} "
            f"between {f['low']:.4g} and {f['high']:.4g} {f['unit']} of the estimate {f['input']}"
            f"{where}{row}"
        )
    return out
