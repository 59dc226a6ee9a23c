"""The compiled path of the exact solver: per-arm constants, batch calls, threads, :class:`Solver`.

The numba kernels (:mod:`arm_ik.analytic.kernels`) take the arm as a few flat arrays,
:class:`ArmConstants`, packed once per arm from its :class:`~arm_ik.analytic.geometry.SRSGeometry`
and cached on it. The batch functions here split large batches across threads (the kernels
release the GIL; every target is computed alone, so the result does not depend on the thread
count) and trim the fixed-width kernel outputs. numba is imported on the first call, not when
:mod:`arm_ik` is imported; compiled kernels are cached on disk (next to the package, or in the
user's cache directory when that is read-only), so only the first run on a machine compiles.
"""

from __future__ import annotations

import math
import os
import weakref
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.analytic.euler import euler_constants
from arm_ik.analytic.geometry import EulerAxes, SRSGeometry, srs_geometry
from arm_ik.analytic.limits import covers_circle
from arm_ik.analytic.swivel import equations
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.pose import as_poses

THREADS_ABOVE = 20_000
"""Batches of at least this many targets are split across every core by default."""
TASK_TARGETS = 4096
"""Targets per thread task."""
PARTITION_WIDTH = 64
"""Breakpoints per target a partition is first written with (the human arms have 2–40)."""

_CACHE: weakref.WeakKeyDictionary[Arm, ArmConstants] = weakref.WeakKeyDictionary()


_KERNELS: list[ModuleType] = []


def kernels() -> ModuleType:
    """The kernel module (imports numba, and loads or compiles the kernels, on first use)."""
    if not _KERNELS:
        from arm_ik.analytic import kernels as module

        _KERNELS.append(module)
    return _KERNELS[0]


@dataclass(frozen=True, eq=False)
class ArmConstants:
    """An arm's constants as the kernels take them (layouts: :mod:`arm_ik.analytic.kernels`).

    Attributes:
        geo: the arm's geometry, shape (G_SIZE,).
        joints: the two spherical joints (shoulder, wrist), shape (2, J_SIZE).
        limits: per joint: lower, upper [rad], bounded, covers the circle; shape (7, 4).
        equations: breakpoint equations ``vec · form = const``, shape (2, 2, EQ_MAX, 4).
        n_equations: how many of each, shape (2, 2).
        axes: home joint axes, shape (7, 3).
    """

    geo: NDArray[np.float64]
    joints: NDArray[np.float64]
    limits: NDArray[np.float64]
    equations: NDArray[np.float64]
    n_equations: NDArray[np.int64]
    axes: NDArray[np.float64]

    @property
    def args(self) -> tuple[NDArray[Any], ...]:
        """``(geo, joints, limits, equations, n_equations)``, the kernels' first arguments."""
        return self.geo, self.joints, self.limits, self.equations, self.n_equations


def _joint_row(k: ModuleType, ax: EulerAxes, rotation_tip_home: NDArray[np.float64]) -> Any:
    row = np.zeros(k.J_SIZE)
    consts = euler_constants(ax)
    row[k.J_A : k.J_A + 3], row[k.J_B : k.J_B + 3] = ax.a, ax.b
    row[k.J_C : k.J_C + 3], row[k.J_N : k.J_N + 3] = ax.c, ax.n
    row[k.J_K0], row[k.J_RHO], row[k.J_G] = ax.k0, ax.rho, ax.g
    row[k.J_MP], row[k.J_MM], row[k.J_DEF] = ax.m_plus, ax.m_minus, ax.default_first
    row[k.J_CG], row[k.J_SG] = math.cos(ax.g), math.sin(ax.g)
    row[k.J_DC : k.J_DC + 18] = consts.dc.ravel()
    row[k.J_DN : k.J_DN + 39] = consts.dn.ravel()
    row[k.J_MA : k.J_MA + 6] = consts.ma.ravel()
    row[k.J_NEAR] = math.acos(min(max(ax.k0 + ax.rho, -1.0), 1.0))
    row[k.J_FAR] = math.acos(min(max(ax.k0 - ax.rho, -1.0), 1.0))
    row[k.J_MRC : k.J_MRC + 3] = rotation_tip_home.T @ ax.c
    row[k.J_MRN : k.J_MRN + 3] = rotation_tip_home.T @ ax.n
    return row


