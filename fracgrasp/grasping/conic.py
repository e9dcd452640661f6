"""Checked conic solves of eq. (15): the status of every solve is read, never assumed.

:func:`socp_max_wrench` (exact cones) and :func:`max_wrench_cvxpy` (the LP baseline, from
:func:`fracgrasp.force_program`) solve their programs and check them (:func:`checked_solve`):
anything but ``optimal`` is re-solved with each solver of :data:`SOCP_FALLBACK_SOLVERS`, an
``optimal_inaccurate`` answer is kept but reported, and a solve no solver finished is NaN, never 0
(:class:`ConicWrench`).  ``benchmarks/bench_socp_status.py`` counts the statuses.
Both state ``G f = s d`` in the rows of :func:`fracgrasp.task_equality`, as the HiGHS LP does, so a
direction outside the span of ``G`` is an exact 0 for all three, by one decision.

The SOCP is stated twice: in cvxpy (:func:`socp_problem`, :func:`socp_max_wrench_cvxpy`) and as the
cone data cvxpy derives from it for Clarabel and SCS (:func:`socp_cone_program`: the same rows,
columns and entries, bit for bit, ``tests/test_conic_data.py``).  :func:`socp_max_wrench` hands that
data to Clarabel (and SCS, its fallback) directly: the same answers, without cvxpy's
canonicalisation of every problem (~90 % of a solve through cvxpy, and cvxpy's import, ~2 s).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .edge_structure import SPAN_TOL
from .grasp import Grasp, grasp_matrix
from .quality import force_program, max_wrench, task_equality, unit_direction
from .wrench_space import components_rows

__all__ = [
    "CVXPY_OPTIONS",
    "ConicWrench",
    "SOCP_FALLBACK_SOLVERS",
    "ConeProgram",
    "checked_solve",
    "clarabel_solve",
    "cone_rows",
    "conic_result",
    "max_wrench_cvxpy",
    "pyramid_errors",
    "scs_solve",
    "socp_cone_program",
    "socp_max_wrench",
    "socp_max_wrench_cvxpy",
    "socp_problem",
]

CVXPY_OPTIONS = {
    "CLARABEL": {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11},
    "SCS": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000},
}
"""Tight tolerances so the cvxpy cross-checks agree with HiGHS to 1e-6 relative (SCS, a first-order
method, is the fallback: it needs many iterations to get there)."""


def _capped_value(raw: float, bounded: bool) -> float:
    """The solved ``s``; without force limits ``s`` is capped at 1 (as in :func:`fracgrasp.max_wrench`), so a
    value at the cap (above 1/2) means unbounded (``inf``) and one near 0 means nothing along ``d``.
    A solve that returned no value is NaN, never 0."""
    return raw if bounded or not raw >= 0.5 else math.inf


SOCP_FALLBACK_SOLVERS: tuple = ("SCS",)
"""Solvers tried, in order, when the first cvxpy solve does not end ``optimal`` (Clarabel's
``optimal_inaccurate`` on badly scaled grasps); SCS is the second conic solver cvxpy ships with."""


@dataclass(frozen=True, eq=False)
class ConicWrench:
    """A checked cvxpy solve of eq. (15): the value and how much to trust it.

    Attributes
    ----------
    value : float
        ``s = ||w*||`` (``inf`` without force limits); NaN when no solver succeeded.
    status : str
        ``'ok'`` (a solver reported ``optimal``), ``'inaccurate'`` (the best any solver gave was
        ``optimal_inaccurate``: value kept, trust it to ~1e-4) or ``'failed'`` (value NaN).
    solver : str
        The solver whose answer is ``value`` ('' when failed).
    attempts : tuple of (str, str)
        ``(solver, cvxpy status)`` of every solve, in order.
    reason : str
    """

    value: float
    status: str
    solver: str
    attempts: tuple
    reason: str


def _conic_options(solver: str) -> dict:
    return CVXPY_OPTIONS.get(solver, {})


def checked_solve(problem, s, bounded: bool, solver: str, fallback) -> ConicWrench:
    """Solve with ``solver``, then each of ``fallback`` until one reports ``optimal``."""
    return _first_optimal(_cvxpy_attempts(problem, s, (solver, *fallback)), bounded)


def _cvxpy_attempts(problem, s, names):
    """``(solver, cvxpy status, s)`` of each solve of ``problem``, solved as the caller asks."""
    import cvxpy as cp

    for name in dict.fromkeys(names):
        try:
            with warnings.catch_warnings():  # cvxpy's "may be inaccurate": the status says it
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=name, **_conic_options(name))
            status = str(problem.status)
        except cp.error.SolverError as err:
            status = f"solver_error: {err}"
        yield name, status, (float(s.value) if s.value is not None else math.nan)


def _first_optimal(attempts, bounded: bool) -> ConicWrench:
    """The first ``optimal`` of ``attempts`` (``(solver, status, s)``, run lazily: none after it),
    else the first ``optimal_inaccurate``, else a failure."""
    tried, inaccurate = [], None
    for name, status, raw in attempts:
        tried.append((name, status))
        if status == "optimal":
            return ConicWrench(_capped_value(raw, bounded), "ok", name, tuple(tried), "")
        if status == "optimal_inaccurate" and inaccurate is None:
            inaccurate = (_capped_value(raw, bounded), name)
    said = ", ".join(f"{n}: {st}" for n, st in tried)
    if inaccurate is not None:
        return ConicWrench(
            inaccurate[0], "inaccurate", inaccurate[1], tuple(tried), f"no solver optimal ({said})"
        )
    return ConicWrench(math.nan, "failed", "", tuple(tried), f"every solver failed ({said})")


def _outside_span(off: float) -> ConicWrench:
    """The exact 0 of a direction outside the range of the contacts' wrenches (no solve)."""
    why = f"outside the span of G by {off:.3g} of its norm: no contact forces produce it"
    return ConicWrench(0.0, "ok", "", (), why)


