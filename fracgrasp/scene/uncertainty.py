"""Uncertain friction, stem and fruit: P(success) of every candidate by seeded Monte Carlo.

§V.B.1 says friction "can vary with changes in the humidity and temperature of
biological beams"; stems differ in thickness and strength and fruits in size.
Dex-Net's robust metrics take an expectation over such uncertainty; this module does
it for purposeful failure.  The uncertain inputs (:class:`Uncertainty`):

* the friction matrix M of eq. (10): resampled from case-bootstrap refits of the
  identification (:func:`friction_bootstrap`) when the crop has rig logs, otherwise
  the nominal M times a lognormal factor of a stated coefficient of variation (a
  humidity or temperature change scales all of M alike);
* the stem radius c, the strength (S_y or S_u; CV per material in
  ``data/strength_variation.csv``, :func:`strength_cv`) and the fruit size: lognormal
  factors of mean 1 and the given CVs.

For each sample the failure task of every strategy of the map is recomputed on the sample's
row, with the row's stem model (eq. 9 on the uniform beam, or the abscission joint with its
radius and strengths scaled as the stem's: :func:`_scaled_params`; a pull's force along the
stem too) and whether it fits within Δ and Θ, the grasp's maximal wrench of eq. (15) with the
sample's friction and fruit (all samples and candidates at once: :func:`robust_map`; a pull's
rows by :func:`_need_axial`), and the squeeze it needs,
``need = f_max ||w_y|| / s`` (N per finger: eq. 15 scales linearly with the
per-finger limit).  A candidate and task succeed in a sample at squeeze ``F`` when
the task fits within Δ and Θ and ``need <= F``; ``F`` itself must lie within the
gripper's force range and the bruise limit.  :class:`RobustMap` gives P(success)
with a Wilson interval, quantiles of Q and the squeeze for a chosen probability.

The stem radius enters the failure moment (∝ c³; a pull ∝ c²) and the stiffness of eq. (7)-(8);
the contact points on the stem are not moved by it (their lever arm l ≫ c).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

import numpy as np

from ..core import paths
from ..crop.models import CropModels
from ..friction.anisotropic import AnisotropicFriction
from ..friction.identification import fit_friction
from ..grasping.edge_structure import SPAN_TOL, contact_edges, support_edges
from ..grasping.engine import max_wrench_batch, support_reach
from ..grasping.grasp import contact_pyramid, grasp_matrix, skew
from ..grasping.planner import AXIAL_COMPONENTS, GraspSite, MapOptions, quality_map
from ..grasping.quality import force_program, task_rows
from ..grasping.robust_map import MapSamples, robust_quality_map
from ..grasping.simplex import simplex_reach
from ..grasping.wrench_space import components_rows, wrench_scaling
from .failure_point import axial_axis as scene_axial_axis
from .failure_point import sample_tasks, scaled_truss_sites
from .plant import scaled_fruits, scene_from_dict

__all__ = [
    "STRENGTH_VARIATION",
    "DEFAULT_CV",
    "TIE_RTOL",
    "Uncertainty",
    "RobustMap",
    "strength_cv",
    "lognormal_factors",
    "friction_bootstrap",
    "wilson_interval",
    "robust_map",
    "crop_uncertainty",
    "MonteCarlo",
    "crop_robust_map",
    "CropSampling",
    "crop_sampling",
    "batchable",
    "task_subset",
]

STRENGTH_VARIATION = paths.DATA / "strength_variation.csv"
"""CV of the failure strength per material, with sources."""


def strength_cv(material: str) -> tuple[float, str]:
    """``(cv, source)`` of the failure strength of ``material`` from ``data/strength_variation.csv``.

    Examples
    --------
    >>> strength_cv("wood")[0]
    0.16
    """
    with open(STRENGTH_VARIATION, newline="") as fh:
        rows = {
            r["material"]: r
            for r in csv.DictReader(line for line in fh if not line.startswith("#"))
        }
    row = rows.get(str(material).lower(), rows["default"])
    return float(row["strength_cv"]), row["source"]


def _cv(name: str, value) -> float:
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v < 2.0):
        raise ValueError(f"{name}: expected a coefficient of variation in [0, 2), got {value!r}")
    return v


@dataclass(frozen=True, eq=False)
class Uncertainty:
    """Coefficients of variation of the uncertain inputs (dimensionless) and friction samples.

    Parameters
    ----------
    friction_cv : float
        CV of a common lognormal factor on M (on the drawn ``friction_samples`` when given:
        a humidity or temperature change on top of the identification's spread).
    stem_radius_cv, strength_cv, fruit_size_cv : float
    friction_samples : ndarray (n, 3), optional
        ``(mxx, mxy, myy)`` samples (e.g. :func:`friction_bootstrap`); drawn uniformly.
    sources : dict
        Where each CV comes from, for reports.
    """

    friction_cv: float = 0.0
    stem_radius_cv: float = 0.0
    strength_cv: float = 0.0
    fruit_size_cv: float = 0.0
    friction_samples: np.ndarray | None = None
    sources: dict | None = None

    def __post_init__(self):
        for f in ("friction_cv", "stem_radius_cv", "strength_cv", "fruit_size_cv"):
            object.__setattr__(self, f, _cv(f, getattr(self, f)))
        if self.friction_samples is not None:
            s = np.asarray(self.friction_samples, dtype=float)
            if s.ndim != 2 or s.shape[1] != 3 or not np.all(np.isfinite(s)) or len(s) == 0:
                raise ValueError(
                    f"friction_samples: expected an (n, 3) finite array, got shape {s.shape}"
                )
            object.__setattr__(self, "friction_samples", s)

    def draw(self, nominal_friction, n: int, seed: int) -> dict:
        """``n`` seeded samples: ``friction`` (n, 3) and the factors ``radius``, ``strength``, ``size`` (n,).

        ``friction`` is ``friction_base`` (n, 3: the nominal M, or the drawn ``friction_samples``)
        times ``friction_factor`` (n,: the common lognormal factor of ``friction_cv``, ones
        without), so that a pyramid can be built once per base (:func:`_sample_geometry`).
        """
        rng = np.random.default_rng(seed)
        if self.friction_samples is not None:
            base = self.friction_samples[rng.integers(0, len(self.friction_samples), n)]
            factor = np.ones(n)
        else:
            base = np.tile(np.asarray(nominal_friction, dtype=float), (n, 1))
            factor = lognormal_factors(rng, self.friction_cv, n)
        out = {
            "radius": lognormal_factors(rng, self.stem_radius_cv, n),
            "strength": lognormal_factors(rng, self.strength_cv, n),
            "size": lognormal_factors(rng, self.fruit_size_cv, n),
        }
        if self.friction_samples is not None and self.friction_cv > 0:
            # drawn last, so the other factors keep their stream whatever this CV
            factor = lognormal_factors(rng, self.friction_cv, n)
        out["friction"] = base * factor[:, None]
        out["friction_base"], out["friction_factor"] = base, factor
        return out


def lognormal_factors(rng, cv: float, n: int) -> np.ndarray:
    """``n`` lognormal factors of mean 1 and coefficient of variation ``cv`` (ones when ``cv = 0``).

    ``sigma^2 = ln(1 + cv^2)``, ``mu = -sigma^2 / 2``.
    """
    if cv == 0:
        rng.standard_normal(n)  # keep the stream aligned whatever the CVs
        return np.ones(n)
    s2 = math.log1p(cv * cv)
    return np.exp(-s2 / 2 + math.sqrt(s2) * rng.standard_normal(n))


def friction_bootstrap(table, n: int = 200, seed: int = 0) -> np.ndarray:
    """Case-bootstrap samples of ``(mxx, mxy, myy)``: refit eq. (10) on resampled slide segments.

    ``table`` is :func:`fracgrasp.sliding_table` of the crop's rig logs; each sample
    refits eq. (10) as :func:`fracgrasp.fit_friction_table` does (:func:`fracgrasp.fit_friction`,
    ``weighting='relative'``, its warnings silenced) on ``len(table)`` rows drawn with
    replacement (a resample that misses a direction is drawn again); the columns are read once,
    not a table built per refit.
    """
    import warnings

    rng = np.random.default_rng(seed)
    out: list[np.ndarray] = []
    deg = np.asarray(table["direction_deg"], float)
    theta = np.radians(deg)
    fn = np.asarray(table["normal_N"], float)
    ft = np.asarray(table["tangential_N"], float)
    dirs = np.round(deg % 180.0, 6)
    need = len(np.unique(dirs))
    while len(out) < n:
        idx = rng.integers(0, len(table), len(table))
        if len(np.unique(dirs[idx])) < min(need, 3):
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out.append(fit_friction(theta[idx], fn[idx], ft[idx], weighting="relative").params)
    return np.array(out)


def wilson_interval(successes, n: int, confidence: float = 0.95):
    """Wilson score interval of a binomial proportion (arrays broadcast), ``(low, high)``.

    Examples
    --------
    >>> lo, hi = wilson_interval(0, 100, 0.95)
    >>> round(float(lo), 12), round(float(hi), 4)
    (0.0, 0.037)
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence: expected a value in (0, 1), got {confidence!r}")
    z = NormalDist().inv_cdf(0.5 + confidence / 2)  # scipy.stats costs ~1 s to import
    k = np.asarray(successes, dtype=float)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)


