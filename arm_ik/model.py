"""The :class:`Arm`: a 7-revolute-joint Pinocchio model whose FK is the reference for everything.

:func:`load_arm` builds one from a built-in name (``"paper"``, ``"human-left"``,
``"human-right"``), a DH table file (``.toml``) or any URDF holding a serial chain of 7 revolute
joints. The whole model is reduced to that chain with :func:`pinocchio.buildReducedModel` and
re-rooted so that the world frame of :attr:`Arm.model` *is* the root frame, the frame every
solver works in. An arm may also carry a fixed base placement :attr:`Arm.base`
(``transform_root_to_world``, identity by default): with ``load_arm(..., frame="world")`` it is
the root's placement in the source model's world (other joints at their neutral value), and
:meth:`Arm.fk` and :func:`arm_ik.solve` then take and give poses in that world frame.
"""

from __future__ import annotations

import dataclasses
import functools
import numbers
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from arm_ik.catalog import BUILTIN_MODELS, human_urdf_path, models_dir
from arm_ik.chain import (
    N_JOINTS,
    captured_stderr,
    check_joints,
    reduce_to_chain,
    urdfdom_message,
    world_link,
)
from arm_ik.dh import DHTable, real_array, rigid_transform
from arm_ik.dh_file import load_dh
from arm_ik.exceptions import (
    ArmIKError,
    InvalidChainError,
    InvalidInputError,
    ModelLoadError,
    UnknownFrameError,
    UnknownModelError,
)
from arm_ik.numeric import common_point
from arm_ik.urdf import BASE_LINK, TOOL_LINK, urdf_from_dh

LIMIT_TOLERANCE = 1e-10
"""Slack [rad] allowed on joint limits when checking a configuration."""
FRAMES = ("root", "world")
"""What :func:`load_arm`'s ``frame`` may be: poses in the chain's root frame, or in the source
model's world frame."""


