"""The computation of a capability map: a plan, and one pure function per chunk.

:func:`plan_map` resolves a :class:`~arm_ik.capability.spec.MapSpec` on an arm into a
:class:`MapPlan` (voxel grid, orientation set, chunk layout). :func:`compute_chunk` maps
``(arm, plan, chunk index)`` to the chunk's arrays (:class:`ChunkResult`) and touches nothing
else, so a driver (:func:`arm_ik.capability.build_map`, or a Dask graph) can run chunks in any
order, on any worker, any number of times, and get the same bytes.

Per chunk (a block of voxels × every orientation):

1. voxels whose cube misses the reach shell (:meth:`VoxelGrid.in_reach`) are unreachable
   without solving;
2. in the others, cells whose wrist centre ``W = p + R c`` is farther than
   :data:`~arm_ik.capability.grid.REACH_MARGIN` outside ``[reach_min, reach_max]`` are
   unreachable without solving (the exact solver rejects them too; it would spend as long on
   each as on a reachable one);
3. the remaining cells go to :func:`arm_ik.analytic.swivel_partition` in batches of
   :data:`BATCH_POSES`: a cell is reachable within the joint limits iff its feasible swivel
   set is non-empty (isolated points included); its measure [rad] and the number of branches
   valid somewhere on the swivel circle are kept.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic import SwivelPartition, srs_geometry, swivel_partition
from arm_ik.capability.grid import REACH_MARGIN, VoxelGrid
from arm_ik.capability.orientations import (
    OrientationSet,
    approach_axis,
    super_fibonacci,
    zacharias,
)
from arm_ik.capability.spec import CapabilityMapError, MapSpec
from arm_ik.exceptions import InvalidInputError, NotSRSError
from arm_ik.model import Arm

CHUNK_CELLS = 1 << 17
"""Cells per chunk aimed at when ``chunk_voxels`` is not given (131,072)."""
BATCH_POSES = 1 << 15
"""Poses per :func:`~arm_ik.analytic.swivel_partition` call (bounds the temporaries)."""

CELL_DIMS = ("x", "y", "z", "orientation")
VOXEL_DIMS = ("x", "y", "z")
DIRECTION_DIMS = ("x", "y", "z", "direction")
VARIABLES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "reachable": (CELL_DIMS, "bool", "the cell's target is reachable within the joint limits"),
    "swivel_measure": (CELL_DIMS, "float32", "measure of the feasible swivel set [rad], 0…2π"),
    "n_branches": (CELL_DIMS, "uint8", "branches (of 8) valid at some swivel angle"),
    "in_reach": (VOXEL_DIMS, "bool", "the voxel's cube meets the reach shell (its cells were "
                 "solved; elsewhere every cell is unreachable)"),
    "reachability_index": (VOXEL_DIMS, "float32", "fraction of the voxel's orientations (of a "
                           "Zacharias set: of its directions) that are reachable"),
    "swivel_measure_mean": (VOXEL_DIMS, "float32", "mean swivel measure over the voxel's "
                            "orientations, unreachable ones counted as 0 [rad]"),
    "swivel_measure_max": (VOXEL_DIMS, "float32", "largest swivel measure in the voxel [rad]"),
    "direction_reachable": (DIRECTION_DIMS, "bool", "some roll about the approach direction is "
                            "reachable (Zacharias sets only)"),
}  # fmt: skip
"""Data variable → (dims, dtype, description) of a map."""
COUNTS = ("cells", "cells_solved", "cells_reachable", "voxels", "voxels_in_reach",
          "voxels_reachable")  # fmt: skip
"""The counts every chunk reports (summed into the map's summary)."""


@dataclass(frozen=True)
class MapPlan:
    """A spec resolved on an arm: grid, orientations, chunks.

    Attributes:
        spec: the settings.
        grid: the voxel grid.
        orientations: the orientation set.
        chunk_voxels: edge of a chunk's voxel block.
        shoulder: the shoulder centre [m], shape (3,).
        wrist_offset: the wrist centre in the tip frame [m], shape (3,).
        reach_min: smallest shoulder–wrist distance within the elbow limits [m].
        reach_max: largest shoulder–wrist distance within the elbow limits [m].
    """

    spec: MapSpec
    grid: VoxelGrid
    orientations: OrientationSet
    chunk_voxels: int
    shoulder: NDArray[np.float64]
    wrist_offset: NDArray[np.float64]
    reach_min: float
    reach_max: float

    @property
    def chunk_grid(self) -> tuple[int, int, int]:
        """Chunks per axis."""
        n = -(-self.grid.side // self.chunk_voxels)
        return (n, n, n)

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""
        return int(np.prod(self.chunk_grid))

    @property
    def n_cells(self) -> int:
        """Cells of the whole map, voxels × orientations."""
        return self.grid.n_voxels * len(self.orientations)

    def block(self, index: int) -> tuple[slice, slice, slice]:
        """Voxel slices of chunk ``index`` (C order over the chunk grid)."""
        if not 0 <= int(index) < self.n_chunks:
            raise InvalidInputError("index", f"a chunk index in 0..{self.n_chunks - 1}",
                                    repr(index))  # fmt: skip
        b, side = self.chunk_voxels, self.grid.side
        ijk = np.unravel_index(int(index), self.chunk_grid)
        return tuple(slice(int(i) * b, min((int(i) + 1) * b, side)) for i in ijk)  # type: ignore[return-value]


@dataclass(frozen=True)
class ChunkResult:
    """The arrays of one chunk, ready to be written.

    Attributes:
        index: the chunk index.
        block: its voxel slices.
        arrays: variable name → array over the block (see :data:`VARIABLES`).
        counts: the :data:`COUNTS` of the chunk.
        seconds: time spent computing it [s].
        solver_seconds: the part of it spent in the exact solver [s].
    """

    index: int
    block: tuple[slice, slice, slice]
    arrays: dict[str, NDArray[np.generic]]
    counts: dict[str, int]
    seconds: float
    solver_seconds: float = 0.0


def chunk_edge(n_orientations: int) -> int:
    """Edge of a voxel block holding about :data:`CHUNK_CELLS` cells (at least 1)."""
    return max(1, math.floor((CHUNK_CELLS / n_orientations) ** (1.0 / 3.0) + 1e-9))


def plan_map(arm: Arm, spec: MapSpec) -> MapPlan:
    """Resolve ``spec`` on ``arm`` (its ``model`` field is not re-read: ``arm`` is used).

    Raises:
        CapabilityMapError: the arm is not S-R-S (a capability map needs the exact solver).
    """
    try:
        geom = srs_geometry(arm)
    except NotSRSError as err:
        raise CapabilityMapError(
            f"capability maps need the exact S-R-S solver, and arm '{arm.name}' is not S-R-S "
            f"({err})"
        ) from None
    grid = VoxelGrid.around(geom, spec.resolution)
    axis = approach_axis(arm)
    if spec.orientations is not None:
        oset = super_fibonacci(spec.orientations, axis)
    else:
        oset = zacharias(int(spec.directions or 0), int(spec.rolls or 0), axis)
    edge = spec.chunk_voxels or chunk_edge(len(oset))
    return MapPlan(
        spec=spec, grid=grid, orientations=oset, chunk_voxels=min(edge, grid.side),
        shoulder=np.array(geom.shoulder_centre, dtype=np.float64),
        wrist_offset=np.array(geom.wrist_centre_in_tip, dtype=np.float64),
        reach_min=float(geom.reach_min), reach_max=float(geom.reach_max),
    )  # fmt: skip


_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)


def _summarise(
    part: SwivelPartition,
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.uint8]]:
    """``(feasible, measure, n_branches)`` of a partition, in three passes over its arrays.

    The same values as the partition's properties (tested cell by cell), which each recompute
    the gap widths: measure = total width of the gaps with a valid branch (padding has none);
    feasible = measure > 0 or a valid isolated point (widths are ≥ 0, so a positive sum means
    an open gap of positive width); n_branches = bits set in the OR of every mask.
    """
    breaks, gaps, points = part.breaks, part.gaps, part.points
    measure = np.where(gaps != 0, breaks[:, 1:] - breaks[:, :-1], 0.0).sum(axis=1)
    feasible = (measure > 0) | (points != 0).any(axis=1)
    masks = np.bitwise_or.reduce(gaps, axis=1) | np.bitwise_or.reduce(points, axis=1)
    return np.asarray(feasible), np.asarray(measure), _POPCOUNT[masks]