# -- the robust map -------------------------------------------------------------------------


TIE_RTOL = 1e-9
"""Relative difference below which two scores of :meth:`RobustMap.recommend` tie: mirror-image
grasps (a roll of 0 and of 120 degrees on a round stem) differ by round-off only, and the choice
between them must not depend on it."""


@dataclass(frozen=True, eq=False)
class RobustMap:
    """Monte Carlo of the candidates of a Q map: the squeeze each sample needs, and what follows.

    Attributes
    ----------
    candidates : ndarray of int (n_c, 3)
        ``(site, azimuth, roll)`` indices into the nominal map.
    task_names : tuple of str
    need : ndarray (n_samples, n_c, n_t)
        Least largest finger normal force that fails the stem in that sample, N (inf when the
        grasp cannot, or when the sample's task does not fit within Δ and Θ).
    max_normal_force : float
        Per-finger limit the wrenches were computed with, N (``ratio = max_normal_force / need``).
    squeeze_range : (float, float)
        Least and largest squeeze the gripper may apply, N: its minimum force, and the lower of
        its force limit and the bruise limit.
    seed : int
    rejected : int
        Samples drawn but left out because they contradict the plant as it hangs (the task
        builder returned None: a truss whose own weight would break its peduncle); the
        estimates are conditioned on the rest (:func:`robust_map`).
    """

    candidates: np.ndarray
    task_names: tuple
    need: np.ndarray
    max_normal_force: float
    squeeze_range: tuple
    seed: int
    rejected: int = 0

    @property
    def n_samples(self) -> int:
        return int(self.need.shape[0])

    def successes(self, squeeze: float) -> np.ndarray:
        """Samples that fail the stem at ``squeeze`` (N per finger), (n_samples, n_c, n_t) bool.

        The gripper applies ``max(squeeze, least force)``; above the largest allowed
        squeeze (bruise or gripper limit) nothing succeeds.
        """
        lo, hi = self.squeeze_range
        applied = max(float(squeeze), lo)
        if applied > hi * (1 + 1e-12):
            return np.zeros(self.need.shape, bool)
        return self.need <= applied

    def p_success(self, squeeze: float | None = None, confidence: float = 0.95):
        """``(p, low, high)``, each (n_c, n_t): P(success) at ``squeeze`` (default the largest allowed) and its Wilson interval."""
        s = self.squeeze_range[1] if squeeze is None else squeeze
        k = self.successes(s).sum(axis=0)
        lo, hi = wilson_interval(k, self.n_samples, confidence)
        return k / self.n_samples, lo, hi

    def squeeze_for(self, probability: float = 0.95) -> np.ndarray:
        """Least squeeze (N per finger) that succeeds with ``probability``, (n_c, n_t); inf beyond the allowed range."""
        if not 0 < probability < 1:
            raise ValueError(f"probability: expected a value in (0, 1), got {probability}")
        q = np.quantile(self.need, probability, axis=0, method="higher")
        lo, hi = self.squeeze_range
        q = np.maximum(q, lo)
        return np.where(q <= hi * (1 + 1e-12), q, np.inf)

    def ratio_quantiles(self, quantiles=(0.05, 0.5, 0.95)) -> np.ndarray:
        """Quantiles of the ratio ``||w*|| / ||w_y||`` at ``max_normal_force`` (Q of eq. 14 per task), (n_q, n_c, n_t)."""
        with np.errstate(divide="ignore"):
            r = np.where(np.isfinite(self.need), self.max_normal_force / self.need, 0.0)
        return np.quantile(r, np.asarray(quantiles, float), axis=0)

    def recommend(
        self, ok=None, squeeze=None, objective: str = "probability", quantile: float = 0.05
    ) -> dict:
        """The best (candidate, task) pair: largest P(success) at ``squeeze`` or largest ``quantile`` of Q.

        ``ok`` (n_site, n_az, n_roll, n_t) bool, e.g. :attr:`fracgrasp.scene.plant.CandidateFilter.ok`,
        restricts the choice.  Ties (within :data:`TIE_RTOL`) break on the median ratio, then on
        the candidates' order.  Returns a dict with ``index``
        (site, azimuth, roll), ``task``, ``p``, ``p_low``, ``p_high``, ``ratio_quantile`` and
        ``squeeze_95``; ``None`` values when nothing is allowed.
        """
        if objective not in ("probability", "quantile"):
            raise ValueError(f"objective: expected 'probability' or 'quantile', got {objective!r}")
        p, lo, hi = self.p_success(squeeze)
        rq, med = self.ratio_quantiles((quantile, 0.5))
        score = p if objective == "probability" else rq
        allowed = np.ones(score.shape, bool)
        if ok is not None:
            i, j, k = self.candidates.T
            allowed = np.asarray(ok)[i, j, k]
        s = np.where(allowed, score, -np.inf)
        if not np.isfinite(s.max()):
            return {"index": None, "task": None, "p": None, "p_low": None, "p_high": None}
        # scores and medians within TIE_RTOL of the best tie (symmetric grasps differ by
        # round-off only); the first of them in candidate order wins
        tied = s >= s.max() - TIE_RTOL * abs(s.max())
        m = np.where(tied, med, -np.inf)
        tied &= m >= m.max() - TIE_RTOL * abs(m.max())
        c, t = np.unravel_index(int(np.argmax(tied)), s.shape)
        return {
            "index": tuple(int(x) for x in self.candidates[c]),
            "task": self.task_names[t],
            "p": float(p[c, t]),
            "p_low": float(lo[c, t]),
            "p_high": float(hi[c, t]),
            "ratio_quantile": float(rq[c, t]),
            "squeeze_95": float(self.squeeze_for(0.95)[c, t]),
        }


