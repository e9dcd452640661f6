"""An independent physics engine checks the planner: MuJoCo against eq. (15) (issue 9).

Every physical claim of fracgrasp is otherwise checked only against its own contact model.
This module turns a :class:`fracgrasp.Grasp` and an object shape into a MuJoCo model, lets
the fingertips squeeze, ramps an external wrench at the failure point O and reports where
MuJoCo's contacts let go.  Import it as ``fracgrasp.physics.simulation`` (it imports ``mujoco``, so
``fracgrasp/__init__.py`` does not re-export it).

The model (:func:`grasp_mjcf`)
------------------------------
* **Object**: the shape (:data:`SHAPE_KINDS` dicts, or a planner :class:`~fracgrasp.Beam` /
  :class:`~fracgrasp.Fruit`), its body frame at O with the centre of mass at O, so
  ``xfrc_applied`` (which MuJoCo applies at the centre of mass) is a wrench at O.  The joint
  follows ``components``: a free joint for ``'all'``; a ball joint at O for ``'moment'`` (the
  support reacts the force, as the clamp or the plant does); three slides for ``'force'``.
* **Fingertips**: one sphere per contact, radius :data:`FINGER_RADIUS_FRACTION` of the
  shape's smallest dimension, touching the surface at the contact point, on its own slide
  joint along the contact normal, driven by a ``motor`` whose force *is* the contact's normal
  force (the slide carries the tangential reaction to the world, the hand).  Contacts are
  explicit ``<pair>`` elements, one per fingertip and object geom (default collisions are
  off), with the contact's friction: ``condim=3`` for hard point contacts, ``condim=4`` with
  the torsional coefficient for a soft finger (:attr:`fracgrasp.Contact.torsion`).

Settings, and why (each is a named constant below)
--------------------------------------------------
* ``cone="elliptic"``: MuJoCo's elliptic cone is the exact Coulomb cone
  ``||f_t|| <= mu f_n`` that :func:`fracgrasp.socp_max_wrench` uses; the pyramidal cone would
  be another linearisation, not an independent check.
* ``noslip_iterations`` (:data:`NOSLIP_ITERATIONS`): MuJoCo's soft constraints let a loaded
  frictional contact creep (a velocity proportional to the friction force).  That creep made
  a first version read "slip" at 37 % of the load; the no-slip post-solver removes it, so a
  held object stays at rest to 1e-13 m/s and the onset of slip is sharp.
* Small ``timestep`` (:data:`TIMESTEP`), stiff ``solref``/``solimp`` (:data:`SOLREF`,
  :data:`SOLIMP`) and heavy bodies (:data:`BODY_MASS`): the contact penetration at 10 N is
  then about 2e-7 m, so the lever arms of the contacts differ from the grasp's by less than
  1e-4 relative.  The masses are fictitious: nothing moves before slip, and gravity is off
  (the analytic model of eq. (15) has none).
* ``impratio`` (:data:`IMPRATIO`): frictional dimensions stiffer than the normal one, as
  MuJoCo recommends for elliptic cones.  The ramp raises it to :data:`RAMP_IMPRATIO`.  With 100,
  a grasp with a redundant, lightly loaded contact crept: case 173 of the study (four tips on a
  cylinder, commanded normal forces 9.3, 16.7, 0.34, 7.9 N) had MuJoCo's friction at the 0.34 N
  tip saturated (``|f_t| = mu f_n``) from 70 % of the load, with the object drifting at
  1e-6-4e-5 m/s (the tips following it along their slides, the other contacts sticking), though
  an exact-cone distribution with those normal forces holds with 5.7 % margin at 90 % of the
  load; the creep crossed the 0.2 speed threshold (1e-5 m/s) at 89 % and the study read an 11 % early slip.
  Neither more solver or no-slip iterations nor tighter tolerances changed it; stiffer friction
  impedance did (first creep above the 0.2 speed threshold (1e-5 m/s) at 68 %, 89 %, 99 % of the load for
  impratio 10, 100, 1000).  10000 overshoots: six grasps (five boxes) then let go 2-21 % early.

The ramp (:func:`simulate_max_wrench`)
--------------------------------------
MuJoCo cannot search over squeezes the way the optimisation of eq. (15) does; the hand
commands one.  The simulation therefore realises the planner's squeeze: the normal forces
``f_n*`` of the optimum of a dense conservative pyramid LP (:data:`REFERENCE_SIDES` sides,
within 0.12 % of the exact cones), at the value ``s_ref``.  The external wrench ``-s d`` is
ramped from :data:`START_FRACTION` ``s_ref`` with the normal forces ``(s / s_ref) f_n*`` (the
optimum scaled, which is admissible at every ``s``), and beyond ``s_ref`` with the normal
forces held at ``f_n*`` up to :data:`RAMP_END` ``s_ref``.  No admissible forces with normal
forces at most ``f_n*`` hold more than the exact-cone optimum, so MuJoCo must let go between
the LP value and the SOCP value if its contact mechanics agree with the model; an earlier
slip means the model claims friction the engine does not grant, and a later one (or
``no_slip``) that the engine grants more.

What it costs, and where that went (issue 21): a run is ~1,000 MuJoCo steps (~6-15 µs each).  The
squeeze ends as soon as a probe finds the object at rest (up to :data:`SETTLE_STEPS`); the load
climbs in :data:`COARSE_INCREMENT` steps outside :data:`FINE_BAND`, where every value the bracket
admits lies, and in :data:`FINE_INCREMENT` steps inside it; the slip load is bisected to
:data:`ONSET_TOL` (not 1.2e-6: 12 probes a bar), each probe ending as soon as the object has moved
past the larger bar (:data:`CHECK_STEPS`), and the second bar's bisection starts from what the
first one's probes saw; the ensemble's members run a copy of the compiled model with the
fingertips moved, not a model compiled again.  Before, a run was ~2,500 steps, with Python's bookkeeping per step costing half
as much again (``benchmarks/bench_physics.py`` has both and their ratio).  A second pass cut the
Python around the steps without changing a bit of any answer: the held probes' contact forces are
read at their end instead of kept as MjData copies (a copy is ~0.5 ms, 60 steps' worth), the
displacement takes one square root per probe chunk, and the workers are forked from a fork server
that imported the package once (``compare_before`` in the benchmark).

How slip is read, and why it cannot flip on round-off (issue 17)
-----------------------------------------------------------------
A first version read slip as the object's speed at O above 1e-5 m/s.  On another CPU one grasp
(a tip at 99.98 % of its cone from the first load) crept at 1e-6 m/s instead of 1.6e-4, passed
the settle probe, and its creep crossed the threshold at 37 % of the load: an ``ok`` 64 % off,
whose value followed the threshold (-79 % at 3e-6 m/s, -49 % at 1e-4).  Now:

* **Slip is displacement at the loaded tips** (:meth:`_Run.moved`): how far the object's
  material point at each tip commanded a normal force moves, over one increment or one probe,
  as a fraction of ``L`` (:data:`SLIP_DISPLACEMENT`); a soft finger adds its turn about the
  normal.  A turn that no contact resists (about the line through two point contacts) is no
  slip: read at O, it made 2-contact grasps spread 2-27 % under a 1e-9 m move.
* **Two bars, extrapolated** (:data:`SHARPNESS_FACTOR`): the slip load is found with the bar
  and with ten times it (to :data:`ONSET_TOL`) and extrapolated to a bar of zero; a reading that moves by more than
  :data:`SHARPNESS_TOL` between the two is ``'creeping'``.
* **The bracket** (:data:`BRACKET_TOL`): an ``ok`` lies between the grasp's inscribed-pyramid LP
  and the exact-cone SOCP, else ``'outside_bracket'``.
* **The ensemble** (``ensemble=k``): ``k`` reruns with the contacts (the fingertips' bodies) moved
  by :data:`ENSEMBLE_SHIFT`; an ``ok`` needs all to agree in status and within
  :data:`ENSEMBLE_TOL`, else ``'unstable'``.
* A squeeze that never settles is ``'unsettled'``, or ``'sliding_at_rest'`` when a tip of the
  still-moving object works at its cone's edge (:data:`EDGE_USAGE`).

Where the squeeze does not settle: the second start squeeze
-----------------------------------------------------------
The ramp starts from the most interior internal force (every pyramid coefficient at least
``t``, ``t`` maximal), which loads every tip.  On a cylinder a third or fourth tip then pushes
across the antipodal pair, whose friction must balance it, and the squeeze may never come to rest
(contacts making and breaking, or a creep).  The ramp then starts again on a fresh MjData from
:func:`margin_squeeze` (the squeeze of largest total normal force inside ``1 - SQUEEZE_MARGIN`` of
every cone), which may leave such a tip unloaded.  Tried and rejected in 0.2 (on the study as it
was then): 4000 more settle steps (faster motion, not rest); pre-loading the tips before any
external load (none settled); a squeeze loading every tip inside 50 % or 80 % of the cones (wrong,
early slip loads).  A grasp whose load can be carried only by one tip at the edge of its cone,
with no internal force that loads that tip with margin, creeps from either squeeze: it is
``'sliding_at_rest'`` or ``'unstable'``, never a number.
"""

