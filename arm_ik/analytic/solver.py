"""The exact closed-form solver: one limit-respecting solution per target (``method="analytic"``).

Complete by construction: the feasible swivel set of each target comes from the exact search of
:mod:`arm_ik.analytic.feasible` (isolated points included), computed on frames clamped into the
reach so that a target beyond it, or inside the hole around the shoulder, is searched at the
nearest distance the elbow reaches. A policy picks a swivel in the set (the middle of the widest
interval, or the one nearest a seed's own swivel) and then a branch valid there (the largest
joint-limit margin, or the one nearest the seed). Where no swivel is feasible, the branch and
swivel closest to valid (least joint-limit violation plus orientation deficit, over every
breakpoint and gap) give the closest configuration. Every returned ``q`` is then moved into the
joint limits (:func:`~arm_ik.analytic.limits.nearest_in_limits`: exactly within
``[lower, upper]``, never NaN) and the common success rule of :func:`arm_ik.solve` decides.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.analytic import compiled
from arm_ik.analytic.branches import angles, assemble, evaluate, violation
from arm_ik.analytic.feasible import (
    BLOCK_SIZE,
    Search,
    elbow_within_limits,
    samples,
    search,
    take,
)
from arm_ik.analytic.geometry import SRSGeometry, srs_geometry
from arm_ik.analytic.intervals import nearest_feasible, widest_centres
from arm_ik.analytic.limits import nearest_in_limits
from arm_ik.analytic.swivel import REACH_TOLERANCE, swivel_frames, swivel_of
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.numeric import wrap
from arm_ik.solve import POSITION_TOLERANCE, STATUS_TOO_CLOSE, STATUS_TOO_FAR, RawSolution

MOVES = (0.3, 0.6, 0.9)
"""Radial wrist moves, as fractions of the position tolerance, tried near the reach's ends."""
NEAR_REACH = 1e-3
"""How near the reach's ends [fraction of the reach] a failed target is searched again with its
wrist moved (on the human arm, 0.56 mm: the elbow within ~4° of straight, where a move of the
position tolerance turns it by more than 1e-3 rad)."""
POLICIES = ("centre", "seed")
BACKENDS = ("compiled", "numpy")
"""The compiled kernels (default) and the numpy reference they are tested against."""
"""How :func:`solve_analytic` picks one solution among the feasible ones."""
STATUS_WRIST_RANGE = "wrist_range"
STATUS_NO_SWIVEL = "no_feasible_swivel"
STATUS_NAMES = np.array(["ok", STATUS_NO_SWIVEL, STATUS_WRIST_RANGE, STATUS_TOO_CLOSE,
                         STATUS_TOO_FAR])  # fmt: skip
"""Status of each code the blocks return: 0 ok, 1–4 the failures."""