def _sample_reach(qmap, sites, friction, pairs, D) -> dict:
    """``s`` of eq. (15) for the needed (site, roll) pairs and directions ``D`` (m, 6), keyed (i, k).

    Sites whose canonical contacts are equal (every site of a round beam or stem, every
    body site of a sphere) share one canonical grasp per roll; each such grasp is sent to
    :func:`fracgrasp.grasping.engine.max_wrench_batch` once, with the placements of all its sites at
    every azimuth.  Closure is the nominal map's: for the planner's antipodal contacts it
    depends on the contact geometry, not on the size of M (any M > 0 keeps the closing line
    in both cones).
    """

    model = AnisotropicFriction(*friction)
    kw = _map_options(qmap).grasp_kwargs(float(qmap.max_normal_force))
    out = {key: np.zeros((len(js), len(D))) for key, js in pairs.items()}
    groups: dict = {}
    for i, k in pairs:
        if qmap.closure[i, k]:
            groups.setdefault((np.round(sites[i].contacts, 12).tobytes(), k), []).append(i)
    n_az = len(qmap.azimuths_rad)
    for (_, k), members in groups.items():
        g0 = sites[members[0]].canonical_grasp(model, qmap.rolls_rad[k], **kw)
        placed = [sites[i].placements(qmap.azimuths_rad) for i in members]
        R = np.concatenate([p[0] for p in placed])
        t = np.concatenate([p[1] for p in placed])
        # (len(members) n_az, m)
        values = max_wrench_batch(g0, (R, t), D, qmap.components).values[0]
        for n, i in enumerate(members):
            out[(i, k)] = values[n * n_az : (n + 1) * n_az][pairs[(i, k)]]
    return out


def _need_by_groups(qmap, cand, site_builder, tasks, draws) -> np.ndarray:
    """``need`` (S, n_c, n_t): samples sharing friction and fruit size share one engine batch."""

    names = tuple(qmap.task_names)
    rows = list(components_rows(qmap.components))
    metric = wrench_scaling(1.0, rows)
    fmax = float(qmap.max_normal_force)
    pairs: dict = {}
    for c, (i, j, k) in enumerate(cand):
        pairs.setdefault((int(i), int(k)), []).append((c, int(j)))
    need = np.full((len(tasks), len(cand), len(names)), np.inf)
    groups: dict = {}
    for n in range(len(tasks)):
        groups.setdefault((tuple(draws["friction"][n]), float(draws["size"][n])), []).append(n)
    for (fr, size), members in groups.items():
        where = [(n, t) for n in members for t, name in enumerate(names) if name in tasks[n]]
        if not where:
            continue
        D = np.array([np.asarray(tasks[n][names[t]], float) for n, t in where])
        norms = np.linalg.norm(D[:, rows] * metric, axis=1)
        needed = {key: [j for _, j in v] for key, v in pairs.items()}
        s_by_pair = _sample_reach(qmap, site_builder(size), fr, needed, D)
        wn = np.array([n for n, _ in where])
        wt = np.array([t for _, t in where])
        for key, members_c in pairs.items():
            s = s_by_pair[key]  # (len(members_c), len(D))
            with np.errstate(divide="ignore"):
                nd = np.where(s > 0, fmax * norms / np.where(s > 0, s, 1.0), np.inf)
            cs = np.array([c for c, _ in members_c])
            need[wn[None, :], cs[:, None], wt[None, :]] = nd
    return need


def batchable(options: MapOptions) -> str | None:
    """Why the batched Monte Carlo (:func:`robust_map` with ``MonteCarlo(batched=True)``) cannot
    take a map made with ``options``, or None when it can.

    The batched path is the support-function ray shooting of
    :func:`fracgrasp.grasping.engine.support_reach`: three prescribed rows and hard point
    contacts with per-finger normal limits.  Soft fingers (``torsion > 0``: a moment about the
    normal, 3-D per-contact sets the pyramids here do not carry), actuator limits, a total-force
    budget and six prescribed rows are refused; those maps take the per-sample engine calls.

    Examples
    --------
    >>> batchable(MapOptions()) is None, batchable(MapOptions(torsion=0.002))
    (True, 'soft fingers (torsion = 0.002 m)')
    """
    if options.torsion > 0:
        return f"soft fingers (torsion = {options.torsion:g} m)"
    if options.limited:
        return "actuator limits or a total-force budget"
    if len(components_rows(options.components)) != 3:
        return f"six prescribed rows (components = {options.components!r})"
    return None


@dataclass(frozen=True, eq=False)
class _SampleGeometry:
    """Each sample's candidates as the engine sees them: contacts, placements and pyramids.

    ``contacts`` (S, n_c, 2, 3), ``R`` (S, n_c, 3, 3) and ``t`` (S, n_c, 3) come from the
    sample's sites (:meth:`fracgrasp.GraspSite.placements`), ``gens`` (S, n_s, 3) from its
    friction (:func:`fracgrasp.grasping.grasp.contact_pyramid` of its base M, as every Grasp
    builds them, scaled by its factor: :func:`_sample_geometry`), ``models`` its friction.
    """

    contacts: np.ndarray
    R: np.ndarray
    t: np.ndarray
    gens: np.ndarray
    sites: list
    models: list