def conic_result(res: ConicWrench, full_output: bool):
    if full_output:
        return res
    if res.status != "ok":
        warnings.warn(
            f"eq. (15) conic solve {res.status}: {res.reason}", RuntimeWarning, stacklevel=3
        )
    return res.value


# -- the cvxpy programs of eq. (15): independent cross-checks ----------------------------------------------------------------------
def max_wrench_cvxpy(
    grasp: Grasp,
    direction,
    components: str = "all",
    torque_scale: float = 1.0,
    solver: str = "CLARABEL",
    full_output: bool = False,
    fallback=SOCP_FALLBACK_SOLVERS,
):
    """The eq. (15) LP of :func:`fracgrasp.force_program`, solved by cvxpy instead of HiGHS (benchmark baseline).

    Returns the value as a float (NaN, with a ``RuntimeWarning``, when no solver succeeded), or the
    whole :class:`ConicWrench` with ``full_output=True``; ``fallback`` as in :func:`socp_max_wrench`.
    """
    import cvxpy as cp

    rows = components_rows(components)
    prog = force_program(grasp)
    d_hat, metric = unit_direction(direction, rows, torque_scale)
    P, e, off = task_equality(grasp, d_hat, rows, metric)
    if off > SPAN_TOL:
        return conic_result(_outside_span(off), full_output)
    alpha = cp.Variable(prog.W.shape[1], nonneg=True)
    s = cp.Variable(nonneg=True)
    cons = [(P @ prog.W[list(rows)]) @ alpha == s * e]
    if prog.bounded:
        cons.append(prog.A_ub @ alpha <= prog.b_ub)
    else:
        cons.append(s <= 1.0)
    problem = cp.Problem(cp.Maximize(s), cons)
    return conic_result(checked_solve(problem, s, prog.bounded, solver, fallback), full_output)


