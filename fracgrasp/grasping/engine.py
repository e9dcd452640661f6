r"""One maximal-wrench engine for whole maps (eq. 15): many grasps and directions at once.

Eq. (15) for one grasp and direction is the LP of :func:`fracgrasp.force_program`:

.. math::

   \max s \quad \text{s.t.} \quad W_r \alpha = s\, d, \quad A \alpha \le b, \quad \alpha \ge 0

(:math:`W_r`: prescribed rows of the primitive wrenches, scaled :math:`[f; m / L]`;
:math:`A, b`: normal, total-force, actuator limits).  Both exact methods are built from it, so a
contact model that adds generator columns needs none:

* :func:`support_reach` -- **support-function ray shooting** for three prescribed rows
  (``'moment'`` or ``'force'``) with per-contact normal limits.  The reachable set is
  :math:`P = \sum_i f_i \operatorname{conv}\{0, w_{ik}\}` with support function
  :math:`h(a) = \sum_i f_i \max(0, \max_k a \cdot w_{ik})`, and
  :math:`s(d) = \min_a h(a) / (a \cdot d)` over :math:`a \cdot d > 0` (LP duality).  Every facet
  of a Minkowski sum in :math:`\mathbb{R}^3` is spanned by two non-parallel edges of the summands,
  so the normals of edge pairs contain every facet normal and the minimum over them is exact; no
  hull of the sum is built (work grows with the square of the edge count, not with the product
  of vertex counts).
* :func:`fracgrasp.grasping.simplex.simplex_reach` -- a **batched primal simplex** for everything
  else (six rows beyond two contacts, budgets, actuator limits, eq. 12-13), certified or
  re-solved by HiGHS, on the independent rows of :func:`fracgrasp.grasping.quality.task_rows`
  that max_wrench solves.

:func:`max_wrench_batch` picks between them by their flop counts (:func:`support_flops`,
:func:`simplex_flops`; and the shared :math:`L_\infty` hull for six rows and two contacts) and
records which it used (:attr:`BatchWrenches.method`); elliptic cones get a certified inner/outer
pair (:mod:`fracgrasp.grasping.ellipse_bounds`).  The inner loops of both methods run compiled
when numba is installed (:mod:`fracgrasp.grasping.kernels`; ``FRACGRASP_NUMBA=0`` for the numpy
path), with the same answers.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass
from functools import partial

import numpy as np

from . import kernels, simplex
from .edge_structure import SPAN_TOL, SupportEdges, support_edges
from .ellipse_bounds import certifiable, ellipse_bounds
from .grasp import Grasp
from .quality import ProgramStack, program_stack, task_rows
from .simplex import simplex_reach
from .wrench_space import (
    Polytope,
    components_rows,
    grasp_wrench_space,
    minkowski_vertices,
    wrench_scaling,
)

__all__ = [
    "BatchWrenches",
    "fast_max_wrench",
    "max_wrench_batch",
    "planar_kernel_inputs",
    "support_reach",
]

_EDGES: dict = {}  # SupportEdges by (pyramids, torsions): a robust map meets each ~20 times


def _plane(points) -> np.ndarray | None:
    """Unit normal ``(G, 3)`` of each grasp's planar point set (through the origin), or None if any
    set is 3-D: the eigenvector of the smallest eigenvalue of ``sum x x^T``."""
    n = _flattest(points)
    return n if np.all(_off_plane(points, n)) else None


def _flattest(points) -> np.ndarray:
    """Unit vector ``(G, 3)`` along which each point set is thinnest (smallest eigenvector)."""
    return np.linalg.eigh(np.swapaxes(points, 1, 2) @ points)[1][:, :, 0]


def _off_plane(points, n) -> np.ndarray:
    """True where every point lies in the plane ``n . x = 0`` within :data:`SPAN_TOL` (relative)."""
    resid = np.abs(points @ n[:, :, None])[..., 0].max(axis=1)
    return resid <= SPAN_TOL * np.maximum(np.abs(points).max(axis=(1, 2)), 1e-300)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis, broadcasting (np.cross is slow on small broadcast blocks)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a . b`` over a last axis of length 3 (np.sum over so short an axis is slow)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _polygon_edges(p, edges, plane):
    """Edges of a planar set's image polygon: vectors, start points and outward normals (G, E', 3).

    An edge of the source pyramid is an edge of the projected polygon when every point lies on one
    side of it within the plane; the others are zeroed, and the rows compacted to the most any
    grasp keeps (point contacts seen through the moment rows: ~n_s + 1 of 2 n_s)."""
    start = p[:, edges[:, 0]]
    vec = p[:, edges[:, 1]] - start
    nu = _cross(vec, plane[:, None, :])
    side = nu @ np.swapaxes(p, 1, 2) - _dot(start, nu)[..., None]
    hi, lo = side.max(axis=2), side.min(axis=2)
    tol = 1e-9 * np.maximum(hi, -lo)
    inner = hi <= tol  # every point behind nu: nu points out
    valid = inner | (lo >= -tol)
    nu = np.where(inner[..., None], nu, -nu)
    K = max(int(valid.sum(axis=1).max()), 1)
    order = np.argsort(~valid, axis=1, kind="stable")[:, :K]
    keep = np.take_along_axis(valid, order, axis=1)[..., None]
    pick = [
        np.where(keep, np.take_along_axis(x, order[:, :, None], axis=1), 0.0)
        for x in (vec, start, nu)
    ]
    return tuple(pick)


def _planar_polar(points, data: SupportEdges, planes) -> np.ndarray:
    """Polar points ``a / h(a)`` (G, 3, J) of every facet of a sum of planar polygons.

    A facet is an edge of polygon i plus an edge of polygon j (normal ``a = e_i x e_j``, a facet
    when ``a`` points out of both edges within their planes, where its height is read off the
    edges' start points) plus the maximising vertices of the others, or a polygon's own plane.
    Rows that are not facets are zero (they never raise ``max a . d / h``)."""
    G = points[0].shape[0]
    polygon = [
        _polygon_edges(p, e, pl) for p, e, pl in zip(points, data.edges, planes, strict=True)
    ]
    polars = []

    def others_height(normal, skip):
        h = 0.0
        for m, p in enumerate(points):
            if m not in skip:
                h = h + np.max(normal @ np.swapaxes(p, 1, 2), axis=-1)
        return h

    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            vi, si, ni = (x[:, :, None, :] for x in polygon[i])
            vj, sj, nj = (x[:, None, :, :] for x in polygon[j])
            a = _cross(vi, vj)
            sig = np.sign(_dot(a, ni))
            ok = (sig != 0) & (sig == np.sign(_dot(a, nj)))
            a = a * sig[..., None]
            h = _dot(a, si + sj).reshape(G, -1)
            a = a.reshape(G, -1, 3)
            if len(points) > 2:
                h = h + others_height(a, (i, j))
            polars.append(np.where(ok.reshape(G, -1, 1), a / np.maximum(h, 1e-300)[..., None], 0.0))
        for sign in (1.0, -1.0):
            n = sign * planes[i][:, None, :]
            h = others_height(n, (i,))
            polars.append(n / np.maximum(h, 1e-300)[..., None])
    return np.swapaxes(np.concatenate(polars, axis=1), 1, 2)


def _candidate_normals(points, data: SupportEdges) -> np.ndarray:
    """Unit candidate facet normals ``(G, J, 3)`` (both signs; zero rows where edges are parallel)."""
    G = points[0].shape[0]
    planes = [_plane(p) for p in points]
    vec = [
        p[:, e[:, 1]] - p[:, e[:, 0]] if pl is None else _polygon_edges(p, e, pl)[0]
        for p, e, pl in zip(points, data.edges, planes, strict=True)
    ]
    normals = []
    for i in range(len(vec)):
        for j in range(i + 1, len(vec)):
            normals.append(_cross(vec[i][:, :, None, :], vec[j][:, None, :, :]).reshape(G, -1, 3))
        if (plane := planes[i]) is not None:
            normals.append(plane[:, None, :])  # the polygon itself is a face
        elif len(data.shared[i]):
            sh = data.shared[i]
            normals.append(_cross(vec[i][:, sh[:, 0]], vec[i][:, sh[:, 1]]))
    n = np.concatenate(normals, axis=1)
    norm = np.linalg.norm(n, axis=2, keepdims=True)
    scale = np.max(norm, axis=1, keepdims=True)
    n = np.where(norm > 1e-12 * np.maximum(scale, 1e-300), n / np.maximum(norm, 1e-300), 0.0)
    return np.concatenate([n, -n], axis=1)


def support_reach(points, directions, data: SupportEdges | None = None) -> np.ndarray:
    r"""Ray shooting :math:`s(d) = \max\{s : s\, d \in \sum_i \operatorname{conv}\{0, X_i\}\}`
    in :math:`\mathbb{R}^3` by support functions.

    Parameters
    ----------
    points : sequence of ndarray (G, n_i, 3)
        Per contact, the scaled points :math:`f_i w_{ik}` (prescribed rows, metric applied) of
        ``G`` grasps that share the edge structure (origin not included).
    directions : ndarray (G, n_d, 3)
        Directions per grasp (any length :math:`|d|`; ``s`` is along the unit vector times
        :math:`|d|^{-1}`).
    data : SupportEdges, optional
        Edge structure of the (unprojected) per-contact sets, e.g. :func:`support_edges` of the
        local pyramids.  When omitted it is computed from the first grasp's points, which is
        right only if every grasp's sets are linear images of those (not for projections that
        flatten them differently).

    Returns
    -------
    ndarray (G, n_d)
        ``s`` with :math:`s\, d` on the boundary; NaN for a grasp whose set is flat (it spans
        fewer than three dimensions: the caller must use another method there).

    Examples
    --------
    Two unit squares (in the xy and yz planes) sum to a box
    :math:`[-1, 1] \times [-2, 2] \times [-1, 1]`:

    >>> sq = np.array([[1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0]], dtype=float)
    >>> pts = [sq[None], sq[None][:, :, [2, 0, 1]]]
    >>> support_reach(pts, np.array([[[1.0, 0, 0], [0, 1.0, 0], [1.0, 1.0, 1.0]]])).round(12)
    array([[1., 2., 1.]])
    """
    if data is None:
        data = support_edges([p[0].T for p in points])
    D = np.asarray(directions, dtype=float)
    if _compiled(data):
        return _compiled_reach(points, D, data)
    return _numpy_reach(points, D, data)


def _compiled(data: SupportEdges) -> bool:
    """True when the compiled support functions serve these sets (numba, pyramids of at most
    ``kernels.ROW`` edges per contact)."""
    return kernels.enabled() and max((len(e) for e in data.edges), default=0) <= kernels.ROW


def _compiled_reach(points, D, data: SupportEdges) -> np.ndarray:
    """:func:`support_reach` on the compiled path: :func:`fracgrasp.grasping.kernels.planar_reach`
    does the planes, the flat-sum check, the facets and their maximum of every set whose
    contacts are planar (the computation of :func:`_planar_polar`, one set at a time, with no
    temporaries beyond its inputs, so in one call); the other sets take the numpy path."""
    P, edges, n_edges = planar_kernel_inputs(points, data)
    # D as it comes: a map's sets often share their directions (a zero stride), read in place
    s, planar = kernels.planar_reach(P, edges, n_edges, D, SPAN_TOL)
    if not planar.all():
        rest = ~planar
        s[rest] = _numpy_reach([p[rest] for p in points], D[rest], data)
    return s


def planar_kernel_inputs(points, data: SupportEdges) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arrays :func:`fracgrasp.grasping.kernels.planar_reach` takes for these sets: the points
    ``(G, n_c, V, 3)`` with each contact's origin first (a shorter contact repeats it, which adds
    no hull), each contact's edges padded to the longest ``(n_c, E, 2)``, and their counts."""
    G, n_c, V = points[0].shape[0], len(points), 1 + max(p.shape[1] for p in points)
    if kernels.enabled():
        P = np.empty((G, n_c, V, 3))
        for m, p in enumerate(points):
            kernels.fill_points(P, m, p)
    else:  # the same arrays, by numpy (for counting, without numba)
        P = np.zeros((G, n_c, V, 3))
        for m, p in enumerate(points):
            P[:, m, 1 : 1 + p.shape[1]] = p
    E = max(len(e) for e in data.edges)
    edges = np.zeros((n_c, E, 2), dtype=np.int64)
    for m, e in enumerate(data.edges):
        edges[m, : len(e)] = e
    return P, edges, np.array([len(e) for e in data.edges], dtype=np.int64)


