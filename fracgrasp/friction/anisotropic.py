"""Anisotropic friction, eq. (10) of the paper, and its friction pyramids, eq. (11).

The model is ``||f_t|| = u^T M u ||f_n||`` for a unit sliding direction ``u``
in the contact's tangent plane, with ``M = [[mxx, mxy], [mxy, myy]]``.
Directions are angles in radians from the contact frame's tangent-x axis.

Writing ``a = (mxx + myy) / 2``, ``b = sqrt(((mxx - myy) / 2)^2 + mxy^2)``
and ``phi0`` for the direction of largest friction, the polar curve of the
model is ``r(phi) = a + b cos 2(phi - phi0)``, with principal coefficients
``mu_max = a + b`` and ``mu_min = a - b`` (the eigenvalues of ``M``).

Convexity
---------
A friction limit set must be convex, and the set bounded by ``r(phi)`` is not
always.  A polar curve is convex where ``r^2 + 2 r'^2 - r r'' >= 0``.  With
``c = cos 2(phi - phi0)`` this is ``a^2 + 6 a b c + 8 b^2 - 3 b^2 c^2``, a
concave function of ``c`` whose minimum over ``[-1, 1]`` is at ``c = -1``
(the low-friction direction): ``(a - b)(a - 5 b)``.  So for a positive definite
``M`` the curve is convex iff ``a >= 5 b``, i.e. iff
``mu_max / mu_min <= 6 / 4 = 1.5`` (:data:`CONVEXITY_RATIO_LIMIT`).  Table 2's
Tomato has ``mu_max / mu_min ~ 1.98``: its curve is dented around the
low-friction direction, and the paper's pyramid (generators on the curve) then
has a hull that claims more friction than the model allows there.
:func:`friction_pyramid` offers both that pyramid (``kind='paper'``) and a
conservative one (``kind='conservative'``) whose hull never exceeds the curve.
"""

from __future__ import annotations

import csv
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import overload

import numpy as np

from ..core import paths
from ..core.validation import representable
from .elliptic import EllipticFriction  # a second friction model; it imports nothing here

__all__ = [
    "IncrementalLP",
    "quiet_highs",
    "hull_edges",
    "hull_radial_function",
    "AnisotropicFriction",
    "CONVEXITY_RATIO_LIMIT",
    "ConvexityReport",
    "FrictionPyramid",
    "TABLE2_FILE",
    "as_friction",
    "friction_pyramid",
    "load_friction_table",
    "pyramid_overclaim",
]


# -- the warm-started LP of the conservative pyramid's cutting planes --------------------------
# A small LP solved again and again as rows are added: the cutting-plane loops' solver.


class IncrementalLP:
    """``min sum w`` s.t. ``A w <= b``, ``w >= lower``, with rows added between solves (HiGHS).

    A cutting-plane loop (the conservative friction pyramid of
    :func:`fracgrasp.friction.anisotropic.friction_pyramid`) solves this LP once per round with a few more
    rows; highspy keeps the model and its basis, so each round is a short warm start, where
    scipy's ``linprog`` rebuilds and presolves the whole LP every round
    (``benchmarks/bench_pyramid.py`` measures the difference).

    Examples
    --------
    >>> lp = IncrementalLP(np.zeros(2))
    >>> lp.add_rows([[-1.0, -2.0]], [-2.0])  # w0 + 2 w1 >= 2
    >>> [round(float(v), 12) for v in lp.solve()]
    [0.0, 1.0]
    >>> lp.add_rows([[-2.0, -1.0]], [-2.0])  # 2 w0 + w1 >= 2
    >>> [round(float(v), 12) for v in lp.solve()]
    [0.666666666667, 0.666666666667]
    """

    def __init__(self, lower: np.ndarray):
        import highspy

        self._highs = quiet_highs()
        self._highs.setOptionValue("primal_feasibility_tolerance", 1e-10)
        self._inf = highspy.kHighsInf
        self._optimal = highspy.HighsModelStatus.kOptimal
        n = len(lower)
        self._n = n
        self._highs.addVars(n, np.asarray(lower, dtype=float), np.full(n, self._inf))
        self._highs.changeColsCost(n, np.arange(n, dtype=np.int32), np.ones(n))

    def add_rows(self, rows, rhs) -> None:
        """Append the rows ``rows @ w <= rhs`` (dense, one list per row)."""
        if not rows:
            return
        a = np.asarray(rows, dtype=float)
        m = len(a)
        starts = np.arange(0, m * self._n, self._n, dtype=np.int32)
        cols = np.tile(np.arange(self._n, dtype=np.int32), m)
        lower = np.full(m, -self._inf)
        self._highs.addRows(m, lower, np.asarray(rhs, dtype=float), a.size, starts, cols, a.ravel())

    def solve(self) -> np.ndarray:
        """The optimal ``w`` of the LP as it stands; ``RuntimeError`` if HiGHS finds none."""
        self._highs.run()
        status = self._highs.getModelStatus()
        if status != self._optimal:
            raise RuntimeError(
                f"LP not solved to optimality: {self._highs.modelStatusToString(status)}"
            )
        return np.array(self._highs.getSolution().col_value)