def _sample_geometry(qmap, cand, site_builder, draws, live) -> tuple[_SampleGeometry, list[bytes]]:
    """Each live sample's contacts, placements and pyramid, and each pyramid's edge structure.

    A sample's friction is its base M times a common factor ``c`` (:meth:`Uncertainty.draw`):
    eq. (10)'s ``mu`` is linear in M and the conservative pyramid's LP homogeneous in its radii
    (:func:`fracgrasp.friction.anisotropic.friction_pyramid` solves it once per shape of M), so
    the pyramid of ``c M`` is that of M with its tangential rows times ``c`` (to round-off), and
    a cone's edge structure is that of its linear image (``diag(c, c, 1)``).  Both are built
    once per base M (:func:`fracgrasp.grasping.grasp.contact_pyramid`,
    :func:`fracgrasp.grasping.edge_structure.contact_edges`) and scaled per sample.
    Returns the geometry and each sample's edge-structure key.
    """
    opts = _map_options(qmap)
    by_size: dict = {}
    by_base: dict = {}
    bases = draws.get("friction_base", draws["friction"])
    factors = draws.get("friction_factor", np.ones(len(bases)))
    contacts, R, t, gens, sites, models, keys = [], [], [], [], [], [], []
    used = np.unique(cand[:, 0])
    for n in live:
        z = float(draws["size"][n])
        if z not in by_size:
            built = site_builder(z)
            placed = {int(i): built[i].placements(qmap.azimuths_rad) for i in used}
            by_size[z] = built, placed
        built, placed = by_size[z]
        base = tuple(float(x) for x in bases[n])
        if base not in by_base:
            g0, _ = contact_pyramid(
                AnisotropicFriction(*base), opts.n_sides, opts.conservative_cones
            )
            by_base[base] = g0, contact_edges(g0.T).tobytes()
        g0, key = by_base[base]
        c = float(factors[n])
        contacts.append(np.array([built[i].contacts for i in cand[:, 0]]))
        R.append(np.array([placed[i][0][j] for i, j in cand[:, :2]]))
        t.append(np.array([placed[i][1][j] for i, j in cand[:, :2]]))
        gens.append(g0 if c == 1.0 else g0 * np.array([c, c, 1.0]))
        sites.append(built)
        models.append(AnisotropicFriction(*(float(x) for x in draws["friction"][n])))
        keys.append(key)
    geo = _SampleGeometry(
        np.array(contacts), np.array(R), np.array(t), np.array(gens), sites, models
    )
    return geo, keys


def _projected_sets(qmap, cand, geo: _SampleGeometry, rows, fmax: float):
    """Per sample and candidate, each contact's points ``f_max [q_i]x F_i g`` (S', C', 2, n_s, 3)
    in the prescribed rows (metric applied), and the engine's zero floor ``1e-9 max(1, max|W| f_max)``
    (S', C'), ``W`` the canonical grasp's primitive wrenches (:func:`fracgrasp.grasping.quality.force_program`)."""
    metric = wrench_scaling(1.0, rows)
    # contact frames [t, b, n] depend on the roll only (normals +-x of the canonical frame)
    frames = np.array(
        [
            [c.frame for c in qmap.sites[0].canonical_grasp(geo.models[0], roll).contacts]
            for roll in qmap.rolls_rad
        ]
    )[cand[:, 2]]  # (C', 2, 3, 3)
    q = geo.contacts + np.einsum("scji,scj->sci", geo.R, geo.t)[:, :, None, :]  # moved by R^T t
    L = skew(q) @ frames[None] if rows[0] == 3 else np.broadcast_to(frames[None], q.shape + (3,))
    pts = np.einsum("sckij,smj->sckmi", L, geo.gens) * (fmax * metric)
    force = np.einsum("ckij,smj->sckmi", frames, geo.gens)
    W = np.concatenate([force, np.cross(geo.contacts[:, :, :, None, :], force)], axis=-1)
    return pts, 1e-9 * np.maximum(1.0, np.abs(W).max(axis=(2, 3, 4)) * fmax)


def _need_batched(qmap, cand, site_builder, tasks, draws) -> np.ndarray:
    """``need`` (S, n_c, n_t): every sample and candidate in one ray shooting per edge structure.

    The same numbers as :func:`_need_by_groups` (the per-sample engine calls), to round-off:
    each sample's pyramid is its base friction's, built by the same function, scaled by its factor
    (:func:`_sample_geometry`: exact but for round-off, eq. 10 being linear in M), each candidate's
    projected set is ``f_max [q_i]x F_i g`` (eq. 15's moment rows at O of contact ``i`` at
    ``q_i``, frame ``F_i``) as :func:`fracgrasp.grasping.engine.max_wrench_batch` forms it, and its
    rules are kept: values at or below ``1e-9 max(1, max|W| f_max)`` are 0, and a flat set
    (contacts in line with O) goes to that engine, one candidate at a time.  All samples whose
    pyramids share an edge structure (:func:`fracgrasp.grasping.edge_structure.contact_edges`) go
    to :func:`fracgrasp.grasping.engine.support_reach` in one call.  Maps the support path cannot
    take (:func:`batchable`) are refused with a ValueError.
    """
    opts = _map_options(qmap)
    if (why := batchable(opts)) is not None:
        raise ValueError(f"the batched Monte Carlo cannot take this map: {why}")
    names = tuple(qmap.task_names)
    rows = list(components_rows(qmap.components))
    metric = wrench_scaling(1.0, rows)
    fmax = float(qmap.max_normal_force)
    S, C, T = len(tasks), len(cand), len(names)
    need = np.full((S, C, T), np.inf)
    present = np.array([[name in tk for name in names] for tk in tasks], bool).reshape(S, T)
    closed = np.asarray(qmap.closure)[cand[:, 0], cand[:, 2]]
    live = np.nonzero(present.any(axis=1))[0]
    if not len(live) or not closed.any():
        return need
    cand = cand[closed]
    geo, keys = _sample_geometry(qmap, cand, site_builder, draws, live)
    # task directions (S', T, 6): an absent task borrows a present one (its answer is dropped)
    D = np.zeros((len(live), T, 6))
    for a, n in enumerate(live):
        first = names[int(np.argmax(present[n]))]
        for tt, name in enumerate(names):
            D[a, tt] = np.asarray(tasks[n][name if present[n, tt] else first], float)
    norms = np.linalg.norm(D[..., rows] * metric, axis=-1)  # (S', T)
    if np.any(norms == 0):  # as max_wrench_batch refuses it
        raise ValueError(f"a task has no component in the prescribed rows {tuple(rows)}")
    unit = D / norms[..., None]
    Rt = np.swapaxes(geo.R, -1, -2)
    block = unit[..., 3:] if rows[0] == 3 else unit[..., :3]
    dirs = np.einsum("scij,stj->scti", Rt, block) * metric  # (S', C', T, 3)
    pts, floor = _projected_sets(qmap, cand, geo, rows, fmax)
    s = np.empty((len(live), len(cand), T))
    for key in dict.fromkeys(keys):
        idx = np.array([a for a, k in enumerate(keys) if k == key])
        data = support_edges([geo.gens[idx[0]].T] * 2)
        sub = pts[idx].reshape((-1,) + pts.shape[2:])
        s[idx] = support_reach([sub[:, 0], sub[:, 1]], dirs[idx].reshape(-1, T, 3), data).reshape(
            len(idx), len(cand), T
        )
    kw = opts.grasp_kwargs(fmax)
    for a, c in zip(*np.nonzero(np.isnan(s).any(axis=-1)), strict=True):
        i, j, k = cand[c]  # a flat projected set: the engine on that grasp, as the old path
        g0 = geo.sites[a][i].canonical_grasp(geo.models[a], qmap.rolls_rad[k], **kw)
        placed = (geo.R[a, c][None], geo.t[a, c][None])
        s[a, c] = max_wrench_batch(g0, placed, D[a], qmap.components).values[0, 0]
        floor[a, c] = -1.0  # the engine applied its own rule
    s = np.where(s <= floor[..., None], 0.0, s)
    with np.errstate(divide="ignore"):
        nd = np.where(s > 0, fmax * norms[:, None, :] / np.where(s > 0, s, 1.0), np.inf)
    nd = np.where(present[live][:, None, :], nd, np.inf)
    need[live[:, None], np.nonzero(closed)[0][None, :]] = nd
    return need


