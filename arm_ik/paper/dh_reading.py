"""The two DH readings of Table 1, and why it must be read in the standard convention.

:func:`modified_reading` reads a table's rows in Craig's modified convention; :func:`readings`
gives an arm in both readings (the case study measures both). For a reading,
:func:`reading_report` measures at random configurations how far shoulder axes 1-3 and wrist
axes 5-7 are from meeting in one point, the shoulder-elbow and elbow-wrist distances, and how
much the tool position moves when only joints 5-7 move (eq. (8) says it must not): the numbers
behind ``docs/dh_convention.md``, printed by ``scripts/dh_reading.py``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Generic, TypeVar

import numpy as np

from arm_ik.catalog import models_dir
from arm_ik.dh import Convention, DHTable
from arm_ik.dh_file import load_dh
from arm_ik.exceptions import UnsupportedArmError
from arm_ik.model import Arm, arm_from_dh, load_arm
from arm_ik.numeric import common_point

T = TypeVar("T")
U = TypeVar("U")

READING_SEED = 1
"""Seed of the configurations of ``docs/dh_convention.md``."""


def reading_report(arm: Arm, rng: np.random.Generator, n: int = 200) -> dict[str, float]:
    """Axis meeting gaps, limb lengths and wrist-only tool motion over ``n`` configurations.

    Returns:
        Label (with its unit) → value: the largest gaps [m] of axes 1-3 and 5-7 from their
        least-squares common points, the smallest and largest shoulder-elbow and elbow-wrist
        distances [m], and the largest spread of the tool position [m] when only joints 5-7
        move.
    """
    shoulder_gap = wrist_gap = 0.0
    upper, fore, wrist_motion = [], [], 0.0
    for q in arm.random_q(n, rng):
        points, directions = arm.joint_axes(q)
        shoulder, gap_s = common_point(points[:3], directions[:3])
        wrist, gap_w = common_point(points[4:], directions[4:])
        shoulder_gap, wrist_gap = max(shoulder_gap, gap_s), max(wrist_gap, gap_w)
        # elbow: closest point of axis 4 to the shoulder centre
        d4 = directions[3]
        elbow = points[3] + d4 * np.dot(shoulder - points[3], d4)
        upper.append(np.linalg.norm(elbow - shoulder))
        fore.append(np.linalg.norm(wrist - elbow))
        moved = q[None].repeat(20, 0)
        moved[:, 4:] = arm.random_q(20, rng)[:, 4:]
        tips = arm.fk(moved)[:, :3, 3]
        wrist_motion = max(wrist_motion, float(np.ptp(tips, axis=0).max()))
    return {
        "shoulder axes 1-3 miss one point by [m]": shoulder_gap,
        "wrist axes 5-7 miss one point by [m]": wrist_gap,
        "shoulder-elbow distance min [m]": float(np.min(upper)),
        "shoulder-elbow distance max [m]": float(np.max(upper)),
        "elbow-wrist distance min [m]": float(np.min(fore)),
        "elbow-wrist distance max [m]": float(np.max(fore)),
        "tool position moved by joints 5-7 [m]": wrist_motion,
    }


def table1_readings() -> tuple[DHTable, DHTable]:
    """Table 1 read in the standard convention (as printed) and in Craig's modified one."""
    standard = load_dh(models_dir() / "paper_arm.toml")
    return standard, modified_reading(standard)


def modified_reading(table: DHTable) -> DHTable:
    """The same rows read in the modified (Craig) convention, ``A_i = Rx(α) Tx(a) Rz(θ)``."""
    return dataclasses.replace(
        table, convention=Convention.MODIFIED, name=f"{table.name}_modified", source=None
    )


@dataclasses.dataclass(frozen=True)
class ByReading(Generic[T]):
    """One value per DH reading of Table 1."""

    standard: T
    modified: T

    def items(self) -> tuple[tuple[str, T], tuple[str, T]]:
        """``(("standard", value), ("modified", value))``."""
        return ("standard", self.standard), ("modified", self.modified)

    def map(self, function: Callable[[T], U]) -> ByReading[U]:
        """``function`` applied to both values."""
        return ByReading(function(self.standard), function(self.modified))


def readings(arm: Arm | None = None) -> ByReading[Arm]:
    """The arm (default ``load_arm("paper")``) and the same DH rows read in Craig's convention.

    Raises:
        UnsupportedArmError: the arm has no DH table.
    """
    arm = load_arm("paper") if arm is None else arm
    if arm.dh is None:
        raise UnsupportedArmError("paper", "it has no DH table (build it from a DH .toml file)")
    return ByReading(arm, arm_from_dh(modified_reading(arm.dh)))
