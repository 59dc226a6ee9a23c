r"""The free split of a singular spherical joint: exact configurations the closed form skips.

Where a spherical joint ``Rot(a, t1) Rot(b, t2) Rot(c, t3)`` has its first and last axes aligned
(``Rot(b, t2) c = σ a``), ``Rot(b, t2) Rot(c, t3) = Rot(a, σ t3) Rot(b, t2)``: only ``t1 + σ t3``
reaches the hand, and ``(t1 + λ, t3 − σλ)`` is the same configuration of the hand for every λ.
At ``κ = |a × Rot(b, t2) c|`` from alignment the shift moves the hand by about ``|λ| κ``. The
closed form returns one split of that continuum (its default, or atan2 of values at the rounding
level), so along a hand path that keeps a joint exactly aligned — the paper arm's wrist held
straight (``q6 = 0``), a human arm's shoulder held at its gimbal lock (``q2 = π/2``) — the
configurations it returns jump from frame to frame while a continuous exact path exists. The
tracker adds, at such frames, each sample's configuration with its split moved towards each
predecessor state (:func:`towards`); the refinement keeps those frames' configurations
(:func:`held`) and then solves their splits for least motion (:func:`smooth`).

The shift is bounded by the exact solver's own budget
(:data:`arm_ik.analytic.limits.SPLIT_BUDGET`: at most 1e-12 rad of rotation per joint, which is
what :func:`arm_ik.analytic.limits.fit_split` spends to bring a split into the limits), so every
such configuration reaches its frame within 1e-12 rad per shifted joint, and by the joint
limits.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic import srs_geometry
from arm_ik.analytic.limits import SPLIT_BUDGET, wrap_joint
from arm_ik.model import Arm
from arm_ik.numeric import TWO_PI, wrap
from arm_ik.trajectory.banded import bounded_step
from arm_ik.trajectory.candidates import alignment

FREE_KAPPA = 1e-10
"""Distance ``κ = |a × R c|`` from alignment below which a joint's split is free: a shift of up
to ``SPLIT_BUDGET / κ`` (at least 0.01 rad) moves the hand by at most ``SPLIT_BUDGET``. No valid
sample of the 3,000 random smooth benchmark-type paths (seeds 0–999 per arm) comes this close
(``docs/trajectories.md``): only exactly aligned joints do, and those paths' routes are those
of the tracker without this module."""
HELD_GAP = 1e-9
"""A frame whose configuration differs from the closed form at its swivel by more than this
[rad] (L∞) at a free joint is held by the refinement (:func:`held`)."""


def freedom(arm: Arm, q: NDArray[np.float64]) -> tuple[tuple[NDArray[np.float64], ...], ...]:
    """Per spherical joint of configurations ``q`` (..., 7): ``(κ, σ)``.

    ``κ = |a × Rot(b, t2) c|`` (to round-off: a cross product, not ``√(1 − cos²)``) and
    ``σ = ±1``, the sign of ``a · Rot(b, t2) c``, with the home axes ``a, b, c`` of joints 1–3
    (shoulder) and 5–7 (wrist).
    """
    axes = srs_geometry(arm).axes
    out = []
    for i, j, k in ((0, 1, 2), (4, 5, 6)):
        a, b, c = axes[i], axes[j], axes[k]
        cos, sin = np.cos(q[..., j])[..., None], np.sin(q[..., j])[..., None]
        v = c * cos + np.cross(b, c) * sin + b * float(b @ c) * (1.0 - cos)  # Rot(b, t2) c
        kappa = np.linalg.norm(np.cross(a, v), axis=-1)
        out.append((np.asarray(kappa), np.where(v @ a >= 0.0, 1.0, -1.0)))
    return out[0], out[1]


def free(arm: Arm, q: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which configurations (..., 7) have a joint within :data:`FREE_KAPPA` of alignment.

    :func:`freedom` runs only on those whose ``|a · R c|`` (a few products,
    :func:`~arm_ik.trajectory.candidates.alignment`) is within 1e-9 of 1: ``κ ≤ 1e-10`` means
    ``1 − |a · R c| ≤ κ²``.
    """
    fs, fw = alignment(arm, q)
    near = np.asarray((np.abs(fs) > 1.0 - 1e-9) | (np.abs(fw) > 1.0 - 1e-9))
    out = np.zeros(near.shape, dtype=bool)
    if near.any():
        (ks, _), (kw, _) = freedom(arm, q[near])
        out[near] = (ks <= FREE_KAPPA) | (kw <= FREE_KAPPA)
    return out