from __future__ import annotations

import atexit
import copy
import math
import multiprocessing
import signal
from dataclasses import dataclass, field, replace
from typing import Any

import mujoco
import numpy as np
from scipy.optimize import linprog

from ..core.config import perturbed
from ..grasping.conic import socp_max_wrench
from ..grasping.grasp import Grasp, grasp_matrix
from ..grasping.quality import force_program, max_wrench
from ..grasping.robust_map import scaled_friction
from ..grasping.wrench_space import components_rows, wrench_scaling
from .mjcf import (  # noqa: F401  (the model builder, for callers of fracgrasp.physics.simulation)
    BODY_MASS,
    IMPRATIO,
    TIMESTEP,
    GraspModel,
    build_grasp_model,
    grasp_mjcf,
    mujoco_tangent_angles,
    shape_geoms,
)

__all__ = [
    "HOLD_STEPS",
    "PROBE_STEPS",
    "RAMP_END",
    "RAMP_IMPRATIO",
    "COARSE_INCREMENT",
    "FINE_BAND",
    "FINE_INCREMENT",
    "CHECK_STEPS",
    "ONSET_TOL",
    "REFERENCE_SIDES",
    "BRACKET_TOL",
    "EDGE_USAGE",
    "ENSEMBLE_SHIFT",
    "ENSEMBLE_TOL",
    "SETTLE_STEPS",
    "SHARPNESS_FACTOR",
    "SHARPNESS_TOL",
    "SLIP_DISPLACEMENT",
    "SQUEEZE_MARGIN",
    "START_FRACTION",
    "SimulatedWrench",
    "combine_ensemble",
    "cone_usage",
    "margin_squeeze",
    "moved_tips_model",
    "ramp_loads",
    "SimulationRun",
    "simulate_max_wrench",
    "tip_forces",
    "worker_pool",
    "WORKER_PRELOAD",
]

REFERENCE_SIDES: int = 64
"""Sides of the dense conservative pyramid whose optimum gives the commanded squeeze ``f_n*`` and
the ramp's scale ``s_ref`` (within ``1 - cos(pi / 64) = 0.12 %`` of the exact cones)."""

START_FRACTION: float = 0.05
"""Load (fraction of ``s_ref``) at which the squeeze starts; the object must settle there."""

RAMP_END: float = 1.5
"""End of the ramp (fraction of ``s_ref``): an object still held there is ``no_slip``."""

RAMP_IMPRATIO: float = 1000.0
"""MuJoCo ``impratio`` during the ramp (the model's :data:`IMPRATIO` elsewhere): stiff enough that a
sticking but redundant grasp does not creep past the 0.2 speed threshold (1e-5 m/s) (see the module docstring)."""

FINE_INCREMENT: float = 0.005
"""Load increment (fraction of ``s_ref``) of the ramp inside :data:`FINE_BAND` (0.5 %)."""

COARSE_INCREMENT: float = 0.02
"""Load increment of the ramp outside :data:`FINE_BAND` (about 2 %; the band's edges are knots).  A
held object moves ~1e-11 to 1e-7 ``L`` over a 0.5 % increment, linearly in its size, so four times
it stays below :data:`SLIP_DISPLACEMENT`; a slip there is found as well, from a wider bracket."""

FINE_BAND: tuple = (0.9, 1.1)
"""Loads (fractions of ``s_ref``) ramped in :data:`FINE_INCREMENT` steps: every ``ok`` value lies in
``[LP (1 - tol), SOCP (1 + tol)]``, and both ends lie within a few per cent of ``s_ref``."""

HOLD_STEPS: int = 5
"""Time steps per coarse increment."""

SETTLE_STEPS: int = 400
"""Time steps allowed for the squeeze to settle at :data:`START_FRACTION` (0.2 s): its first half
brings squeeze and load in, then probes of :data:`PROBE_STEPS` follow until one finds the object at
rest (the last one ends :data:`PROBE_STEPS` after the budget)."""

PROBE_STEPS: int = 40
"""Time steps of each probe (a held object is at rest within a few steps)."""

ONSET_TOL: float = 1e-5
"""Width (fraction of ``s_ref``) to which the load where a probe's displacement crosses a bar is
bisected: its midpoint is within 5e-6 of the crossing (the larger bar's, whose reading enters the
onset divided by ``SHARPNESS_FACTOR - 1``, to that factor times it), a hundredth of the study's median
``|sim / SOCP - 1|`` (~3e-4) and far inside :data:`BRACKET_TOL` and :data:`ENSEMBLE_TOL` (0.3 took
12 bisections, to 0.5 % / 2^12 = 1.2e-6).  A secant (Illinois) took as many probes or more: a
probe's displacement is flat and uneven below the onset and grows by 10^3-10^4 within 0.5 % above
it."""

