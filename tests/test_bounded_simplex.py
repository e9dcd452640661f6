"""The numpy path's bounded-variable simplex (fracgrasp.grasping.simplex._bounded_chunk) against
HiGHS and against the tableau simplex it replaces, on random LPs of eq. (15) with per-contact
normal limits: general position, duplicated generators (ties in the pricing and the ratio
test), a contact with no force allowed, dependent rows, directions along a generator (a
degenerate optimum), and a pivot budget too small (HiGHS then)."""

from __future__ import annotations

import numpy as np
import pytest

from fracgrasp.grasping import kernels, simplex
from fracgrasp.grasping.grasp import antipodal_grasp
from fracgrasp.grasping.quality import force_program
from fracgrasp.grasping.simplex import _gub_sets, _highs_one, _simplex_chunk, simplex_reach


@pytest.fixture(autouse=True)
def numpy_path(monkeypatch):
    monkeypatch.setenv(kernels.ENV_SWITCH, "0")


def _limits(n_c: int, n_s: int, rng, unit: bool = True):
    """Per-contact normal limit rows: contact i's columns have entry ``a > 0`` in row i."""
    m = n_c * n_s
    A = np.zeros((n_c, m))
    for i in range(n_c):
        A[i, i * n_s : (i + 1) * n_s] = 1.0 if unit else rng.uniform(0.5, 2.0, n_s)
    return A, rng.uniform(1.0, 10.0, n_c)


def _random(B, r, n_c, n_s, seed, unit=True):
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(B, r, n_c * n_s))
    d = rng.normal(size=(B, r))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    A, b = _limits(n_c, n_s, rng, unit)
    return W, A, b, d


def _highs(W, A, b, d):
    return np.array([_highs_one(W[k], A, b, d[k]) for k in range(len(W))])


def _tableau(W, A, b, d):
    B = len(W)
    s, _ = _simplex_chunk(
        W, np.broadcast_to(A, (B,) + A.shape), np.broadcast_to(b, (B, len(b))), d, 200
    )
    return s


def _close(a, b, rtol=1e-9):
    np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * max(1.0, float(np.abs(b).max())))


@pytest.mark.parametrize(
    ("r", "n_c", "n_s", "unit"),
    [(3, 3, 8, True), (3, 6, 5, True), (6, 3, 6, True), (3, 4, 7, False), (2, 2, 4, True)],
)
def test_bounded_simplex_equals_highs_and_the_tableau_on_random_lps(r, n_c, n_s, unit):
    W, A, b, d = _random(60, r, n_c, n_s, seed=r * 100 + n_c * 10 + n_s, unit=unit)
    assert _gub_sets(np.broadcast_to(A, (60,) + A.shape)) is not None  # the bounded path runs
    s, n_fb = simplex_reach(W, A, b, d)
    ref = _highs(W, A, b, d)
    assert n_fb == 0 and np.all(np.isfinite(s)) and np.all(s >= 0)
    _close(s, ref)
    _close(s, _tableau(W, A, b, d))