def socp_max_wrench(
    grasp: Grasp,
    direction,
    components: str = "all",
    torque_scale: float = 1.0,
    solver: str = "CLARABEL",
    full_output: bool = False,
    fallback=SOCP_FALLBACK_SOLVERS,
):
    """Eq. (15) with the exact circular Coulomb cones (an SOCP), for isotropic contacts.

    The solver status is checked: anything but ``optimal`` is re-solved with each solver of
    ``fallback`` (default :data:`SOCP_FALLBACK_SOLVERS`), and a solve no solver finished is NaN,
    never 0.  The float returned warns (``RuntimeWarning``) unless the status is ``'ok'``;
    ``full_output=True`` returns the :class:`ConicWrench` (value, status, solver, attempts).

    Clarabel (``solver='CLARABEL'``, the default) is called directly on the cone data that
    cvxpy would hand it for :func:`socp_max_wrench_cvxpy`'s program (:func:`socp_cone_program`,
    the same matrices bit for bit), so the answer is cvxpy's without its canonicalisation (~90 %
    of a solve's time); any other solver, and the fallbacks, go through cvxpy.

    The pyramid of eq. (11) is then an inscribed approximation and its LP value
    converges to this one as ``n_s`` grows.  Isotropic contacts, elliptic anisotropic ones
    (:class:`fracgrasp.EllipticFriction`, ``||(f_1 / mu_1, f_2 / mu_2)|| <= f_n``) and soft
    fingers (``Contact.torsion``, ``||(f_tan / mu, m_n / gamma)|| <= f_n``, MuJoCo's condim=4
    cone) have exact cones here; an eq. (10) limit set ``{t : |t| <= u^T M u}`` is not an
    ellipse (and not even convex past ``mu_max / mu_min = 1.5``), so it is refused and its
    pyramid error is studied against a dense conservative pyramid instead (notebook 04).

    Examples
    --------
    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    >>> round(socp_max_wrench(g, [0, 0, 0, 0, 0, 1]), 6)  # 2 mu f rho
    0.1
    """
    rows = components_rows(components)
    d_hat, metric = unit_direction(direction, rows, torque_scale)
    cones = cone_rows(grasp)  # refuses u^T M u friction, whatever d is
    P, e, off = task_equality(grasp, d_hat, rows, metric)
    if off > SPAN_TOL:
        return conic_result(_outside_span(off), full_output)
    prog = socp_cone_program(grasp, P @ grasp_matrix(grasp)[list(rows)], e, cones)
    stated: list = []  # the cvxpy problem, stated once if a solver needs it

    def attempts():
        for name in dict.fromkeys((solver, *fallback)):
            if name in _DIRECT_SOLVERS:
                yield (name, *_DIRECT_SOLVERS[name](prog, _conic_options(name)))
                continue
            if not stated:
                stated.extend(socp_problem(grasp, P, e, rows))
            yield from _cvxpy_attempts(*stated, (name,))

    return conic_result(_first_optimal(attempts(), prog.bounded), full_output)


def socp_max_wrench_cvxpy(
    grasp: Grasp,
    direction,
    components: str = "all",
    torque_scale: float = 1.0,
    solver: str = "CLARABEL",
    full_output: bool = False,
    fallback=SOCP_FALLBACK_SOLVERS,
):
    """:func:`socp_max_wrench` stated in cvxpy and solved through it, every solver alike: the
    independent statement of the program that :func:`socp_cone_program` writes out (the
    cross-check of its cone data, and the path of any solver but Clarabel)."""
    rows = components_rows(components)
    d_hat, metric = unit_direction(direction, rows, torque_scale)
    cone_rows(grasp)  # refuses u^T M u friction, whatever d is
    P, e, off = task_equality(grasp, d_hat, rows, metric)
    if off > SPAN_TOL:
        return conic_result(_outside_span(off), full_output)
    problem, s = socp_problem(grasp, P, e, rows)
    bounded = grasp.max_normal_force is not None or grasp.max_total_normal_force is not None
    return conic_result(checked_solve(problem, s, bounded, solver, fallback), full_output)


def socp_problem(grasp: Grasp, P, e, rows):
    """The cvxpy problem of eq. (15) with exact cones, ``max s`` subject to ``(P G_r) f = s e``
    (:func:`fracgrasp.task_equality`'s ``P`` and ``e`` over ``rows``), the cones and the grasp's
    limits, and its variable ``s``."""
    import cvxpy as cp

    G = grasp_matrix(grasp)
    f = cp.Variable(G.shape[1])
    s = cp.Variable(nonneg=True)
    cones, normals, forces = _socp_cones(grasp, f)
    cons = [(P @ G[list(rows)]) @ f == s * e, *cones]
    if grasp.max_normal_force is not None:
        cons.append(normals <= grasp.max_normal_force)
    if grasp.max_total_normal_force is not None:
        cons.append(cp.sum(normals) <= grasp.max_total_normal_force)
    if grasp.actuator_limits is not None:
        act = grasp.actuation_matrix
        cons += [
            act @ forces <= grasp.actuator_limits[:, 1],
            act @ forces >= grasp.actuator_limits[:, 0],
        ]
    bounded = grasp.max_normal_force is not None or grasp.max_total_normal_force is not None
    if not bounded:
        cons.append(s <= 1.0)
    return cp.Problem(cp.Maximize(s), cons), s


