"""Denavit–Hartenberg tables: the value types and vectorised DH FK.

Two conventions are supported and a table always says which one it uses:

* :attr:`Convention.STANDARD` (distal, Spong): ``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)``.
* :attr:`Convention.MODIFIED` (proximal, Craig): ``A_i = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)``;
  row ``i`` of a modified table stores ``α_{i-1}`` and ``a_{i-1}`` as Craig prints them.

In both, ``θ_i = q_i + theta_offset_i`` and the chain is ``base · A_1 ⋯ A_n · tool``.
Everything in memory is SI (m, rad). Tables are read from files by :mod:`arm_ik.dh_file`.
"""

from __future__ import annotations

import enum
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.exceptions import DHTableError, InvalidInputError


class Convention(enum.Enum):
    """Which DH convention a table is written in."""

    STANDARD = "standard"
    MODIFIED = "modified"


@dataclass(frozen=True)
class DHRow:
    """One joint of a DH table (SI units).

    Attributes:
        a: link length [m] (``a_{i-1}`` in the modified convention).
        alpha: link twist [rad] (``α_{i-1}`` in the modified convention).
        d: link offset [m].
        theta_offset: joint-angle offset [rad]; ``θ_i = q_i + theta_offset``.
        name: joint name.
        lower: lower joint limit on ``q_i`` [rad].
        upper: upper joint limit on ``q_i`` [rad].
    """

    a: float
    alpha: float
    d: float
    theta_offset: float = 0.0
    name: str = "joint"
    lower: float = -math.pi
    upper: float = math.pi

    def __post_init__(self) -> None:
        for name in ("a", "alpha", "d", "theta_offset", "lower", "upper"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, numbers.Real)
                or not (math.isfinite(value))
            ):
                raise DHTableError(f"must be a finite number, got {value!r}", field=name)
            object.__setattr__(self, name, float(value))
        if not isinstance(self.name, str) or not self.name:
            raise DHTableError(f"must be a non-empty string, got {self.name!r}", field="name")
        if self.lower > self.upper:
            raise DHTableError(
                f"lower limit {self.lower:.6g} rad is above upper limit {self.upper:.6g} rad",
                field="lower",
            )


_KINDS = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "bytes",
          "O": "Python objects (None, mixed types, ...)", "M": "dates", "m": "time spans",
          "V": "records"}  # fmt: skip


def real_array(value: ArrayLike, name: str, expected: str) -> NDArray[np.float64]:
    """``value`` as a float64 array, refusing anything that is not an array of real numbers.

    Strings, booleans, complex numbers (whose imaginary part ``float()`` would silently drop),
    ``None``, objects and ragged nested lists are refused; shapes and finiteness are the
    caller's to check.

    Args:
        value: the argument.
        name: its name, for the message.
        expected: what it should be, for the message (e.g. ``"joint angles [rad] of shape
            (7,)"``).

    Raises:
        InvalidInputError: naming ``name``, ``expected`` and what was passed.
    """
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as err:  # ragged nested sequences
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        got = f"a ragged or non-numeric sequence ({first})"
        raise InvalidInputError(name, expected, got) from None
    if arr.dtype.kind not in "iuf":
        raise InvalidInputError(name, f"{expected} (real numbers)",
                                _KINDS.get(arr.dtype.kind, str(arr.dtype)))  # fmt: skip
    return np.asarray(arr, dtype=np.float64)


