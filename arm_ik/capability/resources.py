"""What a capability map needs before it is built: memory while in flight, disk once written.

The estimate comes from the grid and the counts alone (nothing is built); the driver
(:mod:`arm_ik.capability.run`) refuses a job larger than the machine's memory or disk before
anything is written (:func:`arm_ik.sweep.integrity.check_resources`).
"""

from __future__ import annotations

from dataclasses import dataclass

from arm_ik.analytic import srs_geometry
from arm_ik.capability.compute import BATCH_POSES, chunk_edge
from arm_ik.capability.grid import VoxelGrid
from arm_ik.capability.spec import CapabilityMapError, MapSpec
from arm_ik.exceptions import NotSRSError
from arm_ik.model import Arm

CELL_WORKING_BYTES = 64
"""Working memory per cell of a chunk in flight [bytes] (its arrays and reach tests)."""
BATCH_WORKING_BYTES = 1536
"""Peak working memory per pose of one :func:`swivel_partition` batch [bytes]; measured with
tracemalloc: 42 MB for a chunk of 102,400 human-left cells (88,600 solved, batches of 32,768),
i.e. about 1,270 bytes per batch pose."""


@dataclass(frozen=True)
class ResourceEstimate:
    """What a map needs: memory while it is built, disk once written (upper bounds).

    Attributes:
        voxels: voxels of the grid.
        cells: voxels × orientations.
        memory: peak memory [bytes] (chunks in flight, batches, orientation set).
        disk: uncompressed size of every variable [bytes] (Zarr compresses it).
    """

    voxels: int
    cells: int
    memory: float
    disk: float

    def describe(self) -> str:
        """E.g. ``"117,649 voxels × 200 orientations = 23,529,800 cells"``."""
        per = self.cells // max(self.voxels, 1)
        return f"{self.voxels:,} voxels × {per:,} orientations = {self.cells:,} cells"


def estimate_resources(arm: Arm, spec: MapSpec, *, workers: int = 1) -> ResourceEstimate:
    """Memory and disk a map needs, from the grid and the counts alone (nothing is built).

    Raises:
        CapabilityMapError: the arm is not S-R-S.
    """
    try:
        geom = srs_geometry(arm)
    except NotSRSError as err:
        raise CapabilityMapError(
            f"capability maps need the exact S-R-S solver, and arm '{arm.name}' is not S-R-S "
            f"({err})"
        ) from None
    grid = VoxelGrid.around(geom, spec.resolution)
    m = spec.n_orientations
    edge = min(spec.chunk_voxels or chunk_edge(m), grid.side)
    chunk_cells = edge**3 * m
    in_flight = 2 * workers + 1  # computing, queued and being written
    memory = (in_flight * chunk_cells * CELL_WORKING_BYTES
              + workers * min(chunk_cells, BATCH_POSES) * BATCH_WORKING_BYTES
              + m * 8 * (4 + 9 + 3 + 6) + 3 * grid.side * 8)  # fmt: skip
    k = int(spec.directions or 0)
    disk = grid.n_voxels * (m * (1 + 4 + 1) + 13 + k) + m * 8 * 9
    return ResourceEstimate(voxels=grid.n_voxels, cells=grid.n_voxels * m, memory=float(memory),
                            disk=float(disk))  # fmt: skip
