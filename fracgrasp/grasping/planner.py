"""The grasp planner of §V.B.3 (Fig. 9): object models, candidate grasps, Q maps, a recommendation.

Objects are approximate boundary representations, as the paper uses:

* :class:`Beam` -- fixed at its lower end, axis along +z, the failure point O
  on the axis at ``z = 0``; a circular or square profile.
* :class:`Fruit` -- a body (sphere, or spheroid with a polar semi-axis)
  hanging from its stem; O is where the stem fails (the top of the stem, at
  the origin), the stem runs down -z to the calyx and the body hangs below it.

Candidates are two opposed fingers (the CRS gripper) with flat pads:

* a **site** -- where the fingers close: on a beam or a stem at distance ``l``
  from O (the lever arm, up to the §V.B.3 maximum: 5 mm Steel, 30 mm Wood), or
  on the fruit body through its centre at elevation ``beta`` of the closing axis;
* an **azimuth** ``psi`` of the closing axis about the object's axis;
* a **roll** of the gripper about its closing axis.  For point contacts roll
  moves no contact; it turns the pads' friction axes against the object.  The
  Table 2 models were identified with the gripper's own fingers, so M is
  attached to the pad: at roll 0 the pad's x axis is the object's axis (z)
  projected on the pad.

The contact normals are the pad normals (for a flat pad on a corner of the
square beam too).  The task of each map is the failure wrench at O with only
the **moments prescribed** (``components='moment'``): the support (the clamp,
the plant) reacts whatever force comes with it, so a push at arm ``l``
bends the beam with ``M_b = F l`` -- the leverage the paper's conclusions
rest on.  (With all six rows prescribed a pure couple would be asked for and
the arm would not matter.)  A task with a pull along the stem (issue 18) also prescribes the
axial force row, ``components='axial_moment'`` (:data:`AXIAL_COMPONENTS`): the pull loads the
failure section (``sigma = F / A``), the shear force stays free.

Q maps are computed in one batch by :func:`fracgrasp.grasping.engine.max_wrench_batch` (every
candidate of a map is a rigid motion of a canonical grasp per site and roll; the engine picks
support-function ray shooting, a shared hull or a batched simplex, exact in every case, and
covers actuator limits and a total-force budget too), or with one HiGHS LP per candidate and
task (``method='lp'``) or cvxpy (``method='cvxpy'``), the baselines.
"""

from __future__ import annotations

import math
import warnings
import weakref
from dataclasses import dataclass, fields, replace

import numpy as np

from ..core.validation import positive as _positive
from ..friction.anisotropic import as_friction
from .conic import max_wrench_cvxpy
from .edge_structure import SPAN_TOL
from .engine import max_wrench_batch
from .grasp import Contact, Grasp, grasp_matrix
from .quality import force_program, max_wrench, task_rows
from .simplex import simplex_reach
from .wrench_space import components_rows, force_closure, wrench_scaling

__all__ = [
    "Beam",
    "Fruit",
    "GraspSite",
    "MAX_BODY_ELEVATION",
    "MapOptions",
    "BeamSites",
    "QualityMap",
    "Recommendation",
    "AXIAL_COMPONENTS",
    "beam_quality_map",
    "quality_map",
]


