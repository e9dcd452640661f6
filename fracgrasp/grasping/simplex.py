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

On the numpy path, per-contact normal limits (each limit row the sum of one contact's columns, the
engine's common case) go to a **bounded-variable simplex** (:func:`_bounded_chunk`, generalised
upper bounds): each limit row keeps one basic variable of its contact out of the tableau, so a
pivot prices ``r - 1`` equality rows (plus the objective) instead of ``r - 1 + p``, and recomputes
its prices from the LP's data rather than updating a tableau; it starts from the best
generators by their objective where they make a well-conditioned basis (:func:`_crash`).  The
same pivoting rules, the same certificate (values recomputed from the final basis, feasible, no
improving column), the same HiGHS fallback; other limits (budgets, actuators) keep the tableau.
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

BOUNDED_CHUNK: int = 1_500_000
"""Elements of a chunk's data in the bounded-variable simplex (:func:`_bounded_chunk`)."""

REFRESH: int = 8
"""The bounded-variable simplex recomputes a working basis inverse of more than two rows from
the data every this many pivots (and at the end); in between it updates it (product form)."""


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
    mag = np.abs(rc)
    tol = PIVOT_TOL * np.maximum(mag[np.arange(B), np.argmax(mag, axis=1)], 1.0)
    positive = rc > tol[:, None]
    if bland:
        j = np.argmax(positive, axis=1)
    else:
        j = np.argmax(rc, axis=1)
    rows = np.arange(B)
    col = T[rows, :R, j]
    rhs = T[rows, :R, C]
    art = basis < 0
    tie, best = _ratio_ties(col, rhs, art)
    # among ties: artificials first (drive them out), then the largest pivot (stability) or,
    # under Bland's rule, the smallest basic index (no cycling)
    key = np.where(tie, basis if bland else -np.abs(col), np.inf)
    key = np.where(tie & art, -np.inf, key)
    i = np.argmin(key, axis=1)
    status = np.where(~positive.any(axis=1), 1, np.where(np.isinf(best), 2, 0))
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
    np.einsum("bi,bj->bij", col, prow, out=update)  # the outer products: 0.65 of multiply's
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
    # the numpy paths gather each chunk's rows when they solve it (not the batch's at once)
    index = np.arange(len(Wr)) if index is None else np.asarray(index, dtype=np.int64)
    B, (r, m) = len(index), Wr.shape[1:]
    A = np.broadcast_to(np.asarray(A, dtype=float), (B,) + np.shape(A)[-2:])
    b = np.broadcast_to(np.asarray(b, dtype=float), (B, A.shape[1]))
    d = np.asarray(d, dtype=float).reshape(B, r)
    out = np.full(B, np.nan)
    if kernels.enabled():
        return _compiled_reach(Wr, index, (A, b, d), max_pivots)
    sets = _gub_sets(A)
    if sets is not None:
        return _bounded_reach((Wr, index), (A, b, d), sets, max_pivots)
    per_lp = (r + A.shape[1]) * (m + A.shape[1] + 1) * 3
    step = max(1, CHUNK_ELEMENTS // per_lp)
    n_fb = 0
    for lo in range(0, B, step):
        sl = slice(lo, min(B, lo + step))
        out[sl], k = _simplex_chunk(Wr[index[sl]], A[sl], b[sl], d[sl], max_pivots)
        n_fb += k
    return out, n_fb


def _bounded_reach(rows, lps, sets, max_pivots):
    """:func:`simplex_reach` on the numpy path for per-contact normal limits
    (:func:`_bounded_chunk`), HiGHS for every LP it does not certify; ``rows = (Wr, index)``."""
    Wr, index = rows
    A, b, d = lps
    B, (r, m) = len(index), Wr.shape[1:]
    per_lp = r * (m + b.shape[1] + r)
    step = max(1, BOUNDED_CHUNK // per_lp)
    # the chunks' data (twice: dropping the stopped LPs copies it from one to the other) and
    # prices, allocated (and page-faulted) once for the batch
    n = min(B, step)
    space = (
        np.empty(n * per_lp),
        np.empty(n * per_lp),
        np.empty(n * per_lp // r),
        np.empty(n * per_lp // r),
    )
    out = np.full(B, np.nan)
    n_fb = 0
    for lo in range(0, B, step):
        sl = slice(lo, min(B, lo + step))
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            # a singular basis gives nan/inf values, which the certificate rejects (HiGHS then)
            out[sl], ok = _bounded_chunk(
                Wr[index[sl]], A[sl], b[sl], d[sl], sets, max_pivots, space
            )
        bad = np.nonzero(~ok)[0] + lo
        for k in bad:
            out[k] = _highs_one(Wr[index[k]], A[k], b[k], d[k])
        n_fb += bad.size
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
    held, spare = T.reshape(-1), np.empty(T.size)  # a drop copies the tableaux to the other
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
                to = _view(spare, (np.count_nonzero(alive),) + T.shape[1:])
                T = np.take(T, np.nonzero(alive)[0], axis=0, out=to, mode="clip")
                held, spare = spare, held
                basis, j, i, open_ = basis[alive], j[alive], i[alive], open_[alive]
                alive = alive[alive]
            if not alive.any():
                break
        _pivot(T, basis, j, i, scratch, alive)
    bad = np.nonzero(~certified)[0]
    for k in bad:
        s[k] = _highs_one(Wr[k], A[k], b[k], d[k])
    return s, int(bad.size)


def _gub_sets(A) -> np.ndarray | None:
    """Row of each column when the limits ``A`` (B, p, m) are one positive entry per column, the
    same rows in every LP (per-contact normal limits), else None."""
    if A.shape[0] == 0 or A.shape[1] == 0:
        return None
    nz = A[0] != 0
    if A.shape[1] == 0 or not np.all(nz.sum(axis=0) == 1) or np.any(A[0][nz] <= 0):
        return None
    if A.strides[0] != 0 and not np.array_equal(A != 0, np.broadcast_to(nz, A.shape)):
        return None
    return np.argmax(nz, axis=0)


def _inverse(Bm: np.ndarray) -> np.ndarray:
    """Inverses of a stack of small matrices (closed form up to 2 x 2; nan where singular)."""
    R = Bm.shape[-1]
    if R == 1:
        with np.errstate(divide="ignore"):
            return 1.0 / Bm
    if R == 2:
        a, b, c, e = Bm[:, 0, 0], Bm[:, 0, 1], Bm[:, 1, 0], Bm[:, 1, 1]
        out = np.empty_like(Bm)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_det = 1.0 / (a * e - b * c)
            out[:, 0, 0], out[:, 0, 1] = e * inv_det, -b * inv_det
            out[:, 1, 0], out[:, 1, 1] = -c * inv_det, a * inv_det
        return out
    sign, _ = np.linalg.slogdet(Bm)
    bad = ~(np.abs(sign) > 0)  # exactly singular (LU's zero pivot): no inverse, nan
    if bad.any():
        Bm = np.where(bad[:, None, None], np.eye(R), Bm)
    try:
        out = np.linalg.inv(Bm)
    except np.linalg.LinAlgError:  # pragma: no cover - slogdet's LU saw no zero pivot
        out = np.full_like(Bm, np.nan)
        for k in range(len(Bm)):
            try:
                out[k] = np.linalg.inv(Bm[k])
            except np.linalg.LinAlgError:
                pass
    out[bad] = np.nan
    return out


def _bounded_data(Wr, A, d, sets, p, out=None):
    """The data ``X`` (B, R+1, C) of :func:`_bounded_chunk`: the ``R = r - 1`` equality rows and
    the objective over the generators (scaled to a unit entry in their limit row), one zero
    column per limit row (its slack), the artificials' unit columns and one zero column; in
    ``out`` (flat, at least ``X.size``) if given."""
    B, r, m = Wr.shape
    R = r - 1
    Q = _complement(d)
    n_var = m + p
    if out is None:
        X = np.zeros((B, R + 1, n_var + R + 1))
    else:
        X = _view(out, (B, R + 1, n_var + R + 1))
        X.fill(0.0)
    E = X[:, :R, :m]
    E[...] = np.matmul(Q.transpose(0, 2, 1), Wr)
    E *= 1.0 / np.maximum(np.abs(E).max(axis=2, keepdims=True), 1e-300)  # row scaling only
    X[:, R, :m] = np.matmul(d[:, None, :], Wr)[:, 0]
    unit = A[:, sets, np.arange(m)]
    if not np.all(unit == 1.0):
        X[:, :, :m] /= unit[:, None, :]  # alpha' = a alpha: a unit entry in its limit row
    X[:, np.arange(R), n_var + np.arange(R)] = 1.0
    return X


def _view(flat: np.ndarray, shape: tuple) -> np.ndarray:
    """The leading ``prod(shape)`` elements of a flat buffer as an array of that shape."""
    return flat[: math.prod(shape)].reshape(shape)


def _bounded_prices(X, cols, set_of, F, inv=None, work=None):
    """Working basis inverse, basic values ``x`` and reduced costs ``rc`` (over the generators
    and slacks) of every tableau, from the data ``X`` and the basic columns ``cols``: the keys'
    ``Xk`` (n, R+1, p+1, the dummy's zero last) and the working variables' ``Xw`` (n, R+1, R)
    with their sets ``sw``; ``inv``, the working basis inverse if known.  ``work``, two flat
    arrays of at least ``n (C - R - 1)`` elements, holds the columns' prices and their keys'
    (``rc`` then lives in the first until the next call), so that a pivot does not allocate
    (and page-fault) arrays the size of the chunk's data; the same numbers as without."""
    Xk, Xw, sw = cols
    n, R1, C = X.shape
    R, p = R1 - 1, F.shape[1]
    at = (np.arange(n) * (R1 * (p + 1)))[:, None, None] + (np.arange(R1) * (p + 1))[None, :, None]
    Xb = Xw - Xk.reshape(-1)[at + sw[:, None, :]]  # working columns less their sets' keys
    inv = _inverse(Xb[:, :R]) if inv is None else inv
    x = -np.einsum("bij,bj->bi", inv, np.einsum("brp,bp->br", Xk[:, :R, :p], F))
    pim = np.ones((n, R1))
    pim[:, :R] = -np.einsum("bj,bji->bi", Xb[:, R], inv)
    n_var = C - R - 1
    g_out = k_out = None
    if work is not None:
        g_out, k_out = _view(work[0], (n, n_var)), _view(work[1], (n, n_var))
    g = np.einsum("bir,bi->br", X[:, :, :n_var], pim, out=g_out)  # c - pi . a of every column
    gk = np.einsum("bip,bi->bp", Xk, pim)  # the keys' (the dummy's 0)
    keys = np.take(gk, set_of[:n_var], axis=1, out=k_out, mode="clip")  # "raise" buffers out
    rc = np.subtract(g, keys, out=g)  # less each column's key's
    return inv, x, rc


def _crash(X, basis, set_of, m):
    """Start the tableaux whose ``R`` best generators (by their objective, greedily among the
    ``3 R`` best, each kept when at least a tenth of it lies outside the span of those before)
    are well conditioned from those generators instead of the artificials: at ``alpha = 0``
    any nonsingular working basis with the slacks as keys is feasible, and the ``R``
    degenerate pivots that would drive the artificials out are saved.  Returns the working
    basis inverses."""
    wb, Xw, sw = basis
    B, R1, _ = X.shape
    R = R1 - 1
    K = min(m, 3 * R)
    order = _best_first(X[:, R, :m], K)
    flat = X.reshape(-1)
    base = (np.arange(B) * X[0].size)[:, None, None] + (np.arange(R1) * X.shape[2])[None, :, None]
    cand = flat[base[:, :R] + order[:, None, :]]  # (B, R, K)
    norm0 = np.sqrt(np.einsum("brk,brk->bk", cand, cand))
    res = cand
    taken = np.zeros((B, K), dtype=bool)
    pick = np.zeros((B, R), dtype=np.int64)
    ok = np.ones(B, dtype=bool)
    rows = np.arange(B)
    for k in range(R):
        norm = np.sqrt(np.einsum("brk,brk->bk", res, res))
        good = (norm > 0.1 * norm0) & (norm0 > 0) & ~taken
        first = np.argmax(good, axis=1)
        ok &= good[rows, first]
        pick[:, k] = first
        taken[rows, first] = True
        q = res[rows, :, first] / np.where(ok, norm[rows, first], 1.0)[:, None]
        res -= q[:, :, None] * np.einsum("br,brk->bk", q, res)[:, None, :]
    cols = np.take_along_axis(order, pick, axis=1)
    Xc = flat[base + cols[:, None, :]]  # (B, R+1, R): the chosen columns
    inv = _inverse(Xc[:, :R])
    cond = np.abs(inv).max(axis=(1, 2)) * np.abs(Xc[:, :R]).max(axis=(1, 2))
    ok &= np.isfinite(cond) & (cond < 1e6)
    wb[ok] = cols[ok]
    sw[ok] = set_of[cols[ok]]
    Xw[ok] = Xc[ok]
    inv[~ok] = np.eye(R)  # the artificials' unit columns
    return inv


def _best_first(c: np.ndarray, K: int) -> np.ndarray:
    """Indices of the ``K`` largest entries of each row of ``c`` (B, m), largest first, ties by
    index (a stable argsort of ``-c``): ``K`` passes of argmax, each masking its pick, which
    cost a tenth of the row sort for the crash's ``K = 3 R`` of up to 15."""
    if K > 16:
        return np.argsort(-c, axis=1, kind="stable")[:, :K]
    work = np.array(c, dtype=float)
    out = np.empty((c.shape[0], K), dtype=np.int64)
    at = np.arange(c.shape[0]) * c.shape[1]
    flat = work.reshape(-1)
    for k in range(K):
        out[:, k] = np.argmax(work, axis=1)
        flat[at + out[:, k]] = -np.inf
    return out


def _entering(rc, wb, n_var):
    """Dantzig's entering column of each tableau, its reduced cost and the zero tolerance
    (``rc`` is overwritten with ``-inf`` on the working basic variables)."""
    n = rc.shape[0]
    lo = rc[np.arange(n), np.argmin(rc, axis=1)]  # argmin and a gather: 4x a row's min
    rc.reshape(-1)[(np.arange(n)[:, None] * n_var + wb)[wb < n_var]] = -np.inf
    j = np.argmax(rc, axis=1)
    hi = rc[np.arange(n), j]
    return j, hi, PIVOT_TOL * np.maximum(np.maximum(hi, -lo), 1.0)


def _update_inverse(inv, y, i, where):
    """The working basis inverses after the pivots just chosen (``R > 2``; product form):
    ``where = (w, same, other, q, sw, jset)`` as :func:`_bounded_chunk` sorts them."""
    w, same, other, q, sw, jset = where
    if same.size:  # key of the entering one's set: its working columns less the entering one
        u = (sw[same] == jset[same, None]).astype(float)
        uB = np.einsum("br,brc->bc", u, inv[same])
        inv[same] += (
            y[same, :, None]
            * uB[:, None, :]
            / (1.0 - np.einsum("br,br->b", u, y[same]))[:, None, None]
        )
    if other.size:  # a working one became its set's key: its set's others less its column
        u = (sw[other] == jset[other, None]).astype(float)
        u[np.arange(other.size), q] = 0.0
        inv[other, q] += np.einsum("br,brc->bc", u, inv[other])
        y[other, q] += np.einsum("br,br->b", u, y[other])
    rows = np.concatenate([w, other])
    at = np.concatenate([i[w], q]) if other.size else i[w]
    if rows.size:  # the entering column in place of position ``at``
        yr = y[rows]
        piv = yr[np.arange(rows.size), at]
        prow = inv[rows, at] / piv[:, None]
        yr[np.arange(rows.size), at] -= 1.0
        inv[rows] -= yr[:, :, None] * prow[:, None, :]


def _bounded_chunk(Wr, A, b, d, sets, max_pivots, space=None):
    """:func:`_simplex_chunk` for per-contact normal limits, each limit row an upper bound on the
    sum of its contact's columns (generalised upper bounds, Dantzig & Van Slyke 1967).

    Each limit row keeps one basic variable of its contact, its *key* (the slack at the start),
    out of the tableau: ``alpha_key = b_i - (the contact's other basic columns)``, so the working
    basis holds only the ``r - 1`` equality rows.  Every pivot is one pivot of the full simplex
    (the same entering rule, the same ratio test over the basic variables and the keys, the same
    tie-breaks), and recomputes its basis inverse, prices and values from the LP's data, so no
    round-off accumulates from pivot to pivot.  ``space``, four flat arrays (two of at least
    the data's size, two of the prices', :func:`_bounded_reach`), holds the data and the prices
    (allocated here if None).  Returns ``(s, certified)``."""
    B, r, m = Wr.shape
    p, R = b.shape[1], r - 1
    n_var = m + p
    if space is None:
        size = B * r * (n_var + r)
        space = (np.empty(size), np.empty(size), np.empty(size // r), np.empty(size // r))
    held, spare, *work = space  # the data lives in ``held``; a drop copies it to ``spare``
    X = _bounded_data(Wr, A, d, sets, p, held)
    set_of = np.concatenate([sets, np.arange(p), np.full(R + 1, p)])  # set p: no limit row
    keys = np.empty((B, p + 1), dtype=np.int64)
    keys[:, :p] = m + np.arange(p)
    keys[:, p] = X.shape[2] - 1
    wb = np.broadcast_to(n_var + np.arange(R), (B, R)).copy()
    Xk = np.zeros((B, R + 1, p + 1))  # the slacks' and the dummy's columns: zero
    Xw = np.zeros((B, R + 1, R))
    Xw[:, np.arange(R), np.arange(R)] = 1.0  # the artificials' unit columns
    sw = np.full((B, R), p)
    inv = _crash(X, (wb, Xw, sw), set_of, m)
    F = np.array(b, dtype=float)
    s = np.full(B, np.nan)
    certified = np.zeros(B, dtype=bool)
    scale = np.maximum(np.abs(F).max(axis=1), 1.0)
    open_ = np.arange(B)
    alive = np.ones(B, dtype=bool)
    set_ids = np.arange(p)
    set_ids_c = np.arange(R + 1) * X.shape[2]  # row offsets of a column in one tableau
    pending = np.zeros(B, dtype=bool)  # stopped optimal, not yet certified
    for it in range(max_pivots):
        bland = it >= max_pivots // 2
        n = len(open_)
        rows = np.arange(n)
        fresh = R <= 2 or (it % REFRESH == 0 and it > 0)  # the crash's inverse at the start
        inv, x, rc = _bounded_prices(X, (Xk, Xw, sw), set_of, F, None if fresh else inv, work)
        basic_w = wb < n_var
        j, hi, tol = _entering(rc, wb, n_var)
        optimal = hi <= tol
        if bland:  # the first improving column
            j = np.argmax(rc > tol[:, None], axis=1)
        set_j = set_of[j]
        xj = X.reshape(-1)[(rows * X[0].size)[:, None] + (set_ids_c + j[:, None])]  # entering
        ae = xj[:, :R] - Xk[rows, :R, set_j]
        y = np.einsum("bij,bj->bi", inv, ae)
        in_set = (sw[:, :, None] == set_ids).astype(float)  # (n, R, p)
        rate = (set_j[:, None] == set_ids) - np.einsum("br,brp->bp", y, in_set)
        x_key = F - np.einsum("br,brp->bp", x, in_set)
        col = np.concatenate([y, rate], axis=1)
        val = np.concatenate([x, x_key], axis=1)
        art = np.concatenate([~basic_w, np.zeros((n, p), dtype=bool)], axis=1)
        tie, best = _ratio_ties(col, val, art)
        basic = np.concatenate([wb, keys[:, :p]], axis=1)
        key = np.where(tie, basic if bland else -np.abs(col), np.inf)
        key = np.where(tie & art, -np.inf, key)
        i = np.argmin(key, axis=1)
        status = np.where(optimal, 1, np.where(np.isinf(best), 2, 0))
        done = (status != 0) & alive
        if np.any(done):
            unb = done & (status == 2)
            s[open_[unb]], certified[open_[unb]] = math.inf, True
            if R <= 2:  # these prices came from a fresh inverse: certify them now
                k = np.nonzero(done & (status == 1))[0]
                sol = (X[k, R], wb[k], keys[k], x[k], x_key[k], hi[k], tol[k])
                _bounded_record((s, certified), open_[k], sol, scale)
            else:  # certified together, with a fresh inverse, when they are dropped
                pending |= done & (status == 1)
            alive &= ~done
            last = not alive.any()
            if last or 8 * np.count_nonzero(~alive) >= alive.size:
                _bounded_finish(
                    (s, certified),
                    (X, (Xk, Xw, sw), wb, keys, F),
                    pending,
                    (open_, scale, set_of),
                )
                pending[:] = False
            if last:
                break
            if 8 * np.count_nonzero(~alive) >= alive.size:  # drop them in bulk: fewer copies
                pending = pending[alive]
                to = _view(spare, (np.count_nonzero(alive),) + X.shape[1:])
                X = np.take(X, np.nonzero(alive)[0], axis=0, out=to, mode="clip")
                held, spare = spare, held
                keys, wb, F, open_ = keys[alive], wb[alive], F[alive], open_[alive]
                Xk, Xw, sw, inv, y = Xk[alive], Xw[alive], sw[alive], inv[alive], y[alive]
                j, i, status, set_j, xj = j[alive], i[alive], status[alive], set_j[alive], xj[alive]
                alive = alive[alive]
        go = alive & (status == 0)
        # leaving: a working basic variable (position i < R), or the key of set i - R
        w = np.nonzero(go & (i < R))[0]
        wb[w, i[w]], sw[w, i[w]], Xw[w, :, i[w]] = j[w], set_j[w], xj[w]
        jset = i - R
        k_leave = go & (i >= R)
        same = np.nonzero(k_leave & (set_j == jset))[0]  # the entering one: its set's new key
        keys[same, jset[same]], Xk[same, :, jset[same]] = j[same], xj[same]
        other = np.nonzero(k_leave & (set_j != jset))[0]  # a working one of that set: its key
        q = np.argmax(sw[other] == jset[other, None], axis=1)
        if R > 2:
            _update_inverse(inv, y, i, (w, same, other, q, sw, jset))
        if other.size:
            keys[other, jset[other]] = wb[other, q]
            Xk[other, :, jset[other]] = Xw[other, :, q]
            wb[other, q], sw[other, q], Xw[other, :, q] = j[other], set_j[other], xj[other]
    else:  # the budget spent: the open ones go to HiGHS, the stopped ones are certified
        _bounded_finish(
            (s, certified), (X, (Xk, Xw, sw), wb, keys, F), pending, (open_, scale, set_of)
        )
    return s, certified


def _bounded_finish(out, state, opt, where):
    """Values and certificates of the tableaux ``opt`` that stopped optimal: the basic values and
    reduced costs recomputed from the data with a fresh basis inverse, ``s`` from those values,
    certified when they are feasible and (``R > 2``, whose inverse is updated between refreshes)
    no reduced cost is positive."""
    s, certified = out
    X, cols, wb, keys, F = state
    open_, scale, set_of = where
    opt = np.nonzero(opt)[0]
    if not opt.size:
        return
    R, p = wb.shape[1], F.shape[1]
    n_var = X.shape[2] - R - 1
    cols = tuple(a[opt] for a in cols)
    X, wb, keys, F = X[opt], wb[opt], keys[opt], F[opt]
    _, x, rc = _bounded_prices(X, cols, set_of, F)
    _, hi, tol = _entering(rc, wb, n_var)
    in_set = cols[2][:, :, None] == np.arange(p)
    x_key = F - np.einsum("br,brp->bp", x, in_set.astype(float))
    _bounded_record(out, open_[opt], (X[:, R], wb, keys, x, x_key, hi, tol), scale)


def _bounded_record(out, lps, sol, scale):
    """``s`` and the certificate of the optimal LPs ``lps`` from their final basis: ``sol`` is
    their objective row ``c``, working basis, keys, basic and key values, largest reduced cost
    and its zero tolerance (:func:`_entering`), all from a basis inverse fresh from the data."""
    s, certified = out
    c, wb, keys, x, x_key, hi, tol = sol
    if not lps.size:
        return
    n_var = c.shape[1] - wb.shape[1] - 1
    cb = np.take_along_axis(c, wb, axis=1)
    ck = np.take_along_axis(c, keys[:, : x_key.shape[1]], axis=1)
    s[lps] = np.einsum("br,br->b", cb, x) + np.einsum("bp,bp->b", ck, x_key)
    tol_x = 1e-9 * scale[lps][:, None]
    art = wb >= n_var
    certified[lps] = (
        (hi <= tol)
        & np.all(np.isfinite(x), axis=1)
        & np.all(np.where(art, np.abs(x) <= tol_x, x >= -tol_x), axis=1)
        & np.all(x_key >= -tol_x, axis=1)
    )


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


def _ratio_ties(col: np.ndarray, val: np.ndarray, art: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ratio test of every LP of a batch: the rows ``(B, R)`` whose ratio ``val / col`` ties the
    smallest, and that smallest ratio ``(B,)`` (inf: unbounded).  An artificial basic variable with
    a usable pivot counts as ratio 0; a pivot below ``PIVOT_TOL`` of the column's largest entry is
    not usable."""
    rows = np.arange(len(col))
    mag = np.abs(col)  # the row maxima by argmax and a gather: a third of numpy's on short rows
    big = mag > PIVOT_TOL * np.maximum(mag[rows, np.argmax(mag, axis=1)][:, None], 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(art & big, 0.0, np.where(~art & big & (col > 0), val / col, np.inf))
    ratio = np.maximum(ratio, 0.0)
    best = ratio[rows, np.argmin(ratio, axis=1)][:, None]  # argmin: a NaN's if a row has one
    return ratio <= best + 1e-12 * np.maximum(np.abs(best), 1.0), best[:, 0]
