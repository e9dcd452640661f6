"""Collision and reach filters of a Q map in a scene (coal through Pinocchio's GeometryModel).

:func:`check_candidates` places the gripper's collision geometry (fingers, palm,
flange; :func:`fracgrasp.robots.grippers.gripper_geometry`) at every candidate of a Q map
and along the failure motion of every task (a rotation about the failure point by
the bend or twist angle at failure, limited by Δ and Θ of eq. 9), with the parts
that move with the grasp (the target, or the whole truss) turning too, and asks
coal, through Pinocchio's ``GeometryModel`` / ``computeDistances``, for the
distance to everything else; a pair closer than the clearance margin removes the
candidate for that task, with the reason in words.  :func:`check_reach` runs the
arm's IK and failure-motion check (:func:`fracgrasp.robots.arm.arm_feasibility`) on the
best surviving candidates; :func:`filtered_recommendation` picks among the survivors.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..grasping.planner import Recommendation
from ..robots.arm import ArmCheck, arm_feasibility, candidate_grasp_pose, candidate_grasp_poses
from ..robots.grippers import gripper_geometry, load_gripper
from .failure_point import grasped_parts, motion_points, motion_step, motion_words
from .plant import Scene

__all__ = [
    "CandidateFilter",
    "CollisionCheck",
    "check_candidates",
    "exact_distance_requests",
    "GJK_TOLERANCE",
    "ReachCheck",
    "check_reach",
    "filtered_recommendation",
]


@dataclass(frozen=True, eq=False)
class CandidateFilter:
    """Which candidates of a Q map survive the scene, per task, and why the others do not.

    Attributes
    ----------
    task_names : tuple of str
    ok : ndarray of bool (n_site, n_az, n_roll, n_t)
        Free of collisions at the grasp pose and along the task's failure motion (and
        reachable, where :func:`check_reach` has looked).
    reasons : ndarray of str, same shape
        '' where ok, else the first reason in words.
    clearance_at_grasp : ndarray (n_site, n_az, n_roll)
        Smallest distance of the gripper to the scene at the grasp pose, m (negative: penetration).
    reach : ndarray of int (n_site, n_az, n_roll, n_t)
        1 reachable, 0 not, -1 not checked.
    clearance : float
        The margin used, m.
    """

    task_names: tuple
    ok: np.ndarray
    reasons: np.ndarray
    clearance_at_grasp: np.ndarray
    reach: np.ndarray
    clearance: float

    def summary(self) -> dict:
        """How many (candidate, task) pairs were removed, by cause."""
        r = self.reasons.ravel()
        return {
            "pairs": int(r.size),
            "kept": int(self.ok.sum()),
            "collision at the grasp pose": int(sum(x.startswith("grasp pose") for x in r)),
            "collision along the failure motion": int(sum(" motion at " in x for x in r)),
            "unreachable or arm infeasible": int(sum(x.startswith("arm:") for x in r)),
            "reach checked": int((self.reach >= 0).sum()),
        }

    def causes(self, top: int | None = None) -> list[tuple[str, int]]:
        """The removed pairs counted by cause, most frequent first: ``[(cause, count), ...]``.

        A cause is a reason's check and what it names, without the distances:
        ``"grasp pose: leaf"`` for ``"grasp pose: palm 2.1 mm from leaf (...)"``,
        ``"arm: unreachable"`` for ``"arm: unreachable (...)"``.  Ties keep the order of
        first appearance; ``top`` keeps the first ``top`` causes.
        """
        counts: dict[str, int] = {}
        for r in self.reasons[~self.ok]:
            check, _, rest = r.partition(": ")
            key = f"{check}: {rest.split(' from ')[-1].split(' (')[0]}"
            counts[key] = counts.get(key, 0) + 1
        return sorted(counts.items(), key=lambda kv: -kv[1])[:top]

    def candidate_reasons(self) -> np.ndarray:
        """One reason per candidate (n_site, n_az, n_roll): '' if some task survives, else the first task's."""
        keep = self.ok.any(axis=-1)
        return np.where(keep, "", self.reasons[..., 0]).astype(object)


