r"""The swivel angle: its parameterisation, and the breakpoints of feasible swivel sets.

For a target, the wrist centre ``W`` is fixed; the shoulder rotation that puts the home
shoulder→wrist vector ``x_4`` on ``w = W − S`` is ``R_s(φ) = F_w(φ) F_locᵀ`` with

.. math::

    F_w(φ) = [\hat w,\; \cos φ\, r_⊥ + \sin φ\, k,\; -\sin φ\, r_⊥ + \cos φ\, k],
    \qquad F_{loc} = [\hat x_4,\; \hat e,\; \hat x_4 × \hat e],

where ``r_⊥`` is the arm's reference direction projected ⊥ ``ŵ``, ``k = ŵ × r_⊥`` and ``ê`` the
elbow-bend direction ⊥ ``x_4``. **Zero**: at ``φ = 0`` the elbow lies in the half-plane bounded by
the shoulder–wrist line that contains ``r_⊥``; ``φ`` turns the elbow right-handedly about
``S → W``. Both ``R_s(φ)`` and the wrist rotation ``R_w(φ)`` are affine in ``(1, cos φ, sin φ)``,
so every joint-limit crossing and every branch birth/death is a root of
``k + C cos φ + S sin φ = 0`` (Shimizu et al. 2008 for orthogonal axes; here for any axes):

* middle joint ``t2 = L``:  ``a·R(φ)c = a·Rot(b, L)c``;
* first joint ``t1 = L``:   ``(Rot(a, L) b)·R(φ)c = b·c``;
* last joint ``t3 = L``:    ``(Rot(c, −L) b)·R(φ)ᵀa = a·b``;
* branch boundaries:        ``a·R(φ)c = k0 ± ρ``.

Between consecutive roots no branch changes feasibility, so one evaluation per gap decides it.
The shoulder's equations involve only ``R_s(φ)`` and the wrist's only ``R_w(φ)``;
:func:`joint_roots` keeps them apart so that each joint is evaluated between its own roots.
The interval sets themselves live in :mod:`arm_ik.analytic.intervals`; :func:`swivel_of` reads
the swivel of a configuration back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.analytic._vec import cross, dot, normalize, perp, perp3, rot, unit3
from arm_ik.analytic.geometry import EulerAxes, SRSGeometry, srs_geometry
from arm_ik.model import LIMIT_TOLERANCE, Arm
from arm_ik.numeric import TWO_PI, wrap

REACH_TOLERANCE = 1e-12
"""Slack [m] on the shoulder–wrist distance before a target is too far or too close."""
TANGENT_TOLERANCE = 1e-9
"""Relative distance from a double root within which an equation's extremum is also a
breakpoint (see :func:`tangent_points`)."""
STRAIGHT_TOLERANCE = 1e-15
"""Relative margin ``h / (A + ρ_4)`` within which the elbow is taken exactly straight or folded
(see :func:`swivel_frames`)."""


@dataclass(frozen=True)
class SwivelFrames:
    """Per-target quantities of the swivel parameterisation (N targets, 2 elbow branches).

    Attributes:
        distance: shoulder–wrist distance [m] of the target, shape (N,).
        q4: elbow angles [rad] of the two elbow branches at the distance clamped into the range
            the frames were built for (see :func:`swivel_frames`), shape (N, 2).
        elbow_exists: whether each elbow branch reaches the target's own distance (the
            geometric range, joint limits ignored), shape (N, 2).
        in_reach: the distance is within the range the elbow limits allow, shape (N,).
        w_hat, r_perp, k: the world frame ``F_w(0)`` columns, shape (N, 3) each.
        frame_local: ``F_loc`` per elbow branch, shape (N, 2, 3, 3).
        wrist_map: ``G = Rot(ω_4, −q_4) F_loc``, shape (N, 2, 3, 3).
        rotation: target rotations ``R_t``, shape (N, 3, 3).
    """

    distance: NDArray[np.float64]
    q4: NDArray[np.float64]
    elbow_exists: NDArray[np.bool_]
    in_reach: NDArray[np.bool_]
    w_hat: NDArray[np.float64]
    r_perp: NDArray[np.float64]
    k: NDArray[np.float64]
    frame_local: NDArray[np.float64]
    wrist_map: NDArray[np.float64]
    rotation: NDArray[np.float64]


def world_frame(
    geom: SRSGeometry, w: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(ŵ, r_⊥, k)`` for shoulder→wrist vectors ``w`` (…, 3); the swivel's zero lives here."""
    w_hat = normalize(w, geom.reference_fallback)
    r_perp = perp(np.broadcast_to(geom.reference, w.shape), w_hat)
    near = dot(r_perp, r_perp) < 1e-12
    if near.any():
        alt = perp(np.broadcast_to(geom.reference_fallback, w.shape), w_hat)
        r_perp = np.where(near[..., None], alt, r_perp)
    r_perp = normalize(r_perp, geom.reference)
    r_perp = normalize(perp(r_perp, w_hat), geom.reference)  # twice: exactly ⊥ ŵ
    return w_hat, r_perp, cross(w_hat, r_perp)