def quiet_highs():
    """A ``highspy.Highs`` with logging off from the start.

    ``highspy.Highs()`` prints its banner while it sets itself up, before any option can be set;
    the subclass turns logging off at that step, so notebooks and reports stay clean.
    """
    import highspy

    class QuietHighs(highspy.Highs):
        def enableCallbacks(self):  # noqa: N802 - highspy's name
            self.setOptionValue("output_flag", False)
            super().enableCallbacks()

    return QuietHighs()


# -- 2-D hulls of a pyramid's generators -------------------------------------------------------
# Convex hulls in the plane: the tangential hull of a friction pyramid, eq. (11).


def hull_edges(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Counter-clockwise convex hull of 2-D ``points`` that contains the origin strictly inside.

    Parameters
    ----------
    points : ndarray (n, 2)
        Tangential parts of a pyramid's generators (at unit normal force), or any 2-D points.

    Returns
    -------
    idx : ndarray of int (n_h,)
        Indices of the hull's vertices in ``points``, counter-clockwise.
    vertices : ndarray (n_h, 2)
        ``points[idx]``.
    lines : ndarray (n_h, 3)
        Edge ``e`` (from vertex ``e`` to ``e + 1``) as the line ``n_e . x = h_e``: unit outward
        normal ``n_e`` and offset ``h_e > 0``, stacked ``[n_e, h_e]``.

    Raises
    ------
    ValueError
        If the hull has fewer than three vertices or does not contain the origin strictly.

    Examples
    --------
    >>> idx, _, lines = hull_edges(np.array([[1.0, 0], [0, 1], [-1, 0], [0, -1], [0.1, 0.1]]))
    >>> idx.tolist(), lines[:, 2].round(6).tolist()
    ([2, 3, 0, 1], [0.707107, 0.707107, 0.707107, 0.707107])
    """
    pts = np.asarray(points, dtype=float)
    # Andrew's monotone chain: robust for the few generators of a pyramid.
    order = np.lexsort((pts[:, 1], pts[:, 0]))

    def cross(o, a, b):
        return (pts[a, 0] - pts[o, 0]) * (pts[b, 1] - pts[o, 1]) - (pts[a, 1] - pts[o, 1]) * (
            pts[b, 0] - pts[o, 0]
        )

    lower: list[int] = []
    for q in order:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(int(q))
    upper: list[int] = []
    for q in order[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(int(q))
    idx = np.array(lower[:-1] + upper[:-1])
    hull = pts[idx]
    d = np.roll(hull, -1, axis=0) - hull
    normals = np.column_stack([d[:, 1], -d[:, 0]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    h = np.einsum("ij,ij->i", normals, hull)
    if len(hull) < 3 or np.any(h <= 0):
        raise ValueError("the pyramid's tangential hull must contain the origin strictly inside")
    return idx, hull, np.column_stack([normals, h])


def hull_radial_function(points, direction_rad) -> np.ndarray:
    """Radial function of the convex hull of 2-D ``points`` (origin inside): its reach along ``direction_rad``.

    For the hull ``{x : n_e . x <= h_e}`` the reach along ``u`` is
    ``1 / max_e (n_e . u / h_e)``.

    Examples
    --------
    >>> square = [[1, 0], [0, 1], [-1, 0], [0, -1]]
    >>> round(float(hull_radial_function(square, np.pi / 4)), 12)  # edge midpoint
    0.707106781187
    """
    _, _, lines = hull_edges(np.asarray(points, dtype=float))
    phi = np.asarray(direction_rad, dtype=float)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    support = (u @ lines[:, :2].T) / lines[:, 2]
    return 1.0 / support.max(axis=-1)


CONVEXITY_RATIO_LIMIT: float = 1.5
"""Largest ``mu_max / mu_min`` for which the polar curve ``u^T M u`` bounds a convex set.

Derived in the module docstring: convex iff ``a >= 5 b``, i.e. ``(a + b) / (a - b) <= 3 / 2``.
"""

TABLE2_FILE: str = "friction_table2.csv"
"""File name in ``data/`` of Table 2 (the ground truth of the simulated rig)."""

_UNIT_TOL = 1e-12
"""Relative tolerance under which a hull/curve ratio counts as 1 (floating-point noise)."""


def _check_finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


@dataclass(frozen=True)
class ConvexityReport:
    """Whether the polar curve ``r(phi) = u^T M u`` bounds a convex set, and by how much not.

    Attributes
    ----------
    convex : bool
        True iff ``ratio <= limit``.
    ratio : float
        ``mu_max / mu_min`` (``inf`` when ``mu_min <= 0``).
    limit : float
        :data:`CONVEXITY_RATIO_LIMIT` (1.5).
    hull_overclaim : float
        ``max_phi rho_H(phi) / r(phi)`` where ``rho_H`` is the radial function of
        the convex hull of the curve: the worst over-claim of *any* pyramid with
        generators on the curve, reached as ``n_sides -> inf``.  1 when convex.
    worst_direction_rad : float
        Direction of that worst over-claim (the low-friction direction), in ``[0, pi)``.
    """

    convex: bool
    ratio: float
    limit: float
    hull_overclaim: float
    worst_direction_rad: float

    def __post_init__(self) -> None:
        if not self.ratio >= 1.0:
            raise ValueError(f"ratio must be >= 1 (mu_max / mu_min), got {self.ratio!r}")
        if not self.hull_overclaim >= 1.0:
            raise ValueError(f"hull_overclaim must be >= 1, got {self.hull_overclaim!r}")

    def __str__(self) -> str:
        state = "convex" if self.convex else "NOT convex"
        return (
            f"{state}: mu_max/mu_min = {self.ratio:.4f} (limit {self.limit}); hull of the curve "
            f"over-claims by up to {100 * (self.hull_overclaim - 1):.2f}% at "
            f"{math.degrees(self.worst_direction_rad):.1f} deg"
        )


@dataclass(frozen=True, eq=False)
class FrictionPyramid:
    """Eq. (11): an ``n_sides``-sided friction pyramid and which construction made it.

    Attributes
    ----------
    friction : AnisotropicFriction
        The model the pyramid approximates.
    n_sides : int
        Number of generators.
    kind : str
        ``'paper'`` (tangential parts on the curve, as eq. (11) is used in the
        paper) or ``'conservative'`` (shrunk so the hull never exceeds the curve).
    generators : ndarray, shape (n_sides, 3)
        Rows ``[t_x, t_y, 1]`` in the contact frame (tangent x, tangent y, inward
        normal); each generator has unit normal component.
    shrink : ndarray, shape (n_sides,)
        Factor applied to each paper generator's tangential part (all 1 for
        ``'paper'``, and for ``'conservative'`` whenever the paper pyramid does not
        over-claim; otherwise below 1 around the dent of the curve).
    paper_overclaim : float
        ``max_phi rho_paper(phi) / u^T M u`` of the *paper* pyramid's hull, computed
        exactly edge by edge (1 when it never over-claims).
    worst_direction_rad : float
        Direction in ``[0, 2 pi)`` where the paper pyramid over-claims most
        (``nan`` when it never over-claims).
    """

    friction: AnisotropicFriction
    n_sides: int
    kind: str
    generators: np.ndarray = field(repr=False)
    shrink: np.ndarray = field(repr=False)
    paper_overclaim: float
    worst_direction_rad: float

    def __post_init__(self) -> None:
        if self.kind not in ("paper", "conservative"):
            raise ValueError(f"kind must be 'paper' or 'conservative', got {self.kind!r}")
        gens = np.array(self.generators, dtype=float)
        if gens.shape != (self.n_sides, 3):
            raise ValueError(f"generators must have shape ({self.n_sides}, 3), got {gens.shape}")
        shrink = np.array(self.shrink, dtype=float)
        if shrink.shape != (self.n_sides,) or not np.all((shrink > 0) & (shrink <= 1)):
            raise ValueError(f"shrink must be {self.n_sides} factors in (0, 1], got {shrink!r}")
        gens.setflags(write=False)
        shrink.setflags(write=False)
        object.__setattr__(self, "generators", gens)
        object.__setattr__(self, "shrink", shrink)

    @property
    def conservative(self) -> bool:
        """True when the hull never exceeds the model (always for ``'conservative'``)."""
        return self.kind == "conservative" or self.paper_overclaim <= 1.0

    def radial(self, direction_rad) -> np.ndarray:
        """Tangential reach of the pyramid's hull at unit normal force in direction(s) ``direction_rad``."""
        return hull_radial_function(self.generators[:, :2], direction_rad)

    def overclaim(self, direction_rad) -> np.ndarray:
        """Ratio ``hull reach / u^T M u`` per direction (> 1 means the pyramid allows more than the model)."""
        return self.radial(direction_rad) / self.friction.mu(direction_rad)


