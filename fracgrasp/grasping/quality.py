r"""The failure-grasp metric: maximal wrench (eq. 15), Q (eq. 14), least-squeeze forces.

One linear-program builder, :func:`force_program`, describes the admissible
contact forces of a grasp in pyramid coordinates :math:`\alpha \ge 0` (eq. 11):
the wrench is :math:`W \alpha` (primitive wrenches), the normal force of contact
:math:`i` is the sum of its :math:`\alpha_{ik}`, and the limits are rows of
:math:`A_{ub}\, \alpha \le b_{ub}`: per-contact normal force (the bruise limit), total
normal force, actuator torques :math:`t = T^T J^T f` (eq. 12-13).
:func:`max_wrench`, :func:`contact_forces`, the cvxpy baseline of the
benchmark and the fast map path all start from it.

Reading of eq. (15).  The paper writes :math:`f \in \mathcal{N}(G)` next to
:math:`d_i \lVert w_i \rVert - G f = 0`; taken literally :math:`G f = 0` forces
:math:`\lVert w_i \rVert = 0`.  The meaningful program -- the one its text describes
("contact forces maintain within the friction cone") -- is

.. math::

    \begin{aligned}
    \max_{f,\, s} \; & s \\
    \text{s.t.} \; & G f = s\, d_i & & \text{(along the task direction)} \\
    & f_i \in \mathrm{pyramid}_i & & \text{(eq. 11)} \\
    & f_{n,i} \le f_{\max,i} & & \text{(bruise / finger limits)} \\
    & t_{lo} \le T^T J^T f \le t_{hi} & & \text{(actuators, eq. 12-13)}
    \end{aligned}

and the third line of (15), :math:`f \notin \mathcal{N}(J^T)`, is the controllability of the
internal forces, checked once per grasp (:func:`fracgrasp.internal_forces`).
:math:`G f = s\, d_i` is imposed in the independent, unit-scaled rows of :func:`task_equality`
(the LP, the SOCP and the cvxpy LP alike), so the value is continuous in the contacts.

Without any force limit the program is unbounded along every direction it can
reach at all (the feasible set is a cone): :func:`max_wrench` reports
``status='unbounded'`` and Q is then 0 with that reason -- a maximal wrench only
exists once the hand's limits are stated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np
from scipy.optimize import linprog

from .edge_structure import SPAN_TOL
from .grasp import (
    Grasp,
    contact_geometry,
    grasp_matrices,
    grasp_matrix,
    internal_forces,
    primitive_wrenches,
    pyramid_keys,
)
from .wrench_space import (
    components_rows,
    force_closure,
    wrench_scaling,
)

__all__ = [
    "ARTEFACT_SIDES",
    "ContactForces",
    "ForceProgram",
    "GraspQuality",
    "MaxWrench",
    "ProgramStack",
    "contact_forces",
    "force_program",
    "force_programs",
    "grasp_quality",
    "max_wrench",
    "program_stack",
    "task_equality",
    "task_rows",
    "unit_direction",
]

_HIGHS_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
_ZERO_TOL = 1e-9
"""Relative size below which a maximal wrench counts as zero."""
_LIMIT_TOL = 1e-7
"""Relative slack (of ``max(|b|, 1)``) within which a limit row binds; beyond ``-_LIMIT_TOL`` it is exceeded."""


@dataclass(frozen=True, eq=False)
class ForceProgram:
    r"""The admissible contact forces of a grasp in pyramid coordinates (the one LP builder).

    Attributes
    ----------
    W : ndarray (6, m)
        Primitive wrenches at O, :math:`m = n_c n_s`.
    to_local : ndarray (3 n_c, m)
        :math:`\alpha \mapsto f` stacked in contact frames.
    normal : ndarray (n_c, m)
        :math:`\alpha \mapsto f_n` per contact.
    A_ub, b_ub : ndarray
        Limits :math:`A_{ub}\, \alpha \le b_{ub}` (may have zero rows).
    limit_names : tuple of str
        One name per row of ``A_ub`` (``'f_n,1 <= 10 N'``...), to report active limits.
    pyramid : str
        Which pyramid made ``W``.
    """

    W: np.ndarray
    to_local: np.ndarray
    normal: np.ndarray
    A_ub: np.ndarray
    b_ub: np.ndarray
    limit_names: tuple
    pyramid: str

    @property
    def bounded(self) -> bool:
        """True when some limit bounds the forces (normal or total; actuators alone may not)."""
        return self.A_ub.shape[0] > 0


def force_program(grasp: Grasp) -> ForceProgram:
    """Build the LP data of a grasp: primitive wrenches and limit rows (eq. 11-13).

    Examples
    --------
    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> prog = force_program(antipodal_grasp(0.01, 0.3, n_sides=6, max_normal_force=5.0))
    >>> prog.W.shape, prog.A_ub.shape, prog.limit_names
    ((6, 12), (2, 12), ('f_n,1 <= 5 N', 'f_n,2 <= 5 N'))
    """
    n = grasp.n_contacts
    W = primitive_wrenches(grasp)
    m = W.shape[1]
    to_local = np.zeros((3 * n, m))
    normal = np.zeros((n, m))
    start = 0  # a soft finger's block is longer (latitude rings, soft_finger_generators)
    for i, gens in enumerate(grasp.pyramids):
        to_local[3 * i : 3 * i + 3, start : start + len(gens)] = gens[:, :3].T
        normal[i, start : start + len(gens)] = 1.0
        start += len(gens)
    rows: list[np.ndarray] = []
    rhs: list[float] = []
    names = list(_limit_names(grasp))
    if grasp.max_normal_force is not None:
        rows.extend(normal)
        rhs.extend(grasp.max_normal_force)
    if grasp.max_total_normal_force is not None:
        rows.append(normal.sum(axis=0))
        rhs.append(grasp.max_total_normal_force)
    if grasp.actuator_limits is not None:
        act = cast(np.ndarray, grasp.actuation_matrix) @ to_local  # limits need a jacobian
        for j, (lo, hi) in enumerate(grasp.actuator_limits):
            if math.isfinite(hi):
                rows.append(act[j])
                rhs.append(hi)
                names.append(f"t_{j + 1} <= {hi:g}")
            if math.isfinite(lo):
                rows.append(-act[j])
                rhs.append(-lo)
                names.append(f"t_{j + 1} >= {lo:g}")
    A_ub = np.array(rows).reshape(len(rows), m)
    return ForceProgram(
        W, to_local, normal, A_ub, np.array(rhs, dtype=float), tuple(names), grasp.pyramid_kind
    )


def force_programs(grasps) -> list[ForceProgram]:
    """:func:`force_program` of many grasps, built together where they share their pyramids.

    A map hands the engine hundreds of placements of a few canonical grasps, or hundreds of
    grasps of one hand on one crop: their pyramids are the same arrays (the friction module
    caches them), so the coordinates ``to_local``, ``normal`` and the limit rows are one set of
    read-only arrays shared by the group, and the primitive wrenches of the whole group are one
    stacked product.  Grasps with soft fingers or actuator limits (their rows need each grasp's
    jacobian) get :func:`force_program` one at a time.  Each program equals
    :func:`force_program`'s: the same arrays, ``W`` to round-off (the same products, summed by
    a stacked matmul).

    Examples
    --------
    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> gs = [antipodal_grasp(r, 0.3, n_sides=6, max_normal_force=5.0) for r in (0.01, 0.02)]
    >>> progs = force_programs(gs)
    >>> [bool(np.allclose(p.W, force_program(g).W, rtol=0, atol=1e-15)) for p, g in zip(progs, gs)]
    [True, True]
    >>> progs[0].A_ub is progs[1].A_ub, progs[1].limit_names
    (True, ('f_n,1 <= 5 N', 'f_n,2 <= 5 N'))
    """
    grasps = list(grasps)
    groups, singles = _groups(grasps, pyramid_keys(grasps))
    out: list = [None] * len(grasps)
    for g in singles:
        out[g] = force_program(grasps[g])
    for idx in groups:
        for g, prog in zip(idx, _group_programs([grasps[g] for g in idx]), strict=True):
            out[g] = prog
    return out


def _groups(grasps: list, keys, actuators: bool = False) -> tuple[list, list]:
    """``(groups, singles)``: index lists of two or more point-contact grasps that share their
    pyramids and kinds of limits (one stacked product each), and the indices of the other grasps
    (one :func:`force_program` each).  Grasps with actuator limits group only with
    ``actuators`` (:func:`program_stack` stacks their rows), by their jacobian's and
    transmission's shapes and which limits are finite (the same rows)."""
    singles: list = []
    groups: dict = {}
    for g, (grasp, key) in enumerate(zip(grasps, keys, strict=True)):
        lim = grasp.actuator_limits
        if grasp.soft or (lim is not None and not actuators):
            singles.append(g)
        else:
            limits: tuple = (
                grasp.max_normal_force is not None,
                grasp.max_total_normal_force is not None,
            )
            if lim is not None:
                shapes = (np.shape(grasp.jacobian), np.shape(grasp.transmission))
                limits += (shapes, tuple(np.isfinite(lim).ravel().tolist()))
            groups.setdefault((key, limits), []).append(g)
    singles.extend(idx[0] for idx in groups.values() if len(idx) == 1)
    return [idx for idx in groups.values() if len(idx) > 1], sorted(singles)