CHECK_STEPS: int = 10
"""Steps between checks of a probe that may end early: once the object has moved past the larger
bar the probe's verdict for both bars is known, and the rest of it is not run."""

SQUEEZE_MARGIN: float = 0.5
"""Friction margin of the fallback start squeeze (:func:`margin_squeeze`): the internal force of
largest total normal force with every contact inside ``1 - SQUEEZE_MARGIN`` of its cone.  The
three study cases it rescues give the same value for margins 0.3-0.9 (to 1e-5 relative)."""

SLIP_DISPLACEMENT: float = 1e-6
"""Displacement of the object, as a fraction of its smallest dimension ``L``, over one coarse
increment (:data:`HOLD_STEPS`) or one probe (:data:`PROBE_STEPS`) above which it has moved:
``|dx| + |dtheta| L > SLIP_DISPLACEMENT L``.  A held object moves 1e-11 to 1e-7 ``L`` per increment
(its elastic response to the load step); a slipping one accelerates, 1e-6 to 1e-3 ``L`` within one
or two increments.  The value read does not depend on where between the two this bar sits: that is
checked on every run (:data:`SHARPNESS_FACTOR`)."""

SHARPNESS_FACTOR: float = 10.0
"""The slip load is found twice, with :data:`SLIP_DISPLACEMENT` and with ten times it.  Once the
excess load ``s - s*`` accelerates the object, a probe from rest slides ``~ (s - s*) t^2 / 2m``
past the tips, so the load read grows linearly with the bar; the two readings are extrapolated to
a bar of zero, the onset ``s*``, which is the value reported (the correction is 0-0.5 % in the
agreement study)."""

SHARPNESS_TOL: float = 0.1
"""Largest relative change of the slip load between the two bars of :data:`SHARPNESS_FACTOR`;
beyond it the object creeps rather than lets go (status ``'creeping'``).  In the 200-case study
the accelerating slips change by 0-4.4 %, the creeps by 38 % and more."""

EDGE_USAGE: float = 0.99
"""Cone usage (MuJoCo's contact force against its own elliptic cone, 1 at the edge) at or above
which a tip slides.  A tip at the edge when the squeeze has just settled, at 5 % of the reference
load, makes the run ``'sliding_at_rest'``: its slip load would be read off a creep."""

BRACKET_TOL: float = 5e-3
"""Stated tolerance of the bracket ``LP (1 - tol) <= simulated <= SOCP (1 + tol)``: the lever arms
move with the contact penetration (~2e-7 m at 10 N on lengths >= 1 cm: 2e-5), the slip bar
(~1e-4 of the load), and the 64-sided commanded squeeze against the exact cone and the grasp's own
inscribed pyramid (0.12 %).  A value outside it is ``'outside_bracket'``."""

ENSEMBLE_SHIFT: float = 1e-9
"""Standard deviation of the contact-position shifts of each ensemble member, m."""

ENSEMBLE_TOL: float = 0.01
"""Largest relative spread of an ensemble's values for an ``'ok'``; beyond it ``'unstable'``."""

_STATUSES = (
    "ok", "unsettled", "no_slip", "sliding_at_rest", "creeping", "outside_bracket", "unstable",
)  # fmt: skip
_SQUEEZES = ("interior", "margin")


@dataclass(frozen=True, eq=False)
class SimulatedWrench:
    """What MuJoCo says about eq. (15) along one direction.

    Attributes
    ----------
    value : float
        Load ``s`` at which the object slips, in the norm of :func:`fracgrasp.max_wrench`
        (``||[f; m / L]||`` over the prescribed rows); NaN unless ``status == 'ok'``.
    status : str
        ``'ok'``; ``'unsettled'`` (the squeeze never came to rest: no number); ``'no_slip'``
        (held to :data:`RAMP_END` ``s_ref``); ``'sliding_at_rest'`` (a tip at its cone's edge
        as soon as the squeeze settled, :data:`EDGE_USAGE`); ``'creeping'`` (the slip load follows
        the detection bar, :data:`SHARPNESS_FACTOR`); ``'outside_bracket'`` (the slip load leaves
        ``[LP, SOCP]`` by more than :data:`BRACKET_TOL`); ``'unstable'`` (the members of a
        perturbation ensemble disagree in status or by more than :data:`ENSEMBLE_TOL`).  Only
        ``'ok'`` carries a number; every other status says why in ``reason``.
    reason : str
    slip_time : float
        Simulated time at which the slipping load was applied, s (NaN without slip).
    forces_local : ndarray (n_c, 3) or None
        MuJoCo's contact forces on the object at the last held load, in the grasp's contact
        frames ``[f_t, f_b, f_n]``, N.
    torsion : ndarray (n_c,) or None
        Torsional moments about the contact normals at that load, N·m (0 for condim 3).
    reference : float
        ``s_ref``, the dense-pyramid LP value that scales the ramp.
    commanded_normal_forces : ndarray (n_c,)
        The squeeze ``f_n*`` held beyond ``s_ref``, N.
    components : str
    torque_scale : float
    """

    value: float
    status: str
    reason: str
    slip_time: float
    forces_local: np.ndarray | None = field(repr=False)
    torsion: np.ndarray | None = field(repr=False)
    reference: float
    commanded_normal_forces: np.ndarray = field(repr=False)
    components: str
    torque_scale: float
    squeeze: str = "interior"
    """Start squeeze the ramp used: ``'interior'`` (the most interior internal force) or
    ``'margin'`` (:func:`margin_squeeze`, tried when the first never settles)."""
    cone_usage: np.ndarray | None = field(default=None, repr=False)
    """Each tip's cone usage (:func:`cone_usage`) at the last held load (at the settled start for
    ``'sliding_at_rest'``); None when nothing held."""
    bracket: tuple = (math.nan, math.nan)
    """``(LP, SOCP)``: the grasp's inscribed-pyramid LP and the exact-cone SOCP along the same
    direction, the values an agreeing engine must lie between (:data:`BRACKET_TOL`)."""
    candidate: float = math.nan
    """The slip load the ramp read, whatever the status (NaN without one): for a ``'creeping'``,
    ``'outside_bracket'`` or ``'unstable'`` run, the number that is *not* to be trusted."""
    ensemble: tuple = ()
    """``(status, candidate)`` of each perturbation-ensemble member (empty without an ensemble)."""
    spread: float = math.nan
    """Largest ``|member / nominal - 1|`` of the ensemble's slip loads (NaN without an ensemble or
    without numbers)."""

    def __post_init__(self) -> None:
        if self.squeeze not in _SQUEEZES:
            raise ValueError(f"squeeze must be one of {_SQUEEZES}, got {self.squeeze!r}")
        if self.status not in _STATUSES:
            raise ValueError(f"status must be one of {_STATUSES}, got {self.status!r}")
        ok = self.status == "ok"
        if ok != math.isfinite(self.value):
            raise ValueError(
                f"value must be finite exactly when status is 'ok', got {self.value!r} with "
                f"status {self.status!r}"
            )