@dataclass(frozen=True)
class AnisotropicFriction:
    """Eq. (10): ``mu(u) = u^T M u`` with ``M = [[mxx, mxy], [mxy, myy]]`` (dimensionless).

    Parameters
    ----------
    mxx, mxy, myy : float
        Friction coefficients along the contact's tangent x, the coupling, and
        along tangent y.  ``mxy`` may be negative (Table 2), but ``M`` must be
        positive definite (``mxy^2 < mxx myy``: friction positive in every
        direction), or zero (frictionless); otherwise a ``ValueError``.

    Examples
    --------
    >>> f = AnisotropicFriction(0.2, 0.0, 0.3)
    >>> float(f.mu(0.0)), round(float(f.mu(np.pi / 2)), 12)
    (0.2, 0.3)
    >>> [round(float(v), 12) for v in f.principal_coefficients]
    [0.2, 0.3]
    """

    mxx: float
    mxy: float
    myy: float

    def __post_init__(self) -> None:
        for name in ("mxx", "mxy", "myy"):
            value = _check_finite(name, getattr(self, name))
            # squared in the eigenvalues; 1e154 is far beyond any friction coefficient anyway
            object.__setattr__(
                self, name, representable(name, value, power=2, what="M^2", underflow=False)
            )
        if self.mxx < 0 or self.myy < 0:
            raise ValueError(
                f"mxx and myy must be non-negative, got mxx={self.mxx!r}, myy={self.myy!r}"
            )
        # M must be positive definite: otherwise u^T M u < 0 (negative friction) in some
        # direction, e.g. (0.1, 0.5, 0.1) gives mu(135 deg) = -0.4.  The zero matrix
        # (a frictionless contact, isotropic(0)) is the one semidefinite M allowed.
        frictionless = self.mxx == self.myy == self.mxy == 0.0
        if not (self.is_positive_definite or frictionless):
            raise ValueError(
                f"M = [[mxx, mxy], [mxy, myy]] must be positive definite (u^T M u > 0 in every "
                f"direction), got mxx={self.mxx!r}, mxy={self.mxy!r}, myy={self.myy!r}: "
                f"mu = {self.min_eigenvalue!r} at {math.degrees(self.principal_directions[0]):.1f} deg; "
                "need mxy^2 < mxx myy"
            )

    @classmethod
    def isotropic(cls, mu: float) -> AnisotropicFriction:
        """Coulomb friction ``mu`` as the special case ``M = mu I``.

        Examples
        --------
        >>> AnisotropicFriction.isotropic(0.5).mu(1.234).round(12)
        np.float64(0.5)
        """
        mu = _check_finite("mu", mu)
        if mu < 0:
            raise ValueError(f"mu must be non-negative, got {mu!r}")
        return cls(mu, 0.0, mu)

    @classmethod
    def from_matrix(cls, matrix) -> AnisotropicFriction:
        """Build from a symmetric 2 x 2 matrix ``M``."""
        m = np.asarray(matrix, dtype=float)
        if m.shape != (2, 2):
            raise ValueError(f"matrix must be 2 x 2, got shape {m.shape}")
        if not np.isclose(m[0, 1], m[1, 0], rtol=1e-9, atol=1e-12):
            raise ValueError(
                f"matrix must be symmetric, got off-diagonal {m[0, 1]!r} != {m[1, 0]!r}"
            )
        return cls(m[0, 0], 0.5 * (m[0, 1] + m[1, 0]), m[1, 1])

    @classmethod
    def from_principal(
        cls, mu_max: float, mu_min: float, max_direction_rad: float
    ) -> AnisotropicFriction:
        """Model with principal coefficients ``mu_max >= mu_min >= 0`` and largest friction at ``max_direction_rad``.

        Examples
        --------
        >>> f = AnisotropicFriction.from_principal(0.4, 0.2, 0.3)
        >>> round(float(f.mu(0.3)), 12), round(float(f.mu(0.3 + np.pi / 2)), 12)
        (0.4, 0.2)
        """
        mu_max, mu_min = _check_finite("mu_max", mu_max), _check_finite("mu_min", mu_min)
        if not mu_max >= mu_min >= 0:
            raise ValueError(
                f"need mu_max >= mu_min >= 0, got mu_max={mu_max!r}, mu_min={mu_min!r}"
            )
        c, s = math.cos(max_direction_rad), math.sin(max_direction_rad)
        v = np.array([[c, -s], [s, c]])
        return cls.from_matrix(v @ np.diag([mu_max, mu_min]) @ v.T)

    @property
    def matrix(self) -> np.ndarray:
        """The 2 x 2 symmetric matrix M of eq. (10)."""
        return np.array([[self.mxx, self.mxy], [self.mxy, self.myy]])

    def mu(self, direction_rad):
        """Friction coefficient ``u^T M u`` for sliding direction(s) ``direction_rad`` (rad)."""
        phi = np.asarray(direction_rad, dtype=float)
        c, s = np.cos(phi), np.sin(phi)
        return self.mxx * c * c + 2.0 * self.mxy * c * s + self.myy * s * s

    # -- principal axes -------------------------------------------------------------
    @property
    def _ab(self) -> tuple[float, float]:
        """``(a, b)`` of ``r(phi) = a + b cos 2(phi - phi0)``."""
        return 0.5 * (self.mxx + self.myy), math.hypot(0.5 * (self.mxx - self.myy), self.mxy)

    @property
    def principal_coefficients(self) -> tuple[float, float]:
        """``(mu_min, mu_max)``: the eigenvalues of M, the extreme values of ``mu(u)``."""
        a, b = self._ab
        return a - b, a + b

    @property
    def principal_directions(self) -> tuple[float, float]:
        """``(phi_min, phi_max)`` in ``[0, pi)`` (rad): directions of least and largest friction.

        For an isotropic model (no preferred direction) this is ``(pi/2, 0)``.
        """
        phi_max = 0.5 * math.atan2(2.0 * self.mxy, self.mxx - self.myy) % math.pi
        return (phi_max + 0.5 * math.pi) % math.pi, phi_max

    @property
    def min_eigenvalue(self) -> float:
        """Smallest eigenvalue of M (``mu_min``)."""
        return self.principal_coefficients[0]

    @property
    def is_positive_definite(self) -> bool:
        """True iff M is positive definite (friction strictly positive in every direction)."""
        return self.min_eigenvalue > 0.0

    @property
    def anisotropy_ratio(self) -> float:
        """``mu_max / mu_min`` (``inf`` when M is not positive definite)."""
        lo, hi = self.principal_coefficients
        return hi / lo if lo > 0 else math.inf

    def rotated(self, angle_rad: float) -> AnisotropicFriction:
        """The same model seen from a frame rotated by ``angle_rad``: ``M' = R^T M R``.

        A direction ``phi'`` in the new frame is ``phi' + angle_rad`` in the old
        one, so ``rotated(a).mu(p) == mu(p + a)``.
        """
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        rot = np.array([[c, -s], [s, c]])
        m = rot.T @ self.matrix @ rot
        return AnisotropicFriction(m[0, 0], 0.5 * (m[0, 1] + m[1, 0]), m[1, 1])

    # -- convexity and pyramids -----------------------------------------------------------
    def convexity(self) -> ConvexityReport:
        """Convexity of the polar curve ``u^T M u`` (see the module docstring for the 1.5 limit).

        The hull over-claim is closed-form: for ``a < 5 b`` the convex hull of the
        curve is cut by the bitangent normal to the low-friction direction, at
        distance ``h = max_t (a + b - 2 b sin^2 t) sin t = (2/3)(a + b) sqrt((a + b) / (6 b))``
        from the origin, where the curve has radius ``a - b``: ``h / (a - b)``.

        Examples
        --------
        >>> print(AnisotropicFriction(0.1749, 0.0272, 0.3322).convexity())  # Table 2, Tomato
        NOT convex: mu_max/mu_min = 1.9772 (limit 1.5); hull of the curve over-claims by up to 8.25% at 170.5 deg
        """
        if not self.is_positive_definite:
            raise ValueError(
                f"convexity needs a positive definite M, got min eigenvalue {self.min_eigenvalue!r}"
            )
        a, b = self._ab
        ratio = self.anisotropy_ratio
        phi_min, _ = self.principal_directions
        convex = a >= 5.0 * b * (1.0 - _UNIT_TOL)  # the threshold itself is (marginally) convex
        if convex:
            overclaim = 1.0
        else:
            h = (2.0 / 3.0) * (a + b) * math.sqrt((a + b) / (6.0 * b))
            overclaim = max(1.0, h / (a - b))
        return ConvexityReport(convex, ratio, CONVEXITY_RATIO_LIMIT, overclaim, phi_min)

    def friction_pyramid(self, n_sides: int, conservative: bool = False) -> FrictionPyramid:
        """Eq. (11) pyramid with its provenance; see :func:`friction_pyramid`."""
        return friction_pyramid(self, n_sides, conservative=conservative)

    def pyramid(self, n_sides: int, conservative: bool = False) -> np.ndarray:
        """Eq. (11): generators of the ``n_sides``-sided friction pyramid, shape ``(n_sides, 3)``.

        Rows are ``[t_x, t_y, 1]`` in the contact frame (tangent x, tangent y,
        inward normal): each generator has unit normal component.  With
        ``conservative=False`` the tangential parts lie on the polar curve
        ``mu(phi_k) [cos phi_k, sin phi_k]`` at ``phi_k = 2 pi k / n_sides``
        (the paper's pyramid).  With ``conservative=True`` they are scaled by the
        exact factor that keeps the hull inside the curve (1 for a convex curve).
        Use :meth:`friction_pyramid` to keep the record of which one was used.

        Examples
        --------
        >>> AnisotropicFriction.isotropic(0.5).pyramid(4).round(12)[:, :2].tolist()
        [[0.5, 0.0], [0.0, 0.5], [-0.5, 0.0], [-0.0, -0.5]]
        """
        return self.friction_pyramid(n_sides, conservative=conservative).generators.copy()


