r"""S-R-S geometry of an arm, read from its Pinocchio model at ``q = 0``.

A spherical–revolute–spherical (S-R-S) arm has joint axes 1–3 meeting in the shoulder centre
``S``, a revolute elbow (joint 4) and axes 5–7 meeting in the wrist centre ``W``. Nothing else is
assumed: consecutive axes need not be perpendicular, the elbow axis need not be perpendicular to
the limbs, and base/tool offsets, signs and joint offsets are whatever the model holds. With the
home axes ``ω_i`` (world directions at ``q = 0``) the forward kinematics is the product of
exponentials

.. math::

    R(q) = R_s(q_1, q_2, q_3)\, \mathrm{Rot}(ω_4, q_4)\, R_w(q_5, q_6, q_7)\, M_R,
    \qquad W(q) = S + R_s\, x_4(q_4),

where ``x_4(q_4) = E_0 - S + Rot(ω_4, q_4)(W_0 - E_0)`` is the home-frame shoulder→wrist vector
and ``E_0`` the point of the elbow axis closest to ``S``. :func:`srs_geometry` extracts and
caches all per-arm constants; the rest of :mod:`arm_ik.analytic` builds the closed form on them.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from arm_ik.analytic._vec import split, unit
from arm_ik.exceptions import NotSRSError
from arm_ik.model import LIMIT_TOLERANCE, Arm
from arm_ik.numeric import TWO_PI, common_point

SRS_TOLERANCE = 1e-9
"""Largest distance [m] between a spherical joint's axes and their common point."""
PARALLEL_TOLERANCE = 1e-9
"""Smallest ``|ω_i × ω_j|`` of consecutive axes of one spherical joint."""

_CACHE: weakref.WeakKeyDictionary[Arm, SRSGeometry] = weakref.WeakKeyDictionary()


@dataclass(frozen=True, eq=False)
class EulerAxes:
    """Constants of one spherical joint ``R = Rot(a, t1) Rot(b, t2) Rot(c, t3)``.

    ``a·Rot(b, t2) c = k0 + ρ cos(t2 − g)`` fixes ``t2`` up to a sign (the branch); the margins
    ``h+ = (|a − Rc|² − m+)/2`` and ``h− = (|a + Rc|² − m−)/2`` are ``ρ(1 ∓ cos(t2 − g))`` computed
    without cancellation, so ``t2`` stays exact at the singular (aligned-axes) configurations.

    Attributes:
        joints: the three joint indices (0-based).
        a: first axis, shape (3,). b: middle axis. c: last axis. n: a unit vector ⊥ c.
        k0, rho, g: ``a·Rot(b, t2) c = k0 + ρ cos(t2 − g)``.
        m_plus, m_minus: ``|a − Rot(b, g) c|²`` and ``|a − Rot(b, g) c'|²``, ``c'`` at ``g + π``.
        dots: columns ``a, c_par, c_perp, b×c, a×c_par, a×c_perp, a×(b×c)``, shape (3, 7).
        a_v2: ``a·Rot(b, t2) c`` split as ``(const, cos, sin)``, shape (3,).
        cross_v2: ``a × Rot(b, t2) c`` split, shape (3, 3).
        n_split: ``Rot(b, t2) n`` split, shape (3, 3). cn_split: same for ``c × n``.
        default_first: value [rad] of ``t1`` at the singularity (closest to 0 within limits).
    """

    joints: tuple[int, int, int]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    n: NDArray[np.float64]
    k0: float
    rho: float
    g: float
    m_plus: float
    m_minus: float
    dots: NDArray[np.float64]
    a_v2: NDArray[np.float64]
    cross_v2: NDArray[np.float64]
    n_split: NDArray[np.float64]
    cn_split: NDArray[np.float64]
    default_first: float


def _euler_axes(
    arm: Arm, axes: NDArray[np.float64], points: NDArray[np.float64], joints: tuple[int, int, int]
) -> EulerAxes:
    a, b, c = (axes[j] for j in joints)
    names = [arm.joint_names[j] for j in joints]
    for i, j in ((joints[0], joints[1]), (joints[1], joints[2])):
        if np.linalg.norm(np.cross(axes[i], axes[j])) < PARALLEL_TOLERANCE:
            gap = float(np.linalg.norm(np.cross(points[j] - points[i], axes[i])))
            raise NotSRSError("consecutive axes of a spherical joint are parallel",
                              [arm.joint_names[i], arm.joint_names[j]], gap)  # fmt: skip
    n = unit(b - (b @ c) * c)
    c_par, c_perp, bxc = split(b, c)
    k0 = float(a @ c_par)
    kc, ks = float(a @ c_perp), float(a @ bxc)
    rho, g = math.hypot(kc, ks), math.atan2(ks, kc)
    if rho < PARALLEL_TOLERANCE:
        raise NotSRSError("the middle axis cannot move the last axis relative to the first",
                          names, 0.0)  # fmt: skip
    near = c_par + math.cos(g) * c_perp + math.sin(g) * bxc
    far = c_par - math.cos(g) * c_perp - math.sin(g) * bxc
    lo, hi = arm.lower[joints[0]], arm.upper[joints[0]]
    return EulerAxes(
        joints=joints, a=a, b=b, c=c, n=n, k0=k0, rho=rho, g=g,
        m_plus=float(np.sum((a - near) ** 2)), m_minus=float(np.sum((a + far) ** 2)),
        dots=np.stack([a, c_par, c_perp, bxc, np.cross(a, c_par), np.cross(a, c_perp),
                       np.cross(a, bxc)], axis=1),
        a_v2=np.array([k0, kc, ks]),
        cross_v2=np.stack([np.cross(a, c_par), np.cross(a, c_perp), np.cross(a, bxc)]),
        n_split=split(b, n), cn_split=split(b, np.cross(c, n)),
        default_first=float(np.clip(0.0, lo, hi)),
    )  # fmt: skip