def _local_parts(geom: SRSGeometry, c: Any, s: Any) -> tuple[list[Any], list[Any], list[Any]]:
    """Columns ``x̂_4, ê, x̂_4 × ê`` of ``F_loc`` as component arrays, from ``cos q_4, sin q_4``."""
    base, along, across = geom.elbow_split
    x_hat = unit3([base[j] + c * along[j] + s * across[j] for j in range(3)], geom.reference)
    ec = geom.elbow_cross
    e = perp3([np.full_like(c, ec[j]) for j in range(3)], x_hat)
    straight = e[0] * e[0] + e[1] * e[1] + e[2] * e[2] < 1e-18  # elbow on the S–W line
    if straight.any():
        alt = perp3([np.full_like(c, geom.elbow_axis[j]) for j in range(3)], x_hat)
        e = [np.where(straight, a, x) for a, x in zip(alt, e, strict=True)]
    e = unit3(e, geom.reference)
    e = unit3(perp3(e, x_hat), geom.reference)  # twice: exactly ⊥ x̂_4 near straight
    f = [x_hat[1] * e[2] - x_hat[2] * e[1], x_hat[2] * e[0] - x_hat[0] * e[2],
         x_hat[0] * e[1] - x_hat[1] * e[0]]  # fmt: skip
    return x_hat, e, f


def local_frame(geom: SRSGeometry, q4: NDArray[np.float64]) -> NDArray[np.float64]:
    """``F_loc(q_4)`` with columns ``x̂_4, ê, x̂_4 × ê``, shape (…, 3, 3)."""
    q4 = np.asarray(q4, dtype=np.float64)
    cols = _local_parts(geom, np.cos(q4), np.sin(q4))
    out = np.empty((*q4.shape, 3, 3))
    for i, col in enumerate(cols):
        for j in range(3):
            out[..., j, i] = col[j]
    return out


