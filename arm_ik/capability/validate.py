"""Checks of a capability map against independent answers (the numbers of ``docs/capability.md``).

* :func:`check_soundness`: random cells marked reachable are solved by
  ``solve(method="analytic")`` at :func:`~arm_ik.capability.cell_pose`, judged by Pinocchio FK;
* :func:`check_completeness`: random cells marked unreachable, among those whose wrist centre is
  within the reach (only the joint limits can rule them out), are given to the tuned DLS with
  random restarts, which must never succeed — a success is a bug to investigate, not a
  statistic, and is returned with its cell;
* :func:`orientation_uniformity`: covering radius of an orientation set, measured with random
  probes, against the volume bound and a random set of the same size.

Cells are sampled chunk by chunk (a seeded random key per eligible cell, the ``n`` smallest
kept), so a map is never loaded whole. The exact map against sampled maps at equal compute
time is :mod:`arm_ik.capability.sampled`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic import all_solutions, swivel_partition
from arm_ik.capability.layout import cell_pose
from arm_ik.capability.orientations import (
    OrientationSet,
    covering_bound,
    covering_radius,
    nearest_orientation,
    quaternion_to_matrix,
    uniform_quaternions,
)
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.solve import solve

if TYPE_CHECKING:
    import xarray as xr

SOUNDNESS_TOLERANCE = 1e-10
"""Largest Pinocchio-FK error [m, rad] a reachable cell's analytic solution may have."""
COMPLETENESS_BUDGET = 0.02
"""DLS time budget per cell [s] in :func:`check_completeness` (4× the tuned preset's 5 ms)."""
CELL_KINDS = ("reachable", "unreachable")


# --------------------------------------------------------------------------- sampling


def _blocks(ds: xr.Dataset) -> list[tuple[slice, slice, slice]]:
    b = int(ds.attrs["chunk_voxels"])
    side = ds.sizes["x"]
    starts = range(0, side, b)
    return [(slice(i, i + b), slice(j, j + b), slice(k, k + b))
            for i in starts for j in starts for k in starts]  # fmt: skip


def _wrist_in_reach(ds: xr.Dataset, block: tuple[slice, slice, slice]) -> NDArray[np.bool_]:
    """Whether each cell's wrist centre is within ``[reach_min, reach_max]``, (bx, by, bz, M)."""
    quat = np.stack([np.asarray(ds[f"quat_{c}"].values) for c in "xyzw"], axis=1)
    rc = quaternion_to_matrix(quat) @ np.asarray(ds.attrs["wrist_centre_in_tip_m"])
    ax = [np.asarray(ds[d].values)[block[k]] for k, d in enumerate("xyz")]
    p = np.stack(np.meshgrid(*ax, indexing="ij"), axis=-1)
    dist = np.linalg.norm(p[..., None, :] + rc - np.asarray(ds.attrs["shoulder_centre_m"]), axis=-1)
    return np.asarray((dist >= ds.attrs["reach_min_m"]) & (dist <= ds.attrs["reach_max_m"]))


def sample_cells(ds: xr.Dataset, n: int, *, kind: str = "reachable",
                 seed: int = 0) -> NDArray[np.int64]:  # fmt: skip
    """``n`` distinct random cells ``(ix, iy, iz, io)`` of a kind, shape (≤ n, 4), sorted.

    Args:
        ds: a map (:func:`~arm_ik.capability.load`).
        n: how many (fewer when fewer exist).
        kind: ``"reachable"``, or ``"unreachable"``: unreachable cells whose wrist centre is
            within ``[reach_min, reach_max]`` of the shoulder (the distance alone allows them).
        seed: seed of the sample.
    """
    if kind not in CELL_KINDS:
        raise InvalidInputError("kind", f"one of {CELL_KINDS}", repr(kind))
    keys = np.empty(0)
    cells = np.empty((0, 4), dtype=np.int64)
    for c, block in enumerate(_blocks(ds)):
        reach = np.asarray(ds["reachable"].isel(x=block[0], y=block[1], z=block[2]).values)
        eligible = reach if kind == "reachable" else ~reach & _wrist_in_reach(ds, block)
        found = np.argwhere(eligible)
        if not found.size:
            continue
        found[:, :3] += [s.start for s in block]
        keys = np.concatenate([keys, np.random.default_rng([seed, c]).random(len(found))])
        cells = np.concatenate([cells, found])
        if keys.size > n:
            keep = np.argpartition(keys, n)[:n]
            keys, cells = keys[keep], cells[keep]
    order = np.lexsort(cells.T[::-1])
    return np.asarray(cells[order], dtype=np.int64)


def cell_poses(ds: xr.Dataset, cells: NDArray[np.int64]) -> NDArray[np.float64]:
    """:func:`~arm_ik.capability.cell_pose` of each cell (N, 4), shape (N, 4, 4)."""
    return np.array([cell_pose(ds, *(int(v) for v in c)) for c in cells]).reshape(-1, 4, 4)


# --------------------------------------------------------------------------- soundness


