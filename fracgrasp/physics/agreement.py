"""Agreement of MuJoCo with eq. (15) over seeded random grasps (issue 9 §2-3).

:func:`agreement_study` compares :func:`fracgrasp.physics.simulation.simulate_max_wrench` with the exact
cones (:func:`fracgrasp.grasping.conic.socp_max_wrench`) and the pyramid LP (:func:`fracgrasp.max_wrench`)
on point contacts; :func:`contact_model_study` does the same for soft fingers and elliptic
friction; :func:`soft_finger_maps` and :func:`soft_finger_table` compare hard point contacts with
soft fingers on the Fig. 9 maps (through the planner's engine).
Imports ``mujoco``: import it as ``fracgrasp.physics.agreement``.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.paper import MAX_ARM_M
from ..crop.models import SOFT_FINGER_MAP_METHOD
from ..friction.anisotropic import AnisotropicFriction, load_friction_table
from ..friction.elliptic import EllipticFriction
from ..grasping.grasp import Contact, Grasp, antipodal_grasp, grasp_matrix
from ..grasping.planner import Beam, BeamSites, Fruit, MapOptions, beam_quality_map, quality_map
from ..grasping.quality import max_wrench
from ..grasping.wrench_space import force_closure
from ..mechanics.failure import paper_failure_wrench
from ..mechanics.materials import paper_geometry
from .mjcf import mujoco_tangent_angles
from .simulation import SimulationRun, simulate_max_wrench, worker_pool

__all__ = [
    "STUDY_DIRECTIONS",
    "STUDY_ENSEMBLE",
    "STUDY_FORCE_RANGE",
    "STUDY_MU_RANGE",
    "STUDY_SIZE_RANGE",
    "agreement_study",
    "contact_model_study",
    "MAP_FINGER_FORCE_N",
    "PAPER_OBJECTS",
    "TOMATO_STEM_LENGTH_M",
    "paper_map_tasks",
    "paper_quality_map",
    "soft_finger_maps",
    "soft_finger_ratios",
    "soft_finger_table",
    "study_case",
]

# -- agreement study (issue 9 §2) ------------------------------------------------------------------
STUDY_MU_RANGE: tuple[float, float] = (0.2, 1.0)
"""Isotropic friction coefficients of the agreement study, drawn per contact."""

STUDY_FORCE_RANGE: tuple[float, float] = (5.0, 20.0)
"""Per-contact normal-force limits of the agreement study, N."""

STUDY_SIZE_RANGE: tuple = (0.01, 0.04)
"""Characteristic size (radius, half length, half edge) of the study's shapes, m."""

STUDY_DIRECTIONS: tuple = ("force", "torque", "mixed")
"""Task-direction kinds, cycled over the cases: pure force, pure torque, mixed wrench."""

_STUDY_INSET = 0.7
"""Contacts are drawn within this fraction of a face or of a cylinder's half length (off edges)."""


def _random_shape(rng, kind: str) -> dict:
    a, b = STUDY_SIZE_RANGE
    if kind == "sphere":
        return {"kind": "sphere", "radius": float(rng.uniform(a, b))}
    if kind == "cylinder":
        return {
            "kind": "cylinder",
            "radius": float(rng.uniform(a, b)),
            "length": float(2 * rng.uniform(a, b)),
        }
    return {"kind": "box", "size": (2 * rng.uniform(a, b, 3)).tolist()}


def _surface_point(rng, shape: dict, opposite=None):
    """A point on the shape and its inward normal; ``opposite`` = (p, n) gives the antipode."""
    kind = shape["kind"]
    if kind == "sphere":
        u = opposite[1] if opposite is not None else rng.normal(size=3)  # the antipode of p
        u = u / np.linalg.norm(u)
        return shape["radius"] * u, -u
    if kind == "cylinder":
        if opposite is not None:
            p, n = opposite
            return np.array([-p[0], -p[1], p[2]]), -n
        t = rng.uniform(0, 2 * math.pi)
        u = np.array([math.cos(t), math.sin(t), 0.0])
        z = rng.uniform(-1, 1) * _STUDY_INSET * shape["length"] / 2
        return shape["radius"] * u + [0.0, 0.0, z], -u
    half = np.asarray(shape["size"]) / 2
    if opposite is not None:
        p, n = opposite
        q = p.copy()
        ax = int(np.argmax(np.abs(n)))
        q[ax] = -q[ax]
        return q, -n
    ax, sign = int(rng.integers(3)), float(rng.choice([-1.0, 1.0]))
    p = rng.uniform(-1, 1, 3) * half * _STUDY_INSET
    p[ax] = sign * half[ax]
    n = np.zeros(3)
    n[ax] = -sign
    return p, n


