"""The engine's compiled loops (issue 21 §5): the numba and numpy paths give the same numbers, and
both the ones HiGHS gives, on grasps in general position (benchmarks/bench_engine.py's sphere)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fracgrasp as fg
from fracgrasp.grasping import kernels
from fracgrasp.grasping.edge_structure import support_edges
from fracgrasp.grasping.engine import max_wrench_batch, planar_kernel_inputs, support_reach

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from bench_engine import TASKS, crs_kwargs, sphere_grasp, sphere_placements  # noqa: E402

needs_numba = pytest.mark.skipif(
    not kernels.available(), reason="numba (extra 'fast') not installed"
)


def _both_paths(monkeypatch, fn):
    """``fn()`` on the compiled path and on the numpy path."""
    monkeypatch.setenv(kernels.ENV_SWITCH, "1")
    assert kernels.enabled()
    fast = fn()
    monkeypatch.setenv(kernels.ENV_SWITCH, "0")
    assert not kernels.enabled()
    return fast, fn()


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert np.array_equal(np.isinf(a), np.isinf(b))
    fin = np.isfinite(b)
    return float(np.max(np.abs(a[fin] - b[fin]) / np.maximum(np.abs(b[fin]), 1e-300), initial=0.0))


def test_switch_reads_the_environment(monkeypatch):
    monkeypatch.setenv(kernels.ENV_SWITCH, "0")
    assert not kernels.enabled()
    monkeypatch.setenv(kernels.ENV_SWITCH, "1")
    assert kernels.enabled() == kernels.available()


@needs_numba
def test_kernel_points_are_the_same_from_either_copy(monkeypatch):
    """``planar_kernel_inputs`` builds the kernel's points by the compiled copy
    (``kernels.fill_points``) or by numpy: the same array, for contacts of different sizes and
    points laid out as the engine hands them (the set axis not the outermost in memory)."""
    rng = np.random.default_rng(3)
    data = support_edges([rng.normal(size=(3, 5)), rng.normal(size=(3, 4))])
    raw = [rng.normal(size=(5, 7, 3)), rng.normal(size=(4, 7, 3))]
    points = [np.swapaxes(r, 0, 1) for r in raw]  # (G, n, 3), strides of the engine's layout
    fast, slow = _both_paths(monkeypatch, lambda: planar_kernel_inputs(points, data)[0])
    assert fast.shape == slow.shape == (7, 2, 6, 3)
    assert np.array_equal(fast, slow)
    assert np.array_equal(fast[:, 1, 1:5], points[1]) and not fast[:, 1, 5].any()


def test_warm_loads_every_kernel():
    """``warm`` compiles or loads every loop (a warm cache: about a second) and is a no-op
    without numba."""
    assert kernels.warm() >= 0.0
    if kernels.available():
        assert all(
            f.signatures
            for f in (kernels.simplex_solve, kernels.planar_reach, kernels.thin_normals)
        )


def test_numba_is_imported_by_the_first_use_not_by_the_package():
    """``import fracgrasp`` leaves numba unimported (about 0.75 s of CPU per process); the first
    :func:`kernels.enabled` that is True imports it and turns the loops into dispatchers."""
    code = (
        "import sys, fracgrasp\n"
        "from fracgrasp.grasping import kernels\n"
        "print('numba' in sys.modules, kernels.numba is None)\n"
        "on = kernels.enabled()\n"
        "print(on, 'numba' in sys.modules, hasattr(kernels.planar_reach, 'signatures'))\n"
    )
    env = {**os.environ, kernels.ENV_SWITCH: "1"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    ).stdout.split("\n")
    assert out[0] == "False True"
    have = str(kernels.available())
    assert out[1] == f"{have} {have} {have}"


CASES = {
    "sphere 3": (3, {}, "moment"),
    "sphere 5": (5, {}, "moment"),
    "sphere 4 budget": (4, {"max_total_normal_force": 20.0}, "moment"),
    "sphere CRS": (2, "crs", "moment"),
    "sphere 3 6D": (3, {}, "all"),
}


PAIRS = [(c, m) for c in CASES for m in ("support", "simplex") if m == "simplex" or c[-1] in "35"]
"""Support functions take three rows and normal limits only: the simplex runs every case."""


@needs_numba
@pytest.mark.parametrize("case, method", PAIRS)
def test_compiled_and_numpy_paths_agree_and_equal_highs(monkeypatch, case, method):
    n_tips, kw, comp = CASES[case]
    g = sphere_grasp(n_tips, **(crs_kwargs() if kw == "crs" else kw))
    R, t = sphere_placements(40)
    D = np.vstack([TASKS, [[0.3, -0.2, 1.0, 0.01, 0.0, 0.0]]])  # a force too: six rows see it
    fast, slow = _both_paths(
        monkeypatch, lambda: max_wrench_batch(g, (R, t), D, comp, method=method).values
    )
    assert _rel(fast, slow) <= 1e-12
    ref = np.array(
        [[fg.max_wrench(g.moved(R[0, k], t[0, k]), d, comp).value for d in D] for k in range(6)]
    )
    assert np.allclose(fast[0, :6], ref, rtol=1e-9, atol=1e-12)
    assert np.count_nonzero(ref) >= ref.size // 4  # a test of values, not of zeros


@needs_numba
def test_compiled_support_functions_equal_the_numpy_ones_on_a_two_contact_map(monkeypatch):
    """The 2-contact map of bench_limit.py in small: planar polygons, many directions per set."""
    rng = np.random.default_rng(5)
    g = sphere_grasp(2)
    R, t = sphere_placements(6)
    D = rng.normal(size=(50, 6))
    fast, slow = _both_paths(
        monkeypatch, lambda: max_wrench_batch(g, (R, t), D, "moment", method="support").values
    )
    assert _rel(fast, slow) <= 1e-12
    ref = [fg.max_wrench(g.moved(R[0, 2], t[0, 2]), d, "moment").value for d in D]
    assert fast[0, 2] == pytest.approx(ref, rel=1e-9, abs=1e-12)


@needs_numba
def test_compiled_support_reach_on_two_squares_gives_the_box(monkeypatch):
    """Two unit squares (xy and yz planes) sum to the box [-1, 1] x [-2, 2] x [-1, 1]."""
    sq = np.array([[1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0]], dtype=float)
    pts = [sq[None], sq[None][:, :, [2, 0, 1]]]
    D = np.array([[[1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0], [1.0, 1.0, 1.0]]])
    fast, slow = _both_paths(monkeypatch, lambda: support_reach(pts, D))
    assert fast[0] == pytest.approx([1.0, 2.0, 1.0, 1.0], rel=1e-12)
    assert _rel(fast, slow) <= 1e-12


@needs_numba
def test_compiled_support_reach_beyond_one_scratch_row_of_directions(monkeypatch):
    """More directions per set than a scratch row holds (``kernels.ROW``): the box's reach along
    each of 600 random directions is ``1 / max_c |d_c| / half-width_c``, its closed form."""
    sq = np.array([[1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0]], dtype=float)
    pts = [sq[None], sq[None][:, :, [2, 0, 1]]]
    D = np.random.default_rng(3).normal(size=(1, 2 * kernels.ROW + 88, 3))
    fast, slow = _both_paths(monkeypatch, lambda: support_reach(pts, D))
    box = 1.0 / np.max(np.abs(D[0]) / np.array([1.0, 2.0, 1.0]), axis=1)
    assert fast[0] == pytest.approx(box, rel=1e-12)
    assert _rel(fast, slow) <= 1e-12


@needs_numba
def test_compiled_support_reach_sends_3d_sets_to_the_numpy_path(monkeypatch):
    """A batch with planar sets and one 3-D set (a square and a tetrahedron): the compiled path
    answers the planar ones itself and the 3-D one as the numpy path does; the cube
    ``[-1, 1]^3`` (three squares) is the closed form of one planar set."""
    sq = np.array([[1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0]], dtype=float)
    tet = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [-1.0, -1.0, -1.0]])
    a = np.stack([sq, sq, sq])
    b = np.stack([sq[:, [2, 0, 1]], tet, sq[:, [2, 0, 1]]])
    c = np.stack([sq[:, [1, 2, 0]], sq[:, [1, 2, 0]], sq[:, [1, 2, 0]]])
    D = np.random.default_rng(4).normal(size=(3, 7, 3))
    fast, slow = _both_paths(monkeypatch, lambda: support_reach([a, b, c], D))
    assert _rel(fast, slow) <= 1e-12
    cube = 1.0 / np.max(np.abs(D[0]) / 2.0, axis=1)  # three unit squares: [-2, 2]^3
    assert fast[0] == pytest.approx(cube, rel=1e-12)
    assert np.all(np.isfinite(fast[1]))


@needs_numba
def test_compiled_support_functions_do_not_flip_under_round_off(monkeypatch):
    """Every point of a two-contact map moved by 1e-12 relative (far beyond round-off, far below
    the 1e-9 tolerances of the kept edges, facets and flat sets): the answers move by no more
    than a few times that on both paths, and no answer turns infinite or NaN."""
    g = sphere_grasp(2)
    R, t = sphere_placements(8)
    D = np.random.default_rng(6).normal(size=(40, 6))
    base = _both_paths(
        monkeypatch, lambda: max_wrench_batch(g, (R, t), D, "moment", method="support").values
    )
    rng = np.random.default_rng(7)
    R2 = R * (1 + 1e-12 * rng.normal(size=R.shape))
    t2 = t * (1 + 1e-12 * rng.normal(size=t.shape))
    moved = _both_paths(
        monkeypatch, lambda: max_wrench_batch(g, (R2, t2), D, "moment", method="support").values
    )
    for before, after in zip(base, moved, strict=True):
        assert np.all(np.isfinite(before)) and np.count_nonzero(before) >= before.size // 2
        assert _rel(after, before) <= 1e-10