@dataclass(frozen=True)
class SoundnessReport:
    """Reachable cells solved by ``solve(method="analytic")``.

    Attributes:
        cells: the cells checked, shape (N, 4).
        success: the solve succeeded with both errors ≤ ``tolerance``, shape (N,).
        position_error: Pinocchio FK error [m], shape (N,).
        orientation_error: Pinocchio FK error [rad], shape (N,).
        tolerance: the bound on both errors.
    """

    cells: NDArray[np.int64]
    success: NDArray[np.bool_]
    position_error: NDArray[np.float64]
    orientation_error: NDArray[np.float64]
    tolerance: float

    @property
    def failures(self) -> NDArray[np.int64]:
        """The cells that failed, shape (F, 4)."""
        return np.asarray(self.cells[~self.success])


def check_soundness(arm: Arm, ds: xr.Dataset, n: int = 1000, *, seed: int = 0,
                    tolerance: float = SOUNDNESS_TOLERANCE) -> SoundnessReport:  # fmt: skip
    """Solve ``n`` random reachable cells with the analytic solver and judge them by FK."""
    cells = sample_cells(ds, n, kind="reachable", seed=seed)
    poses = cell_poses(ds, cells)
    res = solve(arm.in_root(), poses, "analytic", position_tolerance=tolerance,
                orientation_tolerance=tolerance)  # fmt: skip
    pos, ori = np.asarray(res.position_error), np.asarray(res.orientation_error)
    ok = np.asarray(res.success) & (pos <= tolerance) & (ori <= tolerance)
    return SoundnessReport(cells, ok, pos, ori, tolerance)


# --------------------------------------------------------------------------- completeness


@dataclass(frozen=True)
class CompletenessReport:
    """Unreachable cells given to DLS with restarts.

    Attributes:
        cells: the cells checked, shape (N, 4).
        success: DLS reached the cell's pose within the judge's tolerances and the joint limits,
            shape (N,) — every True is a cell the map got wrong, or a tolerance effect to explain.
        q: DLS's configuration [rad], shape (N, 7).
        position_error: [m], shape (N,). orientation_error: [rad], shape (N,).
        seconds: DLS wall time [s].
        options: the DLS options used.
    """

    cells: NDArray[np.int64]
    success: NDArray[np.bool_]
    q: NDArray[np.float64]
    position_error: NDArray[np.float64]
    orientation_error: NDArray[np.float64]
    seconds: float
    options: dict[str, Any] = field(default_factory=dict)
    diagnoses: list[Diagnosis] = field(default_factory=list)

    @property
    def bugs(self) -> list[Diagnosis]:
        """The successes the exact solver cannot explain (its own answer is inconsistent)."""
        return [d for d in self.diagnoses if not d.explained]


@dataclass(frozen=True)
class Diagnosis:
    """Why a solver reached a cell the map marks unreachable.

    A configuration ``q`` within the limits reaches the cell within the judge's tolerances. The
    exact solver is consistent when ``FK(q)`` (reachable by construction) is feasible by
    :func:`~arm_ik.analytic.swivel_partition` while the cell's own pose is not: the cell is then
    unreachable exactly, but within the tolerances of a reachable pose — a tolerance effect.

    Attributes:
        cell: ``(ix, iy, iz, io)``.
        q: the configuration found [rad], shape (7,).
        position_error: [m]. orientation_error: [rad].
        reached_pose_feasible: whether ``FK(q)`` is feasible for the exact solver.
        violation: smallest joint-limit violation [rad] of any branch at any swivel for the
            cell's pose (a sampled upper bound of it, see :func:`smallest_limit_violation`).
        joints: 1-based joints that violate their limits there.
    """

    cell: tuple[int, int, int, int]
    q: NDArray[np.float64]
    position_error: float
    orientation_error: float
    reached_pose_feasible: bool
    violation: float
    joints: tuple[int, ...]

    @property
    def explained(self) -> bool:
        """A tolerance effect: ``FK(q)`` is feasible, the cell's pose misses the limits."""
        return self.reached_pose_feasible and self.violation > 0.0


def smallest_limit_violation(arm: Arm, pose: NDArray[np.float64], *,
                             samples: int = 200_001) -> tuple[float, tuple[int, ...]]:  # fmt: skip
    """Smallest joint-limit violation [rad] over every branch and swivel, and its joints.

    Evaluated on ``samples`` swivels over the circle, refined ±2e-5 rad around every breakpoint
    of the pose's partition (where a joint meets a limit), each joint's distance to its range
    taken modulo 2π. A value > 0 is an upper bound of the true minimum; ``swivel_partition``
    decides feasibility, this measures how far from feasible a pose is.
    """
    arm = arm.in_root()
    part = swivel_partition(arm, pose)
    breaks = part.breaks[0][~np.isnan(part.breaks[0])]
    grid = np.concatenate([np.linspace(-np.pi, np.pi, samples)]
                          + [b + np.linspace(-2e-5, 2e-5, 4001) for b in breaks])  # fmt: skip
    sol = all_solutions(arm, pose[None], grid[None])
    q = sol.q[0]  # (M, 8, 7)
    excess = np.full(q.shape, np.inf)
    for turn in (-1.0, 0.0, 1.0):
        shifted = q + 2.0 * np.pi * turn
        excess = np.minimum(excess, np.maximum(np.maximum(arm.lower - shifted,
                                                          shifted - arm.upper), 0.0))  # fmt: skip
    worst = np.where(sol.exists[0], excess.max(axis=-1), np.inf)
    i, b = np.unravel_index(int(np.argmin(worst)), worst.shape)
    joints = tuple(int(j) + 1 for j in np.flatnonzero(excess[i, b] > 0))
    return float(worst[i, b]), joints


