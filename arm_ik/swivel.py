r"""The swivel angle: its parameterisation, and feasible swivel sets as unions of intervals.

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.model import LIMIT_TOLERANCE
from arm_ik.srs import EulerAxes, SRSGeometry, _rot

REACH_TOLERANCE = 1e-12
"""Slack [m] on the shoulder–wrist distance before a target is too far or too close."""
MIN_INTERVAL = 1e-12
"""Feasible intervals shorter than this [rad] are not reported (isolated points)."""
TWO_PI = 2.0 * math.pi


def wrap(phi: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles [rad] into ``[−π, π]``."""
    return np.asarray((np.asarray(phi, dtype=np.float64) + math.pi) % TWO_PI - math.pi)


def _dot(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(x[..., 0] * y[..., 0] + x[..., 1] * y[..., 1] + x[..., 2] * y[..., 2])


def _cross(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.stack([x[..., 1] * y[..., 2] - x[..., 2] * y[..., 1],
                     x[..., 2] * y[..., 0] - x[..., 0] * y[..., 2],
                     x[..., 0] * y[..., 1] - x[..., 1] * y[..., 0]], axis=-1)  # fmt: skip


def _normalize(v: NDArray[np.float64], fallback: NDArray[np.float64]) -> NDArray[np.float64]:
    norm = np.sqrt(_dot(v, v))
    small = norm < 1e-12
    return np.where(small[..., None], fallback, v / np.where(small, 1.0, norm)[..., None])


def _perp(v: NDArray[np.float64], unit: NDArray[np.float64]) -> NDArray[np.float64]:
    return v - _dot(v, unit)[..., None] * unit


@dataclass(frozen=True)
class SwivelFrames:
    """Per-target quantities of the swivel parameterisation (N targets, 2 elbow branches).

    Attributes:
        distance: shoulder–wrist distance [m], shape (N,).
        q4: elbow angles [rad] of the two elbow branches, shape (N, 2).
        elbow_exists: whether each elbow branch exists (ignoring limits), shape (N, 2).
        w_hat, r_perp, k: the world frame ``F_w(0)`` columns, shape (N, 3) each.
        frame_local: ``F_loc`` per elbow branch, shape (N, 2, 3, 3).
        wrist_map: ``G = Rot(ω_4, −q_4) F_loc``, shape (N, 2, 3, 3).
        rotation: target rotations ``R_t``, shape (N, 3, 3).
    """

    distance: NDArray[np.float64]
    q4: NDArray[np.float64]
    elbow_exists: NDArray[np.bool_]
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
    w_hat = _normalize(w, geom.reference_fallback)
    r_perp = _perp(np.broadcast_to(geom.reference, w.shape), w_hat)
    near = _dot(r_perp, r_perp) < 1e-12
    if near.any():
        alt = _perp(np.broadcast_to(geom.reference_fallback, w.shape), w_hat)
        r_perp = np.where(near[..., None], alt, r_perp)
    r_perp = _normalize(r_perp, geom.reference)
    r_perp = _normalize(_perp(r_perp, w_hat), geom.reference)  # twice: exactly ⊥ ŵ
    return w_hat, r_perp, _cross(w_hat, r_perp)


def local_frame(geom: SRSGeometry, q4: NDArray[np.float64]) -> NDArray[np.float64]:
    """``F_loc(q_4)`` with columns ``x̂_4, ê, x̂_4 × ê``, shape (…, 3, 3)."""
    base, perp, cross = geom.elbow_split
    c, s = np.cos(q4)[..., None], np.sin(q4)[..., None]
    x4 = base + c * perp + s * cross
    x_hat = _normalize(x4, geom.reference)
    e = _perp(np.broadcast_to(geom.elbow_cross, x_hat.shape), x_hat)
    straight = _dot(e, e) < 1e-18  # elbow point on the shoulder–wrist line
    if straight.any():
        alt = _perp(np.broadcast_to(geom.elbow_axis, x_hat.shape), x_hat)
        e = np.where(straight[..., None], alt, e)
    e = _normalize(e, geom.reference)
    e = _normalize(_perp(e, x_hat), geom.reference)  # twice: exactly ⊥ x̂_4 near straight
    return np.stack([x_hat, e, _cross(x_hat, e)], axis=-1)


def swivel_frames(geom: SRSGeometry, poses: NDArray[np.float64]) -> SwivelFrames:
    """Everything about N validated targets (N, 4, 4) that does not depend on the swivel."""
    rot, pos = poses[:, :3, :3], poses[:, :3, 3]
    w = rot @ geom.wrist_center_in_tip + pos - geom.shoulder_center
    dist = np.sqrt(_dot(w, w))
    a_sq, rho4, gamma4 = geom.reach_sq
    d_sq = dist * dist
    h_far = np.maximum(a_sq + rho4 - d_sq, 0.0)
    h_close = np.maximum(d_sq - (a_sq - rho4), 0.0)
    delta = np.arctan2(2.0 * np.sqrt(h_far * h_close), h_close - h_far)
    q4 = gamma4 + np.stack([delta, -delta], axis=1)
    exists = (dist <= math.sqrt(a_sq + rho4) + REACH_TOLERANCE) & (
        dist >= math.sqrt(max(a_sq - rho4, 0.0)) - REACH_TOLERANCE)  # fmt: skip
    w_hat, r_perp, k = world_frame(geom, w)
    floc = local_frame(geom, q4)
    axis = geom.elbow_axis
    c, s = np.cos(q4)[..., None, None], np.sin(q4)[..., None, None]
    par = axis[:, None] * np.einsum("i,...ij->...j", axis, floc)[..., None, :]
    axf = np.swapaxes(_cross(axis, np.swapaxes(floc, -1, -2)), -1, -2)
    wrist_map = par + c * (floc - par) - s * axf
    return SwivelFrames(
        distance=dist, q4=q4, elbow_exists=np.repeat(exists[:, None], 2, axis=1),
        w_hat=w_hat, r_perp=r_perp, k=k, frame_local=floc, wrist_map=wrist_map,
        rotation=np.asarray(rot),
    )  # fmt: skip


def select_elbows(geom: SRSGeometry, fr: SwivelFrames) -> tuple[SwivelFrames, NDArray[np.int64]]:
    """Keep only the elbow branch within the elbow limits when no target has both.

    Returns:
        The frames with an elbow axis of size 1 or 2, and the original elbow index of each
        kept branch, shape (N, 1) or (N, 2).
    """
    n = fr.q4.shape[0]
    ok = fr.elbow_exists.copy()
    if geom.bounded[3]:
        low = geom.lower[3] - LIMIT_TOLERANCE
        q4 = fr.q4 - TWO_PI * np.floor((fr.q4 - low) / TWO_PI)
        ok &= q4 <= geom.upper[3] + LIMIT_TOLERANCE
    if ok.all(axis=1).any():
        return fr, np.repeat(np.arange(2)[None], n, axis=0)
    idx = np.argmax(ok, axis=1)[:, None]
    rows = np.arange(n)[:, None]
    return SwivelFrames(
        distance=fr.distance, q4=fr.q4[rows, idx], elbow_exists=fr.elbow_exists[rows, idx],
        w_hat=fr.w_hat, r_perp=fr.r_perp, k=fr.k, frame_local=fr.frame_local[rows, idx],
        wrist_map=fr.wrist_map[rows, idx], rotation=fr.rotation,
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


def _equations(geom: SRSGeometry, ax: EulerAxes) -> tuple:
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
            on_c.append((_rot(ax.a, limit[first]) @ ax.b, float(ax.b @ ax.c)))
        if geom.bounded[last]:
            on_a.append((_rot(ax.c, -limit[last]) @ ax.b, float(ax.a @ ax.b)))
    vec_c = np.array([v for v, _ in on_c]).T.reshape(3, -1)
    vec_a = np.array([v for v, _ in on_a]).T.reshape(3, -1)
    return vec_c, np.array([c for _, c in on_c]), vec_a, np.array([c for _, c in on_a])


def _coefficients(forms: tuple, vec: NDArray[np.float64], const: NDArray[np.float64]) -> tuple:
    return forms[0] @ vec - const, forms[1] @ vec, forms[2] @ vec


def trig_roots(k: ArrayLike, c: ArrayLike, s: ArrayLike) -> NDArray[np.float64]:
    """Roots in ``[−π, π]`` of ``k + c cos φ + s sin φ = 0``, shape (…, 2), NaN where none."""
    k_, c_, s_ = (np.asarray(x, dtype=np.float64) for x in (k, c, s))
    amp = np.hypot(c_, s_)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = -k_ / amp
    ok = (amp > 1e-14) & (np.abs(x) <= 1.0 + 1e-12)
    half = np.arccos(np.clip(np.where(ok, x, 0.0), -1.0, 1.0))
    psi = np.arctan2(s_, c_)
    roots = wrap(np.stack([psi + half, psi - half], axis=-1))
    return np.where(ok[..., None], roots, np.nan)


def breakpoints(geom: SRSGeometry, fr: SwivelFrames) -> NDArray[np.float64]:
    """Sorted swivel breakpoints [rad] per target, from −π to π, NaN-padded, shape (N, K)."""
    forms = affine_forms(geom, fr)
    n = fr.distance.shape[0]
    roots = [np.repeat(np.array([[-math.pi, math.pi]]), n, axis=0)]
    for joint, ax in (("shoulder", geom.shoulder), ("wrist", geom.wrist)):
        vec_c, const_c, vec_a, const_a = _equations(geom, ax)
        for form, vec, const in ((forms[f"{joint}_c"], vec_c, const_c),
                                 (forms[f"{joint}_a"], vec_a, const_a)):  # fmt: skip
            if vec.shape[1]:
                roots.append(trig_roots(*_coefficients(form, vec, const)).reshape(n, -1))
    out = np.sort(np.concatenate(roots, axis=1), axis=1)
    keep = ~np.isnan(out).all(axis=0)
    return np.asarray(out[:, keep])


# --------------------------------------------------------------------------- interval sets


@dataclass(frozen=True)
class SwivelSet:
    """A union of closed swivel intervals [rad], sorted, disjoint, within ``[−π, π]``.

    An interval that crosses ±π is stored as two pieces, ``[b, π]`` and ``[−π, a]``.

    Attributes:
        intervals: ``(start, end)`` rows [rad], shape (K, 2); K = 0 when nothing is feasible.
    """

    intervals: NDArray[np.float64]

    def __post_init__(self) -> None:
        arr = np.array(self.intervals, dtype=np.float64).reshape(-1, 2)
        if not np.isfinite(arr).all() or (arr[:, 1] < arr[:, 0]).any():
            raise ValueError("intervals must be finite (start, end) rows with start <= end")
        if (arr < -math.pi - 1e-9).any() or (arr > math.pi + 1e-9).any():
            raise ValueError("intervals must lie within [-pi, pi]")
        if (np.diff(arr.ravel()) < 0).any():
            raise ValueError("intervals must be sorted and disjoint")
        arr.setflags(write=False)
        object.__setattr__(self, "intervals", arr)

    @classmethod
    def from_gaps(cls, breaks: NDArray[np.float64], flags: NDArray[np.bool_]) -> SwivelSet:
        """Merge the feasible gaps between sorted breakpoints (K,) with flags (K − 1,)."""
        rows: list[list[float]] = []
        for lo, hi, ok in zip(breaks[:-1], breaks[1:], flags, strict=True):
            if not ok or not hi - lo > 0:
                continue
            if rows and lo - rows[-1][1] <= MIN_INTERVAL:
                rows[-1][1] = float(hi)
            else:
                rows.append([float(lo), float(hi)])
        kept = [r for r in rows if r[1] - r[0] >= MIN_INTERVAL]
        return cls(np.array(kept, dtype=np.float64).reshape(-1, 2))

    def __len__(self) -> int:
        return int(self.intervals.shape[0])

    @property
    def is_empty(self) -> bool:
        """Whether no swivel angle is feasible."""
        return len(self) == 0

    @property
    def total_length(self) -> float:
        """Total length [rad] of the feasible set."""
        return float(np.sum(self.intervals[:, 1] - self.intervals[:, 0]))

    def contains(self, phi: ArrayLike, tolerance: float = 1e-9) -> bool | NDArray[np.bool_]:
        """Whether swivel angles ``phi`` [rad] (wrapped first) lie in the set (± tolerance)."""
        p = wrap(phi)
        lo, hi = self.intervals[:, 0] - tolerance, self.intervals[:, 1] + tolerance
        inside = np.zeros(p.shape, dtype=bool)
        for shift in (0.0, TWO_PI, -TWO_PI):
            q = (p + shift)[..., None]
            inside |= ((q >= lo) & (q <= hi)).any(axis=-1)
        return bool(inside) if inside.ndim == 0 else inside

    def widest(self) -> tuple[float, float] | None:
        """The widest interval ``(start, end)`` [rad], joining pieces across ±π.

        Returns:
            ``None`` for an empty set; ``end`` may exceed π for an interval crossing ±π.
        """
        if self.is_empty:
            return None
        rows = [(float(r[0]), float(r[1])) for r in self.intervals]
        if len(rows) > 1 and rows[0][0] <= -math.pi + MIN_INTERVAL and (
            rows[-1][1] >= math.pi - MIN_INTERVAL):  # fmt: skip
            rows = [(rows[-1][0], rows[0][1] + TWO_PI), *rows[1:-1]]
        return max(rows, key=lambda r: r[1] - r[0])

    def center(self) -> float | None:
        """Middle [rad] of :meth:`widest`, wrapped into ``[−π, π]`` (``0`` for the full circle)."""
        best = self.widest()
        if best is None:
            return None
        if best[1] - best[0] >= TWO_PI - MIN_INTERVAL:
            return 0.0
        return float(wrap(0.5 * (best[0] + best[1])))


def widest_centers(
    breaks: NDArray[np.float64], flags: NDArray[np.bool_]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Vectorised :meth:`SwivelSet.center`: ``(center, width)`` [rad] per row, shape (N,).

    Args:
        breaks: sorted breakpoints from −π to π, NaN-padded, shape (N, K).
        flags: feasibility of each gap, shape (N, K − 1).
    """
    width = np.nan_to_num(np.diff(breaks, axis=1), nan=0.0)
    feasible = flags & (width > 0)
    joined = feasible | (width < MIN_INTERVAL)
    w2 = np.concatenate([width, width], axis=1)
    f2 = np.concatenate([joined, joined], axis=1)
    total = np.cumsum(w2, axis=1)
    reset = np.maximum.accumulate(np.where(f2, 0.0, total), axis=1)
    run = np.where(f2, total - reset, 0.0)
    best = np.argmax(run, axis=1)
    rows = np.arange(breaks.shape[0])
    size = np.minimum(run[rows, best], TWO_PI)
    starts = np.concatenate([breaks[:, :-1], breaks[:, :-1] + TWO_PI], axis=1)
    end = starts[rows, best] + w2[rows, best]
    centre = np.where(size >= TWO_PI - MIN_INTERVAL, 0.0, wrap(end - 0.5 * size))
    return np.asarray(np.nan_to_num(centre)), np.where(feasible.any(axis=1), size, 0.0)


NUDGE = 1e-7
"""How far [rad] inside a feasible interval a clamped swivel is placed."""


def nearest_feasible(
    breaks: NDArray[np.float64], flags: NDArray[np.bool_], phi: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The feasible swivel closest to ``phi`` (circular distance) and its gap's midpoint.

    Args:
        breaks: sorted breakpoints, shape (N, K).
        flags: gap feasibility, shape (N, K − 1).
        phi: wanted swivel angles [rad], shape (N,).

    Returns:
        ``(point, midpoint)`` [rad], shape (N,) each; ``phi`` itself when feasible, else the
        nearest end of a feasible gap moved :data:`NUDGE` inside.
    """
    lo, hi = breaks[:, :-1], breaks[:, 1:]
    width = np.nan_to_num(hi - lo, nan=0.0)
    ok = flags & (width > 0)
    p = wrap(phi)[:, None]
    inside = ok & (lo <= p) & (p <= hi)
    d_lo, d_hi = np.abs(wrap(p - lo)), np.abs(wrap(p - hi))
    dist = np.where(inside, 0.0, np.minimum(d_lo, d_hi))
    dist = np.where(ok, np.nan_to_num(dist, nan=np.inf), np.inf)
    j = np.argmin(dist, axis=1)
    rows = np.arange(breaks.shape[0])
    nudge = np.minimum(NUDGE, 0.5 * width[rows, j])
    lo_j, hi_j = lo[rows, j], hi[rows, j]
    point = np.where(d_lo[rows, j] <= d_hi[rows, j], lo_j + nudge, hi_j - nudge)
    point = np.where(inside[rows, j], p[:, 0], point)
    return np.nan_to_num(point), np.nan_to_num(0.5 * (lo_j + hi_j))
