"""Joint limits as the closed form checks them: wrapped angles, slacks, and moving ``q`` into them.

A joint whose limits hold the whole circle counts as unbounded (:func:`covers_circle`); other
angles are checked on their representative above ``lower`` (:func:`wrap_joint`,
:func:`within`). A returned configuration is moved into the limits exactly
(:func:`nearest_in_limits`), and a near-singular spherical joint's first and last angles are
moved along its null direction into them when that costs almost no rotation (:func:`fit_split`).
The kernels (:mod:`arm_ik.analytic.kernels`) repeat these for one angle at a time, and are
tested equal to them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic.geometry import SRSGeometry
from arm_ik.model import LIMIT_TOLERANCE
from arm_ik.numeric import TWO_PI, wrap

POINT_TOLERANCE = 1e-8
"""Slack [rad] on the joint limits at a breakpoint. A breakpoint is a root, and near a double
root or a singular joint it is exact only to ~1e-9 rad, so a joint whose range only touches a
limit there may miss it by that much; the returned ``q`` is moved into the limits exactly
(:func:`nearest_in_limits`), at most this far. Gaps use ``LIMIT_TOLERANCE``."""
SPLIT_BUDGET = 1e-12
"""Largest rotation error [rad] :func:`fit_split` may spend to bring a near-singular spherical
joint's first and last angles into their limits (see there)."""


def covers_circle(geom: SRSGeometry, j: int) -> bool:
    """Whether joint ``j``'s limits (± tolerance) hold all of ``[−π, π]``."""
    return bool(
        geom.lower[j] - LIMIT_TOLERANCE <= -math.pi and geom.upper[j] + LIMIT_TOLERANCE >= math.pi
    )


def wrap_joint(geom: SRSGeometry, t: NDArray[np.float64], j: int, atan2: bool) -> Any:
    """The representative of angles ``t`` [rad] that joint ``j``'s limits are checked on.

    ``t`` wrapped into ``[−π, π]`` (atan2 output kept as is) when the limits hold that whole
    range, else its representative in ``[lower − tol, lower − tol + 2π)`` (``tol`` =
    :data:`POINT_TOLERANCE`, the largest slack any check uses; see :func:`within`).
    """
    if covers_circle(geom, j):
        return t if atan2 else wrap(t)
    low = geom.lower[j] - POINT_TOLERANCE
    return t - TWO_PI * np.floor((t - low) * (1.0 / TWO_PI))


def within(geom: SRSGeometry, t: Any, j: int, tolerance: float) -> Any:
    """Whether :func:`wrap_joint` angles ``t`` of joint ``j`` lie within its limits ± tolerance."""
    if tolerance >= POINT_TOLERANCE:
        return t <= geom.upper[j] + tolerance  # the window starts at lower − tolerance
    return (t >= geom.lower[j] - tolerance) & (t <= geom.upper[j] + tolerance)


def nearest_in_limits(geom: SRSGeometry, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``q`` (…, 7) moved into the joint limits; the identity for a ``q`` within them.

    An angle outside its range is replaced by its representative (mod 2π) nearest to the range,
    clipped into ``[lower, upper]``.
    """
    out = np.array(q, dtype=np.float64)
    for j in range(7):
        t = wrap_joint(geom, out[..., j], j, False)
        if not covers_circle(geom, j):
            below = t - TWO_PI  # the representative under the range
            t = np.where(geom.lower[j] - below < t - geom.upper[j], below, t)
        t = np.clip(t, geom.lower[j], geom.upper[j])
        inside = (out[..., j] >= geom.lower[j]) & (out[..., j] <= geom.upper[j])
        out[..., j] = np.where(inside, out[..., j], t)
    return out


def _shifts(t: Any, lo: float, hi: float) -> list[tuple[Any, Any]]:
    """Intervals of ``λ`` with ``t + λ`` in ``[lo, hi]`` modulo 2π, for ``|λ|`` up to ~2π."""
    return [(lo - t + k * TWO_PI, hi - t + k * TWO_PI) for k in (-1, 0, 1)]


def fit_split(
    geom: SRSGeometry,
    first: int,
    t1: Any,
    t3: Any,
    kappa: Any,
    sigma: Any,
    tolerance: float = LIMIT_TOLERANCE,
) -> tuple[Any, Any]:
    """Move a near-singular spherical joint's ``(t1, t3)`` along its null direction into limits.

    Near the singularity (first and last axes aligned, ``kappa = |a × R c|`` small) only
    ``t1 + σ t3`` is well determined: ``(t1 + λ, t3 − σλ)`` changes the rotation by
    ``≈ |λ| kappa`` only, while rounding moves ``t1`` and ``t3`` by ``~eps / kappa``. Where a
    branch misses the limits of joint ``first`` or ``first + 2``, the shift ``λ`` of least size
    that brings both into ``[lower, upper]`` is applied when it costs at most
    :data:`SPLIT_BUDGET` of rotation. At the singularity itself this picks the split within the
    limits.

    Args:
        geom: the geometry.
        first: 0-based index of the joint's first angle (0 or 4).
        t1: wrapped first angles [rad], (…, 2).
        t3: wrapped last angles [rad], (…, 2).
        kappa: ``|a × R c|``, broadcastable to them.
        sigma: ``±1`` (last axis along ``+a`` or ``−a``), broadcastable to them.
        tolerance: slack [rad] of the limits a branch already meets.

    Returns:
        ``(t1, t3)``, shifted where that fits the limits within the budget.
    """
    last = first + 2
    b1, b3 = bool(geom.bounded[first]), bool(geom.bounded[last])
    if not (b1 or b3):
        return t1, t3
    bad = np.zeros(np.shape(t1), dtype=bool)
    if b1:
        bad |= ~within(geom, t1, first, tolerance)
    if b3:
        bad |= ~within(geom, t3, last, tolerance)
    if not bad.any():
        return t1, t3
    inf = np.full(np.shape(t1), np.inf)
    a_list = _shifts(t1, geom.lower[first], geom.upper[first]) if b1 else [(-inf, inf)]
    b_list = [(-inf, inf)]
    if b3:  # t3 − σλ in [lo, hi] (mod 2π): σλ in [t3 − hi, t3 − lo]
        raw = [(-hi, -lo) for lo, hi in _shifts(t3, geom.lower[last], geom.upper[last])]
        b_list = [(np.where(sigma > 0, lo, -hi), np.where(sigma > 0, hi, -lo)) for lo, hi in raw]
    best = inf.copy()
    for a_lo, a_hi in a_list:
        for c_lo, c_hi in b_list:
            lo, hi = np.maximum(a_lo, c_lo), np.minimum(a_hi, c_hi)
            lam = np.where(lo <= hi, np.clip(0.0, lo, hi), np.inf)
            best = np.where(np.abs(lam) < np.abs(best), lam, best)
    finite = np.isfinite(best)
    use = bad & finite & (np.abs(np.where(finite, best, 0.0)) * kappa <= SPLIT_BUDGET)
    lam = np.where(use, best, 0.0)
    t1 = wrap_joint(geom, t1 + lam, first, True)
    t3 = wrap_joint(geom, t3 - sigma * lam, last, True)
    return t1, t3
