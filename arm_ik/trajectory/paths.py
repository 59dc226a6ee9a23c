r"""Hand paths to follow: lines, circles, figure-eights, random smooth joint paths, CSV files.

Every generator returns a :class:`HandPath`: the ``transform_tip_to_root`` pose of every frame,
and, for a path made from joint angles, the joint path that made it. Orientations are either
fixed or interpolated from ``rotation`` to ``end_rotation`` by spherical linear interpolation
(SciPy's :class:`~scipy.spatial.transform.Slerp`). :func:`random_joint_path` is the FK of a
smooth joint path strictly within the limits: reachable and continuous by construction, the
test bed of :func:`arm_ik.track`. :func:`demo_path` places a line, circle or figure-eight in
front of an arm at a configuration of its own, the CLI's default paths.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.exceptions import ArmIKError, InvalidInputError
from arm_ik.model import Arm
from arm_ik.numeric import freeze_arrays
from arm_ik.pose import as_poses

KINDS = ("line", "circle", "figure8")
"""The paths :func:`demo_path` draws."""
CSV_POSITION = ("x", "y", "z")
"""Required columns of a path file: the tip position [m] in the arm's frame (the frame
:func:`~arm_ik.trajectory.tracker.track` takes poses in: its root frame unless it has a base,
:attr:`arm_ik.model.Arm.base`)."""
CSV_QUATERNION = ("qx", "qy", "qz", "qw")
"""Optional columns of a path file: the tip orientation as a unit quaternion (scalar last)."""
IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
"""The default orientation of the generated paths: the root frame's axes."""


@dataclass(frozen=True)
class HandPath:
    """A hand path: one pose per frame.

    Attributes:
        name: what the path is (``"circle"``, ``"random joint path"``, a file name).
        poses: ``transform_tip_to_root`` of every frame, shape (T, 4, 4).
        q: the joint path [rad] the poses are the FK of, shape (T, 7); ``None`` for a path
            given in Cartesian space.
    """

    name: str
    poses: NDArray[np.float64]
    q: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        freeze_arrays(self)

    def __len__(self) -> int:
        return int(self.poses.shape[0])

    @property
    def positions(self) -> NDArray[np.float64]:
        """Tip positions [m], shape (T, 3)."""
        return np.asarray(self.poses[:, :3, 3])

    @property
    def max_step(self) -> float:
        """Largest L∞ step [rad] of the generating joint path (NaN without one)."""
        if self.q is None or len(self) < 2:
            return math.nan
        return float(np.abs(np.diff(self.q, axis=0)).max())


def _rotation(value: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3, 3):
        raise InvalidInputError(name, "a rotation matrix of shape (3, 3)", f"shape {arr.shape}")
    pose = np.eye(4)
    pose[:3, :3] = arr
    as_poses(pose, name)  # orthonormal with det +1, or InvalidPoseError naming the argument
    return arr


def orientations(
    n: int, rotation: ArrayLike, end_rotation: ArrayLike | None = None
) -> NDArray[np.float64]:
    """``n`` rotations: ``rotation`` throughout, or slerped from it to ``end_rotation``."""
    first = _rotation(rotation, "rotation")
    if end_rotation is None:
        return np.broadcast_to(first, (n, 3, 3)).copy()
    from scipy.spatial.transform import Rotation, Slerp  # SciPy only when slerping

    last = _rotation(end_rotation, "end_rotation")
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([first, last])))
    return np.asarray(slerp(np.linspace(0.0, 1.0, n)).as_matrix())


def _count(n: int) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise InvalidInputError("n", "a number of frames >= 2", repr(n))
    return int(n)


