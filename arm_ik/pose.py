"""Poses: validation of target transforms and the pose errors every solver is judged by."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.dh import real_array
from arm_ik.exceptions import InvalidInputError, InvalidPoseError

ORTHONORMAL_TOLERANCE = 1e-6
"""Largest accepted ``|RᵀR − I|`` entry of a target rotation."""
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def as_poses(targets: ArrayLike, name: str = "targets") -> tuple[NDArray[np.float64], bool]:
    """Validate target poses and return them as a read-only ``(N, 4, 4)`` array.

    Args:
        targets: homogeneous transforms ``transform_target_to_root``, shape (4, 4) or (N, 4, 4).
        name: argument name used in error messages.

    Returns:
        ``(poses, single)``: the poses with a leading N axis and whether one pose was given.

    Raises:
        InvalidInputError: not real numbers (text, complex, booleans, ragged lists), wrong
            shape, NaN or inf.
        InvalidPoseError: a rotation that is not orthonormal with det +1, or a last row
            other than ``[0, 0, 0, 1]``; the message names the first bad index.
    """
    if type(targets) is np.ndarray and targets.shape == (4, 4) and targets.dtype == np.float64:
        # The one-pose call of a control loop: no conversion to check, the pose in floats.
        if _one_is_pose(targets.tolist()):
            one = targets.reshape(1, 4, 4).copy()
            one.setflags(write=False)
            return one, True
    expected = "shape (4, 4) or (N, 4, 4) with N >= 1"
    arr = np.array(real_array(targets, name, f"homogeneous transforms of {expected}"))
    single = arr.ndim == 2
    if single:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] != (4, 4) or arr.shape[0] == 0:
        raise InvalidInputError(name, expected, f"{arr.shape}")
    # One pose in Python floats (a numpy call costs ~1 µs, more than its arithmetic here); a
    # batch in one fused check. The slow diagnosis runs only on failure.
    if arr.shape[0] == 1 and _one_is_pose(arr[0].tolist()):
        arr.setflags(write=False)
        return arr, single
    gram, det = _gram_and_det(arr[:, :3, :3])
    good = (gram <= ORTHONORMAL_TOLERANCE) & (det > 0) & (arr[:, 3] == _LAST_ROW).all(axis=1)
    good &= np.isfinite(arr.reshape(-1, 16)).all(axis=1)  # the translations too
    if not good.all():
        _diagnose(arr, gram, det, name)
    arr.setflags(write=False)
    return arr, single


def _gram_and_det(
    rot: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``max |RᵀR − I|`` and ``det R`` of rotations (N, 3, 3), entry by entry over the poses.

    Written out on contiguous (N,) entries rather than as a batched matmul and a LAPACK
    determinant, which cost ~0.3 µs per pose; a NaN or inf gives a NaN (compared False),
    without warnings.
    """
    (a, b, e), (d, f, g), (h, k, l_) = np.ascontiguousarray(np.moveaxis(rot, 0, -1))
    cols = ((a, d, h), (b, f, k), (e, g, l_))
    with np.errstate(invalid="ignore", over="ignore"):
        gram = np.zeros(rot.shape[0])
        for i in range(3):
            for j in range(i, 3):
                (x0, x1, x2), (y0, y1, y2) = cols[i], cols[j]
                dot = x0 * y0 + x1 * y1 + x2 * y2
                np.maximum(gram, np.abs(dot - 1.0) if i == j else np.abs(dot), out=gram)
        det = a * (f * l_ - g * k) - b * (d * l_ - g * h) + e * (d * k - f * h)
    return gram, det