@overload
def as_friction(friction: EllipticFriction) -> EllipticFriction: ...


@overload
def as_friction(friction: AnisotropicFriction | float) -> AnisotropicFriction: ...


def as_friction(friction) -> AnisotropicFriction | EllipticFriction:
    """Accept an :class:`AnisotropicFriction`, an :class:`EllipticFriction` or a Coulomb ``mu``."""
    if isinstance(friction, (AnisotropicFriction, EllipticFriction)):
        return friction
    if isinstance(friction, (int, float, np.floating, np.integer)) and not isinstance(
        friction, bool
    ):
        return AnisotropicFriction.isotropic(float(friction))
    raise TypeError(
        f"friction must be an AnisotropicFriction or a float mu, got {type(friction).__name__}"
    )


_ON_CIRCLE_TOL = 1e-3
"""``| |z| - 1 |`` below which a root ``z`` of the critical-point polynomial counts as a critical
angle (off-circle roots are not critical points; an extra candidate is harmless)."""


def _edges_min_q(friction: AnisotropicFriction, normals, a0, span):
    """Exact minima of ``q(phi) = (n_e . u(phi)) mu(phi)`` over ``[a0_e, a0_e + span_e]``, per edge.

    ``q`` is a trigonometric polynomial of degree 3 with odd harmonics only, so the critical
    points ``z = e^{i phi}`` are the unit-circle roots of a cubic in ``w = z^2``; the cubics of all
    edges are solved at once (companion matrices), the minimum is taken over those roots in the
    span and its two ends.  ``normals`` is ``(m, 2)``, ``a0`` and ``span`` ``(m,)`` (rad).
    Returns ``(q_min, phi_at_min)``, each ``(m,)``, the angles in ``[0, 2 pi)``.
    """
    normals = np.asarray(normals, dtype=float)
    a0, span = np.asarray(a0, dtype=float), np.asarray(span, dtype=float)
    e = normals[:, 0] - 1j * normals[:, 1]  # n . u = Re(e e^{i phi})
    big_b = complex(0.5 * (friction.mxx - friction.myy), -friction.mxy)  # mu = a + Re(B e^{2i phi})
    a = 0.5 * (friction.mxx + friction.myy)
    # q = sum_k c_k z^k (k = -3, -1, 1, 3); z^3 q'(phi) = sum_k i k c_k w^((k + 3) / 2)
    c = np.column_stack(
        [
            np.conj(e) * np.conj(big_b) / 4,
            np.conj(e) * a / 2 + e * np.conj(big_b) / 4,
            e * a / 2 + np.conj(e) * big_b / 4,
            e * big_b / 4,
        ]
    )
    cubic = 1j * np.array([-3, -1, 1, 3]) * c  # coefficients of w^0 .. w^3
    w = _cubic_roots(cubic)
    z = np.sqrt(w)
    z = np.concatenate([z, -z], axis=1)
    t = (np.angle(z) - a0[:, None]) % (2 * np.pi)
    inside = (np.abs(np.abs(z) - 1.0) < _ON_CIRCLE_TOL) & (t <= span[:, None])
    phis = np.column_stack([a0, a0 + span, a0[:, None] + np.where(inside, t, 0.0)])
    q = (normals[:, :1] * np.cos(phis) + normals[:, 1:2] * np.sin(phis)) * friction.mu(phis)
    q[:, 2:][~inside] = np.inf
    i = np.argmin(q, axis=1)
    rows = np.arange(len(q))
    return q[rows, i], phis[rows, i] % (2 * np.pi)


