"""The collision filter of a scene map (issue 21 §3) against its previous implementation.

A crop plan's scene part places the gripper at every candidate of the scene's Q map (24 sites x
18 azimuths x 36 rolls at full size) and along every task's failure motion, and asks coal for
the distances (:func:`fracgrasp.scene.collisions.check_candidates`).  This script runs it twice
per crop row, in the same process, on the same map:

* **baseline:** the implementation before this change, kept here verbatim: one
  ``pinocchio.computeDistances`` over every pair per grasp pose and per step of every motion,
  each pose built one at a time (:func:`fracgrasp.robots.arm.candidate_grasp_pose`), the
  distances read back into a list;
* **now:** the grasp poses of a site at once (:func:`fracgrasp.robots.arm.candidate_grasp_poses`),
  one ``computeDistances`` per grasp pose (its own index of the closest pair), and along a
  motion only the pairs with a fixed scene shape (the gripper and the moving parts move
  together), asked of coal only where a bounding sphere / capsule bound comes within the
  clearance.

It prints the CPU seconds of each (``time.process_time``), their ratio, whether every kept flag
and every reason string is the same, the largest difference of the clearance at the grasp pose,
and the load.  Full size (do not set ``FRACGRASP_QUICK``)::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_collisions.py [crop ...]
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from fracgrasp.crop.models import crop_models
from fracgrasp.crop.table import read_crop_table
from fracgrasp.robots.arm import candidate_grasp_pose
from fracgrasp.robots.grippers import gripper_geometry, load_gripper
from fracgrasp.scene.collisions import (
    CandidateFilter,
    CollisionCheck,
    check_candidates,
    exact_distance_requests,
)
from fracgrasp.scene.failure_point import (
    grasped_parts,
    motion_points,
    motion_step,
    motion_words,
    scene_failure,
    scene_map,
)
from fracgrasp.scene.plant import Scene, load_scene, scene_from_dict

# --- the baseline: fracgrasp/scene/collisions.py before this change ------------------------------

SAME_REQUESTS = [False]
"""True: the baseline's coal requests set as the new filter sets them (GJK from its default
guess, tolerance GJK_TOLERANCE).  With coal's defaults (False, the original) GJK starts from the
previous query's guess and stops at 1e-6, so the baseline's own clearances move by up to ~1e-6 m
with the order of the queries: the numbers can only agree to 1e-9 with the same requests."""


class _OldWorld:
    """Pinocchio model with two free-flyers (the gripper, the moving plant parts) and the scene's shapes."""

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
        self.s_ids = [
            gm.addGeometryObject(
                pin.GeometryObject(
                    s.name, 2 if s.role in moving else 0, s.placement(), s.geometry()
                )
            )
            for s in self.shapes
        ]
        self.gm = gm
        self.geo = geo
        self.grasped = grasped_names
        self.q = pin.neutral(m)

    def pairs(self, grasped: str) -> None:
        """Gripper shapes against every scene shape; fingers not against the part they grasp."""
        pin = self.pin
        self.gm.removeAllCollisionPairs()
        self.pair_names = []
        for gi, group, name in zip(self.g_ids, self.geo.groups, self.geo.names, strict=True):
            for si, s in zip(self.s_ids, self.shapes, strict=True):
                if group == "fingers" and s.name == grasped:
                    continue
                self.gm.addCollisionPair(pin.CollisionPair(gi, si))
                self.pair_names.append((f"{name} ({group})", s.name))
        self.gd = self.gm.createData()
        if SAME_REQUESTS[0]:  # not in the original: coal's requests as the new filter sets them
            exact_distance_requests(self.gd)

    def closest(self, grasp_pose, motion) -> tuple[float, tuple]:
        pin = self.pin
        self.q[:7] = pin.SE3ToXYZQUAT(motion * grasp_pose)
        self.q[7:] = pin.SE3ToXYZQUAT(motion)
        pin.computeDistances(self.model, self.data, self.gm, self.gd, self.q)
        d = np.array([r.min_distance for r in self.gd.distanceResults])
        k = int(np.argmin(d))
        return float(d[k]), self.pair_names[k]


def _old_scene_motion_reasons(scene: Scene, motions: dict, n_steps: int) -> dict:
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


