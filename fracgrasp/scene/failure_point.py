"""The failure point of a scene, O (one fruit) or O₂ (the whole truss, Fig. 4): sites, tasks, motions.

The failure tasks are the crop row's strategies, every one the harvest plan scores
(:func:`fracgrasp.crop.strategies.scored_strategy_tasks`: the paper's bend, twist and eq. (9), and
with ``strategies='all'`` the pulls), following the row's ``failure_model`` (the uniform beam,
or the abscission joint at the pedicel), each solved for the section at the failure point (the
target's pedicel, or the peduncle for a truss, a uniform beam of the row's material).  Their
wrenches are turned onto the scene's axes with the weight of what moves taken off
(:func:`scene_tasks`): the moments onto the bending and twisting axes, a pull's force onto the
stem's axis (:func:`axial_axis`).  The failure motion of each task
(:func:`scene_motions`) is the rotation about that point by the bend or twist angle at failure,
and for a pull the stem's stretch along its axis (:class:`FailureMotion`).  The candidates are
the crop's stem and body sites or, for a truss, the peduncle and every fruit of it
(:func:`truss_sites`), their lever arms measured from O₂ (``r_{O2,i}`` of Fig. 4).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..crop.models import (
    CropModels,
    StrategyTask,
    TaskResult,
    failure_task,
    strategy_wrench,
)
from ..crop.parameters import CropParameters
from ..crop.strategies import scored_strategy_tasks
from ..grasping.planner import (
    AXIAL_COMPONENTS,
    MAX_BODY_ELEVATION,
    Fruit,
    GraspSite,
    MapOptions,
    QualityMap,
    quality_map,
)
from ..mechanics.stiffness import bend_angle, twist_angle
from ..robots.models import rotation_about_point
from .plant import Scene

__all__ = [
    "SceneFailure",
    "FailureMotion",
    "truss_sites",
    "scaled_truss_sites",
    "grasped_parts",
    "axial_axis",
    "scene_weight",
    "scene_tasks",
    "scene_motions",
    "motion_points",
    "motion_step",
    "motion_words",
    "failure_section",
    "scene_failure",
    "row_failure",
    "sample_tasks",
    "scene_map",
]


def _perpendicular(d: np.ndarray) -> np.ndarray:
    e = np.cross(d, [0.0, 0.0, 1.0])
    if np.linalg.norm(e) < 1e-9:
        e = np.array([1.0, 0.0, 0.0])
    return e / np.linalg.norm(e)


def truss_sites(scene: Scene, n_peduncle: int, n_body: int, azimuths_rad, max_elevation_rad=None):
    """Candidate sites of a truss scene, in the frame at O₂, each azimuth its own site.

    Sites on the peduncle at ``L / n .. L`` from O₂ (closing axis perpendicular to it,
    turned by each azimuth about it, pad reference axis along it) and on the body of
    every fruit of the truss (the target's included; :meth:`fracgrasp.Fruit.body_sites`
    turned by each azimuth about the vertical through the fruit's centre).  The lever
    arm of a contact is its distance from O₂ (``r_{O2,i}`` of Fig. 4).  Use the list
    with ``azimuths_rad=[0]`` in :func:`fracgrasp.quality_map`.

    Returns
    -------
    sites : list of GraspSite
    grasped : list of str
        Name of the scene shape each site grasps (``peduncle`` or a fruit).
    labels : list of str
        Where, in words.
    """

    if scene.peduncle_axis is None:
        raise ValueError("truss_sites needs a scene with a peduncle")
    az = np.atleast_1d(np.asarray(azimuths_rad, dtype=float))
    d, r, L = scene.peduncle_axis, scene.peduncle_radius, scene.peduncle_length
    assert r is not None and L is not None  # a scene with a peduncle has both (Scene)
    e1 = _perpendicular(d)
    e2 = np.cross(d, e1)
    sites, grasped, labels = [], [], []
    for arm in L * np.arange(1, n_peduncle + 1) / n_peduncle:
        for a in az:
            u = math.cos(a) * e1 + math.sin(a) * e2
            frame = np.column_stack([u, np.cross(d, u), d])
            contacts = np.array([[r, 0.0, 0.0], [-r, 0.0, 0.0]])
            sites.append(GraspSite("peduncle", float(arm), contacts, arm * d, frame))
            grasped.append("peduncle")
            labels.append(f"peduncle {arm * 1e3:.0f} mm from O2, azimuth {math.degrees(a):.0f} deg")
    elev = MAX_BODY_ELEVATION if max_elevation_rad is None else max_elevation_rad
    for s in scene.shapes_with(("target_fruit", "truss_fruit")):
        a_eq = s.size[0]
        c = s.size[2] if s.kind == "ellipsoid" else a_eq
        base = Fruit(
            a_eq, scene.target.stem_radius, scene.target.stem_length, body_polar=c
        ).body_sites(n_body, elev)
        for site in base:
            for a in az:
                cs, sn = math.cos(a), math.sin(a)
                rz = np.array([[cs, -sn, 0.0], [sn, cs, 0.0], [0.0, 0.0, 1.0]])
                sites.append(
                    GraspSite(
                        "body",
                        site.parameter,
                        site.contacts,
                        s.center - scene.origin,
                        rz @ site.frame,
                    )
                )
                grasped.append(s.name)
                labels.append(
                    f"{s.name}, closing axis {math.degrees(site.parameter):.0f} deg up, azimuth {math.degrees(a):.0f} deg"
                )
    return sites, grasped, labels


def scaled_truss_sites(sites, scene: Scene, scaled: Scene) -> list:
    """``sites`` of a truss map (:func:`truss_sites` of ``scene``) moved onto the fruits of ``scaled``.

    ``scaled`` is ``scene`` with its fruits resized (:func:`fracgrasp.scene.plant.scaled_fruits`,
    the fruit-size samples of :func:`fracgrasp.scene.uncertainty.crop_robust_map`).  A body site's
    contacts scale with its fruit (the spheroid's pad points ``E u / sqrt(u^T E u)`` scale with
    its semi-axes, m) and its centre follows the fruit's; peduncle sites stay.
    """

    fruits = scene.shapes_with(("target_fruit", "truss_fruit"))
    moved = {s.name: s for s in scaled.shapes_with(("target_fruit", "truss_fruit"))}
    # which fruit each body site is on: np.allclose(fruit centre, site centre, atol=1e-12) of
    # every (site, fruit) pair in one comparison (the same test, without a call per pair)
    body = [site for site in sites if site.part == "body"]
    at = np.array([f.center - scene.origin for f in fruits], dtype=float).reshape(-1, 3)
    centres = np.array([site.center for site in body], dtype=float).reshape(-1, 3)
    close = (
        np.abs(at[None, :, :] - centres[:, None, :]) <= 1e-12 + 1e-5 * np.abs(centres[:, None, :])
    ).all(axis=-1)
    out = []
    hits = iter(close)  # the rows of ``close``, one per body site, in the order of ``sites``
    for site in sites:
        if site.part != "body":
            out.append(site)
            continue
        on = [f for f, hit in zip(fruits, next(hits), strict=True) if hit]
        if len(on) != 1:
            raise ValueError(
                f"a body site at {site.center} m is on no single fruit of {scene.name!r}"
            )
        new = moved[on[0].name]
        k = new.size[0] / on[0].size[0]
        centre = new.center - scaled.origin
        out.append(GraspSite(site.part, site.parameter, site.contacts * k, centre, site.frame))
    return out


def _axes(scene: Scene, gravity: np.ndarray):
    """Bending and twisting axes at the failure point (scene axes); bending turns the way gravity helps."""
    if scene.failure_point == "pedicel":
        return np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    t = scene.peduncle_axis
    assert t is not None  # failure at the peduncle: the scene has one (Scene)
    b = _perpendicular(t)
    if float(b @ gravity) < 0:
        b = -b
    return b, t


def axial_axis(scene: Scene) -> np.ndarray:
    """The stem's axis at the failure point along which a map prescribes a pull's force row (scene axes).

    It points from the parts that come off toward the failure point, as z does in the frame of
    :class:`fracgrasp.Fruit` (the fruit below O): ``+z`` at a pedicel, ``-d`` at a peduncle
    (``d`` from O₂ along it, the truss beyond).  A pull on the fruit is ``-F`` along it, and its
    stretch moves what comes off that way.
    """
    if scene.failure_point == "pedicel":
        return np.array([0.0, 0.0, 1.0])
    assert scene.peduncle_axis is not None  # failure at the peduncle: the scene has one (Scene)
    return -np.asarray(scene.peduncle_axis, dtype=float)


def scene_weight(scene: Scene, g: float = 9.81) -> np.ndarray:
    """Weight of the fruits that move with the grasp, N (scene axes; as :meth:`Scene.gravity_moment` weighs them)."""
    W = np.zeros(3)
    for s in scene.shapes_with(scene.moving_roles()):
        if s.role in ("target_fruit", "truss_fruit"):
            a = s.size if s.kind == "ellipsoid" else (s.size[0],) * 3
            W[2] -= scene.fruit_density * 4.0 / 3.0 * math.pi * a[0] * a[1] * a[2] * g
    return W


def scene_tasks(scene: Scene, strategies: dict, components: dict | None = None) -> dict:
    """The failure tasks at the scene's failure point, the truss's weight taken off (N, N·m).

    ``strategies`` are failure wrenches ``[0, 0, -F, M_b, 0, M_t]`` in the beam's own axes
    (:class:`fracgrasp.crop.models.StrategyTask`): bending about x, twisting about the beam, a
    pull along -z.  The moments are turned onto the scene's bending axis ``b`` and beam axis
    ``t`` (x and z for the pedicel; for the peduncle ``t`` along it and ``b`` horizontal across
    it, signed so that the truss's weight helps) and the moment of the weight of the parts that
    move about the failure point, ``M_g`` (:meth:`Scene.gravity_moment`), is subtracted: the
    gripper supplies ``M_b b + M_t t - M_g`` so that the moment at O or O₂ reaches the failure
    one.  A task whose ``components`` (name -> rows; default ``'moment'``) prescribe the axial
    force has its force row too: along the stem's axis ``a`` (:func:`axial_axis`) the gripper
    supplies ``(-F - a . W) a``, the weight ``W`` of what moves (:func:`scene_weight`: a fruit
    hanging below O pulls its pedicel with its weight) taken off as its moment is.  A moment
    task keeps zero force rows (the force is left to the support, as before).
    """
    Mg = scene.gravity_moment()
    b, t = _axes(scene, Mg)
    comps = components or {}
    a, W = axial_axis(scene), scene_weight(scene)
    out = {}
    for name, w in strategies.items():
        w = np.asarray(w, dtype=float)
        force = np.zeros(3)
        if comps.get(name, "moment") == AXIAL_COMPONENTS:
            force = (w[2] - float(a @ W)) * a
        out[name] = np.concatenate([force, w[3] * b + w[5] * t - Mg])
    return out


class FailureMotion(tuple):
    """The failure motion of a task: ``(axis, angle, limit)`` of its rotation about the failure
    point, with :attr:`shift`, the stem's stretch (m, scene axes) when it pulls.

    It unpacks as the three-tuple the arm check takes (:func:`fracgrasp.robots.arm.arm_feasibility`
    follows the rotation only); the collision filter follows both (:func:`motion_step`).
    """

    shift: np.ndarray

    def __new__(cls, axis, angle: float, limit: float, shift=None):
        self = super().__new__(cls, (axis, angle, limit))
        self.shift = np.zeros(3) if shift is None else np.asarray(shift, dtype=float)
        return self

    @property
    def axis(self) -> np.ndarray:
        return self[0]

    @property
    def angle(self) -> float:
        return self[1]

    @property
    def limit(self) -> float:
        return self[2]


def _shift_of(motion) -> np.ndarray:
    return np.asarray(getattr(motion, "shift", np.zeros(3)), dtype=float)


def motion_points(motion, n_steps: int) -> list[tuple[float, float]]:
    """``n_steps + 1`` points ``(angle, fraction)`` along ``motion`` from its start: the angles of
    ``np.linspace(0, angle, n_steps + 1)`` (as the filter always took them) and the fractions of
    its shift."""
    angles = np.linspace(0.0, motion[1], n_steps + 1)
    fractions = np.linspace(0.0, 1.0, n_steps + 1)
    return [(float(a), float(f)) for a, f in zip(angles, fractions, strict=True)]


def motion_step(motion, angle: float, fraction: float, origin):
    """The rigid motion (``pinocchio.SE3``) of ``motion`` at ``angle`` (rad) of its rotation about
    ``origin`` and ``fraction`` of its shift: the rotation, then the stretch's translation (a
    motion without shift is the rotation of :func:`fracgrasp.robots.models.rotation_about_point`
    alone)."""
    M = rotation_about_point(motion[0], angle, origin)
    shift = _shift_of(motion)
    if not shift.any():
        return M
    import pinocchio as pin

    return pin.SE3(np.eye(3), float(fraction) * shift) * M


def motion_words(motion, angle: float, fraction: float) -> str:
    """Where along ``motion`` a step is, in words: ``'12 deg'``, ``'0.42 mm'`` or both."""
    shift = float(np.linalg.norm(_shift_of(motion))) * float(fraction)
    if not _shift_of(motion).any():
        return f"{math.degrees(angle):.0f} deg"
    if motion[1] == 0:
        return f"{shift * 1e3:.2f} mm"
    return f"{math.degrees(angle):.0f} deg, {shift * 1e3:.2f} mm"


def scene_motions(
    scene: Scene, strategies: dict, material, section, length: float, limits: dict
) -> dict:
    """Failure motion of each strategy (:class:`FailureMotion`): rotation about the failure point, stretch.

    The angles are the bend angle ``M_b l / (E I)`` and twist ``M_t l / (R J)`` at the
    failure moments (eq. 7-8, :func:`fracgrasp.mechanics.stiffness.bend_angle`, :func:`fracgrasp.mechanics.stiffness.twist_angle`);
    a combined task turns about ``angle_b b + angle_t t`` (its limit is that angle: eq. 9
    keeps each component within Δ and Θ).  ``limits`` has ``max_bend_angle`` and
    ``max_twist`` (rad).  A task with a pull ``F`` (``w[2] = -F``) also moves what comes off
    along the stem by its stretch ``F l / (E A)`` (A of the virtual cylinder, as
    :func:`fracgrasp.crop.detachment.strategy_loads` gives it), along ``-a`` (:func:`axial_axis`);
    a straight pull turns nothing (angle 0 about ``t``, its limit the bend's, never reached).
    """

    b, t = _axes(scene, scene.gravity_moment())
    a = axial_axis(scene)
    out = {}
    for name, w in strategies.items():
        ab = float(bend_angle(w[3], material, section, length)) if w[3] else 0.0
        at = float(twist_angle(w[5], material, section, length)) if w[5] else 0.0
        v = ab * b + at * t
        angle = float(np.linalg.norm(v))
        lim_b = limits.get("max_bend_angle") or math.inf
        lim_t = limits.get("max_twist") or math.inf
        # a combined task: eq. (9) already keeps each component within its limit
        limit = lim_b if at == 0 else lim_t if ab == 0 else angle
        shift = None
        if w[2]:
            stretch = float(w[2]) * length / (material.E * section.virtual_cylinder().area)
            shift = stretch * a  # w[2] = -F: along -a, away from the failure point
        out[name] = FailureMotion(v / angle if angle > 0 else t, angle, limit, shift)
    return out


@dataclass(frozen=True, eq=False)
class SceneFailure:
    """The failure tasks at the scene's failure point and what the planner needs from them.

    Attributes
    ----------
    params : CropParameters
        The crop row, with the stem replaced by the peduncle for a truss
        (``stem_radius`` = peduncle radius, ``stem_length`` = ``peduncle_lever``, a uniform beam:
        :func:`failure_section`).
    task : fracgrasp.crop.models.TaskResult
        Eq. (9) of the uniform beam at that section (the paper's task; on an abscission row the
        strategies' loads are the joint's, not this).
    strategies : dict
        Beam-axis wrenches of the strategies scored (:func:`fracgrasp.crop.strategies.scored_strategy_tasks`).
    tasks : dict
        Scene-axis wrenches the gripper must apply (:func:`scene_tasks`).
    motions : dict
        :func:`scene_motions`.
    components : dict
        Name -> the rows its map prescribes (``'moment'`` or ``'axial_moment'``).
    strategy_set : str
        ``'all'`` or ``'paper'`` (:data:`fracgrasp.crop.strategies.STRATEGY_SETS`).
    feasible : dict
        Name -> whether its loads fail the stem within Δ and Θ (False: a relaxed task).
    """

    params: CropParameters
    task: TaskResult
    strategies: dict
    tasks: dict
    motions: dict
    components: dict = dataclasses.field(default_factory=dict)
    strategy_set: str = "all"
    feasible: dict = dataclasses.field(default_factory=dict)

    @property
    def stem_model(self) -> str:
        """The failure section's model: ``'uniform'`` or ``'abscission'`` (the row's, at a pedicel)."""
        return self.params.failure_model


def failure_section(scene: Scene, p: CropParameters) -> CropParameters:
    """The crop row whose stem is the scene's failure section: ``p`` at a pedicel; at a peduncle
    (O₂) ``p`` with the peduncle's circle and lever as its stem, a uniform beam of the row's material
    (an abscission joint is the pedicel's, not the peduncle's)."""
    if scene.failure_point != "peduncle":
        return p
    # load_scene gives a peduncle scene both (it refuses one without)
    assert scene.peduncle_radius is not None and scene.peduncle_lever is not None
    return dataclasses.replace(
        p,
        stem_profile="circle",
        stem_radius=scene.peduncle_radius,
        stem_length=scene.peduncle_lever,
        failure_model="uniform",
    )


def scene_failure(
    scene: Scene, m: CropModels, strategies: str = "all", tasks: dict | None = None
) -> SceneFailure:
    """The failure tasks of a crop row in a scene: at O (pedicel) or O₂ (peduncle, the whole truss).

    ``m`` is the row's :class:`fracgrasp.crop.models.CropModels`: at the pedicel its eq. (9)
    task is taken as it is (not solved again).  For the peduncle the crop's material and
    motion limits are kept and the section and beam length are the peduncle's (assumption:
    the peduncle is the same tissue as the pedicel; give the crop row the peduncle's
    strength otherwise), see :func:`row_failure`.  ``strategies``: ``'all'`` (every strategy
    the harvest plan scores, with the pulls) or ``'paper'`` (bend, twist, eq. 9).  ``tasks``
    (name -> :class:`fracgrasp.crop.models.StrategyTask`), the harvest plan's scored tasks, are
    taken as they are at a pedicel (the scene then scores exactly the plan's strategies, which the
    same rule chose); None, or at a peduncle (another section), they are
    :func:`fracgrasp.crop.strategies.scored_strategy_tasks` of the section.
    """
    return row_failure(scene, m.params, m.task, strategies, tasks)


def row_failure(
    scene: Scene,
    p: CropParameters,
    task: TaskResult | None = None,
    strategies: str = "all",
    tasks: dict | None = None,
) -> SceneFailure:
    """:func:`scene_failure` of a bare crop row ``p`` (a Monte Carlo sample's scaled row).

    ``task`` is the row's eq. (9) task when already solved (used at the pedicel only); None
    solves it (:func:`fracgrasp.crop.models.failure_task`).  ``tasks``: see :func:`scene_failure`.
    """
    q = failure_section(scene, p)
    if q is not p:
        task, tasks = None, None
    task = failure_task(q) if task is None else task
    specs: dict[str, StrategyTask] = (
        scored_strategy_tasks(q, task, strategies) if tasks is None else dict(tasks)
    )
    beam = {n: s.wrench for n, s in specs.items()}
    comps = {n: s.components for n, s in specs.items()}
    tasks = scene_tasks(scene, beam, comps)
    motions = scene_motions(
        scene, beam, q.material(), q.section(), q.stem_length, q.motion_limits()
    )
    feasible = {n: s.feasible for n, s in specs.items()}
    return SceneFailure(q, task, beam, tasks, motions, comps, strategies, feasible)


def sample_tasks(scene: Scene, p: CropParameters, components: dict) -> tuple[dict, TaskResult]:
    """A Monte Carlo sample's tasks (scene axes) of the strategies ``components`` names (name -> rows).

    Each is :func:`fracgrasp.crop.models.strategy_wrench` of the sample's row ``p`` at the scene's
    failure section (:func:`failure_section`), turned as :func:`scene_tasks` turns it; a strategy
    that does not fail the sample's stem within Δ and Θ is left out.  Returns the tasks and the
    section's uniform eq. (9) task (the truss check of
    :func:`fracgrasp.scene.uncertainty.crop_sampling` reads its pure bending moment).
    """
    q = failure_section(scene, p)
    task = failure_task(q)
    beam = {}
    for name, rows in components.items():
        w = strategy_wrench(q, name, rows, task)
        if w is not None:
            beam[name] = w
    return scene_tasks(scene, beam, components), task


def scene_map(
    scene: Scene,
    failure: SceneFailure,
    friction,
    max_normal_force: float,
    n_positions: int,
    n_orientations: int,
):
    """The Q map of a scene's candidates (eq. 14) and the shape each site grasps.

    Pedicel: the crop's stem and body sites (as :func:`fracgrasp.harvest.plan.plan_harvest`)
    over ``max(2, n_orientations // 2)`` azimuths; peduncle: :func:`truss_sites` (the
    peduncle and every fruit of it, azimuths folded into the sites).  Each task prescribes the
    rows of ``failure.components`` (a pull's force row along :func:`axial_axis`: z at a pedicel,
    as the planner's ``'axial_moment'``; at a peduncle those tasks are solved in a frame turned
    so that the peduncle is its z axis, :func:`_turned_axial_map`).  Returns
    ``(qmap, grasped, labels)``.
    """

    p = failure.params
    n_az = max(2, n_orientations // 2)
    az = np.linspace(0.0, math.pi, n_az, endpoint=False)
    rolls = np.linspace(0.0, math.pi, n_orientations, endpoint=False)
    own = tuple((n, c) for n, c in failure.components.items() if c != "moment")
    opts = MapOptions(n_sides=p.n_sides, conservative_cones=p.conservative_cones)
    if scene.failure_point == "pedicel":
        n_stem = max(1, n_positions // 3)
        sites = scene.target.sites(n_stem, max(2, n_positions - n_stem))
        opts = dataclasses.replace(opts, task_components=own or None)
        qm = quality_map(sites, friction, failure.tasks, max_normal_force, az, rolls, opts)
        return qm, grasped_parts(qm, None), [f"{s.part} {s.parameter:.4g}" for s in sites]
    n_ped = max(1, n_positions // 2)
    sites, grasped, labels = truss_sites(scene, n_ped, max(2, n_positions - n_ped), az)
    if not own:
        qm = quality_map(sites, friction, failure.tasks, max_normal_force, [0.0], rolls, opts)
        return qm, grasped, labels
    qm = _turned_axial_map(sites, friction, failure, max_normal_force, rolls, opts, scene)
    return qm, grasped, labels


def _turning(a: np.ndarray) -> np.ndarray:
    """A rotation R (det +1) with ``R a = e_z`` (``a`` a unit vector)."""
    e1 = _perpendicular(a)
    R = np.array([e1, np.cross(a, e1), a])
    assert np.linalg.det(R) > 0
    return R


def _turned_axial_map(sites, friction, failure: SceneFailure, fmax, rolls, opts, scene):
    """The truss map (azimuth 0 only) with its pull tasks solved in a frame whose z is the
    peduncle's axis :func:`axial_axis` (the planner prescribes a pull's force along z), its moment
    tasks as without pulls; the two maps joined in the tasks' order, with the sites and tasks of
    the scene's frame.  Q is unchanged by turning the whole problem (contacts, pads and task)."""
    names = tuple(failure.tasks)
    axial = [n for n in names if failure.components[n] != "moment"]
    moment = [n for n in names if n not in axial]
    R = _turning(axial_axis(scene))
    turned = [GraspSite(s.part, s.parameter, s.contacts, R @ s.center, R @ s.frame) for s in sites]
    tasks_t = {
        n: np.concatenate([R @ failure.tasks[n][:3], R @ failure.tasks[n][3:]]) for n in axial
    }
    a_opts = dataclasses.replace(opts, components=AXIAL_COMPONENTS)
    parts = [(quality_map(turned, friction, tasks_t, fmax, [0.0], rolls, a_opts), axial)]
    if moment:
        tasks_m = {n: failure.tasks[n] for n in moment}
        parts.insert(0, (quality_map(sites, friction, tasks_m, fmax, [0.0], rolls, opts), moment))
    return _joined(parts, sites, names, np.array([failure.tasks[n] for n in names]), failure)