def _cubic_roots(coefficients: np.ndarray) -> np.ndarray:
    """The three roots (complex, ``(m, 3)``) of each cubic ``sum_j coefficients[:, j] w^j``.

    Rows whose cubic term vanishes (an isotropic ``M``) are solved one by one with
    :func:`numpy.roots`, the missing roots reported as ``inf`` (never on the unit circle).
    """
    m = len(coefficients)
    roots = np.full((m, 3), np.inf, dtype=complex)
    scale = np.max(np.abs(coefficients), axis=1)
    full = np.abs(coefficients[:, 3]) > 1e-14 * scale
    if np.any(full):
        monic = coefficients[full, :3] / coefficients[full, 3:4]
        companion = np.zeros((int(full.sum()), 3, 3), dtype=complex)
        companion[:, 0, :] = -monic[:, ::-1]
        companion[:, 1, 0] = companion[:, 2, 1] = 1.0
        roots[full] = np.linalg.eigvals(companion)
    for r in np.flatnonzero(~full & (scale > 0)):
        found = np.roots(coefficients[r, ::-1])
        roots[r, : len(found)] = found
    return roots


def _hull_worst_ratio(friction: AnisotropicFriction, points: np.ndarray) -> tuple[float, float]:
    """``max_phi rho_hull(phi) / mu(phi)`` computed exactly edge by edge, and where it is reached."""
    _, hull, lines = hull_edges(points)
    nxt = np.roll(hull, -1, axis=0)
    a0 = np.arctan2(hull[:, 1], hull[:, 0])
    span = (np.arctan2(nxt[:, 1], nxt[:, 0]) - a0) % (2 * math.pi)
    qmin, phi = _edges_min_q(friction, lines[:, :2], a0, span)
    ratio = lines[:, 2] / qmin
    i = int(np.argmax(ratio))
    return float(ratio[i]), float(phi[i])