def _socp_cones(grasp: Grasp, f):
    """Exact cone rows of each contact for the stacked variable ``f`` (the columns of ``G``).

    Isotropic Coulomb ``||f_tan|| <= mu f_n``; an :class:`fracgrasp.EllipticFriction` contact
    ``||(f_1 / mu_1, f_2 / mu_2)|| <= f_n`` in its principal axes; a soft finger adds its moment,
    ``||(f_tan / mu, m_n / gamma)|| <= f_n`` (MuJoCo's elliptic ``condim=4`` cone).
    Returns the constraints, the normal forces and the stacked ``[f_t, f_b, f_n]`` of every
    contact (the rows the actuation matrix acts on).
    """
    import cvxpy as cp

    cons, normals, forces, start = [], [], [], 0
    for c in grasp.contacts:
        fi = f[start : start + 3]
        fr = c.friction
        principal = getattr(fr, "principal_matrix", None)
        if principal is not None:  # EllipticFriction: diag(1 / mu_1, 1 / mu_2) V^T f_tan
            bound, tang, scale = fi[2], principal @ fi[:2], 1.0
        elif fr.mxy == 0 and fr.mxx == fr.myy:  # written mu f_n >= ||.||, so mu = 0 stays exact
            bound, tang, scale = fr.mxx * fi[2], fi[:2], fr.mxx
        else:
            raise ValueError(
                "socp_max_wrench needs isotropic or elliptic friction (the u^T M u limit of an "
                f"anisotropic model is not an ellipse), got {fr!r}"
            )
        if c.soft:
            tang = cp.hstack([tang, scale * f[start + 3] / c.torsion])
        cons.append(cp.SOC(bound, tang))
        normals.append(fi[2])
        forces.append(fi)
        start += 4 if c.soft else 3
    return cons, cp.hstack(normals), cp.hstack(forces)


def cone_rows(grasp: Grasp) -> tuple[list, list]:
    """Per contact, the rows of its exact cone ``||B f_i|| <= a . f_i`` over the contact's columns
    of ``G`` (``f_i = [f_t, f_b, f_n]``, and ``m_n`` for a soft finger): ``(a, B)`` pairs, as
    :func:`_socp_cones` states them in cvxpy.  Refuses friction with no exact cone (eq. 10)."""
    heads, tails = [], []
    for c in grasp.contacts:
        fr, width = c.friction, 4 if c.soft else 3
        principal = getattr(fr, "principal_matrix", None)
        a, B = np.zeros(width), np.zeros((3 if c.soft else 2, width))
        if principal is not None:  # EllipticFriction: diag(1 / mu_1, 1 / mu_2) V^T f_tan
            a[2], B[:2, :2], scale = 1.0, principal, 1.0
        elif fr.mxy == 0 and fr.mxx == fr.myy:  # written mu f_n >= ||.||, so mu = 0 stays exact
            a[2], B[0, 0], B[1, 1], scale = fr.mxx, 1.0, 1.0, fr.mxx
        else:
            raise ValueError(
                "socp_max_wrench needs isotropic or elliptic friction (the u^T M u limit of an "
                f"anisotropic model is not an ellipse), got {fr!r}"
            )
        if c.soft:
            B[2, 3] = scale * (1.0 / c.torsion)
        heads.append(a)
        tails.append(B)
    return heads, tails


@dataclass(frozen=True, eq=False)
class ConeProgram:
    """Eq. (15) with exact cones as Clarabel's data: minimise ``-s`` over ``x = [s, f]`` subject to
    ``A x + z = b``, ``z`` in ``zero`` equalities, ``nonneg`` inequalities and the second-order
    cones of sizes ``soc``, in that order (cvxpy's layout of :func:`socp_max_wrench_cvxpy`'s
    program: the same rows, columns and entries).

    Attributes
    ----------
    A : scipy.sparse.csc_array
    b : ndarray
    zero, nonneg : int
    soc : tuple of int
    bounded : bool
        A normal-force limit or budget bounds ``s`` (else ``s <= 1`` is a row, and a value at the
        cap means unbounded).
    """

    A: Any
    b: np.ndarray
    zero: int
    nonneg: int
    soc: tuple
    bounded: bool