@dataclass(frozen=True)
class GraspSite:
    """Where two fingers close, in the grasp's canonical frame.

    The canonical frame has x along the closing axis, z the pad reference axis
    (roll 0), origin at the grasp centre.  ``contacts`` are the two contact
    points there (finger 1 on +x, pushing -x); ``center`` and ``frame`` place
    the grasp at azimuth 0 in O's coordinates (other azimuths rotate it about z).

    Attributes
    ----------
    part : str
        ``'beam'``, ``'stem'`` or ``'body'``.
    parameter : float
        Distance from O (m) on a beam/stem, elevation of the closing axis (rad) on a body.
    contacts : ndarray (2, 3)
    center : ndarray (3,)
    frame : ndarray (3, 3)
        Columns: closing axis, y, pad reference axis, at azimuth 0.
    """

    part: str
    parameter: float
    contacts: np.ndarray
    center: np.ndarray
    frame: np.ndarray

    def placement(self, azimuth_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """``(R, t)`` of the grasp at this azimuth (a rotation about the object's z axis through O)."""
        c, s = math.cos(azimuth_rad), math.sin(azimuth_rad)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return rz @ self.frame, rz @ self.center

    def placements(self, azimuths_rad) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`placement` for many azimuths at once: ``R`` (N, 3, 3) and ``t`` (N, 3)."""
        a = np.atleast_1d(np.asarray(azimuths_rad, dtype=float))
        c, s = np.cos(a), np.sin(a)
        rz = np.zeros((a.size, 3, 3))
        rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = c, -s, s, c, 1.0
        return rz @ self.frame, rz @ self.center

    def canonical_grasp(
        self, friction, roll_rad: float, torsion: float = 0.0, **grasp_kwargs
    ) -> Grasp:
        """The two-contact grasp in the canonical frame, pads turned by ``roll_rad``; ``torsion``
        (m) > 0 makes both fingertips soft fingers (:attr:`fracgrasp.Contact.torsion`)."""
        # roll turns the pad axis about the closing axis x_c: z_c -> cos(roll) z_c - sin(roll) y_c
        ref = np.array([0.0, -math.sin(roll_rad), math.cos(roll_rad)])
        p1, p2 = self.contacts
        return Grasp(
            (
                Contact(p1, np.array([-1.0, 0.0, 0.0]), ref, friction, torsion),
                Contact(p2, np.array([1.0, 0.0, 0.0]), ref, friction, torsion),
            ),
            **grasp_kwargs,
        )

    def world_grasp(self, friction, azimuth_rad: float, roll_rad: float, **grasp_kwargs) -> Grasp:
        """The candidate grasp in O's coordinates (``torsion`` as :meth:`canonical_grasp`)."""
        R, t = self.placement(azimuth_rad)
        return self.canonical_grasp(friction, roll_rad, **grasp_kwargs).moved(R, t)


def _axis_site(
    part: str, distance: float, z: float, half_width: float, offset: float = 0.0
) -> GraspSite:
    frame = np.eye(3)  # closing along x at azimuth 0, pad reference along the object's axis z
    contacts = np.array([[half_width, offset, 0.0], [-half_width, -offset, 0.0]])
    return GraspSite(part, float(distance), contacts, np.array([0.0, 0.0, z]), frame)


@dataclass(frozen=True)
class Beam:
    """A beam fixed at its lower end, axis +z, failure point O at the origin (§V, Steel and Wood).

    Parameters
    ----------
    profile : {'circle', 'square'}
    size : float
        Radius (circle) or side (square), m.
    length : float
        Length above O available for grasping, m.
    name : str

    Examples
    --------
    >>> beam = Beam("circle", 0.003, 0.005)
    >>> [round(s.parameter, 4) for s in beam.sites(3)]
    [0.0017, 0.0033, 0.005]
    """

    profile: str
    size: float
    length: float
    name: str = "beam"

    def __post_init__(self) -> None:
        if self.profile not in ("circle", "square"):
            raise ValueError(f"profile must be 'circle' or 'square', got {self.profile!r}")
        object.__setattr__(self, "size", _positive("size", self.size))
        object.__setattr__(self, "length", _positive("length", self.length))

    def support(self, azimuth_rad: float) -> tuple[float, float]:
        """Pad contact on the profile for a closing axis at ``azimuth_rad``: (half-width, lateral offset).

        A circle touches on the axis line; a square's flat pad touches a corner
        (or a face, taken at its middle, when the axis is normal to it).
        """
        if self.profile == "circle":
            return self.size, 0.0
        h = self.size / 2
        corners = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
        u = np.array([math.cos(azimuth_rad), math.sin(azimuth_rad)])
        v = np.array([-u[1], u[0]])
        d = corners @ u
        top = corners[d >= d.max() - 1e-12 * self.size]
        p = top.mean(axis=0)
        return float(p @ u), float(p @ v)

    def sites(
        self, n: int, max_arm: float | None = None, azimuth_rad: float = 0.0
    ) -> list[GraspSite]:
        """``n`` sites from ``max_arm / n`` to ``max_arm`` (m; default: the whole length) above O.

        ``azimuth_rad`` (rad) sets where a square profile's pads touch (:meth:`support`).
        """
        top = self.length if max_arm is None else min(_positive("max_arm", max_arm), self.length)
        h, e = self.support(azimuth_rad)
        return [_axis_site("beam", arm, arm, h, e) for arm in top * np.arange(1, n + 1) / n]


MAX_BODY_ELEVATION = math.radians(60.0)
"""Highest elevation (rad) of the closing axis for body grasps, :meth:`Fruit.body_sites`.

Not from the paper: above about 60 deg the pads of a two-finger gripper closing through the
centre of a 35 mm tomato reach the calyx and the stem region, where the fruit is not a
smooth body any more; the paper's Fig. 9(c) colours only the body's side.
"""


@dataclass(frozen=True)
class Fruit:
    """A fruit body hanging from its stem; O at the top of the stem (the origin).

    Parameters
    ----------
    body_radius : float
        Equatorial semi-axis, m (Table 1: 35 mm for the tomato).
    stem_radius : float
        m (Table 1: 1.5 mm).
    stem_length : float
        O to the top of the body, m.
    body_polar : float, optional
        Polar (vertical) semi-axis for a spheroid, m; the body is a sphere when omitted.

    Examples
    --------
    >>> tomato = Fruit(0.035, 0.0015, 0.010)
    >>> s = tomato.body_sites(1, max_elevation_rad=0.0)[0]
    >>> s.center.round(12).tolist(), s.contacts[0].round(12).tolist()
    ([0.0, 0.0, -0.045], [0.035, 0.0, 0.0])
    """

    body_radius: float
    stem_radius: float
    stem_length: float
    body_polar: float | None = None
    name: str = "fruit"

    def __post_init__(self) -> None:
        for f in ("body_radius", "stem_radius", "stem_length"):
            object.__setattr__(self, f, _positive(f, getattr(self, f)))
        if self.body_polar is not None:
            object.__setattr__(self, "body_polar", _positive("body_polar", self.body_polar))

    @property
    def polar(self) -> float:
        """Polar (vertical) semi-axis of the body, m (``body_radius`` for a sphere)."""
        return self.body_radius if self.body_polar is None else self.body_polar

    @property
    def body_center(self) -> np.ndarray:
        """Centre of the body in O's coordinates, m: ``stem_length + polar`` below O."""
        return np.array([0.0, 0.0, -(self.stem_length + self.polar)])

    def stem_sites(self, n: int) -> list[GraspSite]:
        """``n`` sites on the stem, from ``stem_length / n`` below O to the calyx."""
        ls = self.stem_length * np.arange(1, n + 1) / n
        return [_axis_site("stem", arm, -arm, self.stem_radius) for arm in ls]

    def body_sites(self, n: int, max_elevation_rad: float = MAX_BODY_ELEVATION) -> list[GraspSite]:
        """``n`` closing-axis elevations from 0 (equator) to ``max_elevation_rad``, through the centre.

        Pads touch a spheroid where its normal is the closing axis ``u``:
        ``x = E u / sqrt(u^T E u)``, ``E = diag(a^2, a^2, c^2)``.
        """
        a, c = self.body_radius, self.polar
        E = np.array([a * a, a * a, c * c])
        out = []
        for beta in np.linspace(0.0, max_elevation_rad, n):
            u = np.array([math.cos(beta), 0.0, math.sin(beta)])
            zc = np.array([-math.sin(beta), 0.0, math.cos(beta)])  # z projected off u
            frame = np.column_stack([u, np.cross(zc, u), zc])
            x = E * u / math.sqrt(float(u @ (E * u)))
            p = frame.T @ x
            out.append(GraspSite("body", float(beta), np.array([p, -p]), self.body_center, frame))
        return out

    def sites(
        self, n_stem: int, n_body: int, max_elevation_rad: float = MAX_BODY_ELEVATION
    ) -> list[GraspSite]:
        """:meth:`stem_sites` followed by :meth:`body_sites` (elevations in rad)."""
        return self.stem_sites(n_stem) + self.body_sites(n_body, max_elevation_rad)


@dataclass(frozen=True, eq=False)
class Recommendation:
    """The planner's answer (§V.B.3-4): where, how and how hard to squeeze.

    Attributes
    ----------
    strategy : str
        Task name with the best ratio at its best grasp (e.g. ``'bend'`` or ``'twist'``).
    index : tuple of int
        ``(site, azimuth, roll)`` of the best grasp for that strategy.
    part : str
    parameter : float
        Site parameter (distance from O in m, or body elevation in rad).
    azimuth_rad, roll_rad : float
    ratio : float
        ``||w*|| / ||w_y||`` of that strategy there (>= 1: the grasp can fail the object).
    normal_force_needed : float
        Least largest finger normal force that delivers ``w_y`` there, N (``f_max / ratio``).
    bruise_limit : float or None
    within_bruise_limit : bool or None
    ratios_by_strategy : dict
        Best ratio of every task.
    """

    strategy: str
    index: tuple
    part: str
    parameter: float
    azimuth_rad: float
    roll_rad: float
    ratio: float
    normal_force_needed: float
    bruise_limit: float | None
    within_bruise_limit: bool | None
    ratios_by_strategy: dict

    def __str__(self) -> str:
        where = (
            f"{self.part} at {1000 * self.parameter:.1f} mm from O"
            if self.part != "body"
            else f"body, closing axis {math.degrees(self.parameter):.0f} deg above the equator"
        )
        squeeze = f"{self.normal_force_needed:.2f} N per finger"
        if self.bruise_limit is not None:
            squeeze += f" ({'within' if self.within_bruise_limit else 'ABOVE'} the {self.bruise_limit:g} N bruise limit)"
        return (
            f"{self.strategy} from the {where}, azimuth {math.degrees(self.azimuth_rad):.0f} deg, "
            f"roll {math.degrees(self.roll_rad):.0f} deg: ratio {self.ratio:.3g}, needs {squeeze}"
        )


@dataclass(frozen=True, eq=False)
class QualityMap:
    """Q of eq. (14) over candidate grasps (sites x azimuths x rolls), Fig. 9.

    Attributes
    ----------
    sites : tuple of GraspSite
    azimuths_rad, rolls_rad : ndarray
    task_names : tuple of str
    tasks : ndarray (n_t, 6)
        Failure wrenches ``w_i,y`` at O.
    ratios : ndarray (n_site, n_az, n_roll, n_t)
        ``||w_i*|| / ||w_i,y||`` per candidate and task.
    Q : ndarray (n_site, n_az, n_roll)
        ``min_i`` of the ratios (eq. 14).
    binding : ndarray of int, same shape
        The task that binds Q (-1 where a timing ``subset`` left Q NaN; where ``closure`` is False
        every ratio is 0 and the index is 0, so read ``closure`` for the reason).
    normal_force_needed : ndarray (n_site, n_az, n_roll, n_t)
        ``f_max / ratio``: the least largest normal force that delivers each ``w_i,y`` (N; inf if never).
    max_normal_force : float
        Finger limit the map was computed with, N.
    closure : ndarray of bool (n_site, n_roll)
        Force closure of each canonical grasp (Q = 0 where False).
    method : str
        How the maximal wrenches were computed: the engine's ``'support'``, ``'hull'`` or
        ``'simplex'`` (``'none'`` when no candidate is force closing), or ``'lp'``/``'cvxpy'``.
    pyramid, components : str
    """

    sites: tuple
    azimuths_rad: np.ndarray
    rolls_rad: np.ndarray
    task_names: tuple
    tasks: np.ndarray
    ratios: np.ndarray
    Q: np.ndarray
    binding: np.ndarray
    normal_force_needed: np.ndarray
    max_normal_force: float
    closure: np.ndarray
    method: str
    pyramid: str
    components: str
    options: MapOptions | None = None
    """The :class:`MapOptions` the map was computed with (the robust map's samples reuse them)."""
    task_components: tuple | None = None
    """The rows each task prescribes when they differ (:attr:`MapOptions.task_components`); None:
    every task prescribes :attr:`components`.  A map whose tasks differ cannot be resampled as
    one (the robust map takes :attr:`components` for every task)."""

    def components_of(self, task: str) -> str:
        """The rows (``'moment'``, ``'axial_moment'``, ...) that task ``task`` prescribes."""
        if task not in self.task_names:
            raise ValueError(f"task must be one of {self.task_names}, got {task!r}")
        if self.task_components is None:
            return self.components
        return self.task_components[self.task_names.index(task)]

    @property
    def n_candidates(self) -> int:
        """Number of candidate grasps (sites x azimuths x rolls)."""
        return int(self.Q.size)

    def contact_points(self) -> np.ndarray:
        """World contact points (n_site, n_az, 2, 3), for colouring the object's surface."""
        out = np.zeros((len(self.sites), len(self.azimuths_rad), 2, 3))
        for i, s in enumerate(self.sites):
            for j, a in enumerate(self.azimuths_rad):
                R, t = s.placement(a)
                out[i, j] = s.contacts @ R.T + t
        return out

    def to_frame(self):
        """One row per candidate: site, azimuth, roll (deg), Q, binding task, ratios and forces per task."""
        import pandas as pd

        i, j, k = np.meshgrid(
            np.arange(len(self.sites)),
            np.arange(len(self.azimuths_rad)),
            np.arange(len(self.rolls_rad)),
            indexing="ij",
        )
        i, j, k = i.ravel(), j.ravel(), k.ravel()
        data = {
            "part": [self.sites[a].part for a in i],
            "parameter": [self.sites[a].parameter for a in i],
            "azimuth_deg": np.degrees(self.azimuths_rad[j]),
            "roll_deg": np.degrees(self.rolls_rad[k]),
            "Q": self.Q[i, j, k],
            "binding": [self.task_names[b] if b >= 0 else "" for b in self.binding[i, j, k]],
        }
        for t, name in enumerate(self.task_names):
            data[f"ratio_{name}"] = self.ratios[i, j, k, t]
            data[f"normal_force_{name}_N"] = self.normal_force_needed[i, j, k, t]
        return pd.DataFrame(data)

    def task_summary(self, task: str, parts=None) -> dict:
        """Best ratio of one task and how much the gripper roll (the friction axes) changes it there.

        Parameters
        ----------
        task : str
            A task name.
        parts : sequence of str, optional
            Restrict to sites on these parts (``'beam'``, ``'stem'``, ``'body'``).

        Returns
        -------
        dict
            ``ratio`` (best ``||w*|| / ||w_y||``), ``index`` (site, azimuth, roll), ``part``,
            ``parameter``, ``azimuth_rad``, ``roll_rad``, ``roll_min`` / ``roll_max`` (the ratio
            over every roll at that site and azimuth), ``roll_change`` (``1 - min / max``) and
            ``by_site`` (best ratio of each site over azimuth and roll, NaN outside ``parts``).
        """
        if task not in self.task_names:
            raise ValueError(f"task must be one of {self.task_names}, got {task!r}")
        r = self.ratios[..., self.task_names.index(task)].copy()
        if parts is not None:
            keep = np.array([s.part in tuple(parts) for s in self.sites])
            if not keep.any():
                raise ValueError(f"parts must name parts of the map's sites, got {parts!r}")
            r[~keep] = np.nan
        idx = np.unravel_index(int(np.nanargmax(r)), r.shape)
        over_roll = r[idx[0], idx[1]]
        site = self.sites[idx[0]]
        lo, hi = float(np.min(over_roll)), float(np.max(over_roll))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # sites outside ``parts`` are all NaN
            by_site = np.nanmax(r, axis=(1, 2))
        return {
            "ratio": float(r[idx]),
            "index": tuple(int(x) for x in idx),
            "part": site.part,
            "parameter": site.parameter,
            "azimuth_rad": float(self.azimuths_rad[idx[1]]),
            "roll_rad": float(self.rolls_rad[idx[2]]),
            "roll_min": lo,
            "roll_max": hi,
            "roll_change": 1.0 - lo / hi if hi > 0 else 0.0,
            "by_site": by_site,
        }

    def recommend(self, bruise_limit: float | None = None, strategies=None) -> Recommendation:
        """Best grasp and strategy: each task is taken as an alternative way to fail the object.

        ``strategies`` (task names) restricts the choice; the best grasp of a
        strategy maximises its ratio, and the strategy with the largest best
        ratio wins.
        """
        names = list(self.task_names if strategies is None else strategies)
        best = {}
        for name in names:
            t = self.task_names.index(name)
            r = self.ratios[..., t]
            idx = np.unravel_index(int(np.argmax(r)), r.shape)
            best[name] = (float(r[idx]), idx)
        strategy = max(best, key=lambda n: best[n][0])
        ratio, idx = best[strategy]
        t = self.task_names.index(strategy)
        need = float(self.normal_force_needed[idx + (t,)])
        within = None if bruise_limit is None else bool(need <= bruise_limit)
        site = self.sites[idx[0]]
        return Recommendation(
            strategy,
            tuple(int(x) for x in idx),
            site.part,
            site.parameter,
            float(self.azimuths_rad[idx[1]]),
            float(self.rolls_rad[idx[2]]),
            ratio,
            need,
            bruise_limit,
            within,
            {n: v[0] for n, v in best.items()},
        )


MAP_ENGINE_METHODS = ("auto", "fast", "support", "hull", "simplex")
"""Map methods served by :func:`fracgrasp.grasping.engine.max_wrench_batch` (``'fast'`` is ``'auto'``, its
name before the engine); the map's ``method`` then records the engine's choice."""

MAP_METHODS = MAP_ENGINE_METHODS + ("lp", "cvxpy")
"""Every ``method`` of :func:`quality_map`: the engine's, and one HiGHS LP (``'lp'``) or one cvxpy
solve (``'cvxpy'``) per candidate and task (the baselines)."""


@dataclass(frozen=True, eq=False)
class MapOptions:
    """How a Q map (eq. 14) is computed: the cones, the solver, the task rows, the fingertips.

    Attributes
    ----------
    n_sides : int
        Sides of each friction pyramid (>= 3).
    conservative_cones : bool
        The conservative pyramid of a non-convex friction curve (§IV.A) instead of the paper's.
    method : {'auto', 'support', 'hull', 'simplex', 'lp', 'cvxpy'}
        ``'auto'`` (``'fast'`` is its old name) lets :func:`fracgrasp.grasping.engine.max_wrench_batch`
        pick the fastest exact path for the grasp (support functions, a shared hull, or the batched
        simplex for actuator limits, force budgets and soft fingers); the map's ``method`` records
        the one taken.  ``'lp'``/``'cvxpy'``: one solve per candidate and task (the baselines).
    components : {'moment', 'all', 'force', 'axial_moment'}
        Task rows prescribed (default ``'moment'``, see the module docstring;
        ``'axial_moment'`` for a task with a pull, :data:`AXIAL_COMPONENTS`).
    subset : int, optional
        With ``'lp'``/``'cvxpy'``: evaluate only the first ``subset`` candidates in loop order
        (site, then roll, then azimuth), leaving the rest NaN (for timing baselines).
    torsion : float
        Soft-finger coefficient gamma of both fingertips, m (0: hard point contacts;
        ``'auto'`` takes the simplex for soft fingers).
    jacobian, transmission, actuator_limits, max_total_normal_force :
        The hand's limits, as in :class:`fracgrasp.Grasp` (None: none).
    task_components : tuple of (str, str), optional
        ``(task name, components)`` pairs for tasks that prescribe other rows than
        ``components`` (a pull's ``'axial_moment'`` beside the moments of a bend); the map's
        tasks are solved in one group per kind of rows, over the same candidates.
    """

    n_sides: int = 15
    conservative_cones: bool = True
    method: str = "auto"
    components: str = "moment"
    subset: int | None = None
    torsion: float = 0.0
    jacobian: np.ndarray | None = None
    transmission: np.ndarray | None = None
    actuator_limits: np.ndarray | None = None
    max_total_normal_force: float | None = None
    task_components: tuple | None = None

    def __post_init__(self) -> None:
        if self.task_components is not None:
            try:
                pairs = tuple((str(k), str(v)) for k, v in dict(self.task_components).items())
            except (TypeError, ValueError):
                raise ValueError(
                    "task_components must be (task name, components) pairs, got "
                    f"{self.task_components!r}"
                ) from None
            for _, v in pairs:
                components_rows(v)  # names the field and the value
            object.__setattr__(self, "task_components", pairs)
        n = self.n_sides
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
            raise ValueError(f"n_sides must be an integer >= 3, got {n!r}")
        if self.method not in MAP_METHODS:
            raise ValueError(f"method must be one of {MAP_METHODS}, got {self.method!r}")
        components_rows(self.components)  # names the field and the value
        if self.subset is not None and (
            isinstance(self.subset, bool)
            or not isinstance(self.subset, int | np.integer)
            or self.subset < 0
        ):
            raise ValueError(f"subset must be None or a whole number >= 0, got {self.subset!r}")
        g = self.torsion
        if (
            isinstance(g, bool)
            or not isinstance(g, int | float)
            or not (math.isfinite(g) and g >= 0)
        ):
            raise ValueError(f"torsion must be a finite length >= 0 (m), got {g!r}")

    @property
    def limited(self) -> bool:
        """Actuator limits or a total-force budget (each sample of a robust map is then one map)."""
        return self.actuator_limits is not None or self.max_total_normal_force is not None

    def grasp_kwargs(self, max_normal_force: float) -> dict:
        """Keywords of :meth:`GraspSite.canonical_grasp` / :meth:`GraspSite.world_grasp`."""
        kw = {
            "max_normal_force": max_normal_force,
            "n_sides": self.n_sides,
            "conservative_cones": self.conservative_cones,
            "torsion": self.torsion,
        }
        for name in ("jacobian", "transmission", "actuator_limits", "max_total_normal_force"):
            if getattr(self, name) is not None:
                kw[name] = getattr(self, name)
        return kw


@dataclass(frozen=True)
class BeamSites:
    """``n`` grasp sites on a beam up to ``max_arm`` above O (m; None: the whole length), as
    :meth:`Beam.sites`; a square profile's depend on the azimuth (:meth:`at`)."""

    beam: Beam
    n: int
    max_arm: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, int | np.integer) or self.n < 1:
            raise ValueError(f"n must be a whole number >= 1, got {self.n!r}")
        if self.max_arm is not None:
            _positive("max_arm", self.max_arm)

    def at(self, azimuth_rad: float = 0.0) -> list[GraspSite]:
        """The sites where the pads touch at ``azimuth_rad`` (rad)."""
        return self.beam.sites(self.n, self.max_arm, azimuth_rad=azimuth_rad)


