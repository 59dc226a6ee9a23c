r"""The voxel grid of a capability map: cubes of edge ``resolution`` around the shoulder centre.

The shoulder centre ``S`` is the centre of voxel ``(n, n, n)``; axis ``k`` holds the centres
``S_k + resolution · (i − n)``, ``i = 0 … 2n``, so the planes through the shoulder are grid
planes. A cell's target is at its voxel's centre. The tip of an S-R-S arm can only be where the
wrist centre ``W = p + R c`` (``c`` the wrist centre in the tip frame) is within the reach
``[reach_min, reach_max]`` of the shoulder, so its distance from ``S`` lies in the shell

.. math::

    r_\min = \max(0, \mathrm{reach\_min} - |c|) \le |p - S| \le
    r_\max = \mathrm{reach\_max} + |c|.

``n = ⌊(r_max + margin) / resolution + 1/2⌋`` is the smallest grid holding every cube that meets
the ball of radius ``r_max``. A voxel *in reach* is one whose cube meets the shell, by the exact
point-to-box distances (:meth:`VoxelGrid.in_reach`); this is tighter than the simple bound
``|centre − S| ≤ r_max + h`` with the half-diagonal ``h = √3 · resolution / 2``, and like it
skips only cubes no point of which the tip can reach. The other voxels are recorded as
unreachable without solving.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic.geometry import SRSGeometry
from arm_ik.exceptions import InvalidInputError

REACH_MARGIN = 1e-6
"""Slack [m] on every reach test that skips work, far above the exact solver's own 1e-12 m, so
that rounding never skips a cell the solver would accept."""


@dataclass(frozen=True)
class VoxelGrid:
    """Cubic voxels of edge ``resolution`` centred on the shoulder centre.

    Attributes:
        origin: the shoulder centre ``S`` [m] in the root frame, centre of voxel (n, n, n).
        resolution: voxel edge [m].
        half: ``n``, voxels on each side of the shoulder per axis (the grid is ``2n + 1`` wide).
        r_min: smallest distance [m] of a reachable tip position from ``S``.
        r_max: largest distance [m] of a reachable tip position from ``S``.
    """

    origin: NDArray[np.float64]
    resolution: float
    half: int
    r_min: float
    r_max: float

    def __post_init__(self) -> None:
        self.origin.setflags(write=False)

    @classmethod
    def around(cls, geom: SRSGeometry, resolution: float) -> VoxelGrid:
        """The grid of edge ``resolution`` [m] covering the reach of the arm ``geom`` describes."""
        offset = float(np.linalg.norm(geom.wrist_centre_in_tip))
        r_max = float(geom.reach_max) + offset
        r_min = max(0.0, float(geom.reach_min) - offset)
        half = math.floor((r_max + REACH_MARGIN) / resolution + 0.5)
        origin = np.array(geom.shoulder_centre, dtype=np.float64)
        return cls(origin=origin, resolution=float(resolution), half=half, r_min=r_min,
                   r_max=r_max)  # fmt: skip

    @property
    def side(self) -> int:
        """Voxels per axis, ``2n + 1``."""
        return 2 * self.half + 1

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(side, side, side)``."""
        return (self.side, self.side, self.side)

    @property
    def n_voxels(self) -> int:
        """Number of voxels, ``side³``."""
        return self.side**3

    def axis(self, k: int) -> NDArray[np.float64]:
        """Voxel centres [m] along root axis ``k`` (0, 1, 2 = x, y, z), shape (side,)."""
        steps = np.arange(self.side, dtype=np.float64) - self.half
        return np.asarray(self.origin[k] + self.resolution * steps)

    def centres(self, block: tuple[slice, slice, slice]) -> NDArray[np.float64]:
        """Centres [m] of the voxels of a block, C order over (x, y, z), shape (bx, by, bz, 3)."""
        ax = [self.axis(k)[block[k]] for k in range(3)]
        return np.stack(np.meshgrid(*ax, indexing="ij"), axis=-1)

    def in_reach(self, centres: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each voxel's cube meets the shell ``r_min ≤ |p − S| ≤ r_max``, shape (...,).

        Exact point-to-box distances: the nearest point of the cube is within ``r_max`` and
        the farthest beyond ``r_min`` (each with :data:`REACH_MARGIN`).
        """
        rel = np.abs(centres - self.origin)
        h = 0.5 * self.resolution
        near = np.sqrt((np.maximum(rel - h, 0.0) ** 2).sum(axis=-1))
        far = np.sqrt(((rel + h) ** 2).sum(axis=-1))
        return np.asarray((near <= self.r_max + REACH_MARGIN) & (far >= self.r_min - REACH_MARGIN))


def voxel_index(
    axes: Sequence[NDArray[np.float64]], resolution: float, point: Sequence[float],
    name: str = "point",
) -> tuple[int, int, int]:  # fmt: skip
    """Indices of the voxel holding ``point`` [m] on a grid of voxel centres ``axes`` (x, y, z).

    Used on a stored map (:func:`arm_ik.plots.voxel_at`) and, before a map is built, on its
    plan's grid, so that ``arm-ik capmap --sphere-at`` fails before the computation, not after.

    Raises:
        InvalidInputError: the point is not 3 finite numbers, or is outside the grid (the
            message names the argument ``name``).
    """
    values = np.asarray(point, dtype=np.float64)
    if values.shape != (3,) or not np.isfinite(values).all():
        raise InvalidInputError(name, "a finite root-frame point X Y Z [m]",
                                repr(list(point)))  # fmt: skip
    idx = []
    for d, v, axis in zip("xyz", values, axes, strict=True):
        i = int(np.rint((float(v) - axis[0]) / resolution))
        if not 0 <= i < axis.size:
            raise InvalidInputError(name, f"a point within the grid, {d} in "
                                    f"[{axis[0]:.3f}, {axis[-1]:.3f}] m", f"{d} = {v}")  # fmt: skip
        idx.append(i)
    return (idx[0], idx[1], idx[2])