def _point(value: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise InvalidInputError(name, "a finite point [m] of shape (3,)", repr(value))
    return arr


def _poses(positions: NDArray[np.float64], rotations: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.zeros((positions.shape[0], 4, 4))
    out[:, :3, :3], out[:, :3, 3], out[:, 3, 3] = rotations, positions, 1.0
    return out


def _plane(normal: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Two unit vectors spanning the plane ⊥ ``normal`` (right-handed with it)."""
    nrm = _point(normal, "normal")
    if np.linalg.norm(nrm) < 1e-12:
        raise InvalidInputError("normal", "a non-zero vector", repr(normal))
    nrm = nrm / np.linalg.norm(nrm)
    seed = np.eye(3)[int(np.argmin(np.abs(nrm)))]
    u = np.cross(nrm, seed)
    u /= np.linalg.norm(u)
    return u, np.cross(nrm, u)


def line(
    start: ArrayLike, end: ArrayLike, n: int = 100, *, rotation: ArrayLike = IDENTITY,
    end_rotation: ArrayLike | None = None,
) -> HandPath:  # fmt: skip
    """A straight segment from ``start`` to ``end`` [m], ``n`` evenly spaced frames."""
    n = _count(n)
    a, b = _point(start, "start"), _point(end, "end")
    s = np.linspace(0.0, 1.0, n)[:, None]
    return HandPath("line", _poses(a + s * (b - a), orientations(n, rotation, end_rotation)))


def circle(
    centre: ArrayLike, radius: float, n: int = 100, *, normal: ArrayLike = (1.0, 0.0, 0.0),
    rotation: ArrayLike = IDENTITY, end_rotation: ArrayLike | None = None, turns: float = 1.0,
) -> HandPath:  # fmt: skip
    """A circle of ``radius`` [m] about ``centre`` in the plane ⊥ ``normal``, ``turns`` times."""
    n = _count(n)
    if not (math.isfinite(radius) and radius > 0):
        raise InvalidInputError("radius", "a positive length [m]", repr(radius))
    c = _point(centre, "centre")
    u, v = _plane(normal)
    t = np.linspace(0.0, 2.0 * math.pi * turns, n)[:, None]
    pos = c + radius * (np.cos(t) * u + np.sin(t) * v)
    return HandPath("circle", _poses(pos, orientations(n, rotation, end_rotation)))


def figure_eight(
    centre: ArrayLike, size: float, n: int = 100, *, normal: ArrayLike = (1.0, 0.0, 0.0),
    rotation: ArrayLike = IDENTITY, end_rotation: ArrayLike | None = None,
) -> HandPath:  # fmt: skip
    """A figure-eight (lemniscate of Gerono, ``(sin t, sin t cos t)·size``) about ``centre``."""
    n = _count(n)
    if not (math.isfinite(size) and size > 0):
        raise InvalidInputError("size", "a positive length [m]", repr(size))
    c = _point(centre, "centre")
    u, v = _plane(normal)
    t = np.linspace(0.0, 2.0 * math.pi, n)[:, None]
    pos = c + size * (np.sin(t) * u + np.sin(t) * np.cos(t) * v)
    return HandPath("figure8", _poses(pos, orientations(n, rotation, end_rotation)))


def random_joint_path(
    arm: Arm, n: int, rng: np.random.Generator, *, waves: int = 3, spread: float = 0.3,
    margin: float = 0.02,
) -> HandPath:  # fmt: skip
    r"""The FK of a random smooth joint path strictly within the limits.

    .. math::

        q_j(s) = m_j + h_j (1 - \text{margin}) \sin u_j(s), \quad
        u_j(s) = o_j + \sum_{k=1}^{\text{waves}} \frac{a_{jk}}{k} \sin(\pi k s + p_{jk}),

    ``s`` from 0 to 1 over the ``n`` frames, ``m_j`` and ``h_j`` the middle and half-range of
    joint j, ``o_j ~ U(−1.2, 1.2)``, ``a_jk ~ N(0, spread²)``, ``p_jk ~ U(0, 2π)``. Smooth
    (analytic) and within ``[lower, upper]`` shrunk by ``margin`` of the range.

    Args:
        arm: the arm.
        n: frames (>= 2).
        rng: the random generator (seeded by the caller).
        waves: sine terms per joint.
        spread: standard deviation of the wave amplitudes [rad of u].
        margin: fraction of each joint's half-range kept free at both ends, in [0, 1).
    """
    n = _count(n)
    if not 0.0 <= margin < 1.0:
        raise InvalidInputError("margin", "a fraction in [0, 1)", repr(margin))
    s = np.linspace(0.0, 1.0, n)[:, None, None]
    k = np.arange(1, waves + 1)[None, None, :]
    amp = rng.normal(0.0, spread, size=(1, 7, waves)) / k
    phase = rng.uniform(0.0, 2.0 * math.pi, size=(1, 7, waves))
    u = rng.uniform(-1.2, 1.2, size=(1, 7)) + (amp * np.sin(math.pi * k * s + phase)).sum(-1)
    mid, half = 0.5 * (arm.lower + arm.upper), 0.5 * (arm.upper - arm.lower) * (1.0 - margin)
    q = mid + half * np.sin(u)
    return HandPath("random joint path", arm.fk(q), q)


def demo_path(arm: Arm, kind: str, n: int = 120) -> HandPath:
    """A line, circle or figure-eight in front of ``arm``, with a fixed orientation.

    Poses are in the arm's frame (:attr:`arm_ik.Arm.base` applied), like :meth:`arm_ik.Arm.fk`.

    The path is centred on the tip pose at a configuration of the arm itself (the middle of
    the limits, the forearm rolled to 0, the wrist straight), its orientation held there, in
    the plane facing the shoulder; its size is 0.2 of the reach (line: 0.4 of it).
    """
    if kind not in KINDS:
        raise InvalidInputError("kind", f"one of {', '.join(KINDS)}", repr(kind))
    q = arm.q_mid.copy()
    q[4:] = np.clip(0.0, arm.lower[4:], arm.upper[4:])
    root = arm.in_root()
    pose = root.fk(q)  # the path is built in the root frame, then placed by the arm's base
    centre, rot = pose[:3, 3], pose[:3, :3]
    from arm_ik.analytic import srs_geometry

    geom = srs_geometry(root)
    normal = centre - geom.shoulder_centre
    size = 0.2 * geom.reach_max
    if kind == "circle":
        path = circle(centre, size, n, normal=normal, rotation=rot)
    elif kind == "figure8":
        path = figure_eight(centre, 1.5 * size, n, normal=normal, rotation=rot)
    else:
        u, _ = _plane(normal)
        path = line(centre - size * u, centre + size * u, n, rotation=rot)
    return HandPath(path.name, np.asarray(np.asarray(arm.base) @ path.poses))


def read_csv(path: str | Path, rotation: ArrayLike | None = None) -> HandPath:
    """A hand path from a CSV file with a header row.

    Columns ``x, y, z`` [m] (tip position in the arm's frame, as :func:`~arm_ik.track` takes
    poses: the root frame unless the arm has a base), and ``qx, qy, qz, qw`` (unit quaternion,
    scalar last, in the same frame) unless a fixed ``rotation`` is given for all frames.

    Raises:
        ArmIKError: the file cannot be read, or lacks columns (the message names the file and
            the missing columns), a row has more or fewer values than the header, or a value
            is not a finite number (the message names the row).
    """
    p = Path(path)
    try:
        with p.open(newline="") as fh:
            reader = csv.DictReader(fh)
            header = [h.strip() for h in (reader.fieldnames or [])]
            rows = []
            for i, row in enumerate(reader, start=1):
                values: dict[str, str] = {}
                count = 0  # csv puts extra values in a list under the key None, None for missing
                for key, value in row.items():
                    if key is None:
                        count += len(value)
                    elif value is not None:
                        values[key.strip()] = value
                        count += 1
                if count != len(header):
                    raise ArmIKError(f"{p}: row {i} has {count} values, the header "
                                     f"{len(header)}")  # fmt: skip
                rows.append(values)
    except OSError as err:
        raise ArmIKError(f"{p}: cannot read: {err.strerror}") from None
    need = list(CSV_POSITION) + ([] if rotation is not None else list(CSV_QUATERNION))
    missing = [c for c in need if c not in header]
    if missing:
        raise ArmIKError(f"{p}: missing columns {', '.join(missing)} (need "
                         f"{', '.join(need)}; header: {', '.join(header) or 'none'})")  # fmt: skip
    if len(rows) < 2:
        raise ArmIKError(f"{p}: a path needs at least 2 rows, found {len(rows)}")
    try:
        table = np.array([[float(r[c]) for c in need] for r in rows])
    except (TypeError, ValueError):
        raise ArmIKError(f"{p}: values of columns {', '.join(need)} must be numbers") from None
    finite = np.isfinite(table).all(axis=1)
    if not finite.all():
        raise ArmIKError(f"{p}: row {int(np.argmin(finite)) + 1}: values of columns "
                         f"{', '.join(need)} must be finite")  # fmt: skip
    if rotation is not None:
        rots = orientations(len(rows), rotation)
    else:
        quat = table[:, 3:7]
        norm = np.linalg.norm(quat, axis=1)
        if not np.isfinite(quat).all() or (np.abs(norm - 1.0) > 1e-6).any():
            bad = int(np.argmax(~np.isfinite(norm) | (np.abs(norm - 1.0) > 1e-6)))
            raise ArmIKError(f"{p}: row {bad + 1}: qx, qy, qz, qw is not a unit quaternion")
        from scipy.spatial.transform import Rotation

        rots = Rotation.from_quat(quat).as_matrix()
    return HandPath(p.name, _poses(table[:, :3], np.asarray(rots)))