def _frozen(x):
    """A hashable stand-in for one input of a map: arrays by dtype, shape and bytes, with a zero's
    sign dropped (``-0.0`` is ``0.0``: no part of the question), tuples and dataclass fields
    element by element.  Raises TypeError for what cannot stand in a key."""
    if isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        if a.dtype.kind == "f":
            a = a + 0.0
        return ("array", a.dtype.str, a.shape, a.tobytes())
    if isinstance(x, tuple | list):
        return tuple(_frozen(v) for v in x)
    if isinstance(x, float):
        return x + 0.0
    hash(x)
    return x


class _Memo:
    """The last answers of a pure function of a map's inputs, keyed by :func:`_frozen` inputs.

    A crop plan asks the planner the same questions more than once: the plan's map, the scene's
    map at a pedicel (the same sites, rolls, friction and moment tasks) and the sensitivity's
    what-if grasps share canonical grasps, and the first two share the moment tasks' solve.  The
    answers are immutable (frozen grasps, read-only arrays); the oldest is dropped beyond
    ``size``.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self.store: dict = {}

    def get(self, key, compute):
        if key is None:
            return compute()
        try:
            return self.store[key]
        except KeyError:
            pass
        value = compute()
        if len(self.store) >= self.size:
            del self.store[next(iter(self.store))]
        self.store[key] = value
        return value


_CANONICAL = _Memo(8192)
"""Canonical grasps by (contacts, roll, friction, grasp keywords); closures by rounded contacts."""

_SOLVED = _Memo(8)
"""``s`` of one kind of rows of a map by (sites, azimuths, rolls, friction, tasks, options)."""


def _key(*parts):
    """:func:`_frozen` of ``parts``, or None (no memo) when one cannot stand in a key."""
    try:
        return _frozen(parts)
    except TypeError:
        return None


def _fields(options) -> tuple:
    """The fields of a dataclass, in order (arrays kept, for :func:`_frozen`)."""
    return tuple(getattr(options, f.name) for f in fields(options))


def _read_only(solved):
    """``(s, method)`` of :func:`_solve_map` with ``s`` made read-only (a memo's answer)."""
    values, method = solved
    values.setflags(write=False)
    return values, method


_PROGRAMS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""A canonical grasp's wrench matrix and force program, for as long as the grasp lives (the
memo's grasps are shared by the maps of one plan: :data:`_CANONICAL`)."""


def _program(g0: Grasp):
    """``(grasp_matrix(g0), force_program(g0))``, built once per grasp (:data:`_PROGRAMS`)."""
    found = _PROGRAMS.get(g0)
    if found is None:
        found = _PROGRAMS[g0] = (grasp_matrix(g0), force_program(g0))
    return found


def _canonical_grasps(sites, rolls, friction, kw):
    """Canonical grasp of each (site, roll), its force closure (one test per distinct grasp).

    Sites with the same contacts (every stem site of a round stem) share their grasps; grasps and
    closures are kept for the next map of the same friction and keywords (:data:`_CANONICAL`; a
    memo of this call alone when a keyword cannot stand in a key)."""
    closure = np.zeros((len(sites), len(rolls)), dtype=bool)
    canon: dict = {}
    pyramid = ""
    common = _key(friction, sorted(kw.items()))
    memo = _CANONICAL if common is not None else _Memo(2 * len(sites) * len(rolls) + 1)
    for i, site in enumerate(sites):
        for k, roll in enumerate(rolls):
            exact = ("grasp", site.contacts.tobytes(), float(roll), common)
            g0 = memo.get(exact, lambda s=site, r=roll: s.canonical_grasp(friction, r, **kw))
            pyramid = g0.pyramid_kind
            # closure is invariant under rigid motion: one test per canonical grasp
            rounded = ("closed", np.round(site.contacts, 12).tobytes(), float(roll), common)
            closure[i, k] = memo.get(rounded, lambda g=g0: force_closure(g).closed)
            canon[i, k] = g0
    return closure, canon, pyramid


def _engine_map(sites, az, canon, closure, T, opts: MapOptions):
    """All closed candidates of the map in one engine batch: ``s`` and the method it used."""
    s = np.zeros((len(sites), len(az), closure.shape[1], len(T)))
    keys = [key for key in sorted(canon) if closure[key]]
    if not keys:
        return s, "none"
    placements = [sites[i].placements(az) for i, _ in keys]
    R = np.stack([p[0] for p in placements])
    t = np.stack([p[1] for p in placements])
    engine_method = "auto" if opts.method == "fast" else opts.method
    res = max_wrench_batch(
        [canon[key] for key in keys], (R, t), T, opts.components, method=engine_method
    )
    for n, (i, k) in enumerate(keys):
        s[i, :, k] = res.values[n]
    return s, res.method


AXIAL_COMPONENTS = "axial_moment"
"""``components`` of a task with a pull: the axial force ``F_z`` and the moments at O.

The engine's fast paths take three or six rows; a site's four rows ``(F_z, M)`` are the same at
every azimuth in its canonical frame (a turn about the stem keeps z), so :func:`quality_map`
solves them with one row map per (site, roll) and the batched simplex
(:func:`fracgrasp.grasping.simplex.simplex_reach`), the same LP as :func:`fracgrasp.max_wrench`."""


def _axial_map(sites, az, canon, closure, T, opts: MapOptions):
    """Eq. (15) with ``F_z`` and the moments at O prescribed, for every closed candidate at once.

    Placed at azimuth psi, a site's grasp is ``R = R_z(psi) F``, ``t = R_z(psi) c`` (``F`` its
    frame, ``c`` its centre), so ``e_z^T R = (F^T e_z)^T`` and ``R^T t = F^T c`` do not depend on
    psi: the rows ``[(F^T e_z)^T W_f; W_m + (F^T c) x W_f]`` of the canonical wrench matrix ``W``
    are the prescribed rows at every azimuth (moments turned by ``R^T``), and only the direction
    ``[F_z; R^T M]`` turns.  Returns ``s = ||w*||`` (as the engine) and the method name.
    """
    rows = list(components_rows(opts.components))
    if rows != [2, 3, 4, 5]:
        raise ValueError(
            f"_axial_map takes components {AXIAL_COMPONENTS!r}, got {opts.components!r}"
        )
    metric = wrench_scaling(1.0, rows)
    n_az, n_t = len(az), len(T)
    s = np.zeros((len(sites), n_az, closure.shape[1], n_t))
    keys = [key for key in sorted(canon) if closure[key]]
    if not keys:
        return s, "none"
    built = [_program(canon[key]) for key in keys]
    progs = [b[1] for b in built]
    frames = np.stack([sites[i].frame for i, _ in keys])  # (K, 3, 3)
    z_c = frames[:, 2, :]  # F^T e_z: the third row of each frame
    t_c = np.einsum("kji,kj->ki", frames, np.stack([sites[i].center for i, _ in keys]))

    def prescribed(X):  # (K, 6, m) -> (K, 4, m), metric applied
        f, mom = X[:, :3], X[:, 3:]
        out = np.concatenate(
            [np.einsum("ki,kim->km", z_c, f)[:, None], mom + np.cross(t_c[:, :, None], f, axis=1)],
            axis=1,
        )
        return out * metric[None, :, None]

    P, U, _ = task_rows(prescribed(np.stack([b[0] for b in built])))
    E = P @ prescribed(np.stack([p.W for p in progs]))  # (K, 4, m)
    R = np.stack([sites[i].placements(az)[0] for i, _ in keys])  # (K, n_az, 3, 3)
    moments = np.einsum("kaji,tj->kati", R, T[:, 3:])  # R^T M, (K, n_az, n_t, 3)
    axial = np.broadcast_to(T[:, 2], moments.shape[:3])[..., None]
    d = np.concatenate([axial, moments], axis=-1) * metric  # (K, n_az, n_t, 4)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    d = d.reshape(len(keys), n_az * n_t, 4)
    along = np.einsum("krq,kbr->kbq", U, d)
    inside = np.linalg.norm(d - np.einsum("krq,kbq->kbr", U, along), axis=-1) <= SPAN_TOL
    e = np.einsum("kqr,kbr->kbq", P, d)
    kk, bb = np.nonzero(inside)
    if kk.size:
        # a direction without bending (a pull, a twist) is the same at every azimuth: one LP
        key_d = np.column_stack([kk, np.round(d[kk, bb], 12)])
        _, first, inv = np.unique(key_d, axis=0, return_index=True, return_inverse=True)
        ku, bu = kk[first], bb[first]
        e_in = e[ku, bu]
        e_norm = np.linalg.norm(e_in, axis=1)
        A = np.stack([p.A_ub for p in progs])
        b = np.stack([p.b_ub for p in progs])
        val, _ = simplex_reach(E[ku], A[ku], b[ku], e_in / e_norm[:, None])
        ii = np.array([keys[k][0] for k in kk])
        rr = np.array([keys[k][1] for k in kk])
        s[ii, bb // n_t, rr, bb % n_t] = (val / e_norm)[inv.reshape(-1)]
    return s, "simplex"


def _loop_map(sites, az, canon, closure, T, opts: MapOptions):
    """One HiGHS LP (or cvxpy solve) per candidate and task, the first ``opts.subset`` candidates."""
    s = np.full((len(sites), len(az), closure.shape[1], len(T)), np.nan)
    components, subset = opts.components, opts.subset
    count = 0
    for (i, k), g0 in sorted(canon.items()):
        if not closure[i, k]:
            s[i, :, k] = 0.0
            continue
        for j, a in enumerate(az):
            if subset is not None and count >= subset:
                break
            count += 1
            R, tt = sites[i].placement(a)
            gk = g0.moved(R, tt)
            prog = force_program(gk)
            for n in range(len(T)):
                if opts.method == "lp":
                    s[i, j, k, n] = max_wrench(gk, T[n], components, program=prog).value
                else:
                    s[i, j, k, n] = max_wrench_cvxpy(gk, T[n], components)
    return s


def _angles(values) -> np.ndarray:
    """Azimuths or rolls as a 1-D array, rad (0 only when omitted)."""
    return np.atleast_1d(np.zeros(1) if values is None else np.asarray(values, dtype=float))


def _map_tasks(tasks: dict, components):
    """The task wrenches ``(n_t, 6)`` and their norms in the prescribed rows (``components``: one
    name, or one per task), validated."""
    T = np.array([np.asarray(tasks[n], dtype=float).reshape(6) for n in tasks])
    comps = [components] * len(T) if isinstance(components, str) else list(components)
    task_norm = np.empty(len(T))
    for n, c in enumerate(comps):
        rows = list(components_rows(c))
        task_norm[n] = np.linalg.norm(T[n, rows] * wrench_scaling(1.0, rows))
        if task_norm[n] == 0:
            raise ValueError(f"every task needs a component in rows {rows}")
    return T, task_norm


def _solve_map(sites, az, canon, closure, T, opts: MapOptions):
    """``s`` of every candidate and task for one kind of rows (``opts.components``), and the method."""
    components = opts.components
    if opts.method in MAP_ENGINE_METHODS and components == AXIAL_COMPONENTS:
        if opts.method in ("support", "hull"):
            raise ValueError(
                f"method {opts.method!r} takes three or six rows; components {components!r} "
                "prescribes four (use 'auto' or 'simplex')"
            )
        return _axial_map(sites, az, canon, closure, T, opts)
    if opts.method in MAP_ENGINE_METHODS:
        return _engine_map(sites, az, canon, closure, T, opts)
    return _loop_map(sites, az, canon, closure, T, opts), opts.method


def quality_map(
    sites,
    friction,
    tasks: dict,
    max_normal_force: float,
    azimuths_rad=None,
    rolls_rad=None,
    options: MapOptions | None = None,
) -> QualityMap:
    """Q (eq. 14) of every candidate ``(site, azimuth, roll)`` for the failure ``tasks``.

    Parameters
    ----------
    sites : sequence of GraspSite
    friction : AnisotropicFriction or float
    tasks : dict of name -> array_like (6,)
        Failure wrenches at O (e.g. ``{'bend': [0, 0, 0, M_b, 0, 0], 'twist': [...]}``).
    max_normal_force : float
        Finger normal-force limit, N.
    azimuths_rad, rolls_rad : array_like
        Default: 0 only.
    options : MapOptions, optional
        Pyramid sides and kind, method, task rows, timing subset, soft fingers and the hand's
        limits (default ``MapOptions()``: 15 conservative sides, ``'auto'``, ``'moment'``).

    Examples
    --------
    >>> beam = Beam("circle", 0.003, 0.005)
    >>> qm = quality_map(beam.sites(2), 0.2, {"bend": [0, 0, 0, 0.05, 0, 0]}, 10.0,
    ...                  azimuths_rad=[0.0, np.pi / 2])
    >>> qm.Q.shape, qm.recommend().strategy
    ((2, 2, 1), 'bend')
    """
    opts = MapOptions() if options is None else options
    sites, friction = tuple(sites), as_friction(friction)
    az, rolls = _angles(azimuths_rad), _angles(rolls_rad)
    names = tuple(tasks)
    components = opts.components
    own = dict(opts.task_components or ())
    unknown = sorted(set(own) - set(names))
    if unknown:
        raise ValueError(f"task_components names tasks {unknown} that are not among {names}")
    comps = tuple(own.get(n, components) for n in names)
    T, task_norm = _map_tasks(tasks, comps)
    fmax = _positive("max_normal_force", max_normal_force)
    kw = opts.grasp_kwargs(fmax)
    closure, canon, pyramid = _canonical_grasps(sites, rolls, friction, kw)
    s = np.zeros((len(sites), len(az), len(rolls), len(T)))
    methods = []
    where = [(site.contacts, site.center, site.frame) for site in sites]
    for c in dict.fromkeys(comps):  # one solve per kind of rows, in the tasks' order
        idx = [n for n, cn in enumerate(comps) if cn == c]
        sub = replace(opts, components=c, task_components=None)
        key = _key(where, az, rolls, friction, sorted(kw.items()), T[idx], _fields(sub))
        s[..., idx], method = _SOLVED.get(
            key,
            lambda sub=sub, idx=idx: _read_only(_solve_map(sites, az, canon, closure, T[idx], sub)),
        )
        methods.append(method)
    method = "+".join(dict.fromkeys(methods))
    ratios = s / task_norm
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows of a timing subset
        Q = np.nanmin(ratios, axis=-1)
        binding = np.where(np.isnan(Q), -1, np.argmin(np.nan_to_num(ratios, nan=np.inf), axis=-1))
    with np.errstate(divide="ignore", invalid="ignore"):
        need = np.where(ratios > 0, fmax / ratios, np.inf)
    fields = (sites, az, rolls, names, T, ratios, Q, binding, need, fmax, closure, method)
    mixed = None if len(set(comps)) == 1 else comps
    return QualityMap(*fields, pyramid, comps[0] if mixed is None else components, opts, mixed)


def beam_quality_map(
    sites: BeamSites,
    friction,
    tasks: dict,
    max_normal_force: float,
    azimuths_rad=None,
    rolls_rad=None,
    options: MapOptions | None = None,
) -> QualityMap:
    """:func:`quality_map` of a beam's ``sites``, with a square profile's contacts recomputed per azimuth.

    A round beam looks the same from every azimuth, so one set of sites serves them all; a
    square one does not (faces at 0 and 90 deg, corners between), so each azimuth gets its own
    sites (:meth:`BeamSites.at`, :meth:`Beam.support`) and the maps are joined along the azimuth
    axis.  ``sites`` of the result are those of the first azimuth; :meth:`QualityMap.contact_points`
    uses them.
    """
    az = np.atleast_1d(
        np.zeros(1) if azimuths_rad is None else np.asarray(azimuths_rad, dtype=float)
    )
    args = (friction, tasks, max_normal_force)
    if sites.beam.profile == "circle":
        return quality_map(sites.at(), *args, az, rolls_rad, options)
    maps = [quality_map(sites.at(a), *args, [a], rolls_rad, options) for a in az]
    m0 = maps[0]

    def cat(field):
        return np.concatenate([getattr(m, field) for m in maps], axis=1)

    joined = {f: cat(f) for f in ("ratios", "Q", "binding", "normal_force_needed")}
    closure = np.logical_and.reduce([m.closure for m in maps])
    return replace(m0, azimuths_rad=az, closure=closure, **joined)
