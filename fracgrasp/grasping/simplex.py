"""A batched primal simplex for eq. (15): thousands of small LPs advanced together in numpy.

Each LP is ``max s`` subject to ``W_r alpha = s d``, ``A alpha <= b``, ``alpha >= 0`` (the program of
:func:`fracgrasp.force_program` along one direction), with ``s`` eliminated: ``s = d . W_r alpha``
for a unit ``d`` and ``Q^T W_r alpha = 0`` for an orthonormal complement ``Q`` of ``d``
(Householder).  All tableaux of a batch live in one array and pivot together (Dantzig's rule,
then Bland's after half the pivot budget, so degenerate LPs cannot cycle); the artificial
variables of the homogeneous equality rows start basic at zero and are driven out first.  An LP
that stops optimal has its primal values recomputed from its final basis and checked; one that
is not certified within the budget is re-solved by HiGHS, so the batch never returns an
unchecked number.  :func:`fracgrasp.grasping.engine.max_wrench_batch` uses it for budgets, actuator limits
(eq. 12-13) and six prescribed rows beyond two contacts.

The rows must be independent: the engine passes ``(P W_r, P d)`` with ``P`` from
:func:`fracgrasp.grasping.quality.task_rows`, the rows :func:`fracgrasp.max_wrench` solves.  The raw
rows of two tips are dependent (no torque about their line); a tip moved 1e-9..1e-4 m off an
antipodal pair leaves a combination of entries ~1e-7 that the tableau's row scaling lifts to
unit size, an extra constraint of round-off that only ``s = 0`` satisfied.

With numba installed (and ``FRACGRASP_NUMBA`` not ``0``), each LP of a batch runs compiled,
tableau to certificate, by :func:`fracgrasp.grasping.kernels.simplex_solve`: the same rules and
tolerances, the same numbers to round-off.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linprog

from . import kernels

__all__ = ["simplex_reach"]

PIVOT_TOL: float = 1e-9
"""Relative size of a pivot element or a reduced cost that counts as nonzero in the simplex."""

MAX_PIVOTS: int = 200
"""Pivot budget per batch; LPs still open after it are re-solved one by one with HiGHS."""

CHUNK_ELEMENTS: int = 2_000_000
"""Largest temporary array (elements) a chunk of a batch may allocate (memory, not accuracy); the
engine's support path uses the same budget (2e6 was the fastest on the 2-core machine)."""


def _complement(d: np.ndarray) -> np.ndarray:
    """Orthonormal complements ``Q`` (B, r, r-1) of unit rows ``d`` (B, r), by Householder."""
    B, r = d.shape
    j = np.argmax(np.abs(d), axis=1)
    sign = np.sign(d[np.arange(B), j])
    v = d * sign[:, None]
    v[np.arange(B), j] -= 1.0  # H e_j = sign * d with H = I - 2 v v^T / |v|^2
    vv = np.einsum("br,br->b", v, v)
    H = np.broadcast_to(np.eye(r), (B, r, r)).copy()
    ok = vv > 1e-30
    H[ok] -= 2.0 * v[ok, :, None] * v[ok, None, :] / vv[ok, None, None]
    keep = np.ones((B, r), dtype=bool)
    keep[np.arange(B), j] = False
    return H.transpose(0, 2, 1)[keep].reshape(B, r - 1, r).transpose(0, 2, 1)


def _tableau(Wr, A, b, d):
    """Initial tableaux (B, R+1, C+1), basis (B, R) (-1: artificial) and the objective ``c``."""
    B, r, m = Wr.shape
    p = A.shape[-2]
    Q = _complement(d)
    E = np.einsum("brk,brm->bkm", Q, Wr)
    E /= np.maximum(np.abs(E).max(axis=2, keepdims=True), 1e-300)  # row scaling only
    c = np.einsum("br,brm->bm", d, Wr)
    R, C = r - 1 + p, m + p
    T = np.zeros((B, R + 1, C + 1))
    T[:, : r - 1, :m] = E
    T[:, r - 1 : R, :m] = A
    T[:, r - 1 : R, m:C] = np.eye(p)
    T[:, r - 1 : R, C] = b
    T[:, R, :m] = c
    basis = np.concatenate(
        [np.full((B, r - 1), -1), np.broadcast_to(m + np.arange(p), (B, p))], axis=1
    )
    return T, basis, c