# -- the ramp --------------------------------------------------------------------------------------
def _unit_direction(direction, rows, torque_scale) -> np.ndarray:
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.shape != (6,) or not np.all(np.isfinite(d)):
        raise ValueError(f"direction must be a finite 6-vector [f; m], got {direction!r}")
    metric = wrench_scaling(torque_scale, rows)
    norm = float(np.linalg.norm(d[list(rows)] * metric))
    if norm == 0:
        raise ValueError(f"direction has no component in the prescribed rows {rows}: {direction!r}")
    out = np.zeros(6)
    out[list(rows)] = d[list(rows)] / norm
    return out


def _check_span(grasp: Grasp, d_hat: np.ndarray, rows) -> None:
    G = grasp_matrix(grasp)[list(rows)]
    target = d_hat[list(rows)]
    coef, *_ = np.linalg.lstsq(G, target, rcond=None)
    resid = float(np.linalg.norm(G @ coef - target))
    if resid > 1e-7 * float(np.linalg.norm(target)):
        raise ValueError(
            f"direction lies outside the span of the grasp's contact wrenches (residual "
            f"{resid:.3g} of 1): no contact forces produce it, e.g. a torque about the line "
            "through two fingers"
        )


def _reference(grasp: Grasp, d_hat, components, torque_scale):
    if grasp.max_normal_force is None and grasp.max_total_normal_force is None:
        raise ValueError(
            "grasp.max_normal_force must be set: without a normal-force limit the maximal "
            "wrench is unbounded and there is no squeeze to command"
        )
    dense = grasp.with_limits(n_sides=REFERENCE_SIDES, conservative_cones=True)
    prog = force_program(dense)
    ref = max_wrench(dense, d_hat, components, torque_scale, program=prog)
    if ref.status != "ok":
        raise ValueError(
            f"direction: the grasp can apply nothing along it ({ref.status}: {ref.reason})"
        )
    return ref, _squeeze(prog, components_rows(components))


def _squeeze(prog, rows) -> np.ndarray:
    """Normal forces of the most interior internal force (``W alpha = 0`` on ``rows``, every
    ``alpha_k >= t``, ``t`` maximal, within the limits): the squeeze the ramp starts from, so that
    the forces stay strictly inside the cones until the load reaches ``s_ref`` (zeros for a grasp
    without such a squeeze, i.e. not force closure).

    Solved as ``alpha = t 1 + beta``, ``beta >= 0``: the same program without one row per
    generator (a soft finger's dense pyramid has ~4,000 generators, and those rows made each
    solve take seconds).  Where the most interior force is not unique, the solver picks one."""
    m = prog.W.shape[1]
    c = np.zeros(m + 1)
    c[-1] = -1.0
    w = prog.W[list(rows)]
    a_ub = np.hstack([prog.A_ub, prog.A_ub.sum(axis=1, keepdims=True)])
    a_eq = np.hstack([w, w.sum(axis=1, keepdims=True)])
    res = linprog(
        c, A_ub=a_ub, b_ub=prog.b_ub, A_eq=a_eq, b_eq=np.zeros(len(rows)),
        bounds=[(0, None)] * (m + 1), method="highs",
    )  # fmt: skip
    if res.status != 0 or res.x[-1] <= 0:
        return np.zeros(prog.normal.shape[0])
    return prog.normal @ (res.x[:m] + res.x[-1])


def margin_squeeze(grasp: Grasp, components: str = "all") -> np.ndarray:
    """Normal forces (N) of the internal force (``G f = 0`` on the prescribed rows) of largest total
    normal force, within the limits, with every contact inside ``1 - SQUEEZE_MARGIN`` of its friction
    cone (a dense conservative pyramid of the scaled friction); zeros when only ``f = 0`` is.

    The ramp's second start squeeze.  The first (the most interior force in pyramid coefficients)
    loads every tip, so a tip pushing across a cylinder can need 95 % of the other cones; this one
    may leave such a tip unloaded and squeezes with the contacts that hold with margin.

    Examples
    --------
    Two antipodal fingertips hold any squeeze without friction: both at their limit.

    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> margin_squeeze(antipodal_grasp(0.01, 0.5, max_normal_force=10.0)).round(9).tolist()
    [10.0, 10.0]
    """

    shrunk = grasp.with_limits(
        n_sides=REFERENCE_SIDES, conservative_cones=True,
        contacts=tuple(
            type(c)(c.position, c.normal, c.tangent, scaled_friction(c.friction, 1 - SQUEEZE_MARGIN), c.torsion)
            for c in grasp.contacts
        ),
    )  # fmt: skip
    prog, rows = force_program(shrunk), list(components_rows(components))
    res = linprog(
        -prog.normal.sum(axis=0), A_ub=prog.A_ub, b_ub=prog.b_ub, A_eq=prog.W[rows],
        b_eq=np.zeros(len(rows)), bounds=[(0, None)] * prog.W.shape[1], method="highs",
    )  # fmt: skip
    return prog.normal @ res.x if res.status == 0 else np.zeros(grasp.n_contacts)