def _pack(geom: SRSGeometry) -> ArmConstants:
    k = kernels()
    geo = np.zeros(k.G_SIZE)
    geo[k.G_S : k.G_S + 3] = geom.shoulder_centre
    geo[k.G_WC : k.G_WC + 3] = geom.wrist_centre_in_tip
    geo[k.G_ASQ], geo[k.G_RHO], geo[k.G_GAMMA] = geom.reach_sq
    geo[k.G_RMIN], geo[k.G_RMAX] = geom.reach_min, geom.reach_max
    geo[k.G_SPLIT : k.G_SPLIT + 9] = geom.elbow_split.ravel()
    geo[k.G_OMEGA : k.G_OMEGA + 3] = geom.elbow_axis
    geo[k.G_ECROSS : k.G_ECROSS + 3] = geom.elbow_cross
    geo[k.G_REF : k.G_REF + 3] = geom.reference
    geo[k.G_FALLBACK : k.G_FALLBACK + 3] = geom.reference_fallback
    geo[k.G_MR : k.G_MR + 9] = geom.rotation_tip_home.ravel()
    joints = np.stack([_joint_row(k, geom.shoulder, geom.rotation_tip_home),
                       _joint_row(k, geom.wrist, geom.rotation_tip_home)])  # fmt: skip
    limits = np.zeros((7, 4))
    limits[:, 0], limits[:, 1] = geom.lower, geom.upper
    limits[:, 2] = geom.bounded
    limits[:, 3] = [covers_circle(geom, j) for j in range(7)]
    eqs = np.zeros((2, 2, k.EQ_MAX, 4))
    neq = np.zeros((2, 2), dtype=np.int64)
    for part, ax in enumerate((geom.shoulder, geom.wrist)):
        vec_c, const_c, vec_a, const_a = equations(geom, ax)
        for kind, (vec, const) in enumerate(((vec_c, const_c), (vec_a, const_a))):
            neq[part, kind] = vec.shape[1]
            eqs[part, kind, : vec.shape[1], :3] = vec.T
            eqs[part, kind, : vec.shape[1], 3] = const
    out = ArmConstants(geo, joints, limits, eqs, neq, np.ascontiguousarray(geom.axes))
    for arr in (out.geo, out.joints, out.limits, out.equations, out.n_equations, out.axes):
        arr.setflags(write=False)
    return out


def arm_constants(arm: Arm) -> ArmConstants:
    """The kernels' constants of ``arm``, packed once and cached on the arm."""
    cached = _CACHE.get(arm)
    if cached is None:
        cached = _CACHE[arm] = _pack(srs_geometry(arm))
    return cached


def thread_count(n: int, threads: int | None) -> int:
    """Threads for a batch of ``n`` targets: ``threads``, or every core for a large batch.

    Raises:
        InvalidInputError: ``threads`` is not a positive integer or ``None``.
    """
    if threads is None:
        return (os.cpu_count() or 1) if n >= THREADS_ABOVE else 1
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise InvalidInputError("threads", "a positive integer or None (automatic)", repr(threads))
    return int(threads)


def _run(n: int, threads: int, task: Callable[[slice], None]) -> None:
    """Call ``task`` on consecutive slices of ``range(n)``, on ``threads`` threads."""
    if threads <= 1 or n <= TASK_TARGETS:
        task(slice(0, n))
        return
    slices = [slice(i, min(i + TASK_TARGETS, n)) for i in range(0, n, TASK_TARGETS)]
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for future in [pool.submit(task, s) for s in slices]:
            future.result()