def socp_cone_program(grasp: Grasp, PG: np.ndarray, e: np.ndarray, cones=None) -> ConeProgram:
    """The :class:`ConeProgram` of ``PG f = s e`` (:func:`fracgrasp.task_equality`'s rows times
    ``G``) within the grasp's exact cones (:func:`cone_rows`, computed when not given) and its
    limits: normal forces, budget, actuators, as :func:`socp_max_wrench_cvxpy` states them."""
    from scipy import sparse

    heads, tails = cone_rows(grasp) if cones is None else cones
    n = PG.shape[1] + 1
    starts = np.cumsum([0, *(a.size for a in heads)])
    normal_cols = 1 + starts[:-1] + 2
    force_cols = np.concatenate([1 + s0 + np.arange(3) for s0 in starts[:-1]])
    blocks = [np.hstack([e[:, None], -PG])]  # cvxpy: s e - PG f = 0
    rhs = [np.zeros(len(e))]
    ineq = [np.eye(1, n)[0] * -1.0]  # s >= 0 (its nonneg attribute)
    ineq_b = [0.0]
    if grasp.max_normal_force is not None:
        for col, limit in zip(normal_cols, grasp.max_normal_force, strict=True):
            ineq.append(np.eye(1, n, int(col))[0])
            ineq_b.append(float(limit))
    if grasp.max_total_normal_force is not None:
        row = np.zeros(n)
        row[normal_cols] = 1.0
        ineq.append(row)
        ineq_b.append(grasp.max_total_normal_force)
    if grasp.actuator_limits is not None:
        act = np.asarray(grasp.actuation_matrix)
        for sign, bound in (
            (1.0, grasp.actuator_limits[:, 1]),
            (-1.0, -grasp.actuator_limits[:, 0]),
        ):
            for r, lim in zip(act, bound, strict=True):
                row = np.zeros(n)
                row[force_cols] = sign * r
                ineq.append(row)
                ineq_b.append(float(lim))
    bounded = grasp.max_normal_force is not None or grasp.max_total_normal_force is not None
    if not bounded:
        ineq.append(np.eye(1, n)[0])
        ineq_b.append(1.0)
    blocks.append(np.array(ineq))
    rhs.append(np.array(ineq_b))
    for a, B, s0 in zip(heads, tails, starts[:-1], strict=True):
        block = np.zeros((1 + len(B), n))
        block[0, 1 + s0 : 1 + s0 + a.size] = -a
        block[1:, 1 + s0 : 1 + s0 + a.size] = -B
        blocks.append(block)
        rhs.append(np.zeros(len(block)))
    A = sparse.csc_array(np.vstack(blocks))
    soc = tuple(1 + len(B) for B in tails)
    return ConeProgram(A, np.concatenate(rhs), len(e), len(ineq), soc, bounded)


_CLARABEL_STATUS = {
    "Solved": "optimal",
    "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible",
    "DualInfeasible": "unbounded",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit",
    "MaxTime": "user_limit",
}
"""Clarabel's statuses by cvxpy's names for them (cvxpy's CLARABEL interface); any other status
is a solver error, as cvxpy reports it."""


def clarabel_solve(prog: ConeProgram, options: dict) -> tuple[str, float]:
    """Clarabel on ``prog`` with ``options`` (settings by name): ``(status, s)``, the status by
    cvxpy's name for it and ``s`` (NaN unless the status is optimal or inaccurate)."""
    import clarabel  # type: ignore[import-untyped]
    from scipy import sparse

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for name, value in options.items():
        setattr(settings, name, value)
    n = prog.A.shape[1]
    q = np.zeros(n)
    q[0] = -1.0
    cones = [clarabel.ZeroConeT(prog.zero), clarabel.NonnegativeConeT(prog.nonneg)]
    cones += [clarabel.SecondOrderConeT(k) for k in prog.soc]
    solution = clarabel.DefaultSolver(
        sparse.csc_array((n, n)), q, prog.A, prog.b, cones, settings
    ).solve()
    status = _CLARABEL_STATUS.get(str(solution.status), f"solver_error: Clarabel {solution.status}")
    if status in ("optimal", "optimal_inaccurate"):
        return status, float(solution.x[0])
    return status, math.nan