def _shift_intervals(
    t: NDArray[np.float64], lo: float, hi: float, sign: NDArray[np.float64] | float
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Intervals of ``λ`` with ``t + sign·λ`` in ``[lo, hi]`` modulo 2π (``|λ|`` up to ~2π)."""
    out = []
    for k in (-1, 0, 1):
        a, b = lo - t + k * TWO_PI, hi - t + k * TWO_PI  # sign·λ in [a, b]
        out.append((np.where(np.greater(sign, 0), a, -b), np.where(np.greater(sign, 0), b, -a)))
    return out


def towards(
    arm: Arm, q: NDArray[np.float64], ref: NDArray[np.float64], offsets: tuple[float, ...] = (0.0,)
) -> NDArray[np.float64]:
    """``q`` (N, 7) with each free joint's split moved towards ``ref`` (N, 7), per offset.

    For a joint with ``κ ≤`` :data:`FREE_KAPPA`, the shift ``λ`` that makes the larger of its
    first and last angles' differences to ``ref`` (each wrapped into [−π, π]) least,
    ``λ* = (d1 − σ d3)/2``, plus each of ``offsets`` [rad], or the feasible one nearest that:
    ``|λ| κ ≤ SPLIT_BUDGET`` and both angles within their limits. Every other joint, and a
    joint no feasible shift exists for, is left as it is. The angles are returned in the
    closed form's representation (:func:`arm_ik.analytic.limits.wrap_joint`). Shape
    (len(offsets), N, 7).
    """
    geom = srs_geometry(arm)
    out = np.repeat(np.asarray(q, dtype=np.float64)[None], len(offsets), axis=0)
    for first, (kappa, sigma) in zip((0, 4), freedom(arm, q), strict=True):
        last = first + 2
        move = kappa <= FREE_KAPPA
        if not move.any():
            continue
        t1, t3 = q[:, first], q[:, last]
        centre = 0.5 * (wrap(ref[:, first] - t1) - sigma * wrap(ref[:, last] - t3))
        budget = SPLIT_BUDGET / np.maximum(kappa, 1e-300)
        inf = np.full(t1.shape, math.inf)
        first_ok = (_shift_intervals(t1, geom.lower[first], geom.upper[first], 1.0)
                    if geom.bounded[first] else [(-inf, inf)])  # fmt: skip
        last_ok = (_shift_intervals(t3, geom.lower[last], geom.upper[last], -sigma)
                   if geom.bounded[last] else [(-inf, inf)])  # fmt: skip
        boxes = [(np.maximum(np.maximum(a_lo, c_lo), -budget),
                  np.minimum(np.minimum(a_hi, c_hi), budget))
                 for a_lo, a_hi in first_ok for c_lo, c_hi in last_ok]  # fmt: skip
        for k, offset in enumerate(offsets):
            want = centre + offset
            best = np.full(t1.shape, np.nan)
            for lo, hi in boxes:
                lam = np.where(lo <= hi, np.clip(want, lo, np.maximum(lo, hi)), np.nan)
                nearer = np.isfinite(lam) & ~(np.abs(best - want) <= np.abs(lam - want))
                best = np.where(nearer, lam, best)
            lam = np.where(move & np.isfinite(best), best, 0.0)
            shifted = lam != 0.0
            out[k, :, first] = np.where(shifted, wrap_joint(geom, t1 + lam, first, False), t1)
            out[k, :, last] = np.where(shifted, wrap_joint(geom, t3 - sigma * lam, last, False), t3)
    return out


def held(arm: Arm, q: NDArray[np.float64], closed: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which frames of a route ``q`` (n, 7) are split differently from the closed form there.

    ``closed`` (n, 7) is the closed form at each frame's swivel and branch (NaN where that
    branch does not exist). A frame is held where a joint is free and ``q`` differs from
    ``closed`` by more than :data:`HELD_GAP`: it is one of :func:`towards`'s configurations,
    which only the search's frame-to-frame choice gives (a refinement evaluating the closed
    form at that swivel would put the split back).
    """
    with np.errstate(invalid="ignore"):
        apart = ~(np.abs(q - closed).max(axis=1) <= HELD_GAP)
    return np.asarray(apart & free(arm, q))


def smooth(
    arm: Arm,
    q: NDArray[np.float64],
    rows: NDArray[np.intp],
    counted: NDArray[np.bool_],
    weights: NDArray[np.float64],
    q_prev: NDArray[np.float64] | None,
) -> NDArray[np.float64]:
    """The splits of frames ``rows`` of a route ``q`` (n, 7) that make its joint motion least.

    At each of those frames, each free joint's ``(t1 + λ_t, t3 − σ λ_t)``; the cost is the
    polish's, ``Σ |W^{1/2}(q_{t+1} − q_t)|²`` over the ``counted`` steps (n − 1,) plus the step
    from ``q_prev``, exactly quadratic in the ``λ_t``: one tridiagonal solve
    (:func:`~arm_ik.trajectory.banded.bounded_step`), each ``λ_t`` within the budget and the
    limits. The search's splits come in steps of its band (``λ*`` and ``λ* ±``
    :data:`~arm_ik.trajectory.search.SPREAD`); this makes them continuous. The other frames,
    and joints that are not free, stay as they are.
    """
    geom = srs_geometry(arm)
    n = q.shape[0]
    out = np.array(q, dtype=np.float64)
    for first, (kappa, sigma) in zip((0, 4), freedom(arm, q), strict=True):
        last = first + 2
        on = np.zeros(n, dtype=bool)
        on[rows] = True
        on &= kappa <= FREE_KAPPA
        if not on.any():
            continue
        u = np.zeros((n, 7))  # ∂q_t/∂λ_t
        u[on, first], u[on, last] = 1.0, -sigma[on]
        d = np.diff(out, axis=0) * counted[:, None]
        uw = u * weights
        diag = np.zeros(n)
        diag[1:] += (uw[1:] * u[1:]).sum(axis=1) * counted
        diag[:-1] += (uw[:-1] * u[:-1]).sum(axis=1) * counted
        grad = np.zeros(n)
        grad[1:] += (uw[1:] * d).sum(axis=1)
        grad[:-1] -= (uw[:-1] * d).sum(axis=1)
        if q_prev is not None:
            diag[0] += (uw[0] * u[0]).sum()
            grad[0] += (uw[0] * (out[0] - q_prev)).sum()
        off = -(uw[:-1] * u[1:]).sum(axis=1) * counted
        # Bounds: both angles within their limits (their range as returned, [−π, π] for a joint
        # that covers the circle), the shift within the budget.
        budget = SPLIT_BUDGET / np.maximum(kappa, 1e-300)
        lo1, hi1 = ((geom.lower[first], geom.upper[first]) if geom.bounded[first]
                    else (-math.pi, math.pi))  # fmt: skip
        lo3, hi3 = ((geom.lower[last], geom.upper[last]) if geom.bounded[last]
                    else (-math.pi, math.pi))  # fmt: skip
        t1, t3 = out[:, first], out[:, last]
        a, b = t3 - hi3, t3 - lo3  # σλ in [a, b]
        lo = np.maximum.reduce([lo1 - t1, np.where(sigma > 0, a, -b), -budget])
        hi = np.minimum.reduce([hi1 - t1, np.where(sigma > 0, b, -a), budget])
        ok = on & (lo <= 0.0) & (hi >= 0.0) & (diag > 0.0)
        lo, hi = np.where(ok, np.minimum(lo, 0.0), 0.0), np.where(ok, np.maximum(hi, 0.0), 0.0)
        band = np.zeros((2, n))
        band[1] = np.where(ok, diag, 1.0) + 1e-12
        band[0, 1:] = np.where(ok[:-1] & ok[1:], off, 0.0)
        try:
            lam = bounded_step(band, np.where(ok, grad, 0.0), lo, hi)
        except np.linalg.LinAlgError:
            continue
        out[:, first] = t1 + lam
        out[:, last] = t3 - sigma * lam
    return out