def solve(
    arm: Arm,
    poses: NDArray[np.float64],
    seeds: NDArray[np.float64] | None,
    tolerance: float,
    threads: int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int8], NDArray[np.float64], NDArray[np.int64]]:
    """The compiled :func:`~arm_ik.analytic.solver.solve_analytic` core.

    Args:
        arm: the arm (root frame).
        poses: validated targets in the root frame, shape (N, 4, 4).
        seeds: seed configurations [rad], shape (N, 7) or (1, 7), or ``None`` (centre policy).
        tolerance: the judge's position tolerance [m].
        threads: see :func:`thread_count`.

    Returns:
        ``(q (N, 7), code (N,), swivel (N,), branch (N,))``.
    """
    k, c = kernels(), arm_constants(arm)
    n = poses.shape[0]
    q = np.empty((n, 7))
    code = np.empty(n, dtype=np.int8)
    phi = np.empty(n)
    branch = np.empty(n, dtype=np.int64)
    use_seed = seeds is not None
    sd = np.zeros((1, 7)) if seeds is None else np.ascontiguousarray(seeds, dtype=np.float64)
    poses = np.ascontiguousarray(poses, dtype=np.float64)

    def task(s: slice) -> None:
        seed_s = sd if sd.shape[0] == 1 else sd[s]
        k.solve_batch(*c.args, c.axes, poses[s], seed_s, use_seed, float(tolerance), q[s],
                      code[s], phi[s], branch[s])  # fmt: skip

    count = thread_count(n, threads)
    if n <= TASK_TARGETS:  # one task: no slicing, no pool
        k.solve_batch(*c.args, c.axes, poses, sd, use_seed, float(tolerance), q, code, phi,
                      branch)  # fmt: skip
    else:
        _run(n, count, task)
    return q, code, phi, branch


def partition(
    arm: Arm, poses: NDArray[np.float64], *, in_reach_only: bool = True, threads: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.uint8], NDArray[np.uint8]]:
    """The compiled :func:`~arm_ik.analytic.feasible.swivel_partition` arrays, trimmed.

    Written :data:`PARTITION_WIDTH` wide (the few targets with more breakpoints run again at
    the kernels' maximum), so memory is ~0.6 kB per target, not 2.6 kB.

    Returns:
        ``(breaks (N, K), gaps (N, K − 1), points (N, K))`` with K the largest count.
    """
    k, c = kernels(), arm_constants(arm)
    poses = np.ascontiguousarray(poses, dtype=np.float64)

    def run(targets: NDArray[np.float64], width: int) -> tuple[NDArray[Any], ...]:
        n = targets.shape[0]
        out = (np.empty((n, width)), np.empty((n, width), dtype=np.uint8),
               np.empty((n, width), dtype=np.uint8), np.empty(n, dtype=np.int64))  # fmt: skip

        def task(s: slice) -> None:
            k.partition_batch(*c.args, targets[s], out[0][s], out[1][s], out[2][s], out[3][s],
                              in_reach_only)  # fmt: skip

        _run(n, thread_count(n, threads), task)
        return out

    breaks, gaps, points, count = run(poses, PARTITION_WIDTH)
    wide = np.flatnonzero(count > PARTITION_WIDTH)
    if wide.size:
        more = run(poses[wide], k.K_MAX)
        width = int(more[3].max())
        pad = width - PARTITION_WIDTH
        breaks = np.pad(breaks, ((0, 0), (0, pad)), constant_values=np.nan)
        gaps, points = (np.pad(a, ((0, 0), (0, pad))) for a in (gaps, points))
        breaks[wide], gaps[wide], points[wide] = (a[:, :width] for a in more[:3])
    width = int(count.max()) if len(count) else 2
    return breaks[:, :width], gaps[:, : width - 1], points[:, :width]


