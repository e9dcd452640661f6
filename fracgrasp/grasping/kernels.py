"""Compiled inner loops of the batch engine (issue 21 §5): numba when it is installed, else none.

Three loops dominate :func:`fracgrasp.grasping.engine.max_wrench_batch` and each is written here
once more, one LP or one projected set at a time, as plain loops that numba compiles:

* :func:`simplex_solve` -- the LPs of :mod:`fracgrasp.grasping.simplex`, one at a time: the same
  tableau (Householder complement, row scaling), the same pivots (Dantzig's rule, then Bland's
  after half the budget; the same ratio test, ties and tolerances, operation by operation) and
  the same certificate (the basic values solved again from the original columns, here by
  Gaussian elimination instead of LAPACK), so both paths return the same numbers to round-off
  (1e-15 relative on the benchmarks, 1e-12 by test) and, like it, leave to HiGHS every LP they
  cannot certify.
* :func:`planar_reach` -- the support-function ray shooting of
  :func:`fracgrasp.grasping.engine.support_reach` for sums of planar polygons (point contacts
  seen through their moments, or forces of coplanar pads), fused per set: the planes and the
  flat-sum check (:func:`thin_normals`' rule, which stands for the numpy path's 3 x 3
  eigendecomposition), the polygon edges, the facet normals of edge pairs scaled by ``1 / h(a)``
  (the polar points) and ``s(d) = 1 / max_j a_j . d / h(a_j)`` per direction, without the
  ``(G, n_d, J)`` temporaries of the numpy path.  Only the facets of the sum are built and reach
  the loop over the directions (an edge pair when its normal points out of both edges, a test
  that splits into one sign per edge, so that no other pair is evaluated; the planes): exactly
  Qhull's facets on the two-contact map of benchmarks/bench_limit.py (61.1 a set, against the
  132 that :func:`fracgrasp.grasping.engine.support_flops` assumes).  Its loops are laid out for
  LLVM's vectoriser (scratch rows at constant distances, every vectorised loop padded to
  :data:`LANE` entries so that no scalar remainder runs, branch-free compaction, four facets per
  pass over the directions) and compiled without fast-math, so every decision is the written
  arithmetic's.

numba is the optional dependency ``fast`` (``pip install fracgrasp[fast]``).  Without it, or with
the environment variable ``FRACGRASP_NUMBA=0``, :func:`enabled` is False and the engine takes its
numpy path.  numba itself is imported by the first :func:`enabled` that is True (or by
:func:`warm`), not by this module: its import costs about 0.75 s of CPU, a third of
``import fracgrasp``, which a process that never runs the engine (a validation, most tests) need
not pay.  That call turns the functions here into numba dispatchers (read them as
``kernels.name`` after :func:`enabled`, never ``from kernels import name``); each is compiled on
its first call and cached on disk (``cache=True``: next to this file, or under
``NUMBA_CACHE_DIR``), so a later process loads it instead of compiling.
"""

from __future__ import annotations

import importlib.util
import os
import threading
import time
from typing import Any

import numpy as np

__all__ = [
    "LANE",
    "ROW",
    "available",
    "enabled",
    "fill_points",
    "planar_facets",
    "planar_reach",
    "simplex_solve",
    "thin_normals",
    "warm",
]

numba: Any = None
"""The numba module once :func:`enabled` or :func:`warm` has loaded it; None before, or without it."""

_INSTALLED = importlib.util.find_spec("numba") is not None  # the optional dependency ``fast``
_TO_COMPILE: dict[str, bool] = {}  # functions below that numba compiles -> with its reference
# counting (:func:`_jit`) or without (:func:`_jit_views`)
_LOCK = threading.Lock()

ENV_SWITCH = "FRACGRASP_NUMBA"
"""Environment variable: ``0`` sends the engine down its numpy path even when numba is installed."""


def available() -> bool:
    """True when numba is installed (the optional dependency ``fast``), loaded or not."""
    return _INSTALLED


def enabled() -> bool:
    """True when the compiled loops are used: numba imports and ``FRACGRASP_NUMBA`` is not ``0``
    (read at each call, so a test or a benchmark can switch paths in one process).  The first
    True loads numba and the dispatchers (:func:`_load`)."""
    return os.environ.get(ENV_SWITCH, "1").strip() != "0" and _load()


def _load() -> bool:
    """Import numba and replace each function of :data:`_TO_COMPILE` by its dispatcher, once;
    False without numba (or with an installation that does not import)."""
    global numba, _INSTALLED
    if numba is not None or not _INSTALLED:
        return numba is not None
    with _LOCK:
        if numba is None:
            try:
                import numba as nb  # third-party, on first use: see the module docstring
            except ImportError:  # installed but broken: the numpy path serves
                _INSTALLED = False
                return False
            space = globals()
            for name, nrt in _TO_COMPILE.items():  # all rebound before any compiles
                # _nrt is a target option of numba's CPU target that its type stubs do not list
                jit = nb.njit(cache=True, nogil=True, _nrt=nrt)  # type: ignore[call-overload]
                space[name] = jit(space[name])
            numba = nb
    return True


def warm() -> float:
    """Compile (or load from the disk cache) every loop here on tiny inputs; the seconds it took.

    A cold cache costs tens of seconds of compilation (about 50 s at load 6 on the 2-core
    machine, most of it :func:`simplex_solve`), a warm one about a second; a test run that
    starts several processes at once can call this once before them, so that they load the
    cache instead of each compiling it.  Without numba it returns 0 and does nothing.
    """
    t0 = time.perf_counter()
    if not _load():
        return 0.0
    rng = np.random.default_rng(0)
    W, A = rng.normal(size=(1, 3, 6)), np.abs(rng.normal(size=(1, 2, 6)))
    d = np.array([[0.6, 0.8, 0.0]])
    simplex_solve(W, A, np.ones((1, 2)), np.zeros((1, 2), dtype=np.int64), d, 20, 1e-9)
    P = rng.normal(size=(2, 2, 4, 3))
    P[..., 2] = 0.0  # two planar contacts (one plane: a flat sum, answered NaN)
    thin_normals(P[0], 1e-9)
    edges = np.array([[[0, 1], [1, 2], [2, 3], [3, 0]]] * 2, dtype=np.int64)
    # the directions as the engine passes them (the sets sharing them: read-only, a zero
    # stride) and contiguous, and the points as it hands them over (their set axis inner)
    shared = np.broadcast_to(d, (2, 1, 3))
    for D in (shared, np.ascontiguousarray(shared)):
        planar_reach(P, edges, np.array([4, 4]), D, 1e-9)
    planar_facets(P, edges, np.array([4, 4]), 1e-9)
    X = np.swapaxes(rng.normal(size=(3, 2, 3)), 0, 1)
    for points in (X, np.ascontiguousarray(X)):
        fill_points(P, 0, points)
    return time.perf_counter() - t0


