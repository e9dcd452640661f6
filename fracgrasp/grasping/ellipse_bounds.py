"""Certified bounds on eq. (15) with elliptic friction cones (issue 11 §1): an inner/outer pair.

An :class:`fracgrasp.EllipticFriction` contact ``(f_1 / mu_1)^2 + (f_2 / mu_2)^2 <= f_n^2`` is
mapped by ``(f_1 / mu_1, f_2 / mu_2)`` (principal axes) onto the unit circular cone, and linear
maps send polygons to polygons and keep inclusion.  Its pyramid (:meth:`EllipticFriction.pyramid`)
is the image of the regular ``n``-gon inscribed in the unit circle, so it lies inside the ellipse;
the same polygon scaled by ``1 / cos(pi / n)`` circumscribes the circle, so the pyramid of the
ellipse with ``mu_1, mu_2`` scaled by ``1 / cos(pi / n)`` contains it.  Every force limit of a
grasp (normal, total, actuator rows) acts on the contact forces themselves, so the reachable sets
nest the same way and eq. (15) of the true cones lies between the two LP values:
``inner <= s_exact <= outer``.  The polygons' radii differ by ``1 / cos(pi / n) - 1``
(:func:`ellipse_gap_bound`), but the wrench gap ``outer / inner - 1`` is NOT bounded by it: the
cones differ in the tangential part only (not a uniform scaling), and a direction that needs
nearly all the friction gains much more than the radii (e.g. 1.27 at ``n = 8``, radii 0.082, in
``tests/test_engine_elliptic.py``).  The certificate is therefore the per-entry gap.

Only hard contacts are bounded: a soft finger's cone (:func:`fracgrasp.soft_finger_generators`)
is itself an inner polytope in ``m_n``, so a grasp with an elliptic soft finger gets no
certificate (:func:`certifiable` is False).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np

from ..friction.elliptic import EllipticFriction

__all__ = ["ellipse_gap_bound", "ellipse_bounds", "has_elliptic", "certifiable", "outer_grasp"]

MAX_ELLIPSE_SIDES: int = 256
"""Largest pyramid side count the refinement of :func:`ellipse_bounds` tries (gap bound 7.5e-5)."""


def ellipse_gap_bound(n_sides: int) -> float:
    """``1 / cos(pi / n) - 1``: relative gap of the outer and inner polygons' radii (friction
    coefficients), not of the maximal wrenches (see the module docstring).

    Examples
    --------
    >>> round(ellipse_gap_bound(4), 12), round(ellipse_gap_bound(16), 6)
    (0.414213562373, 0.019591)
    """
    return 1.0 / math.cos(math.pi / int(n_sides)) - 1.0


def has_elliptic(grasp) -> bool:
    """True when any contact of ``grasp`` has :class:`fracgrasp.EllipticFriction` (the flag
    :attr:`fracgrasp.Grasp.elliptic`, set when the grasp is made)."""
    return grasp.elliptic


def certifiable(grasp) -> bool:
    """True when every elliptic contact is a hard contact (the bounds hold, see module docstring)."""
    return all(not (isinstance(c.friction, EllipticFriction) and c.soft) for c in grasp.contacts)


def outer_grasp(grasp):
    """The grasp whose elliptic contacts have ``mu_1, mu_2`` scaled by ``1 / cos(pi / n_sides)``:
    its pyramids circumscribe the ellipses (other contacts unchanged)."""
    k = 1.0 / math.cos(math.pi / grasp.n_sides)
    contacts = [
        replace(c, friction=EllipticFriction(k * fr.mu_1, k * fr.mu_2, fr.angle_rad))
        if isinstance(fr := c.friction, EllipticFriction)
        else c
        for c in grasp.contacts
    ]
    return replace(grasp, contacts=tuple(contacts))


def _entry_gap(inner: np.ndarray, outer: np.ndarray) -> np.ndarray:
    """``outer / inner - 1`` per entry: 0 where both are 0, inf where only the outer reaches."""
    with np.errstate(divide="ignore", invalid="ignore"):
        gap = np.where(inner > 0, outer / np.where(inner > 0, inner, 1.0) - 1.0, np.inf)
    return np.where(outer <= 0, 0.0, np.maximum(gap, 0.0))


def ellipse_bounds(solve, grasps, tol: float | None = None):
    """Inner and outer eq. (15) values of grasps with elliptic contacts, and their relative gap.

    Parameters
    ----------
    solve : callable
        ``solve(grasps) -> (values, n_fallback)`` for a list of grasps (the pyramid engine).
    grasps : list of Grasp
        Grasps with the same ``n_sides`` whose elliptic contacts are hard (:func:`certifiable`).
    tol : float, optional
        Double ``n_sides`` (up to :data:`MAX_ELLIPSE_SIDES`) until every finite entry's gap is at
        most ``tol``; a ``RuntimeWarning`` says when that cap is reached first.

    Returns
    -------
    inner, outer, gap : ndarray
        ``inner <= s_exact <= outer`` per entry, ``gap = outer / inner - 1`` (``inf`` where only
        the outer set reaches along the direction).
    n_fallback : int
        LPs the engine re-solved one by one.
    """
    if tol is not None and not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"ellipse_tol must be a positive finite number, got {tol!r}")
    n_fb = 0
    while True:
        inner, fb_in = solve(grasps)
        outer, fb_out = solve([outer_grasp(g) for g in grasps])
        n_fb += fb_in + fb_out
        gap = _entry_gap(inner, outer)
        finite = gap[np.isfinite(gap)]
        if tol is None or not finite.size or finite.max() <= tol:
            return inner, outer, gap, n_fb
        n = grasps[0].n_sides
        if 2 * n > MAX_ELLIPSE_SIDES:
            warnings.warn(
                f"ellipse gap {finite.max():.3g} > ellipse_tol {tol:.3g} at n_sides {n}",
                RuntimeWarning,
                stacklevel=3,
            )
            return inner, outer, gap, n_fb
        grasps = [replace(g, n_sides=2 * n) for g in grasps]