def _group_wrenches(G: np.ndarray, pyramids) -> np.ndarray:
    """Primitive wrenches ``(k, 6, m)`` of ``k`` point-contact grasps with equal ``pyramids`` from
    their grasp matrices ``G`` (k, 6, 3 n): one product per contact, the grasps' rows stacked
    (``(6 k, 3) @ (3, n_s)``, not ``k`` small ones)."""
    k = G.shape[0]
    return np.concatenate(
        [
            (G[:, :, 3 * i : 3 * i + 3].reshape(6 * k, 3) @ g.T).reshape(k, 6, -1)
            for i, g in enumerate(pyramids)
        ],
        axis=-1,
    )


def _group_programs(grasps: list) -> list[ForceProgram]:
    """:func:`force_program` of point-contact grasps with equal pyramids and kinds of limits."""
    first = grasps[0]
    W = _group_wrenches(grasp_matrices(grasps), first.pyramids)
    template = _shared_rows(first)  # the group's shared coordinates and limit rows
    to_local, normal, A_ub = template.to_local, template.normal, template.A_ub
    names: dict = {}  # limit values -> their names (a map's grasps share a few)
    progs = []
    for grasp, w in zip(grasps, W, strict=True):
        rhs = []
        if grasp.max_normal_force is not None:
            rhs.extend(grasp.max_normal_force.tolist())
        if grasp.max_total_normal_force is not None:
            rhs.append(grasp.max_total_normal_force)
        key = tuple(rhs)
        if (found := names.get(key)) is None:
            found = names[key] = (np.array(rhs, dtype=float), _limit_names(grasp))
            found[0].setflags(write=False)
        b_ub, limit_names = found
        progs.append(ForceProgram(w, to_local, normal, A_ub, b_ub, limit_names, template.pyramid))
    return progs