def _map_options(qmap) -> MapOptions:
    """The nominal map's :class:`fracgrasp.MapOptions` (the defaults for a map made without)."""
    return qmap.options if qmap.options is not None else MapOptions(components=qmap.components)


def _need_by_robust_quality_map(qmap, sites, tasks, friction_rows) -> np.ndarray | None:
    """``need`` (S, n_site * n_az * n_roll, n_t) of the whole map by :func:`fracgrasp.grasping.robust_map.robust_quality_map`.

    The friction samples as models, each sample's task magnitude as its strength scale, every
    task's ratio kept (``keep_ratios``): one call for all tasks when each sample scales them
    alike, one per task otherwise.  None when a sample's
    task is not parallel to the nominal one (the truss's weight turns it), which that
    engine does not model; the caller then uses its own batches.
    """

    rows = list(components_rows(qmap.components))
    S, names = len(tasks), tuple(qmap.task_names)
    models = [AnisotropicFriction(*row) for row in friction_rows]
    friction = (
        AnisotropicFriction(*friction_rows[0])
        if len(set(map(tuple, friction_rows))) == 1
        else models[0]
    )
    scale = np.ones((S, len(names)))
    present = np.array([[name in tk for name in names] for tk in tasks]).reshape(S, len(names))
    for t, name in enumerate(names):
        u = qmap.tasks[t][rows]
        for n in np.nonzero(present[:, t])[0]:
            v = np.asarray(tasks[n][name], float)[rows]
            scale[n, t] = float(v @ u) / float(u @ u)
            if not np.allclose(v, scale[n, t] * u, rtol=1e-12, atol=1e-15 * np.abs(u).max()):
                return None
    first = np.where(present.any(axis=1), scale[np.arange(S), present.argmax(axis=1)], 1.0)
    uniform = np.allclose(np.where(present, scale, first[:, None]), first[:, None], rtol=1e-12)
    # one call for every task when each sample scales its tasks alike (strength and radius
    # scale pure bending and pure torsion by the same factor), else one call per task
    groups = (
        [(list(range(len(names))), first)]
        if uniform
        else [([t], scale[:, t]) for t in range(len(names))]
    )
    need = np.full((S, qmap.Q.size, len(names)), np.inf)
    for ts, sc in groups:
        if not present[:, ts].any():
            continue
        smp = MapSamples(friction=models, strength_scale=sc)
        nominal = quality_map(
            sites,
            friction,
            {names[t]: qmap.tasks[t] for t in ts},
            qmap.max_normal_force,
            qmap.azimuths_rad,
            qmap.rolls_rad,
            _map_options(qmap),
        )
        rq = robust_quality_map(nominal, friction, smp, keep_ratios=True)
        if rq.ratios is None:  # keep_ratios=True returns them; guard the contract
            raise RuntimeError("robust_quality_map(keep_ratios=True) returned no ratios")
        r = rq.ratios.reshape(S, -1, len(ts))
        with np.errstate(divide="ignore"):
            nd = np.where(r > 0, qmap.max_normal_force / np.where(r > 0, r, 1.0), np.inf)
        for m, t in enumerate(ts):
            need[:, :, t] = np.where(present[:, t, None], nd[:, :, m], np.inf)
    return need


@dataclass(frozen=True, eq=False)
class MonteCarlo:
    """How many samples a robust map draws, from which seed, for which candidates, in which squeeze range.

    Attributes
    ----------
    n_samples : int
        Samples drawn (>= 1).
    seed : int
    candidates : array (n_c, 3) of int, optional
        ``(site, azimuth, roll)`` to evaluate (default: all of the map).
    squeeze_range : (float, float)
        Least and largest squeeze allowed, N (``0 <= low <= high``; see :class:`RobustMap`).
    batched : bool
        All samples of a site group in one engine call (default), or one engine call per
        sample and site group as before (the reference the batched answers are checked
        against, ``benchmarks/bench_crop_plan.py``); see :func:`robust_map`.
    """

    n_samples: int
    seed: int = 0
    candidates: Any = None
    squeeze_range: tuple[float, float] = (0.0, math.inf)
    batched: bool = True

    def __post_init__(self) -> None:
        n = self.n_samples
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"n_samples must be a whole number >= 1, got {n!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise ValueError(f"seed must be a whole number, got {self.seed!r}")
        try:
            lo, hi = (float(x) for x in self.squeeze_range)
        except (TypeError, ValueError):
            raise ValueError(
                f"squeeze_range must be (low, high) in N, got {self.squeeze_range!r}"
            ) from None
        if not (0.0 <= lo <= hi) or math.isnan(hi):
            raise ValueError(
                f"squeeze_range must be (low, high) with 0 <= low <= high (N), got {self.squeeze_range!r}"
            )
        object.__setattr__(self, "squeeze_range", (lo, hi))
        if not isinstance(self.batched, bool | np.bool_):
            raise ValueError(f"batched must be True or False, got {self.batched!r}")