def rigid_transform(value: ArrayLike | None, name: str) -> NDArray[np.float64]:
    """A validated, read-only rigid transform (4, 4); ``None`` is the identity.

    Raises:
        InvalidInputError: not real, not (4, 4), not finite, a rotation that is not orthonormal
            with det +1 (to 1e-9), or a last row other than ``[0, 0, 0, 1]``.
    """
    if value is None:
        out = np.eye(4)
    else:
        out = np.array(real_array(value, name, "a (4, 4) homogeneous transform"))
        if out.shape != (4, 4):
            raise InvalidInputError(name, "a (4, 4) homogeneous transform", f"shape {out.shape}")
        if not np.all(np.isfinite(out)):
            raise InvalidInputError(name, "finite values", "NaN or inf")
        rot = out[:3, :3]
        if np.abs(rot.T @ rot - np.eye(3)).max() > 1e-9 or np.linalg.det(rot) < 0:
            raise InvalidInputError(name, "an orthonormal rotation with det +1", "another matrix")
        if np.abs(out[3] - [0, 0, 0, 1]).max() > 0:
            raise InvalidInputError(name, "last row [0, 0, 0, 1]", f"{out[3].tolist()}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class DHTable:
    """A serial revolute chain described by DH parameters (SI units).

    Attributes:
        rows: one :class:`DHRow` per joint, base to tip.
        convention: the DH convention the rows are written in.
        name: table name, used for the generated URDF robot and link names.
        transform_base_to_world: fixed transform before the first joint, shape (4, 4).
        transform_tool_to_flange: fixed transform after the last joint, shape (4, 4).
        source: the file the table was read from, if any.
        citation: where the table comes from (free text).
    """

    rows: tuple[DHRow, ...]
    convention: Convention
    name: str = "dh_arm"
    transform_base_to_world: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    transform_tool_to_flange: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    source: str | None = None
    citation: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.convention, Convention):
            raise DHTableError(
                f"convention must be a Convention, got {self.convention!r}", source=self.source
            )
        if self.source is not None and not isinstance(self.source, str):
            raise DHTableError(f"source must be a string or None, got {self.source!r}")
        for name in ("name", "citation"):
            value = getattr(self, name)
            if not isinstance(value, str) or (name == "name" and not value):
                raise DHTableError(f"must be a non-empty string, got {value!r}",
                                   source=self.source, field=name)  # fmt: skip
        if isinstance(self.rows, (str, bytes)) or not isinstance(self.rows, Sequence):
            raise DHTableError(f"rows must be a sequence of DHRow, got {self.rows!r:.60}",
                               source=self.source)  # fmt: skip
        if len(self.rows) == 0:
            raise DHTableError("a DH table needs at least one row", source=self.source)
        for i, row in enumerate(self.rows, start=1):
            if not isinstance(row, DHRow):
                raise DHTableError(f"not a DHRow: {row!r:.60}", source=self.source, row=i)
        object.__setattr__(self, "rows", tuple(self.rows))
        base = rigid_transform(self.transform_base_to_world, "transform_base_to_world")
        tool = rigid_transform(self.transform_tool_to_flange, "transform_tool_to_flange")
        object.__setattr__(self, "transform_base_to_world", base)
        object.__setattr__(self, "transform_tool_to_flange", tool)
        names = [r.name for r in self.rows]
        if len(set(names)) != len(names):
            raise DHTableError(f"joint names must be unique, got {names}", source=self.source)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.rows)

    @property
    def joint_names(self) -> list[str]:
        """Joint names, base to tip."""
        return [r.name for r in self.rows]

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower joint limits [rad], shape (n,)."""
        return np.array([r.lower for r in self.rows])

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper joint limits [rad], shape (n,)."""
        return np.array([r.upper for r in self.rows])

    def split_transforms(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Fixed parts of each row, before and after its joint rotation.

        ``A_i = pre_i · Rz(θ_i) · post_i``: standard rows have ``pre = I`` and
        ``post = Tz(d) Tx(a) Rx(α)``; modified rows have ``pre = Rx(α) Tx(a)`` and
        ``post = Tz(d)``. The URDF generator and the FK share this split.

        Returns:
            ``(pre, post)``, each of shape (n, 4, 4).
        """
        a = np.array([r.a for r in self.rows])
        alpha = np.array([r.alpha for r in self.rows])
        d = np.array([r.d for r in self.rows])
        rx = _rot_x(alpha)
        tz = _trans(np.zeros_like(d), d)
        tx = _trans(a, np.zeros_like(a))
        eye = np.broadcast_to(np.eye(4), (self.n, 4, 4))
        if self.convention is Convention.STANDARD:
            return eye.copy(), tz @ tx @ rx
        return rx @ tx, tz

    def fk(self, q: ArrayLike, *, all_frames: bool = False) -> NDArray[np.float64]:
        """DH forward kinematics, vectorised over configurations.

        Args:
            q: joint angles [rad], shape (n,) or (N, n).
            all_frames: also return the frame after each joint.

        Returns:
            ``transform_tool_to_world`` of shape (4, 4) or (N, 4, 4); with ``all_frames``,
            shape (N, n + 1, 4, 4) (or (n + 1, 4, 4)): the frames after joints 1..n, then the tool.
        """
        q_arr = real_array(q, "q", f"joint angles [rad] of shape ({self.n},) or (N, {self.n})")
        single = q_arr.ndim == 1
        q2 = np.atleast_2d(q_arr)
        if q2.ndim != 2 or q2.shape[1] != self.n:
            raise InvalidInputError("q", f"shape ({self.n},) or (N, {self.n})", f"{q_arr.shape}")
        theta = q2 + np.array([r.theta_offset for r in self.rows])
        pre, post = self.split_transforms()
        rz = rot_z(theta)  # (N, n, 4, 4)
        current = np.broadcast_to(self.transform_base_to_world, (q2.shape[0], 4, 4)).copy()
        frames = []
        for i in range(self.n):
            current = current @ pre[i] @ rz[:, i] @ post[i]
            frames.append(current)
        frames.append(current @ self.transform_tool_to_flange)
        if all_frames:
            out = np.stack(frames, axis=1)
            return out[0] if single else out
        return frames[-1][0] if single else frames[-1]


def rot_z(theta: ArrayLike) -> NDArray[np.float64]:
    """Homogeneous rotations about z by ``theta`` [rad], shape (..., 4, 4) for ``theta`` (...)."""
    theta = np.asarray(theta, dtype=np.float64)
    c, s = np.cos(theta), np.sin(theta)
    out = np.zeros((*theta.shape, 4, 4))
    out[..., 0, 0], out[..., 0, 1] = c, -s
    out[..., 1, 0], out[..., 1, 1] = s, c
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    return out


def _rot_x(alpha: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(alpha), np.sin(alpha)
    out = np.zeros((*alpha.shape, 4, 4))
    out[..., 0, 0] = out[..., 3, 3] = 1.0
    out[..., 1, 1], out[..., 1, 2] = c, -s
    out[..., 2, 1], out[..., 2, 2] = s, c
    return out


def _trans(x: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.zeros((*x.shape, 4, 4))
    out[..., :, :] = np.eye(4)
    out[..., 0, 3] = x
    out[..., 2, 3] = z
    return out


def transform_from_xyz_rpy(xyz: Sequence[float], rpy: Sequence[float]) -> NDArray[np.float64]:
    """Homogeneous transform from a translation and URDF roll-pitch-yaw angles.

    Args:
        xyz: translation [m].
        rpy: roll, pitch, yaw [rad]; ``R = Rz(yaw) Ry(pitch) Rx(roll)`` as in URDF.

    Returns:
        The transform, shape (4, 4).
    """
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))  # fmt: skip
    out = np.eye(4)
    out[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    out[:3, 3] = xyz
    return out