def _shared_rows(grasp: Grasp) -> ForceProgram:
    """:func:`force_program` of a group's first grasp, its coordinates and limit rows read-only
    (every program of the group shares them)."""
    template = force_program(grasp)
    for arr in (template.to_local, template.normal, template.A_ub):
        arr.setflags(write=False)
    return template


def _actuator_rows(grasps: list, to_local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The actuator rows of :func:`force_program` for grasps whose jacobians and transmissions
    have one shape and whose finite limits are the same: ``t_j <= hi`` as ``a_j``, ``t_j >= lo``
    as ``-a_j``, with :math:`a = T^T J^T R` (:attr:`Grasp.actuation_matrix`) times ``to_local``,
    one stacked product; rows ``(k, p_a, m)`` and their bounds ``(k, p_a)``."""
    frames, _ = contact_geometry(grasps)  # (k, n, 3, 3): R block-diagonal, (k, 3 n, 3 n)
    k, n = frames.shape[:2]
    R = np.zeros((k, 3 * n, 3 * n))
    for i in range(n):
        R[:, 3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = frames[:, i]
    J = np.array([g.jacobian for g in grasps])
    T = np.array([np.eye(J.shape[2]) if g.transmission is None else g.transmission for g in grasps])
    act = np.swapaxes(T, 1, 2) @ np.swapaxes(J, 1, 2) @ R @ to_local  # (k, n_a, m)
    lim = np.array([g.actuator_limits for g in grasps])  # (k, n_a, 2): [lower, upper]
    rows, rhs = [], []
    for j, (lo, hi) in enumerate(lim[0]):
        if math.isfinite(hi):
            rows.append(act[:, j])
            rhs.append(lim[:, j, 1])
        if math.isfinite(lo):
            rows.append(-act[:, j])
            rhs.append(-lim[:, j, 0])
    return np.stack(rows, axis=1), np.stack(rhs, axis=1)


def _group_limits(grasps: list) -> np.ndarray:
    """``b_ub`` ``(k, p)`` of grasps with the same kinds of limits and no actuator rows: the
    normal-force limits, then the total (the rows of :func:`force_program`)."""
    cols, k = [], len(grasps)
    if grasps[0].max_normal_force is not None:
        cols.append(np.concatenate([g.max_normal_force for g in grasps]).reshape(k, -1))
    if grasps[0].max_total_normal_force is not None:
        cols.append(np.array([[g.max_total_normal_force] for g in grasps]))
    return np.concatenate(cols, axis=1) if cols else np.zeros((len(grasps), 0))


@dataclass(frozen=True, eq=False)
class ProgramStack:
    r"""The force programs of ``k`` grasps of one shape, stacked as arrays over the grasps.

    What a batch of eq. (15) reads of its grasps' programs (:func:`program_stack`): entry ``g``
    of each array is :func:`force_program` of grasp ``g`` (``W`` to round-off, the rest
    exactly), without a :class:`ForceProgram` per grasp.

    Attributes
    ----------
    W : ndarray (k, 6, m)
        Primitive wrenches at O.
    G : ndarray (k, 6, w)
        Grasp matrices (:func:`fracgrasp.grasping.grasp.grasp_matrices`).
    normal : ndarray (k, n_c, m)
        :math:`\alpha \mapsto f_n` per contact.
    A_ub, b_ub : ndarray (k, p, m), (k, p)
        The limits :math:`A_{ub}\, \alpha \le b_{ub}` of each grasp.
    keys : list of tuple
        :func:`fracgrasp.grasping.grasp.pyramid_keys` of the grasps.
    """

    W: np.ndarray
    G: np.ndarray
    normal: np.ndarray
    A_ub: np.ndarray
    b_ub: np.ndarray
    keys: list

    @property
    def bounded(self) -> bool:
        """True when some limit bounds the forces (:attr:`ForceProgram.bounded`, every grasp)."""
        return self.A_ub.shape[1] > 0

    def take(self, idx) -> ProgramStack:
        """The programs of grasps ``idx`` only."""
        W, G, normal, A_ub, b_ub = (
            x[idx] for x in (self.W, self.G, self.normal, self.A_ub, self.b_ub)
        )
        return ProgramStack(W, G, normal, A_ub, b_ub, [self.keys[g] for g in idx])


def program_stack(grasps) -> ProgramStack:
    """The force programs of grasps of one shape as arrays over the grasps (:class:`ProgramStack`).

    Built as :func:`force_programs` builds them (one stacked product per group of equal pyramids
    and kinds of limits, :func:`force_program` for the others), so each entry equals that
    function's program; the grasps' :func:`fracgrasp.grasping.grasp.pyramid_keys`, which group
    them, come with it (:attr:`ProgramStack.keys`) for the batch's methods.

    Raises
    ------
    ValueError
        When the grasps' programs differ in shape (contacts count, sides, kinds of limits).

    Examples
    --------
    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> gs = [antipodal_grasp(r, 0.3, n_sides=6, max_normal_force=f) for r, f in ((0.01, 5), (0.02, 8))]
    >>> stack = program_stack(gs)
    >>> stack.W.shape, stack.b_ub.tolist()
    ((2, 6, 12), [[5.0, 5.0], [8.0, 8.0]])
    >>> bool(np.allclose(stack.W[1], force_program(gs[1]).W, rtol=0, atol=1e-15))
    True
    """
    grasps = list(grasps)
    keys = pyramid_keys(grasps)
    groups, singles = _groups(grasps, keys, actuators=True)
    own = {g: force_program(grasps[g]) for g in singles}
    shared = [_shared_rows(grasps[idx[0]]) for idx in groups]
    shapes = {(p.W.shape, p.normal.shape, p.A_ub.shape) for p in [*own.values(), *shared]}
    if len(shapes) != 1:
        raise ValueError(
            "grasps of one batch need the same contacts count, sides and kinds of limits"
        )
    one = next(iter(own.values())) if own else shared[0]
    k, (p, m) = len(grasps), one.A_ub.shape
    W, A_ub = np.empty((k, 6, m)), np.empty((k, p, m))
    normal, b_ub = np.empty((k,) + one.normal.shape), np.empty((k, p))
    G = grasp_matrices(grasps)
    for g, prog in own.items():
        W[g], normal[g], A_ub[g], b_ub[g] = prog.W, prog.normal, prog.A_ub, prog.b_ub
    for idx, prog in zip(groups, shared, strict=True):
        sel = slice(None) if len(idx) == k else np.array(idx)  # a map's one group: no copies
        group = [grasps[g] for g in idx]
        actuated = group[0].actuator_limits is not None
        # an actuated grasp's W from grasp_matrix's products, as force_program (which built
        # its program alone before): the same values to the bit
        Gw = grasp_matrices(group, exact=True) if actuated else G[sel]
        W[sel] = _group_wrenches(Gw, group[0].pyramids)
        normal[sel], A_ub[sel] = prog.normal, prog.A_ub
        limits = _group_limits(group)
        b_ub[sel, : limits.shape[1]] = limits
        if actuated:  # each grasp's own rows after the force limits
            A_ub[sel, limits.shape[1] :], b_ub[sel, limits.shape[1] :] = _actuator_rows(
                group, prog.to_local
            )
    return ProgramStack(W, G, normal, A_ub, b_ub, keys)


def _limit_names(grasp: Grasp) -> tuple:
    """The names of the normal-force rows of :func:`force_program` (no actuator rows)."""
    names: list[str] = []
    if grasp.max_normal_force is not None:
        names.extend(f"f_n,{i + 1} <= {f:g} N" for i, f in enumerate(grasp.max_normal_force))
    if grasp.max_total_normal_force is not None:
        names.append(f"sum f_n <= {grasp.max_total_normal_force:g} N")
    return tuple(names)


def _forces(grasp: Grasp, prog: ForceProgram, alpha: np.ndarray):
    local = (prog.to_local @ alpha).reshape(grasp.n_contacts, 3)
    world = np.array([c.frame @ f for c, f in zip(grasp.contacts, local, strict=True)])
    return local, world


def _relative_slack(prog: ForceProgram, alpha: np.ndarray) -> np.ndarray:
    """Per limit row: ``(b - A alpha) / max(|b|, 1)``, negative where the forces exceed the limit."""
    return (prog.b_ub - prog.A_ub @ alpha) / np.maximum(np.abs(prog.b_ub), 1.0)


def _active(prog: ForceProgram, alpha: np.ndarray) -> tuple:
    if prog.A_ub.shape[0] == 0:
        return ()
    slack = _relative_slack(prog, alpha)
    return tuple(name for name, s in zip(prog.limit_names, slack, strict=True) if s <= _LIMIT_TOL)


def unit_direction(direction, rows, torque_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    r"""A task direction scaled to unit norm :math:`\lVert [f; m / L] \rVert = 1` over the prescribed rows.

    Parameters
    ----------
    direction : array_like (6,)
        Task direction :math:`[f; m]` at O (N, N·m); only its direction matters.
    rows : sequence of int
        Rows that :math:`G f = s\, d` prescribes (:func:`fracgrasp.components_rows`).
    torque_scale : float
        :math:`L` in :math:`\lVert [f; m / L] \rVert`, m.

    Returns
    -------
    d_hat : ndarray (6,)
        ``direction`` divided by its norm over ``rows``.
    metric : ndarray
        The per-row weights of that norm (:func:`fracgrasp.wrench_scaling`).

    Examples
    --------
    >>> from fracgrasp.grasping.wrench_space import components_rows
    >>> d_hat, _ = unit_direction([0, 0, 0, 0, 0, 2.0], components_rows("all"))
    >>> d_hat.tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    """
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.shape != (6,) or not np.all(np.isfinite(d)):
        raise ValueError(f"direction must be a finite 6-vector [f; m], got {direction!r}")
    metric = wrench_scaling(torque_scale, rows)
    norm = float(np.linalg.norm(d[list(rows)] * metric))
    if norm == 0:
        raise ValueError(
            f"direction has no component in the prescribed rows {rows}, got {direction!r}"
        )
    return d / norm, metric


@dataclass(frozen=True, eq=False)
class MaxWrench:
    r"""Result of eq. (15): the maximal wrench along a direction.

    Attributes
    ----------
    value : float
        :math:`s = \lVert w^* \rVert` (norm of :math:`[f; m / L]` over the prescribed rows);
        ``inf`` if unbounded.
    wrench : ndarray (6,)
        The hand's wrench at O, :math:`G f` (with free rows as they came out).
    forces_local, forces_world : ndarray (n_c, 3) or None
        Contact forces achieving it, contact frames :math:`[f_t, f_b, f_n]` / O's axes.
    normal_forces : ndarray (n_c,) or None
    status : str
        ``'ok'``, ``'zero'`` (nothing along d can be applied), ``'pyramid_artefact'`` (value 0 with
        these pyramids, but the friction cones reach d: see :data:`ARTEFACT_SIDES`),
        ``'unbounded'`` (no force limit), ``'error'``.
    reason : str
    active : tuple of str
        Limits that bind at the optimum.
    pyramid, components : str
    torque_scale : float
    """

    value: float
    wrench: np.ndarray
    forces_local: np.ndarray | None
    forces_world: np.ndarray | None
    normal_forces: np.ndarray | None
    status: str
    reason: str
    active: tuple
    pyramid: str
    components: str
    torque_scale: float


def task_equality(grasp: Grasp, d_hat, rows, metric) -> tuple[np.ndarray, np.ndarray, float]:
    r"""Eq. (15)'s :math:`X_r x = s\, d` as :math:`(P X_r)\, x = s\, (P d_r)`: independent rows of unit scale.

    :math:`X` is :math:`G` (the SOCP's contact forces) or :math:`W` (the LP's pyramid
    coordinates, same range).  With :math:`M G_r = U S V^T` (:math:`M` the metric
    :math:`[f; m / L]` of the prescribed rows; singular values below
    :data:`fracgrasp.edge_structure.SPAN_TOL` of the largest dropped),
    :math:`P = S^{-1} U^T M` and :math:`P G_r = V^T`.  The raw rows are dependent when the contacts span
    fewer than six dimensions (two point contacts apply no torque about the line through them):
    a tip moved 1e-6 m off an exact antipodal pair leaves a dependent row of entries 5e-7 N·m,
    which HiGHS scales up (or, below 1e-9, drops) until its round-off only admits :math:`s = 0`.  A
    nearly dependent direction (singular value 1e-7) gets a row of unit scale too, so HiGHS's
    absolute tolerances act relative to the grasp; the rows move continuously with the contacts.

    Parameters
    ----------
    grasp : Grasp
    d_hat : ndarray (6,)
        Direction of unit norm over ``rows``; ``rows`` and ``metric`` as :func:`unit_direction` gives.

    Returns
    -------
    P : ndarray (k, len(rows))
    e : ndarray (k,)
        :math:`P d_r`.
    off : float
        :math:`\lVert M d_r - U U^T M d_r \rVert`, the part of :math:`d` outside the span of
        :math:`G`: above ``SPAN_TOL`` no contact forces produce a wrench along :math:`d`.

    Examples
    --------
    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> g = antipodal_grasp(0.01, 0.5)  # closing along x: no torque about the x axis
    >>> d_hat, metric = unit_direction([0, 1.0, 0, 0, 0, 1.0], range(6))
    >>> P, e, off = task_equality(g, d_hat, range(6), metric)
    >>> P.shape, round(off, 12), round(task_equality(g, np.eye(6)[3], range(6), metric)[2], 12)
    ((5, 6), 0.0, 1.0)
    """
    dm = d_hat[list(rows)] * metric
    P, U, rank = task_rows(grasp_matrix(grasp)[list(rows)] * metric[:, None])
    k = int(rank)
    P, U = P[:k] * metric, U[:, :k]
    return P, P @ d_hat[list(rows)], float(np.linalg.norm(dm - U @ (U.T @ dm)))


def task_rows(Gm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""The row map of :func:`task_equality` for a stack of metric-weighted :math:`M G_r`, batched.

    The one construction behind the LP, the SOCP, the cvxpy LP and the engine's batched simplex
    (:func:`fracgrasp.grasping.engine.max_wrench_batch`, one SVD per distinct projected set).

    Parameters
    ----------
    Gm : ndarray (..., r, n)
        :math:`M G_r` (or any matrix with its range, in the same metric).

    Returns
    -------
    P : ndarray (..., K, r)
        :math:`S^{-1} U^T` (:math:`K = \min(r, n)`), acting on metric-weighted vectors; the rows
        of singular values at or below :data:`fracgrasp.edge_structure.SPAN_TOL` of the largest
        are zero.
    U : ndarray (..., r, K)
        The kept left singular vectors (the same columns zero): :math:`\lVert d - U U^T d \rVert`
        is the part of a metric-weighted :math:`d` outside the span.
    rank : ndarray (...) of int
        Rows kept (they come first).

    Examples
    --------
    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> P, U, rank = task_rows(grasp_matrix(antipodal_grasp(0.01, 0.5))[None])
    >>> P.shape, rank.tolist(), bool(np.all(P[0, 5] == 0))
    ((1, 6, 6), [5], True)
    """
    u, sv, _ = np.linalg.svd(np.asarray(Gm, dtype=float), full_matrices=False)
    keep = sv > SPAN_TOL * np.maximum(sv[..., :1], 1e-300)
    U = u * keep[..., None, :]
    P = np.swapaxes(U, -1, -2) / np.where(keep, sv, 1.0)[..., :, None]
    return P, U, keep.sum(axis=-1)


def _solve_max(prog: ForceProgram, E: np.ndarray, e: np.ndarray, cap: float | None):
    """HiGHS on ``max s`` s.t. ``E alpha = s e``, the limit rows, ``alpha >= 0``, ``s <= cap``.

    ``alpha = 0`` is feasible, so a solve that ends otherwise than optimal is numerical (HiGHS's
    'unknown' model status 15, scipy's 4): it is run again without presolve."""
    m, p = prog.W.shape[1], prog.A_ub.shape[0]
    c = np.zeros(m + 1)
    c[-1] = -1.0
    lp = {
        "A_ub": np.hstack([prog.A_ub, np.zeros((p, 1))]) if p else None,
        "b_ub": prog.b_ub if p else None,
        "A_eq": np.hstack([E, -e[:, None]]),
        "b_eq": np.zeros(len(e)),
        "bounds": [(0, None)] * m + [(0, cap)],
        "method": "highs",
    }
    res = linprog(c, options=_HIGHS_OPTIONS, **lp)
    if res.status != 0:
        res = linprog(c, options={**_HIGHS_OPTIONS, "presolve": False}, **lp)
    return res


ARTEFACT_SIDES: int = 256
"""Sides of the dense pyramid that decides whether a zero of eq. (15) is the pyramid's doing.

An inscribed 256-gon loses at most ``1 - cos(pi / 256) = 7.5e-5`` of a convex friction curve, so a
direction it reaches is one the friction model's cone reaches."""


def _zero_reason(grasp: Grasp, P: np.ndarray, e: np.ndarray, rows, cap) -> tuple[str, str]:
    """Why eq. (15) gave 0 for a direction in the span: outside the model's cone, or the pyramid only.

    Returns ``('zero', reason)`` for a true zero and ``('pyramid_artefact', reason)`` when a dense
    pyramid (:data:`ARTEFACT_SIDES`) reaches the direction that the grasp's own pyramid misses.
    """
    if grasp.n_sides < ARTEFACT_SIDES:
        dense = grasp.with_limits(n_sides=ARTEFACT_SIDES)
        prog = force_program(dense)
        res = _solve_max(prog, P @ prog.W[list(rows)], e, cap)
        s = float(res.x[-1]) if res.status == 0 else 0.0
        scale = max(1.0, float(np.abs(prog.W).max()) * (prog.b_ub.max() if prog.bounded else 1.0))
        if s > _ZERO_TOL * scale:
            return "pyramid_artefact", (
                f"the {grasp.n_sides}-sided pyramids reach nothing along this direction, but the "
                f"friction cones do ({ARTEFACT_SIDES}-sided pyramids reach s = {s:.6g}): a pyramid "
                "artefact, not a direction outside the grasp wrench space; use more sides"
            )
    return "zero", (
        "no admissible contact forces produce a wrench along this direction "
        "(outside the cone of the grasp wrench space)"
    )


def _without_forces(grasp, task, value, wrench, status, reason, zero=False):
    """A :class:`MaxWrench` with no force distribution to report (error, zero, unbounded); ``task``
    is the ``(components, torque_scale)`` it records, ``zero`` reports the zero forces of a zero
    maximal wrench."""
    components, torque_scale = task
    n = grasp.n_contacts
    forces = np.zeros((n, 3)) if zero else None
    normal = np.zeros(n) if zero else None
    kind = grasp.pyramid_kind
    return MaxWrench(
        value, wrench, forces, forces, normal, status, reason, (), kind, components, torque_scale
    )


def max_wrench(
    grasp: Grasp,
    direction,
    components: str = "all",
    torque_scale: float = 1.0,
    program: ForceProgram | None = None,
) -> MaxWrench:
    r"""Eq. (15): the largest wrench the hand can apply along ``direction`` (one HiGHS LP).

    Parameters
    ----------
    grasp : Grasp
    direction : array_like (6,)
        Task direction :math:`[f; m]` at O (e.g. a failure wrench :math:`w_y`); only its
        direction matters.
    components : {'all', 'moment', 'force'}
        Which rows :math:`G f = s\, d` prescribes (see :func:`fracgrasp.components_rows`);
        ``'moment'`` leaves the force to the support, as for a clamped beam.
    torque_scale : float
        :math:`L` in :math:`\lVert [f; m / L] \rVert`, m.
    program : ForceProgram, optional
        Reuse a built program.

    Examples
    --------
    Twisting a cylinder of radius 1 cm held by two fingers at 10 N with :math:`\mu = 0.5`:
    the limit is :math:`2 \mu f \rho = 0.1` N·m when a pyramid generator points along the
    needed friction force, and :math:`\cos(\pi / n_s)` times that when it falls mid-edge
    (here the roll puts it there).

    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=64)
    >>> round(max_wrench(g, [0, 0, 0, 0, 0, 1]).value, 9)
    0.1
    >>> g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=64, roll_rad=np.pi / 64)
    >>> res = max_wrench(g, [0, 0, 0, 0, 0, 1])
    >>> res.status, float(round(res.value / (0.1 * np.cos(np.pi / 64)), 9)), res.active
    ('ok', 1.0, ('f_n,1 <= 10 N', 'f_n,2 <= 10 N'))
    """
    rows = components_rows(components)
    prog = force_program(grasp) if program is None else program
    d_hat, metric = unit_direction(direction, rows, torque_scale)
    P, e, off = task_equality(grasp, d_hat, rows, metric)
    task = (components, torque_scale)
    if off > SPAN_TOL:
        why = (
            f"no contact forces produce a wrench along this direction: it is outside the span of G "
            f"by {off:.3g} of its norm (whatever the friction; e.g. a torque about two tips' line)"
        )
        return _without_forces(grasp, task, 0.0, np.zeros(6), "zero", why, True)
    cap = None if prog.bounded else 1.0
    res = _solve_max(prog, P @ prog.W[list(rows)], e, cap)
    kind = grasp.pyramid_kind
    if res.status != 0:
        return _without_forces(grasp, task, 0.0, np.zeros(6), "error", f"HiGHS: {res.message}")
    alpha = res.x[:-1]
    s = float(res.x[-1])
    local, world = _forces(grasp, prog, alpha)
    wrench = prog.W @ alpha
    scale = max(1.0, float(np.abs(prog.W).max()) * (prog.b_ub.max() if prog.bounded else 1.0))
    if s <= _ZERO_TOL * scale:
        status, why = _zero_reason(grasp, P, e, rows, cap)
        return _without_forces(grasp, task, 0.0, np.zeros(6), status, why, True)
    if not prog.bounded:
        w_inf = np.zeros(6)
        w_inf[d_hat != 0] = np.sign(d_hat[d_hat != 0]) * math.inf
        why = (
            "no normal-force or total-force limit: the admissible forces form a cone and "
            "w* is unbounded; set max_normal_force (or max_total_normal_force)"
        )
        return _without_forces(grasp, task, math.inf, w_inf, "unbounded", why)
    fn, active = local[:, 2].copy(), _active(prog, alpha)
    return MaxWrench(s, wrench, local, world, fn, "ok", "", active, kind, components, torque_scale)


@dataclass(frozen=True, eq=False)
class ContactForces:
    r"""Least-squeeze contact forces that make the hand apply a given wrench.

    Attributes
    ----------
    status : str
        ``'ok'``; ``'slip'`` (no forces inside the friction pyramids apply the
        wrench, whatever the squeeze: the grasp cannot hold it); ``'limit'`` (it
        could be held, but only beyond a normal-force or actuator limit: the
        forces returned are the least-squeeze ones without the limits).
    forces_local, forces_world : ndarray (n_c, 3) or None
        ``None`` on slip.
    normal_forces : ndarray (n_c,) or None
    total_normal_force, max_normal_force : float
        ``nan`` on slip.
    actuator_torques : ndarray or None
        :math:`t = T^T J^T f` when the grasp has a jacobian.
    wrench : ndarray (6,)
        The wrench the hand applies, :math:`G f` (the target for prescribed rows).
    objective : str
        ``'total'`` (least sum of normal forces) or ``'max'`` (least largest normal force).
    exceeded : tuple of str
        On ``'limit'``, the limits the returned forces exceed.
    reason, pyramid : str
    """

    status: str
    forces_local: np.ndarray | None
    forces_world: np.ndarray | None
    normal_forces: np.ndarray | None
    total_normal_force: float
    max_normal_force: float
    actuator_torques: np.ndarray | None
    wrench: np.ndarray
    objective: str
    exceeded: tuple
    reason: str
    pyramid: str


def _least_squeeze(prog: ForceProgram, target, rows, objective, with_limits):
    m = prog.W.shape[1]
    n_c = prog.normal.shape[0]
    a_eq = prog.W[list(rows)]
    if objective == "total":
        c = np.ones(m)
        a_ub = prog.A_ub if with_limits and prog.A_ub.shape[0] else None
        b_ub = prog.b_ub if a_ub is not None else None
        bounds = [(0, None)] * m
    else:  # minimise the largest normal force: extra variable z >= f_n,i
        c = np.zeros(m + 1)
        c[-1] = 1.0
        blocks = [np.hstack([prog.normal, -np.ones((n_c, 1))])]
        rhs = [np.zeros(n_c)]
        if with_limits and prog.A_ub.shape[0]:
            blocks.append(np.hstack([prog.A_ub, np.zeros((prog.A_ub.shape[0], 1))]))
            rhs.append(prog.b_ub)
        a_ub, b_ub = np.vstack(blocks), np.concatenate(rhs)
        a_eq = np.hstack([a_eq, np.zeros((len(rows), 1))])
        bounds = [(0, None)] * (m + 1)
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=a_eq,
        b_eq=target,
        bounds=bounds,
        method="highs",
        options=_HIGHS_OPTIONS,
    )
    return res, (res.x[:m] if res.status == 0 else None)


