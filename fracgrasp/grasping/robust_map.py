"""Robust Q maps (eq. 14 under uncertainty): Monte-Carlo samples of friction, size and strength.

A robust map evaluates the Q map of :func:`fracgrasp.quality_map` once per sample of the
uncertain inputs and keeps, per candidate grasp, the samples of Q (and their quantiles, and
``P(Q >= 1)``).  The samples (:class:`MapSamples`) are

* the friction matrix M of eq. (10): a full sampled model per sample and/or a scale of M;
* the size of the section: a scale of the contacts' offsets from each grasp centre (the stem or
  beam radius, the fruit's half-width at that site);
* the strength (S_y or S_u): the failure wrench of eq. (9) is proportional to it at fixed
  geometry, so a strength sample only divides the ratios;
* the normal-force limit: with per-contact limits only, ``w*`` is proportional to it, so a force
  sample only multiplies the maximal wrenches.

Work that does not depend on the sample is done once: the candidates' placements, the pulled-back
task directions, force closure (the planner's sites are antipodal, so closure does not change with
``mu > 0`` or size), and everything strength and force samples touch.  Friction and size samples
change the force sets; with per-contact normal limits and three prescribed rows (the planner's
``components='moment'``) those go through the support-function path of
:mod:`fracgrasp.grasping.engine` built directly from the contact frames and the sampled pyramids (no Grasp
object per sample); otherwise each sample is one engine map.  Large runs are split into shards of
samples, one per task of a Dask cluster (:func:`robust_quality_map` with ``client=``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from ..friction.anisotropic import AnisotropicFriction, as_friction
from ..friction.elliptic import EllipticFriction
from .edge_structure import contact_edges, support_edges
from .engine import fast_max_wrench, support_reach
from .grasp import contact_pyramid, skew
from .planner import MapOptions, QualityMap, quality_map
from .wrench_space import components_rows, wrench_scaling

__all__ = [
    "MapSamples",
    "RobustQualityMap",
    "robust_quality_map",
    "scaled_friction",
]


def scaled_friction(friction, scale: float) -> AnisotropicFriction | EllipticFriction:
    """The friction model with every coefficient times ``scale``: ``M`` of eq. (10) times
    ``scale`` (``mu = u^T M u``), or an ellipse's ``mu_1, mu_2`` times ``scale``.

    Examples
    --------
    >>> scaled_friction(EllipticFriction(0.4, 0.2, 0.1), 2.0).principal_pair
    (0.8, 0.4)
    """
    m = as_friction(friction)
    if isinstance(m, EllipticFriction):
        return EllipticFriction(scale * m.mu_1, scale * m.mu_2, m.angle_rad)
    return AnisotropicFriction(scale * m.mxx, scale * m.mxy, scale * m.myy)


def _scales(name: str, value, n: int) -> np.ndarray:
    if value is None:
        return np.ones(n)
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be {n} positive finite numbers, got shape {arr.shape}")
    return arr


@dataclass(frozen=True, eq=False)
class MapSamples:
    """Monte-Carlo samples of the uncertain inputs of a Q map, one row per sample.

    Parameters
    ----------
    friction : sequence of AnisotropicFriction, optional
        A sampled friction model per sample (e.g. the identification's bootstrap); the map's
        nominal model for every sample when omitted.
    friction_scale : array_like (S,), optional
        Multiplies M (1 when omitted).
    size_scale : array_like (S,), optional
        Multiplies the contacts' offsets from each grasp centre (the section's size), 1 when omitted.
    strength_scale : array_like (S,), optional
        Multiplies the task wrenches (eq. 9 scales with S_y / S_u at fixed geometry).
    force_scale : array_like (S,), optional
        Multiplies the per-contact normal-force limit.
    n : int, optional
        Number of samples when only some (or none) of the arrays are given.

    Examples
    --------
    >>> s = MapSamples(friction_scale=[0.9, 1.0, 1.1], strength_scale=[1.0, 1.2, 0.8])
    >>> s.n, s.size_scale.tolist()
    (3, [1.0, 1.0, 1.0])
    """

    friction: Sequence[AnisotropicFriction | EllipticFriction] | None = None
    friction_scale: np.ndarray | None = None
    size_scale: np.ndarray | None = None
    strength_scale: np.ndarray | None = None
    force_scale: np.ndarray | None = None
    n: int | None = None

    def __post_init__(self) -> None:
        sizes = {
            len(np.atleast_1d(v))
            for v in (self.friction_scale, self.size_scale, self.strength_scale, self.force_scale)
            if v is not None
        }
        if self.friction is not None:
            object.__setattr__(self, "friction", tuple(as_friction(f) for f in self.friction))
            sizes.add(len(self.friction))
        if self.n is not None:
            sizes.add(int(self.n))
        if len(sizes) != 1:
            raise ValueError(
                f"every sample array needs the same length (and n), got lengths {sorted(sizes)}"
            )
        n = sizes.pop()
        if n < 1:
            raise ValueError(f"n must be at least 1, got {n}")
        object.__setattr__(self, "n", n)
        for name in ("friction_scale", "size_scale", "strength_scale", "force_scale"):
            object.__setattr__(self, name, _scales(name, getattr(self, name), n))

    @classmethod
    def lognormal(
        cls,
        n: int,
        seed: int,
        friction_cv: float = 0.0,
        size_cv: float = 0.0,
        strength_cv: float = 0.0,
        friction: AnisotropicFriction | None = None,
        matrix_cv: float = 0.0,
    ) -> MapSamples:
        """Independent log-normal scales with the given coefficients of variation, seeded.

        With ``friction`` and ``matrix_cv > 0`` each entry of M (``mxx, mxy, myy``) is also
        perturbed (log-normal on the diagonal, normal on ``mxy`` scaled by ``sqrt(mxx myy)``),
        redrawn until positive definite: a full-M sample per row.
        """
        rng = np.random.default_rng(seed)

        def draw(cv):
            sigma = math.sqrt(math.log1p(cv * cv))
            return np.exp(rng.normal(-0.5 * sigma * sigma, sigma, n)) if cv > 0 else None

        models: list[AnisotropicFriction] | None = None
        if friction is not None and matrix_cv > 0:
            f = as_friction(friction)
            if isinstance(f, EllipticFriction):
                raise ValueError(
                    "friction: matrix_cv perturbs the entries of M (eq. 10); an EllipticFriction "
                    f"has none (scale it with friction_cv, or pass sampled models), got {f!r}"
                )
            models = []
            while len(models) < n:
                sd = math.sqrt(math.log1p(matrix_cv**2))
                mxx, myy = f.mxx * np.exp(rng.normal(0, sd)), f.myy * np.exp(rng.normal(0, sd))
                mxy = f.mxy + rng.normal(0, matrix_cv) * math.sqrt(mxx * myy) * 0.5
                if mxx * myy - mxy * mxy > 0:
                    models.append(AnisotropicFriction(mxx, mxy, myy))
        return cls(models, draw(friction_cv), draw(size_cv), draw(strength_cv), None, n)


@dataclass(frozen=True, eq=False)
class RobustQualityMap:
    """Samples of Q (eq. 14) per candidate grasp, and what the planner needs from them.

    Attributes
    ----------
    Q : ndarray (S, n_site, n_az, n_roll)
        Q of every sample and candidate.
    binding : ndarray of int, same shape
        The task that binds Q in each sample.
    task_names : tuple of str
    nominal : QualityMap
        The map of the nominal inputs (sites, angles, closure, ...).
    samples : MapSamples
    method : str
        ``'support'`` (the sampled force sets built directly) or the engine method of each
        per-sample map.
    ratios : ndarray (S, n_site, n_az, n_roll, n_t) or None
        Every task's ratio per sample, with ``keep_ratios=True``.
    """

    Q: np.ndarray
    binding: np.ndarray
    task_names: tuple
    nominal: object
    samples: MapSamples
    method: str
    ratios: np.ndarray | None = None
    _cache: dict = field(default_factory=dict, repr=False)

    def quantile(self, q) -> np.ndarray:
        """Per-candidate quantile(s) of Q over the samples, ``q`` in [0, 1]."""
        return np.quantile(self.Q, q, axis=0)

    def probability(self, threshold: float = 1.0) -> np.ndarray:
        """Per-candidate fraction of samples with ``Q >= threshold`` (P(success) of the grasp alone)."""
        return np.mean(self.Q >= threshold, axis=0)


@dataclass(frozen=True, eq=False)
class _Context:
    """Everything a shard of samples needs, computed once (picklable for Dask workers)."""

    frames: np.ndarray  # (n_site, n_roll, n_c, 3, 3) contact frames, canonical
    offsets: np.ndarray  # (n_site, n_c, 3) contacts relative to the grasp centre, canonical
    t_c: np.ndarray  # (n_site, 3) O seen from the grasp centre, canonical
    directions: np.ndarray  # (n_site, n_az * n_t, 3) unit, pulled back
    task_norm: np.ndarray  # (n_t,)
    closure: np.ndarray  # (n_site, n_roll)
    friction: AnisotropicFriction | EllipticFriction
    n_sides: int
    conservative: bool
    fmax: float
    rows: tuple
    shape: tuple  # (n_site, n_az, n_roll, n_t)
    sites: tuple
    azimuths: np.ndarray
    rolls: np.ndarray
    tasks: np.ndarray  # (n_t, 6)


def _context(nominal: QualityMap, friction, opts: MapOptions) -> _Context:
    sites = nominal.sites
    rows = components_rows(nominal.components)
    metric = wrench_scaling(1.0, rows)
    T = nominal.tasks[:, list(rows)] * metric
    T = T / np.linalg.norm(T, axis=1, keepdims=True)
    dirs, t_c, offsets, frames = [], [], [], []
    for site in sites:
        R, t = site.placements(nominal.azimuths_rad)
        tc = np.einsum("nji,nj->ni", R, t)
        if not np.allclose(tc, tc[0], atol=1e-12):
            raise ValueError("a site's azimuths must be rotations about O (one t_c per site)")
        t_c.append(tc[0])
        dirs.append(np.einsum("nji,tj->nti", R, T).reshape(-1, 3))
        offsets.append(site.contacts)
        frames.append(
            [
                [c.frame for c in site.canonical_grasp(friction, r).contacts]
                for r in nominal.rolls_rad
            ]
        )
    shape = nominal.ratios.shape
    task_norm = np.linalg.norm(nominal.tasks[:, list(rows)] * metric, axis=1)
    return _Context(
        np.array(frames),
        np.array(offsets),
        np.array(t_c),
        np.array(dirs),
        task_norm,
        nominal.closure,
        friction,
        opts.n_sides,
        opts.conservative_cones,
        nominal.max_normal_force,
        rows,
        shape,
        tuple(sites),
        nominal.azimuths_rad,
        nominal.rolls_rad,
        nominal.tasks,
    )


def _sample_generators(ctx: _Context, model, scale: float) -> np.ndarray:
    """Pyramid generators of one sample: M scaled by ``scale`` scales the tangential parts (the
    polar curve scales, and both pyramid constructions are scale-equivariant)."""
    gens, _ = contact_pyramid(model, ctx.n_sides, ctx.conservative)
    return np.column_stack([scale * gens[:, :2], gens[:, 2]])


def _shard_s(ctx: _Context, gens: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Maximal wrenches ``(S, n_site, n_az, n_roll, n_t)`` of samples sharing one edge structure."""
    S = len(size)
    n_site, n_az, n_roll, n_t = ctx.shape
    q = size[:, None, None, None] * ctx.offsets[None] + ctx.t_c[None, :, None, :]  # (S, site, c, 3)
    if ctx.rows[0] == 3:  # moments at O: [q]x R g
        L = np.einsum("skcij,krcjl->skrcil", skew(q), ctx.frames)
    else:
        L = np.broadcast_to(ctx.frames[None], (S,) + ctx.frames.shape)
    pts = np.einsum("skrcij,snj->skrcni", L, gens) * ctx.fmax  # (S, site, roll, c, n_s, 3)
    n_c = pts.shape[3]
    flat_pts = [pts[:, :, :, c].reshape(-1, gens.shape[1], 3) for c in range(n_c)]
    dirs = np.broadcast_to(
        ctx.directions[None, :, None], (S, n_site, n_roll) + ctx.directions.shape[1:]
    )
    data = _edges_of(gens[0], n_c)
    s = support_reach(flat_pts, dirs.reshape(-1, n_az * n_t, 3), data)
    return s.reshape(S, n_site, n_roll, n_az, n_t).transpose(0, 1, 3, 2, 4)