class _World:
    """Pinocchio model with two free-flyers (the gripper, the moving plant parts) and the scene's shapes.

    Built once per finger opening and reused for every site (only the pairs change with the part
    a site grasps).  Besides the exact distances (coal through ``computeDistances``) it keeps a
    bounding sphere of each gripper shape (grasp frame) and a bounding capsule of each fixed
    scene shape (scene frame), both around coal's local AABB, for :meth:`fixed_bound`.
    """

    def __init__(self, scene: Scene, geo, grasped_names):
        import pinocchio as pin

        self.pin = pin
        m = pin.Model()
        m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "gripper")
        m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "plant")
        self.model, self.data = m, m.createData()
        gm = pin.GeometryModel()
        self.g_ids = [
            gm.addGeometryObject(pin.GeometryObject(f"gripper/{n}", 1, pl, sh))
            for n, sh, pl in zip(geo.names, geo.shapes, geo.placements, strict=True)
        ]
        moving = set(scene.moving_roles())
        self.shapes = list(scene.shapes)
        self.fixed = [s.role not in moving for s in self.shapes]
        geoms = [s.geometry() for s in self.shapes]
        self.s_ids = [
            gm.addGeometryObject(
                pin.GeometryObject(s.name, 2 if s.role in moving else 0, s.placement(), g)
            )
            for s, g in zip(self.shapes, geoms, strict=True)
        ]
        self.gm = gm
        self.geo = geo
        self.grasped = grasped_names
        self.q = pin.neutral(m)
        spheres = [
            _bounding_sphere(sh, pl) for sh, pl in zip(geo.shapes, geo.placements, strict=True)
        ]
        self.g_centre = np.array([c for c, _ in spheres]).reshape(-1, 3)
        self.g_radius = np.array([r for _, r in spheres])
        self.s_capsule = [
            _bounding_capsule(g, s.placement()) for s, g in zip(self.shapes, geoms, strict=True)
        ]

    def pairs(self, grasped: str) -> None:
        """Gripper shapes against every scene shape; fingers not against the part they grasp."""
        pin = self.pin
        self.gm.removeAllCollisionPairs()
        self.pair_names: list[tuple[str, str]] = []
        self.fixed_pairs = []  # (pair index, gripper shape, scene shape) of the fixed scene shapes
        self.all_pairs = []  # (pair index, gripper shape, scene shape) of every pair
        for g, (gi, group, name) in enumerate(
            zip(self.g_ids, self.geo.groups, self.geo.names, strict=True)
        ):
            for k, (si, s) in enumerate(zip(self.s_ids, self.shapes, strict=True)):
                if group == "fingers" and s.name == grasped:
                    continue
                self.gm.addCollisionPair(pin.CollisionPair(gi, si))
                self.all_pairs.append((len(self.pair_names), g, k))
                if self.fixed[k]:
                    self.fixed_pairs.append((len(self.pair_names), g, k))
                self.pair_names.append((f"{name} ({group})", s.name))
        self.gd = self.gm.createData()
        exact_distance_requests(self.gd)

    def closest(self, grasp_pose, motion) -> tuple[float, tuple]:
        """Smallest distance of the gripper at ``motion * grasp_pose`` to the scene with the
        moving parts at ``motion``, and its pair (the first of equal ones), every pair exact."""
        pin = self.pin
        self.q[:7] = pin.SE3ToXYZQUAT(motion * grasp_pose)
        self.q[7:] = pin.SE3ToXYZQUAT(motion)
        k = int(pin.computeDistances(self.model, self.data, self.gm, self.gd, self.q))
        return float(self.gd.distanceResults[k].min_distance), self.pair_names[k]

    def closest_fixed(self, grasp_pose, motion, asked=None) -> tuple[float, tuple]:
        """:meth:`closest` over the pairs with a fixed scene shape only (those of ``self.fixed_pairs``
        where ``asked`` is true, default all; inf when none is asked).

        Along a failure motion the gripper and the moving plant parts turn (and shift) together,
        so their distances stay those at the grasp pose; only the fixed shapes come nearer.
        """
        pin = self.pin
        self.q[:7] = pin.SE3ToXYZQUAT(motion * grasp_pose)
        self.q[7:] = pin.SE3ToXYZQUAT(motion)
        pin.updateGeometryPlacements(self.model, self.data, self.gm, self.gd, self.q)
        best, name = math.inf, ("", "")
        for n, (k, _, _) in enumerate(self.fixed_pairs):
            if asked is not None and not asked[n]:
                continue
            d = float(pin.computeDistance(self.gm, self.gd, k).min_distance)
            if d < best:
                best, name = d, self.pair_names[k]
        return best, name

    def closest_at_rest(self, grasp_pose, bound: np.ndarray) -> tuple[float, tuple]:
        """:meth:`closest` at the grasp pose (the plant at rest), the same distance and pair,
        asking coal only for the pairs whose lower bound ``bound`` (one per pair of
        ``self.all_pairs``, :meth:`bounds`) does not exceed the smallest distance found so far
        (nearest bound first; of equal distances the first pair, as ``computeDistances``)."""
        pin = self.pin
        self.q[:7] = pin.SE3ToXYZQUAT(grasp_pose)
        self.q[7:] = _REST
        pin.updateGeometryPlacements(self.model, self.data, self.gm, self.gd, self.q)
        best, first = math.inf, -1
        for n in np.argsort(bound, kind="stable"):
            if bound[n] - _BOUND_SLACK_M > best:
                break
            k = self.all_pairs[n][0]
            d = float(pin.computeDistance(self.gm, self.gd, k).min_distance)
            if d < best or (d == best and k < first):
                best, first = d, k
        return best, self.pair_names[first]

    def fixed_bound(self, R: np.ndarray, t: np.ndarray, motion) -> np.ndarray:
        """Lower bounds (n, n_fixed_pairs) of the distances of :meth:`closest_fixed` at grasp poses
        ``(R, t)`` ((n, 3, 3), (n, 3), scene frame) moved by ``motion``: each gripper shape's
        bounding sphere against each fixed shape's bounding capsule."""
        return self.bounds(R, t, motion, self.fixed_pairs)

    def bounds(self, R: np.ndarray, t: np.ndarray, motion, pairs) -> np.ndarray:
        """Lower bounds (n, len(pairs)) of the distances of ``pairs`` (``(pair, g, k)`` of
        :meth:`pairs`) at grasp poses ``(R, t)`` moved by ``motion`` (None: at rest), the fixed
        shapes where they are and the moving ones at rest (the distance of a gripper shape to a
        moving shape does not change along a motion)."""
        if not pairs:
            return np.empty((len(t), 0))
        centres = np.einsum("nij,gj->ngi", R, self.g_centre) + t[:, None, :]  # (n, g, 3)
        if motion is not None:
            centres = centres @ np.asarray(motion.rotation).T + np.asarray(motion.translation)
        g = np.array([g for _, g, _ in pairs])
        caps = [self.s_capsule[k] for _, _, k in pairs]
        a, b = np.array([c[0] for c in caps]), np.array([c[1] for c in caps])
        r = np.array([c[2] for c in caps])
        return _point_segment(centres[:, g], a, b) - r - self.g_radius[g]