def _margin(geom: SRSGeometry, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Smallest distance [rad] to a joint limit over the bounded joints, shape q.shape[:-1]."""
    gap = np.minimum(q - geom.lower, geom.upper - q)
    return np.asarray(np.where(geom.bounded, gap, np.inf).min(axis=-1))


def mask_at(search_: Search, phi: NDArray[np.float64]) -> NDArray[np.uint8]:
    """The branches valid at swivels ``phi`` (N,) by the partition, shape (N,).

    At a breakpoint (or a run of equal ones): the branches valid there, or on either side
    (the set is closed).
    """
    part = search_.partition
    br, n = part.breaks, len(part)
    k_max = br.shape[1] - 1
    rows = np.arange(n)
    count = (br <= phi[:, None]).sum(axis=1)
    below = (br < phi[:, None]).sum(axis=1)  # breakpoints strictly before phi
    k = np.clip(count - 1, 0, k_max)
    g = np.minimum(k, k_max - 1)
    on_point = br[rows, k] == phi
    at_point = np.zeros(n, dtype=np.uint8)
    for j in range(br.shape[1]):  # every breakpoint equal to phi
        at_point |= np.where((j >= below) & (j <= k), part.points[:, j], 0).astype(np.uint8)
    left = np.where(below > 0, part.gaps[rows, np.maximum(below - 1, 0)], 0)
    right = np.where(k < k_max, part.gaps[rows, g], 0)
    at_point = at_point | left | right
    return np.asarray(np.where(on_point, at_point, part.gaps[rows, g]), dtype=np.uint8)


def _full_index(search_: Search) -> NDArray[np.int64]:
    """Index among all 8 branches of each searched branch, shape (N, 4E)."""
    sub = np.arange(4 * search_.elbow.shape[1])
    return np.asarray(4 * search_.elbow[:, sub // 4] + sub % 4)


def _closest(geom: SRSGeometry, found: Search, bad: NDArray[np.intp]) -> tuple[Any, Any, Any]:
    """For targets ``bad`` with no feasible swivel: the branch and swivel closest to valid.

    Returns:
        ``(q (B, 7), phi (B,), branch (B,))``, branch among the searched ones.
    """
    phi = samples(found.partition.breaks[bad])
    real = ~np.isnan(phi)
    frames = take(found.frames, bad)
    ang = angles(geom, frames, np.where(real, phi, 0.0))
    # Only the elbow branches within the elbow limits compete (as in the search).
    elbow = np.repeat(elbow_within_limits(geom, frames.q4), 4, axis=1)  # (B, 4E)
    score = np.where(real[..., None] & elbow[:, None, :], violation(geom, ang), np.inf)
    best = score.reshape(bad.size, -1).argmin(axis=1)
    at, branch = np.divmod(best, score.shape[-1])
    rows = np.arange(bad.size)
    return assemble(ang)[rows, at, branch], phi[rows, at], branch


def _pick(
    geom: SRSGeometry, arm: Arm, found: Search, seed: NDArray[np.float64] | None
) -> tuple[Any, Any, Any, Any]:
    """Swivel and branch by the policy: ``(q (N, 7), phi, branch (searched index), feasible)``."""
    part = found.partition
    if seed is None:
        phi, _, feasible = widest_centres(part.breaks, part.gaps, part.points)
    else:
        phi, feasible = nearest_feasible(part.breaks, part.gaps, part.points,
                                         np.asarray(swivel_of(arm, seed)))  # fmt: skip
    valid = ((mask_at(found, phi)[:, None] >> _full_index(found)) & 1).astype(bool)  # (N, 4E)
    q_all = evaluate(geom, found.frames, phi[:, None])[0][:, 0]  # (N, 4E, 7)
    if seed is None:
        key = _margin(geom, nearest_in_limits(geom, q_all))
    else:
        key = -np.abs(wrap(q_all - seed[:, None, :])).sum(axis=-1)
    branch = np.argmax(np.where(valid, key, -np.inf), axis=1)
    return q_all[np.arange(len(phi)), branch], phi, branch, feasible


def _moved_wrist(
    geom: SRSGeometry, poses: NDArray[np.float64], distance: NDArray[np.float64],
    to: NDArray[np.float64],
) -> NDArray[np.float64]:  # fmt: skip
    """``poses`` translated radially so their wrist centre is ``to`` [m] from the shoulder."""
    out = np.array(poses)
    w = out[:, :3, :3] @ geom.wrist_centre_in_tip + out[:, :3, 3] - geom.shoulder_centre
    out[:, :3, 3] += ((to - distance) / np.where(distance > 0, distance, 1.0))[:, None] * w
    return out


def _within_tolerance_of_reach(
    geom: SRSGeometry, arm: Arm, poses: NDArray[np.float64], distance: NDArray[np.float64],
    seed: NDArray[np.float64] | None, tolerance: float,
) -> tuple[Any, Any, Any, Any]:  # fmt: skip
    """Failed targets near the reach's ends, searched again with the wrist moved radially.

    The wrist moves inwards (outwards at the inner end) by up to 0.9 ``tolerance``. There the
    elbow is nearly straight (folded) and bends as the square root of the wrist's move, so a
    configuration within the judge's tolerance may exist where the exact target has none.

    Returns:
        ``(q, phi, branch, found)`` for the targets: ``branch`` among all 8, ``found``
        true where a move worked (the first, smallest one).
    """
    n = poses.shape[0]
    outer = np.abs(distance - geom.reach_max) <= np.abs(distance - geom.reach_min)
    q = np.zeros((n, 7))
    phi = np.zeros(n)
    full = np.zeros(n, dtype=np.int64)
    done = np.zeros(n, dtype=bool)
    for fraction in MOVES:
        todo = np.flatnonzero(~done)
        if not todo.size:
            break
        step = fraction * tolerance
        to = np.where(outer[todo], distance[todo] - step, distance[todo] + step)
        moved = _moved_wrist(geom, poses[todo], distance[todo], to)
        found = search(geom, swivel_frames(geom, moved, within_limits=True))
        sd = None if seed is None else seed[todo]
        q_m, phi_m, branch_m, ok = _pick(geom, arm, found, sd)
        hit = todo[ok]
        q[hit], phi[hit] = q_m[ok], phi_m[ok]
        full[hit] = _full_index(found)[ok, branch_m[ok]]
        done[hit] = True
    return q, phi, full, done


def _solve_block(
    geom: SRSGeometry,
    arm: Arm,
    poses: NDArray[np.float64],
    seed: NDArray[np.float64] | None,
    tolerance: float,
) -> tuple[Any, ...]:
    fr = swivel_frames(geom, poses, within_limits=True)
    found = search(geom, fr)
    rows = np.arange(poses.shape[0])
    q, phi, branch, feasible = _pick(geom, arm, found, seed)
    full = _full_index(found)[rows, branch]
    bad = np.flatnonzero(~feasible)
    if bad.size:
        q[bad], phi[bad], closest = _closest(geom, found, bad)
        full[bad] = _full_index(found)[bad, closest]
        d = fr.distance[bad]
        window = tolerance + NEAR_REACH * geom.reach_max
        near = (np.abs(d - geom.reach_max) <= window) | (np.abs(d - geom.reach_min) <= window)
        if near.any():
            idx = bad[near]
            sd = None if seed is None else seed[idx]
            q_m, phi_m, full_m, ok = _within_tolerance_of_reach(
                geom, arm, poses[idx], d[near], sd, tolerance)  # fmt: skip
            q[idx[ok]], phi[idx[ok]], full[idx[ok]] = q_m[ok], phi_m[ok], full_m[ok]
    code = np.where(feasible, 0, np.where(found.exists_any, 1, 2)).astype(np.int8)
    code[fr.distance < geom.reach_min - REACH_TOLERANCE] = 3
    code[fr.distance > geom.reach_max + REACH_TOLERANCE] = 4
    return nearest_in_limits(geom, q), code, wrap(phi), full


def solve_analytic(
    arm: Arm,
    targets: NDArray[np.float64],
    *,
    policy: str = "centre",
    seed: ArrayLike | None = None,
    position_tolerance: float = POSITION_TOLERANCE,
    backend: str = "compiled",
    threads: int | None = None,
) -> RawSolution:
    """Closed-form IK choosing one limit-respecting solution per target.

    Args:
        arm: an S-R-S arm.
        targets: validated poses, shape (N, 4, 4).
        policy: ``"centre"`` — middle of the widest feasible swivel interval, branch with the
            largest joint-limit margin; ``"seed"`` — the feasible swivel closest to the seed's
            own swivel, branch closest to the seed (wrapped joint distance).
        seed: configuration(s) [rad] for ``"seed"``, shape (7,) or (N, 7).
        position_tolerance: the judge's position tolerance [m] (passed by :func:`arm_ik.solve`):
            a target with no in-limit solution within it of the reach's ends is searched again
            with the wrist moved radially by up to 0.9 of it.
        backend: ``"compiled"`` (numba kernels, :mod:`arm_ik.analytic.compiled`) or
            ``"numpy"`` (the reference they are tested against).
        threads: threads of the compiled backend (default: every core for large batches);
            the result does not depend on it.

    Returns:
        The raw solution: ``q`` within ``[lower, upper]`` exactly and finite for every target;
        ``details`` holds ``swivel`` (N,) [rad] and ``branch`` (N,). Where no swivel is
        feasible the status says why — ``"too_far"``, ``"too_close"``, ``"wrist_range"`` (no
        swivel at which both spherical joints can realise the orientation) or
        ``"no_feasible_swivel"`` (joint limits) — and ``q`` is the closest configuration found,
        which the common rule may still accept (a target 1e-9 m beyond the reach).
    """
    start = time.perf_counter()
    n = targets.shape[0]
    if not isinstance(policy, str) or policy not in POLICIES:
        raise InvalidInputError("policy", "'centre' or 'seed'", repr(policy))
    if not (isinstance(position_tolerance, float | int) and 0 < position_tolerance < math.inf):
        raise InvalidInputError("position_tolerance", "a positive finite length [m]",
                                repr(position_tolerance))  # fmt: skip
    if backend not in BACKENDS:
        raise InvalidInputError("backend", f"one of {BACKENDS}", repr(backend))
    seeds = None
    if policy == "seed":
        if seed is None:
            raise InvalidInputError("seed", "joint angles [rad] of shape (7,) or (N, 7)", "None")
        arr, _ = arm.check_q(seed, "seed")
        if arr.shape[0] not in (1, n):
            raise InvalidInputError("seed", f"shape (7,) or ({n}, 7)", f"shape {arr.shape}")
        seeds = np.broadcast_to(arr, (n, 7))
    if backend == "compiled":
        q, code, phi, branch = compiled.solve(arm, targets, seeds, position_tolerance, threads)
    else:
        geom = srs_geometry(arm)
        q = np.empty((n, 7))
        code = np.empty(n, dtype=np.int8)
        phi = np.empty(n)
        branch = np.empty(n, dtype=np.int64)
        for i in range(0, n, BLOCK_SIZE):
            sl = slice(i, i + BLOCK_SIZE)
            sd = None if seeds is None else seeds[sl]
            q[sl], code[sl], phi[sl], branch[sl] = _solve_block(geom, arm, targets[sl], sd,
                                                                position_tolerance)  # fmt: skip
    per = (time.perf_counter() - start) / n
    return RawSolution(q=q, status=STATUS_NAMES[code], solve_time=np.full(n, per),
                       iterations=np.zeros(n, dtype=np.int64),
                       details={"swivel": phi, "branch": branch})  # fmt: skip