def _one_is_pose(m: list[list[float]]) -> bool:
    """The batch check of one pose (4 × 4 nested list), in Python floats.

    Finite, ``|RᵀR − I|`` within :data:`ORTHONORMAL_TOLERANCE`, det > 0, last row
    ``[0, 0, 0, 1]``.
    """
    # A NaN or inf makes the sum non-finite (a finite pose whose sum overflows takes the
    # batch check instead).
    if m[3] != [0.0, 0.0, 0.0, 1.0] or not math.isfinite(sum(m[0] + m[1] + m[2])):
        return False
    (a, b, e), (d, f, g), (h, k, l_) = m[0][:3], m[1][:3], m[2][:3]
    tol = ORTHONORMAL_TOLERANCE
    # RᵀR − I entry by entry (the columns' dot products), then the determinant.
    if not (
        abs(a * a + d * d + h * h - 1.0) <= tol
        and abs(b * b + f * f + k * k - 1.0) <= tol
        and abs(e * e + g * g + l_ * l_ - 1.0) <= tol
        and abs(a * b + d * f + h * k) <= tol
        and abs(a * e + d * g + h * l_) <= tol
        and abs(b * e + f * g + k * l_) <= tol
    ):
        return False
    return a * (f * l_ - g * k) - b * (d * l_ - g * h) + e * (d * k - f * h) > 0.0


def _diagnose(
    arr: NDArray[np.float64], gram: NDArray[np.float64], det: NDArray[np.float64], name: str
) -> None:
    """Raise the error of the first bad pose: not finite, not a rotation, or a bad last row."""
    finite = np.isfinite(arr).all(axis=(1, 2))
    if not finite.all():
        raise InvalidInputError(name, "finite values", f"NaN or inf at index {np.argmin(finite)}")
    bad_rot = ~(gram <= ORTHONORMAL_TOLERANCE) | ~(det > 0)  # a NaN (overflow) is bad too
    if bad_rot.any():
        i = int(np.argmax(bad_rot))
        raise InvalidPoseError(
            name,
            f"rotations orthonormal to {ORTHONORMAL_TOLERANCE:g} with det +1",
            f"|RᵀR − I| = {gram[i]:.3g}, det = {det[i]:.6g} at index {i}",
        )
    i = int(np.argmax((arr[:, 3] != _LAST_ROW).any(axis=1)))
    raise InvalidPoseError(name, "last row [0, 0, 0, 1]", f"{arr[i, 3].tolist()} at index {i}")


def rotation_angle(rot: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angle [rad] of rotation matrices, ``|log3(R)|``, accurate near 0 and near π.

    ``atan2(|vee(R − Rᵀ)| / 2, (tr R − 1) / 2)`` keeps full relative precision for small
    angles, where ``arccos`` of the trace loses about eight digits.

    Args:
        rot: rotation matrices, shape (..., 3, 3).

    Returns:
        Angles in [0, π], shape (...).
    """
    m = np.asarray(rot).reshape(*np.shape(rot)[:-2], 9)
    vx, vy, vz = m[..., 7] - m[..., 5], m[..., 2] - m[..., 6], m[..., 3] - m[..., 1]
    sin = 0.5 * np.hypot(np.hypot(vx, vy), vz)
    cos = 0.5 * (m[..., 0] + m[..., 4] + m[..., 8] - 1.0)
    return np.asarray(np.arctan2(sin, cos))


def position_error(target: ArrayLike, reached: ArrayLike) -> NDArray[np.float64]:
    """Distance [m] between the origins of two sets of poses, shape (..., 4, 4) → (...)."""
    t = np.asarray(target, dtype=np.float64)
    r = np.asarray(reached, dtype=np.float64)
    d = r[..., :3, 3] - t[..., :3, 3]
    return np.asarray(np.hypot(np.hypot(d[..., 0], d[..., 1]), d[..., 2]))  # never overflows


def orientation_error(target: ArrayLike, reached: ArrayLike) -> NDArray[np.float64]:
    """Angle [rad] of ``R_targetᵀ R_reached`` (the norm of its ``log3``), shape (...)."""
    t = np.asarray(target, dtype=np.float64)
    r = np.asarray(reached, dtype=np.float64)
    return rotation_angle(np.swapaxes(t[..., :3, :3], -1, -2) @ r[..., :3, :3])
