"""Poses: validation of target transforms and the pose errors every solver is judged by."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.dh import real_array
from arm_ik.exceptions import InvalidInputError, InvalidPoseError

ORTHONORMAL_TOLERANCE = 1e-6
"""Largest accepted ``|RᵀR − I|`` entry of a target rotation."""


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
    expected = "shape (4, 4) or (N, 4, 4) with N >= 1"
    arr = np.array(real_array(targets, name, f"homogeneous transforms of {expected}"))
    single = arr.ndim == 2
    if single:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] != (4, 4) or arr.shape[0] == 0:
        raise InvalidInputError(name, expected, f"{arr.shape}")
    finite = np.isfinite(arr).all(axis=(1, 2))
    if not finite.all():
        raise InvalidInputError(name, "finite values", f"NaN or inf at index {np.argmin(finite)}")
    # Column by column on (N,) arrays: about twice as fast as einsum + det on tiny axes.
    c0, c1, c2 = arr[:, :3, 0].T, arr[:, :3, 1].T, arr[:, :3, 2].T
    gram = np.max(np.abs([
        (c0 * c0).sum(0) - 1.0, (c1 * c1).sum(0) - 1.0, (c2 * c2).sum(0) - 1.0,
        (c0 * c1).sum(0), (c0 * c2).sum(0), (c1 * c2).sum(0),
    ]), axis=0)  # fmt: skip
    cross = np.stack([c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2],
                      c0[0] * c1[1] - c0[1] * c1[0]])  # fmt: skip
    det = (cross * c2).sum(0)
    bad = (gram > ORTHONORMAL_TOLERANCE) | (det < 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidPoseError(
            name,
            f"rotations orthonormal to {ORTHONORMAL_TOLERANCE:g} with det +1",
            f"|RᵀR − I| = {gram[i]:.3g}, det = {det[i]:.6g} at index {i}",
        )
    last = np.abs(arr[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1)
    if (last > 0).any():
        i = int(np.argmax(last > 0))
        raise InvalidPoseError(name, "last row [0, 0, 0, 1]", f"{arr[i, 3].tolist()} at index {i}")
    arr.setflags(write=False)
    return arr, single


def rotation_angle(rot: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angle [rad] of rotation matrices, ``|log3(R)|``, accurate near 0 and near π.

    ``atan2(|vee(R − Rᵀ)| / 2, (tr R − 1) / 2)`` keeps full relative precision for small
    angles, where ``arccos`` of the trace loses about eight digits.

    Args:
        rot: rotation matrices, shape (..., 3, 3).

    Returns:
        Angles in [0, π], shape (...).
    """
    vee = np.stack(
        [rot[..., 2, 1] - rot[..., 1, 2], rot[..., 0, 2] - rot[..., 2, 0],
         rot[..., 1, 0] - rot[..., 0, 1]],
        axis=-1,
    )  # fmt: skip
    sin = 0.5 * np.linalg.norm(vee, axis=-1)
    cos = 0.5 * (np.trace(rot, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin, cos)


def position_error(target: ArrayLike, reached: ArrayLike) -> NDArray[np.float64]:
    """Distance [m] between the origins of two sets of poses, shape (..., 4, 4) → (...)."""
    t = np.asarray(target, dtype=np.float64)
    r = np.asarray(reached, dtype=np.float64)
    return np.linalg.norm(r[..., :3, 3] - t[..., :3, 3], axis=-1)


def orientation_error(target: ArrayLike, reached: ArrayLike) -> NDArray[np.float64]:
    """Angle [rad] of ``R_targetᵀ R_reached`` (the norm of its ``log3``), shape (...)."""
    t = np.asarray(target, dtype=np.float64)
    r = np.asarray(reached, dtype=np.float64)
    return rotation_angle(np.swapaxes(t[..., :3, :3], -1, -2) @ r[..., :3, :3])