def contact_forces(
    grasp: Grasp, wrench, objective: str = "total", components: str = "all", external: bool = False
) -> ContactForces:
    r"""Least-squeeze contact forces for a wrench: min total (or max) normal force s.t. :math:`G f = w`.

    Parameters
    ----------
    grasp : Grasp
    wrench : array_like (6,)
        The wrench :math:`[f; m]` at O the hand must apply to the object (N, N·m); with
        ``external=True`` it is instead the external wrench to balance, eq. (1):
        :math:`G f = -w`.
    objective : {'total', 'max'}
        Minimise the sum of the normal forces, or the largest one (the bruise-limit view).
    components : {'all', 'moment', 'force'}
        Rows of the wrench that must match; the others are free (reacted by a support).
    external : bool

    Examples
    --------
    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> g = antipodal_grasp(0.01, 0.5, n_sides=64, max_normal_force=10.0)
    >>> held = contact_forces(g, [0, 0, 1.0, 0, 0, 0], external=True)  # 1 N load along the pads
    >>> held.status, round(held.total_normal_force * 0.5, 9)  # generators along the pad axis
    ('ok', 1.0)
    >>> contact_forces(g, [0, 0, 0, 0, 0, 1.0]).status  # 1 N·m of twist needs 100 N per finger
    'limit'
    """
    if objective not in ("total", "max"):
        raise ValueError(f"objective must be 'total' or 'max', got {objective!r}")
    rows = components_rows(components)
    w = np.asarray(wrench, dtype=float).reshape(-1)
    if w.shape != (6,) or not np.all(np.isfinite(w)):
        raise ValueError(f"wrench must be a finite 6-vector, got {wrench!r}")
    target = (-w if external else w)[list(rows)]
    prog = force_program(grasp)
    kind = grasp.pyramid_kind

    def result(status, alpha, exceeded=(), reason=""):
        local, world = _forces(grasp, prog, alpha)
        fn = local[:, 2].copy()
        act = grasp.actuation_matrix
        tau = None if act is None else act @ local.reshape(-1)
        total, peak, w = float(fn.sum()), float(fn.max()), prog.W @ alpha
        return ContactForces(
            status, local, world, fn, total, peak, tau, w, objective, exceeded, reason, kind
        )

    res, alpha = _least_squeeze(prog, target, rows, objective, True)
    if alpha is not None:
        return result("ok", alpha)
    res2, alpha2 = _least_squeeze(prog, target, rows, objective, False)
    if alpha2 is not None:
        slack = _relative_slack(prog, alpha2)
        exceeded = tuple(n for n, s in zip(prog.limit_names, slack, strict=True) if s < -_LIMIT_TOL)
        return result(
            "limit",
            alpha2,
            exceeded,
            "the wrench can be held only beyond the limits: " + ", ".join(exceeded),
        )
    return ContactForces(
        "slip",
        None,
        None,
        None,
        math.nan,
        math.nan,
        None,
        np.zeros(6),
        objective,
        (),
        "no contact forces inside the friction pyramids apply this wrench: the grasp slips "
        f"(HiGHS: {res2.message})",
        kind,
    )