def _norm(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """``|w|`` over the trailing axis without overflow (targets may be ~1e308 m away)."""
    scale = np.abs(w).max(axis=-1)
    safe = np.where(scale > 0, scale, 1.0)
    u = w / safe[..., None]
    return np.asarray(scale * np.sqrt(dot(u, u)))


def swivel_frames(
    geom: SRSGeometry, poses: NDArray[np.float64], *, within_limits: bool = False
) -> SwivelFrames:
    """Everything about N validated targets (N, 4, 4) that does not depend on the swivel.

    The elbow angles are computed at the shoulder–wrist distance clamped into the range the
    elbow can reach: its geometric range, or with ``within_limits`` the range its joint limits
    allow, so that a target beyond either end gets the configuration closest to it (the wrist
    centre on the reach sphere, on the line from the shoulder to the target's wrist centre).
    """
    rotation, pos = poses[:, :3, :3], poses[:, :3, 3]
    w = rotation @ geom.wrist_centre_in_tip + pos - geom.shoulder_centre
    dist = _norm(w)
    a_sq, rho4, gamma4 = geom.reach_sq
    far, close = math.sqrt(a_sq + rho4), math.sqrt(max(a_sq - rho4, 0.0))
    lo, hi = (geom.reach_min, geom.reach_max) if within_limits else (close, far)
    reach = np.clip(dist, lo, hi)
    d_sq = reach * reach
    h_far = np.maximum(a_sq + rho4 - d_sq, 0.0)
    h_close = np.maximum(d_sq - (a_sq - rho4), 0.0)
    # δ ~ sqrt(h) near the straight (h_far = 0) or folded (h_close = 0) elbow: rounding of the
    # target's distance would bend a straight arm by ~1e-8 rad. Within STRAIGHT_TOLERANCE of
    # either end the elbow is taken exactly straight (folded), moving the wrist by < 1e-15 m.
    snap = STRAIGHT_TOLERANCE * (a_sq + rho4)
    h_far[h_far <= snap] = 0.0
    h_close[h_close <= snap] = 0.0
    delta = np.arctan2(2.0 * np.sqrt(h_far * h_close), h_close - h_far)
    q4 = np.empty((dist.shape[0], 2))
    np.add(gamma4, delta, out=q4[:, 0])
    np.subtract(gamma4, delta, out=q4[:, 1])
    exists = (dist <= far + REACH_TOLERANCE) & (dist >= close - REACH_TOLERANCE)
    in_reach = (dist <= geom.reach_max + REACH_TOLERANCE) & (
        dist >= geom.reach_min - REACH_TOLERANCE)  # fmt: skip
    w_hat, r_perp, k = world_frame(geom, w / np.where(dist > 0, dist, 1.0)[:, None])
    c, s = np.cos(q4), np.sin(q4)
    floc, gmap = np.empty((*q4.shape, 3, 3)), np.empty((*q4.shape, 3, 3))
    om = [float(x) for x in geom.elbow_axis]
    one_c = 1.0 - c
    # G = Rot(ω_4, −q_4) F_loc, column by column: c v + (1 − c)(ω·v) ω − s ω × v.
    for i, v in enumerate(_local_parts(geom, c, s)):
        t = (om[0] * v[0] + om[1] * v[1] + om[2] * v[2]) * one_c
        om_v = (om[1] * v[2] - om[2] * v[1], om[2] * v[0] - om[0] * v[2],
                om[0] * v[1] - om[1] * v[0])  # fmt: skip
        for j in range(3):
            floc[..., j, i] = v[j]
            gmap[..., j, i] = c * v[j] + om[j] * t - s * om_v[j]
    return SwivelFrames(
        distance=dist, q4=q4, elbow_exists=np.repeat(exists[:, None], 2, axis=1),
        in_reach=in_reach, w_hat=w_hat, r_perp=r_perp, k=k, frame_local=floc, wrist_map=gmap,
        rotation=np.asarray(rotation),
    )  # fmt: skip


def select_elbows(geom: SRSGeometry, fr: SwivelFrames) -> tuple[SwivelFrames, NDArray[np.int64]]:
    """The elbow branches within the elbow limits, for a search on ``within_limits`` frames.

    Such frames' elbow always reaches the (clamped) distance. Both branches are kept when some
    target has both within the limits, else the one within them (the first if neither is).

    Returns:
        The frames with an elbow axis of size 1 or 2, ``elbow_exists`` true, and the original
        elbow index of each kept branch, shape (N, 1) or (N, 2).
    """
    n = fr.q4.shape[0]
    ok = np.ones_like(fr.elbow_exists)
    if geom.bounded[3]:
        low = geom.lower[3] - LIMIT_TOLERANCE
        q4 = fr.q4 - TWO_PI * np.floor((fr.q4 - low) / TWO_PI)
        ok &= q4 <= geom.upper[3] + LIMIT_TOLERANCE  # as limits.within at LIMIT_TOLERANCE
    if ok.all(axis=1).any():
        return replace(fr, elbow_exists=np.ones_like(ok)), np.repeat(np.arange(2)[None], n, axis=0)
    idx = np.argmax(ok, axis=1)[:, None]
    rows = np.arange(n)[:, None]
    return replace(
        fr, q4=fr.q4[rows, idx], elbow_exists=np.ones((n, 1), dtype=bool),
        frame_local=fr.frame_local[rows, idx], wrist_map=fr.wrist_map[rows, idx],
    ), idx  # fmt: skip


# --------------------------------------------------------------------------- affine forms


def _forms_world(
    fr: SwivelFrames, coef: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``F_w(φ) coef`` as ``(V0, Vc, Vs)`` for coefficients (N, 2, 3)."""
    wh, rp, k = (x[:, None, :] for x in (fr.w_hat, fr.r_perp, fr.k))
    l0, l1, l2 = coef[..., 0:1], coef[..., 1:2], coef[..., 2:3]
    return l0 * wh, l1 * rp + l2 * k, l1 * k - l2 * rp


def _forms_matrix(
    mat: NDArray[np.float64], beta: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``mat (β0, c β1 + s β2, −s β1 + c β2)`` as ``(V0, Vc, Vs)``; mat (N, 2, 3, 3)."""
    m0, m1, m2 = mat[..., 0], mat[..., 1], mat[..., 2]
    b0, b1, b2 = (beta[..., i : i + 1] for i in range(3))
    return b0 * m0, b1 * m1 + b2 * m2, b2 * m1 - b1 * m2


def _rotate_forms(h: NDArray[np.float64], forms: tuple[NDArray[np.float64], ...]) -> tuple:
    return tuple(np.einsum("nij,nej->nei", h, f) for f in forms)


def affine_forms(geom: SRSGeometry, fr: SwivelFrames) -> dict[str, tuple]:
    """``R c`` and ``Rᵀ a`` of the shoulder and the wrist as ``(V0, Vc, Vs)``, each (N, 2, 3)."""
    sh, wr = geom.shoulder, geom.wrist
    floc, gmap = fr.frame_local, fr.wrist_map
    frame_w = np.stack([fr.w_hat, fr.r_perp, fr.k], axis=-1)  # (N, 3, 3)
    n_elbow = fr.q4.shape[1]
    beta = np.repeat((sh.a @ frame_w)[:, None, :], n_elbow, axis=1)
    t_c = fr.rotation @ (geom.rotation_tip_home.T @ wr.c)
    alpha = np.repeat(np.einsum("ni,nij->nj", t_c, frame_w)[:, None, :], n_elbow, axis=1)
    lam = np.einsum("neij,i->nej", gmap, wr.a)
    h = np.einsum("ij,nkj->nik", geom.rotation_tip_home, fr.rotation)
    return {
        "shoulder_c": _forms_world(fr, np.einsum("neij,i->nej", floc, sh.c)),
        "shoulder_a": _forms_matrix(floc, beta),
        "wrist_c": _forms_matrix(gmap, alpha),
        "wrist_a": _rotate_forms(h, _forms_world(fr, lam)),
    }


def equations(geom: SRSGeometry, ax: EulerAxes) -> tuple:
    """Breakpoint equations of one spherical joint as ``vec · form = const``.

    Returns:
        ``(vec_c (3, m1), const_c (m1,), vec_a (3, m2), const_a (m2,))`` for the forms of
        ``R c`` and of ``Rᵀ a``.
    """
    on_c = [(ax.a, ax.k0 + ax.rho), (ax.a, ax.k0 - ax.rho)]
    on_a = []
    first, middle, last = ax.joints
    for limit in (geom.lower, geom.upper):
        if geom.bounded[middle]:
            on_c.append((ax.a, ax.k0 + ax.rho * math.cos(limit[middle] - ax.g)))
        if geom.bounded[first]:
            on_c.append((rot(ax.a, limit[first]) @ ax.b, float(ax.b @ ax.c)))
        if geom.bounded[last]:
            on_a.append((rot(ax.c, -limit[last]) @ ax.b, float(ax.a @ ax.b)))
    vec_c = np.array([v for v, _ in on_c]).T.reshape(3, -1)
    vec_a = np.array([v for v, _ in on_a]).T.reshape(3, -1)
    return vec_c, np.array([c for _, c in on_c]), vec_a, np.array([c for _, c in on_a])


def _coefficients(forms: tuple, vec: NDArray[np.float64], const: NDArray[np.float64]) -> tuple:
    return forms[0] @ vec - const, forms[1] @ vec, forms[2] @ vec


def trig_roots(k: ArrayLike, c: ArrayLike, s: ArrayLike) -> NDArray[np.float64]:
    """Roots in ``[−π, π]`` of ``k + c cos φ + s sin φ = 0``, shape (…, 2), NaN where none."""
    k_, c_, s_ = (np.asarray(x, dtype=np.float64) for x in (k, c, s))
    amp = np.sqrt(c_ * c_ + s_ * s_)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = -k_ / amp
    ok = (amp > 1e-14) & (np.abs(x) <= 1.0 + 1e-12)
    half = np.arccos(np.clip(np.where(ok, x, 0.0), -1.0, 1.0))
    psi = np.arctan2(s_, c_)
    roots = wrap(np.stack([psi + half, psi - half], axis=-1))
    return np.where(ok[..., None], roots, np.nan)


def tangent_points(k: ArrayLike, c: ArrayLike, s: ArrayLike) -> NDArray[np.float64]:
    """The extremum of ``k + c cos φ + s sin φ`` where it (nearly) touches 0.

    Near a double root (``|k| ≈ √(c² + s²)``) the two roots ``ψ ± acos(x)`` are exact only to
    ``~√eps``, but their midpoint ``ψ`` (or ``ψ + π``) is exact: where a joint's range only just
    touches a limit, the feasible set can be that one point. It is returned twice (a double
    root), shape (…, 2); NaN unless ``||k| / √(c² + s²) − 1| ≤`` :data:`TANGENT_TOLERANCE`.
    """
    k_, c_, s_ = (np.asarray(x, dtype=np.float64) for x in (k, c, s))
    amp = np.sqrt(c_ * c_ + s_ * s_)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = -k_ / amp
    near = (amp > 1e-14) & (np.abs(np.abs(x) - 1.0) <= TANGENT_TOLERANCE)
    psi = wrap(np.arctan2(s_, c_) + np.where(x < 0, math.pi, 0.0))
    point = np.where(near, psi, np.nan)[..., None]
    return np.concatenate([point, point], axis=-1)  # a double root: listed twice


def joint_roots(
    geom: SRSGeometry, fr: SwivelFrames, elbows: NDArray[np.bool_] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Breakpoint roots [rad] of the shoulder's and of the wrist's equations, unsorted.

    Args:
        geom: the geometry.
        fr: the frames (E elbow branches).
        elbows: which elbow branches' roots to keep, shape (N, E) (default: all).

    Returns:
        ``(shoulder, wrist)``, shapes (N, K_s) and (N, K_w), NaN where a root does not exist.
    """
    forms = affine_forms(geom, fr)
    n = fr.distance.shape[0]
    out = []
    for joint, ax in (("shoulder", geom.shoulder), ("wrist", geom.wrist)):
        vec_c, const_c, vec_a, const_a = equations(geom, ax)
        roots = [np.empty((n, 0))]
        for form, vec, const in ((forms[f"{joint}_c"], vec_c, const_c),
                                 (forms[f"{joint}_a"], vec_a, const_a)):  # fmt: skip
            if vec.shape[1]:
                coefficients = _coefficients(form, vec, const)  # each (N, E, m)
                for found in (trig_roots(*coefficients), tangent_points(*coefficients)):
                    if elbows is not None:
                        found = np.where(elbows[:, :, None, None], found, np.nan)
                    roots.append(found.reshape(n, -1))
        out.append(np.concatenate(roots, axis=1))
    return out[0], out[1]


def sorted_breaks(roots: NDArray[np.float64]) -> NDArray[np.float64]:
    """Roots (N, K) sorted between −π and π, NaN-padded, all-NaN columns dropped."""
    ends = np.broadcast_to(np.array([-math.pi, math.pi]), (roots.shape[0], 2))
    out = np.sort(np.concatenate([ends, roots], axis=1), axis=1)
    keep = ~np.isnan(out).all(axis=0)
    return np.asarray(out[:, keep])


def breakpoints(geom: SRSGeometry, fr: SwivelFrames) -> NDArray[np.float64]:
    """Sorted swivel breakpoints [rad] per target, from −π to π, NaN-padded, shape (N, K)."""
    return sorted_breaks(np.concatenate(joint_roots(geom, fr), axis=1))


def _rotate(axis: NDArray[np.float64], t: NDArray[np.float64], v: NDArray[np.float64]) -> Any:
    c, s = np.cos(t)[:, None], np.sin(t)[:, None]
    return c * v + s * cross(axis, v) + (1 - c) * dot(v, axis)[:, None] * axis


def swivel_of(arm: Arm, q: ArrayLike) -> float | NDArray[np.float64]:
    """Swivel angle [rad] in ``[−π, π]`` of configurations (its zero: see this module).

    Args:
        arm: an S-R-S arm.
        q: joint angles [rad], shape (7,) or (N, 7).

    Returns:
        A float for one configuration, else shape (N,).
    """
    arr, single = arm.check_q(q)
    geom = srs_geometry(arm)
    floc = local_frame(geom, arr[:, 3])
    base, along, across = geom.elbow_split
    x4 = base + np.cos(arr[:, 3:4]) * along + np.sin(arr[:, 3:4]) * across
    e = floc[..., 1]
    for j in (2, 1, 0):
        x4 = _rotate(geom.axes[j], arr[:, j], x4)
        e = _rotate(geom.axes[j], arr[:, j], e)
    _, r_perp, k = world_frame(geom, x4)
    phi = np.arctan2(dot(k, e), dot(r_perp, e))
    return float(phi[0]) if single else phi