def _pivot_rules(T, basis, bland: bool):
    """Entering column, leaving row and status (0 open, 1 optimal, 2 unbounded) of each tableau."""
    B, R1, C1 = T.shape
    R, C = R1 - 1, C1 - 1
    rc = T[:, R, :C]
    tol = PIVOT_TOL * np.maximum(np.abs(rc).max(axis=1), 1.0)
    positive = rc > tol[:, None]
    if bland:
        j = np.argmax(positive, axis=1)
    else:
        j = np.argmax(rc, axis=1)
    rows = np.arange(B)
    col = T[rows, :R, j]
    rhs = T[rows, :R, C]
    art = basis < 0
    big = np.abs(col) > PIVOT_TOL * np.maximum(np.abs(col).max(axis=1, keepdims=True), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(art & big, 0.0, np.where(~art & big & (col > 0), rhs / col, np.inf))
    ratio = np.maximum(ratio, 0.0)
    best = ratio.min(axis=1, keepdims=True)
    tie = ratio <= best + 1e-12 * np.maximum(np.abs(best), 1.0)
    # among ties: artificials first (drive them out), then the largest pivot (stability) or,
    # under Bland's rule, the smallest basic index (no cycling)
    key = np.where(tie, basis if bland else -np.abs(col), np.inf)
    key = np.where(tie & art, -np.inf, key)
    i = np.argmin(key, axis=1)
    status = np.where(~positive.any(axis=1), 1, np.where(np.isinf(best[:, 0]), 2, 0))
    return j, i, status


def _pivot(T, basis, j, i, scratch, alive):
    """One pivot of every tableau that is ``alive``; the others stay as they are (a zero update).
    ``scratch`` (at least T's size) holds the rank-one update, so that no pivot allocates (and
    page-faults) an array the size of the batch's tableaux."""
    rows = np.arange(T.shape[0])
    piv = np.where(alive, T[rows, i, j], 1.0)
    prow = T[rows, i, :] / piv[:, None]
    col = np.where(alive[:, None], T[rows, :, j], 0.0)
    update = scratch.reshape(-1)[: T.size].reshape(T.shape)
    np.multiply(col[:, :, None], prow[:, None, :], out=update)
    T -= update
    T[rows, i, :] = prow
    basis[rows, i] = np.where(alive, j, basis[rows, i])


def _certify(T0, lps, basis, c, b_rows):
    """Primal values recomputed from the final basis of optimal tableaux ``lps`` (rows of the
    initial tableaux ``T0``): ``(s, ok)``."""
    B, R = basis.shape
    art = basis < 0
    # the basis matrix: column q is T0's column basis[q], or e_q for row q's artificial
    struct = T0[
        lps[:, None, None], np.arange(R)[None, :, None], np.where(art, 0, basis)[:, None, :]
    ]
    Bm = np.where(art[:, None, :], np.eye(R)[None], struct)
    try:
        x = np.linalg.solve(Bm, b_rows[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        return np.full(B, np.nan), np.zeros(B, dtype=bool)
    m = c.shape[1]  # only the generators have a cost; slacks and artificials have none
    cost = np.where(basis < m, np.take_along_axis(c, np.clip(basis, 0, m - 1), axis=1), 0.0)
    s = np.einsum("bi,bi->b", np.where(art, 0.0, cost), x)
    scale = np.maximum(np.abs(b_rows).max(axis=1), 1.0)
    ok = np.all(x >= -1e-9 * scale[:, None], axis=1) & np.all(
        ~art | (np.abs(x) <= 1e-9 * scale[:, None]), axis=1
    )
    return s, ok


def _highs_one(Wr, A, b, d) -> float:
    """One LP of the batch by HiGHS, on the rows the batch was given (the engine's task rows).

    ``alpha = 0`` is feasible, so an end other than optimal or unbounded is numerical: it is run
    again without presolve, as :func:`fracgrasp.max_wrench` does."""
    m = Wr.shape[1]
    cost = np.zeros(m + 1)
    cost[-1] = -1.0
    lp = {
        "A_ub": np.hstack([A, np.zeros((A.shape[0], 1))]) if A.shape[0] else None,
        "b_ub": b if A.shape[0] else None,
        "A_eq": np.hstack([Wr, -d[:, None]]),
        "b_eq": np.zeros(Wr.shape[0]),
        "bounds": [(0, None)] * m + [(0, None)],
        "method": "highs",
    }
    options = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
    res = linprog(cost, options=options, **lp)
    if res.status not in (0, 3):
        res = linprog(cost, options={**options, "presolve": False}, **lp)
    if res.status == 3:
        return math.inf
    return float(res.x[-1]) if res.status == 0 else math.nan


def simplex_reach(Wr, A, b, d, max_pivots: int = MAX_PIVOTS, index=None) -> tuple[np.ndarray, int]:
    """Eq. (15) for a batch of LPs by a vectorised primal simplex, HiGHS for any it cannot certify.

    Parameters
    ----------
    Wr : ndarray (B, r, m)
        Independent rows of the primitive wrenches (metric applied), one matrix per LP: the
        prescribed rows where they are independent, else mapped by ``P`` of
        :func:`fracgrasp.grasping.quality.task_rows` (with ``d`` mapped likewise).
    A : ndarray (p, m) or (B, p, m)
        Limit rows ``A alpha <= b``.
    b : ndarray (p,) or (B, p)
        Their bounds, ``>= 0`` (``alpha = 0`` is feasible).
    d : ndarray (B, r)
        Unit directions (same metric).
    max_pivots : int
        Pivot budget (:data:`MAX_PIVOTS`).
    index : ndarray of int (B,), optional
        LP ``k`` takes the rows ``Wr[index[k]]`` (then ``Wr`` is (S, r, m), one per distinct
        set, and ``B = len(index)``): many directions share a set's rows without copies.

    Returns
    -------
    s : ndarray (B,)
        ``max s`` (``inf`` when unbounded).
    n_fallback : int
        How many LPs HiGHS solved.

    Examples
    --------
    Two contacts squeezing a 1 cm cylinder, mu 0.5, 10 N each, twisting about its axis:

    >>> from fracgrasp.grasping.grasp import antipodal_grasp, primitive_wrenches
    >>> from fracgrasp.grasping.quality import force_program
    >>> prog = force_program(antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=8))
    >>> s, n = simplex_reach(prog.W[None, 3:], prog.A_ub, prog.b_ub, np.array([[0, 0, 1.0]]))
    >>> round(float(s[0]), 9), n
    (0.1, 0)
    """
    Wr = np.asarray(Wr, dtype=float)
    if index is not None and kernels.enabled():
        return _compiled_reach(Wr, np.asarray(index, dtype=np.int64), (A, b, d), max_pivots)
    if index is not None:
        Wr = Wr[np.asarray(index)]
    B, r, m = Wr.shape
    A = np.broadcast_to(np.asarray(A, dtype=float), (B,) + np.shape(A)[-2:])
    b = np.broadcast_to(np.asarray(b, dtype=float), (B, A.shape[1]))
    d = np.asarray(d, dtype=float).reshape(B, r)
    out = np.full(B, np.nan)
    if kernels.enabled():
        return _compiled_reach(Wr, np.arange(B), (A, b, d), max_pivots)
    per_lp = (r + A.shape[1]) * (m + A.shape[1] + 1) * 3
    step = max(1, CHUNK_ELEMENTS // per_lp)
    n_fb = 0
    for lo in range(0, B, step):
        sl = slice(lo, min(B, lo + step))
        out[sl], k = _simplex_chunk(Wr[sl], A[sl], b[sl], d[sl], max_pivots)
        n_fb += k
    return out, n_fb


def _simplex_chunk(Wr, A, b, d, max_pivots):
    T, basis, c = _tableau(Wr, A, b, d)
    T0 = T.copy()
    B, R1, _ = T.shape
    r = Wr.shape[1]
    b_rows = np.concatenate([np.zeros((B, r - 1)), b], axis=1)
    s = np.full(B, np.nan)
    open_ = np.arange(B)  # the LP of each tableau in T
    alive = np.ones(B, dtype=bool)  # tableaux still pivoting (the others wait to be dropped)
    certified = np.zeros(B, dtype=bool)
    scratch = np.empty(T.size)
    for it in range(max_pivots):
        j, i, status = _pivot_rules(T, basis, bland=it >= max_pivots // 2)
        done = (status != 0) & alive
        if np.any(done):
            fin = open_[done]
            unb = status[done] == 2
            s[fin[unb]] = math.inf
            certified[fin[unb]] = True
            opt = np.nonzero(done)[0][~unb]
            if opt.size:
                lps = open_[opt]
                val, ok = _certify(T0, lps, basis[opt], c[lps], b_rows[lps])
                s[lps] = val
                certified[lps] = ok
            alive &= ~done
            if 8 * np.count_nonzero(~alive) >= alive.size:  # drop them in bulk: fewer copies
                T, basis, j, i, open_ = T[alive], basis[alive], j[alive], i[alive], open_[alive]
                alive = alive[alive]
            if not alive.any():
                break
        _pivot(T, basis, j, i, scratch, alive)
    bad = np.nonzero(~certified)[0]
    for k in bad:
        s[k] = _highs_one(Wr[k], A[k], b[k], d[k])
    return s, int(bad.size)


def _compiled_reach(Wr, index, lps, max_pivots):
    """:func:`simplex_reach` by :func:`fracgrasp.grasping.kernels.simplex_solve` (tableau, pivots
    and certificate compiled, one LP at a time); HiGHS for every LP it leaves open."""
    B, r = len(index), Wr.shape[1]
    A = np.broadcast_to(np.asarray(lps[0], dtype=float), (B,) + np.shape(lps[0])[-2:])
    b = np.broadcast_to(np.asarray(lps[1], dtype=float), (B, A.shape[1]))
    d = np.ascontiguousarray(np.asarray(lps[2], dtype=float).reshape(B, r))
    idx = np.zeros((B, 2), dtype=np.int64)
    idx[:, 0] = index
    if A.strides[0] == 0 and b.strides[0] == 0:  # one set of limits for the whole batch
        A_u, b_u = A[:1], b[:1]
    else:
        A_u, b_u, idx[:, 1] = A, b, np.arange(B)
    s, status = kernels.simplex_solve(
        np.ascontiguousarray(Wr),
        np.ascontiguousarray(A_u),
        np.ascontiguousarray(b_u),
        idx,
        d,
        int(max_pivots),
        PIVOT_TOL,
    )
    bad = np.nonzero(status == 0)[0]
    for k in bad:
        s[k] = _highs_one(Wr[index[k]], A[k], b[k], d[k])
    return s, int(bad.size)
