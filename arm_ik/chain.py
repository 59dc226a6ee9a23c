"""A URDF as a 7-joint Pinocchio chain: the tip chosen, the rest of the model locked, re-rooted.

:func:`reduce_to_chain` keeps the joints between a root and a tip frame
(:func:`pinocchio.buildReducedModel`, the others at their neutral value) and re-roots the
result so that its world *is* the root frame; :func:`captured_stderr` and
:func:`urdfdom_message` turn what urdfdom prints about a bad URDF into an error message.
:mod:`arm_ik.model` builds the :class:`~arm_ik.model.Arm` from them.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from collections.abc import Iterator

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from arm_ik.exceptions import (
    ArmIKError,
    InvalidChainError,
    InvalidInputError,
    ModelLoadError,
    UnknownFrameError,
)

N_JOINTS = 7
"""Joints of an arm: a serial chain of 7 bounded revolute joints."""
AXIS_TOLERANCE = 1e-9
"""Largest accepted deviation of a joint axis' norm from 1."""
REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
"""Pinocchio joint models accepted in the chain."""


def frame_id(model: pin.Model, name: str, what: str = "frame") -> int:
    """The id of frame ``name`` of ``model``; ``what`` names the argument in errors."""
    if not isinstance(name, str) or not name:
        raise InvalidInputError(what, "a frame name (str)", repr(name))
    if not model.existFrame(name):
        raise UnknownFrameError(name, [f.name for f in model.frames])
    return int(model.getFrameId(name))


def default_tip(model: pin.Model) -> str:
    """The model's only leaf body frame, the tip when none is named."""
    parents = set(model.parents[1:])
    leaves = [j for j in range(1, model.njoints) if j not in parents]
    frame_parents = {f.parentFrame for f in model.frames}
    frames = [
        f.name
        for i, f in enumerate(model.frames)
        if f.parentJoint in leaves and f.type == pin.BODY and i not in frame_parents
    ]
    if len(frames) != 1:
        raise ArmIKError(
            f"cannot choose the tip frame: the model has {len(frames)} leaf body frames "
            f"({', '.join(frames) or 'none'}); name one with tip=... (--tip on the command line)"
        )
    return frames[0]


def world_link(model: pin.Model) -> str:
    """Name of the source model's world: its root link (a body frame fixed at the universe)."""
    for f in list(model.frames)[1:]:
        if f.parentJoint == 0 and f.type == pin.BODY and f.placement.isIdentity():
            return str(f.name)
    return "universe"


def reduce_to_chain(
    model: pin.Model, root: str | None, tip: str | None
) -> tuple[pin.Model, str, NDArray[np.float64]]:
    """Reduce ``model`` to the joints between ``root`` and ``tip`` and re-root it at ``root``.

    Returns:
        ``(reduced model, tip name, transform_root_to_world)``; the last at the neutral
        configuration of the other joints.
    """
    tip_name = tip if tip is not None else default_tip(model)
    tip_joint = model.frames[frame_id(model, tip_name, "tip")].parentJoint
    root_name = root if root is not None else "universe"
    root_id = frame_id(model, root_name, "root")
    root_joint = model.frames[root_id].parentJoint

    chain = []
    j = tip_joint
    while j != root_joint:
        if j == 0:
            raise ArmIKError(
                f"root frame '{root_name}' is not an ancestor of tip frame '{tip_name}'"
            )
        chain.append(j)
        j = model.parents[j]
    chain.reverse()
    described = [(model.names[j], model.joints[j].shortname()) for j in chain]
    if len(chain) != N_JOINTS:
        raise InvalidChainError(
            f"the chain from '{root_name}' to '{tip_name}' has {len(chain)} joints, not 7",
            described,
        )
    bad = [n for (n, t) in described if t not in REVOLUTE]
    if bad:
        raise InvalidChainError(
            f"joints {bad} are not bounded revolute joints (continuous joints are not supported)",
            described,
        )

    locked = [j for j in range(1, model.njoints) if j not in chain]
    reduced = pin.buildReducedModel(model, locked, pin.neutral(model)) if locked else model.copy()
    data = reduced.createData()
    pin.framesForwardKinematics(reduced, data, pin.neutral(reduced))
    root_to_world = data.oMf[reduced.getFrameId(root_name)]
    world_to_root = root_to_world.inverse()
    # Re-root: express every placement attached to the universe in the root frame.
    reduced.jointPlacements[1] = world_to_root * reduced.jointPlacements[1]
    for f in list(reduced.frames)[1:]:  # frame 0 is the universe itself: it stays the identity
        if f.parentJoint == 0:
            f.placement = world_to_root * f.placement
    return reduced, tip_name, np.array(root_to_world.homogeneous)


@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Collect what C/C++ code writes to file descriptor 2 (urdfdom prints its errors there)."""
    lines: list[str] = []
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all: nothing to capture
        yield lines
        return
    try:
        with tempfile.TemporaryFile() as tmp:
            os.dup2(tmp.fileno(), 2)
            try:
                yield lines
            finally:
                os.dup2(saved, 2)
                tmp.seek(0)
                lines.extend(tmp.read().decode(errors="replace").splitlines())
    finally:
        os.close(saved)


def urdfdom_message(lines: list[str]) -> str:
    """The lines urdfdom printed, condensed: its messages without "at line N in file.cpp"."""
    kept = [line.strip().removeprefix("Error:").strip() for line in lines
            if line.strip() and not line.strip().startswith("at line ")]  # fmt: skip
    return "; ".join(kept)


def check_joints(
    model: pin.Model, lower: NDArray[np.float64], upper: NDArray[np.float64], source: str
) -> None:
    """Limits finite and ordered, axes of unit length; each error names the joint and file."""
    names = [model.names[j] for j in range(1, N_JOINTS + 1)]
    for name, lo, up in zip(names, lower.tolist(), upper.tolist(), strict=True):
        if not (math.isfinite(lo) and math.isfinite(up)):
            raise ModelLoadError(f"{source}: joint '{name}': limits must be finite, got "
                                 f"lower = {lo}, upper = {up} [rad]")  # fmt: skip
        if lo > up:
            raise ModelLoadError(f"{source}: joint '{name}': lower limit {lo:.6g} rad is "
                                 f"above upper limit {up:.6g} rad")  # fmt: skip
    for j, name in enumerate(names, start=1):
        joint = model.joints[j]
        if joint.shortname() != "JointModelRevoluteUnaligned":
            continue
        axis = np.asarray(joint.extract().axis, dtype=np.float64)
        if not abs(float(np.linalg.norm(axis)) - 1.0) <= AXIS_TOLERANCE:
            raise ModelLoadError(f"{source}: joint '{name}' has axis {axis.tolist()}, not a "
                                 "unit vector (a zero axis, <axis xyz=\"0 0 0\"/>?)")  # fmt: skip