def _jit(fn):
    """Mark ``fn`` for ``numba.njit(cache=True, nogil=True)`` (done by :func:`_load`); until then,
    or without numba, it is the plain function (slow, used by no caller: the engine checks
    :func:`enabled` first)."""
    _TO_COMPILE[fn.__name__] = True
    return fn


def _jit_views(fn):
    """:func:`_jit` without numba's reference counting (``_nrt=False``), for a loop that only
    reads and writes arrays its caller owns: it allocates no array and returns none (numbers
    only), so none of its views can outlive their base.  numba otherwise counts every view
    (each ``Pg[m]``, ``poly[j]``, every array passed on) with atomic increments and decrements,
    about a tenth of :func:`planar_reach`'s time on the two-contact map."""
    _TO_COMPILE[fn.__name__] = False
    return fn


@_jit_views
def _rules(T, basis, bland, tol_pivot, col, ratio):  # pragma: no cover - compiled
    """Entering column ``j``, leaving row ``i`` and status (0 open, 1 optimal, 2 unbounded) of one
    tableau, as :func:`fracgrasp.grasping.simplex._pivot_rules` decides them.

    Dantzig's column is the first largest reduced cost, taken when it is above the tolerance
    (``tol_pivot * max(max_k |rc_k|, 1)``): both come from one pass over the objective row,
    in four interleaved maxima (a maximum does not depend on the order, and ties go to the
    smaller index, so the column is the one a single scan picks).  Bland's column (the first
    above the tolerance) needs a second pass.  Each row's ratio is computed once, into
    ``ratio``."""
    R1, C1 = T.shape
    R, C = R1 - 1, C1 - 1
    b0, b1, b2, b3 = 0.0, 0.0, 0.0, 0.0  # max |rc|, per lane
    v0, v1, v2, v3 = -np.inf, -np.inf, -np.inf, -np.inf  # largest rc per lane, and its column
    k0, k1, k2, k3 = -1, -1, -1, -1
    C4 = C - C % 4
    for k in range(0, C4, 4):
        x0, x1, x2, x3 = T[R, k], T[R, k + 1], T[R, k + 2], T[R, k + 3]
        b0, b1, b2, b3 = max(b0, abs(x0)), max(b1, abs(x1)), max(b2, abs(x2)), max(b3, abs(x3))
        k0 = k if x0 > v0 else k0
        v0 = x0 if x0 > v0 else v0
        k1 = k + 1 if x1 > v1 else k1
        v1 = x1 if x1 > v1 else v1
        k2 = k + 2 if x2 > v2 else k2
        v2 = x2 if x2 > v2 else v2
        k3 = k + 3 if x3 > v3 else k3
        v3 = x3 if x3 > v3 else v3
    for k in range(C4, C):
        x0 = T[R, k]
        b0 = max(b0, abs(x0))
        k0 = k if x0 > v0 else k0
        v0 = x0 if x0 > v0 else v0
    big_rc = max(max(b0, b1), max(b2, b3))
    best_rc, j = v0, k0  # the lanes' winners: the largest, ties to the smaller column
    for v, kk in ((v1, k1), (v2, k2), (v3, k3)):
        if v > best_rc or (v == best_rc and kk >= 0 and (j < 0 or kk < j)):
            best_rc, j = v, kk
    tol = tol_pivot * max(big_rc, 1.0)
    if not best_rc > tol:
        return 0, 0, 1
    if bland:
        for k in range(C):
            if T[R, k] > tol:
                j = k
                break
    cmax = 0.0
    for r in range(R):
        col[r] = T[r, j]
        cmax = max(cmax, abs(col[r]))
    thresh = tol_pivot * max(cmax, 1e-300)
    best = np.inf
    for r in range(R):
        ratio[r] = _ratio(T, basis, col, r, thresh, C)
        best = min(best, ratio[r])
    if best == np.inf:
        return j, 0, 2
    edge = best + 1e-12 * max(abs(best), 1.0)
    i = -1
    key_i = np.inf
    for r in range(R):
        if ratio[r] <= edge:
            if basis[r] < 0:
                key = -np.inf
            elif bland:
                key = float(basis[r])
            else:
                key = -abs(col[r])
            if i < 0 or key < key_i:
                i, key_i = r, key
    return j, i, 0


@_jit_views
def _ratio(T, basis, col, r, thresh, C):  # pragma: no cover - compiled
    """The ratio test's entry of row ``r``: 0 for a big artificial, ``rhs / col`` for a big
    positive ``col``, else inf; clipped at 0 (numpy's ``np.maximum(ratio, 0)``)."""
    big = abs(col[r]) > thresh
    if basis[r] < 0 and big:
        return 0.0
    if basis[r] >= 0 and big and col[r] > 0:
        return max(T[r, C] / col[r], 0.0)
    return np.inf


@_jit_views
def _pivot(Tb, bb, i, j, col, prow):  # pragma: no cover - compiled
    """One pivot on row ``i``, column ``j`` (the numpy ``_pivot``, entry by entry)."""
    R1, C1 = Tb.shape
    piv = Tb[i, j]
    for k in range(C1):
        prow[k] = Tb[i, k] / piv
    for r in range(R1):
        col[r] = Tb[r, j]
    for r in range(R1):
        c = col[r]
        for k in range(C1):
            Tb[r, k] -= c * prow[k]
    for k in range(C1):
        Tb[i, k] = prow[k]
    bb[i] = j


@_jit_views
def _tableau_one(W, A, bvec, d, work):  # pragma: no cover - compiled
    """Fill the tableau ``T`` (R + 1, C + 1) of ``work`` (:func:`_simplex_scratch`) as
    :func:`fracgrasp.grasping.simplex._tableau` does for one LP (Householder complement of ``d``,
    row-scaled ``Q^T W``, limits, slacks, objective ``d^T W``) and its basis (``-1``:
    artificial), with the Householder vector and matrix in its ``v`` and ``H`` (each entry
    computed once)."""
    T, basis, v, H = work[0], work[9], work[5], work[6]
    r, m = W.shape
    p = A.shape[0]
    R, C = r - 1 + p, m + p
    T[:, :] = 0.0
    jd = 0
    for k in range(r):
        if abs(d[k]) > abs(d[jd]):
            jd = k
    sign = np.sign(d[jd])
    for k in range(r):
        v[k] = d[k] * sign
    v[jd] -= 1.0
    vv = 0.0
    for k in range(r):
        vv += v[k] * v[k]
    for q in range(r):  # H = I - 2 v v^T / |v|^2
        for k in range(r):
            H[q, k] = (1.0 if k == q else 0.0) - (2.0 * v[k] * v[q] / vv if vv > 1e-30 else 0.0)
    row = 0
    for q in range(r):  # the columns of H other than jd
        if q == jd:
            continue
        for c in range(m):
            acc = 0.0
            for k in range(r):
                acc += H[q, k] * W[k, c]
            T[row, c] = acc
        big = 0.0
        for c in range(m):
            big = max(big, abs(T[row, c]))
        big = max(big, 1e-300)
        for c in range(m):
            T[row, c] /= big
        row += 1
    for k in range(p):
        for c in range(m):
            T[r - 1 + k, c] = A[k, c]
        T[r - 1 + k, m + k] = 1.0
        T[r - 1 + k, C] = bvec[k]
    for c in range(m):
        acc = 0.0
        for k in range(r):
            acc += d[k] * W[k, c]
        T[R, c] = acc
    for k in range(R):
        basis[k] = -1 if k < r - 1 else m + k - (r - 1)