_REST = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
"""``SE3ToXYZQUAT`` of the identity: the moving plant parts at rest."""


GJK_TOLERANCE = 1e-10
"""coal's GJK tolerance for the filter's distances (its default, 1e-6, leaves the distance of two
shapes some 1e-6 m off, by an amount that depended on the previous query's guess)."""


def exact_distance_requests(geometry_data) -> None:
    """Set every distance request of a Pinocchio ``GeometryData``: GJK starts from its default
    guess (not the previous query's, so a candidate's distances depend on its pose alone, not on
    the order the candidates are asked in) and stops at :data:`GJK_TOLERANCE`."""
    import coal

    for req in geometry_data.distanceRequests:
        req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        with warnings.catch_warnings():  # the flag is deprecated, but Pinocchio's data sets it
            warnings.simplefilter("ignore", DeprecationWarning)
            req.enable_cached_gjk_guess = False
        req.gjk_tolerance = GJK_TOLERANCE


def _bounding_sphere(shape, placement) -> tuple[np.ndarray, float]:
    """Centre (in the frame ``placement`` maps to) and radius of a sphere around a coal shape."""
    shape.computeLocalAABB()
    box = shape.aabb_local
    lo, hi = np.asarray(box.min_, float), np.asarray(box.max_, float)
    centre = placement.rotation @ (0.5 * (lo + hi)) + placement.translation
    return centre, 0.5 * float(np.linalg.norm(hi - lo))