def friction_pyramid(friction, n_sides: int, conservative: bool = False) -> FrictionPyramid:
    """Eq. (11): the ``n_sides``-sided pyramid of a friction model, paper or conservative.

    The paper's pyramid puts generator ``k`` at ``phi_k = 2 pi k / n_sides`` on the
    curve: ``[mu(phi_k) cos phi_k, mu(phi_k) sin phi_k, 1]``.  Its hull (the polygon of
    tangential parts at unit normal force) is checked against ``u^T M u`` exactly,
    edge by edge: along an edge ``n_e . x = h_e`` the ratio of hull to curve is
    ``h_e / ((n_e . u) mu(u))``, whose maximum over the edge's angular span is found
    from the roots of a degree-6 polynomial (no grid).  The conservative pyramid
    keeps the directions ``phi_k`` and shrinks the generators as little as possible
    in the sense of the smallest sum of reciprocal radii (an LP, cut at each edge's
    exact worst angle).  Generators away from the dent of a non-convex curve stay
    on it; convexity couples neighbours, so those around the dent move together
    (Tomato, 15 sides: 7 stay, the largest shrink is ~10%).  For a convex
    curve chords between curve points lie inside it, every ratio is 1 and the two
    pyramids coincide.

    Parameters
    ----------
    friction : AnisotropicFriction or float
        Model (positive definite) or Coulomb ``mu``.
    n_sides : int
        Number of generators (>= 3).
    conservative : bool
        Return the conservative pyramid instead of the paper's.

    Examples
    --------
    >>> tomato = AnisotropicFriction(0.1749, 0.0272, 0.3322)
    >>> pyr = friction_pyramid(tomato, 15, conservative=True)
    >>> pyr.kind, pyr.paper_overclaim > 1, bool(pyr.overclaim(np.linspace(0, 7, 999)).max() <= 1)
    ('conservative', True, True)
    """
    friction = as_friction(friction)
    n_sides = int(n_sides)
    if n_sides < 3:
        raise ValueError(f"n_sides must be at least 3, got {n_sides}")
    return _friction_pyramid_cached(friction, n_sides, bool(conservative))