@_jit_views
def _certify_one(T0, T, basis, r, Bm, x):  # pragma: no cover - compiled
    """``(s, ok)`` of an optimal tableau from its final basis, as the numpy ``_certify``: the
    basic primal values solved from the original columns (Gaussian elimination, partial
    pivoting), nonnegative and artificials zero within 1e-9 of ``max(|b|, 1)``; ``Bm`` (R, R)
    and ``x`` (R,) are scratch."""
    R1, C1 = T.shape
    R, C = R1 - 1, C1 - 1
    for k in range(R):
        x[k] = T0[k, C] if k >= r - 1 else 0.0
    scale = 1.0
    for k in range(R):
        scale = max(scale, abs(x[k]))
    for q in range(R):
        c = basis[q]
        for k in range(R):
            Bm[k, q] = (1.0 if k == q else 0.0) if c < 0 else T0[k, c]
    for q in range(R):  # elimination with partial pivoting
        piv = q
        for k in range(q + 1, R):
            if abs(Bm[k, q]) > abs(Bm[piv, q]):
                piv = k
        if Bm[piv, q] == 0.0:
            return np.nan, False
        if piv != q:
            for c in range(R):
                Bm[q, c], Bm[piv, c] = Bm[piv, c], Bm[q, c]
            x[q], x[piv] = x[piv], x[q]
        for k in range(q + 1, R):
            f = Bm[k, q] / Bm[q, q]
            if f != 0.0:
                for c in range(q, R):
                    Bm[k, c] -= f * Bm[q, c]
                x[k] -= f * x[q]
    for q in range(R - 1, -1, -1):
        acc = x[q]
        for c in range(q + 1, R):
            acc -= Bm[q, c] * x[c]
        x[q] = acc / Bm[q, q]
    s = 0.0
    ok = True
    for q in range(R):
        c = basis[q]
        if c >= 0:
            s += T0[R, c] * x[q]
            ok = ok and x[q] >= -1e-9 * scale
        else:
            ok = ok and abs(x[q]) <= 1e-9 * scale
    return s, ok


@_jit
def simplex_solve(W, A, b, idx, d, max_pivots, tol_pivot):  # pragma: no cover - compiled
    """Eq. (15) for a batch of LPs, one at a time: tableau, pivots and certificate compiled.

    Parameters
    ----------
    W : ndarray (n_W, r, m)
        Distinct independent rows (as :func:`fracgrasp.grasping.simplex.simplex_reach` takes them).
    A : ndarray (n_A, p, m) and b : ndarray (n_A, p)
        Distinct limit rows.
    idx : ndarray of int64 (B, 2)
        LP ``k`` is ``W[idx[k, 0]]`` with ``A[idx[k, 1]]``, ``b[idx[k, 1]]``.
    d : ndarray (B, r)
        Unit directions.
    max_pivots : int
    tol_pivot : float

    Returns
    -------
    s : ndarray (B,)
        ``max s`` where ``status`` is 1, ``inf`` where it is 2.
    status : ndarray of int64 (B,)
        1 optimal and certified, 2 unbounded, 0 to be re-solved (budget spent, or a basis that
        the certificate rejects).
    """
    B = idx.shape[0]
    work = _simplex_scratch(W.shape[1], A.shape[1], W.shape[2])
    s = np.full(B, np.nan)
    status = np.zeros(B, dtype=np.int64)
    for k in range(B):  # one LP at a time, in a loop without reference counting
        s[k], status[k] = _solve_one(
            W[idx[k, 0]], A[idx[k, 1]], b[idx[k, 1]], d[k], work, max_pivots, tol_pivot
        )
    return s, status


@_jit
def _simplex_scratch(r, p, m):  # pragma: no cover - compiled
    """Scratch of :func:`_solve_one` for LPs of ``r`` rows, ``p`` limits and ``m`` columns:
    ``(T, T0, col, prow, ratio, v, H, Bm, x, basis)``."""
    R1, C1 = r - 1 + p + 1, m + p + 1
    R = R1 - 1
    return (
        np.empty((R1, C1)),
        np.empty((R1, C1)),
        np.empty(R1),
        np.empty(C1),
        np.empty(R),
        np.empty(r),
        np.empty((r, r)),
        np.empty((R, R)),
        np.empty(R),
        np.empty(R, dtype=np.int64),
    )


