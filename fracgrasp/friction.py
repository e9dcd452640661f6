"""Anisotropic friction, eq. (10) of the paper, and its friction pyramids, eq. (11).

The model is ``||f_t|| = u^T M u ||f_n||`` for a unit sliding direction ``u``
in the contact's tangent plane, with ``M = [[mxx, mxy], [mxy, myy]]``.
Directions are angles in radians from the contact frame's tangent-x axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["AnisotropicFriction", "as_friction"]


def _check_finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


@dataclass(frozen=True)
class AnisotropicFriction:
    """Eq. (10): ``mu(u) = u^T M u`` with ``M = [[mxx, mxy], [mxy, myy]]`` (dimensionless).

    Parameters
    ----------
    mxx, mxy, myy : float
        Friction coefficients along the contact's tangent x, the coupling, and
        along tangent y.  ``mxy`` may be negative (Table 2).

    Examples
    --------
    >>> f = AnisotropicFriction(0.2, 0.0, 0.3)
    >>> float(f.mu(0.0)), round(float(f.mu(np.pi / 2)), 12)
    (0.2, 0.3)
    """

    mxx: float
    mxy: float
    myy: float

    def __post_init__(self) -> None:
        for name in ("mxx", "mxy", "myy"):
            object.__setattr__(self, name, _check_finite(name, getattr(self, name)))
        if self.mxx < 0 or self.myy < 0:
            raise ValueError(
                f"mxx and myy must be non-negative, got mxx={self.mxx!r}, myy={self.myy!r}"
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

    @property
    def matrix(self) -> np.ndarray:
        """The 2 x 2 symmetric matrix M of eq. (10)."""
        return np.array([[self.mxx, self.mxy], [self.mxy, self.myy]])

    def mu(self, direction_rad):
        """Friction coefficient ``u^T M u`` for sliding direction(s) ``direction_rad`` (rad)."""
        phi = np.asarray(direction_rad, dtype=float)
        c, s = np.cos(phi), np.sin(phi)
        return self.mxx * c * c + 2.0 * self.mxy * c * s + self.myy * s * s

    def rotated(self, angle_rad: float) -> AnisotropicFriction:
        """The same model seen from a frame rotated by ``angle_rad``: ``M' = R^T M R``.

        A direction ``phi'`` in the new frame is ``phi' + angle_rad`` in the old
        one, so ``rotated(a).mu(p) == mu(p + a)``.
        """
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        rot = np.array([[c, -s], [s, c]])
        m = rot.T @ self.matrix @ rot
        return AnisotropicFriction(m[0, 0], 0.5 * (m[0, 1] + m[1, 0]), m[1, 1])

    def pyramid(self, n_sides: int, conservative: bool = False) -> np.ndarray:
        """Eq. (11): generators of the ``n_sides``-sided friction pyramid, shape ``(n_sides, 3)``.

        Rows are ``[t_x, t_y, 1]`` in the contact frame (tangent x, tangent y,
        inward normal): each generator has unit normal component.  With
        ``conservative=False`` the tangential parts lie on the polar curve
        ``mu(phi_k) [cos phi_k, sin phi_k]`` at ``phi_k = 2 pi k / n_sides``
        (the paper's pyramid).
        """
        n_sides = int(n_sides)
        if n_sides < 3:
            raise ValueError(f"n_sides must be at least 3, got {n_sides}")
        phi = 2.0 * np.pi * np.arange(n_sides) / n_sides
        r = self.mu(phi)
        if conservative:
            raise NotImplementedError("conservative pyramid: see issue 3")
        return np.column_stack([r * np.cos(phi), r * np.sin(phi), np.ones(n_sides)])


def as_friction(friction) -> AnisotropicFriction:
    """Accept an :class:`AnisotropicFriction` or a plain Coulomb ``mu`` (float)."""
    if isinstance(friction, AnisotropicFriction):
        return friction
    if isinstance(friction, (int, float, np.floating, np.integer)) and not isinstance(friction, bool):
        return AnisotropicFriction.isotropic(float(friction))
    raise TypeError(f"friction must be an AnisotropicFriction or a float mu, got {type(friction).__name__}")