def _joined(parts, sites, names, T, failure: SceneFailure) -> QualityMap:
    """One map of the tasks ``names`` from maps of some of them over the same candidates."""
    first = parts[0][0]
    ratios = np.zeros(first.ratios.shape[:-1] + (len(names),))
    for qm, these in parts:
        for m, n in enumerate(these):
            ratios[..., names.index(n)] = qm.ratios[..., m]
    fmax = first.max_normal_force
    with np.errstate(divide="ignore", invalid="ignore"):
        need = np.where(ratios > 0, fmax / ratios, np.inf)
    comps = tuple(failure.components[n] for n in names)
    mixed = len(set(comps)) > 1
    return dataclasses.replace(
        first,
        sites=tuple(sites),
        task_names=names,
        tasks=T,
        ratios=ratios,
        Q=np.min(ratios, axis=-1),
        binding=np.argmin(ratios, axis=-1),
        normal_force_needed=need,
        method="+".join(dict.fromkeys(qm.method for qm, _ in parts)),
        components="moment" if mixed else comps[0],
        task_components=comps if mixed else None,
        options=dataclasses.replace(
            first.options,
            components="moment" if mixed else comps[0],
            task_components=tuple(zip(names, comps, strict=True)) if mixed else None,
        ),
    )


def grasped_parts(qmap, grasped=None) -> list:
    """Scene shape each site of a map grasps: ``grasped`` checked, or from the site's part.

    ``stem`` -> the target pedicel, ``body`` -> the target fruit; other parts (``peduncle``)
    name their shape.
    """
    if grasped is not None:
        if len(grasped) != len(qmap.sites):
            raise ValueError(f"grasped: expected {len(qmap.sites)} names, got {len(grasped)}")
        return list(grasped)
    part = {"stem": "target_pedicel", "body": "target_fruit"}
    return [part.get(s.part, s.part) for s in qmap.sites]