@functools.lru_cache(maxsize=1024)
def _friction_pyramid_cached(
    friction: AnisotropicFriction, n_sides: int, conservative: bool
) -> FrictionPyramid:
    # Planners ask for the same few pyramids thousands of times; the result is immutable.
    if not friction.is_positive_definite:
        raise ValueError(
            f"a friction pyramid needs a positive definite M, got min eigenvalue {friction.min_eigenvalue!r}"
        )
    phi = 2.0 * np.pi * np.arange(n_sides) / n_sides
    r = friction.mu(phi)
    tangential = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    if friction.mxy == 0 and friction.mxx == friction.myy:  # a circle holds its chords: ratio 1
        worst, where = 1.0, math.nan  # (the exact check solved one quadratic per edge: ~10 ms)
    else:
        worst, where = _hull_worst_ratio(friction, tangential)
    if worst <= 1.0 + _UNIT_TOL:
        worst, where = 1.0, math.nan
    shrink = np.ones(n_sides)
    if conservative and worst > 1.0:
        shrink = _conservative_shrink(friction, phi)
    gens = np.column_stack([shrink[:, None] * tangential, np.ones(n_sides)])
    kind = "conservative" if conservative else "paper"
    return FrictionPyramid(friction, n_sides, kind, gens, shrink, worst, where)


_MAX_CUTS = 200
"""Cutting-plane rounds of the conservative-pyramid LP (it converges in a handful)."""

_INITIAL_CUTS_PER_CHORD = 5
"""Chord constraints placed evenly before the first LP round (speed only: the exact cuts decide)."""


