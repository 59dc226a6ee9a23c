r"""Trajectory IK: :func:`track` follows a hand path with one continuous, exact joint path.

A 7-DOF arm following a hand path has a family of joint paths: one free swivel angle per frame
and 8 closed-form branches. :func:`track` chooses one in three stages, all on the exact solver:

1. **Where to look** (:mod:`~arm_ik.trajectory.candidates`): each frame's exact feasible swivel
   set per branch (:func:`arm_ik.analytic.swivel_partition`), cut into connected pieces and
   sampled, plus the swivels nearest the spherical joints' singularities and, where a joint
   comes within a few degrees of alignment, swivels spread across that singular window.
2. **Search** (:mod:`~arm_ik.trajectory.search`): dynamic programming over branch × swivel bin,
   frame by frame, with each state an exact in-limit configuration and each frame's successors
   both the continuation of the previous states (a band of swivels) and the samples; cost =
   squared joint step (L∞, or weighted L2) plus a quartic term in the L∞ step + the objective's
   weighted squared residual (:mod:`~arm_ik.trajectory.objectives`), plus a penalty in
   proportion to how far a step exceeds the continuity threshold, so reconfigurations are
   avoided whenever the search finds a continuous path, and made as small as it can
   otherwise; where the route still jumps, a backward sweep from the far side of the jump may
   replace the route before it.
3. **Refinement** (:mod:`~arm_ik.trajectory.refine`): Gauss–Newton on all swivels inside their
   feasible pieces, and a local search where a step stays large; each frame is finally the
   closed form at its chosen swivel and branch, exact to round-off.

Where a spherical joint is exactly aligned, its first and third angles split a sum that alone
reaches the hand, and the closed form's split is arbitrary: the search also offers such samples
split towards its states, and the refinement holds those frames and solves their splits for
least motion (:mod:`~arm_ik.trajectory.splits`), so a hand path that keeps a joint aligned is
followed continuously too.

Frames with no feasible swivel are data, not errors: they get the analytic solver's closest
configuration and its reason; the runs of reachable frames around them are tracked separately.
A frame reached by a step larger than the threshold (``max_joint_step``, or
:data:`RECONFIGURE_STEP`) is marked ``"reconfigure"``: the jump is reported, never hidden.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.analytic import all_solutions, srs_geometry, swivel_of, swivel_partition
from arm_ik.analytic.geometry import SRSGeometry
from arm_ik.analytic.swivel import REACH_TOLERANCE
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.numeric import readonly
from arm_ik.pose import as_poses, orientation_error, position_error
from arm_ik.solve import ORIENTATION_TOLERANCE, POSITION_TOLERANCE, judge, solve
from arm_ik.trajectory import objectives, splits
from arm_ik.trajectory.candidates import (
    SEAM,
    Prepared,
    Windows,
    alignment_fit,
    components,
    evaluate_table,
    feasible_samples,
    match_seams,
    seam_joints,
    singular_samples,
    singular_windows,
    usable_elbows,
    window_samples,
)
from arm_ik.trajectory.objectives import DEFAULT_WEIGHT, OBJECTIVES
from arm_ik.trajectory.refine import Problem, local, polish, smooth_held
from arm_ik.trajectory.result import STATUS_RECONFIGURE, TrackResult
from arm_ik.trajectory.search import (
    MAX_STATES,
    STEEP_STEP,
    Route,
    Scorer,
    StepCost,
    backtrack,
    holds_narrow,
    meet,
    sweep,
)

RECONFIGURE_STEP = 0.25
"""Default continuity threshold [rad]: a frame reached by a larger L∞ joint step is a
reconfiguration. Sample a path densely enough that its continuous motion stays below it."""
PIN_TOLERANCE = 1e-6
"""Largest L∞ difference [rad] between ``q0`` and a branch at its own swivel for which the path
is pinned to start at ``q0`` exactly (``q0`` solves frame 0)."""
PIN_POSE_TOLERANCE = 1e-12
"""Largest position [m] and orientation [rad] error of ``q0`` at frame 0 for which a ``q0``
that is not the closed form at its own swivel (a singular spherical joint) is still pinned: the
path starts at ``q0`` itself."""
START_GAP = 1e-3
"""Where no frame-0 candidate comes within this L∞ distance [rad] of ``q0``, a ``q0`` that reaches
frame 0 within the judge's tolerances may be frame 0 itself: the route from it and the route
from an exact frame 0 (the step from ``q0`` costed) are both searched, and the cheaper is kept.
Near a singular spherical joint the exact solutions of a pose a little off ``q0``'s lie far
from it, however little: from the paper arm's ``q0 = (0.3, 0, −0.2, 1, 0.4, 0, 0.1)``
(shoulder and wrist aligned), frame 0's position moved by 1e-11 m or by 1e-8 m, every
closed-form solution is at least 0.218 rad away (the split a gimbal needs to tilt towards that
offset), and the route swung out to frame 0 and back at frame 1 (0.193 and 0.170 rad at 1e-11
m, 3.47× the path's largest step, under the threshold: not marked). A regular ``q0`` off by
``δ`` has a solution about ``δ`` away."""
REACH_MOVE = 0.9
"""Largest radial wrist move, as a share of the position tolerance, that brings a frame just
beyond either end of the reach onto it (:func:`_onto_reach`; the exact solver's largest such move
for one target, :data:`arm_ik.analytic.solver.MOVES`)."""
SAMPLE_SPACING = math.radians(30.0)
"""Default largest spacing [rad] of the swivel samples inside a feasible piece."""
STEP_NORMS = ("linf", "l2")
REPAIRS = 4
"""Backward sweeps at most per run of frames, each from the frame after a jump of the route."""


def _positive(value: object, name: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
        math.isfinite(value) and value > 0):  # fmt: skip
        raise InvalidInputError(name, what, repr(value))
    return float(value)


def _onto_reach(
    geom: SRSGeometry, poses: NDArray[np.float64], limit: float
) -> NDArray[np.float64]:  # fmt: skip
    """``poses`` (T, 4, 4), those within ``limit`` [m] beyond the reach's ends moved onto them.

    A frame whose shoulder–wrist distance lies beyond the range the elbow limits allow by more
    than the closed form's slack (:data:`~arm_ik.analytic.swivel.REACH_TOLERANCE`) but at most
    ``limit`` is translated radially, its wrist centre onto the nearer end. Along a path that
    holds the elbow at a limit (a human arm reaching with its elbow straight), rounded poses (a
    CSV file's digits) leave every other frame 1e-10–1e-9 m beyond the reach: solved one by one,
    their swivels were arbitrary and the route jumped at 76–104 frames of 200 (59–278× the
    generating path's largest step). The judge measures each frame against its given pose.
    """
    w = poses[:, :3, :3] @ geom.wrist_centre_in_tip + poses[:, :3, 3] - geom.shoulder_centre
    dist = np.linalg.norm(w, axis=1)
    to = np.clip(dist, geom.reach_min, geom.reach_max)
    move = (np.abs(to - dist) > REACH_TOLERANCE) & (np.abs(to - dist) <= limit) & (dist > 0)
    if not move.any():
        return poses
    out = poses.copy()
    out[move, :3, 3] += ((to[move] - dist[move]) / dist[move])[:, None] * w[move]
    return out


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """``(start, stop)`` of every run of True in ``mask``."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(z)) for a, z in zip(edges[::2], edges[1::2], strict=True)]


def _joint_weights(step_norm: str, joint_weights: ArrayLike | None) -> NDArray[np.float64] | None:
    if step_norm not in STEP_NORMS:
        raise InvalidInputError("step_norm", "'linf' or 'l2'", repr(step_norm))
    if joint_weights is None:
        return None if step_norm == "linf" else np.ones(7)
    if step_norm == "linf":
        raise InvalidInputError("joint_weights", "None with step_norm='linf' (weights apply "
                                "to the 'l2' norm)", "weights")  # fmt: skip
    w = np.asarray(joint_weights, dtype=np.float64)
    if w.shape != (7,) or not np.isfinite(w).all() or (w <= 0).any():
        raise InvalidInputError("joint_weights", "7 positive finite weights", repr(joint_weights))
    return w


def track(
    arm: Arm,
    poses: ArrayLike,
    *,
    q0: ArrayLike | None = None,
    max_joint_step: float | None = None,
    objective: str = "smooth",
    weight: float | None = None,
    step_norm: str = "linf",
    joint_weights: ArrayLike | None = None,
    down: ArrayLike | None = None,
    head: ArrayLike | None = None,
    spacing: float = SAMPLE_SPACING,
    max_states: int = MAX_STATES,
    position_tolerance: float = POSITION_TOLERANCE,
    orientation_tolerance: float = ORIENTATION_TOLERANCE,
) -> TrackResult:
    """Follow a hand path with a continuous joint path, exact at every frame.

    Args:
        arm: an S-R-S arm.
        poses: the tip pose of every frame in the arm's frame (``transform_tip_to_root``, or to
            the world with :attr:`arm_ik.Arm.base`), shape (T, 4, 4) (or (4, 4): T = 1).
        q0: the configuration the arm starts from [rad], shape (7,). Where it solves frame 0,
            the path starts at it exactly (its branch and swivel; at a singular spherical joint,
            where the closed form splits the joint's first and third angles its own way, ``q0``
            itself when it is within the limits and reaches frame 0 within
            :data:`PIN_POSE_TOLERANCE`, or within the judge's tolerances where no solution of
            frame 0 lies within :data:`START_GAP` of it and that route costs less than one from
            an exact frame 0; frame 0 then has ``q0``'s own error); else the step from it to
            frame 0 is costed and checked like any other.
        max_joint_step: largest L∞ joint step [rad] between frames; a frame that can only be
            reached by a larger one is a ``"reconfigure"`` frame. Default
            :data:`RECONFIGURE_STEP`, as a threshold only. Where the path needs larger steps
            than a smaller one, the route exceeding it least in its largest step is returned
            (that of the search at this threshold, or of the one at the default).
        objective: ``"smooth"`` (least joint motion), ``"centre"`` (mid feasible interval),
            ``"potential"`` (lowest elbow) or ``"manipulability"`` (Kim et al. 2012); see
            :mod:`arm_ik.trajectory.objectives`.
        weight: weight of the objective's squared residual [rad² per frame] (default
            :data:`~arm_ik.trajectory.objectives.DEFAULT_WEIGHT`; 0 for ``"smooth"``).
        step_norm: ``"linf"`` (largest joint change, default) or ``"l2"`` (weighted).
        joint_weights: weights of the ``"l2"`` norm, shape (7,) (default all 1).
        down: gravity direction in the arm's root frame for ``"potential"`` (default ``−y``).
        head: head point [m] in the arm's root frame for ``"manipulability"`` (default: the
            human arms' head).
        spacing: largest swivel spacing [rad] of the samples inside a feasible piece.
        max_states: states the search keeps per frame (default
            :data:`~arm_ik.trajectory.search.MAX_STATES`, 40; fewer is faster and may lose a
            continuous path to pruning, ``docs/trajectories.md``).
        position_tolerance: success tolerance [m] of the judge.
        orientation_tolerance: success tolerance [rad] of the judge.

    Returns:
        The :class:`~arm_ik.trajectory.result.TrackResult`.

    Raises:
        InvalidInputError, InvalidPoseError: wrong-shaped or non-rotation poses, a bad ``q0``
            or option (the message names the argument). Unreachable frames never raise.
    """
    start = time.perf_counter()
    given, _ = as_poses(poses, "poses")
    n = given.shape[0]
    prev0 = None
    if q0 is not None:
        arr, _ = arm.check_q(q0, "q0")
        if arr.shape[0] != 1:
            raise InvalidInputError("q0", "one configuration of shape (7,)", f"{arr.shape}")
        prev0 = arr[0]
    threshold = RECONFIGURE_STEP if max_joint_step is None else _positive(
        max_joint_step, "max_joint_step", "a positive finite L∞ step [rad]")  # fmt: skip
    if objective not in OBJECTIVES:
        raise InvalidInputError("objective", f"one of {', '.join(OBJECTIVES)}", repr(objective))
    if weight is None:
        weight = 0.0 if objective == "smooth" else DEFAULT_WEIGHT
    elif isinstance(weight, bool) or not (isinstance(weight, int | float)
                                          and math.isfinite(weight) and weight >= 0):  # fmt: skip
        raise InvalidInputError("weight", "a finite weight >= 0", repr(weight))
    wts = _joint_weights(step_norm, joint_weights)
    spacing = _positive(spacing, "spacing", "a positive swivel spacing [rad]")
    if isinstance(max_states, bool) or not isinstance(max_states, int) or max_states < 1:
        raise InvalidInputError("max_states", "an integer >= 1", repr(max_states))

    # Everything below works in the root frame; the judge takes the poses as given.
    arm_given, arm = arm, arm.in_root()
    asked = arm_given.to_root(given)  # the poses as given, in the root frame
    targets = _onto_reach(srs_geometry(arm), asked, REACH_MOVE * position_tolerance)
    partition = swivel_partition(arm, targets)
    comps = components(partition)
    extra = np.full((n, 1), np.nan)
    if prev0 is not None:
        extra[0, 0] = float(swivel_of(arm, prev0))
    fit = alignment_fit(arm, targets)  # for the singular and the window samples
    samples = np.concatenate([feasible_samples(comps, spacing),
                              singular_samples(arm, targets, fit), extra], axis=1)  # fmt: skip
    real = np.isfinite(samples)
    sol = all_solutions(arm, targets, np.where(real, samples, 0.0))
    win = singular_windows(arm, targets, fit)
    windows = window_samples(arm, targets, fit, win)  # few frames: evaluated without padding
    q_win, valid_win = evaluate_table(arm, targets, windows)
    samples = np.concatenate([windows, samples], axis=1)
    q_samples = np.concatenate([q_win, sol.q], axis=1)
    valid = np.concatenate([valid_win, sol.valid & real[..., None]], axis=1)
    pinned = pin_exact = False
    unpinned = None  # frame 0's candidates besides q0 itself, where q0 stands for one of them
    seams = seam_joints(arm)
    if prev0 is not None:  # q0 reaches frame 0 itself: the path starts exactly there
        q_samples[0] = match_seams(seams, q_samples[0], prev0)  # ±π on q0's side
        gap = np.where(valid[0, -1], np.abs(q_samples[0, -1] - prev0).max(axis=-1), np.inf)
        with np.errstate(invalid="ignore"):  # NaN (no branch) is not valid anyway
            nearest = np.where(valid[0], np.abs(q_samples[0] - prev0).max(axis=-1), np.inf)
        if gap.min() <= PIN_TOLERANCE:
            pinned = True
        elif (exact := _solves(arm, asked[0], prev0, PIN_POSE_TOLERANCE,
                               PIN_POSE_TOLERANCE)) or (
            nearest.min() > START_GAP
            and _solves(arm, asked[0], prev0, position_tolerance, orientation_tolerance)
        ):  # fmt: skip
            # A singular spherical joint: the closed form at q0's swivel splits its first and
            # third angles its own way (maybe outside the limits), and q0 is another of that
            # continuum of solutions (to round-off), or no solution of frame 0 is near q0,
            # which the judge counts as reaching it (START_GAP): then the exact candidates
            # are searched too, from q0, and the cheaper route is kept. It stands for the
            # branch nearest it there.
            if not exact and valid[0].any():
                unpinned = (valid.copy(), q_samples[0].copy())
            with np.errstate(invalid="ignore"):
                near = np.abs(q_samples[0, -1] - prev0).max(axis=-1)
            gap = np.where(np.isfinite(near), near, np.inf)
            q_samples[0, -1, int(np.argmin(gap))] = prev0
            pinned = pin_exact = True
        if pinned:
            valid[0] = False
            valid[0, -1, int(np.argmin(gap))] = True
    reachable: NDArray[np.bool_] = np.asarray(valid.any(axis=(1, 2)))
    prepared = Prepared.of(arm, targets)
    ctx = objectives.context(arm, targets, comps, objective, down=down, head=head)
    scorer = Scorer(arm, ctx, float(weight), StepCost(wts, threshold))
    joint_weights = np.ones(7) if wts is None else wts

    def run_route(
        a: int, z: int, q_prev: NDArray[np.float64] | None, valid: NDArray[np.bool_],
        q_samples: NDArray[np.float64], pin: bool, exact: bool,
    ) -> tuple[Route, Problem]:  # fmt: skip
        """The route of the run of frames ``a:z`` from ``q_prev``, and its problem."""
        # Samples with a spherical joint exactly aligned: their splits are free (splits.py).
        free = np.zeros_like(valid[a:z])
        free[valid[a:z]] = splits.free(arm, q_samples[a:z][valid[a:z]])
        run_free = free if free.any() else None
        sampled = np.zeros((n, 2), dtype=bool)
        sampled[a:z] = usable_elbows(valid[a:z])
        problem = Problem(arm, np.arange(a, z), comps, scorer, q_prev, joint_weights, prepared,
                          sampled, pin, exact)  # fmt: skip
        route = _searched(arm, problem, samples[a:z], q_samples[a:z], valid[a:z], max_states,
                          windows.shape[1], run_free, win)  # fmt: skip
        if threshold < RECONFIGURE_STEP and _largest_step(problem, route) > threshold:
            # The path needs steps beyond max_joint_step: the route of least motion (searched
            # at the default threshold) may exceed it less than the one that avoided it.
            loose = replace(problem, scorer=Scorer(arm, ctx, float(weight),
                                                   StepCost(wts, RECONFIGURE_STEP)))  # fmt: skip
            other = _searched(arm, loose, samples[a:z], q_samples[a:z], valid[a:z],
                              max_states, windows.shape[1], run_free, win)  # fmt: skip
            if _largest_step(problem, other) < _largest_step(problem, route):
                route = other
        return route, problem

    q = np.empty((n, 7))
    swivel = np.full(n, np.nan)
    branch = np.full(n, -1, dtype=np.int64)
    q_prev = prev0
    for a, z in _runs(reachable):
        route, problem = run_route(a, z, q_prev, valid, q_samples, pinned and a == 0,
                                   pin_exact and a == 0)  # fmt: skip
        if a == 0 and unpinned is not None:  # q0 as frame 0, or an exact frame 0 from q0
            other_valid, other_q0 = unpinned
            other_q = q_samples.copy()
            other_q[0] = other_q0
            free_route, free_problem = run_route(a, z, q_prev, other_valid, other_q, False,
                                                 False)  # fmt: skip
            if _route_cost(free_problem, free_route, None) < _route_cost(problem, route, None):
                route = free_route
        q[a:z], swivel[a:z], branch[a:z] = route.q, route.swivel, route.branch
        q_prev = route.q[-1]
    status = np.full(n, "ok", dtype=object)
    if not reachable.all():
        bad = np.flatnonzero(~reachable)
        closest = solve(
            arm,
            asked[bad],
            "analytic",
            position_tolerance=position_tolerance,
            orientation_tolerance=orientation_tolerance,
        )  # fmt: skip  (root frame)
        q[bad] = closest.q  # the closest configuration, or a solution the samples missed
        status[bad] = closest.status
        found = closest.success
        swivel[bad[found]] = closest.details["swivel"][found]
        branch[bad[found]] = closest.details["branch"][found]
    # An angle at its joint's ±π seam on its predecessor's side (match_seams): the search and
    # the refinement compare them so, and a frame left as the closed form wrote it is not a jump.
    with np.errstate(invalid="ignore"):
        at_seam = bool((np.abs(q[:, seams]) > math.pi - SEAM).any())
    previous = prev0
    for t in range(n) if at_seam else ():  # frame by frame: each follows the one before
        if previous is not None and np.isfinite(q[t]).all():
            q[t] = match_seams(seams, q[t], previous)
        previous = q[t] if np.isfinite(q[t]).all() else previous
    success, judged, pos, ori = judge(arm_given, given, q, status,
                                      position_tolerance=position_tolerance,
                                      orientation_tolerance=orientation_tolerance)  # fmt: skip
    judged = judged.astype(object)
    steps = np.abs(np.diff(q, axis=0)).max(axis=1) if n > 1 else np.zeros(0)
    jump = np.zeros(n, dtype=bool)
    solved_idx = np.flatnonzero(success)
    if solved_idx.size:
        gaps = np.abs(np.diff(q[solved_idx], axis=0)).max(axis=1) if solved_idx.size > 1 else []
        jump[solved_idx[1:]] = np.asarray(gaps) > threshold
        if prev0 is not None:
            jump[solved_idx[0]] = np.abs(q[solved_idx[0]] - prev0).max() > threshold
    judged[jump & success] = STATUS_RECONFIGURE
    cost = _total_cost(scorer, Route(swivel, branch, q), success & (branch >= 0), prev0)
    return TrackResult(
        q=readonly(q), success=readonly(success), status=readonly(judged.astype(str)),
        swivel=readonly(swivel), branch=readonly(branch), position_error=readonly(pos),
        orientation_error=readonly(ori), joint_step=readonly(steps), threshold=threshold,
        objective=objective, cost=cost, partition=partition,
        solve_time=time.perf_counter() - start,
    )  # fmt: skip


def _searched(
    arm: Arm, p: Problem, samples: NDArray[np.float64], q_all: NDArray[np.float64],
    valid: NDArray[np.bool_], max_states: int, windows: int, free: NDArray[np.bool_] | None,
    win: Windows,
) -> Route:  # fmt: skip
    """:func:`_best_route`; along a run that holds a joint nearly aligned, the cheaper of two.

    Where the run stays in narrow singular windows for
    :data:`~arm_ik.trajectory.search.HELD_NARROW` frames or more, the search is run again with
    those frames pruned on finer sheets (``fine_narrow``) and the cheaper refined route kept:
    each alone loses paths the other follows (paper arm, wrist held 1e-3 rad from straight,
    ``docs/trajectories.md``). No run of the benchmark seeds' paths has such a stretch.
    """
    route = _best_route(arm, p, samples, q_all, valid, max_states, windows, free, win)
    if holds_narrow(win, p.frames):
        other = _best_route(arm, p, samples, q_all, valid, max_states, windows, free, win,
                            fine_narrow=True)  # fmt: skip
        if _route_cost(p, other, None) < _route_cost(p, route, None):
            route = other
    return route


def _best_route(
    arm: Arm, p: Problem, samples: NDArray[np.float64], q_all: NDArray[np.float64],
    valid: NDArray[np.bool_], max_states: int, windows: int, free: NDArray[np.bool_] | None,
    win: Windows, *, fine_narrow: bool = False,
) -> Route:  # fmt: skip
    """Sweep forwards and backwards, join the two at their best meeting frame, refine.

    The DP is exact only on its candidates and keeps a band of states around the cheapest
    ones; a forward path can head into a dead end it cannot see (a joint limit, or a joint at
    ±π, that only a reconfiguration leaves) while a path around it lies outside the band. The
    backward sweep sees that dead end from the other side, so the route may follow the forward
    states up to any frame and the backward ones after it
    (:func:`~arm_ik.trajectory.search.meet`). A backward sweep starts from the frame after each
    jump (up to :data:`REPAIRS`). Where the refined route still has a step above
    :data:`~arm_ik.trajectory.search.STEEP_STEP`, one more starts free from the run's last
    frame; the best meeting of it with the forward sweep, refined, replaces the route if it
    costs less. A path whose refined route has no such step never runs it.

    ``free`` marks the samples with an exactly aligned joint (:mod:`~arm_ik.trajectory.splits`),
    or is ``None``: the sweeps also offer them split towards each state, and the refinement
    holds the frames whose split the search chose so. ``win``: the path's singular windows,
    whose narrow ones every sweep carries its states through (and, with ``fine_narrow``, prunes
    on finer sheets: :func:`~arm_ik.trajectory.search.sweep`).
    """
    forward = sweep(arm, p.prepared, samples, q_all, valid, p.scorer, p.frames, p.q_prev,
                    max_states=max_states, windows=windows, free=free, carried=win,
                    fine_narrow=fine_narrow)  # fmt: skip

    def refined(route: Route) -> Route:
        if free is None and not p.pin_exact:
            return polish(p, local(p, polish(p, route)))
        held = p.holding(route)  # frames split unlike the closed form stay so (splits.py)
        route = polish(held, local(held, polish(held, route)))
        if held.held is None or free is None:
            return route
        route = smooth_held(held, route)  # their splits made continuous, then the rest again
        return polish(held.holding(route), route)

    route = backtrack(forward, int(np.argmin(forward[-1].cost)))
    for _ in range(REPAIRS):
        steps = np.abs(np.diff(route.q, axis=0)).max(axis=1)
        jumps = np.flatnonzero(steps > p.scorer.step.threshold)
        if jumps.size == 0:
            break
        k = int(jumps[0])  # the first jump k -> k + 1: sweep back from frame k + 1 to the start
        back = sweep(arm, p.prepared, samples[k::-1], q_all[k::-1], valid[k::-1], p.scorer,
                     p.frames[k::-1], route.q[k + 1], max_states=max_states, windows=windows,
                     free=None if free is None else free[k::-1], carried=win,
                     fine_narrow=fine_narrow)  # fmt: skip
        head = meet(p.scorer, forward[: k + 1], back[::-1])
        if _route_cost(p, head, route.q[k + 1]) + 1e-12 < _route_cost(
            p, _cut(route, k + 1), route.q[k + 1]
        ):
            route = Route(np.concatenate([head.swivel, route.swivel[k + 1 :]]),
                          np.concatenate([head.branch, route.branch[k + 1 :]]),
                          np.concatenate([head.q, route.q[k + 1 :]]))  # fmt: skip
        else:
            break
    route = refined(route)
    if _steep(route).size:  # still a steep step: a backward sweep from the run's far end
        back = sweep(arm, p.prepared, samples[::-1], q_all[::-1], valid[::-1], p.scorer,
                     p.frames[::-1], None, max_states=max_states, windows=windows,
                     free=None if free is None else free[::-1], carried=win,
                     fine_narrow=fine_narrow)  # fmt: skip
        joined = refined(meet(p.scorer, forward, back[::-1]))
        if _route_cost(p, joined, None) + 1e-12 < _route_cost(p, route, None):
            route = joined
    return route


def _solves(
    arm: Arm, target: NDArray[np.float64], q: NDArray[np.float64], position: float,
    orientation: float,
) -> bool:  # fmt: skip
    """Whether ``q`` (7,) is within the limits and reaches ``target`` (4, 4).

    Pinocchio's FK within ``position`` [m] and ``orientation`` [rad].
    """
    if not bool(arm.within_limits(q)):
        return False
    reached = arm.fk(q)
    return bool(position_error(target, reached) <= position
                and orientation_error(target, reached) <= orientation)  # fmt: skip


def _largest_step(p: Problem, route: Route) -> float:
    """The largest L∞ step [rad] of ``route``, from ``p.q_prev`` (if any) on."""
    q = route.q if p.q_prev is None else np.vstack([p.q_prev, route.q])
    return float(np.abs(np.diff(q, axis=0)).max(initial=0.0))


def _steep(route: Route) -> NDArray[np.intp]:
    """The steps ``t → t + 1`` of ``route`` above :data:`~arm_ik.trajectory.search.STEEP_STEP`."""
    steps = np.abs(np.diff(route.q, axis=0)).max(axis=1)
    return np.flatnonzero(steps > STEEP_STEP)


def _cut(route: Route, stop: int) -> Route:
    return Route(route.swivel[:stop], route.branch[:stop], route.q[:stop])


def _route_cost(p: Problem, route: Route, q_next: NDArray[np.float64] | None) -> float:
    """Search cost of ``route`` from ``p.q_prev`` (if any) to ``q_next`` (if any)."""
    q = route.q
    steps = [q[:1] - p.q_prev] if p.q_prev is not None else []
    last = [q_next[None] - q[-1:]] if q_next is not None else []
    diff = np.concatenate([*steps, np.diff(q, axis=0), *last])
    obj = p.scorer.objective(p.frames[: q.shape[0]], route.branch, route.swivel, q)
    return float(p.scorer.step(diff).sum() + obj.sum())


def _total_cost(
    scorer: Scorer, route: Route, reachable: NDArray[np.bool_], q_prev: NDArray[np.float64] | None
) -> float:
    """Step costs (between solved neighbours, no penalty) plus weighted residuals."""
    idx = np.flatnonzero(reachable)
    if idx.size == 0:
        return 0.0
    q = route.q[idx]
    plain = StepCost(scorer.step.weights, math.inf)
    cost = float(plain(np.diff(q, axis=0)).sum()) if idx.size > 1 else 0.0
    if q_prev is not None:
        cost += float(plain(q[0] - q_prev))
    frames = idx.astype(np.intp)
    cost += float(scorer.objective(frames, route.branch[idx], route.swivel[idx], q).sum())
    return cost