@dataclass(frozen=True, eq=False)
class GraspQuality:
    r"""Eq. (14): :math:`Q = \min_i \lVert w_i^* \rVert / \lVert w_{i,y} \rVert` and what binds it.

    Attributes
    ----------
    Q : float
        Quality; :math:`Q \ge 1` means the grasp can deliver every task wrench. 0 with a
        reason for a grasp that cannot be used (never NaN).
    binding : int
        Index of the task that gives the minimum (-1 when a grasp check failed).
    ratios : ndarray (n_t,)
        :math:`\lVert w_i^* \rVert / \lVert w_{i,y} \rVert` per task (zeros when a grasp
        check failed).
    results : tuple of MaxWrench
    reason : str
        Why Q = 0, or ''.
    pyramid, components : str
    """

    Q: float
    binding: int
    ratios: np.ndarray
    results: tuple
    reason: str
    pyramid: str
    components: str

    @property
    def feasible(self) -> bool:
        r"""True when the grasp can deliver every task wrench (:math:`Q \ge 1`)."""
        return self.Q >= 1.0


def _tasks(task_wrenches) -> np.ndarray:
    t = np.atleast_2d(np.asarray(task_wrenches, dtype=float))
    if t.ndim != 2 or t.shape[1] != 6 or t.shape[0] == 0 or not np.all(np.isfinite(t)):
        raise ValueError(
            f"task_wrenches must be finite 6-vectors (n_t, 6), got shape {np.shape(task_wrenches)}"
        )
    return t


