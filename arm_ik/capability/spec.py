"""What determines a capability map: :class:`MapSpec`, validated on creation, and its error.

A map is a deterministic function of its spec and the arm the spec's ``model`` names: the
voxel grid follows from the resolution and the arm's reach, the orientation set from its
counts, the chunk layout from ``chunk_voxels``. Two runs with equal specs on the same model
write the same map, whatever the worker count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from arm_ik.exceptions import ArmIKError, InvalidInputError

DEFAULT_RESOLUTION = 0.05
"""Default voxel edge [m] (0.025 m for research maps)."""
DEFAULT_ORIENTATIONS = 200
"""Default size of the SO(3) orientation set per voxel (Kempfle's and Zacharias' 200)."""
SO3_SET = "super-fibonacci"
"""Name of the uniform SO(3) set (Alexa, CVPR 2022)."""
ZACHARIAS_SET = "zacharias"
"""Name of the approach-direction × roll set (Zacharias, Borst & Hirzinger, IROS 2007)."""


class CapabilityMapError(ArmIKError):
    """A capability map cannot be built, resumed, afforded or read.

    Raised for an arm the exact solver cannot handle, an output directory holding a map with
    other settings, a map too large for the machine's memory or disk, or a damaged store.
    """


@dataclass(frozen=True)
class MapSpec:
    """Everything that determines a capability map's values and layout.

    Attributes:
        model: model spec given to :func:`arm_ik.load_arm` (an S-R-S arm).
        resolution: voxel edge [m], > 0.
        orientations: size of the uniform SO(3) set per voxel (``None`` for a Zacharias set).
        directions: approach directions per voxel of a Zacharias set (``None`` for SO(3)).
        rolls: rolls about each approach direction of a Zacharias set (``None`` for SO(3)).
        chunk_voxels: edge of a chunk's voxel block (``None``: chosen so that a chunk holds
            about :data:`arm_ik.capability.compute.CHUNK_CELLS` cells). A chunk is the unit of
            computing, writing and resuming; it does not change any value of the map.
    """

    model: str = "human-left"
    resolution: float = DEFAULT_RESOLUTION
    orientations: int | None = DEFAULT_ORIENTATIONS
    directions: int | None = None
    rolls: int | None = None
    chunk_voxels: int | None = None

    def __post_init__(self) -> None:
        res = self.resolution
        if isinstance(res, bool) or not isinstance(res, (int, float)) or not (
            math.isfinite(res) and res > 0):  # fmt: skip
            raise InvalidInputError("resolution", "a voxel edge > 0 [m]", repr(res))
        if self.directions is None and self.rolls is None:
            _check_count("orientations", self.orientations)
        elif self.orientations is not None:
            raise InvalidInputError(
                "orientations",
                "None when directions and rolls are given (one set per map)",
                repr(self.orientations),
            )
        else:
            _check_count("directions", self.directions)
            _check_count("rolls", self.rolls)
        if self.chunk_voxels is not None:
            _check_count("chunk_voxels", self.chunk_voxels)

    @property
    def orientation_set(self) -> str:
        """:data:`SO3_SET` or :data:`ZACHARIAS_SET`."""
        return SO3_SET if self.orientations is not None else ZACHARIAS_SET

    @property
    def n_orientations(self) -> int:
        """Orientations per voxel (``directions × rolls`` for a Zacharias set)."""
        if self.orientations is not None:
            return int(self.orientations)
        return int(self.directions or 0) * int(self.rolls or 0)

    def describe(self) -> str:
        """The orientation set in words, e.g. ``"200 super-fibonacci"``."""
        if self.orientations is not None:
            return f"{self.orientations} {SO3_SET}"
        return f"{self.directions} directions × {self.rolls} rolls ({ZACHARIAS_SET})"

    def as_dict(self) -> dict[str, Any]:
        """The fields as plain JSON values."""
        return {"model": self.model, "resolution": float(self.resolution),
                "orientations": self.orientations, "directions": self.directions,
                "rolls": self.rolls, "chunk_voxels": self.chunk_voxels}  # fmt: skip


def _check_count(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InvalidInputError(name, "an integer >= 1", repr(value))