def robust_map(
    qmap,
    site_builder,
    task_builder,
    uncertainty: Uncertainty,
    nominal_friction,
    run: MonteCarlo,
    axial_axis=(0.0, 0.0, 1.0),
) -> RobustMap:
    """Seeded Monte Carlo of the squeeze each candidate needs (see the module docstring).

    Parameters
    ----------
    qmap : fracgrasp.QualityMap
        The nominal map (its azimuths, rolls, task names, components and finger limit).
    site_builder : callable(size_factor) -> list of GraspSite
        The map's sites for a fruit scaled by ``size_factor`` (same order as ``qmap.sites``).
    task_builder : callable(radius_factor, strength_factor, size_factor) -> dict name -> (6,) or None
        The tasks of that sample; a task missing from it does not fit within Δ and Θ (the
        fruit size changes a truss's weight about O₂).  None rejects the sample: it
        contradicts the plant as observed, and P(success) is conditioned on the others
        (:attr:`RobustMap.rejected` counts them).
    uncertainty : Uncertainty
    nominal_friction : (mxx, mxy, myy)
    run : MonteCarlo
        Samples, seed, candidates, squeeze range and engine path.  All candidates of the map go
        through SPEED's :func:`fracgrasp.grasping.robust_map.robust_quality_map` when the fruit
        size is fixed and every sample's task is parallel to the nominal one (hard fingers only).
        Otherwise, with ``run.batched`` (the default), every sample and candidate goes through
        one support-function ray shooting per pyramid edge structure
        (:func:`fracgrasp.grasping.engine.support_reach`), each sample with its own pyramid,
        sites and tasks; maps that path refuses (:func:`batchable`: soft fingers, hand limits,
        six rows) and ``batched=False`` make one
        :func:`fracgrasp.grasping.engine.max_wrench_batch` call per sample and site group.
        Both give the same ``need`` to round-off (``tests/test_scene_map_batch.py``).  The
        pyramids are the nominal map's (:attr:`fracgrasp.QualityMap.options`).
    axial_axis : (3,)
        The stem's axis along which the map's pull tasks (``'axial_moment'``,
        :meth:`fracgrasp.QualityMap.components_of`) prescribe the force (the map's frame;
        :func:`fracgrasp.scene.failure_point.axial_axis`, z for a fruit's pedicel).  A map whose
        tasks prescribe different rows is resampled one kind of rows at a time: its moment tasks
        as above, its pull tasks by :func:`_need_axial` (eq. 15 with the force along the axis and
        the moments prescribed, the batched simplex of the planner's ``'axial_moment'`` maps; all
        samples in one call, or with ``batched=False`` one call per sample).
    """
    n_samples, seed, candidates = run.n_samples, run.seed, run.candidates
    whole = candidates is None
    if whole:
        candidates = np.argwhere(np.ones(qmap.Q.shape, bool))
    cand = np.asarray(candidates, dtype=int).reshape(-1, 3)
    names = tuple(qmap.task_names)
    fmax = float(qmap.max_normal_force)
    draws = uncertainty.draw(np.asarray(nominal_friction, float), int(n_samples), seed)
    tasks = [
        task_builder(
            float(draws["radius"][n]), float(draws["strength"][n]), float(draws["size"][n])
        )
        for n in range(int(n_samples))
    ]
    kept = [n for n, t in enumerate(tasks) if t is not None]
    if not kept:
        raise ValueError(
            f"n_samples: all {n_samples} samples contradict the plant (e.g. a truss whose weight "
            "alone breaks its peduncle); check the scene's fruit sizes and the strength"
        )
    if len(kept) < len(tasks):  # condition on the plant as it hangs
        draws = {k: v[kept] for k, v in draws.items()}
        tasks = [tasks[n] for n in kept]
    kinds = {n: qmap.components_of(n) for n in names}
    if len(set(kinds.values())) == 1 and AXIAL_COMPONENTS not in kinds.values():
        need = _need_of(qmap, cand, site_builder, tasks, draws, (whole, run.batched))
    else:  # one kind of rows at a time, over the same samples
        need = np.full((len(tasks), len(cand), len(names)), np.inf)
        for kind in dict.fromkeys(kinds.values()):
            these = [n for n in names if kinds[n] == kind]
            sub = task_subset(qmap, these)
            idx = [names.index(n) for n in these]
            if kind == AXIAL_COMPONENTS:
                axis = np.asarray(axial_axis, dtype=float)
                part = _need_axial(sub, cand, site_builder, tasks, draws, (axis, run.batched))
            else:
                part = _need_of(sub, cand, site_builder, tasks, draws, (whole, run.batched))
            need[..., idx] = part
    rejected = int(n_samples) - len(kept)
    return RobustMap(cand, names, need, fmax, run.squeeze_range, seed, rejected)


def _need_of(qmap, cand, site_builder, tasks, draws, how) -> np.ndarray:
    """``need`` of a map whose tasks all prescribe ``qmap.components`` (three or six rows):
    SPEED's robust map for the whole map at the nominal fruit size, else the batched support
    functions or the per-sample engine calls (see :func:`robust_map`); ``how`` is
    ``(whole, batched)``."""
    whole, batched = how
    need = None
    opts = _map_options(qmap)
    if whole and np.all(draws["size"] == 1.0) and opts.torsion == 0:
        need = _need_by_robust_quality_map(qmap, site_builder(1.0), tasks, draws["friction"])
    if need is None and batched and batchable(opts) is None:
        need = _need_batched(qmap, cand, site_builder, tasks, draws)
    if need is None:
        need = _need_by_groups(qmap, cand, site_builder, tasks, draws)
    return need


def task_subset(qmap, names):
    """The map ``qmap`` (:class:`fracgrasp.QualityMap`) restricted to the tasks ``names`` (in that
    order): their wrenches, ratios, rows and options; Q, the binding task and the squeeze needed
    over them alone."""
    names = tuple(names)
    missing = [n for n in names if n not in qmap.task_names]
    if not names or missing:
        raise ValueError(f"names must be among the map's tasks {qmap.task_names}, got {names}")
    idx = [list(qmap.task_names).index(n) for n in names]
    comps = tuple(qmap.components_of(n) for n in names)
    mixed = len(set(comps)) > 1
    opts = _map_options(qmap)
    opts = dataclasses.replace(
        opts,
        components="moment" if mixed else comps[0],
        task_components=tuple(zip(names, comps, strict=True)) if mixed else None,
    )
    ratios = qmap.ratios[..., idx]
    return dataclasses.replace(
        qmap,
        task_names=names,
        tasks=qmap.tasks[idx],
        ratios=ratios,
        Q=np.min(ratios, axis=-1),
        binding=np.argmin(ratios, axis=-1),
        normal_force_needed=qmap.normal_force_needed[..., idx],
        components=opts.components,
        options=opts,
        task_components=comps if mixed else None,
    )


def _prescribed_axial(X: np.ndarray, z_c: np.ndarray, t_c: np.ndarray) -> np.ndarray:
    """Rows ``[z_c . f; m + t_c x f]`` of canonical-frame wrenches ``X`` (..., 6, m): the force
    along the stem's axis and the moment at O, both in the grasp's canonical frame (as the
    planner's ``'axial_moment'`` map forms them; ``z_c = R^T a``, ``t_c = R^T t``)."""
    f, mom = X[..., :3, :], X[..., 3:, :]
    axial = np.einsum("...i,...im->...m", z_c, f)[..., None, :]
    return np.concatenate([axial, mom + np.cross(t_c[..., :, None], f, axis=-2)], axis=-2)