@dataclass(frozen=True, eq=False)
class Arm:
    """A 7-DOF serial arm with its Pinocchio model (validated on creation).

    Attributes:
        name: short name (``"paper"``, ``"human-left"``, a file stem).
        model: Pinocchio model of the chain alone; its world frame is the root frame.
        joint_names: the 7 joint names, root to tip.
        lower: lower joint limits [rad], shape (7,), finite.
        upper: upper joint limits [rad], shape (7,), finite, ``>= lower``.
        tip_frame: name of the tip frame in :attr:`model`.
        root_frame: name of the frame the chain is mounted on (in the source model).
        source: where the arm came from (file path or built-in name).
        dh: the DH table when the arm was built from one, else ``None``.
        urdf: URDF text the arm was built from.
        base: ``transform_root_to_world``, the fixed placement of the root frame in the frame
            :meth:`fk` and :func:`arm_ik.solve` express poses in, shape (4, 4); identity (the
            default, ``None``) for poses in the root frame.
        world_frame: name of that frame (default: :attr:`root_frame`), e.g. ``"middle_pelvis"``.
    """

    name: str
    model: pin.Model = field(repr=False)
    joint_names: tuple[str, ...]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    tip_frame: str
    root_frame: str
    source: str
    dh: DHTable | None = field(default=None, repr=False)
    urdf: str = field(default="", repr=False)
    base: NDArray[np.float64] | None = field(default=None, repr=False)
    world_frame: str | None = None
    data: pin.Data = field(init=False, repr=False)
    tip_frame_id: int = field(init=False, repr=False)
    _world_to_root: NDArray[np.float64] | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.model, pin.Model):
            raise InvalidInputError("model", "a pinocchio.Model", type(self.model).__name__)
        for attr in ("name", "tip_frame", "root_frame", "source", "urdf"):
            if not isinstance(getattr(self, attr), str):
                raise InvalidInputError(attr, "a string", repr(getattr(self, attr)))
        if self.model.nq != N_JOINTS or self.model.njoints != N_JOINTS + 1:
            raise InvalidChainError(
                f"{self.source}: the model has {self.model.njoints - 1} joints and nq = "
                f"{self.model.nq}, not 7 revolute joints",
                [(self.model.names[j], self.model.joints[j].shortname())
                 for j in range(1, self.model.njoints)],
            )  # fmt: skip
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        for attr in ("lower", "upper"):
            expected = "joint limits [rad], shape (7,)"
            arr = np.array(real_array(getattr(self, attr), attr, expected))
            if arr.shape != (N_JOINTS,):
                raise InvalidInputError(attr, expected, f"shape {arr.shape}")
            arr.setflags(write=False)
            object.__setattr__(self, attr, arr)
        check_joints(self.model, self.lower, self.upper, self.source)
        if not self.model.existFrame(self.tip_frame):
            raise UnknownFrameError(self.tip_frame, [f.name for f in self.model.frames])
        base = rigid_transform(self.base, "base")
        identity = bool(np.array_equal(base, np.eye(4)))
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "world_frame", self.world_frame or self.root_frame)
        inverse = None
        if not identity:  # the exact rigid inverse, (Rᵀ, −Rᵀ p)
            inverse = np.eye(4)
            inverse[:3, :3] = base[:3, :3].T
            inverse[:3, 3] = -base[:3, :3].T @ base[:3, 3]
            inverse.setflags(write=False)
        object.__setattr__(self, "_world_to_root", inverse)
        object.__setattr__(self, "data", self.model.createData())
        object.__setattr__(self, "tip_frame_id", self.model.getFrameId(self.tip_frame))

    @property
    def nq(self) -> int:
        """Number of joints (7)."""
        return N_JOINTS

    @property
    def q_mid(self) -> NDArray[np.float64]:
        """Middle of the joint limits [rad], shape (7,)."""
        return 0.5 * (self.lower + self.upper)

    def check_q(self, q: ArrayLike, name: str = "q") -> tuple[NDArray[np.float64], bool]:
        """Validate joint angles; return them as ``(N, 7)`` and whether one was given."""
        expected = "joint angles [rad] of shape (7,) or (N, 7)"
        arr = real_array(q, name, expected)
        single = arr.ndim == 1
        arr2 = np.atleast_2d(arr)
        if arr2.ndim != 2 or arr2.shape[1] != N_JOINTS or arr2.shape[0] == 0:
            raise InvalidInputError(name, expected, f"shape {arr.shape}")
        if not np.isfinite(arr2).all():
            raise InvalidInputError(name, "finite joint angles", "NaN or inf")
        return arr2, single

    def within_limits(self, q: ArrayLike, tolerance: float = LIMIT_TOLERANCE) -> NDArray[np.bool_]:
        """Whether each configuration is within the joint limits, ``(N, 7)`` → ``(N,)``."""
        if (
            isinstance(tolerance, bool)
            or not isinstance(tolerance, numbers.Real)
            or not (tolerance >= 0)
        ):
            raise InvalidInputError("tolerance", "a non-negative number [rad]", repr(tolerance))
        arr, single = self.check_q(q)
        inside = (arr >= self.lower - tolerance) & (arr <= self.upper + tolerance)
        ok = np.asarray(inside.all(axis=1), dtype=np.bool_)
        return ok[:1].reshape(()) if single else ok

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """Pinocchio FK of the tip frame in the arm's frame: ``base · transform_tip_to_root``.

        Args:
            q: joint angles [rad], shape (7,) or (N, 7).

        Returns:
            Homogeneous transforms to :attr:`world_frame` (the root frame unless the arm has a
            :attr:`base`), shape (4, 4) or (N, 4, 4).
        """
        arr, single = self.check_q(q)
        out = np.empty((arr.shape[0], 4, 4))
        model, data, fid = self.model, self.data, self.tip_frame_id
        for i, qi in enumerate(arr):
            pin.forwardKinematics(model, data, qi)
            out[i] = pin.updateFramePlacement(model, data, fid).homogeneous
        if self._world_to_root is not None:
            out = np.asarray(self.base) @ out
        return out[0] if single else out

    def to_root(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Poses in the arm's frame moved into its root frame: ``base⁻¹ · T``.

        Args:
            poses: transforms to :attr:`world_frame`, shape (4, 4) or (N, 4, 4) (validated by
                the caller, e.g. :func:`arm_ik.pose.as_poses`).

        Returns:
            ``transform_tip_to_root``, same shape. With an identity base (the default) this is
            ``poses`` itself, not a copy.
        """
        if self._world_to_root is None:
            return np.asarray(poses)
        return np.asarray(self._world_to_root @ np.asarray(poses, dtype=np.float64))

    def in_root(self) -> Arm:
        """This arm with poses in its root frame (no base): what every solver is given.

        Returns ``self`` when :attr:`base` is the identity.
        """
        return self if self._world_to_root is None else self._rooted

    @functools.cached_property
    def _rooted(self) -> Arm:
        return dataclasses.replace(self, base=None, world_frame=self.root_frame)

    def joint_axes(
        self, q: ArrayLike | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joint axes in the root frame at configuration ``q`` (default: zero).

        Returns:
            ``(points, directions)``, each of shape (7, 3): a point on each joint axis [m]
            (the joint frame's origin) and the axis' unit direction.
        """
        qv = np.zeros(N_JOINTS) if q is None else self.check_q(q)[0][0]
        pin.computeJointJacobians(self.model, self.data, qv)
        points = np.array([self.data.oMi[j].translation for j in range(1, N_JOINTS + 1)])
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        directions = np.array(
            [
                pin.getJointJacobian(self.model, self.data, j, frame)[3:, j - 1]
                for j in range(1, N_JOINTS + 1)
            ]
        )
        return points, directions

    def random_q(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """``n`` configurations drawn uniformly within the joint limits, shape (n, 7)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise InvalidInputError("n", "a non-negative integer", repr(n))
        if not isinstance(rng, np.random.Generator):
            raise InvalidInputError("rng", "a numpy.random.Generator (np.random.default_rng)",
                                    type(rng).__name__)  # fmt: skip
        return rng.uniform(self.lower, self.upper, size=(int(n), N_JOINTS))

    @functools.cached_property
    def shoulder_centre(self) -> NDArray[np.float64]:
        """The point [m] nearest (least squares) to the axes of joints 1–3 at ``q = 0``.

        It is in the root frame (like :meth:`joint_axes`). For a spherical shoulder the three
        axes meet there at every configuration; :func:`arm_ik.analytic.srs_geometry` checks
        that they do.
        """
        points, directions = self.joint_axes()
        centre, _ = common_point(points[:3], directions[:3])
        centre.setflags(write=False)
        return centre


# --------------------------------------------------------------------------- loading


def arm_from_urdf_text(
    urdf: str,
    *,
    name: str,
    source: str,
    root: str | None = None,
    tip: str | None = None,
    dh: DHTable | None = None,
    frame: str = "root",
) -> Arm:
    """Build an :class:`Arm` from URDF text (see :func:`load_arm`).

    urdfdom's own messages about a bad URDF are captured (they would otherwise go straight to
    the terminal) and put into the error.
    """
    if not isinstance(urdf, str):
        raise InvalidInputError("urdf", "URDF text (str)", type(urdf).__name__)
    if not isinstance(frame, str) or frame not in FRAMES:
        raise InvalidInputError("frame", f"one of {FRAMES}", repr(frame))
    with captured_stderr() as printed:
        try:
            full = pin.buildModelFromXML(urdf)
        except (RuntimeError, ValueError) as err:
            full = None
            problem = str(err)
    if full is None:
        said = urdfdom_message(printed)
        raise ModelLoadError(f"{source}: Pinocchio cannot parse the URDF: {problem}"
                             + (f" (urdfdom: {said})" if said else ""))  # fmt: skip
    if printed:  # a model that loads keeps its warnings visible
        print("\n".join(printed), file=sys.stderr)
    model, tip_name, root_to_world = reduce_to_chain(full, root, tip)
    world = frame == "world"
    return Arm(
        name=name,
        model=model,
        joint_names=tuple(model.names[1:]),
        lower=np.array(model.lowerPositionLimit, dtype=np.float64),
        upper=np.array(model.upperPositionLimit, dtype=np.float64),
        tip_frame=tip_name,
        root_frame=root if root is not None else "universe",
        source=source,
        dh=dh,
        urdf=urdf,
        base=root_to_world if world else None,
        world_frame=world_link(full) if world else None,
    )


def arm_from_dh(table: DHTable, *, name: str | None = None, frame: str = "root") -> Arm:
    """Build an :class:`Arm` from a DH table through its generated URDF.

    The DH ``base`` transform is part of the chain (the URDF's first joint origin), so the
    root frame is the table's world and ``frame="world"`` changes nothing.
    """
    if not isinstance(table, DHTable):
        raise InvalidInputError("table", "a DHTable (arm_ik.load_dh or arm_ik.DHTable)",
                                type(table).__name__)  # fmt: skip
    if name is not None and (not isinstance(name, str) or not name):
        raise InvalidInputError("name", "a non-empty string or None", repr(name))
    if table.n != N_JOINTS:
        raise ArmIKError(f"an arm needs a 7-row DH table, got {table.n} rows")
    return arm_from_urdf_text(
        urdf_from_dh(table),
        name=name or table.name,
        source=table.source or f"<DH table {table.name}>",
        root=BASE_LINK,
        tip=TOOL_LINK,
        dh=table,
        frame=frame,
    )


def _read_urdf(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ModelLoadError(f"{path}: cannot read: {err.strerror}") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ModelLoadError(f"{path}: not UTF-8 text (byte {raw[err.start]:#04x} at offset "
                             f"{err.start}); save the URDF as UTF-8") from None  # fmt: skip


def load_arm(
    spec: str | Path, *, root: str | None = None, tip: str | None = None, frame: str = "root"
) -> Arm:
    """Load a 7-DOF arm.

    Args:
        spec: ``"paper"``, ``"human-left"``, ``"human-right"``, a DH table file (``.toml``)
            or a URDF file (``.urdf``).
        root: frame the chain is mounted on (URDF only; default: the model's world).
        tip: tip frame (URDF only; default: the unique leaf body frame).
        frame: ``"root"`` (default): :meth:`Arm.fk` and :func:`arm_ik.solve` use poses in the
            root frame; ``"world"``: in the source model's world frame (for the built-in human
            arms, ``middle_pelvis`` of ``human.urdf``), through :attr:`Arm.base`, the root's
            placement there with every other joint at its neutral value.

    Returns:
        The arm.

    Raises:
        InvalidInputError: an argument of the wrong type, or an unknown ``frame``.
        UnknownModelError: ``spec`` is neither a built-in name nor an existing file.
        DHTableError, ModelLoadError, UnknownFrameError, InvalidChainError: the file is bad.
    """
    if not isinstance(spec, (str, os.PathLike)):
        raise InvalidInputError("spec", f"a built-in model ({', '.join(BUILTIN_MODELS)}) or a "
                                ".toml/.urdf path", repr(spec))  # fmt: skip
    for arg, value in (("root", root), ("tip", tip)):
        if value is not None and (not isinstance(value, str) or not value):
            raise InvalidInputError(arg, "a frame name (str) or None", repr(value))
    if not isinstance(frame, str) or frame not in FRAMES:
        raise InvalidInputError("frame", f"one of {FRAMES}", repr(frame))
    key = os.fspath(spec) if isinstance(spec, os.PathLike) else spec
    key = str(key)
    if key in BUILTIN_MODELS and (root is not None or tip is not None):
        raise ArmIKError(
            f"root/tip apply to URDF files; the built-in model '{key}' has a fixed chain "
            "(pass the URDF path instead: arm_ik.catalog.human_urdf_path(), or --model PATH)"
        )
    if key == "paper":
        return arm_from_dh(load_dh(models_dir() / "paper_arm.toml"), name="paper", frame=frame)
    if key in BUILTIN_MODELS:
        builtin = BUILTIN_MODELS[key]
        path = human_urdf_path()
        # The arm is the URDF's; its DH table (checked against it to 1e-12 in the tests,
        # docs/human_arm.md) lets DH-based solvers such as the paper's run on it too.
        return arm_from_urdf_text(_read_urdf(path), name=key, source=str(path),
                                  root=builtin.root, tip=builtin.tip,
                                  dh=load_dh(models_dir() / builtin.dh_file),
                                  frame=frame)  # fmt: skip
    path = Path(key)
    if not path.is_file():
        raise UnknownModelError(key, list(BUILTIN_MODELS))
    if path.suffix.lower() == ".toml":
        if root is not None or tip is not None:
            raise ArmIKError("root/tip apply to URDF files; a DH table is always base → tool")
        return arm_from_dh(load_dh(path), name=path.stem, frame=frame)
    if path.suffix.lower() == ".urdf":
        return arm_from_urdf_text(_read_urdf(path), name=path.stem, source=str(path), root=root,
                                  tip=tip, frame=frame)  # fmt: skip
    raise UnknownModelError(key, list(BUILTIN_MODELS))