def old_check_candidates(
    scene: Scene,
    qmap,
    gripper,
    motions: dict,
    grasped=None,
    check: CollisionCheck | None = None,
) -> CandidateFilter:
    """check_candidates before this change (every pair, every step, one pose at a time)."""
    import pinocchio as pin

    cc = CollisionCheck() if check is None else check
    toward, n_steps, opening = cc.toward, cc.n_steps, cc.opening
    spec = gripper if not isinstance(gripper, (str, Path)) else load_gripper(gripper)
    c = scene.clearance if cc.clearance is None else float(cc.clearance)
    names = tuple(qmap.task_names)
    missing = [n for n in names if n not in motions]
    if missing:
        raise ValueError(f"motions: no motion for tasks {missing}")
    shape = qmap.Q.shape
    out = {
        "ok": np.ones(shape + (len(names),), bool),
        "reasons": np.full(shape + (len(names),), "", dtype=object),
        "dmin": np.full(shape, np.inf),
        "scene": _old_scene_motion_reasons(scene, motions, n_steps),
        "steps": {  # (where, in words; the motion there): a rotation, and a pull's stretch
            n: [
                (motion_words(mo, a, f), motion_step(mo, a, f, scene.origin))
                for a, f in motion_points(mo, n_steps)[1:]
            ]
            for n, mo in motions.items()
        },
        "shift": pin.SE3(np.eye(3), np.asarray(scene.origin, float)),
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
            worlds[key] = _OldWorld(scene, gripper_geometry(spec, op), grasped)
        worlds[key].pairs(grasped[i])
        _old_check_site(worlds[key], qmap, i, out)
    ok = out["ok"]
    return CandidateFilter(
        names, ok, out["reasons"], out["dmin"], np.full(ok.shape, -1, dtype=int), c
    )


def _old_check_site(w: _OldWorld, qmap, i: int, out: dict) -> None:
    """Fill ``out`` for every azimuth and roll of site ``i``: the grasp pose, then each task's motion."""
    import pinocchio as pin

    c, site = out["clearance"], qmap.sites[i]
    ok, reasons = out["ok"], out["reasons"]
    for j, az in enumerate(qmap.azimuths_rad):
        for k, roll in enumerate(qmap.rolls_rad):
            pose = out["shift"] * candidate_grasp_pose(site, az, roll, out["toward"])
            d0, (g, s) = w.closest(pose, pin.SE3.Identity())
            out["dmin"][i, j, k] = d0
            if d0 < c:
                ok[i, j, k] = False
                reasons[i, j, k] = (
                    f"grasp pose: {g} {d0 * 1e3:.1f} mm from {s} (clearance {c * 1e3:g} mm)"
                )
                continue
            for t, name in enumerate(out["names"]):
                if out["scene"][name]:
                    ok[i, j, k, t], reasons[i, j, k, t] = False, out["scene"][name]
                    continue
                for a, M in out["steps"][name]:
                    d, (g, s) = w.closest(pose, M)
                    if d < c:
                        ok[i, j, k, t] = False
                        reasons[i, j, k, t] = f"{name} motion at {a}: {g} {d * 1e3:.1f} mm from {s}"
                        break


# --- the comparison ------------------------------------------------------------------------------


def _inputs(p, m):
    """The scene, map, motions and check of a row, as the crop plan builds them."""
    target = m.fruit
    plant = (
        load_scene(p.scene, target) if p.scene else scene_from_dict({"name": "isolated"}, target)
    )
    failure = scene_failure(plant, m)
    qm, grasped, _ = scene_map(
        plant, failure, m.friction.model, m.finger_force_limit, p.map_positions, p.map_orientations
    )
    pos = np.asarray(p.crop_position, float)
    toward = np.array([pos[0], pos[1], 0.0]) / max(float(np.hypot(pos[0], pos[1])), 1e-12)
    return plant, qm, m.gripper, failure.motions, grasped, CollisionCheck(toward=tuple(toward))


def _diff(a, b) -> float:
    """Largest difference of two clearance arrays (inf where one is finite and the other not)."""
    fa, fb = np.isfinite(a), np.isfinite(b)
    if not np.array_equal(fa, fb):
        return math.inf
    return float(np.max(np.abs(a[fa] - b[fa]), initial=0.0))


def compare(name: str) -> dict:
    """Both filters of row ``name``: CPU seconds, and how far apart their answers are."""
    rows = {r.name: r for r in read_crop_table()}
    p = rows[name].validate()
    args = _inputs(p, crop_models(p))
    t0 = time.process_time()
    new = check_candidates(*args)
    t1 = time.process_time()
    SAME_REQUESTS[0] = False
    old = old_check_candidates(*args)
    t2 = time.process_time()
    SAME_REQUESTS[0] = True
    same_req = old_check_candidates(*args)
    out = {"old": t2 - t1, "new": t1 - t0, "pairs": int(old.ok.size), "kept": int(old.ok.sum())}
    for label, ref in (("", old), ("_req", same_req)):
        out[f"flags{label}"] = int((ref.ok != new.ok).sum())
        out[f"reasons{label}"] = int((ref.reasons != new.reasons).sum())
        out[f"dmin{label}"] = _diff(ref.clearance_at_grasp, new.clearance_at_grasp)
    return out


def main(argv: list[str]) -> int:
    names = argv or [r.name for r in read_crop_table()]
    print(f"load at start {os.getloadavg()}  (CPU s, one process, full size)")
    print(
        f"{'crop':22s} {'old s':>6s} {'new s':>6s} {'ratio':>6s} {'pairs':>6s} {'kept':>6s} "
        f"{'flags, reasons differ':>21s} {'clearance diff m':>16s} {'(same requests)':>26s}  load"
    )
    worst, worst_req, differ = 0.0, 0.0, 0
    for name in names:
        r = compare(name)
        worst, worst_req = max(worst, r["dmin"]), max(worst_req, r["dmin_req"])
        differ += r["flags"] + r["reasons"] + r["flags_req"] + r["reasons_req"]
        print(
            f"{name:22s} {r['old']:6.2f} {r['new']:6.2f} {r['old'] / r['new']:6.1f} {r['pairs']:6d} "
            f"{r['kept']:6d} {r['flags']:10d} {r['reasons']:10d} {r['dmin']:16.1e} "
            f"{r['flags_req']:6d} {r['reasons_req']:6d} {r['dmin_req']:12.1e}  "
            f"{os.getloadavg()[0]:.2f}",
            flush=True,
        )
    print(
        f"flags or reasons that differ: {differ}; largest clearance difference {worst:.1e} m "
        f"against the original, {worst_req:.1e} m with the same coal requests (goal <= 1e-9); "
        f"load at end {os.getloadavg()}"
    )
    return 0 if differ == 0 and worst_req <= 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