def _need_axial(qmap, cand, site_builder, tasks, draws, how) -> np.ndarray:
    """``need`` (S, n_c, n_t) of tasks with a pull (``'axial_moment'``): eq. (15) with the force
    along the stem's axis ``a`` and the moments at O prescribed, each sample with its pyramid,
    sites and tasks.  ``how`` is ``(a, batched)``.

    Each (sample, candidate) is the canonical grasp of its site and roll with the sample's
    friction (:meth:`fracgrasp.GraspSite.canonical_grasp`, its wrench matrix and limit rows by
    :func:`fracgrasp.grasping.quality.force_program`), placed at its azimuth ``(R, t)``: the
    prescribed rows of its canonical wrenches are ``[(R^T a)^T f; m + (R^T t) x f]`` and the task
    direction ``[a^T F; R^T M]``, mapped to independent rows by
    :func:`fracgrasp.grasping.quality.task_rows` and solved by the batched simplex
    (:func:`fracgrasp.grasping.simplex.simplex_reach`), as :func:`fracgrasp.quality_map` solves
    an ``'axial_moment'`` map (there ``a = e_z``); a direction outside the rows' span is 0.
    ``batched``: every sample in one simplex call, else one call per sample (the reference).
    """
    axis, batched = how
    names = tuple(qmap.task_names)
    fmax = float(qmap.max_normal_force)
    opts = _map_options(qmap)
    kw = opts.grasp_kwargs(fmax)
    S, C, T = len(tasks), len(cand), len(names)
    need = np.full((S, C, T), np.inf)
    closed = np.asarray(qmap.closure)[cand[:, 0], cand[:, 2]]
    programs: dict = {}
    placed: dict = {}
    models: dict = {}

    def lp_set(n: int, c: int):
        i, j, k = (int(x) for x in cand[c])
        z = float(draws["size"][n])
        if z not in placed:
            built = site_builder(z)
            placed[z] = built, {}
        built, where = placed[z]
        if i not in where:
            where[i] = built[i].placements(qmap.azimuths_rad)
        R, t = where[i][0][j], where[i][1][j]
        fr = tuple(float(x) for x in draws["friction"][n])
        if fr not in models:
            models[fr] = AnisotropicFriction(*fr)
        key = (fr, np.round(built[i].contacts, 12).tobytes(), k)
        if key not in programs:
            g0 = built[i].canonical_grasp(models[fr], qmap.rolls_rad[k], **kw)
            programs[key] = (grasp_matrix(g0), force_program(g0))
        G, prog = programs[key]
        return R, R.T @ axis, R.T @ t, G, prog

    groups = [list(range(S))] if batched else [[n] for n in range(S)]
    for members in groups:
        pairs = [(n, c) for n in members for c in range(C) if closed[c]]
        pairs = [(n, c) for n, c in pairs if any(name in tasks[n] for name in names)]
        if not pairs:
            continue
        built = [lp_set(n, c) for n, c in pairs]
        z_c = np.array([b[1] for b in built])
        t_c = np.array([b[2] for b in built])
        Gp = _prescribed_axial(np.array([b[3] for b in built]), z_c, t_c)
        Wp = _prescribed_axial(np.array([b[4].W for b in built]), z_c, t_c)
        P, U, _ = task_rows(Gp)
        E = P @ Wp
        A = np.array([b[4].A_ub for b in built])
        bb = np.array([b[4].b_ub for b in built])
        lps, d_all, norm_all = [], [], []
        for m, (n, c) in enumerate(pairs):
            R = built[m][0]
            for tt, name in enumerate(names):
                if name in tasks[n]:
                    w = np.asarray(tasks[n][name], dtype=float)
                    d = np.concatenate([[axis @ w[:3]], R.T @ w[3:]])
                    lps.append((m, n, c, tt))
                    d_all.append(d)
                    norm_all.append(np.linalg.norm(d))
        if not lps:
            continue
        norms = np.array(norm_all)
        if np.any(norms == 0):
            raise ValueError(
                "a pull task has no component in the prescribed rows (F along the stem, M)"
            )
        d = np.array(d_all) / norms[:, None]
        m_idx = np.array([lp[0] for lp in lps])
        along = np.einsum("brq,br->bq", U[m_idx], d)
        inside = np.linalg.norm(d - np.einsum("brq,bq->br", U[m_idx], along), axis=-1) <= SPAN_TOL
        e = np.einsum("bqr,br->bq", P[m_idx], d)
        s = np.zeros(len(lps))
        if inside.any():
            ins = np.nonzero(inside)[0]
            e_norm = np.linalg.norm(e[ins], axis=1)
            val, _ = simplex_reach(
                E, A[m_idx[ins]], bb[m_idx[ins]], e[ins] / e_norm[:, None], index=m_idx[ins]
            )
            s[ins] = val / e_norm
        with np.errstate(divide="ignore"):
            nd = np.where(s > 0, fmax * norms / np.where(s > 0, s, 1.0), np.inf)
        for (_, n, c, tt), v in zip(lps, nd, strict=True):
            need[n, c, tt] = v
    return need


# -- a crop row in a scene ---------------------------------------------------------------------


DEFAULT_CV = 0.10
"""CV of friction (without rig logs), stem radius and fruit size when a crop row gives none.

estimate: §V.B.1 gives no spread, and a grower's fruit of one grade still differ by about a
tenth in size; replace it by the CVs measured over several pulls and fruit per batch.
"""


def _cv_choice(name: str, given, row_value, default: float) -> tuple[float, str]:
    """The CV ``name`` and its source: an argument, else the crop row's column, else ``default``."""
    if given is not None:
        return _cv(name, given), "given"
    if row_value is not None:
        return _cv(name, row_value), f"crop row ({name})"
    return default, f"estimate: {default:.0%} unless given (fracgrasp.scene.uncertainty.DEFAULT_CV)"


def crop_uncertainty(
    m: CropModels,
    friction_cv: float | None = None,
    stem_radius_cv: float | None = None,
    fruit_size_cv: float | None = None,
    strength: float | None = None,
    n_bootstrap: int = 200,
    seed: int = 0,
) -> Uncertainty:
    """The uncertainty of a crop row: bootstrap M when it has rig logs, the row's CVs, the defaults.

    Each CV is the argument when given, else the row's column (``friction_cv``,
    ``stem_radius_cv``, ``strength_cv``, ``fruit_size_cv``; what a sweep's ``--grid``
    varies), else its default: :data:`DEFAULT_CV` (10 %, an estimate) for the stem
    radius and the fruit size, the crop's strength CV in ``data/strength_variation.csv``
    (:func:`strength_cv`) for the strength (``strength`` is its argument).  Friction: a
    row with rig logs is resampled from case-bootstrap refits of them, with a
    ``friction_cv`` factor on top only when one is given; a row without logs takes
    ``friction_cv`` or 10 %.  ``m`` is the row's :class:`fracgrasp.crop.models.CropModels`:
    the bootstrap resamples its friction's sliding table (the logs are not read again).
    """
    p = m.params
    has_logs = m.friction.table is not None
    f_default = 0.0 if has_logs else DEFAULT_CV
    cv_f, src_f = _cv_choice("friction_cv", friction_cv, getattr(p, "friction_cv", None), f_default)
    cv_r, src_r = _cv_choice(
        "stem_radius_cv", stem_radius_cv, getattr(p, "stem_radius_cv", None), DEFAULT_CV
    )
    cv_z, src_z = _cv_choice(
        "fruit_size_cv", fruit_size_cv, getattr(p, "fruit_size_cv", None), DEFAULT_CV
    )
    row_s = getattr(p, "strength_cv", None)
    if strength is not None or row_s is not None:
        cv_s, src_s = _cv_choice("strength_cv", strength, row_s, 0.0)
    else:
        cv_s, src_s = strength_cv(p.crop_name)
    sources = {"strength_cv": src_s, "stem_radius_cv": src_r, "fruit_size_cv": src_z}
    samples = None
    if has_logs:
        samples = friction_bootstrap(m.friction.table, n_bootstrap, seed)
        samples = samples * p.friction_scale
        sources["friction"] = f"case bootstrap of the rig-log fit, {n_bootstrap} refits"
        if cv_f > 0:
            sources["friction_cv"] = f"{src_f}, on top of the bootstrap"
    else:
        sources["friction_cv"] = src_f
    return Uncertainty(cv_f, cv_r, cv_s, cv_z, samples, sources)


