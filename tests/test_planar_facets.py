"""The planar support functions evaluate only the facets of the sum (issue 21 §5), and that pruned
evaluation equals the full one: ``s(d) = min h(a) / (a . d)`` over *every* candidate normal (the
cross products of all point pairs of two contacts, and the planes), on random and degenerate sets
(collinear vertices, parallel edges across contacts, coplanar contacts, the origin on an edge,
directions through vertices), on both paths.  The sets' in-plane coordinates and planes pass
through the round-off switch (``FRACGRASP_PERTURB``: 1e-9 relative), as the engine's inputs do;
a set stays planar (the engine's are projections) and a collinear triple collinear.  (A vertex
moved 1e-9 *inside* the line of its neighbours is within the kept edges' tolerance, 1e-9 of the
polygon's size, so the answers then agree to that tolerance, not to 1e-12: a projected pyramid's
points are an affine image of a convex polygon and never dent so.)"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from fracgrasp.core.config import perturbed
from fracgrasp.grasping import kernels
from fracgrasp.grasping.edge_structure import SPAN_TOL, SupportEdges
from fracgrasp.grasping.engine import support_reach

needs_numba = pytest.mark.skipif(
    not kernels.available(), reason="numba (extra 'fast') not installed"
)


def _polygon_set(rng, n, normal=None, origin_inside=True, collinear=False):
    """``(xy, basis, edges)`` of ``conv{0, q_1..q_n}``: an affine image of a regular ``n``-gon
    (in-plane coordinates ``xy`` (n + 1, 2), the origin first) in a random plane (or the plane
    of ``normal``) spanned by ``basis`` (2, 3), about the origin or beside it (then the origin is
    a vertex of the sum, and ``s = 0`` along the rays that leave there), and the pyramid's edges."""
    normal = rng.normal(size=3) if normal is None else np.asarray(normal, float)
    normal = normal / np.linalg.norm(normal)
    u = np.cross(normal, rng.normal(size=3))
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    ang = 2 * np.pi * np.arange(n) / n + rng.uniform(0, 1)
    xy = np.stack([np.cos(ang), (0.4 + 0.6 * rng.uniform()) * np.sin(ang)], axis=1)
    if collinear:  # q_2 midway between q_1 and q_3 (edges q_1 q_2, q_2 q_3 on one line)
        xy[1] = 0.5 * (xy[0] + xy[2])
    shift = rng.uniform(-0.3, 0.3, size=2) if origin_inside else np.array([2.0, 0.5])
    xy = np.vstack([np.zeros(2), (xy + shift) * rng.uniform(0.5, 2.0)])
    edges = [(0, k) for k in range(1, n + 1)] + [(k, k % n + 1) for k in range(1, n + 1)]
    return xy, np.stack([u, w]), np.array(edges, dtype=np.int64)


def _full_reach(sets, D):
    """``s(d)`` from every candidate normal: cross products of all point pairs of every two
    contacts (a superset of the facet normals, whatever the edges kept), both signs, and each
    contact's plane; ``h`` the exact support function of the sum.  No pruning, no tolerance."""
    segs = []
    for X in sets:
        i, j = np.triu_indices(len(X), 1)
        segs.append(X[j] - X[i])
    normals = []
    for a in range(len(sets)):
        for b in range(a + 1, len(sets)):
            normals.append(np.cross(segs[a][:, None], segs[b][None]).reshape(-1, 3))
        c = np.cross(segs[a][:, None], segs[a][None]).reshape(-1, 3)
        normals.append(c[np.argmax(np.linalg.norm(c, axis=1))][None])  # the plane
    n = np.concatenate(normals)
    n = n[np.linalg.norm(n, axis=1) > 1e-9 * np.linalg.norm(n, axis=1).max()]
    n = np.vstack([n, -n])
    h = sum(np.max(X @ n.T, axis=0) for X in sets)  # (J,), the origin in every set: h >= 0
    ad = D @ n.T  # (n_d, J)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ad > 0, h[None] / ad, np.inf)
    # A ray along a plane through the origin that bounds the sum (the origin on its boundary) is
    # ill-posed: a turn of 1e-16 moves s between 0 and its length along the face; left out.
    scale = np.linalg.norm(n, axis=1) * max(float(np.abs(X).max()) for X in sets)
    through_origin = h <= 1e-9 * scale
    cos = np.abs(ad) / (np.linalg.norm(D, axis=1)[:, None] * np.linalg.norm(n, axis=1)[None])
    well_posed = ~np.any(through_origin[None] & (cos < 1e-6), axis=1)
    return ratio.min(axis=1), well_posed


def _kernel_inputs(sets, edges):
    n_c, V = len(sets), max(len(X) for X in sets)
    P = np.zeros((1, n_c, V, 3))
    for m, X in enumerate(sets):
        P[0, m, : len(X)] = X
        P[0, m, len(X) :] = X[-1]  # a repeated point changes neither hull nor maxima
    E = max(len(e) for e in edges)
    pad = np.zeros((n_c, E, 2), dtype=np.int64)
    for m, e in enumerate(edges):
        pad[m, : len(e)] = e
    return P, pad, np.array([len(e) for e in edges], dtype=np.int64)


def _directions(rng, sets, n_random=40):
    """Random directions, the axes, and rays through vertices of the sum (ties of many facets)."""
    verts = sets[0][rng.integers(len(sets[0]), size=6)]
    for X in sets[1:]:
        verts = verts + X[rng.integers(len(X), size=6)]
    D = np.vstack([rng.normal(size=(n_random, 3)), np.eye(3), -np.eye(3), verts])
    return D[np.linalg.norm(D, axis=1) > 1e-9]