def _edges_of(gens: np.ndarray, n_contacts: int):
    return support_edges([gens.T] * n_contacts)


def _flat_fallback(ctx: _Context, model, scale: float, size: float, bad) -> dict:
    """Maximal wrenches of the (rare) flat projected sets, by the engine on explicit grasps."""
    from dataclasses import replace

    scaled = scaled_friction(model, scale)
    comp = "moment" if ctx.rows[0] == 3 else "force"
    out = {}
    for i, k in bad:
        site = replace(ctx.sites[i], contacts=ctx.sites[i].contacts * size)
        g = site.canonical_grasp(
            scaled,
            ctx.rolls[k],
            max_normal_force=ctx.fmax,
            n_sides=ctx.n_sides,
            conservative_cones=ctx.conservative,
        )
        R, t = site.placements(ctx.azimuths)
        out[i, k] = fast_max_wrench(g, R, t, ctx.tasks, comp)
    return out


def _robust_shard(ctx: _Context, models, friction_scale, size, strength, force, keep=False):
    """Q and its binding task ``(S, n_site, n_az, n_roll)`` for one shard of samples."""
    S = len(models)
    gens = np.array(
        [_sample_generators(ctx, m, k) for m, k in zip(models, friction_scale, strict=True)]
    )
    edges: dict[bytes, bytes] = {}  # samples of one friction share their generators
    for g in gens:
        if g.tobytes() not in edges:
            edges[g.tobytes()] = contact_edges(g.T).tobytes()
    keys = [edges[g.tobytes()] for g in gens]
    s = np.empty((S,) + ctx.shape)
    for key in dict.fromkeys(keys):
        idx = np.array([i for i, k in enumerate(keys) if k == key])
        s[idx] = _shard_s(ctx, gens[idx], size[idx])
    for n in range(S):  # flat sets (contacts in line with O): the engine on explicit grasps
        bad = {(i, k) for i, _, k, _ in zip(*np.nonzero(np.isnan(s[n])), strict=True)}
        for (i, k), val in _flat_fallback(ctx, models[n], friction_scale[n], size[n], bad).items():
            s[n, i, :, k] = val
    ratios = (
        s * force[:, None, None, None, None] / (ctx.task_norm * strength[:, None, None, None, None])
    )
    ratios = np.where(ctx.closure[None, :, None, :, None], ratios, 0.0)
    return ratios.min(axis=-1), ratios.argmin(axis=-1), ratios if keep else None