_SCS_STATUS = {
    1: "optimal",
    2: "optimal_inaccurate",
    -1: "unbounded",
    -6: "unbounded_inaccurate",
    -2: "infeasible",
    -7: "infeasible_inaccurate",
}
"""SCS's status values by cvxpy's names for them (cvxpy's SCS interface); any other is a solver
error."""


def scs_solve(prog: ConeProgram, options: dict) -> tuple[str, float]:
    """SCS on ``prog`` with ``options`` (keyword settings), as :func:`clarabel_solve`."""
    import scs  # type: ignore[import-untyped]

    q = np.zeros(prog.A.shape[1])
    q[0] = -1.0
    cones = {"z": prog.zero, "l": prog.nonneg, "q": list(prog.soc)}
    result = scs.solve({"A": prog.A, "b": prog.b, "c": q}, cones, verbose=False, **options)
    value = int(result["info"]["status_val"])
    status = _SCS_STATUS.get(
        value, f"solver_error: SCS status {value} ({result['info']['status']})"
    )
    if status in ("optimal", "optimal_inaccurate"):
        return status, float(result["x"][0])
    return status, math.nan


_DIRECT_SOLVERS = {"CLARABEL": clarabel_solve, "SCS": scs_solve}
"""The solvers :func:`socp_max_wrench` calls directly on its :class:`ConeProgram` (the data cvxpy
would pass them); any other goes through cvxpy."""


def pyramid_errors(
    grasp: Grasp, directions, n_sides, reference="socp", components: str = "all"
) -> np.ndarray:
    """Relative error of eq. (15) with ``n_s``-sided pyramids against a reference, ``(s_ns - s_ref) / s_ref``.

    Parameters
    ----------
    grasp : Grasp
        Its contacts, limits and pyramid construction (``conservative_cones``) are kept; only
        ``n_sides`` changes.
    directions : array_like (n_d, 6)
        Task directions ``[f; m]`` at O.
    n_sides : sequence of int
        Pyramid sides to study.
    reference : 'socp' or int
        ``'socp'``: the exact circular cones (:func:`socp_max_wrench`, isotropic friction only);
        an int: a dense conservative pyramid with that many sides (for anisotropic friction,
        which has no exact second-order cone).
    components : str
        As in :func:`fracgrasp.max_wrench`.

    Returns
    -------
    ndarray (len(n_sides), n_d)
        Negative where the pyramid loses wrench, positive where it claims more than the reference.

    Examples
    --------
    Twisting a cylinder needs friction along the pad's y axis, which falls between two
    generators of a 4-sided pyramid: it loses ``1 - cos(pi / 4)`` of the exact cone.

    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0, roll_rad=np.pi / 4)
    >>> err = pyramid_errors(g, [[0, 0, 0, 0, 0, 1.0]], [4])
    >>> round(float(err[0, 0]), 6), round(float(1 - np.cos(np.pi / 4)), 6)
    (-0.292893, 0.292893)
    """
    D = np.atleast_2d(np.asarray(directions, dtype=float))
    if reference == "socp":
        ref = np.array([socp_max_wrench(grasp, d, components) for d in D])
    elif (
        isinstance(reference, (int, np.integer))
        and not isinstance(reference, bool)
        and reference >= 3
    ):
        dense = grasp.with_limits(n_sides=int(reference), conservative_cones=True)
        ref = np.array([max_wrench(dense, d, components).value for d in D])
    else:
        raise ValueError(
            f"reference must be 'socp' or an integer number of sides >= 3, got {reference!r}"
        )
    out = np.empty((len(n_sides), len(D)))
    for i, n in enumerate(n_sides):
        g = grasp.with_limits(n_sides=n)
        prog = force_program(g)
        out[i] = [max_wrench(g, d, components, program=prog).value for d in D]
    with np.errstate(divide="ignore", invalid="ignore"):  # a failed reference stays NaN, not 0
        return np.where(ref > 0, (out - ref) / ref, np.where(np.isnan(ref), np.nan, 0.0))
