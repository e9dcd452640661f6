"""The grasp model: hard point contacts with (anisotropic) friction, eq. (1)-(2), (11)-(13).

Conventions (used by every module that builds on this one)
-----------------------------------------------------------
* **Wrenches** are 6-vectors ``w = [f; m]`` (force in N first, then torque in
  N·m), expressed at the failure point O with the object's (world) axes, as the
  paper does ("assigning the origin of the reference frame at the yielding point").
* **Contact frames.**  Contact ``i`` has the right-handed frame
  ``R_i = [t_i, b_i, n_i]``: ``t_i`` is the friction model's x axis (so a
  material's axes can be turned against the gripper), ``n_i`` the *inward*
  surface normal (pointing into the object) and ``b_i = n_i x t_i``.
* **Contact forces** ``f`` are stacked per contact in those frames,
  ``f = [f_1; ...; f_nc]`` with ``f_i = [f_t, f_b, f_n]`` -- the force the
  finger applies *to the object*; the friction pyramid of eq. (11) is written
  in this frame.
* **Sign of eq. (1).**  ``G f`` is the wrench the hand applies to the object;
  the paper's ``w = -G f`` is the external wrench (gravity, the plant's
  reaction) that it balances.  ``G`` itself is the standard grasp matrix,
  column block ``G_i = [R_i; [p_i]x R_i]``.
* **Hand Jacobian.**  ``jacobian`` (3 n_c x n_q) maps joint velocities to the
  contact-point velocities stacked in *world* coordinates (what Pinocchio's
  ``LOCAL_WORLD_ALIGNED`` frame Jacobians give, and how the CRS matrices of
  §V.A read, with x the closing axis), so joint torques are
  ``tau = J^T f_world`` (eq. 13) and actuator torques ``t = T^T tau`` (eq. 12).

Friction pyramids
-----------------
Every grasp builds its pyramids through :func:`contact_pyramid`, the one place
that turns a friction model into generators (it calls
:func:`fracgrasp.friction_pyramid`), and records which construction it used
(``Grasp.pyramid_kind``).  The default is ``conservative_cones=True``: the
conservative pyramid never claims friction the model does not grant, which is
what a "no slippage" promise needs; for a convex curve (Steel, Wood, isotropic)
it *is* the paper's pyramid, so only the Tomato (mu_max/mu_min ~ 1.98 > 1.5)
differs, and ``conservative_cones=False`` reproduces the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import cast

import numpy as np
from scipy.linalg import null_space, orth

from ..friction.anisotropic import AnisotropicFriction, as_friction, friction_pyramid
from ..friction.elliptic import EllipticFriction

__all__ = [
    "ORTHONORMAL_TOL",
    "Contact",
    "Grasp",
    "InternalForces",
    "adjoint",
    "antipodal_grasp",
    "contact_geometry",
    "contact_pyramid",
    "grasp_matrices",
    "grasp_matrix",
    "internal_forces",
    "primitive_wrenches",
    "pyramid_keys",
    "skew",
    "soft_finger_generators",
]

ORTHONORMAL_TOL: float = 1e-6
"""Tolerance on ``|n| - 1``, ``|t| - 1`` and ``n . t`` under which a contact frame is
re-orthonormalised silently; beyond it :class:`Contact` raises (a frame that far off is
a bug in the caller, not rounding)."""

_RANK_TOL = 1e-9
"""Relative singular-value tolerance for ranks, null spaces and spans."""


def skew(v) -> np.ndarray:
    """The cross-product matrix ``[v]x`` with ``[v]x u = v x u``, of each vector of ``v``
    (..., 3): ``(..., 3, 3)``.

    Examples
    --------
    >>> skew([1.0, 2.0, 3.0]) @ np.array([0.0, 0.0, 1.0])
    array([ 2., -1.,  0.])
    >>> skew(np.eye(3)).shape
    (3, 3, 3)
    """
    v = np.asarray(v, dtype=float)
    if v.ndim == 0 or v.shape[-1] != 3:
        raise ValueError(f"skew takes 3-vectors (..., 3), got shape {v.shape}")
    out = np.zeros(v.shape + (3,))
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -z, y, -x
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = z, -y, x
    return out


def adjoint(rotation, translation) -> np.ndarray:
    """Wrench transform of a rigid motion: ``w_O = Ad w_c`` for ``w = [f; m]``.

    A wrench ``[f_c; m_c]`` known at the origin of a frame with orientation
    ``rotation`` and origin ``translation`` (both in O's coordinates) is, at O,
    ``[R f_c; t x R f_c + R m_c]``.

    Examples
    --------
    >>> ad = adjoint(np.eye(3), [0.0, 0.0, 2.0])
    >>> (ad @ [1.0, 0, 0, 0, 0, 0]).tolist()  # 1 N along x applied 2 m up the z axis
    [1.0, 0.0, 0.0, 0.0, 2.0, 0.0]
    """
    rot = np.asarray(rotation, dtype=float)
    ad = np.zeros((6, 6))
    ad[:3, :3] = rot
    ad[3:, 3:] = rot
    ad[3:, :3] = skew(translation) @ rot
    return ad


def _vector3(name: str, value) -> np.ndarray:
    v = np.array(value, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a finite 3-vector, got {value!r}")
    return v


@dataclass(frozen=True, eq=False)
class Contact:
    """A hard point contact with friction (§IV.A, Fig. 5(a)).

    Parameters
    ----------
    position : array_like, shape (3,)
        Contact point relative to the failure point O, m.
    normal : array_like, shape (3,)
        Inward unit surface normal (into the object).
    tangent : array_like, shape (3,)
        Unit tangent, the friction model's x axis; must be orthogonal to ``normal``.
    friction : AnisotropicFriction or float
        Eq. (10) model, or a plain Coulomb ``mu``.
    torsion : float
        Soft-finger torsional friction coefficient ``gamma``, m (0: a hard point contact).

    Notes
    -----
    A soft finger (``torsion > 0``) also transmits a moment ``m_n`` about its normal,
    limited together with the tangential force by the elliptic cone that MuJoCo simulates
    (``condim=4``): ``(|f_tan| / mu)^2 + (m_n / gamma)^2 <= f_n^2`` (for anisotropic
    friction the tangential term is the gauge of the friction pyramid).  It grants the
    issue's ``|m_n| <= gamma f_n`` for pure torsion and less when friction is used too; the
    decoupled pair ``|f_tan| <= mu f_n``, ``|m_n| <= gamma f_n`` is its outer box.

    Frames within :data:`ORTHONORMAL_TOL` of orthonormal are re-orthonormalised
    (normal normalised, tangent projected and normalised); worse ones raise a
    ``ValueError`` naming the field.

    Examples
    --------
    >>> c = Contact([0.01, 0, 0], [-1, 0, 0], [0, 0, 1], 0.3)
    >>> (c.frame.round(12) + 0.0).tolist()  # columns [t, b, n]
    [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
    """

    position: np.ndarray
    normal: np.ndarray
    tangent: np.ndarray
    friction: AnisotropicFriction | EllipticFriction
    torsion: float = 0.0
    _frame: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        p = _vector3("position", self.position)
        n = _vector3("normal", self.normal)
        t = _vector3("tangent", self.tangent)
        if abs(np.linalg.norm(n) - 1.0) > ORTHONORMAL_TOL:
            raise ValueError(
                f"normal must be a unit vector, got {self.normal!r} (norm {np.linalg.norm(n):.6g})"
            )
        n = n / np.linalg.norm(n)
        if abs(np.linalg.norm(t) - 1.0) > ORTHONORMAL_TOL:
            raise ValueError(
                f"tangent must be a unit vector, got {self.tangent!r} (norm {np.linalg.norm(t):.6g})"
            )
        if abs(float(n @ t)) > ORTHONORMAL_TOL:
            raise ValueError(
                f"tangent must be orthogonal to the normal, got tangent . normal = {float(n @ t):.6g}"
            )
        t = t - (t @ n) * n
        t = t / np.linalg.norm(t)
        for name, v in (("position", p), ("normal", n), ("tangent", t)):
            v.setflags(write=False)
            object.__setattr__(self, name, v)
        object.__setattr__(self, "friction", as_friction(self.friction))
        gamma = float(self.torsion)
        if not (math.isfinite(gamma) and gamma >= 0):
            raise ValueError(f"torsion must be a non-negative length (m), got {self.torsion!r}")
        object.__setattr__(self, "torsion", gamma)
        b = np.array(
            [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]]
        )
        frame = np.column_stack([t, b, n])  # built once: maps of 10^4 candidates ask for it often
        frame.setflags(write=False)
        object.__setattr__(self, "_frame", frame)

    @property
    def soft(self) -> bool:
        """True for a soft finger (``torsion > 0``): the contact also transmits ``m_n``."""
        return self.torsion > 0

    @property
    def binormal(self) -> np.ndarray:
        """``b = n x t``, the friction model's y axis."""
        return self._frame[:, 1].copy()

    @property
    def frame(self) -> np.ndarray:
        """Rotation ``[t, b, n]`` (columns) from the contact frame to O's axes."""
        return self._frame.copy()

    def moved(self, rotation, translation) -> Contact:
        """The same contact after the rigid motion ``x -> R x + t`` (friction travels with it)."""
        rot = np.asarray(rotation, dtype=float)
        return Contact(
            rot @ self.position + np.asarray(translation, dtype=float),
            rot @ self.normal,
            rot @ self.tangent,
            self.friction,
            self.torsion,
        )

    def rolled(self, angle_rad: float) -> Contact:
        """The same point and normal with the friction axes turned by ``angle_rad`` about the normal."""
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        return Contact(
            self.position,
            self.normal,
            c * self.tangent + s * self.binormal,
            self.friction,
            self.torsion,
        )


def _limits(name: str, value, n: int):
    if value is None:
        return None
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be positive numbers, got {value!r}") from None
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be positive and finite, one value or {n}, got {value!r}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Grasp:
    """A set of contacts with the hand's force limits and actuation (eq. 1, 11-13).

    Parameters
    ----------
    contacts : sequence of Contact
        The contacts, at least one.
    max_normal_force : float or array_like, optional
        Per-contact normal-force limit, N (the bruise limit of a perishable
        crop, or the finger's force limit): ``f_n,i <= max_normal_force[i]``.
    n_sides : int
        Sides ``n_s`` of the friction pyramids (eq. 11); the paper uses 15.
    jacobian : array_like, shape (3 n_c, n_q), optional
        Hand Jacobian (eq. 13) on world-frame stacked contact forces.
    transmission : array_like, shape (n_q, n_a), optional
        Transmission T (eq. 12); identity (fully actuated) when omitted.
    actuator_limits : array_like, shape (n_a,) or (n_a, 2), optional
        ``|t_j| <= limit`` or ``[lower, upper]`` on the actuator torques ``t = T^T J^T f``.
    conservative_cones : bool
        Use the conservative pyramid (default, see the module docstring) or the paper's.
    max_total_normal_force : float, optional
        Limit on the sum of the normal forces, N (the L1 budget of Ferrari-Canny).

    Examples
    --------
    >>> g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=8)
    >>> g.n_contacts, g.pyramid_kind, g.max_normal_force.tolist()
    (2, 'conservative', [10.0, 10.0])
    """

    contacts: tuple
    max_normal_force: np.ndarray | None = None
    n_sides: int = 15
    jacobian: np.ndarray | None = None
    transmission: np.ndarray | None = None
    actuator_limits: np.ndarray | None = None
    conservative_cones: bool = True
    max_total_normal_force: float | None = None
    _pyramids: tuple = field(init=False, repr=False)
    _generators: tuple = field(init=False, repr=False)  # pyramids' generators, read per batch
    _soft: bool = field(init=False, repr=False)
    _elliptic: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        contacts = tuple(self.contacts)
        if not contacts or not all(isinstance(c, Contact) for c in contacts):
            raise ValueError(
                f"contacts must be a non-empty sequence of Contact, got {self.contacts!r}"
            )
        object.__setattr__(self, "contacts", contacts)
        n = len(contacts)
        ok = isinstance(self.n_sides, (int, np.integer, float)) and math.isfinite(self.n_sides)
        if not ok or int(self.n_sides) != self.n_sides or self.n_sides < 3:
            raise ValueError(f"n_sides must be an integer >= 3, got {self.n_sides!r}")
        object.__setattr__(self, "n_sides", int(self.n_sides))
        object.__setattr__(
            self, "max_normal_force", _limits("max_normal_force", self.max_normal_force, n)
        )
        if self.max_total_normal_force is not None:
            v = float(self.max_total_normal_force)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"max_total_normal_force must be positive and finite, got {v!r}")
            object.__setattr__(self, "max_total_normal_force", v)
        jac = self.jacobian
        if jac is not None:
            jac = np.array(jac, dtype=float)
            if jac.ndim != 2 or jac.shape[0] != 3 * n or not np.all(np.isfinite(jac)):
                raise ValueError(
                    f"jacobian must be a finite (3 n_c = {3 * n}, n_q) matrix, got shape {jac.shape}"
                )
            jac.setflags(write=False)
            object.__setattr__(self, "jacobian", jac)
        tr = self.transmission
        if tr is not None:
            if jac is None:
                raise ValueError("transmission needs a jacobian")
            tr = np.array(tr, dtype=float)
            if tr.ndim != 2 or tr.shape[0] != jac.shape[1] or not np.all(np.isfinite(tr)):
                raise ValueError(
                    f"transmission must be a finite (n_q = {jac.shape[1]}, n_a) matrix, got shape {tr.shape}"
                )
            tr.setflags(write=False)
            object.__setattr__(self, "transmission", tr)
        if self.actuator_limits is not None:
            if jac is None:
                raise ValueError("actuator_limits need a jacobian")
            object.__setattr__(self, "actuator_limits", self._checked_actuator_limits())
        pyrs = tuple(
            contact_pyramid(c.friction, self.n_sides, self.conservative_cones, c.torsion)
            for c in contacts
        )
        object.__setattr__(self, "_pyramids", pyrs)
        object.__setattr__(self, "_generators", tuple(p[0] for p in pyrs))
        object.__setattr__(self, "_soft", any(c.soft for c in contacts))
        elliptic = any(isinstance(c.friction, EllipticFriction) for c in contacts)
        object.__setattr__(self, "_elliptic", elliptic)

    def _checked_actuator_limits(self) -> np.ndarray:
        """``actuator_limits`` as ``(n_a, 2)`` pairs ``[lower <= 0 <= upper]`` (needs the jacobian)."""
        n_a = cast(np.ndarray, self.actuation_matrix).shape[0]  # a jacobian is given
        lim = np.array(self.actuator_limits, dtype=float)
        if lim.ndim == 1 and lim.size in (1, n_a):
            lim = np.column_stack([-np.broadcast_to(lim, (n_a,)), np.broadcast_to(lim, (n_a,))])
        if (
            lim.shape != (n_a, 2)
            or np.any(lim[:, 0] > 0)
            or np.any(lim[:, 1] < 0)
            or np.any(np.isnan(lim))
        ):
            raise ValueError(
                f"actuator_limits must be {n_a} bounds or [lower <= 0 <= upper] pairs, got {self.actuator_limits!r}"
            )
        lim.setflags(write=False)
        return lim

    @property
    def n_contacts(self) -> int:
        return len(self.contacts)

    @property
    def pyramids(self) -> tuple:
        """Per contact: ``(n_s, 3)`` generators ``[t_x, t_y, 1]`` in the contact frame."""
        return self._generators

    @property
    def soft(self) -> bool:
        """True when some contact is a soft finger (``G`` then has 4 columns for it)."""
        return self._soft

    @property
    def elliptic(self) -> bool:
        """True when some contact has :class:`fracgrasp.EllipticFriction` (its pyramid is the
        inscribed polygon: :func:`fracgrasp.grasping.ellipse_bounds.has_elliptic`)."""
        return self._elliptic

    @property
    def contact_widths(self) -> tuple:
        """Columns of ``G`` per contact: 3 (``f_t, f_b, f_n``), 4 for a soft finger (``+ m_n``)."""
        return tuple(4 if c.soft else 3 for c in self.contacts)

    @property
    def pyramid_kind(self) -> str:
        """Which pyramid every result of this grasp used: ``'paper'``, ``'conservative'`` or
        ``'frictionless'``; joined with ``'+'`` when the contacts differ."""
        kinds = sorted({p[1] for p in self._pyramids})
        return "+".join(kinds)

    @property
    def frames(self) -> np.ndarray:
        """Block-diagonal rotation (3 n_c x 3 n_c) from stacked contact-frame to world forces."""
        n = self.n_contacts
        out = np.zeros((3 * n, 3 * n))
        for i, c in enumerate(self.contacts):
            out[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = c.frame
        return out

    @property
    def actuation_matrix(self) -> np.ndarray | None:
        """``T^T J^T R``: actuator torques from stacked contact-frame forces (eq. 12-13), or None."""
        if self.jacobian is None:
            return None
        tr = self.transmission if self.transmission is not None else np.eye(self.jacobian.shape[1])
        return tr.T @ self.jacobian.T @ self.frames

    def with_limits(self, **changes) -> Grasp:
        """A copy with some fields changed (e.g. ``max_normal_force``)."""
        return replace(self, **changes)

    def moved(self, rotation, translation) -> Grasp:
        """The grasp after the rigid motion ``x -> R x + t`` of all its contacts.

        A world-frame jacobian turns with the hand: its rows are rotated too.
        """
        rot = np.asarray(rotation, dtype=float)
        jac = self.jacobian
        if jac is not None:
            jac = np.kron(np.eye(self.n_contacts), rot) @ jac
        return replace(
            self, contacts=tuple(c.moved(rot, translation) for c in self.contacts), jacobian=jac
        )


def contact_pyramid(
    friction, n_sides: int = 15, conservative: bool = True, torsion: float = 0.0
) -> tuple[np.ndarray, str]:
    """Eq. (11) generators of one contact and the construction used.

    Wraps :func:`fracgrasp.friction_pyramid`, adding the frictionless case
    (``mu = 0``: every generator is the normal ``[0, 0, 1]``), which the friction
    module rejects because ``M = 0`` is not positive definite.  With ``torsion > 0``
    (a soft finger, m) the generators gain the moment column of
    :func:`soft_finger_generators`.

    Returns
    -------
    generators : ndarray, shape (n_sides, 3)
        Rows ``[t_x, t_y, 1]`` in the contact frame.
    kind : str
        ``'conservative'``, ``'paper'`` or ``'frictionless'``.

    Examples
    --------
    >>> gens, kind = contact_pyramid(0.0, 4)
    >>> kind, gens[:, 2].tolist()
    ('frictionless', [1.0, 1.0, 1.0, 1.0])
    """
    friction = as_friction(friction)
    if isinstance(friction, EllipticFriction):  # inscribed polygon of a convex ellipse
        gens, kind = friction.pyramid(n_sides), "ellipse"
    elif friction.mxx == 0.0 and friction.myy == 0.0 and friction.mxy == 0.0:
        gens, kind = np.tile([0.0, 0.0, 1.0], (int(n_sides), 1)), "frictionless"
    else:
        # friction_pyramid caches its (read-only) result, so grasps share the generators.
        pyr = friction_pyramid(friction, n_sides, conservative=bool(conservative))
        gens, kind = pyr.generators, pyr.kind
    if torsion > 0:
        gens = soft_finger_generators(gens, torsion)
    if gens.flags.writeable:
        gens.setflags(write=False)
    return gens, kind


def soft_finger_generators(generators, torsion: float) -> np.ndarray:
    """Inner polytope of the soft-finger cone: generators ``[t_x, t_y, 1, m_n]`` (unit f_n).

    The cone is ``g(t)^2 + (m_n / gamma)^2 <= 1`` at unit normal force, ``g`` the gauge of the
    friction pyramid ``generators`` (``|t| / mu`` for isotropic friction), as MuJoCo's elliptic
    ``condim=4`` cone.  The generators are the pyramid's ring scaled by ``cos(theta_k)`` with
    ``m_n = +- gamma sin(theta_k)`` on the latitudes ``theta_k = k pi / (2 K)``,
    ``K = ceil(n_s / 4)`` (about the ring's own angular spacing), plus the poles
    ``m_n = +- gamma``.  Every generator lies in the cone, so their hull does too (an inner,
    conservative polytope); pure torsion ``|m_n| = gamma f_n`` is exact.

    Examples
    --------
    >>> ring = np.array([[0.5, 0, 1], [0, 0.5, 1], [-0.5, 0, 1], [0, -0.5, 1]])
    >>> g = soft_finger_generators(ring, 0.002)
    >>> g.shape, float(g[:, 3].max()), float(np.abs(g[:, :2]).max())
    ((6, 4), 0.002, 0.5)
    """
    gens = np.asarray(generators, dtype=float)
    n_lat = max(1, math.ceil(len(gens) / 4))
    out = [np.column_stack([gens, np.zeros(len(gens))])]
    for k in range(1, n_lat):
        th = 0.5 * math.pi * k / n_lat
        for sign in (1.0, -1.0):
            m_n = np.full(len(gens), sign * torsion * math.sin(th))
            out.append(np.column_stack([math.cos(th) * gens[:, :2], gens[:, 2], m_n]))
    out.append(np.array([[0.0, 0.0, 1.0, torsion], [0.0, 0.0, 1.0, -torsion]]))
    return np.vstack(out)


def grasp_matrix(grasp: Grasp) -> np.ndarray:
    """Eq. (1): the grasp matrix ``G`` (6 x 3 n_c; 4 columns for a soft finger) at O.

    ``G f`` is the wrench ``[force; torque]`` that the contact forces ``f``
    (stacked in the contact frames) apply to the object at O; the paper's
    external wrench is ``w = -G f``.  Block ``i`` is ``[R_i; [p_i]x R_i]``, and a soft
    finger adds the column ``[0; n_i]`` of its moment ``m_n`` about the normal.

    Examples
    --------
    >>> g = antipodal_grasp(0.01, 0.5)
    >>> G = grasp_matrix(g)
    >>> G.shape, int(np.linalg.matrix_rank(G))  # two point contacts span 5 of 6 dimensions
    ((6, 6), 5)
    """
    blocks = []
    for c in grasp.contacts:
        rot = c.frame
        block = np.vstack([rot, skew(c.position) @ rot])
        if c.soft:  # the moment m_n about the normal: column [0; n]
            block = np.column_stack([block, np.concatenate([np.zeros(3), c.normal])])
        blocks.append(block)
    return np.hstack(blocks)


def grasp_matrices(grasps, exact: bool = False) -> np.ndarray:
    """Eq. (1) for many grasps of the same contact widths: ``(k, 6, sum widths)``, one stacked
    product instead of one :func:`grasp_matrix` each (equal to it up to round-off; with ``exact``,
    to the bit: the moment blocks as its products ``[p]x R``, not as cross products, at a few
    times the cost).

    Examples
    --------
    >>> gs = [antipodal_grasp(0.01, 0.5, roll_rad=a) for a in (0.0, 0.7)]
    >>> G = grasp_matrices(gs)
    >>> G.shape, bool(np.allclose(G[1], grasp_matrix(gs[1]), rtol=0, atol=1e-16))
    ((2, 6, 6), True)
    >>> bool(np.array_equal(grasp_matrices(gs, exact=True)[1], grasp_matrix(gs[1])))
    True
    """
    grasps = list(grasps)
    if any(g.soft for g in grasps):  # a soft finger's extra column: one grasp at a time
        return np.array([grasp_matrix(g) for g in grasps])
    frames, pos = contact_geometry(grasps)  # (k, n, 3, 3), (k, n, 3)
    if exact:
        moment = skew(pos) @ frames
    else:  # the blocks [R_i; [p_i]x R_i]: column j of [p]x R is p x R[:, j]
        moment = np.cross(pos[:, :, None, :], np.swapaxes(frames, -1, -2)).swapaxes(-1, -2)
    blocks = np.concatenate([frames, moment], axis=-2)  # (k, n, 6, 3)
    return np.concatenate(list(np.moveaxis(blocks, 1, 0)), axis=-1)


def primitive_wrenches(grasp: Grasp) -> np.ndarray:
    """Primitive wrenches of the pyramids: column ``(i, k)`` is ``G_i g_ik`` (6 x n_c n_s).

    With ``alpha >= 0`` the wrench is ``W alpha`` and the normal force of contact
    ``i`` is the sum of its ``alpha_ik`` (eq. 11: generators have unit normal part).
    """
    G = grasp_matrix(grasp)
    starts = np.concatenate([[0], np.cumsum(grasp.contact_widths)])
    cols = [G[:, starts[i] : starts[i + 1]] @ gens.T for i, gens in enumerate(grasp.pyramids)]
    return np.hstack(cols)


def contact_geometry(grasps) -> tuple[np.ndarray, np.ndarray]:
    """The contact frames ``(k, n_c, 3, 3)`` and positions ``(k, n_c, 3)`` of ``k`` grasps of
    ``n_c`` contacts each, stacked (one copy of each contact's arrays, for a batch's products).

    Examples
    --------
    >>> frames, pos = contact_geometry([antipodal_grasp(0.01, 0.3), antipodal_grasp(0.02, 0.3)])
    >>> frames.shape, pos[1, 0].tolist()
    ((2, 2, 3, 3), [0.02, 0.0, 0.0])
    """
    contacts = [c for g in grasps for c in g.contacts]
    k = len(grasps)
    # np.concatenate of equal-shaped arrays: a quarter of np.stack's time on a map's thousand
    # contacts (np.array's, a third)
    frames = np.concatenate([c._frame for c in contacts]).reshape(k, -1, 3, 3)
    return frames, np.concatenate([c.position for c in contacts]).reshape(k, -1, 3)


def pyramid_keys(grasps) -> list[tuple]:
    """Per grasp, its pyramids by value: the bytes of each contact's generators.

    Grasps with equal keys have the same columns of pyramid coordinates (eq. 11), so a batch
    may share what depends on them.  The bytes are read once per distinct set of generator
    arrays: grasps of one friction share the arrays that the friction module caches.

    Examples
    --------
    >>> a, b = antipodal_grasp(0.01, 0.3), antipodal_grasp(0.02, 0.3)
    >>> ka, kb, kc = pyramid_keys([a, b, antipodal_grasp(0.01, 0.4)])
    >>> ka == kb, ka == kc
    (True, False)
    """
    by_id: dict = {}  # ids are valid while ``grasps`` holds the grasps
    keys = []
    for g in grasps:
        ids = tuple(map(id, g.pyramids))
        if (key := by_id.get(ids)) is None:
            key = by_id[ids] = tuple(p.tobytes() for p in g.pyramids)
        keys.append(key)
    return keys


@dataclass(frozen=True, eq=False)
class InternalForces:
    """Eq. (2): ``f = -G^+ w + A xi`` and the controllability of the squeeze.

    Attributes
    ----------
    G : ndarray (6, 3 n_c)
        Grasp matrix.
    G_pinv : ndarray (3 n_c, 6)
        Right inverse (Moore-Penrose) of G; ``G G^+ = I`` only on the range of G.
    rank : int
        Rank of G (5 for two point contacts, 6 for a non-collinear full grasp).
    nullspace : ndarray (3 n_c, k)
        Orthonormal basis of N(G), all internal forces.
    A : ndarray (3 n_c, g)
        Orthonormal basis of the controllable internal forces ``N(G) ∩ R(J)``
        (N(J^T) excluded); equals ``nullspace`` without a jacobian.
    uncontrollable : ndarray (3 n_c, h)
        Basis of ``N(G) ∩ N(J_a^T)``, internal forces no actuator can produce.
    controllable : bool
        The test ``N(G) ∩ N(J_a^T) = {0}`` (with ``J_a = J T`` the actuated Jacobian).
    """

    G: np.ndarray
    G_pinv: np.ndarray
    rank: int
    nullspace: np.ndarray
    A: np.ndarray
    uncontrollable: np.ndarray
    controllable: bool


def _intersection(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthonormal basis of span(a) ∩ span(b) (columns)."""
    if a.shape[1] == 0 or b.shape[1] == 0:
        return np.zeros((a.shape[0], 0))
    coef = null_space(np.hstack([a, -b]), rcond=_RANK_TOL)
    if coef.shape[1] == 0:
        return np.zeros((a.shape[0], 0))
    return orth(a @ coef[: a.shape[1]], rcond=_RANK_TOL)


def _squeeze_positive(basis: np.ndarray) -> np.ndarray:
    """Sign each basis column so its normal components sum to >= 0 (a squeeze, not a pull)."""
    if basis.shape[1] == 0:
        return basis
    total = basis[2::3].sum(axis=0)
    return basis * np.where(total < 0, -1.0, 1.0)


def internal_forces(grasp: Grasp) -> InternalForces:
    """Eq. (2): right inverse, internal-force basis A and the controllability test.

    All bases are in stacked contact-frame coordinates.  With a jacobian the
    actuated Jacobian ``J_a = J T`` (``J = J~ T`` of §IV.C for an under-actuated
    hand) decides controllability: ``N(G) ∩ N(J_a^T) = {0}``.

    Examples
    --------
    >>> res = internal_forces(antipodal_grasp(0.01, 0.5))
    >>> res.A.shape[1], res.controllable  # the squeeze along the line between the fingers
    (1, True)
    """
    G = grasp_matrix(grasp)
    G_pinv = np.linalg.pinv(G, rcond=_RANK_TOL)
    rank = int(np.linalg.matrix_rank(G, tol=_RANK_TOL * max(1.0, np.abs(G).max())))
    nullspace = _squeeze_positive(null_space(G, rcond=_RANK_TOL))
    act = grasp.actuation_matrix
    if act is None:
        return InternalForces(
            G, G_pinv, rank, nullspace, nullspace, np.zeros((G.shape[1], 0)), True
        )
    row_space = orth(act.T, rcond=_RANK_TOL)  # R(J_a) in contact coordinates
    A = _squeeze_positive(_intersection(nullspace, row_space))
    kernel = null_space(act, rcond=_RANK_TOL)  # N(J_a^T)
    bad = _intersection(nullspace, kernel)
    return InternalForces(G, G_pinv, rank, nullspace, A, bad, bad.shape[1] == 0)


def antipodal_grasp(
    half_width: float,
    friction,
    *,
    center=(0.0, 0.0, 0.0),
    axis=(1.0, 0.0, 0.0),
    tangent=(0.0, 0.0, 1.0),
    roll_rad: float = 0.0,
    **grasp_kwargs,
) -> Grasp:
    """Two opposed fingers (the CRS gripper of §V.A) closing along ``axis`` on a body.

    Contact 1 is at ``center + half_width * axis`` with inward normal ``-axis``,
    contact 2 at ``center - half_width * axis`` with normal ``+axis``; both
    share the tangent (the pad's friction x axis) ``tangent`` projected off the
    axis and turned by ``roll_rad`` about the axis -- the gripper's roll.

    Parameters
    ----------
    half_width : float
        Half the distance between the contacts, m (the radius of a cylinder).
    friction : AnisotropicFriction or float
        Friction of both contacts.
    center, axis, tangent : array_like
        Grasp centre relative to O (m), closing axis, reference pad axis.
    roll_rad : float
        Gripper roll about the closing axis, rad.
    **grasp_kwargs
        Passed to :class:`Grasp` (limits, ``n_sides``, jacobian ...).

    Examples
    --------
    >>> g = antipodal_grasp(0.003, 0.2, center=(0, 0, 0.005))
    >>> [c.position.tolist() for c in g.contacts]
    [[0.003, 0.0, 0.005], [-0.003, 0.0, 0.005]]
    """
    if not (math.isfinite(half_width) and half_width > 0):
        raise ValueError(f"half_width must be positive, got {half_width!r}")
    u = _vector3("axis", axis)
    u = u / np.linalg.norm(u)
    a = _vector3("tangent", tangent)
    a = a - (a @ u) * u
    if np.linalg.norm(a) < 1e-9:
        raise ValueError(f"tangent must not be parallel to the axis, got {tangent!r}")
    a = a / np.linalg.norm(a)
    a = math.cos(roll_rad) * a + math.sin(roll_rad) * np.cross(u, a)
    c = _vector3("center", center)
    contacts = (
        Contact(c + half_width * u, -u, a, friction),
        Contact(c - half_width * u, u, a, friction),
    )
    return Grasp(contacts, **grasp_kwargs)