def branches(
    arm: Arm, poses: NDArray[np.float64], swivels: NDArray[np.float64], threads: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """The compiled :func:`~arm_ik.analytic.branches.all_solutions` arrays for (N, M) swivels."""
    k, c = kernels(), arm_constants(arm)
    n, m = swivels.shape
    q = np.empty((n, m, 8, 7))
    exists = np.empty((n, m, 8), dtype=np.bool_)
    valid = np.empty((n, m, 8), dtype=np.bool_)
    poses = np.ascontiguousarray(poses, dtype=np.float64)
    swivels = np.ascontiguousarray(swivels, dtype=np.float64)

    def task(s: slice) -> None:
        k.branches_batch(c.geo, c.joints, c.limits, poses[s], swivels[s], q[s], exists[s],
                         valid[s])  # fmt: skip

    _run(n, thread_count(n * m, threads), task)
    return q, exists, valid


class Solver:
    """One pose per call at kernel speed: the exact solver with its buffers allocated once.

    ``ik = Solver(arm); q, ok = ik(pose)`` returns the solution the ``"centre"`` policy of
    ``solve(method="analytic")`` returns (``ik(pose, seed=q_prev)`` the ``"seed"`` policy's),
    without the common judge: ``ok`` says whether the target has an exact solution within the
    joint limits (a feasible swivel). ``q`` is a new array (7,), within the limits; where
    ``ok`` is false it is the closest configuration, which may still be within the judge's
    tolerance (a target 1e-9 m beyond the reach). The pose is checked for shape and
    finiteness only; ``arm_ik.solve`` checks rotations too.

    Args:
        arm: an S-R-S arm; poses are in its frame (its base, if any, is applied).
        position_tolerance: the position tolerance [m] used near the reach's ends.
    """

    def __init__(self, arm: Arm, *, position_tolerance: float = 1e-5) -> None:
        self.arm = arm
        self._root = arm.in_root()
        self._k = kernels()
        self._c = arm_constants(self._root)
        self._zero = np.zeros(7)
        self._tolerance = float(position_tolerance)
        self._base_inv = None if arm.in_root() is arm else np.linalg.inv(np.asarray(arm.base))

    def __call__(
        self, pose: ArrayLike, seed: ArrayLike | None = None
    ) -> tuple[NDArray[np.float64], bool]:
        """Solve one pose (4, 4); with ``seed`` (7,), the solution nearest it."""
        target = np.asarray(pose, dtype=np.float64)
        if target.shape != (4, 4):
            raise InvalidInputError("pose", "a finite (4, 4) transform", f"shape {target.shape}")
        if self._base_inv is not None:
            if not np.isfinite(target).all():  # before the product spreads (and warns of) it
                raise InvalidInputError("pose", "a finite (4, 4) transform", "NaN or inf")
            target = self._base_inv @ target
        sd = self._zero if seed is None else np.asarray(seed, dtype=np.float64)
        if sd.shape != (7,):
            raise InvalidInputError("seed", "joint angles [rad] of shape (7,)", f"{sd.shape}")
        q = np.empty(7)
        c = self._c
        code = self._k.solve_single(
            c.geo,
            c.joints,
            c.limits,
            c.equations,
            c.n_equations,
            c.axes,
            target,
            sd,
            seed is not None,
            self._tolerance,
            q,
        )
        if code < 0:  # the kernel's finiteness checks
            name, what = ("pose", "a finite (4, 4) transform") if code == -1 else (
                "seed", "finite joint angles [rad] of shape (7,)")  # fmt: skip
            raise InvalidInputError(name, what, "NaN or inf")
        return q, code == 0

    def solve_many(self, poses: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Many poses (N, 4, 4) through the batch kernel: ``(q (N, 7), ok (N,))``."""
        checked = self.arm.to_root(as_poses(poses)[0])
        q, code, _, _ = solve(self._root, checked, None, self._tolerance, threads=1)
        return q, code == 0