def _numpy_reach(points, D, data: SupportEdges) -> np.ndarray:
    """:func:`support_reach` on the numpy path, in chunks of grasps that bound its temporaries."""
    pts = [np.concatenate([np.zeros((p.shape[0], 1, 3)), p], axis=1) for p in points]
    out = np.empty(D.shape[:2])
    G = D.shape[0]
    verts = [p.shape[1] for p in pts]  # a planar contact keeps ~one edge per vertex
    pairs = sum(verts[i] * verts[j] for i in range(len(verts)) for j in range(i + 1, len(verts)))
    per_grasp = 2 * max(pairs, 1) * (sum(verts) + D.shape[1])
    step = max(1, simplex.CHUNK_ELEMENTS // max(per_grasp, 1))
    for lo in range(0, G, step):
        sl = slice(lo, min(G, lo + step))
        out[sl] = _support_chunk([p[sl] for p in pts], D[sl], data)
    return out


def _support_chunk(pts, D, data) -> np.ndarray:
    planes = [_plane(p) for p in pts]
    if not all(pl is not None for pl in planes):
        return _reach_of(_generic_inverse_reach(pts, D, data), pts)
    polar = _planar_polar(pts, data, planes)  # point contacts seen through the moments
    keep = np.any(polar != 0, axis=1)  # facets only (about half the edge pairs)
    K = max(int(keep.sum(axis=1).max()), 1)
    order = np.argsort(~keep, axis=1, kind="stable")[:, :K]
    inv = np.max(D @ np.take_along_axis(polar, order[:, None, :], axis=2), axis=2)
    return _reach_of(inv, pts)


def _reach_of(inv, pts) -> np.ndarray:
    """``s = 1 / inv`` (``inf`` where no facet faces the direction), NaN for a flat sum."""
    with np.errstate(divide="ignore"):
        s = np.where(inv > 0, 1.0 / inv, np.inf)
    allp = np.concatenate(pts, axis=1)
    s[_off_plane(allp, _flattest(allp))] = np.nan  # a flat sum: the caller decides
    return s


def _generic_inverse_reach(pts, D, data) -> np.ndarray:
    """``1 / s`` from candidate normals of any per-contact sets (3-D ones too)."""
    normals = _candidate_normals(pts, data)  # (g, J, 3)
    nt = np.swapaxes(normals, 1, 2)
    h = np.zeros(normals.shape[:2])
    extra = np.zeros(normals.shape[:2], dtype=int)  # sum_i (maximisers_i - 1) bounds the face dim
    scale = max(float(max(np.abs(p).max() for p in pts)), 1e-300)
    for p in pts:
        vals = p @ nt  # (g, v, J); vertex 0 is the origin, so h >= 0
        top = vals.max(axis=1)
        h += top
        extra += np.sum(vals >= top[:, None, :] - 1e-9 * scale, axis=1) - 1
    # Only facets (2-D faces) matter: the others bound s from above and never below.  Scaling
    # each kept normal by 1 / h turns min_j h_j / (a_j . d) into 1 / max_j (a_j / h_j) . d.
    keep = (extra >= 2) & (np.abs(normals).sum(axis=2) > 0)
    K = max(int(keep.sum(axis=1).max()), 1)
    order = np.argsort(~keep, axis=1, kind="stable")[:, :K]
    nt = np.take_along_axis(nt, order[:, None, :], axis=2)
    h = np.take_along_axis(h, order, axis=1)
    kept = np.take_along_axis(keep, order, axis=1)
    polar = np.where(kept, 1.0 / np.maximum(h, 1e-300 * scale), 0.0)[:, None, :] * nt
    return np.max(D @ polar, axis=2)


# -- the batch front end ----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class BatchWrenches:
    r"""Eq. (15) for a batch of rigid placements of one or more grasps.

    Attributes
    ----------
    values : ndarray (G, N, n_t)
        :math:`s = \lVert w^* \rVert` in the :math:`[f; m / L]` norm of the prescribed rows, as
        :func:`fracgrasp.max_wrench` (0 outside the reachable set, ``inf`` without a force limit
        that bounds it).
    method : str
        ``'support'``, ``'hull'`` or ``'simplex'`` (see the module docstring).
    n_fallback : int
        LPs re-solved one by one (HiGHS) because the batch could not certify them.
    gap : ndarray (G, N, n_t) or None
        With elliptic contacts (``method`` ending ``'+ellipse-bounds'``): ``values`` is the inner
        polygon's, the exact cone's ``s`` is at most :math:`\text{values}\,(1 + \text{gap})`
        (:func:`fracgrasp.grasping.ellipse_bounds.ellipse_bounds`); None for pyramid
        (:math:`u^T M u`) models.
    """

    values: np.ndarray
    method: str
    n_fallback: int
    gap: np.ndarray | None = None


def _normal_limits_only(programs: ProgramStack) -> bool:
    """True when every grasp's only limits are one normal-force row per contact (the L∞ force
    set): then ``b_ub`` holds the grasps' ``max_normal_force``."""
    A, normal = programs.A_ub, programs.normal
    return A.shape == normal.shape and np.array_equal(A, normal)


def _blocks(normal) -> list[np.ndarray]:
    """Column indices of each contact's generators (the columns its ``normal`` row sums)."""
    return [np.nonzero(row)[0] for row in normal]


def _unbroadcast(x: np.ndarray) -> np.ndarray:
    """``x`` with each broadcast axis (stride 0) cut to length 1: what a product computes once
    for all its copies (the directions every placement shares, the azimuths every grasp has)."""
    return x[tuple(slice(0, 1) if step == 0 else slice(None) for step in x.strides)]


def _placed_directions(R, t, D, rows, metric):
    """Directions pulled back into each grasp's frame, per placement: ``(G, N, n_t, r)`` and, for
    three rows, the grasp-frame translation ``t_c = R^T t`` that fixes the projected set."""
    # R^T d for each direction d, as the rows d^T R (one stacked matmul, no transposed copy), on
    # the operands before broadcasting: a ring map's 20 azimuths, not its 10^4 placements
    shape = D.shape[:-1] + (len(rows),)
    R, t, D = _unbroadcast(R), _unbroadcast(t), _unbroadcast(D)
    if len(rows) == 6:
        m_rel = D[..., 3:] - _cross(t[:, :, None, :], D[..., :3])
        out = np.concatenate(np.broadcast_arrays(D[..., :3] @ R, m_rel @ R), axis=-1) * metric
    else:
        out = (D[..., 3:] if rows[0] == 3 else D[..., :3]) @ R * metric
    return np.broadcast_to(out, shape)


def _row_matrices(X, gidx, t_c, rows, metric):
    """Prescribed rows ``(S, r, m)`` of wrench matrices ``X`` (G, 6, m) at O (``W`` of each grasp's
    program, or its ``G``) of each LP's grasp at its placement, metric applied."""
    if len(rows) == 6 or rows[0] != 3:
        return X[gidx][:, rows] * metric[None, :, None]
    # moments about the placement: m + t_c x f, row by row (no (S, m, 3) temporaries), from one
    # broadcast grasp when the sets share it (a sphere's random placements), from X itself when
    # each grasp is one set (a ring map's)
    if np.all(gidx == gidx[0]):
        W = X[gidx[:1]]
    else:
        W = X if np.array_equal(gidx, np.arange(len(X))) else X[gidx]
    f, t = W[:, :3], t_c[:, :, None]
    out = np.empty((len(gidx), 3, X.shape[2]))
    if not np.any(t_c):  # placements turned about O: the moments at O themselves
        return np.multiply(W[:, 3:], metric[:, None], out=out)
    for a, (u, v) in enumerate(((1, 2), (2, 0), (0, 1))):
        row = out[:, a]
        np.multiply(t[:, u], f[:, v], out=row)
        row -= t[:, v] * f[:, u]
        row += W[:, 3 + a]
        row *= metric[a]
    return out


def _set_keys(t_c, rows, gidx):
    """Placements that see the same projected set: same grasp and (for moments) same ``t_c``.

    ``(keys, inverse, first)`` (:func:`_unique_rows` of the grasp and the rounded ``t_c``: sorted
    rows, the first placement of each).  Where the grasp alone picks the set (force rows, or
    one ``t_c`` for every placement, as a ring map's rotations about O), the runs of ``gidx``
    are the sets: it is non-decreasing (:func:`_placement` flattens the placements grasp by
    grasp)."""
    moments = len(rows) == 3 and rows[0] == 3
    tc = np.round(t_c, 12) if moments else t_c
    if moments and not np.all(tc == tc[:1]):
        return _unique_rows(np.column_stack([gidx, tc]))
    new = np.ones(len(gidx), dtype=bool)
    np.not_equal(gidx[1:], gidx[:-1], out=new[1:])
    first = np.flatnonzero(new)
    keys = np.column_stack([gidx[first], tc[first]]) if moments else gidx[first, None] * 1.0
    return keys, np.cumsum(new) - 1, first


def _unique_rows(key: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rows, inverse, first)``: the distinct rows of ``key``, as ``np.unique(key, axis=0,
    return_index=True, return_inverse=True)`` gives them, by one stable lexicographic sort of
    the rows (np.unique's row view costs 3-5x as much)."""
    order = np.lexsort(key.T[::-1])  # column 0 first
    ranked = key[order]
    new = np.ones(len(ranked), dtype=bool)
    np.any(ranked[1:] != ranked[:-1], axis=1, out=new[1:])
    inverse = np.empty(len(ranked), dtype=int)
    inverse[order] = np.cumsum(new) - 1
    return ranked[new], inverse, order[new]


def _placement(R, t):
    """``(gidx, t_c)``: each placement's grasp and its translation in the grasp's frame
    ``t_c = R^T t`` (the row ``t^T R``), placements flattened grasp by grasp."""
    G, N = R.shape[:2]
    gidx = np.repeat(np.arange(G), N)
    if not np.any(t):  # rotations about O (a ring map's azimuths): R^T 0 = 0, no products
        return gidx, np.zeros((G * N, 3))
    t_c = _unbroadcast(t)[:, :, None, :] @ _unbroadcast(R)
    return gidx, np.broadcast_to(t_c, (G, N, 1, 3)).reshape(-1, 3)


@dataclass(frozen=True, eq=False)
class _Batch:
    """The placements of a batch and their directions in the prescribed rows: ``R (G, N, 3, 3)``,
    ``t (G, N, 3)``, ``Dl (G, N, n_t, r)`` (:func:`_placed_directions`), ``rows`` and their
    ``metric``; and its grasps' force programs as arrays over the grasps (primitive wrenches
    ``W (G, 6, m)``, limits, pyramid keys), which every method reads."""

    R: np.ndarray
    t: np.ndarray
    Dl: np.ndarray
    rows: list
    metric: np.ndarray
    programs: ProgramStack
    known_sets: tuple | None = None  # (gidx, t_c, keys, inverse, first), when the caller has them

    @property
    def sets(self) -> tuple:
        """``(gidx, t_c, keys, inverse, first)``: :func:`_placement` and :func:`_set_keys`."""
        if self.known_sets is not None:
            return self.known_sets
        gidx, t_c = _placement(self.R, self.t)
        return (gidx, t_c, *_set_keys(t_c, self.rows, gidx))

    def take(self, idx) -> _Batch:
        """The placements of grasps ``idx`` only."""
        R, t, Dl, programs = self.R[idx], self.t[idx], self.Dl[idx], self.programs.take(idx)
        return _Batch(R, t, Dl, self.rows, self.metric, programs)


def _by_support(grasps, b: _Batch):
    Dl, rows, metric, programs = b.Dl, b.rows, b.metric, b.programs
    keys = programs.keys
    if len(set(keys)) > 1:  # different pyramids may have different edges: one batch per kind
        values = np.empty(Dl.shape[:3])
        flat = np.zeros(Dl.shape[:3], dtype=bool)
        for key in dict.fromkeys(keys):
            idx = [g for g, k in enumerate(keys) if k == key]
            values[idx], flat[idx] = _by_support([grasps[g] for g in idx], b.take(idx))
        return values, flat
    G, N, n_t, r = Dl.shape
    gidx, t_c, uniq, inv, first = b.sets
    Wset = _row_matrices(programs.W, gidx[first], t_c[first], rows, metric)
    fmax = programs.b_ub[gidx[first]]  # normal limits only: the grasps' max_normal_force
    blocks = _blocks(programs.normal[0])
    points = [
        np.swapaxes(Wset[:, :, b], 1, 2) * fmax[:, i, None, None] for i, b in enumerate(blocks)
    ]
    ekey = (keys[0], tuple(c.torsion for c in grasps[0].contacts))  # affine invariant: one per kind
    if (data := _EDGES.get(ekey)) is None:
        if len(_EDGES) > 4096:  # bounded: a long session plans many maps
            _EDGES.clear()
        data = _EDGES[ekey] = support_edges([programs.W[0][:, b] for b in blocks])
    counts = np.bincount(inv, minlength=len(uniq))
    K = int(counts.max())
    if np.all(counts == K) and np.all(inv[1:] >= inv[:-1]):
        # each set's placements come together, as many for every set (a ring map's azimuths of
        # each grasp): the directions are already in their sets' slots
        s = support_reach(points, Dl.reshape(len(uniq), K * n_t, r), data).reshape(-1, n_t)
        return s.reshape(G, N, n_t), np.isnan(s).reshape(G, N, n_t)
    dirs = np.zeros((len(uniq), K * n_t, r))
    slot = np.zeros(G * N, dtype=int)
    order = np.argsort(inv, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot[order] = np.arange(G * N) - np.repeat(starts, counts)
    # placement p's directions fill slot slot[p] of its set's K slots of n_t directions each
    dirs.reshape(len(uniq), K, n_t, r)[inv, slot] = Dl.reshape(G * N, n_t, r)
    s = support_reach(points, dirs, data)
    out = s.reshape(len(uniq), K, n_t)[inv, slot]
    return out.reshape(G, N, n_t), np.isnan(out).reshape(G, N, n_t)


def _by_simplex(batch: _Batch, mask=None):
    """The batched simplex on the rows of :func:`fracgrasp.grasping.quality.task_rows`.

    ``W_r alpha = s d`` becomes ``(P W_r) alpha = s (P d)``, ``P = S^-1 U^T`` from the SVD of the
    placement's ``M G_r`` (one per distinct projected set), as :func:`fracgrasp.max_wrench` does:
    the raw rows of two tips are dependent, and a tip moved 1e-9..1e-4 m off an antipodal pair
    left a near-zero row that the tableau's row scaling blew up into a constraint pinning
    ``s = 0``.  A direction outside the span by more than ``SPAN_TOL`` is an exact 0, unsolved."""
    Dl, rows, metric = batch.Dl, batch.rows, batch.metric
    G, N, n_t, r = Dl.shape
    gidx, t_c, _, inv, first = batch.sets
    at = (gidx[first], t_c[first], rows, metric)
    Wc = _row_matrices(batch.programs.W, *at)  # (S, r, m)
    P, U, _ = task_rows(_row_matrices(batch.programs.G, *at))
    E = P @ Wc  # (S, K, m): independent rows of unit scale
    lp = np.repeat(np.arange(G * N), n_t)
    d = Dl.reshape(-1, r)
    length = np.linalg.norm(d, axis=1)  # Ad^-1 does not keep lengths: s is per unit of d
    d = d / length[:, None]
    sel = np.arange(lp.size) if mask is None else np.nonzero(mask.reshape(-1))[0]
    out = np.full(lp.size, np.nan)
    out[sel] = 0.0  # kept where d is outside the span: no contact forces reach it
    sets = inv[lp[sel]]
    ds, Us = d[sel], U[sets]  # gathered once for the three products
    e = np.einsum("bkr,br->bk", P[sets], ds)
    inside = np.einsum("brk,bk->br", Us, np.einsum("brk,br->bk", Us, ds))
    inside = np.linalg.norm(ds - inside, axis=1) <= SPAN_TOL
    sel, sets, e = sel[inside], sets[inside], e[inside]
    e_norm = np.linalg.norm(e, axis=1)
    A, b = batch.programs.A_ub, batch.programs.b_ub
    if bool(np.all(A == A[0])) and bool(np.all(b == b[0])):
        A, b = A[0], b[0]  # one set of limits: broadcast, not copied per LP
    else:
        g_lp = gidx[lp[sel]]
        A, b = A[g_lp], b[g_lp]
    s, n_fb = _distinct_lps(E, (A, b), e / e_norm[:, None], sets, n_t)
    out[sel] = s / e_norm / length[sel]
    return out.reshape(G, N, n_t), n_fb


def _distinct_lps(E, limits, d, sets, n_t):
    """:func:`fracgrasp.grasping.simplex.simplex_reach` on each distinct LP once: where a set
    serves more LPs than one placement's ``n_t`` directions (a ring map's azimuths, whose
    rotations about the axis leave the twist the same to the last bit), LPs of the same set and
    bitwise the same direction are one LP, solved once and copied (``(s, n_fallback)``)."""
    A, b = limits
    if len(sets) and np.bincount(sets).max() > n_t:
        _, back, first = _unique_rows(np.column_stack([sets, d]))
        if len(first) < len(sets):
            per_lp = np.ndim(A) == 3
            lim = (A[first], b[first]) if per_lp else (A, b)
            s, n_fb = simplex_reach(E, *lim, d[first], index=sets[first])
            return s[back], n_fb
    return simplex_reach(E, A, b, d, index=sets)


def _by_hull(grasps, b: _Batch, torque_scale):
    """One Qhull per distinct projected set (the pre-engine fast path, kept for two contacts)."""
    Dl, rows, metric = b.Dl, b.rows, b.metric
    G, N, n_t, r = Dl.shape
    out = np.empty((G * N, n_t))
    flat = Dl.reshape(G * N, n_t, r)
    if len(rows) == 6:
        for g, grasp in enumerate(grasps):
            poly = grasp_wrench_space(grasp, "Linf", torque_scale).polytope
            out[g * N : (g + 1) * N] = poly.reach(flat[g * N : (g + 1) * N].reshape(-1, 6)).reshape(
                N, n_t
            )
        return out.reshape(G, N, n_t)
    gidx, t_c, uniq, inv, first = b.sets
    blocks = _blocks(b.programs.normal[0])
    Wsets = _row_matrices(b.programs.W, gidx[first], t_c[first], rows, metric)
    for u in range(len(uniq)):
        idx = np.nonzero(inv == u)[0]
        Wset = Wsets[u]
        fmax = grasps[gidx[idx[0]]].max_normal_force
        sets = [
            np.vstack([np.zeros(3), f * Wset[:, b].T]) for f, b in zip(fmax, blocks, strict=True)
        ]
        poly = Polytope.from_points(minkowski_vertices(sets, prune_last=False))
        out[idx] = poly.reach(flat[idx].reshape(-1, r)).reshape(len(idx), n_t)
    return out.reshape(G, N, n_t)


METHODS = ("auto", "support", "hull", "simplex")  # of max_wrench_batch

SIMPLEX_FLOP_COST: dict = {"compiled": 7.4, "numpy": 2.3}
"""Time of one flop of the batched simplex in units of one flop of the support functions, on
the compiled and the numpy path, for ``'auto'``'s choice between them (:func:`_support_pays`):
the simplex's flops come with ratio tests, certification and per-LP set-up, the numpy support
functions' with their ``(G, n_d, J)`` temporaries.  Measured by benchmarks/fit_simplex_cost.py
(benchmarks/bench_engine.py's ring maps, 2 and 4 contacts, 500 sets x 60 directions, and sphere
cases, 3-6 tips, 10,000 sets x 3 directions, both methods forced on both paths, CPU time): the
per-case factors were 1.1-11.9 on the compiled path (6.2-11.9 on the sphere cases) and 0.77-2.0
on the numpy path (its bounded-variable simplex); 'auto' picks the faster method in every case
for a constant in [5.7, 9.7) compiled, [0.89, 5.7) numpy, and each constant is the geometric
middle of its interval (the 2-core machine at load ~13-16).  Measured again after the compiled
simplex (2.4x) and support functions (1.2x) got faster (2026-12-22, load 1.5): factors
2.7-6.2 compiled, 0.75-2.2 numpy, and the same intervals, [5.71, 9.70) and [0.89, 5.71), so
the constants stand."""


def _support_pays(programs: ProgramStack, sets, rows, n_t) -> bool:
    """True when the support functions of the point contacts' planar sets should cost less than
    one simplex per LP, by their flop counts (:func:`support_flops`, :func:`simplex_flops`).

    The support functions build every facet of each distinct projected set once and serve its
    directions; the simplex pays per LP.  A map of few placements with many directions (one
    set per site and roll, 60 directions) goes to the support functions; random placements
    with three directions each (one set per placement) go to the simplex beyond three contacts
    on the compiled path, beyond two on the numpy path."""
    n_sets, n_lp = len(sets[2]), len(sets[0])  # distinct projected sets, placements
    blocks = [len(b) for b in _blocks(programs.normal[0])]
    set_flops, dir_flops = support_flops(blocks)
    support = n_sets * set_flops + n_lp * n_t * dir_flops
    p, m = programs.A_ub.shape[1:]
    cost = SIMPLEX_FLOP_COST["compiled" if kernels.enabled() else "numpy"]
    return support <= cost * n_lp * n_t * simplex_flops(len(rows), p, m)


def support_flops(blocks) -> tuple[int, int]:
    r"""Flops of the planar support functions: per distinct set, and per direction on top.

    Parameters
    ----------
    blocks : sequence of int
        Generators per contact (:math:`n_s` for a point contact's pyramid).

    Returns
    -------
    set_flops, direction_flops : int
        Per set: each contact's polygon edges (:math:`2 n_s` pyramid edges, each a cross product
        and a side test over the :math:`V = n_s + 1` points, :math:`\approx 6 V` flops), every
        pair of kept edges (:math:`\approx V^2` per contact pair: a cross product, two sign tests,
        the height :math:`a \cdot (s_i + s_j)`, the other contacts' :math:`\max_k a \cdot p_k`
        and the division by it, :math:`28 + 5 (n_c - 2) V`), and both sides of each contact's
        plane.  Per direction: :math:`a_j \cdot d` and the running maximum over the facets,
        6 flops each, about half the edge pairs being facets.  This is the cost model that
        ``'auto'`` weighs against :func:`simplex_flops` (with :data:`SIMPLEX_FLOP_COST`, measured
        with it), not a count of what the compiled kernel runs: the kernel sorts each polygon's
        edges once by the side of the facet test and builds only the pairs that are facets
        (:func:`fracgrasp.grasping.kernels.planar_facets` counts those; benchmarks/bench_limit.py
        gives both).

    Examples
    --------
    Two 15-sided pyramids (the two-contact map of benchmarks/bench_limit.py):

    >>> support_flops([15, 15])
    (13968, 792)
    """
    n = len(blocks)
    V = [b + 1 for b in blocks]
    edges = sum(2 * b * (12 + 6 * v) for b, v in zip(blocks, V, strict=True))
    pairs, facets = 0, 2 * n
    for i in range(n):
        for j in range(i + 1, n):
            others = sum(V[k] for k in range(n) if k not in (i, j))
            pairs += V[i] * V[j] * (28 + 5 * others)
            facets += V[i] * V[j] // 2
    planes = sum(2 * 5 * (sum(V) - v) for v in V)
    return edges + pairs + planes, 6 * facets


def simplex_flops(r: int, p: int, m: int) -> int:
    r"""Flops of one LP of the batched simplex: :math:`r - 1 + p` rows and :math:`m + p + 1`
    columns, about twice as many pivots as constraint rows (measured: 11 on average for four
    tips, six rows), each a rank-one update of the tableau (2 flops an entry).

    Examples
    --------
    >>> simplex_flops(3, 4, 60)  # four tips, moments prescribed: a 7 x 65 tableau
    10920
    """
    rows, cols = r - 1 + p + 1, m + p + 1
    return 2 * (rows - 1) * (2 * rows * cols)


def _inputs(grasps, rotations, translations, directions, rows, torque_scale):
    grasps = [grasps] if isinstance(grasps, Grasp) else list(grasps)
    if not grasps or not all(isinstance(g, Grasp) for g in grasps):
        raise ValueError(f"grasps must be a Grasp or a non-empty sequence of Grasp, got {grasps!r}")
    G = len(grasps)
    R = np.asarray(rotations, dtype=float)
    t = np.asarray(translations, dtype=float)
    R = R.reshape((G, -1, 3, 3) if R.ndim == 4 else (1, -1, 3, 3))
    t = t.reshape((G, -1, 3) if t.ndim == 3 else (1, -1, 3))
    N = max(R.shape[1], t.shape[1])
    R = np.broadcast_to(R, (G, N, 3, 3))
    t = np.broadcast_to(t, (G, N, 3))
    D = np.asarray(directions, dtype=float)
    if D.shape[-1] != 6 or D.ndim not in (2, 3, 4) or not np.all(np.isfinite(D)):
        raise ValueError(f"directions must be finite 6-vectors [f; m], got shape {D.shape}")
    D = D.reshape((1,) * (4 - D.ndim) + D.shape)
    metric6 = wrench_scaling(torque_scale)
    norms = np.linalg.norm((D * metric6)[..., list(rows)], axis=-1)
    if np.any(norms == 0):
        raise ValueError(f"a direction has no component in the prescribed rows {tuple(rows)}")
    # scaled before broadcasting: directions shared by every placement are scaled once
    return grasps, R, t, np.broadcast_to(D / norms[..., None], (G, N) + D.shape[-2:]), metric6


def max_wrench_batch(
    grasps,
    placements,
    directions,
    components: str = "all",
    torque_scale: float = 1.0,
    method: str = "auto",
    ellipse_tol: float | None = None,
) -> BatchWrenches:
    r"""Eq. (15) for every rigid placement of one or more grasps and every direction, in one batch.

    Placement ``n`` of grasp ``g`` is ``grasps[g].moved(R[g, n], t[g, n])``; the answer equals
    :func:`fracgrasp.max_wrench` on it (to ~1e-12 relative, HiGHS's tolerance).

    Parameters
    ----------
    grasps : Grasp or sequence of G Grasp
        Canonical grasps with the same contacts count, pyramid sides and kinds of limits.
    placements : (R, t)
        The rigid placements: rotations ``R``, array_like (N, 3, 3) or (G, N, 3, 3), and
        translations ``t``, array_like (N, 3) or (G, N, 3), m (as :meth:`fracgrasp.GraspSite.placements`
        returns them).
    directions : array_like (n_t, 6), (N, n_t, 6) or (G, N, n_t, 6)
        Task directions :math:`[f; m]` at O (only their directions matter).
    components, torque_scale
        As in :func:`fracgrasp.max_wrench`.
    method : {'auto', 'support', 'hull', 'simplex'}
        ``'auto'``: for three prescribed rows with point contacts' normal limits, the support
        functions or the simplex, whichever needs fewer flops (:func:`support_flops` per distinct
        projected set and direction against :func:`simplex_flops` per LP, weighted by
        :data:`SIMPLEX_FLOP_COST`: few placements with many directions take the support
        functions, random placements of many contacts the simplex); the
        shared :math:`L_\infty` hull for six rows and two contacts with those limits; the batched
        simplex otherwise (any limits, any number of contacts).  ``'hull'`` builds one Qhull of the
        Minkowski sum per distinct projected set (fast for two contacts, blows up beyond).
        With :class:`fracgrasp.EllipticFriction` contacts the method gains ``'+ellipse-bounds'``:
        values of the inscribed polygons, certified within :attr:`BatchWrenches.gap` of the exact
        cone by the circumscribed ones (``'+ellipse-inner'``, no gap, for elliptic soft fingers).
    ellipse_tol : float, optional
        Refine the elliptic pyramids (double ``n_sides``) until every gap is at most this.

    Examples
    --------
    A two-finger grasp of a 1 cm cylinder (:math:`\mu = 0.5`, 10 N each, closing along x) twists
    :math:`2 \mu f r = 0.1` N·m about z, and nothing about its closing axis; turned by 90 deg
    about z it closes along y, and the two directions swap:

    >>> from fracgrasp.grasping.grasp import antipodal_grasp
    >>> g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=64)
    >>> rz = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    >>> P, D = ([np.eye(3), rz], np.zeros((2, 3))), [[0, 0, 0, 0, 0, 1.0], [0, 0, 0, 1.0, 0, 0]]
    >>> res = max_wrench_batch(g, P, D, "moment")
    >>> res.values.round(9).tolist()
    [[[0.1, 0.0], [0.1, 0.1]]]

    'auto' took the support functions or the simplex by their flop counts, weighted per path
    (:data:`SIMPLEX_FLOP_COST`: on four LPs the support functions on the compiled path, the
    simplex on the numpy path); both methods give these values:

    >>> res.method in ("support", "simplex")
    True
    >>> [np.allclose(max_wrench_batch(g, P, D, "moment", method=m).values, res.values, atol=1e-12)
    ...  for m in ("support", "simplex")]
    [True, True]
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    rows = list(components_rows(components))
    if len(rows) not in (3, 6):  # the engine's paths pull back three or six rows
        raise ValueError(
            f"components {components!r} prescribes {len(rows)} rows; max_wrench_batch takes "
            "'moment', 'force' or 'all' (a pull's rows: fracgrasp.quality_map with "
            "MapOptions(components='axial_moment'), or fracgrasp.max_wrench per grasp)"
        )
    rotations, translations = placements
    grasps, R, t, D, metric6 = _inputs(
        grasps, rotations, translations, directions, rows, torque_scale
    )
    programs = program_stack(grasps)  # raises for programs of two shapes
    if not programs.bounded:
        raise ValueError(
            "every grasp needs a normal-force or total-force limit (else w* is unbounded)"
        )
    normal_only = _normal_limits_only(programs)
    gidx, t_c = _placement(R, t)
    sets = (gidx, t_c, *_set_keys(t_c, rows, gidx))
    if method == "auto":  # soft fingers: 3-D sets, the simplex (benchmarks/bench_soft_map.py)
        if len(rows) == 3 and normal_only and not any(g.soft for g in grasps):
            method = "support" if _support_pays(programs, sets, rows, D.shape[2]) else "simplex"
        elif len(rows) == 6 and normal_only and grasps[0].n_contacts == 2:
            method = "hull"
        else:
            method = "simplex"
    if method in ("support", "hull") and not normal_only:
        raise ValueError(f"method {method!r} needs per-contact normal limits only; use 'simplex'")
    if method == "support" and len(rows) != 3:
        raise ValueError("method 'support' needs three prescribed rows ('moment' or 'force')")
    job = _Job(R, t, D, rows, metric6, method, torque_scale, (grasps, programs), sets)
    solve = partial(_solve, job)  # grasps -> values
    if (elliptic := any(g.elliptic for g in grasps)) and all(map(certifiable, grasps)):
        inner, _, gap, n_fb = ellipse_bounds(solve, grasps, ellipse_tol)
        return BatchWrenches(inner, method + "+ellipse-bounds", n_fb, gap)
    values, n_fb = solve(grasps)  # elliptic soft fingers: the inner polytope, no certificate
    return BatchWrenches(values, method + ("+ellipse-inner" if elliptic else ""), n_fb)


@dataclass(frozen=True, eq=False)
class _Job:
    """A batch's inputs once checked (:func:`_inputs`) and the method chosen for them."""

    R: np.ndarray
    t: np.ndarray
    D: np.ndarray
    rows: list
    metric6: np.ndarray
    method: str
    torque_scale: float
    programs: tuple  # (the batch's own grasps, their ProgramStack), built once
    sets: tuple  # the placements' projected sets (_Batch.sets)


def _solve(job: _Job, grasps):
    """Values ``(G, N, n_t)`` and HiGHS fallbacks of the pyramid model by one chosen method, for
    the batch's ``G`` grasps or, in their order, others in their place (ellipse_bounds' outer and
    refined pyramids): the placements and their sets (``job.sets``) are the batch's."""
    if len(grasps) != job.R.shape[0]:
        raise ValueError(f"_solve takes the batch's {job.R.shape[0]} grasps, got {len(grasps)}")
    own, programs = job.programs
    if not all(map(operator.is_, grasps, own)):  # ellipse_bounds' outer and refined pyramids
        programs = program_stack(grasps)
    rows, metric6, method = job.rows, job.metric6, job.method
    metric = metric6[rows]
    Dl = _placed_directions(job.R, job.t, job.D, rows, metric if len(rows) == 3 else metric6)
    b = _Batch(job.R, job.t, Dl, rows, metric, programs, job.sets)
    n_fb = 0
    if method == "support":
        values, flat = _by_support(grasps, b)
        if flat.any():  # a flat projected set: those placements go through the simplex
            redo, n_fb = _by_simplex(b, mask=flat)
            values = np.where(flat, redo, values)
    elif method == "hull":
        values = _by_hull(grasps, b, job.torque_scale)
    else:
        values, n_fb = _by_simplex(b)
    W_max = np.abs(programs.W).max(axis=(1, 2))
    scale = np.maximum(1.0, W_max * programs.b_ub.max(axis=1))
    values = np.where(values <= 1e-9 * scale[:, None, None], 0.0, values)
    return values, n_fb


def fast_max_wrench(
    grasp,
    rotations,
    translations,
    directions,
    components: str = "all",
    torque_scale: float = 1.0,
    method: str = "auto",
) -> np.ndarray:
    r"""Eq. (15) for many rigid placements of one grasp at once (the batch engine).

    Candidate ``k`` is ``grasp.moved(rotations[k], translations[k])``; the answer equals one
    :func:`fracgrasp.max_wrench` per candidate and direction, for every grasp it accepts (any
    contacts count, normal limits, a total-force budget, actuator limits, eq. 12-13; elliptic
    contacts give the inner polygon's value).  :func:`max_wrench_batch` does the work, picks the
    method and says which.  A direction outside the reachable set gets :math:`s = 0`.

    Parameters
    ----------
    grasp : Grasp
        The canonical grasp (needs ``max_normal_force`` or ``max_total_normal_force``).
    rotations : array_like (N, 3, 3)
        ``R`` of each placement (rotation matrices).
    translations : array_like (N, 3)
        ``t`` of each placement, m.
    directions : array_like (n_t, 6) or (N, n_t, 6)
        Task directions :math:`[f; m]` at O (only their directions matter).
    components, torque_scale
        As in :func:`fracgrasp.max_wrench`.
    method : {'auto', 'support', 'hull', 'simplex'}
        See :func:`max_wrench_batch`.

    Returns
    -------
    ndarray (N, n_t)
        :math:`s = \lVert w^* \rVert` in the :math:`[f; m / L]` norm of the prescribed rows, as
        :func:`fracgrasp.max_wrench`.
    """
    if grasp.max_normal_force is None and grasp.max_total_normal_force is None:
        raise ValueError(
            "fast_max_wrench needs max_normal_force or max_total_normal_force (otherwise w* is unbounded)"
        )
    D = np.asarray(directions, dtype=float)
    res = max_wrench_batch(
        grasp, (rotations, translations), D, components, torque_scale, method=method
    )
    return res.values[0]