class _Run:
    """One MjData driven along the ramp: squeeze ``lam f_n*`` and external wrench ``-s d``."""

    def __init__(self, gm: GraspModel, d_hat, s_ref, fn_star, fn_squeeze):
        self.gm, self.m = gm, gm.model
        self.fb = fn_squeeze
        self.d = mujoco.MjData(self.m)
        self.body = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, "object")
        self.d_hat, self.s_ref, self.fn = d_hat, s_ref, fn_star
        self.spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self.n_state = mujoco.mj_stateSize(self.m, self.spec)
        # views into MjData's buffers (they never move): the object's pose, read after each step
        self.xpos, self.xmat = self.d.xpos[self.body], self.d.xmat[self.body]
        self.points: dict = {}  # loaded tips -> their material points and soft-finger normals
        # ``(tip_forces, cone_usage)`` read at the end of the probes that held, by load, from
        # ``rest_from`` (:func:`_probe`): the ramp takes the held onset's contact forces from
        # there, instead of running that probe again (read at once: a copy of the MjData to read
        # later cost ~0.5 ms, the reading ~20 us)
        self.rest: dict = {}
        self.rest_from: np.ndarray | None = None

    def apply(self, s: float) -> None:
        lam = min(s / self.s_ref, 1.0)
        self.d.ctrl[:] = perturbed((1.0 - lam) * self.fb + lam * self.fn)
        self.d.xfrc_applied[self.body] = -perturbed(s * self.d_hat)

    def squeeze_in(self, s: float, n: int) -> None:
        """Bring squeeze and load from zero to their values at ``s`` over ``n`` steps (a step of
        force would knock a lightly squeezed object loose); they then stay there."""
        n = max(int(n), 1)
        self.apply(s)
        fracs = np.arange(1, n + 1) / n  # k / n, as floats
        ctrls = np.outer(fracs, self.d.ctrl)  # row k - 1: frac_k times the end values
        xfrcs = np.outer(fracs, self.d.xfrc_applied[self.body])
        m, d, step = self.m, self.d, mujoco.mj_step
        ctrl, xfrc = d.ctrl, d.xfrc_applied[self.body]  # views into MjData's buffers
        for k in range(n):
            ctrl[:] = ctrls[k]
            xfrc[:] = xfrcs[k]
            step(m, d)

    def _loaded_points(self) -> tuple[np.ndarray, np.ndarray | None]:
        """The grasp positions of the tips commanded a normal force, and their normals where the
        finger is soft (zeros for a point contact; None without a soft finger), computed once per
        set of loaded tips."""
        n_c = self.gm.grasp.n_contacts
        loaded = self.d.ctrl[:n_c] > 1e-9 * max(float(self.d.ctrl.max()), 0.0)
        key = loaded.tobytes()
        if key not in self.points:
            contacts = [c for c, on in zip(self.gm.grasp.contacts, loaded, strict=True) if on]
            pts = np.array([c.position for c in contacts]).reshape(-1, 3)
            soft = np.array([c.normal * (c.torsion > 0) for c in contacts]).reshape(-1, 3)
            self.points[key] = (pts, soft if soft.any() else None)
        return self.points[key]

    def moved(self, n: int, stop: float = math.inf) -> float:
        """Advance ``n`` steps; the largest displacement of the object at its loaded tips, as a
        fraction of its smallest dimension ``L``: how far the object's material point at each tip
        commanded a normal force moves (sliding past the tip, or pushing it back along its slide),
        plus, at a soft finger, the turn about its normal (rad, the torsional slip).
        A motion that no contact resists, such as a turn about the line through two point contacts,
        moves no such point and is not a slip.  The largest over the steps: a slip can ring.
        With a finite ``stop`` the steps end at the first check (every :data:`CHECK_STEPS`) past
        it, and the value returned is the largest so far (then above ``stop``)."""
        x0 = self.xpos.copy()
        r0 = self.xmat.reshape(3, 3).copy()
        pts, soft = self._loaded_points()
        arm = pts - x0  # the tips' points from the object's origin at the start
        # The steps only record the pose; the displacements are computed for many steps at once
        # after them (per step, the numpy calls cost twice MuJoCo's step).
        xs, rs = np.empty((n, 3)), np.empty((n, 9))
        m, d, xpos, xmat, step = self.m, self.d, self.xpos, self.xmat, mujoco.mj_step
        every = n if math.isinf(stop) else CHECK_STEPS
        worst, done = 0.0, 0
        while done < n:
            end = min(done + every, n)
            for k in range(done, end):
                step(m, d)
                xs[k] = xpos
                rs[k] = xmat
            if len(pts):
                worst = max(
                    worst, self._displacement((arm, r0), xs[done:end], rs[done:end], pts, soft)
                )
            done = end
            if worst > stop:
                break
        return worst

    def _displacement(self, start, xs, rs, pts, soft) -> float:
        """The largest displacement (fraction of ``L``) over the recorded poses ``xs``, ``rs``;
        ``start`` is ``(pts - x0, r0)``, the tips' points from the start pose and its rotation.

        The operations of ``norm(arm @ R^T + x - pts, axis=2) / L`` one by one, in that order,
        and without a soft finger the square root and the division taken once, of the largest
        square (both are correctly rounded and increasing, so they keep the maximum): the same
        bits as the whole array's, in a third of the time (issue 21)."""
        arm, r0 = start
        r = rs.reshape(-1, 3, 3) @ r0.T  # the turn since the start, per step
        v = arm @ r.transpose(0, 2, 1)
        v += xs[:, None, :]
        v -= pts
        v *= v
        squares = np.add.reduce(v, axis=2)
        if soft is None:
            return math.sqrt(float(squares.max())) / self.gm.size
        moved = np.sqrt(squares)
        moved /= self.gm.size
        turn = np.empty((len(r), 3))
        quat = np.empty(4)
        for k in range(len(r)):
            mujoco.mju_mat2Quat(quat, r[k].reshape(-1))
            mujoco.mju_quat2Vel(turn[k], quat, 1.0)
        moved += np.abs(turn @ soft.T)
        return float(moved.max())

    def save(self) -> np.ndarray:
        state = np.empty(self.n_state)
        mujoco.mj_getState(self.m, self.d, state, self.spec)
        return state

    def restore(self, state) -> None:
        mujoco.mj_setState(self.m, self.d, state, self.spec)
        mujoco.mj_forward(self.m, self.d)

    def contact_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """Per grasp contact: force on the object in its ``[t, b, n]`` frame and torsion, N, N·m."""
        return tip_forces(self.gm, self.d)

    def usage(self) -> np.ndarray:
        return cone_usage(self.gm, self.d)


def _tip_contacts(gm: GraspModel, data):
    """``(k, i, sign)`` for each MuJoCo contact ``k`` between fingertip ``i`` and the object; the
    force on the object is ``sign frame^T f`` (MuJoCo's normal points from geom1 to geom2)."""
    n = data.ncon
    if n == 0:
        return
    tips = {g: i for i, g in enumerate(gm.tip_geoms)}
    geom1, geom2 = data.contact.geom1, data.contact.geom2  # arrays over the contacts
    for k in range(n):
        i = tips.get(int(geom1[k]))
        sign = 1.0
        if i is None:
            i, sign = tips.get(int(geom2[k])), -1.0
        if i is not None:
            yield k, i, sign


