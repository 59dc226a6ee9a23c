"""The polish's linear step: a tridiagonal system solved within per-frame bounds.

:func:`bounded_step` solves ``A x = −grad`` for a symmetric positive definite tridiagonal ``A``
(one unknown per frame, neighbours coupled) with each ``x_t`` inside ``[lo_t, hi_t]``: the
Newton step of :func:`arm_ik.trajectory.refine.polish` on the swivels and the least-squares
split of :func:`arm_ik.trajectory.splits.smooth`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

ACTIVE_ROUNDS = 4
"""Solves at most per call of :func:`bounded_step` (each fixes the frames that left their
bounds)."""


def bounded_step(
    band: NDArray[np.float64], grad: NDArray[np.float64], lo: NDArray[np.float64],
    hi: NDArray[np.float64],
) -> NDArray[np.float64]:  # fmt: skip
    """The step ``x`` in ``[lo, hi]`` solving ``A x = −grad`` (``A`` tridiagonal, SciPy's ``band``).

    A frame whose bounds are equal (pinned) is fixed; a frame whose solution leaves its bounds
    is fixed at the bound it crossed and the others are solved again (at most
    :data:`ACTIVE_ROUNDS` times), so the free frames' steps account for the fixed ones.
    Clipping the free solution instead makes every step of a path with a fixed frame wrong by
    that frame's coupling.
    """
    from scipy.linalg import solveh_banded  # SciPy only when tracking: import arm_ik stays light

    n = grad.size
    fixed = lo >= hi
    x_fixed = np.where(fixed, np.minimum(lo, hi), 0.0)
    x = x_fixed
    for _ in range(ACTIVE_ROUNDS):
        d, off, r = band[1].copy(), band[0, 1:].copy(), -grad
        r = r - np.concatenate([[0.0], np.where(fixed[:-1], off * x_fixed[:-1], 0.0)])
        r = r - np.concatenate([np.where(fixed[1:], off * x_fixed[1:], 0.0), [0.0]])
        off = np.where(fixed[:-1] | fixed[1:], 0.0, off)
        d, r = np.where(fixed, 1.0, d), np.where(fixed, x_fixed, r)
        if n == 1:  # a 1 × 1 system (SciPy's banded solver refuses an empty off-diagonal)
            if d[0] <= 0:
                raise np.linalg.LinAlgError("not positive definite")
            x = r / d
        else:
            x = solveh_banded(np.stack([np.concatenate([[0.0], off]), d]), r)
        out = ~fixed & ((x < lo) | (x > hi))
        if not out.any():
            return np.asarray(x)
        x_fixed = np.where(out, np.clip(x, lo, hi), x_fixed)
        fixed = fixed | out
    return np.asarray(np.clip(x, lo, hi))
