"""The exact capability map against sampled maps at equal compute time (one core each).

:func:`compare_sampled_maps` builds the exact map of a spec on one thread, then gives its time
to an FK-sampled map (uniform ``q`` within the limits, Pinocchio FK, the tip binned into the same
voxels and the nearest orientation — RM4D/Zacharias style) and to a DLS-built map on a coarse
grid, and records the truly reachable cells each has found along time, and the cells the
FK-sampled map marks that are not reachable at their own pose. It holds one boolean per cell
(a validation tool for maps up to ~10^8 cells). The numbers are in ``docs/capability.md`` §6.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.capability.compute import MapPlan, compute_chunk, plan_map
from arm_ik.capability.orientations import matrix_to_quaternion, nearest_orientation
from arm_ik.capability.spec import MapSpec
from arm_ik.model import Arm
from arm_ik.solve import solve


@dataclass(frozen=True)
class SampledComparison:
    """The exact map against sampled maps at equal compute time (one core).

    Attributes:
        truly_reachable: reachable cells of the exact map.
        exact_seconds: time of the exact map [s] (every chunk, one thread).
        budget: time given to each sampled map [s].
        curves: method → (seconds, truly reachable cells found) along its run.
        fk_samples: configurations drawn by the FK-sampled map.
        fk_false: cells the FK-sampled map marks that are not reachable at their centre pose
            (a sample elsewhere in the voxel or orientation bin reached them).
        fk_false_curve: (seconds, such cells) along its run.
        dls_cells: cells the DLS map tried.
        dls_false: DLS successes on cells the exact map marks unreachable (each to diagnose).
        dls_false_cells: those cells ``(ix, iy, iz, io)`` with DLS's configuration, position and
            orientation errors.
        dls_stride: the DLS map's coarse grid takes every ``dls_stride``-th voxel per axis.
    """

    truly_reachable: int
    exact_seconds: float
    budget: float
    curves: dict[str, tuple[list[float], list[int]]]
    fk_samples: int
    fk_false: int
    fk_false_curve: tuple[list[float], list[int]]
    dls_cells: int
    dls_false: int
    dls_stride: int
    dls_false_cells: list[tuple[NDArray[np.int64], NDArray[np.float64], float, float]] = field(
        default_factory=list)  # fmt: skip

    def found(self, method: str) -> float:
        """Fraction of the truly reachable cells ``method`` found within the budget."""
        seconds, found = self.curves[method]
        within = [f for s, f in zip(seconds, found, strict=True) if s <= self.budget + 1e-9]
        return (within[-1] if within else 0) / max(self.truly_reachable, 1)


EXACT, FK_SAMPLED, DLS_MAP = "exact (this map)", "FK-sampled (RM4D style)", "DLS on a coarse grid"


def compare_sampled_maps(arm: Arm, spec: MapSpec, *, budget: float | None = None, seed: int = 0,
                         dls_stride: int = 2, fk_batch: int = 5000,
                         dls_batch: int = 16) -> SampledComparison:  # fmt: skip
    """Build the exact map of ``spec`` in memory, then two sampled maps in the same time.

    Args:
        arm: the arm.
        spec: the map (its cells are the bins of the sampled maps).
        budget: time per sampled map [s] (default: the exact map's own time).
        seed: seed of the FK samples and of the DLS cell order.
        dls_stride: the DLS map tries the cells of every ``dls_stride``-th voxel per axis
            (through the shoulder), in random order; it is given the exact reach test too.
        fk_batch: configurations per FK batch.
        dls_batch: cells per DLS call.
    """
    arm = arm.in_root()  # cells are in the root frame
    plan = plan_map(arm, spec)
    grid, m = plan.grid, len(plan.orientations)
    truth = np.zeros(plan.n_cells, dtype=bool)
    in_reach = np.zeros(grid.shape, dtype=bool)
    exact_t, exact_f, total = [0.0], [0], 0
    for i in range(plan.n_chunks):
        res = compute_chunk(arm, plan, i, threads=1)  # one core, like the samplers
        bx, by, bz = res.block
        flat = np.ravel_multi_index(np.meshgrid(*(np.arange(grid.side)[s] for s in res.block),
                                                indexing="ij"), grid.shape)  # fmt: skip
        truth.reshape(-1, m)[flat.ravel()] = res.arrays["reachable"].reshape(-1, m)
        in_reach[bx, by, bz] = res.arrays["in_reach"]
        total += res.counts["cells_reachable"]
        exact_t.append(exact_t[-1] + res.seconds)
        exact_f.append(total)
    limit = exact_t[-1] if budget is None else float(budget)
    curves: dict[str, tuple[list[float], list[int]]] = {EXACT: (exact_t, exact_f)}
    fk_t, fk_f, fk_wrong, samples = _fk_sampled(arm, plan, truth, limit, seed, fk_batch)
    curves[FK_SAMPLED] = (fk_t, fk_f)
    dls_t, dls_f, tried, wrong = _dls_map(arm, plan, truth, in_reach, limit, seed, dls_stride,
                                          dls_batch)  # fmt: skip
    curves[DLS_MAP] = (dls_t, dls_f)
    return SampledComparison(truly_reachable=total, exact_seconds=exact_t[-1], budget=limit,
                             curves=curves, fk_samples=samples, fk_false=fk_wrong[-1],
                             fk_false_curve=(fk_t, fk_wrong), dls_cells=tried,
                             dls_false=len(wrong), dls_stride=dls_stride,
                             dls_false_cells=wrong)  # fmt: skip


def _fk_sampled(arm: Arm, plan: MapPlan, truth: NDArray[np.bool_], limit: float, seed: int,
                batch: int) -> tuple[list[float], list[int], list[int], int]:  # fmt: skip
    grid, quats, m = plan.grid, plan.orientations.quaternions, len(plan.orientations)
    hit = np.zeros(truth.size, dtype=bool)
    rng = np.random.default_rng(seed)
    times, found, wrong, count, samples = [0.0], [0], [0], 0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < limit:
        poses = arm.fk(arm.random_q(batch, rng))
        idx = np.rint((poses[:, :3, 3] - grid.origin) / grid.resolution).astype(np.int64)
        idx += grid.half
        inside = np.all((idx >= 0) & (idx < grid.side), axis=1)
        orient = nearest_orientation(quats, matrix_to_quaternion(poses[inside, :3, :3]))
        cells = np.ravel_multi_index(idx[inside].T, grid.shape) * m + orient
        new = np.unique(cells[~hit[cells]])
        hit[new] = True
        count += int(np.count_nonzero(truth[new]))
        samples += batch
        times.append(time.perf_counter() - start)
        found.append(count)
        wrong.append(wrong[-1] + int(new.size) - int(np.count_nonzero(truth[new])))
    return times, found, wrong, samples


def _dls_map(arm: Arm, plan: MapPlan, truth: NDArray[np.bool_], in_reach: NDArray[np.bool_],
             limit: float, seed: int, stride: int,
             batch: int) -> tuple[list[float], list[int], int, list[Any]]:  # fmt: skip
    grid, oset = plan.grid, plan.orientations
    m = len(oset)
    on = (np.arange(grid.side) - grid.half) % stride == 0
    coarse = in_reach & on[:, None, None] & on[None, :, None] & on[None, None, :]
    voxels = np.flatnonzero(coarse)
    centres = grid.origin + grid.resolution * (np.argwhere(coarse) - grid.half)
    wrist = centres[:, None, :] + oset.rotations @ plan.wrist_offset - plan.shoulder
    dist = np.linalg.norm(wrist, axis=-1)
    vi, oi = np.nonzero((dist >= plan.reach_min) & (dist <= plan.reach_max))
    order = np.random.default_rng(seed).permutation(vi.size)
    vi, oi = vi[order], oi[order]
    times, found, count, tried = [0.0], [0], 0, 0
    wrong: list[Any] = []
    start = time.perf_counter()
    while time.perf_counter() - start < limit and tried < vi.size:
        sl = slice(tried, tried + batch)
        poses = np.tile(np.eye(4), (len(vi[sl]), 1, 1))
        poses[:, :3, :3] = oset.rotations[oi[sl]]
        poses[:, :3, 3] = centres[vi[sl]]
        res = solve(arm, poses, "dls")
        ok = np.asarray(res.success)
        cells = voxels[vi[sl]] * m + oi[sl]
        count += int(np.count_nonzero(ok & truth[cells]))
        for j in np.flatnonzero(ok & ~truth[cells]):
            cell = np.array([*np.unravel_index(voxels[vi[sl]][j], grid.shape), oi[sl][j]])
            wrong.append((cell, np.asarray(res.q[j]), float(res.position_error[j]),
                          float(res.orientation_error[j])))  # fmt: skip
        tried += len(cells)
        times.append(time.perf_counter() - start)
        found.append(count)
    return times, found, tried, wrong