def _bounding_capsule(shape, placement) -> tuple[np.ndarray, np.ndarray, float]:
    """Segment ends and radius of a capsule around a coal shape's local AABB, placed: the
    segment along the box's longest side, through its middle, the radius its half cross diagonal."""
    shape.computeLocalAABB()
    box = shape.aabb_local
    lo, hi = np.asarray(box.min_, float), np.asarray(box.max_, float)
    side = hi - lo
    long = int(np.argmax(side))
    mid = 0.5 * (lo + hi)
    a, b = mid.copy(), mid.copy()
    a[long], b[long] = lo[long], hi[long]
    other = np.delete(side, long)
    R, p = placement.rotation, placement.translation
    return R @ a + p, R @ b + p, 0.5 * float(np.linalg.norm(other))


def _point_segment(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances of points ``x`` (n, p, 3) to the segments from ``a`` to ``b`` (p, 3 each): (n, p)."""
    ab = b - a
    L2 = np.einsum("pi,pi->p", ab, ab)
    rel = x - a
    s = np.clip(np.einsum("npi,pi->np", rel, ab) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    gap = rel - s[..., None] * ab
    return np.sqrt(np.einsum("npi,npi->np", gap, gap))


def _scene_motion_reasons(scene: Scene, motions: dict, n_steps: int) -> dict:
    """Per task, the first collision of a moving plant part with a fixed one ('' if none)."""
    import coal

    moving = scene.shapes_with(scene.moving_roles())
    fixed = [s for s in scene.shapes if s not in moving]
    out = {}
    for name, motion in motions.items():
        out[name] = ""
        rest = {}
        for k, (a, f) in enumerate(motion_points(motion, n_steps)):
            M = motion_step(motion, a, f, scene.origin)
            for mv in moving:
                pm = M * mv.placement()
                for fx in fixed:
                    d = coal.distance(
                        mv.geometry(),
                        coal.Transform3s(pm.rotation, pm.translation),
                        fx.geometry(),
                        coal.Transform3s(fx.rotation, fx.center),
                        coal.DistanceRequest(),
                        coal.DistanceResult(),
                    )
                    if k == 0:
                        rest[(mv.name, fx.name)] = (
                            d  # parts touching at rest (a pedicel on its peduncle)
                        )
                    elif d < 0 and rest[(mv.name, fx.name)] > 0:
                        out[name] = (
                            f"{name} motion at {motion_words(motion, a, f)}: {mv.name} hits {fx.name}"
                        )
                        break
                if out[name]:
                    break
            if out[name]:
                break
    return out


@dataclass(frozen=True)
class CollisionCheck:
    """How :func:`check_candidates` places the gripper and follows each failure motion.

    Attributes
    ----------
    toward : array (3,)
        Direction from the robot to the plant (the approach is turned to point along it).
    n_steps : int
        Points checked along each failure motion, after the grasp pose (>= 1).
    opening : float, optional
        Finger opening, m per finger (> 0; default: each site's half contact distance plus
        the clearance, so the pads clear the part as they close).  A site whose pad gap
        exceeds the gripper's stroke is removed with that reason.
    clearance : float, optional
        Margin, m (>= 0; default ``scene.clearance``).
    """

    toward: tuple = (1.0, 0.0, 0.0)
    n_steps: int = 4
    opening: float | None = None
    clearance: float | None = None

    def __post_init__(self) -> None:
        n = self.n_steps
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"n_steps must be a whole number >= 1, got {n!r}")
        t = np.asarray(self.toward, dtype=float)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise ValueError(f"toward must be a finite 3-vector, got {self.toward!r}")
        if self.opening is not None and not (math.isfinite(self.opening) and self.opening > 0):
            raise ValueError(f"opening must be a positive length (m), got {self.opening!r}")
        if self.clearance is not None and not (
            math.isfinite(self.clearance) and self.clearance >= 0
        ):
            raise ValueError(f"clearance must be a finite length >= 0 (m), got {self.clearance!r}")


def check_candidates(
    scene: Scene,
    qmap,
    gripper,
    motions: dict,
    grasped=None,
    check: CollisionCheck | None = None,
) -> CandidateFilter:
    """Collision filter of every candidate and task of a Q map in a scene (coal through Pinocchio).

    Parameters
    ----------
    scene : Scene
    qmap : fracgrasp.QualityMap
        In the frame at the scene's failure point (O, or O₂ for a truss).
    gripper : str, Path or GripperSpec
    motions : dict task name -> (axis, angle, limit)
        :func:`scene_motions`; every task of the map needs one (a pull's stretch, the
        :attr:`~fracgrasp.scene.failure_point.FailureMotion.shift`, is followed too).
    grasped : sequence of str, optional
        Scene shape each site grasps (default from the site's part: stem -> the
        target pedicel, body -> the target fruit); :func:`truss_sites` returns it.
    check : CollisionCheck, optional
        Approach direction, points along each motion, opening and clearance
        (default ``CollisionCheck()``).

    Returns
    -------
    CandidateFilter
    """

    cc = CollisionCheck() if check is None else check
    toward, n_steps, opening = cc.toward, cc.n_steps, cc.opening
    spec = gripper if not isinstance(gripper, (str, Path)) else load_gripper(gripper)
    c = scene.clearance if cc.clearance is None else float(cc.clearance)
    names = tuple(qmap.task_names)
    missing = [n for n in names if n not in motions]
    if missing:
        raise ValueError(f"motions: no motion for tasks {missing}")
    shape = qmap.Q.shape
    out: dict[str, Any] = {
        "ok": np.ones(shape + (len(names),), bool),
        "reasons": np.full(shape + (len(names),), "", dtype=object),
        "dmin": np.full(shape, np.inf),
        "scene": _scene_motion_reasons(scene, motions, n_steps),
        "steps": {  # (where, in words; the motion there): a rotation, and a pull's stretch
            n: [
                (motion_words(mo, a, f), motion_step(mo, a, f, scene.origin))
                for a, f in motion_points(mo, n_steps)[1:]
            ]
            for n, mo in motions.items()
        },
        "origin": np.asarray(scene.origin, float),
        "names": names,
        "clearance": c,
        "toward": toward,
    }
    grasped = grasped_parts(qmap, grasped)
    worlds: dict = {}
    for i, site in enumerate(qmap.sites):
        half = float(np.linalg.norm(site.contacts[0] - site.contacts[1]) / 2)
        op = half + c if opening is None else float(opening)
        if spec.stroke_m is not None and 2 * op > spec.stroke_m * (1 + 1e-9):
            out["ok"][i] = False
            out["reasons"][i] = (
                f"grasp pose: pad gap {2e3 * op:.1f} mm exceeds the stroke {1e3 * spec.stroke_m:g} mm"
            )
            continue
        key = round(op, 9)
        if key not in worlds:
            worlds[key] = _World(scene, gripper_geometry(spec, op), grasped)
        worlds[key].pairs(grasped[i])
        _check_site(worlds[key], qmap, i, out)
    ok = out["ok"]
    return CandidateFilter(
        names, ok, out["reasons"], out["dmin"], np.full(ok.shape, -1, dtype=int), c
    )


def _check_site(w: _World, qmap, i: int, out: dict) -> None:
    """Fill ``out`` for every azimuth and roll of site ``i``: the grasp pose, then each task's motion.

    The grasp pose takes every pair exactly.  Along a motion only the pairs with a fixed scene
    shape can change (the gripper and the moving parts move together); a step where their
    bound (:meth:`_World.fixed_bound`) keeps every fixed shape beyond the clearance is clear
    without asking coal, the others are asked exactly, step by step as before.
    """
    import pinocchio as pin

    c, site = out["clearance"], qmap.sites[i]
    ok, reasons = out["ok"], out["reasons"]
    R, t = candidate_grasp_poses(site, qmap.azimuths_rad, qmap.rolls_rad, out["toward"])
    n_az, n_roll = R.shape[:2]
    R, t = R.reshape(-1, 3, 3), t.reshape(-1, 3) + out["origin"]
    idx = [(j, k) for j in range(n_az) for k in range(n_roll)]
    rest = w.bounds(R, t, None, w.all_pairs)
    poses, clear = [], np.zeros(len(idx), bool)
    for n, (j, k) in enumerate(idx):
        pose = pin.SE3(R[n], t[n])
        poses.append(pose)
        d0, (g, s) = w.closest_at_rest(pose, rest[n])
        out["dmin"][i, j, k] = d0
        if d0 < c:
            ok[i, j, k] = False
            reasons[i, j, k] = (
                f"grasp pose: {g} {d0 * 1e3:.1f} mm from {s} (clearance {c * 1e3:g} mm)"
            )
        else:
            clear[n] = True
    live = np.flatnonzero(clear)
    jj, kk = np.array([idx[n][0] for n in live], int), np.array([idx[n][1] for n in live], int)
    for tk, name in enumerate(out["names"]):
        if out["scene"][name]:
            ok[i, jj, kk, tk], reasons[i, jj, kk, tk] = False, out["scene"][name]
            continue
        steps = out["steps"][name]
        # (step, live pose, fixed pair): the pair may come within the clearance there
        near = np.array([w.fixed_bound(R[live], t[live], M) < c + _BOUND_SLACK_M for _, M in steps])
        near = near.reshape(len(steps), len(live), len(w.fixed_pairs))
        for m in np.flatnonzero(near.any(axis=(0, 2))):
            n = live[m]
            for (where, M), asked in zip(steps, near[:, m], strict=True):
                if not asked.any():
                    continue
                d, (g, s) = w.closest_fixed(poses[n], M, asked)
                if d < c:
                    j, k = idx[n]
                    ok[i, j, k, tk] = False
                    reasons[i, j, k, tk] = (
                        f"{name} motion at {where}: {g} {d * 1e3:.1f} mm from {s}"
                    )
                    break


_BOUND_SLACK_M = 1e-9
"""A step is asked exactly unless its bound clears the clearance by this much (m; the bound's
own round-off is some 1e-16 m)."""


# -- reach and the recommendation ---------------------------------------------------------------


def _ranked(qmap, filt: CandidateFilter, score=None):
    """(candidate, task) index tuples of the surviving pairs, best first (score, then ratio)."""
    r = np.where(filt.ok, qmap.ratios, -np.inf)
    s = r if score is None else np.where(filt.ok, np.asarray(score, float), -np.inf)
    order = np.lexsort((-r.ravel(), -s.ravel()))
    keep = np.isfinite(s.ravel()[order])
    return [np.unravel_index(int(n), r.shape) for n in order[keep]]


@dataclass(frozen=True, eq=False)
class ReachCheck:
    """Which survivors :func:`check_reach` checks, in which order, and how.

    Attributes
    ----------
    score : array like the map's ratios, optional
        Ranks the survivors (e.g. P(success); default: the ratio).
    budget : int
        Most (candidate, task) pairs checked (>= 1).
    toward : array (3,), optional
        Direction from the robot to the plant (default: horizontal, from the base to O).
    seed : int
        Seed of the IK restarts.
    """

    score: np.ndarray | None = None
    budget: int = 8
    toward: np.ndarray | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        b = self.budget
        if isinstance(b, bool) or not isinstance(b, int | np.integer) or b < 1:
            raise ValueError(f"budget must be a whole number >= 1, got {b!r}")


def check_reach(
    scene: Scene,
    qmap,
    filt: CandidateFilter,
    robot,
    crop_position,
    motions: dict,
    check: ReachCheck | None = None,
) -> CandidateFilter:
    """Arm IK and failure-motion check (:func:`fracgrasp.robots.arm.arm_feasibility`) on the best survivors.

    Walks the surviving (candidate, task) pairs best first (by ``score``, e.g.
    P(success), else the ratio) and checks up to ``budget`` of them, stopping at the
    first feasible one; those that fail are removed with ``arm: <reason>``.  The
    others keep ``reach = -1`` (not checked).

    Parameters
    ----------
    robot : fracgrasp.robots.models.RobotModel
        Arm + gripper (:func:`fracgrasp.robots.grippers.gripper_robot`).
    crop_position : array (3,)
        O in the robot's base frame, m (the scene's axes are the base's).
    check : ReachCheck, optional
        Ranking score, budget, approach direction and seed (default ``ReachCheck()``).
    """
    import dataclasses

    import pinocchio as pin

    rc = ReachCheck() if check is None else check
    score, budget, toward, seed = rc.score, rc.budget, rc.toward, rc.seed
    pos = np.asarray(crop_position, float)
    if toward is None:
        toward = np.array([pos[0], pos[1], 0.0]) / max(np.hypot(pos[0], pos[1]), 1e-12)
    placement = pin.SE3(np.eye(3), pos + scene.origin)
    ok, reasons, reach = filt.ok.copy(), filt.reasons.copy(), filt.reach.copy()
    for n, idx in enumerate(_ranked(qmap, filt, score)):
        if n >= budget:
            break
        i, j, k, t = (int(x) for x in idx)
        site, name = qmap.sites[i], qmap.task_names[t]
        axis, angle, limit = motions[name]
        pose = candidate_grasp_pose(site, qmap.azimuths_rad[j], qmap.rolls_rad[k], toward)
        opening = float(np.linalg.norm(site.contacts[0] - site.contacts[1]) / 2)
        res = arm_feasibility(
            robot,
            pose,
            placement,
            qmap.tasks[t],
            (axis, angle, limit),
            ArmCheck(opening, seed=seed),
        )
        reach[i, j, k, t] = int(res.feasible)
        if res.feasible:
            break
        ok[i, j, k, t] = False
        reasons[i, j, k, t] = f"arm: {res.reason}"
    return dataclasses.replace(filt, ok=ok, reasons=reasons, reach=reach)


def filtered_recommendation(
    qmap, filt: CandidateFilter, score=None, bruise_limit: float | None = None
):
    """The best surviving (candidate, task): by ``score`` (e.g. P(success), same shape as the ratios) or the ratio.

    Returns a :class:`fracgrasp.Recommendation`, or None when every pair was removed.
    ``ratios_by_strategy`` holds each task's best surviving ratio.
    """

    ranked = _ranked(qmap, filt, score)
    if not ranked:
        return None
    i, j, k, t = (int(x) for x in ranked[0])
    need = float(qmap.normal_force_needed[i, j, k, t])
    site = qmap.sites[i]
    best = {
        n: float(np.max(np.where(filt.ok[..., m], qmap.ratios[..., m], -np.inf)))
        for m, n in enumerate(qmap.task_names)
    }
    return Recommendation(
        qmap.task_names[t],
        (i, j, k),
        site.part,
        site.parameter,
        float(qmap.azimuths_rad[j]),
        float(qmap.rolls_rad[k]),
        float(qmap.ratios[i, j, k, t]),
        need,
        bruise_limit,
        None if bruise_limit is None else bool(need <= bruise_limit),
        best,
    )