def test_ties_and_degenerate_vertices():
    """Integer generators, each one twice (tied prices and ratios), a contact allowed no force,
    directions along generators (the optimum at a vertex where several bases meet)."""
    rng = np.random.default_rng(7)
    B, r, n_c, n_s = 50, 3, 4, 6
    half = rng.integers(-2, 3, size=(B, r, n_c * n_s // 2)).astype(float)
    W = np.repeat(half, 2, axis=2)
    A, b = _limits(n_c, n_s, rng)
    b = np.round(b)
    b[1] = 0.0  # contact 2 may push with no force: its columns are all pinned at zero
    d = rng.integers(-1, 2, size=(B, r)).astype(float)
    d[np.all(d == 0, axis=1), 0] = 1.0
    d[: B // 2] = W[: B // 2, :, 0] + (np.linalg.norm(W[: B // 2, :, 0], axis=1) == 0)[:, None]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    s, n_fb = simplex_reach(W, A, b, d)
    ref = _highs(W, A, b, d)
    assert n_fb == 0
    _close(s, ref)
    # the contact with no force contributes nothing: the LP without its columns, by HiGHS
    ref_without = _highs(
        np.concatenate([W[:, :, :n_s], W[:, :, 2 * n_s :]], axis=2),
        np.delete(np.delete(A, 1, axis=0), np.s_[n_s : 2 * n_s], axis=1),
        np.delete(b, 1),
        d,
    )
    _close(s, ref_without)


def test_dependent_rows_leave_an_artificial_at_zero():
    """Two tips' raw rows: no torque about their line (a zero row after the task map), so one
    artificial can never leave; the value is still HiGHS's."""
    rng = np.random.default_rng(3)
    B, n_s = 40, 8
    W = rng.normal(size=(B, 3, 2 * n_s))
    W[:, 2] = 0.0  # a row no generator reaches
    d = rng.normal(size=(B, 3))
    d[:, 2] = 0.0
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    A, b = _limits(2, n_s, rng)
    s, n_fb = simplex_reach(W, A, b, d)
    assert n_fb == 0
    _close(s, _highs(W, A, b, d))


def test_a_spent_pivot_budget_goes_to_highs(monkeypatch):
    W, A, b, d = _random(30, 3, 5, 6, seed=11)
    calls = []
    real = simplex._highs_one
    monkeypatch.setattr(simplex, "_highs_one", lambda *a: calls.append(1) or real(*a))
    s, n_fb = simplex_reach(W, A, b, d, max_pivots=2)
    assert n_fb == len(calls) > 0  # two pivots cannot reach the optimum of every LP
    _close(s, _highs(W, A, b, d))


def test_closed_form_twist_of_an_antipodal_pair():
    """Two tips squeezing a cylinder of radius rho, mu, f each: the twist about the axis is
    2 mu f rho, for any number of pyramid sides that holds the tangent direction of the twist."""
    for rho, mu, f in [(0.01, 0.5, 10.0), (0.03, 0.8, 4.0)]:
        prog = force_program(antipodal_grasp(rho, mu, max_normal_force=f, n_sides=8))
        assert _gub_sets(prog.A_ub[None]) is not None
        s, n = simplex_reach(prog.W[None, 3:], prog.A_ub, prog.b_ub, np.array([[0, 0, 1.0]]))
        assert n == 0
        np.testing.assert_allclose(s[0], 2 * mu * f * rho, rtol=1e-12)


def test_crash_order_is_a_stable_sort():
    """The crash's ``K`` best generators by objective (argmax passes) are a stable argsort's
    first ``K``: largest first, ties by index (integer objectives: many ties)."""
    rng = np.random.default_rng(5)
    for K, m in [(1, 4), (6, 90), (15, 45), (20, 30)]:
        c = rng.integers(-3, 4, size=(80, m)).astype(float)
        np.testing.assert_array_equal(
            simplex._best_first(c, K), np.argsort(-c, axis=1, kind="stable")[:, :K]
        )


@pytest.mark.parametrize("r", [3, 4])
def test_chunks_that_reuse_the_buffers_keep_every_answer(monkeypatch, r):
    """A batch cut into chunks of different sizes (the last one shorter) runs every chunk in
    the same data and price buffers, allocated once, and drops its stopped LPs by copying the
    data to the second buffer and back: each answer is still HiGHS's, and the same as the batch
    solved in one chunk, LP by LP, and as each LP solved alone (a stale entry of a buffer from
    an earlier chunk, a drop or a longer LP would show)."""
    W, A, b, d = _random(70, r, 4, 6, seed=40 + r)
    whole, n_whole = simplex_reach(W, A, b, d)
    per_lp = r * (A.shape[1] + A.shape[0] + r)
    monkeypatch.setattr(simplex, "BOUNDED_CHUNK", 16 * per_lp)  # chunks of 16, 16, 16, 16, 6
    chunked, n_chunked = simplex_reach(W, A, b, d)
    alone = np.array([simplex_reach(W[k : k + 1], A, b, d[k : k + 1])[0][0] for k in range(70)])
    assert n_whole == n_chunked == 0
    _close(whole, _highs(W, A, b, d))
    _close(chunked, whole, rtol=1e-12)
    _close(alone, whole, rtol=1e-12)


def test_row_reductions_by_gather_keep_nan_and_ties():
    """The ratio test's row minimum and the pivot size's row maximum (argmin/argmax and a
    gather) are numpy's row reductions: the same ties, a NaN row's NaN, signed zeros."""
    rng = np.random.default_rng(9)
    col = rng.integers(-2, 3, size=(200, 7)).astype(float)
    val = rng.integers(0, 3, size=(200, 7)).astype(float)
    col[3, 2] = np.nan
    col[4] = -0.0
    col[5, 0], val[5, 0] = 1.0, np.nan  # a NaN ratio: the row's minimum is NaN
    art = rng.random((200, 7)) < 0.2
    tie, best = simplex._ratio_ties(col, val, art)
    big = np.abs(col) > simplex.PIVOT_TOL * np.maximum(
        np.abs(col).max(axis=1, keepdims=True), 1e-300
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(art & big, 0.0, np.where(~art & big & (col > 0), val / col, np.inf))
    ratio = np.maximum(ratio, 0.0)
    ref = ratio.min(axis=1)
    np.testing.assert_array_equal(best, ref)
    np.testing.assert_array_equal(
        tie, ratio <= ref[:, None] + 1e-12 * np.maximum(np.abs(ref), 1)[:, None]
    )
    assert np.isinf(best[4]) and np.isnan(best[5])  # no usable pivot: unbounded; NaN kept
