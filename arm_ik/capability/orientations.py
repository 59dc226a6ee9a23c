"""Hand-orientation sets of a capability map: uniform SO(3) sets and Zacharias sets.

* **Super-Fibonacci** (:func:`super_fibonacci`): the spiral of Alexa (CVPR 2022), through
  :func:`arm_ik.sweep.targets.so3_orientations` (the sweeps' set); deterministic for any
  count, with a near-optimal covering radius (measured by :func:`covering_radius`, see
  ``docs/capability.md``).
* **Zacharias** (:func:`zacharias`): ``K`` approach directions on a Fibonacci sphere × ``R``
  rolls about each, as in Zacharias, Borst & Hirzinger (IROS 2007); a direction counts as
  reachable when any of its rolls is.

Rotations are stored as unit quaternions ``(x, y, z, w)`` with ``w ≥ 0`` (the order of
Pinocchio's ``coeffs()`` and of the sweeps' ``quat_*`` columns), and every rotation used is
:func:`quaternion_to_matrix` of the stored quaternion, so a cell's pose can be rebuilt bit for
bit from the map. The *approach axis* is a fixed unit vector of the tip frame, the forearm
direction at ``q = 0`` (:func:`approach_axis`; ``−y`` of ``left_hand`` on the human left arm);
an orientation's approach direction is that axis in the root frame, ``R a``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.analytic.geometry import srs_geometry
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.sweep.targets import so3_orientations

GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
"""Azimuth step [rad] of the Fibonacci sphere."""


def quaternion_to_matrix(quaternions: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices of unit quaternions ``(x, y, z, w)``, shape (M, 4) → (M, 3, 3)."""
    q = np.asarray(quaternions, dtype=np.float64)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def matrix_to_quaternion(rotations: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternions ``(x, y, z, w)``, ``w ≥ 0``, of rotation matrices (M, 3, 3) → (M, 4).

    Shepperd's method: each quaternion is computed from the largest of ``w, x, y, z`` (no
    cancellation), then normalised and given the sign with ``w ≥ 0`` (for ``w = 0``, the first
    non-zero component positive).
    """
    r = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    tr = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    diag = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    pick = np.argmax(diag, axis=1)
    q = np.empty((r.shape[0], 4))
    for k in range(4):
        m = pick == k
        if not m.any():
            continue
        a = r[m]
        if k == 0:
            s = 2.0 * np.sqrt(1.0 + tr[m])
            comp = [(a[:, 2, 1] - a[:, 1, 2]) / s, (a[:, 0, 2] - a[:, 2, 0]) / s,
                    (a[:, 1, 0] - a[:, 0, 1]) / s, 0.25 * s]  # fmt: skip
        else:
            i, j, h = k - 1, k % 3, (k + 1) % 3  # (i, j, h) cyclic, q_i the largest
            s = 2.0 * np.sqrt(1.0 + a[:, i, i] - a[:, j, j] - a[:, h, h])
            c = np.empty((4, s.size))
            c[i] = 0.25 * s
            c[j] = (a[:, j, i] + a[:, i, j]) / s
            c[h] = (a[:, h, i] + a[:, i, h]) / s
            c[3] = (a[:, h, j] - a[:, j, h]) / s
            comp = list(c)
        q[m] = np.stack(comp, axis=1)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    lead = np.take_along_axis(q[:, [3, 0, 1, 2]], np.argmax(
        np.abs(q[:, [3, 0, 1, 2]]) > 1e-15, axis=1)[:, None], axis=1)[:, 0]  # fmt: skip
    return np.asarray(q * np.where(lead < 0, -1.0, 1.0)[:, None])


def fibonacci_sphere(n: int) -> NDArray[np.float64]:
    """``n`` unit vectors spread evenly over the sphere (Fibonacci lattice), shape (n, 3)."""
    k = np.arange(n, dtype=np.float64)
    z = 1.0 - (2.0 * k + 1.0) / n
    r = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = GOLDEN_ANGLE * k
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def approach_axis(arm: Arm) -> NDArray[np.float64]:
    """The approach axis in the tip frame: the forearm direction (elbow → wrist) at ``q = 0``."""
    geom = srs_geometry(arm)
    forearm = geom.wrist_centre_home - geom.elbow_point_home
    rotation = arm.in_root().fk(np.zeros(7))[:3, :3]
    axis = rotation.T @ (forearm / np.linalg.norm(forearm))
    return np.asarray(axis / np.linalg.norm(axis))


@dataclass(frozen=True)
class OrientationSet:
    """The hand orientations tried in every voxel.

    Attributes:
        kind: :data:`~arm_ik.capability.spec.SO3_SET` or
            :data:`~arm_ik.capability.spec.ZACHARIAS_SET`.
        quaternions: ``(x, y, z, w)``, ``w ≥ 0``, shape (M, 4).
        axis: the approach axis in the tip frame, shape (3,).
        directions: the approach directions of a Zacharias set in the root frame, shape (K, 3)
            (``None`` for an SO(3) set).
        direction_index: the direction of each orientation, shape (M,) (``None`` for SO(3)).
        roll: the roll [rad] of each orientation about its direction, shape (M,) (``None``
            for SO(3)).
        rotations: ``quaternion_to_matrix(quaternions)``, shape (M, 3, 3).
        approach: approach direction of each orientation in the root frame, ``R a``, (M, 3).
    """

    kind: str
    quaternions: NDArray[np.float64]
    axis: NDArray[np.float64]
    directions: NDArray[np.float64] | None = None
    direction_index: NDArray[np.int64] | None = None
    roll: NDArray[np.float64] | None = None
    rotations: NDArray[np.float64] = field(init=False, repr=False)
    approach: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        rot = quaternion_to_matrix(self.quaternions)
        object.__setattr__(self, "rotations", rot)
        object.__setattr__(self, "approach", np.asarray(rot @ self.axis))
        for name in ("quaternions", "axis", "directions", "direction_index", "roll",
                     "rotations", "approach"):  # fmt: skip
            value = getattr(self, name)
            if value is not None:
                value.setflags(write=False)

    def __len__(self) -> int:
        return int(self.quaternions.shape[0])

    @property
    def n_directions(self) -> int:
        """K, the approach directions of a Zacharias set (0 for an SO(3) set)."""
        return 0 if self.directions is None else int(self.directions.shape[0])


def super_fibonacci(n: int, axis: ArrayLike) -> OrientationSet:
    """``n`` orientations from the super-Fibonacci spiral (:func:`so3_orientations`)."""
    from arm_ik.capability.spec import SO3_SET

    quats = matrix_to_quaternion(so3_orientations(n))
    return OrientationSet(kind=SO3_SET, quaternions=quats, axis=_unit(axis))


def zacharias(n_directions: int, n_rolls: int, axis: ArrayLike) -> OrientationSet:
    """``n_directions`` Fibonacci-sphere approach directions × ``n_rolls`` rolls about each.

    Orientation ``k · R + r`` turns the approach axis ``a`` onto direction ``d_k`` (a fixed
    frame per direction) and then rolls it by ``2π r / R`` about ``d_k``; so ``R a = d_k``.
    """
    from arm_ik.capability.spec import ZACHARIAS_SET

    a = _unit(axis)
    dirs = fibonacci_sphere(n_directions)
    rolls = 2.0 * np.pi * np.arange(n_rolls) / n_rolls
    frame_a = _frame(a[None])[0]
    frames_d = _frame(dirs)  # (K, 3, 3), first column d_k
    base = frames_d @ frame_a.T  # (K, 3, 3): base_k a = d_k
    rot = np.einsum("krij,kjl->kril", _axis_angle(dirs, rolls), base).reshape(-1, 3, 3)
    return OrientationSet(
        kind=ZACHARIAS_SET, quaternions=matrix_to_quaternion(rot), axis=a, directions=dirs,
        direction_index=np.repeat(np.arange(n_directions), n_rolls).astype(np.int64),
        roll=np.tile(rolls, n_directions),
    )  # fmt: skip


def geodesic_angle(q1: ArrayLike, q2: ArrayLike) -> NDArray[np.float64]:
    """Rotation angle [rad] between unit quaternions (broadcast over leading axes)."""
    dot = np.abs(np.sum(np.asarray(q1) * np.asarray(q2), axis=-1))
    return np.asarray(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


def nearest_orientation(quaternions: ArrayLike, query: ArrayLike) -> NDArray[np.int64]:
    """Index of the orientation of the set nearest (geodesic angle) to each query (N, 4)."""
    from scipy.spatial import cKDTree  # imported here: ``import arm_ik`` stays light

    q = np.asarray(quaternions, dtype=np.float64)
    tree = cKDTree(np.concatenate([q, -q]))
    _, idx = tree.query(np.asarray(query, dtype=np.float64), k=1)
    return np.asarray(np.asarray(idx) % q.shape[0], dtype=np.int64)


def covering_radius(quaternions: ArrayLike, probes: ArrayLike) -> NDArray[np.float64]:
    """Angle [rad] from each probe rotation (N, 4) to the nearest rotation of the set."""
    q = np.asarray(quaternions, dtype=np.float64)
    p = np.asarray(probes, dtype=np.float64)
    idx = nearest_orientation(q, p)
    return geodesic_angle(q[idx], p)


def covering_bound(n: int) -> float:
    """Smallest covering radius [rad] any ``n`` rotations can have (volume bound).

    Under the Haar measure a ball of angular radius ``r`` holds the fraction
    ``(r − sin r) / π`` of SO(3), so ``n`` balls cover it only if ``n (r − sin r) ≥ π``.
    """
    lo, hi = 0.0, math.pi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if n * (mid - math.sin(mid)) < math.pi else (lo, mid)
    return hi


def uniform_quaternions(n: int, rng: np.random.Generator) -> NDArray[np.float64]:
    """``n`` Haar-random unit quaternions ``(x, y, z, w)``, ``w ≥ 0`` (Shoemake), shape (n, 4)."""
    u1, u2, u3 = rng.random((3, n))
    a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
    q = np.stack([a * np.sin(2 * np.pi * u2), a * np.cos(2 * np.pi * u2),
                  b * np.sin(2 * np.pi * u3), b * np.cos(2 * np.pi * u3)], axis=1)  # fmt: skip
    return np.asarray(q * np.where(q[:, 3:] < 0, -1.0, 1.0))


def _unit(v: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    norm = float(np.linalg.norm(a)) if a.size == 3 else 0.0
    if a.size != 3 or not math.isfinite(norm) or norm < 1e-12:
        raise InvalidInputError("axis", "a non-zero 3-vector", repr(v))
    return np.asarray(a / norm)


def _frame(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Right-handed orthonormal frames (N, 3, 3) whose first column is ``d`` (N, 3)."""
    helper = np.eye(3)[np.argmin(np.abs(d), axis=1)]
    u = helper - (helper * d).sum(axis=1, keepdims=True) * d
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return np.stack([d, u, np.cross(d, u)], axis=2)


def _axis_angle(axes: NDArray[np.float64], angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotations about each axis (K, 3) by each angle (R,) (Rodrigues), shape (K, R, 3, 3)."""
    k = np.zeros((axes.shape[0], 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axes[:, 2], axes[:, 1], -axes[:, 0]
    k -= np.swapaxes(k, 1, 2)
    s, c = np.sin(angles)[None, :, None, None], np.cos(angles)[None, :, None, None]
    return np.asarray(np.eye(3) + s * k[:, None] + (1.0 - c) * (k @ k)[:, None])