def _tangent(n) -> np.ndarray:
    a = np.eye(3)[int(np.argmin(np.abs(n)))]
    t = a - (a @ n) * n
    return t / np.linalg.norm(t)


def study_case(seed: int, index: int) -> tuple:
    """Case ``index`` of the seeded agreement study: ``(grasp, shape, direction, kind)``.

    2, 3 or 4 contacts (two are antipodal), a sphere, cylinder or box, per-contact mu in
    :data:`STUDY_MU_RANGE` and normal limits in :data:`STUDY_FORCE_RANGE`; grasps that are not
    force closure are redrawn.  The direction is a pure force, a pure torque or a mixed wrench
    (:data:`STUDY_DIRECTIONS`, cycled) inside the span of the grasp's contact wrenches.
    """

    rng = np.random.default_rng([int(seed), int(index)])
    kind = STUDY_DIRECTIONS[index % len(STUDY_DIRECTIONS)]
    n_c = 2 + index % 3
    for _ in range(100):
        shape = _random_shape(rng, ("sphere", "cylinder", "box")[int(rng.integers(3))])
        first = _surface_point(rng, shape)
        pts = [first, _surface_point(rng, shape, opposite=first)]
        pts += [_surface_point(rng, shape) for _ in range(n_c - 2)]
        mus = rng.uniform(*STUDY_MU_RANGE, n_c)
        contacts = tuple(
            Contact(p, n, _tangent(n), AnisotropicFriction.isotropic(float(m)))
            for (p, n), m in zip(pts, mus, strict=True)
        )
        grasp = Grasp(contacts, max_normal_force=rng.uniform(*STUDY_FORCE_RANGE, n_c))
        if force_closure(grasp).closed:
            return grasp, shape, _study_direction(rng, grasp, kind), kind
    raise RuntimeError(f"no force-closure grasp drawn for case {index} (seed {seed})")


def _study_direction(rng, grasp: Grasp, kind: str) -> np.ndarray:
    """A random unit direction in the span of the grasp's wrenches and in the rows of ``kind``.

    A seeded normal 6-vector projected orthogonally onto that subspace: the projector is unique,
    whatever basis an SVD returns for the subspace, so the direction is the same on every CPU
    (a combination of basis vectors would follow the BLAS's choice of basis)."""
    u, s, _ = np.linalg.svd(grasp_matrix(grasp), full_matrices=False)
    U = u[:, s > 1e-9 * s[0]]
    rows = {"force": [0, 1, 2], "torque": [3, 4, 5], "mixed": list(range(6))}[kind]
    E = np.eye(6)[:, rows]
    _, sv, vt = np.linalg.svd((np.eye(6) - U @ U.T) @ E)  # span ∩ those rows: its null space
    sv = np.concatenate([sv, np.zeros(len(rows) - sv.size)])
    basis = E @ vt[sv <= 1e-9].T
    z = rng.normal(size=6)
    d = basis @ (basis.T @ z)
    return d / np.linalg.norm(d)


def _study_row(args) -> dict:
    seed, index, ensemble = args
    grasp, shape, d, kind = study_case(seed, index)
    sim = simulate_max_wrench(
        grasp, d, shape, run=SimulationRun(ensemble=ensemble, ensemble_seed=index)
    )
    lp, socp = sim.bracket
    return {
        "case": index,
        "shape": shape["kind"],
        "n_contacts": grasp.n_contacts,
        "direction": kind,
        "status": sim.status,
        "squeeze": sim.squeeze,
        "simulated": sim.value,
        "candidate": sim.candidate,
        "socp": socp,
        "lp": lp,
        "rel_socp": sim.value / socp - 1.0,
        "rel_lp": sim.value / lp - 1.0,
        "spread": sim.spread,
        "max_cone_usage": np.nan if sim.cone_usage is None else float(sim.cone_usage.max()),
        "reason": sim.reason,
    }


STUDY_ENSEMBLE: int = 2
"""Perturbation-ensemble members per study case besides the nominal run (issue 17): a case is
``'ok'`` only when all three agree (:data:`fracgrasp.physics.ENSEMBLE_TOL`)."""