def _cases():
    rng = np.random.default_rng(21)
    cases = {}
    for k in range(4):  # general position, two and three contacts
        cases[f"random 2 #{k}"] = [
            _polygon_set(rng, 5 + 3 * k, origin_inside=k % 2 == 0) for _ in range(2)
        ]
    cases["random 3"] = [_polygon_set(rng, 6) for _ in range(3)]
    cases["collinear vertices"] = [_polygon_set(rng, 7, collinear=True) for _ in range(2)]
    z, x = [0, 0, 1.0], [1.0, 0, 0]
    sq = np.array([[0, 0], [1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=float)
    sq_edges = np.array([[0, 1], [0, 2], [0, 3], [0, 4], [1, 2], [2, 3], [3, 4], [4, 1]])
    xy_plane, yz_plane = np.eye(3)[:2], np.eye(3)[1:]
    cases["squares (parallel edges, ties)"] = [(sq, xy_plane, sq_edges), (sq, yz_plane, sq_edges)]
    a, b = _polygon_set(rng, 6, normal=z), _polygon_set(rng, 8, normal=z)
    cases["coplanar contacts + one"] = [a, b, _polygon_set(rng, 5, normal=x)]
    tri = np.array([[0, 0], [1, 0], [2, 0], [1, 1]], dtype=float)  # the origin on an edge
    tri_edges = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [2, 3], [3, 1]])
    cases["origin on an edge"] = [
        (tri, xy_plane, tri_edges),
        _polygon_set(rng, 6, normal=[0, 1, 1]),
    ]
    return cases


CASES = _cases()


def _perturbed_sets(case):
    """The case's point sets through the round-off switch: its in-plane coordinates and plane
    bases moved (the sets stay planar, as the engine's projections are)."""
    sets = []
    for xy, basis, _ in CASES[case]:
        xy = perturbed(xy)
        if case == "collinear vertices":  # the tie kept: q_2 back at the middle of q_1 and q_3
            xy[2] = 0.5 * (xy[1] + xy[3])
        sets.append(xy @ perturbed(basis))
    return sets, [e for _, _, e in CASES[case]]


@needs_numba
@pytest.mark.parametrize("case", list(CASES))
def test_pruned_evaluation_equals_the_full_one(monkeypatch, case):
    """Both paths' ``s(d)`` (facets only) equal the minimum over every candidate normal."""
    sets, edges = _perturbed_sets(case)
    D = _directions(np.random.default_rng(len(case)), sets)
    full, ok = _full_reach(sets, D)
    assert np.count_nonzero(ok) >= len(D) - 12  # at most the vertex rays left out
    D, full = D[ok], full[ok]
    assert np.all(np.isfinite(full)) and np.count_nonzero(full > 1e-9) >= 5
    atol = 1e-12 * max(float(np.abs(X).max()) for X in sets)  # s = 0 where 0 is on the boundary
    P, pad, n_edges = _kernel_inputs(sets, edges)
    monkeypatch.setenv(kernels.ENV_SWITCH, "1")
    assert kernels.enabled()
    s, planar = kernels.planar_reach(P, pad, n_edges, D[None], SPAN_TOL)
    assert planar[0]
    np.testing.assert_allclose(s[0], full, rtol=1e-12, atol=atol)
    monkeypatch.setenv(kernels.ENV_SWITCH, "0")
    data = SupportEdges(tuple(edges), tuple(np.zeros((0, 2), dtype=np.int64) for _ in edges))
    slow = support_reach([X[None, 1:] for X in sets], D[None], data)
    np.testing.assert_allclose(slow[0], full, rtol=1e-12, atol=atol)


def _pairs(n_c):
    """The pairs of contacts ``(i, j)``, ``i < j``, in the kernel's order."""
    return [(i, j) for i in range(n_c) for j in range(i + 1, n_c)]


def _qhull_facets(sets):
    """Facet normals scaled by their offsets (``a / h``) of the sum, coplanar triangles merged."""
    total = np.zeros((1, 3))
    for X in sets:
        total = (total[:, None] + X[None]).reshape(-1, 3)
    eq = ConvexHull(total).equations
    polar = eq[:, :3] / -eq[:, 3:]
    keep = []
    for p in polar:
        if not any(np.allclose(p, q, rtol=1e-9, atol=1e-12) for q in keep):
            keep.append(p)
    return np.array(keep)


@needs_numba
@pytest.mark.parametrize("case", ["random 2 #0", "random 2 #2", "random 3"])  # 0 inside
def test_only_the_facets_of_the_sum_are_evaluated(case):
    """In general position the kernel's facets are exactly Qhull's: as many, the same polar points
    ``a / h(a)``: no redundant pair reaches the per-direction loop."""
    sets, edges = _perturbed_sets(case)
    assert kernels.enabled() or pytest.skip("FRACGRASP_NUMBA=0")
    P, pad, n_edges = _kernel_inputs(sets, edges)
    kept, count, points, met = kernels.planar_facets(P, pad, n_edges, SPAN_TOL)
    ref = _qhull_facets(sets)
    assert count[0] == len(ref)
    # every edge pair evaluated is a facet: the pairs met on the sides, and both sides of each
    # contact's plane, are all the facets
    assert np.sum(met[0, ..., 0] * met[0, ..., 1]) + 2 * len(sets) == count[0]
    assert np.all(np.sum(met[0, ..., 1], axis=1) <= [kept[0, j] for _, j in _pairs(len(sets))])
    got = points[0, :, : count[0]].T
    for p in ref:  # each of Qhull's facets once in the kernel's
        assert np.sum(np.all(np.isclose(got, p, rtol=1e-9, atol=1e-12), axis=1)) == 1
    assert np.all(kept[0] >= 3) and np.all(kept[0] <= n_edges)