SHARD_SAMPLES: int = 20
"""Samples per shard (one Dask task, or one batch of the local loop): ~20 x 10^4 candidates x
3 tasks keeps a shard's temporaries near 100 MB."""


def _shards(n: int, size: int) -> list[np.ndarray]:
    return [np.arange(lo, min(n, lo + size)) for lo in range(0, n, size)]


def _client(client):
    if client is None or hasattr(client, "map"):
        return client
    from dask.distributed import Client

    return Client(client)  # a scheduler address, e.g. 'tcp://host:8786'


def _run_shards(ctx: _Context, samples: MapSamples, shard_samples: int, client, keep) -> list:
    """Every shard of samples through :func:`_robust_shard`, here or one per Dask task."""
    # arrays (and n) once MapSamples.__post_init__ has run
    names = ("friction_scale", "size_scale", "strength_scale", "force_scale")
    scales = [cast(np.ndarray, getattr(samples, name)) for name in names]
    args = [
        (
            ctx,
            _models(ctx, samples, idx),
            *(a[idx] for a in scales),
            keep,
        )
        for idx in _shards(cast(int, samples.n), shard_samples)
    ]
    if client is None:
        return [_robust_shard(*a) for a in args]
    return client.gather(client.map(_robust_shard, *zip(*args, strict=True), pure=False))