@dataclass(frozen=True, eq=False)
class SRSGeometry:
    """Per-arm constants of the closed form, all in the root frame at ``q = 0`` (SI units).

    Attributes:
        shoulder_centre: ``S`` [m], shape (3,).
        wrist_centre_home: ``W_0`` [m], the wrist centre at ``q = 0``, shape (3,).
        elbow_point_home: ``E_0`` [m], the point of the elbow axis closest to ``S``, shape (3,).
        wrist_centre_in_tip: the wrist-centre offset: ``W`` in the tip frame [m], shape (3,).
        upper_arm_length: ``|E_0 − S|`` [m].
        forearm_length: ``|W_0 − E_0|`` [m].
        axes: home joint axes ``ω_i`` (unit), shape (7, 3).
        points: a point on each home joint axis [m], shape (7, 3).
        rotation_tip_home: ``M_R``, tip rotation at ``q = 0``, shape (3, 3).
        reference: unit vector fixing the zero of the swivel angle, shape (3,).
        reference_fallback: used when the shoulder→wrist line is along ``reference``.
        elbow_split: ``x_4(q_4) = base + cos q_4 · perp + sin q_4 · cross``, shape (3, 3).
        elbow_axis: ``ω_4``; reach_sq: ``(A, ρ_4, γ_4)`` with ``|x_4|² = A + ρ_4 cos(q_4 − γ_4)``.
        reach_min, reach_max: shoulder–wrist distance range [m] within the elbow limits.
        shoulder, wrist: the two spherical joints.
        lower, upper: joint limits [rad], shape (7,); bounded: joints whose range is < 2π.
    """

    shoulder_centre: NDArray[np.float64]
    wrist_centre_home: NDArray[np.float64]
    elbow_point_home: NDArray[np.float64]
    wrist_centre_in_tip: NDArray[np.float64]
    upper_arm_length: float
    forearm_length: float
    axes: NDArray[np.float64]
    points: NDArray[np.float64]
    rotation_tip_home: NDArray[np.float64]
    reference: NDArray[np.float64]
    reference_fallback: NDArray[np.float64]
    elbow_split: NDArray[np.float64]
    elbow_axis: NDArray[np.float64]
    reach_sq: tuple[float, float, float]
    reach_min: float
    reach_max: float
    shoulder: EulerAxes
    wrist: EulerAxes
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    bounded: NDArray[np.bool_]

    @property
    def elbow_cross(self) -> NDArray[np.float64]:
        """Elbow-bend reference in the home frame: ``E_0 − S`` (or ``ω_4``), shape (3,)."""
        e = self.elbow_point_home - self.shoulder_centre
        return e if np.linalg.norm(e) > SRS_TOLERANCE else self.elbow_axis