def diagnose(arm: Arm, ds: xr.Dataset, cell: NDArray[np.int64], q: NDArray[np.float64],
             position_error: float, orientation_error: float, *,
             samples: int = 200_001) -> Diagnosis:  # fmt: skip
    """The :class:`Diagnosis` of a cell marked unreachable that ``q`` reaches."""
    arm = arm.in_root()
    pose = cell_pose(ds, *(int(v) for v in cell))
    reached = bool(swivel_partition(arm, arm.fk(q)).feasible[0])
    violation, joints = smallest_limit_violation(arm, pose, samples=samples)
    return Diagnosis(cell=tuple(int(v) for v in cell), q=np.asarray(q),  # type: ignore[arg-type]
                     position_error=float(position_error),
                     orientation_error=float(orientation_error),
                     reached_pose_feasible=reached, violation=violation, joints=joints)  # fmt: skip


def check_completeness(arm: Arm, ds: xr.Dataset, n: int = 2000, *, seed: int = 0,
                       time_budget: float = COMPLETENESS_BUDGET,
                       workers: int = 1) -> CompletenessReport:  # fmt: skip
    """Give ``n`` random unreachable cells (wrist centre within reach) to tuned DLS with restarts.

    DLS uses the ``"tuned"`` preset (full steps, λ = 1e-6, joint limits kept, up to 500 random
    restarts) with ``time_budget`` per cell, and is judged by the common rule (1e-5 m, 1e-5 rad,
    within the limits).
    """
    cells = sample_cells(ds, n, kind="unreachable", seed=seed)
    poses = cell_poses(ds, cells)
    options: dict[str, Any] = {"preset": "tuned", "time_budget": time_budget, "workers": workers}
    start = time.perf_counter()
    res = solve(arm.in_root(), poses, "dls", **options)
    seconds = time.perf_counter() - start
    q, pos, ori = (
        np.asarray(res.q),
        np.asarray(res.position_error),
        np.asarray(res.orientation_error),
    )
    found = [diagnose(arm, ds, cells[i], q[i], pos[i], ori[i]) for i in np.flatnonzero(res.success)]
    return CompletenessReport(cells=cells, success=np.asarray(res.success), q=q,
                              position_error=pos, orientation_error=ori, seconds=seconds,
                              options=options, diagnoses=found)  # fmt: skip


# --------------------------------------------------------------------------- uniformity


@dataclass(frozen=True)
class UniformityReport:
    """How evenly an orientation set covers SO(3).

    Attributes:
        n: rotations in the set.
        covering_radius: largest angle [rad] from a probe to its nearest rotation of the set
            (a lower estimate of the true covering radius, from ``probes`` random probes).
        mean_distance: mean of those angles [rad].
        bound: smallest covering radius any ``n`` rotations can have [rad]
            (:func:`~arm_ik.capability.orientations.covering_bound`).
        random_covering_radius: the same measure for ``n`` Haar-random rotations [rad].
        smallest_cell: volume of the smallest Voronoi cell (orientation bin) of the set, as a
            multiple of ``1 / n`` of SO(3) (1 for equal bins), estimated from the probes.
        largest_cell: the same for the largest bin.
        probes: number of probes.
    """

    n: int
    covering_radius: float
    mean_distance: float
    bound: float
    random_covering_radius: float
    smallest_cell: float
    largest_cell: float
    probes: int

    @property
    def ratio(self) -> float:
        """Covering radius / bound (1 is optimal)."""
        return self.covering_radius / self.bound


def orientation_uniformity(oset: OrientationSet, *, probes: int = 200_000,
                           seed: int = 0) -> UniformityReport:  # fmt: skip
    """Measure the covering radius of ``oset`` with Haar-random probes (seeded)."""
    rng = np.random.default_rng(seed)
    probe = uniform_quaternions(probes, rng)
    dist = covering_radius(oset.quaternions, probe)
    counts = np.bincount(nearest_orientation(oset.quaternions, probe), minlength=len(oset))
    share = counts * len(oset) / probes
    random_set = uniform_quaternions(len(oset), rng)
    return UniformityReport(n=len(oset), covering_radius=float(dist.max()),
                            mean_distance=float(dist.mean()), bound=covering_bound(len(oset)),
                            random_covering_radius=float(covering_radius(random_set, probe).max()),
                            smallest_cell=float(share.min()), largest_cell=float(share.max()),
                            probes=probes)  # fmt: skip