def _chord_worst(
    friction: AnisotropicFriction, p: np.ndarray, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``max rho_chord / mu`` over the angular span of each chord ``p_i -> q_i`` (ccw), and where.

    ``p`` and ``q`` are ``(m, 2)``; returns two ``(m,)`` arrays.
    """
    d = q - p
    normal = np.column_stack([d[:, 1], -d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
    h = np.einsum("ij,ij->i", normal, p)
    a0 = np.arctan2(p[:, 1], p[:, 0])
    span = (np.arctan2(q[:, 1], q[:, 0]) - a0) % (2 * math.pi)
    qmin, phi = _edges_min_q(friction, normal, a0, span)
    return h / qmin, phi


_SHAPE_DIGITS = 12
"""Significant digits of the shape ``M / trace M`` under which two models share the LP of their
conservative pyramids (:func:`_conservative_shrink`)."""


def _conservative_shrink(friction: AnisotropicFriction, phi: np.ndarray) -> np.ndarray:
    """Per-generator factors of the largest conservative pyramid of ``friction`` at ``phi``.

    The factors depend only on the shape of ``M``: ``c M`` (a Monte-Carlo sample that scales the
    nominal friction) has the same optimal factors as ``M``, since the LP below is homogeneous in
    the radii.  So the LP runs once per shape, ``M / trace M`` to :data:`_SHAPE_DIGITS` significant
    digits (:func:`_shape_shrink`, cached), and only the exact round-off pass
    (:func:`_undo_roundoff`) runs for ``friction`` itself, which keeps the guarantee
    ``hull <= u^T M u`` unconditional for every sample.
    """
    trace = friction.mxx + friction.myy
    shape = tuple(
        float(f"{v / trace:.{_SHAPE_DIGITS}g}") for v in (friction.mxx, friction.mxy, friction.myy)
    )
    shrink = _shape_shrink(shape, len(phi)).copy()
    return _undo_roundoff(friction, phi, shrink)


@functools.lru_cache(maxsize=256)
def _shape_shrink(shape: tuple[float, float, float], n_sides: int) -> np.ndarray:
    """:func:`_lp_shrink` of the model ``M = shape`` (trace 1) at the pyramid's ``n_sides`` angles."""
    phi = 2.0 * np.pi * np.arange(n_sides) / n_sides
    return _lp_shrink(AnisotropicFriction(*shape), phi)


def _lp_shrink(friction: AnisotropicFriction, phi: np.ndarray) -> np.ndarray:
    """Per-generator factors of the largest conservative pyramid with generators at ``phi``.

    In reciprocal radii ``w_k = 1 / r_k`` everything is linear: along the chord
    between generators ``k`` and ``k + 1`` (angles ``phi_k < phi < phi_{k+1}``,
    spacing ``D``) the reach is ``rho`` with
    ``sin D / rho(phi) = sin(phi_{k+1} - phi) w_k + sin(phi - phi_k) w_{k+1}``, so
    "chord inside the curve" is ``... >= sin D / mu(phi)`` for every ``phi`` of the
    span, and "vertex k convex" is
    ``w_k sin 2D <= sin D (w_{k-1} + w_{k+1})``.  Minimising ``sum w_k`` under these
    is a semi-infinite LP, solved by cutting planes: each round adds, for every
    chord that still leaves the curve, the constraint at its exact worst angle
    (:func:`_edges_min_q`).  A final uniform factor (the exact worst hull ratio of
    the result, 1 up to rounding) makes the guarantee unconditional.
    """
    n = len(phi)
    dphi = 2 * math.pi / n
    mu_k = friction.mu(phi)
    rows, rhs = [], []
    if n >= 5:  # for n = 3, 4 every polygon with these vertex directions is convex
        for k in range(n):
            row = np.zeros(n)
            row[k] = math.sin(2 * dphi)
            row[(k - 1) % n] -= math.sin(dphi)
            row[(k + 1) % n] -= math.sin(dphi)
            rows.append(row)
            rhs.append(0.0)

    def cut(k: int, angle: float) -> None:
        row = np.zeros(n)
        t = (angle - phi[k]) % (2 * math.pi)
        row[k] -= math.sin(dphi - t)
        row[(k + 1) % n] -= math.sin(t)
        rows.append(row)
        rhs.append(-math.sin(dphi) / float(friction.mu(angle)))

    for k in range(n):  # a few cuts per chord up front (speed only: the exact cuts decide)
        for j in range(1, _INITIAL_CUTS_PER_CHORD + 1):
            cut(k, phi[k] + dphi * j / (_INITIAL_CUTS_PER_CHORD + 1))
    lp = IncrementalLP(1.0 / mu_k)
    w = 1.0 / mu_k
    for _ in range(_MAX_CUTS):
        lp.add_rows(rows, rhs)  # each round only adds rows: HiGHS restarts from the last basis
        rows, rhs = [], []
        w = lp.solve()
        pts = (1.0 / w)[:, None] * np.column_stack([np.cos(phi), np.sin(phi)])
        ratio, angle = _chord_worst(friction, pts, np.roll(pts, -1, axis=0))
        leaving = np.flatnonzero(ratio > 1.0 + 1e-10)
        for edge in leaving:
            cut(int(edge), float(angle[edge]))
        if len(leaving) == 0:
            break
    shrink = np.minimum((1.0 / w) / mu_k, 1.0)
    shrink[shrink > 1.0 - 1e-7] = 1.0  # LP round-off: these generators sit on the curve
    return shrink


def _undo_roundoff(
    friction: AnisotropicFriction, phi: np.ndarray, shrink: np.ndarray
) -> np.ndarray:
    """Make the LP's shrink factors exactly conservative despite its round-off.

    Three passes shrink both ends of every hull edge whose chord still leaves the curve by that
    chord's exact worst ratio (:func:`_chord_worst`); a final uniform factor (the exact worst hull
    ratio, 1 up to rounding) makes the guarantee ``hull <= u^T M u`` unconditional.
    """
    n = len(phi)
    mu_k = friction.mu(phi)
    unit = np.column_stack([np.cos(phi), np.sin(phi)])
    for _ in range(3):  # undo LP round-off hull edge by hull edge (scaling both ends fixes a chord)
        pts = (shrink * mu_k)[:, None] * unit
        idx, _, _ = hull_edges(pts)
        factors = np.ones(n)
        nxt = np.roll(idx, -1)
        ratio, _ = _chord_worst(friction, pts[idx], pts[nxt])
        for i, j, r in zip(idx, nxt, ratio, strict=True):
            if r > 1.0 + _UNIT_TOL:
                factors[i] = min(factors[i], 1.0 / r)
                factors[j] = min(factors[j], 1.0 / r)
        shrink *= factors
    worst, _ = _hull_worst_ratio(friction, (shrink * mu_k)[:, None] * unit)
    if worst > 1.0 + _UNIT_TOL:
        shrink = shrink / worst
    return shrink


def pyramid_overclaim(
    friction, n_sides: int, direction_rad, conservative: bool = False
) -> np.ndarray:
    """Direction by direction: ``hull reach / u^T M u`` of the (paper or conservative) pyramid.

    Values above 1 are directions where the pyramid admits a tangential force the
    model of eq. (10) does not; below 1 it under-uses friction.

    Examples
    --------
    >>> steel = AnisotropicFriction(0.2031, -0.0073, 0.2106)
    >>> bool(np.all(pyramid_overclaim(steel, 15, np.linspace(0, 2 * np.pi, 721)) <= 1 + 1e-12))
    True
    """
    return friction_pyramid(friction, n_sides, conservative).overclaim(direction_rad)


def load_friction_table(path: str | Path | None = None) -> dict[str, AnisotropicFriction]:
    """Table 2 of the paper: ``{material: AnisotropicFriction}`` from ``data/friction_table2.csv``.

    Examples
    --------
    >>> load_friction_table()["tomato"].mxy
    0.0272
    """
    path = Path(path) if path is not None else paths.data_path(TABLE2_FILE)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.lstrip().startswith("#")))
    table = {}
    for i, row in enumerate(rows, start=1):
        try:
            table[row["material"].strip().lower()] = AnisotropicFriction(
                float(row["mxx"]), float(row["mxy"]), float(row["myy"])
            )
        except (KeyError, ValueError) as exc:
            raise ValueError(f"{path}: data row {i}: {exc}") from exc
    return table
