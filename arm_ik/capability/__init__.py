"""Exact capability maps: every voxel × every hand orientation, solved by the exact solver.

A cell (voxel × orientation) is reachable within the joint limits iff its feasible swivel set
is non-empty (:func:`arm_ik.analytic.swivel_partition`), and the measure of that set [rad] is a
dexterity index no sampled map has. The modules follow the data:

* :mod:`~arm_ik.capability.spec`: :class:`MapSpec`, the settings, and :class:`CapabilityMapError`;
* :mod:`~arm_ik.capability.grid`: :class:`VoxelGrid`, voxels around the shoulder and the reach test;
* :mod:`~arm_ik.capability.orientations`: :class:`OrientationSet`, super-Fibonacci SO(3) sets
  and Zacharias sets (approach directions × rolls), quaternions;
* :mod:`~arm_ik.capability.compute`: :func:`plan_map` and the pure per-chunk function
  :func:`compute_chunk`;
* :mod:`~arm_ik.capability.store`: the Zarr store, chunk records and resume (:class:`MapStore`),
  resource checks, :func:`load` and :func:`cell_pose`;
* :mod:`~arm_ik.capability.tasks`: :func:`~arm_ik.capability.tasks.map_chunk`, one chunk as a
  task (computed and written by its worker);
* :mod:`~arm_ik.capability.run`: the drivers :func:`build_map` / :func:`build_maps` (chunks as
  tasks on :mod:`arm_ik.cluster`) and their :class:`MapSummary`;
* :mod:`~arm_ik.capability.validate`: soundness, completeness, uniformity;
* :mod:`~arm_ik.capability.sampled`: the exact map against sampled maps at equal time.

xarray, zarr and dask are imported only when a map is written or read.
"""

from arm_ik.capability.compute import ChunkResult, MapPlan, compute_chunk, plan_map
from arm_ik.capability.grid import VoxelGrid
from arm_ik.capability.layout import cell_pose, load
from arm_ik.capability.orientations import OrientationSet
from arm_ik.capability.run import MapJob, MapSummary, build_map, build_maps
from arm_ik.capability.spec import CapabilityMapError, MapSpec

__all__ = [
    "CapabilityMapError",
    "ChunkResult",
    "MapJob",
    "MapPlan",
    "MapSpec",
    "MapSummary",
    "OrientationSet",
    "VoxelGrid",
    "build_map",
    "build_maps",
    "cell_pose",
    "compute_chunk",
    "load",
    "plan_map",
]