def _scaled_params(p, radius: float, strength: float):
    """The row ``p`` of a sample: stem dimensions times ``radius``, strengths times ``strength``.

    On a row with an abscission joint its effective radius ``a`` scales with the stem (a thicker
    pedicel has a wider abscission zone: Weng et al. 2024 measured pull-off force rising with the
    abscission zone's diameter) and both its tensile and shear strengths with the one strength
    factor (a riper or wetter joint is weaker in both; no study found separates their spread), so
    its pure loads scale as the beam's: a pull by ``strength radius^2``, a moment by
    ``strength radius^3``.  The strength CV is the row's ``strength_cv`` or the material's
    (:func:`strength_cv`), as for the beam.
    """
    ch: dict[str, Any] = {}
    if p.stem_profile == "circle":
        ch["stem_radius"] = p.stem_radius * radius
    elif p.stem_profile in ("square", "rectangle"):
        ch["stem_width"] = p.stem_width * radius
        ch["stem_height"] = None if p.stem_height is None else p.stem_height * radius
    else:
        ch["stem_points"] = tuple(tuple(radius * x for x in pt) for pt in p.stem_points)
    for f in ("yield_strength", "ultimate_strength"):
        if getattr(p, f) is not None:
            ch[f] = getattr(p, f) * strength
    if p.abscission_radius is not None:
        ch["abscission_radius"] = p.abscission_radius * radius
        for f in ("abscission_tensile_strength", "abscission_shear_strength"):
            ch[f] = getattr(p, f) * strength
    return dataclasses.replace(p, **ch)


@dataclass(frozen=True, eq=False)
class CropSampling:
    """How a crop row's map in a scene is resampled: what :func:`robust_map` is handed.

    Built by :func:`crop_sampling`.  ``sites(size)`` and ``tasks(radius, strength, size)`` are
    :func:`robust_map`'s ``site_builder`` and ``task_builder``; ``friction`` is the nominal
    ``(mxx, mxy, myy)`` and ``squeeze_range`` (N) the gripper's least force up to the row's
    finger limit.
    """

    qmap: Any
    sites: Any
    tasks: Any
    friction: tuple
    squeeze_range: tuple
    axial_axis: tuple = (0.0, 0.0, 1.0)
    """The stem's axis of the map's pull tasks (:func:`fracgrasp.scene.failure_point.axial_axis`)."""

    def robust_map(self, uncertainty: Uncertainty, run: MonteCarlo) -> RobustMap:
        """:func:`robust_map` of this map; ``run.squeeze_range`` is replaced by :attr:`squeeze_range`."""
        run = dataclasses.replace(run, squeeze_range=self.squeeze_range)
        return robust_map(
            self.qmap, self.sites, self.tasks, uncertainty, self.friction, run, self.axial_axis
        )


def crop_sampling(m: CropModels, scene, qmap) -> CropSampling:
    """The samplers of a crop row's map (:func:`fracgrasp.scene.failure_point.scene_map`) in a scene.

    ``m`` is the row's :class:`fracgrasp.crop.models.CropModels` (its nominal friction,
    fruit, gripper and finger limit are taken from it, not rebuilt).  ``scene`` None is the
    isolated fruit.  The squeeze range is the gripper's least force (``m.gripper``) up to
    ``m.finger_force_limit`` (the lower of the gripper's force limit and the bruise
    limit).  The fruit size scales the target's body sites
    (pedicel) or, for a truss (peduncle), every fruit of it alike
    (:func:`fracgrasp.scene.plant.scaled_fruits`): the body sites' contacts and centres, hence
    their lever arms about O₂, and the truss's weight in the tasks.  A sample whose truss
    would break its peduncle under its own weight (heavier fruit, a weaker or thinner
    peduncle) contradicts the plant hanging there and is rejected (:attr:`RobustMap.rejected`).

    Each sample's tasks are those of the map's strategies (:meth:`fracgrasp.QualityMap.components_of`
    names their rows) on the sample's row (:func:`_scaled_params`), with the row's
    ``failure_model`` (the uniform beam, or the abscission joint, its radius and strengths scaled
    as the stem's): :func:`fracgrasp.scene.failure_point.sample_tasks`.  A strategy that does
    not fail the sample's stem within Δ and Θ is absent from it (no success).  With a pull among
    the tasks the fruit size also scales the weight a pedicel carries along the stem.
    """
    p = m.params
    scene = scene_from_dict({"name": "isolated"}, m.fruit) if scene is None else scene
    fm = m.friction.model
    t = scene.target
    truss = scene.failure_point == "peduncle"

    built: dict = {}  # size -> sites: robust_map asks once per kind of rows for each sample

    def sites(size):
        if size == 1.0:
            return qmap.sites
        if size not in built:
            built[size] = _scaled_sites(size)
        return list(built[size])

    def _scaled_sites(size):
        if truss:
            return scaled_truss_sites(qmap.sites, scene, scaled_fruits(scene, size))
        # the body scaled about its calyx: the pads' points E u / sqrt(u^T E u) scale with its
        # semi-axes (the frames stay) and its centre drops (Fruit.body_center); the stem stays
        centre = np.array([0.0, 0.0, -(t.stem_length + t.polar * size)])
        return [
            GraspSite(s.part, s.parameter, s.contacts * size, centre, s.frame)
            if s.part == "body"
            else s
            for s in qmap.sites
        ]

    comps = {n: qmap.components_of(n) for n in qmap.task_names}
    pulls = AXIAL_COMPONENTS in comps.values()

    drawn: dict = {}  # (radius, strength, size) -> tasks: a CV of 0 draws one sample n times

    def tasks(radius, strength, size):
        key = (radius, strength, size)
        if key not in drawn:
            drawn[key] = _tasks(radius, strength, size)
        out = drawn[key]
        return None if out is None else {name: w.copy() for name, w in out.items()}

    def _tasks(radius, strength, size):
        q = _scaled_params(p, radius, strength)
        sc = scene
        if truss or pulls:  # the weight (and a truss's lever arms) follow the fruit size
            sc = scaled_fruits(scene, size) if size != 1.0 else scene
        if truss:
            sc = dataclasses.replace(sc, peduncle_radius=scene.peduncle_radius * radius)
        out, task = sample_tasks(sc, q, comps)
        # the weight's moment about O2 is pure bending (the fruits hang below the peduncle):
        # at or above the peduncle's bending strength this truss could not be hanging there
        if truss and np.linalg.norm(sc.gravity_moment()) >= task.failure.pure_bending_moment:
            return None
        return out

    squeeze = (m.gripper.min_force_N, m.finger_force_limit)
    axis = tuple(float(x) for x in scene_axial_axis(scene))
    return CropSampling(qmap, sites, tasks, (fm.mxx, fm.mxy, fm.myy), squeeze, axis)


def crop_robust_map(
    m: CropModels,
    scene,
    qmap,
    uncertainty: Uncertainty,
    n_samples: int,
    *,
    seed: int = 0,
    candidates=None,
) -> RobustMap:
    """:func:`robust_map` of a crop row's map (:func:`fracgrasp.scene.failure_point.scene_map`) in a scene.

    The samplers are :func:`crop_sampling`'s (see there for the fruit size, the truss and the
    squeeze range); ``MonteCarlo(batched=False)`` through :meth:`CropSampling.robust_map` runs
    the per-sample engine calls instead.
    """
    run = MonteCarlo(n_samples, seed, candidates)
    return crop_sampling(m, scene, qmap).robust_map(uncertainty, run)
