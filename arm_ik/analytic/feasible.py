"""The exact feasible swivel set of each target: breakpoints, and one evaluation per piece.

Every joint-limit crossing and branch boundary is a root of ``k + C cos φ + S sin φ = 0``
(:mod:`arm_ik.analytic.swivel`). Between consecutive roots no branch changes validity, so one
evaluation decides each open gap, and one more each root itself (where a joint sits exactly on a
limit, or a branch is born: the set may be an isolated point there). The shoulder's validity
changes only at the shoulder's roots and the wrist's only at the wrist's, so on gaps each
spherical joint is evaluated at its *own* gaps (about half of them) and the results are combined
on the merged partition, one bit per branch (index ``4·e + 2·s + w``). At a breakpoint both
joints are evaluated there, with a slack of
:data:`~arm_ik.analytic.limits.POINT_TOLERANCE` on the limits: roots are exact to rounding,
but near a double root or a singular joint only to ~1e-9 rad.

:func:`swivel_partition` returns that partition (:class:`SwivelPartition`); :func:`feasible_swivels`
one :class:`~arm_ik.analytic.intervals.SwivelSet` per target. The solver
(:mod:`arm_ik.analytic.solver`) runs :func:`search` on frames clamped into the reach, so that a
target beyond it still gets its closest configuration. :func:`swivel_profile` samples every
branch along the swivel circle for figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.analytic.branches import N_BRANCHES, evaluate, joint_ok
from arm_ik.analytic.geometry import SRSGeometry, srs_geometry
from arm_ik.analytic.intervals import SwivelSet
from arm_ik.analytic.limits import POINT_TOLERANCE, within, wrap_joint
from arm_ik.analytic.swivel import (
    SwivelFrames,
    joint_roots,
    select_elbows,
    sorted_breaks,
    swivel_frames,
)
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import LIMIT_TOLERANCE, Arm
from arm_ik.numeric import TWO_PI, freeze_arrays
from arm_ik.pose import as_poses

BLOCK_SIZE = 1024
"""Targets searched at once (bounds the memory of the temporaries)."""
POINT_NEAR = 1e-6
"""Breakpoints this close [rad] may make an isolated point; a joint is evaluated there when one
of its own roots is this close (farther away its validity is that of its own gap)."""
PACK_ABOVE = 0.85
"""Fraction of real (not NaN-padded) samples above which the padded layout is evaluated as is."""
_BIT_COUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.int64)


@dataclass(frozen=True)
class SwivelPartition:
    """The swivel circle of N targets cut at every breakpoint; the valid branches of each piece.

    Bit ``b`` of a mask is branch ``b`` (``4·e + 2·s + w``, see :mod:`arm_ik.analytic.branches`):
    set where that branch reaches the target within all joint limits.

    Attributes:
        breaks: sorted breakpoints [rad] from −π to π, NaN-padded at the end, shape (N, K).
        gaps: valid branches on each open gap ``(breaks[k], breaks[k + 1])``, uint8, (N, K − 1).
        points: valid branches at each breakpoint, uint8, shape (N, K).
    """

    breaks: NDArray[np.float64]
    gaps: NDArray[np.uint8]
    points: NDArray[np.uint8]

    def __post_init__(self) -> None:
        freeze_arrays(self)

    def __len__(self) -> int:
        return int(self.breaks.shape[0])

    @property
    def width(self) -> NDArray[np.float64]:
        """Length [rad] of each gap (0 where padded), shape (N, K − 1)."""
        return np.nan_to_num(np.diff(self.breaks, axis=1), nan=0.0)

    @property
    def feasible(self) -> NDArray[np.bool_]:
        """Whether some swivel is feasible (an interval or an isolated point), shape (N,)."""
        return np.asarray(((self.gaps != 0) & (self.width > 0)).any(axis=1)
                          | (self.points != 0).any(axis=1))  # fmt: skip

    @property
    def measure(self) -> NDArray[np.float64]:
        """Total length [rad] of the feasible set, in ``[0, 2π]``, shape (N,)."""
        return np.asarray(np.where(self.gaps != 0, self.width, 0.0).sum(axis=1))

    @property
    def branches(self) -> NDArray[np.uint8]:
        """The branches valid somewhere on the circle (OR of every mask), shape (N,)."""
        every = np.concatenate([self.gaps, self.points], axis=1)
        return np.asarray(np.bitwise_or.reduce(every, axis=1), dtype=np.uint8)

    @property
    def n_branches(self) -> NDArray[np.int64]:
        """How many of the 8 branches are valid at some swivel, shape (N,)."""
        return np.asarray(_BIT_COUNT[self.branches])

    def swivel_set(self, i: int, branch: int | None = None) -> SwivelSet:
        """The feasible set of target ``i``: of every branch, or of one ``branch`` (0–7)."""
        gaps, points = self.gaps[i], self.points[i]
        if branch is not None:
            if not 0 <= int(branch) < N_BRANCHES:
                raise InvalidInputError("branch", "a branch index in 0..7", repr(branch))
            gaps, points = (gaps >> int(branch)) & 1, (points >> int(branch)) & 1
        return SwivelSet.from_partition(self.breaks[i], gaps, points)


@dataclass(frozen=True)
class Search:
    """The search of a block of targets, with what the solver needs beyond the partition.

    Attributes:
        partition: the partition of every target (for the frames' distances).
        exists_any: some branch exists at some swivel, limits ignored, shape (N,).
        frames: the frames restricted to the searched elbow branches.
        elbow: original elbow index of each searched branch, shape (N, E).
    """

    partition: SwivelPartition
    exists_any: NDArray[np.bool_]
    frames: SwivelFrames
    elbow: NDArray[np.int64]


def take(fr: SwivelFrames, idx: NDArray[np.intp]) -> SwivelFrames:
    """The frames of the targets ``idx``."""
    return SwivelFrames(**{f.name: getattr(fr, f.name)[idx] for f in fields(fr)})


def samples(breaks: NDArray[np.float64]) -> NDArray[np.float64]:
    """Every breakpoint, then every gap midpoint, NaN-padded, shape (N, 2K − 1)."""
    return np.concatenate([breaks, 0.5 * (breaks[:, :-1] + breaks[:, 1:])], axis=1)


def _joint_at(
    geom: SRSGeometry, part: str, fr: SwivelFrames, phi: NDArray[np.float64], tolerance: float
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """:func:`~arm_ik.analytic.branches.joint_ok` at the real (not NaN) swivels ``phi`` (N, S).

    Returns:
        ``(ok (N, S, E, 2), exists (N, S, E))``, False where ``phi`` is NaN. When many samples
        are padding, only the real ones are evaluated, flattened into one batch.
    """
    real = ~np.isnan(phi)
    n, m = phi.shape
    if real.mean() > PACK_ABOVE:
        ok, ex = joint_ok(geom, part, fr, np.where(real, phi, 0.0), tolerance=tolerance)
        return ok & real[..., None, None], ex & real[..., None]
    target, idx = np.nonzero(real)
    ok_p, ex_p = joint_ok(geom, part, fr, phi[target, idx][:, None], rows=target,
                          tolerance=tolerance)  # fmt: skip
    ok = np.zeros((n, m, *ok_p.shape[2:]), dtype=bool)
    ex = np.zeros((n, m, *ex_p.shape[2:]), dtype=bool)
    ok[target, idx], ex[target, idx] = ok_p[:, 0], ex_p[:, 0]
    return ok, ex


def _own_gap(own: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.intp]:
    """Index of the gap of ``own`` (N, K) holding ``x`` (N, M).

    The gap starting at or before it; π, the last breakpoint, belongs to the last gap.
    """
    count = (own[:, None, :] <= x[:, :, None]).sum(axis=2)
    last = (~np.isnan(own)).sum(axis=1, keepdims=True) - 2
    return np.asarray(np.clip(count - 1, 0, last))


def _near_own_root(roots: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each ``x`` (N, M) lies within :data:`POINT_NEAR` of a root (N, R) (circularly)."""
    d = np.abs(x[:, :, None] - roots[:, None, :])
    d = np.minimum(d, TWO_PI - d)
    return np.asarray((d <= POINT_NEAR).any(axis=2))


def _bits(valid: NDArray[np.bool_], elbow: NDArray[np.int64]) -> NDArray[np.uint8]:
    """Masks (N, M) of ``valid`` (N, M, E, 2, 2) with bit ``4·elbow[n, e] + 2·s + w``."""
    shift = 4 * elbow[:, None, :, None, None] + 2 * np.arange(2)[:, None] + np.arange(2)
    return np.asarray((valid.astype(np.int64) << shift).sum(axis=(2, 3, 4)), dtype=np.uint8)


def elbow_within_limits(
    geom: SRSGeometry, q4: NDArray[np.float64], tolerance: float = LIMIT_TOLERANCE
) -> NDArray[np.bool_]:
    """Whether elbow angles ``q4`` [rad] lie within the elbow's limits ± ``tolerance``."""
    if not geom.bounded[3]:
        return np.ones(q4.shape, dtype=bool)
    return np.asarray(within(geom, wrap_joint(geom, q4, 3, False), 3, tolerance))


def clustered(br: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Breakpoints (N, K) with another within :data:`POINT_NEAR` of them (circularly)."""
    d = np.abs(br[:, :, None] - br[:, None, :])
    d = np.minimum(d, TWO_PI - d)
    d[:, np.arange(br.shape[1]), np.arange(br.shape[1])] = np.inf
    return np.asarray((d <= POINT_NEAR).any(axis=2))


def search(geom: SRSGeometry, fr: SwivelFrames) -> Search:
    """The partition of each target's swivel circle and the valid branches of every piece.

    Each gap is decided per joint by that joint's own gap holding it (limits ±
    ``LIMIT_TOLERANCE``). A breakpoint takes the branches of the gaps either side of it (the
    set is closed); where both are empty it may still be an isolated point, but only where two
    breakpoints meet (within :data:`POINT_NEAR`: two constraints, or a tangency, whose point
    is listed twice): there each joint is evaluated at the point (limits ±
    :data:`~arm_ik.analytic.limits.POINT_TOLERANCE`) when one of its own roots is near,
    else its own gap decides.

    Args:
        geom: the arm's geometry.
        fr: frames built ``within_limits`` (the elbow reaches the clamped distance).
    """
    sub, elbow = select_elbows(geom, fr)
    # Only the elbow branches within the elbow limits have breakpoints (per target).
    roots_s, roots_w = joint_roots(geom, sub, elbow_within_limits(geom, sub.q4))
    br = sorted_breaks(np.concatenate([roots_s, roots_w], axis=1))
    lefts = np.where(np.isnan(br[:, 1:]), np.nan, br[:, :-1])
    rows = np.arange(br.shape[0])[:, None]
    searched = elbow_within_limits(geom, sub.q4, LIMIT_TOLERANCE)  # (N, E)
    ok_gap = searched[:, None, :, None, None]
    ex_gap = np.ones(1, dtype=bool)
    own_parts = []
    for part, roots, axis in (("shoulder", roots_s, -1), ("wrist", roots_w, -2)):
        own = sorted_breaks(roots)
        ok, ex = _joint_at(geom, part, sub, 0.5 * (own[:, :-1] + own[:, 1:]), LIMIT_TOLERANCE)
        at = _own_gap(own, lefts)
        ok_gap = ok_gap & np.expand_dims(ok[rows, at], axis)
        ex_gap = ex_gap & ex[rows, at]
        own_parts.append((part, roots, own, ok, ex, axis))
    real_pt, real_gap = ~np.isnan(br), ~np.isnan(lefts)
    ok_gap = ok_gap & real_gap[..., None, None, None]
    wide = np.nan_to_num(np.diff(br, axis=1), nan=0.0) > 0  # a gap of zero width is no piece
    gaps = np.where(wide, _bits(ok_gap, elbow), 0).astype(np.uint8)
    live = gaps
    closure = np.zeros(br.shape, dtype=np.uint8)
    closure[:, 1:] |= live
    closure[:, :-1] |= live
    candidate = real_pt & (closure == 0) & clustered(br)
    ok_pt = searched[:, None, :, None, None] & candidate[..., None, None, None]
    ex_pt = np.ones(1, dtype=bool)
    for part, roots, own, ok, ex, axis in own_parts:
        # The joint itself where one of its own roots is near (it may touch a limit there),
        # else its own gap holding the point (nothing changes there).
        near = _near_own_root(roots, br) & candidate
        at = _own_gap(own, br)
        ok_p, ex_p = _joint_at(geom, part, sub, np.where(near, br, np.nan), POINT_TOLERANCE)
        ok_pt = ok_pt & np.expand_dims(np.where(near[..., None, None], ok_p, ok[rows, at]), axis)
        ex_pt = ex_pt & np.where(near[..., None], ex_p, ex[rows, at])
    points = closure | _bits(ok_pt, elbow)
    exists_any = (ex_pt & candidate[..., None] & searched[:, None]).any(axis=(1, 2)) | (
        ex_gap & wide[..., None] & searched[:, None]).any(axis=(1, 2))  # fmt: skip
    partition = SwivelPartition(br, gaps, points)
    return Search(partition, np.asarray(exists_any), sub, elbow)


def swivel_partition(
    arm: Arm, targets: ArrayLike, *, backend: str = "compiled", threads: int | None = None
) -> SwivelPartition:
    """The exact partition of each target's swivel circle, and the valid branches of every piece.

    Args:
        arm: an S-R-S arm.
        targets: tip poses in the arm's frame (see :func:`arm_ik.solve`), shape (4, 4) or
            (N, 4, 4).

        backend: ``"compiled"`` (numba kernels) or ``"numpy"`` (the reference).
        threads: threads of the compiled backend (default: every core for large batches).

    Returns:
        The :class:`SwivelPartition` (N = 1 for one pose); a target out of reach has no valid
        branch anywhere.
    """
    poses = arm.to_root(as_poses(targets)[0])
    if backend == "compiled":
        from arm_ik.analytic import compiled

        return SwivelPartition(*compiled.partition(arm.in_root(), poses, threads=threads))
    if backend != "numpy":
        raise InvalidInputError("backend", "'compiled' or 'numpy'", repr(backend))
    geom = srs_geometry(arm)
    parts = []
    for i in range(0, poses.shape[0], BLOCK_SIZE):
        fr = swivel_frames(geom, poses[i : i + BLOCK_SIZE], within_limits=True)
        found = search(geom, fr).partition
        reach = fr.in_reach.astype(np.uint8)[:, None]
        parts.append((found.breaks, found.gaps * reach, found.points * reach))
    width = max(p[0].shape[1] for p in parts)

    def pad(a: NDArray[Any], k: int, fill: Any) -> NDArray[Any]:
        return np.pad(a, ((0, 0), (0, k - a.shape[1])), constant_values=fill)

    return SwivelPartition(
        np.concatenate([pad(b, width, np.nan) for b, _, _ in parts]),
        np.concatenate([pad(g, width - 1, 0) for _, g, _ in parts]).astype(np.uint8),
        np.concatenate([pad(p, width, 0) for _, _, p in parts]).astype(np.uint8),
    )


def feasible_swivels(arm: Arm, targets: ArrayLike, *, backend: str = "compiled") -> list[SwivelSet]:
    """:func:`feasible_swivel` of N targets (4, 4)/(N, 4, 4), one :class:`SwivelSet` each.

    The sets are built from :func:`swivel_partition` (its arrays are the fast form).
    """
    partition = swivel_partition(arm, targets, backend=backend)
    return [partition.swivel_set(i) for i in range(len(partition))]


def feasible_swivel(arm: Arm, target: ArrayLike, *, backend: str = "compiled") -> SwivelSet:
    """Swivel angles [rad] at which some branch reaches ``target`` within the joint limits.

    Computed analytically: every limit crossing and branch boundary is a root of
    ``k + C cos φ + S sin φ = 0`` (closed form), each gap between roots and each root is decided
    by one evaluation, so no interval and no isolated point is missed, and the ends are exact
    to rounding.

    Args:
        arm: an S-R-S arm.
        target: one pose, shape (4, 4).
        backend: ``"compiled"`` or ``"numpy"`` (see :func:`swivel_partition`).

    Returns:
        The union of closed intervals (merged, sorted, within ``[−π, π]``; an isolated point
        is an interval of zero length).
    """
    poses, _ = as_poses(target, "target")
    if poses.shape[0] != 1:
        raise InvalidInputError("target", "one pose of shape (4, 4)", f"shape {poses.shape}")
    return feasible_swivels(arm, poses, backend=backend)[0]


@dataclass(frozen=True)
class SwivelProfile:
    """Data for a feasible-swivel plot of one target (drawn by :mod:`arm_ik.plots`).

    Attributes:
        swivel: swivel angles [rad] sampled, shape (M,).
        q: joint angles [rad] of the 8 branches along the grid, shape (M, 8, 7).
        exists: branch exists, shape (M, 8). valid: exists and within limits, shape (M, 8).
        feasible: the exact feasible set (not from the grid).
        lower, upper: joint limits [rad], shape (7,).
        elbow: elbow point [m] (of the elbow axis, nearest the shoulder centre) of both elbow
            branches at each sample, in the root frame, shape (M, 2, 3).
        shoulder: shoulder centre [m], shape (3,). wrist: the target's wrist centre [m], (3,);
            both in the root frame.
    """

    swivel: NDArray[np.float64]
    q: NDArray[np.float64]
    exists: NDArray[np.bool_]
    valid: NDArray[np.bool_]
    feasible: SwivelSet
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    elbow: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    wrist: NDArray[np.float64]


def swivel_profile(
    arm: Arm, target: ArrayLike, num: int = 721, *, swivel: ArrayLike | None = None
) -> SwivelProfile:
    """Joint angles and elbow points of every branch along the swivel circle, and the exact set.

    Args:
        arm: an S-R-S arm.
        target: one pose, shape (4, 4).
        num: number of grid points from −π to π (for drawing only).
        swivel: the swivel angles [rad] to sample instead of the grid, shape (M,).
    """
    poses, _ = as_poses(target, "target")
    if poses.shape[0] != 1:
        raise InvalidInputError("target", "one pose of shape (4, 4)", f"shape {poses.shape}")
    poses = arm.to_root(poses)
    geom = srs_geometry(arm)
    if swivel is None:
        grid = np.linspace(-math.pi, math.pi, int(num))
    else:
        grid = np.asarray(swivel, dtype=np.float64).reshape(-1)
        if not np.isfinite(grid).all():
            raise InvalidInputError("swivel", "finite swivel angles [rad]", "NaN or inf")
    fr = swivel_frames(geom, poses)
    q, exists, valid = evaluate(geom, fr, grid[None])
    rel = geom.elbow_point_home - geom.shoulder_centre
    loc = np.einsum("eij,i->ej", fr.frame_local[0], rel)  # (2, 3) in F_loc coordinates
    c, s = np.cos(grid)[:, None], np.sin(grid)[:, None]
    wh, rp, k = fr.w_hat[0], fr.r_perp[0], fr.k[0]
    b1, b2 = loc[None, :, 1] * c - loc[None, :, 2] * s, loc[None, :, 1] * s + loc[None, :, 2] * c
    elbow = (geom.shoulder_centre + loc[None, :, 0, None] * wh + b1[..., None] * rp
             + b2[..., None] * k)  # fmt: skip
    wrist = geom.shoulder_centre + fr.distance[0] * wh
    return SwivelProfile(swivel=grid, q=q[0], exists=exists[0], valid=valid[0],
                         feasible=feasible_swivel(arm, poses[0]), lower=geom.lower,
                         upper=geom.upper, elbow=elbow, shoulder=geom.shoulder_centre,
                         wrist=wrist)  # fmt: skip
