"""Numeric conventions shared by every stage: the full turn, wrapping, arrays, common points.

The least-squares common point of lines finds a shoulder or wrist centre from its joint axes.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * math.pi
"""One full turn [rad]."""

_Array = TypeVar("_Array", bound=np.ndarray[Any, Any])


def wrap(phi: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles [rad] into ``[−π, π]``."""
    return np.asarray((np.asarray(phi, dtype=np.float64) + math.pi) % TWO_PI - math.pi)


def readonly(arr: _Array) -> _Array:
    """Mark ``arr`` read-only and return it (stored arrays are never written to)."""
    arr.setflags(write=False)
    return arr


def freeze_arrays(obj: Any) -> None:
    """Mark every array field of dataclass instance ``obj`` read-only (for ``__post_init__``)."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)


def common_point(
    points: NDArray[np.float64], directions: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float]:
    """Least-squares point of lines (a point and a unit direction each) and its largest miss.

    Args:
        points: a point on each line [m], shape (K, 3).
        directions: unit directions, shape (K, 3).

    Returns:
        ``(point, miss)``: the point [m], shape (3,), minimising the summed squared distances
        to the lines (the minimum-norm one when the lines are parallel), and its largest
        distance to a line [m].
    """
    proj = np.eye(3)[None] - directions[:, :, None] * directions[:, None, :]
    rhs = np.einsum("kij,kj->i", proj, points)
    point = np.asarray(np.linalg.lstsq(proj.sum(axis=0), rhs, rcond=None)[0], dtype=np.float64)
    miss = np.linalg.norm(np.einsum("kij,kj->ki", proj, point - points), axis=1)
    return point, float(miss.max())