def compute_chunk(
    arm: Arm, plan: MapPlan, index: int, *, threads: int | None = None
) -> ChunkResult:
    """Every cell of chunk ``index``: a pure function of ``(arm, plan, index)``.

    Every pose is in the arm's root frame, whatever the arm's base (:meth:`Arm.in_root`).
    ``threads`` is passed to :func:`~arm_ik.analytic.swivel_partition` (``None``: the solver
    splits a large batch over every core); it changes no value.

    Returns:
        The chunk's arrays (shapes ``(bx, by, bz, M)``, ``(bx, by, bz)`` and, for a Zacharias
        set, ``(bx, by, bz, K)``) and counts.
    """
    start = time.perf_counter()
    block = plan.block(index)
    oset, grid = plan.orientations, plan.grid
    centres = grid.centres(block)
    shape = centres.shape[:3]
    m = len(oset)
    in_reach = grid.in_reach(centres)
    flat_reach = np.zeros(int(np.prod(shape)) * m, dtype=bool)
    flat_measure = np.zeros(flat_reach.size, dtype=np.float32)
    flat_branches = np.zeros(flat_reach.size, dtype=np.uint8)
    voxels = np.flatnonzero(in_reach)
    solved, solver_seconds = 0, 0.0
    if voxels.size:
        p = centres.reshape(-1, 3)[voxels]
        rc = oset.rotations @ plan.wrist_offset  # W − p for each orientation, (M, 3)
        dist = np.linalg.norm(p[:, None, :] + rc[None] - plan.shoulder, axis=2)
        cand = (dist >= plan.reach_min - REACH_MARGIN) & (dist <= plan.reach_max + REACH_MARGIN)
        vi, oi = np.nonzero(cand)
        solved = int(vi.size)
        cells = voxels[vi] * m + oi
        for s in range(0, solved, BATCH_POSES):
            sl = slice(s, s + BATCH_POSES)
            poses = np.zeros((cells[sl].size, 4, 4))
            poses[:, :3, :3] = oset.rotations[oi[sl]]
            poses[:, :3, 3] = p[vi[sl]]
            poses[:, 3, 3] = 1.0
            tic = time.perf_counter()
            part = swivel_partition(arm.in_root(), poses, threads=threads)  # root frame
            solver_seconds += time.perf_counter() - tic
            feasible, widths, n_branches = _summarise(part)
            flat_reach[cells[sl]] = feasible
            flat_measure[cells[sl]] = widths
            flat_branches[cells[sl]] = n_branches
    reachable = flat_reach.reshape(*shape, m)
    measure = flat_measure.reshape(*shape, m)
    arrays: dict[str, NDArray[np.generic]] = {
        "reachable": reachable,
        "swivel_measure": measure,
        "n_branches": flat_branches.reshape(*shape, m),
        "in_reach": in_reach,
    }
    if oset.directions is not None:
        per_dir = np.asarray(reachable.reshape(*shape, oset.n_directions, -1).any(axis=-1))
        arrays["direction_reachable"] = per_dir
        index_values = per_dir.mean(axis=-1)
    else:
        index_values = reachable.mean(axis=-1)
    arrays["reachability_index"] = index_values.astype(np.float32)
    arrays["swivel_measure_mean"] = measure.mean(axis=-1, dtype=np.float64).astype(np.float32)
    arrays["swivel_measure_max"] = measure.max(axis=-1, initial=np.float32(0.0))
    counts = {
        "cells": int(reachable.size), "cells_solved": solved,
        "cells_reachable": int(np.count_nonzero(reachable)), "voxels": int(in_reach.size),
        "voxels_in_reach": int(voxels.size),
        "voxels_reachable": int(np.count_nonzero(reachable.any(axis=-1))),
    }  # fmt: skip
    return ChunkResult(index=int(index), block=block, arrays=arrays, counts=counts,
                       seconds=time.perf_counter() - start,
                       solver_seconds=solver_seconds)  # fmt: skip