def robust_quality_map(
    nominal: QualityMap,
    friction,
    samples: MapSamples,
    *,
    client=None,
    shard_samples: int = SHARD_SAMPLES,
    keep_ratios: bool = False,
) -> RobustQualityMap:
    """Q (eq. 14) of every candidate grasp for every Monte-Carlo sample of the uncertain inputs.

    Parameters
    ----------
    nominal : QualityMap
        The nominal map (:func:`fracgrasp.quality_map`): its sites, azimuths, rolls, tasks (the
        nominal failure wrenches, N / N·m), finger limit and :class:`fracgrasp.MapOptions` are
        what the samples scale.
    friction : AnisotropicFriction or float
        The nominal friction the map was computed with.
    samples : MapSamples
        One row per sample: friction model and scale, size, strength and force scales.  An
        :class:`fracgrasp.EllipticFriction` is scaled in ``mu_1, mu_2`` and mapped through its
        inscribed polygon (inner values; :func:`fracgrasp.max_wrench_batch` gives the gap).
    client : dask.distributed.Client or str, optional
        Spread the shards over a Dask cluster (a client, or a scheduler address such as the
        batch's ``--scheduler tcp://host:8786``); one shard of ``shard_samples`` samples per task.
    shard_samples : int
        Samples per shard (:data:`SHARD_SAMPLES`).
    keep_ratios : bool
        Also keep every task's ratio ``||w_i*|| / ||w_i,y||`` per sample (``ratios``; 8 bytes per
        sample, candidate and task), e.g. for the squeeze each task needs.

    With actuator limits or a total-force budget in the map's options each sample is one engine
    map (force samples then need the budget scaled too, so they are refused); so is each sample
    of a soft-finger map (``MapOptions(torsion > 0)``: the support path's pyramids carry no
    moment about the normal).

    Returns
    -------
    RobustQualityMap
        ``Q`` of shape ``(S, n_site, n_az, n_roll)``, quantiles and ``P(Q >= 1)`` per candidate.

    Examples
    --------
    Twisting a 3 mm round beam: twice the friction gives twice the torque, and a stronger beam
    (a larger failure torque) a proportionally smaller ratio.

    >>> from fracgrasp.grasping.planner import Beam, MapOptions
    >>> beam = Beam("circle", 0.003, 0.05)
    >>> qm = quality_map(beam.sites(1, 0.005), 0.3, {"twist": [0, 0, 0, 0, 0, 0.01]}, 10.0,
    ...                  options=MapOptions(n_sides=16))
    >>> smp = MapSamples(friction_scale=[1.0, 2.0, 1.0], strength_scale=[1.0, 1.0, 2.0])
    >>> rq = robust_quality_map(qm, 0.3, smp)
    >>> (rq.Q[:, 0, 0, 0] / rq.Q[0, 0, 0, 0]).round(9).tolist(), rq.method
    ([1.0, 2.0, 0.5], 'support')
    """
    opts = nominal.options if nominal.options is not None else MapOptions()
    # the support path builds hard-contact pyramids: soft fingers (torsion > 0) go map by map
    if opts.limited or opts.torsion > 0 or len(components_rows(nominal.components)) != 3:
        return _robust_by_maps(nominal, friction, samples, keep_ratios)
    ctx = _context(nominal, as_friction(friction), opts)
    own = _client(client)
    try:
        parts = _run_shards(ctx, samples, shard_samples, own, keep_ratios)
    finally:
        if own is not client:  # a client made here from an address is closed here
            own.close()
    Q, binding = (np.concatenate([p[k] for p in parts]) for k in (0, 1))
    ratios = np.concatenate([p[2] for p in parts]) if keep_ratios else None
    return RobustQualityMap(Q, binding, nominal.task_names, nominal, samples, "support", ratios)