@_jit_views
def _solve_one(W, A, b, d, work, max_pivots, tol_pivot):  # pragma: no cover - compiled
    """``(s, status)`` of one LP of :func:`simplex_solve`: tableau, pivots, certificate."""
    T, T0, col, prow, ratio, Bm, x, basis = (
        work[0],
        work[1],
        work[2],
        work[3],
        work[4],
        work[7],
        work[8],
        work[9],
    )
    _tableau_one(W, A, b, d, work)
    for r in range(T.shape[0]):  # the original tableau, for the certificate
        for c in range(T.shape[1]):
            T0[r, c] = T[r, c]
    st = 0
    for it in range(max_pivots):
        j, i, st = _rules(T, basis, it >= max_pivots // 2, tol_pivot, col, ratio)
        if st != 0:
            break
        _pivot(T, basis, i, j, col, prow)
    if st == 2:
        return np.inf, 2
    if st == 1:
        val, ok = _certify_one(T0, T, basis, W.shape[0], Bm, x)
        if ok:
            return val, 1
    return np.nan, 0


# -- the planar support functions ------------------------------------------------------------------
# The loops below keep their per-edge and per-direction values in rows of one scratch vector ``S``
# of width ROW, ``S[row * ROW + q]``: every access of a loop over ``q`` then sits at a constant
# distance from every other, so LLVM vectorises the loop without runtime alias checks (separate
# arrays, or rows of a 2-D array of run-time width, left the loops scalar).  Every loop that LLVM
# vectorises runs over a multiple of LANE entries, the rows zero-padded beyond their length: the
# vector body then does all the work, and the scalar remainder loop (up to LANE - 1 entries, as
# slow per entry as a whole vector) never runs; a padded edge is the zero vector (no facet with
# any edge), a padded facet the zero polar point, a padded direction zero (its maximum is never
# read).  No fast-math flag is set: every operation is IEEE in the written order, so each
# decision (an edge kept, a facet, a flat set) is the one the written arithmetic makes, the same
# in every run.
ROW = 256
"""Width of a scratch row: the most pyramid edges per contact (``2 n_s``, so ``n_s <= 128``) that
:func:`planar_reach` takes; the engine sends larger pyramids down the numpy path."""

LANE = 8
"""Loop counts of the vectorised loops are padded to a multiple of this (the doubles of an
AVX-512 register; a multiple of AVX2's 4)."""

# rows of the polygon stage, per contact (the first nine are what it keeps, compacted)
_V0, _V1, _V2, _S0, _S1, _S2, _N0, _N1, _N2, _OFF, _HI, _LO, _OK, _IDX = range(14)
# rows of the edge-pair stage: one side's edges of contact j (turned) and their start points,
# then per pair of edges the facet normal, its height and the other contacts' part of it
# and the indices of contact i's edges on side +1 and on side -1
_B0, _B1, _B2, _T0, _T1, _T2, _A0, _A1, _A2, _H, _ACC, _TOP, _SP, _SM = range(14, 28)
# rows of the direction stage
_D0, _D1, _D2, _BEST = range(28, 32)
_N_ROWS = 32


@_jit_views
def _padded(n):  # pragma: no cover - compiled
    """``n`` rounded up to a multiple of :data:`LANE`."""
    return (n + LANE - 1) // LANE * LANE


@_jit_views
def _thin_one(X, tol):  # pragma: no cover - compiled
    """``(n0, n1, n2, planar, length, scale, longest)`` of one point set ``X`` (V, 3): see
    :func:`thin_normals`; ``length`` is ``|x_a x x_b|`` of the normal's two points (0 when the
    set is on a line), ``scale`` the largest ``|x_c|`` and ``longest`` the largest ``|x|^2``."""
    V = X.shape[0]
    scale, a, best = 0.0, 0, -1.0
    for k in range(V):
        nrm = X[k, 0] ** 2 + X[k, 1] ** 2 + X[k, 2] ** 2
        if nrm > best:
            best, a = nrm, k
        for c in range(3):
            scale = max(scale, abs(X[k, c]))
    n0, n1, n2, big = 0.0, 0.0, 1.0, -1.0
    for k in range(V):
        c0 = X[a, 1] * X[k, 2] - X[a, 2] * X[k, 1]
        c1 = X[a, 2] * X[k, 0] - X[a, 0] * X[k, 2]
        c2 = X[a, 0] * X[k, 1] - X[a, 1] * X[k, 0]
        size = c0 * c0 + c1 * c1 + c2 * c2
        if size > big:
            big, n0, n1, n2 = size, c0, c1, c2
    length = np.sqrt(big)
    cross = length
    if length <= 1e-300 or length <= 1e-12 * best:
        # all on a line through the origin: planar; any normal to it will do
        cross = 0.0
        x0, x1, x2 = X[a, 0], X[a, 1], X[a, 2]
        if abs(x0) <= abs(x1) and abs(x0) <= abs(x2):
            n0, n1, n2 = 0.0, -x2, x1
        elif abs(x1) <= abs(x2):
            n0, n1, n2 = -x2, 0.0, x0
        else:
            n0, n1, n2 = -x1, x0, 0.0
        length = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        if length <= 1e-300:
            n0, n1, n2, length = 0.0, 0.0, 1.0, 1.0
    n0, n1, n2 = n0 / length, n1 / length, n2 / length
    resid = 0.0
    for k in range(V):
        resid = max(resid, abs(n0 * X[k, 0] + n1 * X[k, 1] + n2 * X[k, 2]))
    return n0, n1, n2, resid <= tol * max(scale, 1e-300), cross, scale, best


@_jit
def thin_normals(X, tol):  # pragma: no cover - compiled
    """Per point set ``X[g]`` (V, 3): a unit normal of the plane through the origin that holds it
    when it is planar, and whether it is (every ``|n . x| <= tol * max |x_c|``).

    The normal is ``x_a x x_b`` of the longest point ``x_a`` and the point ``x_b`` that makes the
    largest cross product with it (exact for a planar set, up to round-off); a set on one line
    (or the origin alone) is planar with any normal.  It stands for the smallest eigenvector of
    ``sum x x^T`` that the numpy path takes (``_plane`` and ``_off_plane`` of the engine), at a
    fraction of the cost; both agree on every set that is planar or 3-D beyond the tolerance.

    Returns
    -------
    normals : ndarray (G, 3)
    planar : ndarray of bool (G,)
    """
    G = X.shape[0]
    normals = np.zeros((G, 3))
    planar = np.zeros(G, dtype=np.bool_)
    for g in range(G):
        n0, n1, n2, planar[g] = _thin_one(X[g], tol)[:4]
        normals[g, 0], normals[g, 1], normals[g, 2] = n0, n1, n2
    return normals, planar


@_jit_views
def _surely_solid(Pg, plane, cross, tol, scale, big):  # pragma: no cover - compiled
    """True when the union of the contacts' points ``Pg`` (n_c, V, 3) is 3-D by more than
    :func:`_thin_one`'s tolerance for *every* normal, so that its flat-sum check, whatever normal
    it picks, finds the set not planar (False: undecided, run the check).  ``scale`` and ``big``
    are the largest ``|x_c|`` and ``|x|^2`` of all the points (:func:`_thin_one`'s, per contact).

    Contact 0's normal ``plane`` is ``(x_a x x_b) / cross``; with any point ``y`` of the others,
    ``|det(x_a, x_b, y)| = cross |plane . y|``, and for every unit ``n`` whose plane holds all
    points within ``r``, expanding the determinant along the ``n`` components bounds it by
    ``3 r M^2`` (``M`` the longest point).  So ``cross |plane . y| > 6 tol scale M^2`` (twice the
    bound: round-off in ``plane`` is ~1e-16) leaves every residual above ``tol scale``."""
    if cross <= 0.0:
        return False
    n_c, V = Pg.shape[0], Pg.shape[1]
    off = 0.0
    for m in range(1, n_c):
        for k in range(V):
            off = max(
                off, abs(plane[0] * Pg[m, k, 0] + plane[1] * Pg[m, k, 1] + plane[2] * Pg[m, k, 2])
            )
    return cross * off > 6.0 * tol * scale * big


@_jit_views
def _plane_heights(Pg, i, n0, n1, n2):  # pragma: no cover - compiled
    """The heights ``h(n) = sum_m max_k n . Pg[m, k]`` and ``h(-n)`` over the contacts ``m`` other
    than ``i`` (``Pg`` (n_c, V, 3), vertex 0 the origin, so each term is at least 0), in one
    pass: ``max_k (-n) . x = -min_k n . x`` exactly, negation being exact."""
    h_plus, h_minus = 0.0, 0.0
    for m in range(Pg.shape[0]):
        if m == i:
            continue
        top, low = -np.inf, np.inf
        for k in range(Pg.shape[1]):
            v = n0 * Pg[m, k, 0] + n1 * Pg[m, k, 1] + n2 * Pg[m, k, 2]
            top, low = max(top, v), min(low, v)
        h_plus, h_minus = h_plus + top, h_minus - low
    return h_plus, h_minus


@_jit_views
def _polygon(X, edges, n_edges, plane, S, out):  # pragma: no cover - compiled
    """Edges of one contact's planar image polygon (``_polygon_edges`` of the engine).

    ``X`` (V, 3) are the points (the origin first), ``edges[:n_edges]`` the source pyramid's.
    An edge is kept when every point lies on one side of it within the plane (1e-9 of the
    largest distance); its in-plane normal ``nu = v x plane`` is turned to point out.  Writes
    the kept edges' vectors, start points and normals into rows 0-8 of ``out`` (10, E') and in
    row 9 the sign ``sigma`` that turned the normal (``nu = sigma v x plane``), compacted and
    zero-padded to a multiple of :data:`LANE`, and returns how many it kept."""
    V = X.shape[0]
    Ep = _padded(n_edges)
    pl0, pl1, pl2 = plane[0], plane[1], plane[2]
    for e in range(n_edges):
        a, b = edges[e, 0], edges[e, 1]
        x0, x1, x2 = X[a, 0], X[a, 1], X[a, 2]
        v0, v1, v2 = X[b, 0] - x0, X[b, 1] - x1, X[b, 2] - x2
        n0 = v1 * pl2 - v2 * pl1
        n1 = v2 * pl0 - v0 * pl2
        n2 = v0 * pl1 - v1 * pl0
        S[_N0 * ROW + e], S[_N1 * ROW + e], S[_N2 * ROW + e] = n0, n1, n2
        S[_OFF * ROW + e] = x0 * n0 + x1 * n1 + x2 * n2
    for e in range(n_edges, Ep):  # the padding: the zero edge (never kept, below)
        S[_N0 * ROW + e], S[_N1 * ROW + e], S[_N2 * ROW + e], S[_OFF * ROW + e] = 0.0, 0.0, 0.0, 0.0
    for e in range(Ep):
        S[_HI * ROW + e], S[_LO * ROW + e] = -np.inf, np.inf
    V4 = V - V % 4
    for k in range(0, V4, 4):  # the side test, vectorised over the edges, four points a pass
        x00, x01, x02 = X[k, 0], X[k, 1], X[k, 2]
        x10, x11, x12 = X[k + 1, 0], X[k + 1, 1], X[k + 1, 2]
        x20, x21, x22 = X[k + 2, 0], X[k + 2, 1], X[k + 2, 2]
        x30, x31, x32 = X[k + 3, 0], X[k + 3, 1], X[k + 3, 2]
        for e in range(Ep):
            m0, m1, m2 = S[_N0 * ROW + e], S[_N1 * ROW + e], S[_N2 * ROW + e]
            off = S[_OFF * ROW + e]
            hi, lo = S[_HI * ROW + e], S[_LO * ROW + e]
            side = (m0 * x00 + m1 * x01 + m2 * x02) - off
            hi, lo = (side if side > hi else hi), (side if side < lo else lo)
            side = (m0 * x10 + m1 * x11 + m2 * x12) - off
            hi, lo = (side if side > hi else hi), (side if side < lo else lo)
            side = (m0 * x20 + m1 * x21 + m2 * x22) - off
            hi, lo = (side if side > hi else hi), (side if side < lo else lo)
            side = (m0 * x30 + m1 * x31 + m2 * x32) - off
            hi, lo = (side if side > hi else hi), (side if side < lo else lo)
            S[_HI * ROW + e], S[_LO * ROW + e] = hi, lo
    for k in range(V4, V):  # the points left over, one a pass
        x0, x1, x2 = X[k, 0], X[k, 1], X[k, 2]
        for e in range(Ep):
            n_x = S[_N0 * ROW + e] * x0 + S[_N1 * ROW + e] * x1 + S[_N2 * ROW + e] * x2
            side = n_x - S[_OFF * ROW + e]
            hi, lo = S[_HI * ROW + e], S[_LO * ROW + e]
            S[_HI * ROW + e] = side if side > hi else hi
            S[_LO * ROW + e] = side if side < lo else lo
    for e in range(Ep):
        hi, lo = S[_HI * ROW + e], S[_LO * ROW + e]
        tol = 1e-9 * (hi if hi > -lo else -lo)
        inner = hi <= tol  # every point behind nu: nu points out
        valid = (inner | (lo >= -tol)) & (e < n_edges)
        S[_OK * ROW + e] = (1.0 if inner else -1.0) if valid else 0.0
    kept = 0
    for e in range(n_edges):  # indices first: a compacting copy of nine rows stalled on stores
        S[_IDX * ROW + kept] = e
        kept += 1 if S[_OK * ROW + e] != 0.0 else 0
    for t in range(kept):  # the kept edges, from the points again (no gather of nine rows)
        e = int(S[_IDX * ROW + t])
        a, b = edges[e, 0], edges[e, 1]
        sgn = S[_OK * ROW + e]
        x0, x1, x2 = X[a, 0], X[a, 1], X[a, 2]
        out[0, t], out[1, t], out[2, t] = X[b, 0] - x0, X[b, 1] - x1, X[b, 2] - x2
        out[3, t], out[4, t], out[5, t] = x0, x1, x2
        out[6, t] = sgn * S[_N0 * ROW + e]
        out[7, t] = sgn * S[_N1 * ROW + e]
        out[8, t] = sgn * S[_N2 * ROW + e]
        out[9, t] = sgn
    for t in range(kept, _padded(kept)):
        for r in range(10):
            out[r, t] = 0.0
    return kept


@_jit_views
def _one_side(Pj, Kj, normal_i, side, S):  # pragma: no cover - compiled
    """Copy into rows ``_B0.._T2`` of ``S`` the kept edges of contact j (``Pj`` (10, E), as
    :func:`_polygon` writes them) on one ``side`` (+1 or -1) of the pair stage, zero-padded to a
    multiple of :data:`LANE`; returns how many.

    With ``w = e_j . n_i`` (``n_i`` contact i's plane) and ``sigma_j`` the sign that turned the
    edge's normal out, an edge is on side ``-sigma_j sign(w)`` (none when ``w = 0``) and is
    stored turned by ``sign(w)`` (see :func:`_set_facets` for why).  Branch-free: every edge is
    written at the next free column, which only an edge on the side takes."""
    n0, n1, n2 = normal_i[0], normal_i[1], normal_i[2]
    n = 0
    for q in range(Kj):
        w = Pj[0, q] * n0 + Pj[1, q] * n1 + Pj[2, q] * n2
        turn = 1.0 if w > 0 else -1.0
        S[_B0 * ROW + n], S[_B1 * ROW + n] = turn * Pj[0, q], turn * Pj[1, q]
        S[_B2 * ROW + n] = turn * Pj[2, q]
        S[_T0 * ROW + n], S[_T1 * ROW + n], S[_T2 * ROW + n] = Pj[3, q], Pj[4, q], Pj[5, q]
        n += 1 if (w != 0.0) & (-Pj[9, q] * turn == side) else 0
    for q in range(n, _padded(n)):  # the padding: zero edges at the origin (zero normals)
        S[_B0 * ROW + q], S[_B1 * ROW + q], S[_B2 * ROW + q] = 0.0, 0.0, 0.0
        S[_T0 * ROW + q], S[_T1 * ROW + q], S[_T2 * ROW + q] = 0.0, 0.0, 0.0
    return n


@_jit_views
def _sides_of(Pi, Ki, normal_j, S):  # pragma: no cover - compiled
    """The indices of contact i's ``Ki`` kept edges (``Pi`` (10, E)) on side +1 (row ``_SP`` of
    ``S``) and on side -1 (row ``_SM``): side ``sigma_i sign(e_i . n_j)``, none when the dot is
    zero (:func:`_set_facets`); returns both counts.  Branch-free, as :func:`_one_side`."""
    n0, n1, n2 = normal_j[0], normal_j[1], normal_j[2]
    n_plus, n_minus = 0, 0
    for p in range(Ki):
        z = Pi[0, p] * n0 + Pi[1, p] * n1 + Pi[2, p] * n2
        side = Pi[9, p] * (1.0 if z > 0 else -1.0)
        S[_SP * ROW + n_plus], S[_SM * ROW + n_minus] = p, p
        n_plus += 1 if (z != 0.0) & (side > 0) else 0
        n_minus += 1 if (z != 0.0) & (side < 0) else 0
    return n_plus, n_minus


@_jit_views
def _pair_normals(S, Np, Pi, p):  # pragma: no cover - compiled
    """Facet normals ``a = e_i x e_j`` of edge ``p`` of contact i (column ``p`` of ``Pi`` (10, E),
    as :func:`_polygon` writes it), turned by its ``sigma``, with the ``Np`` edges of rows
    ``_B0.._T2`` (every one a facet, :func:`_set_facets`), and their heights over the two
    edges' start points, ``a . (s_i + s_j)``, vectorised over them."""
    sigma = Pi[9, p]
    e0, e1, e2 = sigma * Pi[0, p], sigma * Pi[1, p], sigma * Pi[2, p]
    s0, s1, s2 = Pi[3, p], Pi[4, p], Pi[5, p]
    for q in range(Np):
        b0, b1, b2 = S[_B0 * ROW + q], S[_B1 * ROW + q], S[_B2 * ROW + q]
        a0 = e1 * b2 - e2 * b1
        a1 = e2 * b0 - e0 * b2
        a2 = e0 * b1 - e1 * b0
        S[_A0 * ROW + q], S[_A1 * ROW + q], S[_A2 * ROW + q] = a0, a1, a2
        S[_H * ROW + q] = (
            a0 * (s0 + S[_T0 * ROW + q])
            + a1 * (s1 + S[_T1 * ROW + q])
            + a2 * (s2 + S[_T2 * ROW + q])
        )


@_jit_views
def _others_height(Pg, i, j, S, Kp):  # pragma: no cover - compiled
    """Add to the ``Kp`` heights of :func:`_pair_normals` the other contacts' ``max_k a . p_k``
    (summed over the contacts in order, then added, as :func:`_plane_heights` does), vectorised."""
    n_c, V = Pg.shape[0], Pg.shape[1]
    for q in range(Kp):
        S[_ACC * ROW + q] = 0.0
    for m in range(n_c):
        if m == i or m == j:
            continue
        for q in range(Kp):
            S[_TOP * ROW + q] = -np.inf
        for k in range(V):
            x0, x1, x2 = Pg[m, k, 0], Pg[m, k, 1], Pg[m, k, 2]
            for q in range(Kp):
                v = S[_A0 * ROW + q] * x0 + S[_A1 * ROW + q] * x1 + S[_A2 * ROW + q] * x2
                top = S[_TOP * ROW + q]
                S[_TOP * ROW + q] = v if v > top else top
        for q in range(Kp):
            S[_ACC * ROW + q] = S[_ACC * ROW + q] + S[_TOP * ROW + q]
    for q in range(Kp):
        S[_H * ROW + q] = S[_H * ROW + q] + S[_ACC * ROW + q]


@_jit_views
def _append_facets(S, n, Np, F, J):  # pragma: no cover - compiled
    """Append the ``n`` normals and heights of rows ``_A0.._H`` to ``F`` (4, cap) from column
    ``J`` (their divisions wait for :func:`_to_polar`); the new count.  All ``Np`` columns (``n``
    padded) are copied, a loop of fixed length: the padding beyond ``J + n`` is overwritten by
    the next facets, or by :func:`_to_polar`'s."""
    for q in range(Np):
        F[0, J + q], F[1, J + q], F[2, J + q] = S[_A0 * ROW + q], S[_A1 * ROW + q], S[_A2 * ROW + q]
        F[3, J + q] = S[_H * ROW + q]
    return J + n


@_jit_views
def _to_polar(F, J, polar):  # pragma: no cover - compiled
    """``polar[:, k] = a_k / max(h_k, 1e-300)`` for the ``J`` facets of ``F`` (4, cap) and the
    padding up to a multiple of :data:`LANE` (the zero normal at height 1: the zero polar point,
    so the division runs in whole vectors); the padded count."""
    Jp = _padded(J)
    for k in range(J, Jp):  # padding: the zero normal at height 1
        F[0, k], F[1, k], F[2, k], F[3, k] = 0.0, 0.0, 0.0, 1.0
    for k in range(Jp):
        h = F[3, k]
        h = h if h > 1e-300 else 1e-300
        polar[0, k] = F[0, k] / h
        polar[1, k] = F[1, k] / h
        polar[2, k] = F[2, k] / h
    return Jp


@_jit_views
def _max_over_facets(polar, J, S, n):  # pragma: no cover - compiled
    """``best[u] = max(best[u], max_k polar[:, k] . d_u)`` for the ``n`` directions in rows
    ``_D0.._D2`` of ``S`` (``n`` a multiple of :data:`LANE`): four facets at a time (``J`` a
    multiple of 4), vectorised over the directions, ``a . d`` as ``(a0 d0 + a1 d1) + a2 d2``."""
    for k in range(0, J, 4):
        a00, a01, a02 = polar[0, k], polar[1, k], polar[2, k]
        a10, a11, a12 = polar[0, k + 1], polar[1, k + 1], polar[2, k + 1]
        a20, a21, a22 = polar[0, k + 2], polar[1, k + 2], polar[2, k + 2]
        a30, a31, a32 = polar[0, k + 3], polar[1, k + 3], polar[2, k + 3]
        for u in range(n):
            x0, x1, x2 = S[_D0 * ROW + u], S[_D1 * ROW + u], S[_D2 * ROW + u]
            v = S[_BEST * ROW + u]
            w = a00 * x0 + a01 * x1 + a02 * x2
            v = w if w > v else v
            w = a10 * x0 + a11 * x1 + a12 * x2
            v = w if w > v else v
            w = a20 * x0 + a21 * x1 + a22 * x2
            v = w if w > v else v
            w = a30 * x0 + a31 * x1 + a32 * x2
            v = w if w > v else v
            S[_BEST * ROW + u] = v


@_jit_views
def _set_facets(Pg, edges, n_edges, bufs):  # pragma: no cover - compiled
    r"""The facets of one set whose contacts are planar (normals ``plane`` (n_c, 3)): their polar
    points in ``bufs[2]`` (3, cap), zero-padded to a multiple of :data:`LANE`; returns
    ``(J, Jp)``, the facet count and the padded one.  ``bufs`` is :func:`_scratch`'s, with the
    contacts' unit plane normals in ``plane`` (n_c, 3); ``sides[k, t]`` is, for the ``k``-th pair of contacts and side ``t`` (+1, -1), how
    many of contact i's and of contact j's edges met there (for counting: ``planar_facets``).

    Edge ``e_i`` of contact i's polygon and edge ``e_j`` of contact j's make a facet of the sum
    when ``a = e_i x e_j``, turned, points out of both edges: ``d_i = a . nu_i`` and
    ``d_j = a . nu_j`` have one sign (the outward normals ``nu = sigma e x n`` of
    :func:`_polygon`, ``n`` a contact's unit plane normal).  Expanding the triple products,
    ``d_i = sigma_i |e_i|^2 (e_j . n_i)`` and ``d_j = -sigma_j |e_j|^2 (e_i . n_j)``, so the
    test splits into a sign per edge: the pair is a facet exactly when
    ``sigma_i sign(e_i . n_j) = -sigma_j sign(e_j . n_i)`` (neither dot zero), and turning ``a``
    by ``sign(d_i) = sigma_i sign(e_j . n_i)`` makes it point out.  Contact j's kept edges are
    therefore sorted once into the two sides (:func:`_one_side`, each turned by
    ``sign(e_j . n_i)``), and each edge of contact i meets only the side it makes facets with
    (turned by ``sigma_i``): every pair evaluated is a facet (about half of the
    :math:`K_i K_j`), with no per-pair test and no compaction.  In exact arithmetic these are the
    pairs whose ``d_i``, ``d_j`` agree in sign; in floating point the two tests can differ only
    where ``e_j . n_i`` or ``e_i . n_j`` is within round-off of zero, an edge parallel to the
    other contact's plane, whose pair's normal is then that plane's (a degenerate facet, of
    zero area against the plane's own).  The facets of a pair of contacts come side by side
    (those of side +1, then of side -1), so their order differs from the pairs' order; the
    maximum over them does not depend on it."""
    poly, F, polar, kept, sides, S, plane = bufs
    n_c = Pg.shape[0]
    for m in range(n_c):
        kept[m] = _polygon(Pg[m], edges[m], n_edges[m], plane[m], S, poly[m])
    J = 0
    pair = 0
    for i in range(n_c):
        Pi = poly[i]
        for j in range(i + 1, n_c):
            n_plus, n_minus = _sides_of(Pi, kept[i], plane[j], S)
            for t, side in enumerate((1.0, -1.0)):
                n_i = n_plus if side > 0 else n_minus
                n = _one_side(poly[j], kept[j], plane[i], side, S)
                sides[pair, t, 0], sides[pair, t, 1] = n_i, n
                Np = _padded(n)
                for u in range(n_i if n > 0 else 0):
                    p = int(S[(_SP if side > 0 else _SM) * ROW + u])
                    _pair_normals(S, Np, Pi, p)
                    if n_c > 2:
                        _others_height(Pg, i, j, S, Np)
                    J = _append_facets(S, n, Np, F, J)
            pair += 1
        n0, n1, n2 = plane[i, 0], plane[i, 1], plane[i, 2]  # the polygon's own plane, both sides
        h_plus, h_minus = _plane_heights(Pg, i, n0, n1, n2)
        F[0, J], F[1, J], F[2, J], F[3, J] = n0, n1, n2, h_plus
        F[0, J + 1], F[1, J + 1], F[2, J + 1], F[3, J + 1] = -n0, -n1, -n2, h_minus
        J += 2
    return J, _to_polar(F, J, polar)


@_jit
def _scratch(n_c, E):  # pragma: no cover - compiled
    """Scratch of :func:`_set_facets` for ``n_c`` contacts of ``E`` pyramid edges at most:
    ``(poly, F, polar, kept, sides, S, plane)``, the polygons' kept edges (:func:`_polygon`),
    the facets' normals and heights, their polar points, the kept edges' counts, the sides'
    (:func:`_set_facets`), the scratch rows (:data:`ROW`) and the contacts' plane normals."""
    Ep = _padded(E)
    cap = n_c * (n_c - 1) // 2 * E * Ep + 2 * n_c + LANE
    return (
        np.zeros((n_c, 10, Ep)),
        np.empty((4, cap)),
        np.empty((3, cap)),
        np.empty(n_c, dtype=np.int64),
        np.zeros((max(n_c * (n_c - 1) // 2, 1), 2, 2), dtype=np.int64),
        np.zeros(_N_ROWS * ROW),
        np.empty((n_c, 3)),
    )


@_jit_views
def _reach_one(Pg, edges, n_edges, Dg, tol, bufs, s_g):  # pragma: no cover - compiled
    """:func:`planar_reach` of one set: ``s_g`` filled, and whether its contacts are planar
    (``bufs``: :func:`_scratch`)."""
    n_c, V = Pg.shape[0], Pg.shape[1]
    n_d = Dg.shape[0]
    polar, S, plane = bufs[2], bufs[5], bufs[6]
    all_planar = True
    cross0, scale, big = 0.0, 0.0, 0.0
    for m in range(n_c):
        n0, n1, n2, flat_m, cross, scale_m, big_m = _thin_one(Pg[m], tol)
        plane[m, 0], plane[m, 1], plane[m, 2] = n0, n1, n2
        all_planar = all_planar and flat_m
        cross0 = cross if m == 0 else cross0
        scale, big = max(scale, scale_m), max(big, big_m)
    if not all_planar:
        return False
    if not _surely_solid(Pg, plane[0], cross0, tol, scale, big):
        if _thin_one(Pg.reshape((n_c * V, 3)), tol)[3]:
            return True  # a flat sum: NaN, the caller decides
    Jp = _set_facets(Pg, edges, n_edges, bufs)[1]
    for u0 in range(0, n_d, ROW):
        n = min(ROW, n_d - u0)
        for u in range(n):
            S[_D0 * ROW + u] = Dg[u0 + u, 0]
            S[_D1 * ROW + u] = Dg[u0 + u, 1]
            S[_D2 * ROW + u] = Dg[u0 + u, 2]
        for u in range(n, _padded(n)):
            S[_D0 * ROW + u], S[_D1 * ROW + u], S[_D2 * ROW + u] = 0.0, 0.0, 0.0
        for u in range(_padded(n)):
            S[_BEST * ROW + u] = 0.0
        _max_over_facets(polar, Jp, S, _padded(n))
        for u in range(n):
            best = S[_BEST * ROW + u]
            s_g[u0 + u] = 1.0 / best if best > 0 else np.inf
    return True


@_jit_views
def fill_points(P, m, X):  # pragma: no cover - compiled
    """``P[:, m]`` (P (G, n_c, V, 3), :func:`planar_reach`'s points) from contact ``m``'s points
    ``X`` (G, n, 3), ``n < V``, of any strides: the origin first, then ``X[g]``, then the origin
    again up to ``V``.  One pass over the sets; numpy's copy of a map's points, whose set axis
    is their innermost but one, ran a three-entry inner loop per point (0.14 ms of the
    two-contact map's 1.3 ms)."""
    G, V = P.shape[0], P.shape[2]
    n = X.shape[1]
    for g in range(G):
        for c in range(3):
            P[g, m, 0, c] = 0.0
        for k in range(n):
            for c in range(3):
                P[g, m, 1 + k, c] = X[g, k, c]
        for k in range(1 + n, V):
            for c in range(3):
                P[g, m, k, c] = 0.0


@_jit
def planar_reach(P, edges, n_edges, D, tol):  # pragma: no cover - compiled
    """``s(d)`` of sums of planar polygons ``conv{0, P[g, m, 1:]}`` for every direction, fused:
    planes, flat-sum check, polygons, facets and the maximum over them, one set at a time.

    Only facets of the sum are evaluated per direction: an edge pair's normal is kept when it
    points out of both edges (then the pair's parallelogram is a facet), and each polygon's plane
    on both sides; these are exactly the sum's facets (Qhull's, on the two-contact map of
    benchmarks/bench_limit.py; tested), and no pair that is not a facet costs a direction
    anything.

    Parameters
    ----------
    P : ndarray (G, n_c, V, 3)
        Per set and contact, the points with the origin first (a contact with fewer points
        repeats one of them: repeats change neither hulls nor maxima).
    edges : ndarray of int64 (n_c, E, 2)
        Per contact, the edges of the source pyramid (indices into ``P[g, m]``), padded;
        ``E <= ROW``.
    n_edges : ndarray of int64 (n_c,)
        How many rows of ``edges[m]`` are real.
    D : ndarray (G, n_d, 3)
        Directions.
    tol : float
        Relative flatness tolerance (the engine's ``SPAN_TOL``).

    Returns
    -------
    s : ndarray (G, n_d)
        ``1 / max_j (a_j / h(a_j)) . d`` over the facets ``a_j`` of the sum (edge pairs pointing
        out of both edges, and each polygon's own plane, both sides), ``inf`` where no facet
        faces ``d``; NaN for a flat sum and for a set that is not ``planar``.
    planar : ndarray of bool (G,)
        False where a contact's points are not planar (the caller solves those sets otherwise).
    """
    G, n_c, V, _ = P.shape
    E = edges.shape[1]
    if E > ROW:
        raise ValueError("planar_reach: more pyramid edges per contact than ROW")
    n_d = D.shape[1]
    s_out = np.full((G, n_d), np.nan)
    planar = np.zeros(G, dtype=np.bool_)
    bufs = _scratch(n_c, E)
    for g in range(G):  # one set at a time, in a loop without reference counting
        planar[g] = _reach_one(P[g], edges, n_edges, D[g], tol, bufs, s_out[g])
    return s_out, planar


@_jit
def planar_facets(P, edges, n_edges, tol):  # pragma: no cover - compiled
    """What :func:`planar_reach` evaluates per set, for counting and tests: per set, the edges
    each polygon keeps ``(G, n_c)`` and the facets of the sum ``(G,)`` (edge pairs and planes;
    -1 for a set that is not planar or flat), the polar points ``a / h(a)`` of every facet
    ``(G, 3, cap)`` (zero beyond the count), and per pair of contacts ``(i, j)`` (in the order
    ``(0, 1), (0, 2), .., (1, 2), ..``) and side (+1, -1) of :func:`_set_facets` how many edges
    of contact i and of contact j met there ``(G, n_pairs, 2, 2)``: the edge pairs evaluated
    are ``sum sides[..., 0] * sides[..., 1]``, every one a facet."""
    G, n_c, V, _ = P.shape
    E = edges.shape[1]
    if E > ROW:
        raise ValueError("planar_facets: more pyramid edges per contact than ROW")
    bufs = _scratch(n_c, E)
    cap = bufs[2].shape[1]
    kept = np.zeros((G, n_c), dtype=np.int64)
    count = np.full(G, -1, dtype=np.int64)
    points = np.zeros((G, 3, cap))
    met = np.zeros((G,) + bufs[4].shape, dtype=np.int64)
    plane = bufs[6]
    for g in range(G):
        Pg = P[g]
        all_planar = True
        for m in range(n_c):
            n0, n1, n2, flat_m = _thin_one(Pg[m], tol)[:4]
            plane[m, 0], plane[m, 1], plane[m, 2] = n0, n1, n2
            all_planar = all_planar and flat_m
        if not all_planar or _thin_one(Pg.reshape((n_c * V, 3)), tol)[3]:
            continue
        J = _set_facets(Pg, edges, n_edges, bufs)[0]
        count[g] = J
        kept[g] = bufs[3]
        points[g, :, :J] = bufs[2][:, :J]
        met[g] = bufs[4]
    return kept, count, points, met