def _meeting_point(
    arm: Arm,
    axes: NDArray[np.float64],
    points: NDArray[np.float64],
    joints: tuple[int, int, int],
    centre: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """The point where three axes meet (``centre`` if given); NotSRSError if they miss it."""
    idx = list(joints)
    point, _ = common_point(points[idx], axes[idx]) if centre is None else (centre, 0.0)
    proj = np.eye(3)[None] - axes[idx, :, None] * axes[idx, None, :]
    miss = float(np.linalg.norm(np.einsum("kij,kj->ki", proj, point - points[idx]), axis=1).max())
    if miss > SRS_TOLERANCE:
        which = "shoulder (joints 1-3)" if joints[0] == 0 else "wrist (joints 5-7)"
        raise NotSRSError(f"the {which} axes do not intersect",
                          [arm.joint_names[j] for j in joints], miss)  # fmt: skip
    return np.array(point, dtype=np.float64)


def _reach_range(
    a_sq: float, rho: float, gamma: float, lo: float, hi: float
) -> tuple[float, float]:
    """Range of ``sqrt(A + ρ cos(q − γ))`` for ``q`` in ``[lo, hi]``."""
    if hi - lo >= TWO_PI:
        return math.sqrt(max(a_sq - rho, 0.0)), math.sqrt(a_sq + rho)
    candidates = [lo, hi]
    for k in range(-4, 5):
        t = gamma + k * math.pi
        if lo < t < hi:
            candidates.append(t)
    values = [a_sq + rho * math.cos(t - gamma) for t in candidates]
    return math.sqrt(max(min(values), 0.0)), math.sqrt(max(values))


def _home_axes(arm: Arm) -> tuple[NDArray[np.float64], NDArray[np.float64], pin.SE3]:
    """Joint axes at ``q = 0``: unit directions (7, 3), a point on each (7, 3), the tip pose."""
    model, data = arm.model, arm.model.createData()
    q0 = np.zeros(model.nq)
    pin.computeJointJacobians(model, data, q0)
    pin.framesForwardKinematics(model, data, q0)
    jac = np.array(data.J)
    norms = np.linalg.norm(jac[3:], axis=0)
    axes = (jac[3:] / norms).T.copy()
    points = np.cross(axes, (jac[:3] / norms).T)  # ω × v is the foot of the axis
    return axes, points, data.oMf[arm.tip_frame_id]


@dataclass(frozen=True)
class _Elbow:
    """The elbow's constants: ``x_4(q_4) = base + cos q_4 · perp + sin q_4 · cross``."""

    point: NDArray[np.float64]  # E_0
    split: NDArray[np.float64]  # (base, perp, cross), shape (3, 3)
    reach_sq: tuple[float, float, float]  # (A, ρ_4, γ_4)


def _elbow(
    arm: Arm, axes: NDArray[np.float64], points: NDArray[np.float64],
    s: NDArray[np.float64], w0: NDArray[np.float64],
) -> _Elbow:  # fmt: skip
    """``E_0``, the split of ``x_4`` and ``|x_4|² = A + ρ_4 cos(q_4 − γ_4)``."""
    w4 = axes[3]
    e0 = points[3] + ((s - points[3]) @ w4) * w4
    par, perp, cross = split(w4, w0 - e0)
    base = par + e0 - s
    a_sq = float(base @ base + perp @ perp)
    bc, bs = 2.0 * float(base @ perp), 2.0 * float(base @ cross)
    miss = min(float(np.linalg.norm(perp)), float(np.linalg.norm(e0 - s)))
    if miss < SRS_TOLERANCE:  # ρ_4 = 2 |E_0 − S| |perp|: one of them lies on the elbow axis
        raise NotSRSError("the elbow cannot change the shoulder-wrist distance",
                          [arm.joint_names[3]], miss)  # fmt: skip
    return _Elbow(e0, np.stack([base, perp, cross]), (a_sq, math.hypot(bc, bs), math.atan2(bs, bc)))


def _swivel_reference(
    axes: NDArray[np.float64], home: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The unit vector fixing the swivel's zero, and its fallback.

    The reference is ⊥ axis 1 and the home shoulder→wrist line; the fallback serves
    shoulder→wrist lines along the reference.
    """
    ref = np.cross(axes[0], home)
    if np.linalg.norm(ref) < 1e-6:
        ref = np.cross(axes[0], np.eye(3)[int(np.argmin(np.abs(axes[0])))])
    ref = unit(ref)
    return ref, unit(axes[0] - (axes[0] @ ref) * ref)


def srs_geometry(arm: Arm) -> SRSGeometry:
    """The S-R-S constants of ``arm``, computed once and cached on the arm.

    Args:
        arm: a 7-joint arm whose axes 1–3 and 5–7 meet in points.

    Returns:
        The geometry (shoulder centre, wrist-centre offset, limb lengths, axes, ...).

    Raises:
        NotSRSError: the shoulder or wrist axes miss a common point by more than
            :data:`SRS_TOLERANCE`, consecutive axes are parallel, or the elbow cannot change
            the shoulder–wrist distance.
    """
    cached = _CACHE.get(arm)
    if cached is not None:
        return cached
    axes, points, tip = _home_axes(arm)
    s = _meeting_point(arm, axes, points, (0, 1, 2), arm.shoulder_centre)
    w0 = _meeting_point(arm, axes, points, (4, 5, 6))
    elbow = _elbow(arm, axes, points, s, w0)
    rmin, rmax = _reach_range(*elbow.reach_sq, arm.lower[3], arm.upper[3])
    ref, fallback = _swivel_reference(axes, w0 - s)
    lower, upper = np.array(arm.lower), np.array(arm.upper)
    geom = SRSGeometry(
        shoulder_centre=s,
        wrist_centre_home=w0,
        elbow_point_home=elbow.point,
        wrist_centre_in_tip=tip.actInv(w0),
        upper_arm_length=float(np.linalg.norm(elbow.point - s)),
        forearm_length=float(np.linalg.norm(w0 - elbow.point)),
        axes=axes,
        points=points,
        rotation_tip_home=np.array(tip.rotation),
        reference=ref,
        reference_fallback=fallback,
        elbow_split=elbow.split,
        elbow_axis=axes[3],
        reach_sq=elbow.reach_sq,
        reach_min=rmin,
        reach_max=rmax,
        shoulder=_euler_axes(arm, axes, points, (0, 1, 2)),
        wrist=_euler_axes(arm, axes, points, (4, 5, 6)),
        lower=lower,
        upper=upper,
        bounded=(upper - lower) < TWO_PI - LIMIT_TOLERANCE,
    )
    for value in vars(geom).values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    _CACHE[arm] = geom
    return geom