def grasp_quality(
    grasp: Grasp,
    task_wrenches,
    components: str = "all",
    torque_scale: float = 1.0,
    require_closure: bool = True,
) -> GraspQuality:
    r"""Eq. (14): the failure-grasp quality Q over the task wrenches :math:`w_{i,y}`.

    Each ratio is :math:`s_i / \lVert w_{i,y} \rVert` with :math:`s_i` from :func:`max_wrench`;
    since :math:`w_i^*` is parallel to :math:`w_{i,y}` the ratio does not depend on the norm
    (``torque_scale``).
    Grasps that are not force closing (:func:`fracgrasp.force_closure`), whose
    internal forces are not controllable (eq. 2), or whose program is unbounded
    get :math:`Q = 0` and a reason.

    Examples
    --------
    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> g = antipodal_grasp(0.01, 0.5, n_sides=64, max_normal_force=10.0)
    >>> q = grasp_quality(g, [[0, 0, 0, 0, 0, 0.05], [0, 0, 0, 0, 0, -0.2]])
    >>> q.binding, round(q.Q, 9), q.ratios.round(9).tolist()
    (1, 0.5, [2.0, 0.5])
    """
    tasks = _tasks(task_wrenches)
    rows = components_rows(components)
    n_t = tasks.shape[0]
    kind = grasp.pyramid_kind

    def zero(reason, results=()):
        return GraspQuality(0.0, -1, np.zeros(n_t), results, reason, kind, components)

    if require_closure:
        fc = force_closure(grasp)
        if not fc.closed:
            return zero(f"not force closure: {fc.reason}")
    if grasp.jacobian is not None:
        inf = internal_forces(grasp)
        if not inf.controllable:
            return zero(
                f"internal forces not controllable: N(G) ∩ N(J^T) has dimension {inf.uncontrollable.shape[1]}"
            )
    prog = force_program(grasp)
    if not prog.bounded:
        return zero(
            "unbounded: no normal-force or total-force limit, so w* is not defined; set max_normal_force"
        )
    metric = wrench_scaling(torque_scale, rows)
    results, ratios = [], np.zeros(n_t)
    for i, w in enumerate(tasks):
        norm = float(np.linalg.norm(w[list(rows)] * metric))
        if norm == 0:
            raise ValueError(f"task_wrenches[{i}] has no component in rows {rows}: {w.tolist()}")
        r = max_wrench(grasp, w, components, torque_scale, program=prog)
        results.append(r)
        if r.status not in ("ok", "zero", "pyramid_artefact"):
            return zero(f"task {i}: {r.status}: {r.reason}", tuple(results))
        ratios[i] = r.value / norm
    b = int(np.argmin(ratios))
    reason = "" if ratios[b] > 0 else f"task {b}: {results[b].reason}"
    return GraspQuality(float(ratios[b]), b, ratios, tuple(results), reason, kind, components)