def agreement_study(
    n: int = 200, seed: int = 0, processes: int = 1, ensemble: int = STUDY_ENSEMBLE
):
    """Issue 9 §2: MuJoCo against the SOCP (exact cones) and the pyramid LP on ``n`` seeded grasps.

    Parameters
    ----------
    n : int
        Number of cases (:func:`study_case`).
    seed : int
    processes : int
        Worker processes (:func:`fracgrasp.physics.simulation.worker_pool`, kept for the next
        study); 1 runs in this process.
    ensemble : int
        Perturbation-ensemble members per case (:func:`fracgrasp.physics.simulate_max_wrench`).

    Returns
    -------
    pandas.DataFrame
        One row per case: ``shape``, ``n_contacts``, ``direction``, ``status``, ``squeeze`` (the
        start squeeze the ramp used, :attr:`SimulatedWrench.squeeze`), ``simulated``,
        ``candidate`` (the slip load read, trusted or not), ``socp``, ``lp`` and the relative
        differences ``rel_socp = sim / socp - 1``, ``rel_lp = sim / lp - 1`` (NaN where the
        simulation gave no number), ``spread`` (the ensemble's), ``max_cone_usage`` (the most used
        tip at the last held load), ``reason``.
    """
    import pandas as pd

    jobs = [(int(seed), i, int(ensemble)) for i in range(int(n))]
    if processes > 1:
        rows = worker_pool(processes).map(
            _study_row, jobs, chunksize=max(1, len(jobs) // (4 * processes))
        )
    else:
        rows = [_study_row(j) for j in jobs]
    return pd.DataFrame(rows)


def contact_model_study(model: str, n: int, seed: int = 0):
    """MuJoCo against the exact cones for the soft finger (``model='soft'``, condim=4) or the
    elliptic friction (``'ellipse'``) on ``n`` seeded directions of two fingers on a cylinder:
    random ``mu`` in :data:`STUDY_MU_RANGE`, torsion 0.5-3 mm, principal axes on MuJoCo's
    contact tangents (the only ellipses MuJoCo can express).  Returns a DataFrame like
    :func:`agreement_study`."""
    import pandas as pd

    if model not in ("soft", "ellipse"):
        raise ValueError(f"model must be 'soft' or 'ellipse', got {model!r}")
    shape = {"kind": "cylinder", "radius": 0.01, "length": 0.04}
    base = antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    angles = mujoco_tangent_angles(base, shape)
    rows = []
    for i in range(int(n)):
        rng = np.random.default_rng([int(seed), i])
        mu = rng.uniform(*STUDY_MU_RANGE, 2)
        if model == "soft":
            gam = rng.uniform(5e-4, 3e-3, 2)
            cs = [Contact(c.position, c.normal, c.tangent, AnisotropicFriction.isotropic(float(m)), float(g))
                  for c, m, g in zip(base.contacts, mu, gam, strict=True)]  # fmt: skip
            d = rng.normal(size=6)
        else:
            cs = [Contact(c.position, c.normal, c.tangent, EllipticFriction(float(m), float(m2), a))
                  for c, m, m2, a in zip(base.contacts, mu, rng.uniform(*STUDY_MU_RANGE, 2), angles, strict=True)]  # fmt: skip
            d = rng.normal(size=6)
            d[3] = 0.0  # two point contacts: no torque about the line between them
        g = base.with_limits(
            contacts=tuple(cs), max_normal_force=rng.uniform(*STUDY_FORCE_RANGE, 2)
        )
        sim = simulate_max_wrench(g, d, shape)
        socp, lp = sim.bracket[1], max_wrench(g, d).value  # the bracket's SOCP: the same solve
        rows.append({"case": i, "model": model, "status": sim.status, "simulated": sim.value,
                     "socp": socp, "lp": lp, "rel_socp": sim.value / socp - 1.0,
                     "rel_lp": sim.value / lp - 1.0, "reason": sim.reason})  # fmt: skip
    return pd.DataFrame(rows)


def soft_finger_ratios(sites, friction, tasks: dict, max_normal_force: float, torsion: float,
                       azimuths_rad, rolls_rad) -> dict:  # fmt: skip
    """Best ``||w*|| / ||w_y||`` per task over the candidates, hard point contacts against soft
    fingers of torsion ``torsion`` (m): two :func:`fracgrasp.quality_map` runs through the engine
    (``components='moment'`` as the planner).

    Returns ``{'hard': {task: ratio}, 'soft': {task: ratio}}``.
    """

    out: dict[str, dict[str, float]] = {}
    for kind, gamma in (("hard", 0.0), ("soft", float(torsion))):
        method = SOFT_FINGER_MAP_METHOD if gamma > 0 else "auto"
        opts = MapOptions(method=method, torsion=gamma)
        qm = quality_map(sites, friction, tasks, max_normal_force, azimuths_rad, rolls_rad, opts)
        out[kind] = {n: float(np.max(qm.ratios[..., i])) for i, n in enumerate(qm.task_names)}
    return out


# -- soft fingers on the Fig. 9 maps (issue 9 §3) --------------------------------------------------
PAPER_OBJECTS: tuple = ("steel", "wood", "tomato")
"""The three specimens of Fig. 9, in the order of its panels (a)-(c)."""

MAP_FINGER_FORCE_N: float = 10.0
"""Normal-force limit per finger of the soft-finger maps, N: the §V.B.2 regulated contact force, as
notebook 05's Fig. 9 maps."""

TOMATO_STEM_LENGTH_M: float = 0.010
"""Stem (pedicel) length of the Fig. 9(c) tomato, m: the data/crops.csv estimate notebook 05 uses."""


def paper_map_tasks(name: str) -> dict:
    """Fig. 9's tasks of a specimen: eq. (9)'s ``w_y``, pure bending and pure torsion (N·m)."""

    fw = paper_failure_wrench(name)
    return {
        "w_y": fw.wrench,
        "bend": np.array([0, 0, 0, fw.pure_bending_moment, 0, 0], dtype=float),
        "twist": np.array([0, 0, 0, 0, 0, fw.pure_torsion_moment], dtype=float),
    }


def paper_quality_map(name: str, torsion: float, n_sites: int, azimuths_rad, rolls_rad):
    """The Fig. 9 map of a specimen as notebook 05 builds it, with soft fingers of ``torsion`` (m;
    0: the paper's point contacts): Steel and Wood beams up to §V.B.3's longest arm, the Tomato's
    stem and body, Table 2 friction, :data:`MAP_FINGER_FORCE_N` per finger."""

    geo, friction = paper_geometry()[name], load_friction_table()[name]
    opts = MapOptions(
        method=SOFT_FINGER_MAP_METHOD if torsion > 0 else "auto", torsion=float(torsion)
    )
    args = (friction, paper_map_tasks(name), MAP_FINGER_FORCE_N, azimuths_rad, rolls_rad, opts)
    if name == "steel":
        beam = Beam("circle", geo["radius"], 0.05, name="steel")
        return quality_map(beam.sites(n_sites, max_arm=MAX_ARM_M["steel"]), *args)
    if name == "wood":
        beam = Beam("square", geo["side"], 0.1, name="wood")
        return beam_quality_map(BeamSites(beam, n_sites, MAX_ARM_M["wood"]), *args)
    if name == "tomato":
        fruit = Fruit(geo["fruit_radius"], geo["stem_radius"], TOMATO_STEM_LENGTH_M, name="tomato")
        return quality_map(fruit.sites(max(2, n_sites // 4), n_sites), *args)
    raise ValueError(f"name must be one of {PAPER_OBJECTS}, got {name!r}")


def soft_finger_maps(torsion: float, n_sites: int, n_azimuths: int, n_rolls: int) -> dict:
    """Fig. 9's three maps with point contacts and with soft fingers of ``torsion`` (m):
    ``{name: {'point': QualityMap, 'soft': QualityMap}}`` on the same candidates (azimuths over a
    full turn, rolls over half a turn)."""
    gamma = float(torsion)
    if not (math.isfinite(gamma) and gamma > 0):
        raise ValueError(f"torsion must be a positive length (m), got {torsion!r}")
    az = np.radians(np.arange(n_azimuths) * 360.0 / n_azimuths)
    rolls = np.radians(np.arange(n_rolls) * 180.0 / n_rolls)
    return {
        name: {k: paper_quality_map(name, g, n_sites, az, rolls) for k, g in (("point", 0.0), ("soft", gamma))}
        for name in PAPER_OBJECTS
    }  # fmt: skip


def soft_finger_table(maps: dict, gain: float = 0.1):
    """Best ratio per task and specimen, point contacts against soft fingers, and how much of the
    map soft fingers change.

    Returns
    -------
    pandas.DataFrame
        Per (``specimen``, ``task``): ``best_point``, ``best_soft`` (largest ``||w*|| / ||w_y||``
        over the candidates), ``best_change`` (``best_soft / best_point - 1``),
        ``candidate_min_change`` and ``candidate_max_change`` (``soft / point - 1`` per candidate
        with a nonzero point value), ``share_gaining`` (the fraction of candidates that gain more
        than ``gain``) and ``soft_only`` (candidates only soft fingers make nonzero).
    """
    import pandas as pd

    rows = []
    for name, pair in maps.items():
        pt, sf = pair["point"], pair["soft"]
        for t, task in enumerate(pt.task_names):
            a, b = pt.ratios[..., t], sf.ratios[..., t]
            pos = a > 0
            rel = b[pos] / a[pos] - 1.0
            rows.append({
                "specimen": name, "task": task, "best_point": float(a.max()),
                "best_soft": float(b.max()), "best_change": float(b.max() / a.max() - 1.0),
                "candidate_min_change": float(rel.min()), "candidate_max_change": float(rel.max()),
                "share_gaining": float(np.mean(rel > gain)), "soft_only": int(np.sum(~pos & (b > 0))),
            })  # fmt: skip
    return pd.DataFrame(rows)