def tip_forces(gm: GraspModel, data, rotation=None) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's contact forces on the object per grasp contact, in the contact's ``[t, b, n]``
    frame (turned by the object's ``rotation`` when given), N, and the torsional moments about
    the normals, N·m.  The one reader of MuJoCo's contact forces (ramp and failure motion)."""
    grasp, rot = gm.grasp, None if rotation is None else np.asarray(rotation)
    world = np.zeros((grasp.n_contacts, 3))
    torsion = np.zeros(grasp.n_contacts)
    buf = np.zeros(6)
    frames = data.contact.frame  # (ncon, 9): rows normal, tangent 1, tangent 2
    for k, i, sign in _tip_contacts(gm, data):
        mujoco.mj_contactForce(gm.model, data, k, buf)
        frame = frames[k].reshape(3, 3)
        world[i] += sign * frame.T @ buf[:3]
        normal = grasp.contacts[i].normal
        torsion[i] += sign * buf[3] * float(frame[0] @ (normal if rot is None else rot @ normal))
    local = np.array([
        (c.frame if rot is None else rot @ c.frame).T @ f
        for c, f in zip(grasp.contacts, world, strict=True)
    ])  # fmt: skip
    return local, torsion


def cone_usage(gm: GraspModel, data) -> np.ndarray:
    """How much of MuJoCo's own friction cone each fingertip's contact force uses (1 on the edge).

    MuJoCo's elliptic cone of a contact with coefficients ``mu_1, mu_2`` (sliding) and ``gamma``
    (torsion, condim 4) is ``sqrt((f_1/mu_1)^2 + (f_2/mu_2)^2 + (m_n/gamma)^2) <= f_n``; the usage
    is the left side over ``f_n`` (0 for an unloaded tip; the largest over a tip's contacts with
    the object's geoms).  It is read in MuJoCo's contact frame with MuJoCo's coefficients, so it is
    the engine's own measure of how close a tip is to sliding.
    """
    usage = np.zeros(gm.grasp.n_contacts)
    buf = np.zeros(6)
    frictions, dims = data.contact.friction, data.contact.dim  # arrays over the contacts
    for k, i, _ in _tip_contacts(gm, data):
        mujoco.mj_contactForce(gm.model, data, k, buf)
        if buf[0] <= 0:
            continue
        mu = frictions[k]
        t = (buf[1] / mu[0]) ** 2 + (buf[2] / mu[1]) ** 2
        if dims[k] >= 4:
            t += (buf[3] / mu[2]) ** 2
        usage[i] = max(usage[i], math.sqrt(t) / buf[0])
    return usage


def _probe(run: _Run, state, load: float, stop: float = math.inf) -> tuple[float, bool]:
    """A probe of :data:`PROBE_STEPS` at ``load`` from the held ``state``: how far (fraction of
    ``L``) the object moves, and whether the probe ran whole (it ends early once past ``stop``;
    the value is then a lower bound, itself past ``stop``)."""
    run.restore(state)
    run.apply(load)
    moved = run.moved(PROBE_STEPS, stop)
    if moved <= SLIP_DISPLACEMENT:  # held (so whole): keep its end's forces for the ramp
        if run.rest_from is not state:
            run.rest, run.rest_from = {}, state
        run.rest[float(load)] = (tip_forces(run.gm, run.d), cone_usage(run.gm, run.d))
    return moved, not moved > stop


def _onset(run: _Run, state, seen: dict, bar: float, tol: float) -> tuple[float, float]:
    """``(lo, hi)``, at most ``tol s_ref`` apart: a probe from ``state`` at ``lo`` moves at most
    ``bar``, one at ``hi`` more.

    ``seen`` maps the loads probed from ``state`` to ``(displacement, whole)`` (:func:`_probe`); it
    holds a load a whole probe found within ``bar`` and one past it.  The bracket is bisected from
    the tightest pair it holds; each new probe ends once past ``SHARPNESS_FACTOR`` times the slip
    bar (the larger bar) and is added to ``seen``, so the second bar's search starts from them."""
    hi = min(s for s, (v, _) in seen.items() if v > bar)
    lo = max(s for s, (v, whole) in seen.items() if whole and v <= bar and s < hi)
    while hi - lo > tol * run.s_ref:
        mid = 0.5 * (lo + hi)
        seen[mid] = _probe(run, state, mid, SLIP_DISPLACEMENT * SHARPNESS_FACTOR)
        if seen[mid][0] > bar:
            hi = mid
        else:
            lo = mid
    return lo, hi


def _held_before(run: _Run, states, loads, k: int) -> tuple[int | None, float]:
    """The latest increment before ``k`` at which the object really rests (a probe confirms it), and
    that probe's displacement."""
    for j in range(k - 1, -1, -1):
        moved, _ = _probe(run, states[j], loads[j])
        if moved <= SLIP_DISPLACEMENT:
            return j, moved
    return None, math.nan


def _settle(gm: GraspModel, d_hat, ref, squeeze, load: float, steps: int):
    """A run squeezed in at ``load`` and come to rest: ``(run, squeeze kind, None)``; the interior
    squeeze first, then :func:`margin_squeeze` (a fresh MjData); else ``(run, kind, (status,
    reason, usage))`` of the last one tried: ``'sliding_at_rest'`` when a tip of the moving object
    works at its cone's edge (:data:`EDGE_USAGE`), ``'unsettled'`` otherwise.  Squeeze and load
    come in over half of ``steps``; probes then follow until one finds the object at rest, the last
    ending :data:`PROBE_STEPS` after ``steps``."""
    fn = np.asarray(ref.normal_forces, dtype=float)
    found = []
    ramp = max(int(steps) // 2, 1)
    for kind in _SQUEEZES:
        fb = squeeze if kind == "interior" else margin_squeeze(gm.grasp, gm.components)
        run = _Run(gm, d_hat, ref.value, fn, fb)
        run.squeeze_in(load, ramp)
        done = ramp
        while done < int(steps) + PROBE_STEPS:
            moved = run.moved(PROBE_STEPS)  # at rest if a probe after the squeeze sees it stay
            done += PROBE_STEPS
            if moved <= SLIP_DISPLACEMENT:
                return run, kind, None
        found.append(f"{moved:.3g} L in {PROBE_STEPS} steps with the {kind} squeeze")
    usage = run.usage()
    edge = usage.max() >= EDGE_USAGE
    what = (
        f"the object creeps through tip {int(np.argmax(usage))}, at {usage.max():.2%} of its cone "
        "as soon as the squeeze settles, so any slip load would be read off the creep"
        if edge
        else "the object still moves"
    )
    reason = (
        f"{what} ({'; '.join(found)}, after {int(steps)} steps of squeeze at "
        f"{START_FRACTION:.0%} of the reference load)"
    )
    return run, kind, ("sliding_at_rest" if edge else "unsettled", reason, usage)


def _bracket(grasp: Grasp, d_hat, components, torque_scale) -> tuple[float, float]:
    """``(LP, SOCP)`` along ``d_hat``: the grasp's inscribed pyramid and the exact cones."""
    lp = max_wrench(grasp.with_limits(conservative_cones=True), d_hat, components, torque_scale)
    socp = socp_max_wrench(grasp, d_hat, components, torque_scale)
    return (float(lp.value) if lp.status == "ok" else math.nan), float(socp)


def _judge(value: float, bracket) -> str:
    """'' when ``value`` lies in the bracket (within :data:`BRACKET_TOL`), else why not."""
    lp, socp = bracket
    if math.isfinite(lp) and value < lp * (1 - BRACKET_TOL):
        return (
            f"the slip load lies {1 - value / lp:.2%} below the inscribed pyramid's LP: MuJoCo "
            "grants less friction than a polytope inside the exact cone"
        )
    if math.isfinite(socp) and value > socp * (1 + BRACKET_TOL):
        return (
            f"the slip load lies {value / socp - 1:.2%} above the exact-cone SOCP: MuJoCo grants "
            "more than Coulomb's cone allows"
        )
    return ""


def ramp_loads(s_ref: float) -> np.ndarray:
    """The ramp's loads: :data:`START_FRACTION` to :data:`RAMP_END` times ``s_ref``, in
    :data:`FINE_INCREMENT` steps inside :data:`FINE_BAND` and :data:`COARSE_INCREMENT` steps
    (rounded to fit) outside it.

    >>> f = ramp_loads(1.0)
    >>> len(f), float(f[0]), float(f[-1]), round(float(np.diff(f).max()), 4)
    (104, 0.05, 1.5, 0.02)
    """
    knots = (START_FRACTION, *FINE_BAND, RAMP_END)
    parts = [np.array([START_FRACTION])]
    for (a, b), step in zip(
        zip(knots[:-1], knots[1:], strict=True),
        (COARSE_INCREMENT, FINE_INCREMENT, COARSE_INCREMENT),
        strict=True,
    ):
        parts.append(np.linspace(a, b, max(1, math.ceil((b - a) / step - 1e-9)) + 1)[1:])
    return float(s_ref) * np.concatenate(parts)


def _ramp(run: _Run, loads, bracket):
    """The ramp from a settled run: ``(status, reason, candidate, slip time, forces, usage)``."""
    states = [run.save()]
    for k in range(1, len(loads)):
        run.apply(loads[k])
        if run.moved(HOLD_STEPS) <= SLIP_DISPLACEMENT:
            states.append(run.save())
            continue
        j, at_j = _held_before(run, states, loads, k)
        if j is None:
            return (
                "unsettled",
                "no load of the ramp before the slip holds on re-probing",
                math.nan,
                math.nan,
                (None, None),
                None,
            )
        # every probe from the held state j, by load: the two bars' searches share them
        coarse = SLIP_DISPLACEMENT * SHARPNESS_FACTOR
        at_k = _probe(run, states[j], loads[k], coarse)
        seen = {float(loads[j]): (at_j, True), float(loads[k]): at_k}
        if at_k[0] > SLIP_DISPLACEMENT:
            lo, hi = _onset(run, states[j], seen, SLIP_DISPLACEMENT, ONSET_TOL)
        else:  # the increment moved, a probe from j does not: the onset is the increment's load
            lo = hi = float(loads[k])
        value = 0.5 * (lo + hi)
        # the first of the increment's load and 1 % and 4 % of s_ref above it past the larger bar
        top = None
        for extra in (0.0, 0.01, 0.04):
            s = float(loads[k]) + extra * run.s_ref
            if s > loads[-1] * (1 + 1e-12):
                break
            if s not in seen:
                seen[s] = _probe(run, states[j], s, coarse)
            if seen[s][0] > coarse:
                top = s
                break
        # the forces at the end of the probe at lo from state j: that probe held, so they were
        # read at its end (the same steps from the same state; deterministic)
        held = run.rest.get(lo) if run.rest_from is states[j] else None
        if held is None:
            run.restore(states[j])
            run.apply(lo)
            run.moved(PROBE_STEPS)
            held = (tip_forces(run.gm, run.d), cone_usage(run.gm, run.d))
        forces, usage = held
        t_slip = float(states[j][0]) + TIMESTEP * HOLD_STEPS * (hi - loads[j]) / (
            loads[k] - loads[j]
        )
        if top is None:
            return (
                "creeping",
                (
                    f"the object moved past {SLIP_DISPLACEMENT:g} L at {value / run.s_ref:.4f} of the "
                    f"reference load but not past {coarse:g} L up to 4 % of it further: it creeps"
                ),
                value,
                t_slip,
                forces,
                usage,
            )
        # the larger bar's reading enters the onset divided by SHARPNESS_FACTOR - 1: as loose a
        # bracket by that factor adds as much to the onset's error as the first one
        lo2, hi2 = _onset(run, states[j], seen, coarse, ONSET_TOL * (SHARPNESS_FACTOR - 1))
        sharp = 0.5 * (lo2 + hi2) / value - 1
        # a probe from rest moves ~ (s - s*) t^2 / 2m past the tips once the excess load
        # s - s* accelerates the object, so the load read grows linearly with the bar:
        # extrapolate the two readings to a bar of zero, the onset s*
        value -= sharp * value / (SHARPNESS_FACTOR - 1)
        if abs(sharp) > SHARPNESS_TOL:
            return (
                "creeping",
                (
                    f"the slip load moves by {sharp:+.2%} when the detection bar is raised "
                    f"{SHARPNESS_FACTOR:g}x: the object creeps rather than lets go"
                ),
                value,
                t_slip,
                forces,
                usage,
            )
        why = _judge(value, bracket)
        return ("outside_bracket" if why else "ok"), why, value, t_slip, forces, usage
    return (
        "no_slip",
        (f"held to {RAMP_END:g} x the reference load {run.s_ref:.6g}"),
        math.nan,
        math.nan,
        run.contact_forces(),
        run.usage(),
    )


def moved_tips_model(gm: GraspModel, shifts) -> GraspModel:
    """A copy of the compiled model with fingertip ``i``'s body moved by ``shifts[i]`` (m): the
    grasp with every contact moved, without compiling it again (``mj_setConst`` then recomputes
    what the compiler derives from the bodies' positions).  The grasp kept for reading the slip
    is the nominal one: its points are 1e-9 m from the moved contacts."""
    model = copy.copy(gm.model)
    for tip, shift in zip(gm.tip_geoms, np.asarray(shifts, dtype=float), strict=True):
        model.body_pos[model.geom_bodyid[tip]] += shift
    mujoco.mj_setConst(model, mujoco.MjData(model))
    return replace(gm, model=model)


@dataclass(frozen=True)
class SimulationRun:
    """How :func:`simulate_max_wrench` runs MuJoCo: the settling budget and the perturbation ensemble.

    Attributes
    ----------
    settle_steps : int
        Time steps the squeeze may take to come to rest (:data:`SETTLE_STEPS`; >= 1).
    ensemble : int
        Extra runs with every contact position shifted by :data:`ENSEMBLE_SHIFT` (seeded by
        ``ensemble_seed``; >= 0): round-off of another CPU, seen from this one.
    ensemble_seed : int
    """

    settle_steps: int = SETTLE_STEPS
    ensemble: int = 0
    ensemble_seed: int = 0

    def __post_init__(self) -> None:
        for name, low in (("settle_steps", 1), ("ensemble", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
                raise ValueError(f"{name} must be a count >= {low}, got {v!r}")


def simulate_max_wrench(
    grasp: Grasp,
    direction,
    shape,
    components: str = "all",
    torque_scale: float = 1.0,
    *,
    model: GraspModel | None = None,
    run: SimulationRun | None = None,
) -> SimulatedWrench:
    """Eq. (15) in MuJoCo: ramp an external wrench along ``-direction`` at O until the object slips.

    Every number is checked three ways before it is ``'ok'``: the slip is sharp (the same load for
    a detection bar ten times larger), it lies in its bracket ``[LP, SOCP]``
    (:data:`BRACKET_TOL`), and, with ``run.ensemble > 0``, it survives moving the contacts by
    :data:`ENSEMBLE_SHIFT` (the members agree in status and within :data:`ENSEMBLE_TOL`).

    Parameters
    ----------
    grasp : Grasp
        Needs ``max_normal_force`` (or a total budget); contacts on the shape's surface.
    direction : array_like (6,)
        Task direction ``[f; m]`` at O (the hand's wrench, as in :func:`fracgrasp.max_wrench`);
        it must lie in the span of the grasp's contact wrenches.
    shape : dict, Beam or Fruit
        See :func:`shape_geoms`.
    components, torque_scale
        As in :func:`fracgrasp.max_wrench`; ``'moment'`` holds the object on a ball joint at O.
    model : GraspModel, optional
        Reuse a compiled model of the same grasp, shape and components (one per grasp); its
        ``opt.impratio`` is set to :data:`RAMP_IMPRATIO`.  Ensemble members run copies of it with the
        fingertips moved (:data:`ENSEMBLE_SHIFT`).
    run : SimulationRun, optional
        Settling budget and perturbation ensemble (default ``SimulationRun()``: no ensemble).

    Returns
    -------
    SimulatedWrench

    Examples
    --------
    Two fingertips at 10 N twisting a free cylinder of radius 1 cm, mu = 0.5: ``2 mu f_n r``.

    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    >>> res = simulate_max_wrench(g, [0, 0, 0, 0, 0, 1], {"kind": "cylinder", "radius": 0.01,
    ...                                                    "length": 0.04}, run=SimulationRun(ensemble=2))
    >>> res.status, bool(abs(res.value / 0.1 - 1) < 1e-3), bool(res.spread < 1e-3)
    ('ok', True, True)
    """
    rows = components_rows(components)
    d_hat = _unit_direction(direction, rows, torque_scale)
    _check_span(grasp, d_hat, rows)
    sr = SimulationRun() if run is None else run
    ensemble, settle_steps = sr.ensemble, sr.settle_steps
    gm = build_grasp_model(grasp, shape, components) if model is None else model
    ref, squeeze = _reference(grasp, d_hat, components, torque_scale)
    plan = _Plan(d_hat, components, float(torque_scale), ref, squeeze,
                 _bracket(grasp, d_hat, components, torque_scale))  # fmt: skip
    nominal = _simulate_one(plan, gm, int(settle_steps))
    if int(ensemble) == 0:
        return nominal
    rng = np.random.default_rng([int(sr.ensemble_seed), 9])
    members = [  # the same plan (squeeze, reference, bracket) with slightly moved contacts
        _simulate_one(
            plan,
            moved_tips_model(gm, ENSEMBLE_SHIFT * rng.standard_normal((grasp.n_contacts, 3))),
            int(settle_steps),
        )
        for _ in range(int(ensemble))
    ]
    return combine_ensemble(nominal, members)


@dataclass(frozen=True)
class _Plan:
    """What the planner side fixes before MuJoCo runs: the direction, the commanded squeeze and
    reference (:func:`_reference`) and the bracket (:func:`_bracket`)."""

    d_hat: np.ndarray
    components: str
    torque_scale: float
    ref: Any  # quality.max_wrench's result on the dense pyramid
    squeeze: np.ndarray
    bracket: tuple


def combine_ensemble(nominal: SimulatedWrench, members) -> SimulatedWrench:
    """The nominal run judged by its perturbation-ensemble ``members``: unchanged (with the members'
    ``(status, candidate)`` and the spread) when every member has its status and, for an ``'ok'``,
    the slip loads agree within :data:`ENSEMBLE_TOL`; ``'unstable'`` with no number otherwise."""
    runs = [nominal, *members]
    values = np.array([r.candidate for r in runs])
    spread = (
        float(np.max(np.abs(values / values[0] - 1.0))) if np.all(np.isfinite(values)) else math.nan
    )
    agree = all(r.status == nominal.status for r in members)
    said_by = tuple((r.status, r.candidate) for r in members)
    if agree and (nominal.status != "ok" or spread <= ENSEMBLE_TOL):
        return replace(nominal, ensemble=said_by, spread=spread)
    said = ", ".join(f"{r.status} {r.candidate:.6g}" for r in runs)
    why = (
        f"the slip loads spread by {spread:.2%} (> {ENSEMBLE_TOL:.0%})"
        if agree
        else "the members disagree in status"
    )
    return replace(
        nominal, value=math.nan, status="unstable", slip_time=math.nan,
        reason=f"moving the contacts by {ENSEMBLE_SHIFT:g} m changes the answer: {why} "
        f"(nominal first: {said})", ensemble=said_by, spread=spread,
    )  # fmt: skip


def _simulate_one(plan: _Plan, gm: GraspModel, settle_steps: int) -> SimulatedWrench:
    ref = plan.ref
    gm.model.opt.impratio = RAMP_IMPRATIO
    loads = ramp_loads(ref.value)
    run, kind, failed = _settle(gm, plan.d_hat, ref, plan.squeeze, loads[0], settle_steps)
    if failed is not None:
        status, reason, usage = failed
        cand, t, forces = math.nan, math.nan, (None, None)
    else:
        status, reason, cand, t, forces, usage = _ramp(run, loads, plan.bracket)
    ok = status == "ok"
    return SimulatedWrench(
        cand if ok else math.nan, status, reason, t if ok else math.nan, forces[0], forces[1],
        ref.value, run.fn.copy(), plan.components, plan.torque_scale, kind, usage,
        tuple(plan.bracket), cand,
    )  # fmt: skip


_POOLS: dict = {}


WORKER_PRELOAD: tuple = ("fracgrasp.physics.agreement", "fracgrasp.physics.failure_motion")
"""Modules the workers' fork server imports once, before it forks the workers (:func:`worker_pool`)."""


def worker_pool(processes: int):
    """A pool of ``processes`` worker processes, made on first use and kept until this process
    exits, shared by the physics studies (:func:`fracgrasp.physics.agreement.agreement_study`,
    :func:`fracgrasp.physics.failure_motion.run_cases`; notebook 09 runs two with the same workers).

    The workers are forked from multiprocessing's fork server, a fresh single-threaded process
    that has imported :data:`WORKER_PRELOAD` (fracgrasp, MuJoCo, scipy: ~1.5 s of CPU) once:
    spawned workers each imported them again (issue 21), and a fork of the caller itself (a
    Jupyter kernel, with its threads and sockets) would not be safe."""
    n = int(processes)
    if n < 1:
        raise ValueError(f"processes must be a count >= 1, got {processes!r}")
    if n not in _POOLS:
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(list(WORKER_PRELOAD))
        _POOLS[n] = context.Pool(n, _ignore_interrupts)
        atexit.register(_POOLS[n].terminate)
    return _POOLS[n]


def _ignore_interrupts() -> None:
    """A worker's initializer: SIGINT is the parent's to handle.  A Jupyter kernel is interrupted
    before it shuts down, and the signal reaches its process group: idle workers printed a
    KeyboardInterrupt traceback each at the end of every notebook run that used them.  The parent
    stops them at exit (``terminate``) or on its own Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