def _models(ctx: _Context, samples: MapSamples, rows) -> list:
    base = samples.friction
    return [ctx.friction if base is None else base[i] for i in rows]


def _robust_by_maps(nominal: QualityMap, friction, samples: MapSamples, keep: bool):
    """One engine map per sample (limits the support path does not cover)."""
    from dataclasses import replace

    if np.any(samples.force_scale != 1.0):
        raise ValueError(
            "force_scale samples need per-contact limits only (budgets do not scale with it)"
        )
    tasks = dict(zip(nominal.task_names, nominal.tasks, strict=True))
    # arrays (and n) once MapSamples.__post_init__ has run
    k_f, k_size, k_strength = (
        cast(np.ndarray, getattr(samples, name))
        for name in ("friction_scale", "size_scale", "strength_scale")
    )
    Q, binding, kept = [], [], []
    for n in range(cast(int, samples.n)):
        m = friction if samples.friction is None else samples.friction[n]
        model = scaled_friction(m, k_f[n])
        scaled = [replace(s, contacts=s.contacts * k_size[n]) for s in nominal.sites]
        qm = quality_map(
            scaled,
            model,
            tasks,
            nominal.max_normal_force,
            nominal.azimuths_rad,
            nominal.rolls_rad,
            nominal.options,
        )
        r = qm.ratios / k_strength[n]
        Q.append(r.min(axis=-1))
        binding.append(r.argmin(axis=-1))
        kept.append(r)
    return RobustQualityMap(
        np.array(Q),
        np.array(binding),
        nominal.task_names,
        nominal,
        samples,
        nominal.method,
        np.array(kept) if keep else None,
    )
