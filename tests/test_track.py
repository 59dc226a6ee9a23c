"""arm_ik.track: continuity, exactness, objectives, paths, bad input and the CLI, on real arms.

Paths are FK of smooth in-limit joint paths (reachable and continuous by construction), so the
generating joint path is a witness: a continuous solution exists, and its largest step is the
yardstick of the issue's goal (no step larger than 1.5× it).
"""

from __future__ import annotations

import contextlib
import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import arm_ik
from arm_ik import track
from arm_ik.analytic import all_solutions, srs_geometry, swivel_of
from arm_ik.catalog import human_urdf_path
from arm_ik.cli import main
from arm_ik.exceptions import ArmIKError, InvalidInputError, InvalidPoseError
from arm_ik.numeric import wrap
from arm_ik.trajectory import (
    STATUS_RECONFIGURE,
    circle,
    demo_path,
    figure_eight,
    line,
    random_joint_path,
    read_csv,
)
from arm_ik.trajectory.candidates import (
    alignment,
    components,
    singular_samples,
    singular_windows,
    window_samples,
)
from arm_ik.trajectory.objectives import HEAD_IN_CLAVICLE, context, elbow_points, kim_criterion

ARMS = ("paper", "human-left", "human-right")
FRAMES = 40
GOAL_RATIO = 1.5  # the goal: no step larger than 1.5× the generating path's largest


@pytest.fixture(scope="module")
def arms() -> dict[str, arm_ik.Arm]:
    return {name: arm_ik.load_arm(name) for name in ARMS}


def _path(arm: arm_ik.Arm, seed: int, n: int = FRAMES) -> arm_ik.trajectory.HandPath:
    return random_joint_path(arm, n, np.random.default_rng(seed))


def _follows(arm: arm_ik.Arm, seed: int, why: str) -> None:
    """``track`` from ``q0`` meets every goal on the benchmark-length path of ``seed``."""
    path = _path(arm, seed, 200)
    res = track(arm, path.poses, q0=path.q[0])
    assert res.success.all() and res.reconfigurations.size == 0, f"{seed=}: {why}"
    assert res.max_step <= GOAL_RATIO * path.max_step, f"{seed=} {res.max_step=}: {why}"
    assert res.joint_step.max() <= 0.1, f"{seed=}: {why}"


@pytest.mark.parametrize("name", ARMS)
def test_follows_a_smooth_joint_path_exactly_and_continuously(arms: dict, name: str) -> None:
    arm = arms[name]
    for seed in (100, 101):
        path = _path(arm, seed)
        res = track(arm, path.poses, q0=path.q[0])
        assert res.success.all(), f"{name=} {seed=}: {np.unique(res.status)}"
        assert (res.status == "ok").all(), f"{name=} {seed=}"
        assert res.max_step <= GOAL_RATIO * path.max_step, f"{name=} {seed=}"
        assert res.position_error.max() < 1e-12 and res.orientation_error.max() < 1e-12
        assert arm.within_limits(res.q).all()
        # Each frame is the closed form at the reported swivel and branch.
        sol = all_solutions(arm, path.poses, res.swivel)
        rows = np.arange(len(res))
        assert np.abs(sol.q[rows, res.branch] - res.q).max() < 1e-12, f"{name=}"
        assert sol.valid[rows, res.branch].all()
        # With q0 solving frame 0, the path starts at q0 itself.
        assert np.abs(res.q[0] - path.q[0]).max() < 1e-6  # q0 pinned, to the conditioning
        steps = np.abs(np.diff(res.q, axis=0)).max(axis=1)
        assert np.allclose(res.joint_step, steps) and res.joint_step.shape == (FRAMES - 1,)


@pytest.mark.parametrize(
    ("seed", "why"),
    [(30, "the least-motion path heads into q5 = π: a band of swivels keeps one that does not"),
     (47, "the least-motion path reaches q1 = −π, where only a 2π jump goes on"),
     (23, "the wrist passes within 0.31° of its singularity (q6 = 0), branch labels swap")],
)  # fmt: skip
def test_paper_paths_that_once_jumped_are_followed_continuously(
    arms: dict, seed: int, why: str
) -> None:
    # Random paper-arm paths of the benchmark (200 frames) on which the tracker of the first
    # version jumped by 0.53, 2.54 and 0.89 rad (scripts/bench_track.py --against a2554e7).
    arm = arms["paper"]
    path = _path(arm, seed, 200)
    res = track(arm, path.poses, q0=path.q[0])
    assert res.success.all() and res.reconfigurations.size == 0, f"{seed=}: {why}"
    assert res.max_step <= GOAL_RATIO * path.max_step, f"{seed=} {res.max_step=}: {why}"
    assert res.position_error.max() < 1e-12 and res.orientation_error.max() < 1e-12


@pytest.mark.parametrize(
    ("seed", "why"),
    [(56, "at 16 states: a 1.574 rad reconfiguration at step 45"),
     (107, "at 16 states: a 1.524 rad reconfiguration at step 130"),
     (154, "at 16 states: 1.58x the generating path's largest step, at the last step"),
     (191, "at 16 and 32 states: 1.94x at step 118, one family's band filled the budget"),
     (236, "held out, at 32 states: 3.44x")],
)  # fmt: skip
def test_paper_paths_lost_to_pruning_are_followed(arms: dict, seed: int, why: str) -> None:
    # Random paper-arm paths (200 frames; 236 is of the held-out seeds 200-399) that the search
    # lost by pruning when it kept fewer states per frame; the default follows them
    # (search.MAX_STATES).
    _follows(arms["paper"], seed, why)


@pytest.mark.parametrize(
    ("name", "seed", "why"),
    [("human-left", 226, "held out: a 1.456 rad reconfiguration at frame 42"),
     ("human-right", 226, "held out: the mirror of human-left 226"),
     ("human-left", 430, "fresh: 3.28x, ten steps above 0.1 rad"),
     ("paper", 607, "untouched (600-799): a reconfiguration before this sweep"),
     ("paper", 661, "untouched (600-799): a reconfiguration before this sweep")],
)  # fmt: skip
def test_paths_with_a_steep_step_get_a_sweep_from_the_far_end(
    arms: dict, name: str, seed: int, why: str
) -> None:
    # Paths of the held-out (200-399), fresh (400-599) and untouched (600-799) seeds on which
    # the refined route of the forward search, its repairs included, kept a step above
    # search.STEEP_STEP (226: a continuation near the generating path lost its bin to a
    # dead-end state). A DP swept from the run's far end, joined to the forward one where
    # they meet best, follows them. The sweep was chosen on 226 and 430; 607 and 661 were run
    # only after it. With this search (continuations at the usable elbow signs only) 430 and
    # 661 fail without the sweep; 226 and 607 are followed by the forward search alone.
    _follows(arms[name], seed, f"{name}: {why}")


@pytest.mark.parametrize(
    ("seed", "why"),
    [(492, "fresh (400-599): a 0.2995 rad reconfiguration out of q0, 8.28x"),
     (921, "fresh (800-999), found after the move: a 3.132 rad flip at frame 4, 172x")],
)  # fmt: skip
def test_steps_across_a_joints_wrap_are_followed(arms: dict, seed: int, why: str) -> None:
    # Paper seed 492: q0 has q3 = 3.07 rad, and at q0's swivel in frame 1 the branch is across
    # q3's wrap at ±π (q3 = -3.14). Before the search's move on the wrapped residual
    # (kernels._wrapped_move), no state of frame 1 came within 0.27 rad of the generating path
    # (0.0285 rad from q0) and the route reconfigured there. Seed 921 (q7 at 3.08 rad) was
    # first run, with both versions, after the move was in the code.
    _follows(arms["paper"], seed, why)


def test_a_path_ending_on_a_joint_limit_is_followed(arms: dict) -> None:
    # Human-left seed 768 (untouched seeds 600-799): the route slides along q7's lower limit
    # (-pi/4) to the last frame. With those frames solved free in the polish (before it held a
    # frame at its piece's end whose gradient points out), the last step was 0.0437 rad, 1.70x
    # the generating path's largest; now 0.99x.
    _follows(arms["human-left"], 768, "a route along q7's limit")


def test_the_polish_step_solves_the_free_frames_with_the_fixed_ones_held() -> None:
    # banded.bounded_step: a frame with equal bounds (a pinned q0) stays put, a frame whose
    # solution leaves its bounds is held at the bound it crossed, and the others solve the
    # system given those (clipping the free solution instead was wrong by their coupling).
    from arm_ik.trajectory.banded import bounded_step as _bounded_step

    rng = np.random.default_rng(7)
    n = 30
    off = rng.uniform(-1.0, 1.0, n - 1)
    diag = np.abs(np.concatenate([[0.0], off])) + np.abs(np.concatenate([off, [0.0]])) + 0.5
    a = np.diag(diag) + np.diag(off, 1) + np.diag(off, -1)  # diagonally dominant: SPD
    band = np.stack([np.concatenate([[0.0], off]), diag])
    grad = rng.normal(0.0, 1.0, n)
    lo, hi = np.full(n, -0.3), np.full(n, 0.3)
    lo[0] = hi[0] = 0.0  # pinned
    x = _bounded_step(band, grad, lo, hi)
    assert x[0] == 0.0 and (lo <= x).all() and (x <= hi).all()
    fixed = (x == lo) | (x == hi)
    assert 1 < fixed.sum() < n  # the bounds are active somewhere, not everywhere
    free = ~fixed
    np.testing.assert_allclose((a @ x + grad)[free], 0.0, atol=1e-12)
    # Without active bounds it is the plain solve.
    wide = _bounded_step(band, grad, np.full(n, -1e9), np.full(n, 1e9))
    np.testing.assert_allclose(wide, np.linalg.solve(a, -grad), atol=1e-10)


@pytest.mark.parametrize("seed", [2, 5])
def test_a_route_pressed_against_a_joints_wrap_is_polished_to_convergence(
    arms: dict, seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Paper seeds 2 and 5: the route rests against q7's wrap at -pi (seed 2: within 8e-7 rad
    # of it at frames 88-113), closer than the polish's difference step. Its central
    # differences straddled the wrap (slopes of ~6e6 rad/rad), the model predicted decreases
    # that raised the cost, and the polish crept on to its 30 iterations; the route still
    # changed when given more. Now a side across a wrap is left out of the difference and the
    # wrap is the frame's wall: the polish stops by itself, and more iterations change nothing.
    from functools import partial

    from arm_ik.trajectory import refine, tracker

    path = _path(arms["paper"], seed, 200)
    res = track(arms["paper"], path.poses, q0=path.q[0])
    assert res.success.all() and (np.abs(res.q[:, 6] + math.pi) < 1e-6).any()
    longest = partial(refine.polish, iterations=3 * refine.POLISH_ITERATIONS)
    monkeypatch.setattr(tracker, "polish", longest)
    longer = track(arms["paper"], path.poses, q0=path.q[0])
    np.testing.assert_array_equal(longer.q, res.q)


@pytest.mark.parametrize(
    ("name", "seed"), [("paper", 0), ("paper", 5), ("human-left", 3), ("human-left", 9)]
)
def test_the_refined_route_is_a_stationary_point_of_its_cost(
    arms: dict, name: str, seed: int
) -> None:
    # The polish is a Newton method (central differences of q(φ) to second order, the fixed
    # and jumping frames held): it converges to where the route's cost Σ|Δq|² no longer
    # changes to first order in any frame's swivel that is free to move (inside its feasible
    # piece, its branch continuous there). Measured (max |derivative| / scale; eeafc9f): paper
    # 0, 9.7e-12; paper 5, 1.3e-14; human-left 3, 2.4e-12; human-left 9, 5.5e-12. The Gauss–Newton
    # polish of 53374aa left 5.4e-2 on human-left 3 (it converged linearly, at relative gains
    # of ~1e-5 per iteration, and stopped at its 30 iterations); the Newton polish of 2de1479
    # left 6.3e-5 on human-left 9, where frames at the end of their piece were solved free
    # each step (their one-sided rows drew their neighbours to their bounds, and it crept).
    arm = arms[name]
    path = _path(arm, seed, 200)
    res = track(arm, path.poses, q0=path.q[0])
    assert res.success.all() and res.reconfigurations.size == 0
    rows = np.arange(len(res))

    def at(offset: float) -> tuple[np.ndarray, np.ndarray]:
        sol = all_solutions(arm, path.poses, res.swivel + offset)
        return sol.q[rows, res.branch], sol.valid[rows, res.branch]

    h, wall = 1e-6, 1e-4
    (q_m, ok_m), (q_p, ok_p) = at(-h), at(h)
    (w_m, in_m), (w_p, in_p) = at(-wall), at(wall)
    # Free: valid and continuous within ±wall (not on a limit), and every joint 0.01 rad or
    # more from ±π: the closed form wraps there, and the route may rest against that wall or
    # approach it by shortened moves (refine._shorten), converging more slowly.
    inside = ok_m & ok_p & in_m & in_p & (np.abs(w_p - w_m).max(axis=1) < 0.1)
    inside &= (np.abs(res.q) < math.pi - 0.01).all(axis=1)
    inside[0] = False  # q0 pinned
    g = (q_p - q_m) / (2 * h)  # ∂q_t/∂φ_t
    prev = np.vstack([path.q[:1], res.q[:-1]])
    nxt = np.vstack([res.q[1:], res.q[-1:]])
    last = rows == len(res) - 1
    grad = ((res.q - prev) * g).sum(axis=1) - ((nxt - res.q) * g).sum(axis=1) * ~last
    scale = np.abs(g).sum(axis=1) * np.abs(res.q - prev).max()
    assert inside.sum() > 100
    assert np.abs(grad[inside]).max() <= 1e-6 * max(scale.max(), 1e-12), (
        f"{name} {seed=}: {np.abs(grad[inside]).max():.3g}"
    )


def test_a_path_through_a_singular_window_changes_label_continuously(arms: dict) -> None:
    # Paper seed 92 (bench, 200 frames) passes 0.26° from the shoulder's alignment at frame 7;
    # its branch label swaps 1 -> 3 at frame 8 and the joints turn ~1 rad per mrad of swivel.
    # Without the window samples the search lost the path there (12 frames: 7.7x its step).
    arm = arms["paper"]
    path = _path(arm, 92, 200)
    res = track(arm, path.poses[:12], q0=path.q[0])
    gen = np.abs(np.diff(path.q[:12], axis=0)).max()
    assert res.success.all() and res.reconfigurations.size == 0
    assert res.max_step <= GOAL_RATIO * gen, res.max_step / gen
    assert {1, 3} <= set(res.branch.tolist())  # the label swap of the generating path


@pytest.mark.parametrize(
    ("name", "start", "why"),
    [("paper", [0.3, 0.0, -0.2, 1.0, 0.4, 0.0, 0.1], "q2 = q6 = 0: shoulder and wrist aligned"),
     ("human-left", [0.5, math.pi / 2, 0.2, 0.8, 0.3, 0.0, 0.0], "q2 = π/2: the shoulder's "
      "gimbal lock, the arm raised sideways")],
)  # fmt: skip
def test_a_q0_at_a_singular_joint_is_where_the_path_starts(
    arms: dict, name: str, start: list[float], why: str
) -> None:
    # At a singular spherical joint only the sum (or difference) of its first and third angles
    # reaches the hand: the closed form at q0's swivel splits them its own way, 0.40 / 0.50 rad
    # from q0, so q0 was not pinned. The path started 0.40 / 0.21 rad from q0: frame 0 marked
    # "reconfigure" on the paper arm, a 0.21 rad jump on human-left (whose largest step was
    # then 2.1x the generating path's).
    arm = arms[name]
    q0 = np.asarray(start)
    gen = _path(arm, 0, 200)
    q = np.clip(gen.q - gen.q[0] + q0, arm.lower, arm.upper)  # a smooth path leaving q0
    poses = arm.fk(q)
    closed = all_solutions(arm, poses[0], float(swivel_of(arm, q0)))
    assert np.nanmin(np.abs(closed.q - q0).max(axis=-1)) > 0.1, why  # not the closed form's
    res = track(arm, poses, q0=q0)
    assert np.array_equal(res.q[0], q0), why  # the path starts at q0 itself
    assert (res.status == "ok").all() and res.reconfigurations.size == 0, why
    assert res.max_step <= GOAL_RATIO * np.abs(np.diff(q, axis=0)).max(), why
    assert res.position_error.max() < 1e-12 and res.orientation_error.max() < 1e-12
    # Frame 0 a little off q0's pose: every exact solution of it may be far from q0 (a gimbal
    # tilts towards a tiny offset by turning its split): from the paper arm's q0 the route swung
    # out and back, 0.19-0.25 rad to frame 0 and 0.17-0.21 rad to frame 1 (3.5-4.2x, under the
    # threshold). A q0 the judge counts as reaching frame 0 may be frame 0 itself, with its own
    # error, where that route costs less than one through an exact frame 0.
    gen_step = np.abs(np.diff(q, axis=0)).max()
    for offset in (1e-9, 5e-6):
        moved = poses.copy()
        moved[0, 0, 3] += offset
        near = track(arm, moved, q0=q0)
        assert near.success.all() and near.reconfigurations.size == 0, (why, offset)
        assert near.max_step <= GOAL_RATIO * gen_step, (why, offset)
        assert np.abs(near.q[0] - q0).max() <= 0.25 * gen_step, (why, offset)  # no swing
        assert near.position_error[1:].max() < 1e-12, (why, offset)
        if np.array_equal(near.q[0], q0):
            assert near.position_error[0] == pytest.approx(offset, rel=1e-3), (why, offset)
        else:
            assert near.position_error[0] < 1e-12, (why, offset)
        if name == "paper":  # no exact frame 0 within 0.218 rad of q0: q0 itself
            assert np.array_equal(near.q[0], q0), (why, offset)
    # Beyond the judge's tolerance q0 is a start configuration, not frame 0: frame 0 is exact.
    moved = poses.copy()
    moved[0, 0, 3] += 2e-5
    far = track(arm, moved, q0=q0)
    assert np.abs(far.q[0] - q0).max() > 1e-6 and far.position_error[0] < 1e-12, why


def test_a_free_split_moves_without_moving_the_hand(arms: dict) -> None:
    # splits.towards: at an exactly aligned spherical joint, (t1 + λ, t3 − σλ) is the same hand
    # pose; the split is moved towards a reference within the limits, and nothing else moves.
    from arm_ik.trajectory import splits

    for name, j, value in (("paper", 5, 0.0), ("human-left", 1, math.pi / 2)):
        arm = arms[name]
        rng = np.random.default_rng(4)
        q = np.clip(rng.uniform(arm.lower, arm.upper, (50, 7)), arm.lower, arm.upper)
        q[:25, j] = value  # 25 aligned, 25 not
        ref = np.clip(q + rng.normal(0.0, 0.3, q.shape), arm.lower, arm.upper)
        assert splits.free(arm, q).tolist() == [True] * 25 + [False] * 25
        moved = splits.towards(arm, q, ref, (0.0, 0.05))
        assert moved.shape == (2, 50, 7)
        pose, reached = arm.fk(q), arm.fk(moved[0])
        assert np.abs(reached - pose).max() < 1e-12, name  # the hand stays
        assert arm.within_limits(moved[0]).all() and arm.within_limits(moved[1]).all()
        np.testing.assert_array_equal(moved[:, 25:], np.broadcast_to(q[25:], (2, 25, 7)))
        first = 0 if j == 1 else 4
        cols = [first, first + 2]
        before = np.abs(q[:25, cols] - ref[:25, cols]).max(axis=1)
        after = np.abs(moved[0][:25][:, cols] - ref[:25, cols]).max(axis=1)
        assert (after <= before + 1e-12).all() and (after < before - 0.05).sum() > 10, name
        others = [c for c in range(7) if c not in cols]
        np.testing.assert_array_equal(moved[0][:, others], q[:, others])


@pytest.mark.parametrize(
    ("name", "joint", "value", "seed", "before"),
    [("paper", 5, 0.0, 0, "a 1.326 rad reconfiguration at frame 66"),
     ("paper", 1, 0.0, 1, "a 0.477 rad reconfiguration at frame 1"),
     ("human-left", 1, math.pi / 2, 1, "a 0.823 rad reconfiguration at frame 1"),
     ("paper", 5, 0.0, 6, "with the search's band of splits alone, unsmoothed, 2.07x")],
)  # fmt: skip
def test_a_path_that_keeps_a_joint_aligned_is_followed_continuously(
    arms: dict, name: str, joint: int, value: float, seed: int, before: str
) -> None:
    # A smooth joint path with the paper arm's wrist held straight (q6 = 0) or shoulder at
    # q2 = 0, or the human arm's shoulder held at its gimbal lock (q2 = π/2): every frame is
    # on a singularity, where the closed form splits the joint's first and third angles its own
    # way and those splits jump from frame to frame. Before splits.py: ``before``.
    from arm_ik.trajectory import splits

    arm = arms[name]
    gen = _path(arm, seed, 200)
    q = gen.q.copy()
    q[:, joint] = value
    res = track(arm, arm.fk(q), q0=q[0])
    assert (res.status == "ok").all() and res.reconfigurations.size == 0, before
    assert res.max_step <= GOAL_RATIO * np.abs(np.diff(q, axis=0)).max(), before
    assert res.joint_step.max() <= 0.1
    assert res.position_error.max() < 2e-12 and res.orientation_error.max() < 2e-12
    assert arm.within_limits(res.q).all() and np.array_equal(res.q[0], q[0])
    # The route lies on the singularity: its splits are not the closed form's.
    on = splits.free(arm, res.q)
    closed = all_solutions(arm, arm.fk(q), res.swivel)
    rows = np.arange(len(res))
    apart = np.abs(closed.q[rows, res.branch] - res.q).max(axis=1) > 1e-6
    assert on.sum() > 150 and apart.sum() > 100, (on.sum(), apart.sum())


def test_a_narrow_singular_window_is_measured_at_its_singular_swivel(arms: dict) -> None:
    # The paper arm's wrist held 1e-9 rad from straight: its window is ~1e-9 rad of swivel
    # wide. From the fitted sinusoid's peak (arccos of 1 − 5e-19) its width came out 0 or
    # ~2e-8 rad at random, and the window samples missed the path's swivels.
    from arm_ik.trajectory.search import CARRY

    arm = arms["paper"]
    q = _path(arm, 1, 200).q.copy()
    q[:, 5] = 1e-9
    win = singular_windows(arm, arm.fk(q))
    width = np.where(win.sharp[:, 1, :, 0], win.width[:, 1, :, 0], np.inf)  # wrist, aligned
    e = np.argmin(width, axis=1)
    rows = np.arange(200)
    assert (width[rows, e] > 0).all() and (width[rows, e] <= 2e-9).all()
    # The path's own swivel lies inside the window, where the search carries its states.
    offset = wrap(np.array([swivel_of(arm, c) for c in q]) - win.centre[rows, 1, e, 0])
    assert (np.abs(offset) <= CARRY * width[rows, e]).all()


@pytest.mark.parametrize(
    ("name", "joint", "value", "seed", "before"),
    [("paper", 5, 1e-9, 1, "a 0.862 rad reconfiguration at frame 1"),
     ("paper", 5, 1e-7, 1, "a 0.287 rad reconfiguration at frame 6"),
     ("human-left", 1, math.pi / 2 - 1e-7, 3, "reconfigurations at frames 64 and 72, 5.67x")],
)  # fmt: skip
def test_a_path_that_keeps_a_joint_nearly_aligned_is_followed_continuously(
    arms: dict, name: str, joint: int, value: float, seed: int, before: str
) -> None:
    # The paper arm's wrist held 1e-9 or 1e-7 rad from straight, the human arm's shoulder as
    # close to its gimbal lock: every frame lies inside a singular window about that narrow,
    # where the joint's first and last angles turn by up to π within it, and the hand moves
    # the window by ~0.02 rad of swivel per frame. On 5fc589d: ``before``.
    arm = arms[name]
    q = _path(arm, seed, 200).q.copy()
    q[:, joint] = value
    res = track(arm, arm.fk(q), q0=q[0])
    assert (res.status == "ok").all() and res.reconfigurations.size == 0, before
    assert res.max_step <= GOAL_RATIO * np.abs(np.diff(q, axis=0)).max(), before
    assert res.position_error.max() < 2e-12 and res.orientation_error.max() < 2e-12
    assert arm.within_limits(res.q).all()


def _rounded(poses: np.ndarray, step: float) -> np.ndarray:
    """``poses`` as a CSV file of that resolution holds them: positions and quaternions rounded."""
    from scipy.spatial.transform import Rotation

    out = poses.copy()
    out[:, :3, 3] = np.round(poses[:, :3, 3] / step) * step
    quat = np.round(Rotation.from_matrix(poses[:, :3, :3]).as_quat() / step) * step
    out[:, :3, :3] = Rotation.from_quat(quat).as_matrix()
    return out


@pytest.mark.parametrize(
    ("value", "rounding", "before"),
    [(1e-3, 0.0, "a 0.299 rad reconfiguration at frame 85, 6.11x"),
     (0.0, 1e-6, "a reconfiguration, 6.11x")],
)  # fmt: skip
def test_a_path_that_holds_a_joint_in_narrow_windows_keeps_a_band_of_splits(
    arms: dict, value: float, rounding: float, before: str
) -> None:
    # The paper arm's wrist held 1e-3 rad from straight, or straight with the poses rounded as a
    # CSV file's 6 decimals (aligned at no frame: each about 1e-9 rad from it). The joint's split
    # drifted with the least motion into q7's wrap at -pi and the route reconfigured (4f82b31:
    # ``before``). Along such a stretch the search runs again on finer sheets, a band of splits
    # (search.holds_narrow), and the cheaper route is kept.
    from arm_ik.trajectory.candidates import singular_windows
    from arm_ik.trajectory.search import holds_narrow

    arm = arms["paper"]
    q = _path(arm, 0, 200).q.copy()
    q[:, 5] = value
    poses = arm.fk(q) if rounding == 0.0 else _rounded(arm.fk(q), rounding)
    frames = np.arange(200)
    assert holds_narrow(singular_windows(arm, poses), frames)
    assert not holds_narrow(singular_windows(arm, arm.fk(_path(arm, 0, 200).q)), frames)
    res = track(arm, poses, q0=q[0])
    assert (res.status == "ok").all() and res.reconfigurations.size == 0, before
    assert res.max_step <= GOAL_RATIO * np.abs(np.diff(q, axis=0)).max(), before
    assert res.position_error[1:].max() < 2e-12 and res.orientation_error[1:].max() < 2e-12
    assert arm.within_limits(res.q).all()


@pytest.mark.parametrize(
    ("name", "side", "before"),
    [("human-left", "lower", "50 reconfigurations, 107x"),  # the elbow straight
     ("paper", "upper", "90 reconfigurations, 126x")],  # folded to its limit
)  # fmt: skip
def test_a_path_with_the_elbow_held_at_a_limit_and_rounded_poses_is_followed(
    arms: dict, name: str, side: str, before: str
) -> None:
    # The elbow held at a limit puts the wrist on an end of the reach; rounded to 1e-9 (a CSV
    # file's digits), half the frames lie 1e-10-1e-9 m beyond it. They were solved one by one,
    # at arbitrary swivels (4f82b31: ``before``); now their wrists are moved onto the reach.
    arm = arms[name]
    q = _path(arm, 0, 200).q.copy()
    q[:, 3] = arm.lower[3] if side == "lower" else arm.upper[3]
    poses = _rounded(arm.fk(q), 1e-9)
    res = track(arm, poses, q0=q[0])
    assert res.success.all() and res.reconfigurations.size == 0, before
    assert res.max_step <= GOAL_RATIO * np.abs(np.diff(q, axis=0)).max(), before
    assert res.position_error.max() < 2e-9 and res.orientation_error.max() < 2e-9
    assert res.orientation_error[1:].max() < 2e-12  # frame 0 may be q0 itself (START_GAP)
    beyond = res.position_error > 1e-12  # the moved frames: the move is their error
    assert 20 < beyond.sum() < 180, int(beyond.sum())
    assert arm.within_limits(res.q).all()


def test_an_angle_at_its_seam_is_written_on_the_neighbours_side() -> None:
    from arm_ik.trajectory.candidates import SEAM, match_seams

    seams = np.array([True, False, True, True, True, True, True])
    q = np.array([[math.pi - 1e-12, math.pi - 1e-12, -math.pi + 5e-11, 1.0, math.pi - 1e-6, 0, 0]])
    ref = np.array([-3.0, -3.0, 3.1, 1.0, -3.0, 0.0, 0.0])
    out = match_seams(seams, q, ref)
    # Joint 1 flips (its seam, the reference across it); joint 2 has no seam; joint 3 flips to
    # the reference's side; joint 5 is 1e-6 from π, not at the seam: a real jump stays one.
    np.testing.assert_allclose(out[0, [0, 2]], [-math.pi - 1e-12, math.pi + 5e-11], atol=1e-15)
    np.testing.assert_array_equal(out[0, [1, 3, 4, 5, 6]], q[0, [1, 3, 4, 5, 6]])
    assert np.abs(np.abs(out[0, [0, 2]]) - math.pi).max() <= SEAM
    assert match_seams(seams, q, q) is q  # nothing to flip: the input itself
    from arm_ik.trajectory import kernels

    assert kernels.SEAM == SEAM  # the compiled search's copy (numba reads its own module's)


@pytest.mark.parametrize(
    ("joint", "side", "seed", "before"),
    [(6, "lower", 5, "two 2pi steps at frames 0 and 1, 222.85x"),
     (4, "lower", 2, "two reconfigurations, 114.38x")],
)  # fmt: skip
def test_a_path_holding_a_joint_at_its_seam_follows_it(
    arms: dict, joint: int, side: str, seed: int, before: str
) -> None:
    # The paper arm's q5 or q7 held at -pi, where its limits meet (pi and -pi are one angle,
    # both within them): the closed form's atan2 returns pi or -pi at random with the sign of a
    # rounding error, and the route took 2pi steps or left the limit (4f82b31: ``before``).
    arm = arms["paper"]
    q = _path(arm, seed, 200).q.copy()
    q[:, joint] = arm.lower[joint] if side == "lower" else arm.upper[joint]
    res = track(arm, arm.fk(q), q0=q[0])
    assert (res.status == "ok").all() and res.reconfigurations.size == 0, before
    assert res.max_step <= GOAL_RATIO * np.abs(np.diff(q, axis=0)).max(), before
    assert arm.within_limits(res.q).all() and res.position_error.max() < 1e-12


@pytest.mark.parametrize(("seed", "before"), [(1, 6.10), (5, 6.29)])
def test_a_path_through_the_shoulders_gimbal_lock_at_a_frame_is_followed(
    arms: dict, seed: int, before: float
) -> None:
    # Human-left's q2 moves linearly through π/2 and lands on it exactly at frame 100: there the
    # closed form's split is arbitrary, and the route took steps of `before` times the
    # generating path's largest (c45f53f); through the free split it follows the path.
    arm = arms["human-left"]
    q = _path(arm, seed, 200).q.copy()
    q[:, 1] = math.pi / 2 + (np.arange(200) - 100) * 0.004
    res = track(arm, arm.fk(q), q0=q[0])
    assert (res.status == "ok").all() and res.joint_step.max() <= 0.1
    assert res.max_step <= GOAL_RATIO * np.abs(np.diff(q, axis=0)).max(), before
    assert res.position_error.max() < 2e-12 and res.orientation_error.max() < 2e-12


@pytest.mark.parametrize("name", ["paper", "human-left"])
def test_a_one_frame_path_is_solved_at_q0(arms: dict, name: str) -> None:
    # One frame, pinned to q0: nothing for the refinement to move (it returns at once).
    arm = arms[name]
    path = _path(arm, 5, 200)
    for i in (0, 70, 140):
        res = track(arm, path.poses[i : i + 1], q0=path.q[i])
        assert len(res) == 1 and res.success.all() and (res.status == "ok").all()
        assert np.abs(res.q[0] - path.q[i]).max() < 1e-9
        assert res.position_error[0] < 1e-12 and res.orientation_error[0] < 1e-12
        free = track(arm, path.poses[i : i + 1])  # without q0: some exact solution
        assert free.success.all() and free.position_error[0] < 1e-12
        assert arm.within_limits(free.q).all()


def test_without_q0_the_start_is_free_and_still_continuous(arms: dict) -> None:
    arm = arms["human-left"]
    path = _path(arm, 102)
    res = track(arm, path.poses)
    assert res.success.all() and res.reconfigurations.size == 0
    assert res.max_step <= GOAL_RATIO * path.max_step


def test_max_joint_step_is_respected(arms: dict) -> None:
    arm = arms["human-left"]
    path = _path(arm, 103)
    cap = 1.2 * path.max_step
    res = track(arm, path.poses, q0=path.q[0], max_joint_step=cap)
    assert res.threshold == cap
    assert res.joint_step.max() <= cap and res.reconfigurations.size == 0


def test_a_threshold_below_the_paths_own_steps_never_buys_a_larger_jump(arms: dict) -> None:
    # Human-left seed 7 (200 frames; the generating path's steps reach 0.018 rad, the route's
    # 0.016 rad) at max_joint_step=0.01: no route keeps every step within 0.01 rad. A cost per
    # jump, whatever its size, gathered the motion into fewer, larger jumps to save their count:
    # a 0.506 rad step. Now the penalty grows with the excess, and where the route still exceeds
    # the threshold, the route of least motion is kept if its largest step is smaller.
    arm = arms["human-left"]
    path = _path(arm, 7, 200)
    free = track(arm, path.poses, q0=path.q[0])
    tight = track(arm, path.poses, q0=path.q[0], max_joint_step=0.01)
    assert tight.success.all() and tight.threshold == 0.01
    assert tight.max_step <= free.max_step + 1e-12, (tight.max_step, free.max_step)
    over = np.flatnonzero(tight.joint_step > 0.01) + 1  # every such frame says so
    assert over.size > 0
    np.testing.assert_array_equal(tight.reconfigurations, over)


def test_a_refinement_never_makes_a_jump_or_lets_one_grow(
    arms: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The refinements leave jumps out of their cost (the search made them as small as it could).
    # Human-left seed 7 from its q0 with the potential objective: the search's route was
    # continuous (largest step 0.152 rad), the pattern search made a step of 0.264 rad, above
    # the 0.25 rad threshold, and the polish after it grew that uncosted step into a 1.199 rad
    # "reconfiguration" at frame 1. Checked on every call: no step of a refined route exceeds
    # the threshold or, where it was a jump already (the hand jumps at frame 30), its own size.
    from arm_ik.trajectory import refine, tracker

    worst: list[float] = []

    def checked(step):
        def run(p, route, **kwargs):
            out = step(p, route, **kwargs)
            cap = np.maximum(np.abs(np.diff(route.q, axis=0)).max(axis=1),
                             p.scorer.step.threshold)  # fmt: skip
            worst.append(float((np.abs(np.diff(out.q, axis=0)).max(axis=1) - cap).max()))
            return out

        return run

    monkeypatch.setattr(tracker, "polish", checked(refine.polish))
    monkeypatch.setattr(tracker, "local", checked(refine.local))
    arm = arms["human-left"]
    path = _path(arm, 7, 200)
    low = track(arm, path.poses, q0=path.q[0], objective="potential")
    assert low.success.all() and low.reconfigurations.size == 0
    assert low.max_step <= low.threshold
    rng = np.random.default_rng(104)
    a, b = (random_joint_path(arm, 30, rng, spread=0.05) for _ in range(2))
    jump = track(arm, np.concatenate([a.poses, b.poses]))
    assert jump.reconfigurations.tolist() == [30]
    assert len(worst) >= 6 and max(worst) <= 0.0, worst


def test_a_jump_of_the_hand_is_a_reconfiguration_never_a_silent_flip(arms: dict) -> None:
    arm = arms["human-left"]
    rng = np.random.default_rng(104)
    a, b = (random_joint_path(arm, 30, rng, spread=0.05) for _ in range(2))
    assert max(a.max_step, b.max_step) < 0.5 * arm_ik.trajectory.RECONFIGURE_STEP
    poses = np.concatenate([a.poses, b.poses])  # the hand jumps from one path to the other
    res = track(arm, poses)
    assert res.success.all()
    jumps = np.flatnonzero(res.joint_step > res.threshold) + 1
    assert jumps.tolist() == [30], jumps
    assert res.reconfigurations.tolist() == [30]
    assert res.status[30] == STATUS_RECONFIGURE and (np.delete(res.status, 30) == "ok").all()


def test_unreachable_frames_are_statuses_not_exceptions(arms: dict) -> None:
    arm = arms["human-left"]
    path = _path(arm, 106, 20)
    poses = np.array(path.poses)
    poses[8:11, :3, 3] += [2.0, 0.0, 0.0]  # 2 m away: beyond the reach
    res = track(arm, poses, q0=path.q[0])
    assert not res.success[8:11].any() and (res.status[8:11] == "too_far").all()
    assert res.success[:8].all() and res.success[11:].all()
    assert np.isnan(res.swivel[8:11]).all() and (res.branch[8:11] == -1).all()
    assert np.isfinite(res.q).all()


def test_a_single_frame_is_solved_alone_and_between_unreachable_ones(arms: dict) -> None:
    # A run of one reachable frame: the refinement's system is 1 x 1 (SciPy's banded solver
    # refused it with an empty off-diagonal before).
    arm = arms["human-left"]
    path = _path(arm, 106, 20)
    for q0 in (None, path.q[0]):
        res = track(arm, path.poses[0], q0=q0)  # (4, 4): T = 1
        assert res.q.shape == (1, 7) and res.success.all() and res.joint_step.size == 0
        assert res.position_error.max() < 1e-12
    assert np.abs(track(arm, path.poses[0], q0=path.q[0]).q[0] - path.q[0]).max() < 1e-6
    poses = np.array(path.poses)
    poses[8:11, :3, 3] += [2.0, 0.0, 0.0]
    poses[12:14, :3, 3] += [2.0, 0.0, 0.0]  # frame 11 reachable, alone
    for objective in ("smooth", "manipulability"):
        res = track(arm, poses, q0=path.q[0], objective=objective)
        assert res.success[11] and not res.success[8:11].any() and not res.success[12:14].any()
        assert res.success[:8].all() and res.success[14:].all()


def test_reach_task_line_closes_the_feasible_set(arms: dict) -> None:
    """The docs' straight reach with a fixed palm: the wrist limits close the feasible set."""
    from arm_ik.analytic.reach import EXAMPLE_END, EXAMPLE_START, PALM_FORWARD_FINGERS_UP

    arm = arms["human-left"]
    path = line(EXAMPLE_START, EXAMPLE_END, 40, rotation=PALM_FORWARD_FINGERS_UP)
    res = track(arm, path.poses)
    feasible = res.partition.feasible
    assert not feasible.all() and feasible.any()
    assert (res.success == feasible).all()
    assert set(res.status[~feasible]) == {"no_feasible_swivel"}


@pytest.mark.parametrize(
    ("poses", "argument", "error"),
    [
        (np.zeros((5, 3, 3)), "poses", InvalidInputError),
        (np.tile(np.diag([1.0, 1.0, 2.0, 1.0]), (4, 1, 1)), "poses", InvalidPoseError),
    ],
)
def test_bad_poses_name_the_argument(arms: dict, poses, argument: str, error: type) -> None:
    with pytest.raises(error) as info:
        track(arms["paper"], poses)
    assert info.value.argument == argument


def test_bad_options_name_the_argument(arms: dict) -> None:
    arm = arms["human-left"]
    poses = _path(arm, 107, 5).poses
    cases = {
        "q0": {"q0": np.zeros(6)},
        "objective": {"objective": "fastest"},
        "max_joint_step": {"max_joint_step": -1.0},
        "weight": {"weight": math.nan},
        "step_norm": {"step_norm": "l1"},
        "joint_weights": {"step_norm": "l2", "joint_weights": np.zeros(7)},
        "down": {"objective": "potential", "down": (0.0, 0.0, 0.0)},
    }
    for argument, kwargs in cases.items():
        with pytest.raises(InvalidInputError) as info:
            track(arm, poses, **kwargs)
        assert info.value.argument == argument, argument
    with pytest.raises(InvalidInputError) as info:
        track(arms["paper"], _path(arms["paper"], 107, 5).poses, objective="manipulability")
    assert info.value.argument == "head"


def _piece_position(res: arm_ik.TrackResult) -> np.ndarray:
    """|φ − middle| / half-length of the chosen branch's feasible piece, per frame."""
    comps = components(res.partition)
    frames = np.arange(len(res))
    lo, hi, found = comps.piece(frames, res.branch, res.swivel)
    assert found.all()
    return np.abs(res.swivel - 0.5 * (lo + hi)) / (0.5 * (hi - lo))


def test_objectives_move_the_swivel_their_way_and_keep_every_limit(arms: dict) -> None:
    arm = arms["human-left"]
    path = demo_path(arm, "circle", 40)
    smooth = track(arm, path.poses)
    centre = track(arm, path.poses, objective="centre")
    low = track(arm, path.poses, objective="potential")
    kim = track(arm, path.poses, objective="manipulability")
    for res in (smooth, centre, low, kim):
        assert res.success.all() and arm.within_limits(res.q).all(), res.objective
        assert res.reconfigurations.size == 0, res.objective
    assert _piece_position(centre).mean() < _piece_position(smooth).mean() - 0.1
    # Lower elbow, measured on Pinocchio's own elbow joint frame (joint 4's origin).
    data = arm.model.createData()

    def elbow_height(q: np.ndarray) -> np.ndarray:
        out = []
        for qi in q:
            pin.forwardKinematics(arm.model, data, qi)
            out.append(data.oMi[4].translation[1])  # y is up in the clavicle frame
        return np.array(out)

    assert elbow_height(low.q).mean() < elbow_height(smooth.q).mean() - 0.005
    ctx = context(arm, path.poses, components(kim.partition), "manipulability")
    frames = np.arange(len(kim))
    assert (
        kim_criterion(arm, ctx, frames, kim.q).mean()
        > kim_criterion(arm, ctx, frames, smooth.q).mean()
    )


@pytest.mark.parametrize("objective", ["smooth", "centre", "potential", "manipulability"])
def test_every_objective_follows_the_demo_circle(arms: dict, objective: str) -> None:
    # The documented demo (docs/trajectories.md, Objectives): 120 frames of the left arm's
    # circle. The refinement's local search scores candidates of every branch; the objective
    # must only see valid ones (the Jacobian of a branch that does not exist is NaN).
    arm = arms["human-left"]
    path = demo_path(arm, "circle", 120)
    res = track(arm, path.poses, objective=objective)
    assert res.success.all() and res.reconfigurations.size == 0, objective
    assert res.max_step < 0.1, (objective, res.max_step)


def test_elbow_points_and_kim_jacobian_match_pinocchio(
    arms: dict, rng: np.random.Generator
) -> None:
    arm = arms["human-left"]
    q = arm.random_q(20, rng)
    poses = arm.fk(q)
    part = arm_ik.analytic.swivel_partition(arm, poses)
    ctx = context(arm, poses, components(part), "manipulability")
    data = arm.model.createData()
    wrist_frame = srs_geometry(arm).wrist_centre_in_tip
    expected = []
    for i, qi in enumerate(q):
        pin.computeJointJacobians(arm.model, data, qi)
        pin.framesForwardKinematics(arm.model, data, qi)
        assert np.abs(elbow_points(arm, ctx, qi[None])[0] - data.oMi[4].translation).max() < 1e-12
        tip = data.oMf[arm.tip_frame_id]
        jac = pin.getFrameJacobian(arm.model, data, arm.tip_frame_id, pin.LOCAL_WORLD_ALIGNED)
        # The wrist centre's velocity: tip velocity + ω × (W − tip).
        offset = tip.rotation @ wrist_frame
        jw = jac[:3, :4] - np.cross(offset, jac[3:, :4].T).T
        values, vectors = np.linalg.eigh(jw @ jw.T)
        v = np.array(HEAD_IN_CLAVICLE) - (tip.translation + offset)
        expected.append(math.sqrt(values[-1]) * abs(vectors[:, -1] @ v) / np.linalg.norm(v))
        assert np.abs(ctx.wrist[i] - (tip.translation + offset)).max() < 1e-12
    got = kim_criterion(arm, ctx, np.arange(20), q)
    assert np.abs(got - np.array(expected)).max() < 1e-12


def test_head_point_is_the_urdf_head_centre_of_mass() -> None:
    model = pin.buildModelFromUrdf(str(human_urdf_path()))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    head = model.getJointId("middle_cervical_Y")
    com = data.oMi[head].act(model.inertias[head].lever)
    for side in ("left", "right"):
        clavicle = data.oMf[model.getFrameId(f"{side}_clavicle")]
        assert np.abs(clavicle.actInv(com) - HEAD_IN_CLAVICLE).max() < 1e-12, side


def test_singular_samples_are_where_the_spherical_joints_come_closest_to_alignment(
    arms: dict, rng: np.random.Generator
) -> None:
    arm = arms["paper"]  # all spherical joints unbounded: every swivel is feasible
    poses = arm.fk(arm.random_q(10, rng))
    samples = singular_samples(arm, poses)  # (T, 8): shoulder max/min, wrist max/min, per elbow
    grid = np.linspace(-math.pi, math.pi, 3601)
    sol = all_solutions(arm, poses, np.broadcast_to(grid, (10, grid.size)))
    fs, fw = alignment(arm, sol.q[:, :, 0])
    for f, cols in ((fs, (0, 2)), (fw, (4, 6))):
        top = grid[np.argmax(f, axis=1)]
        err = np.abs(np.angle(np.exp(1j * (samples[:, cols[0]] - top))))
        assert err.max() < 2 * (grid[1] - grid[0]), err.max()


def test_window_samples_span_the_singular_window(arms: dict) -> None:
    # At a window's singular swivel the joint is ε from alignment; at ±w, √2·ε
    # (θ² ≈ ε² + A δ²); the samples reach from w/8 to 16 w on both sides.
    arm = arms["paper"]
    path = _path(arm, 92, 200)
    poses = path.poses[5:10]  # the shoulder passes 0.26° from alignment at frame 7
    win = window_samples(arm, poses)
    centres = singular_samples(arm, poses)  # shoulder top/bottom, wrist top/bottom × elbow
    for t in range(5):
        phi = win[t][np.isfinite(win[t])]
        off = np.angle(np.exp(1j * (phi[:, None] - centres[t][None, :])))
        col = int(np.argmin(np.abs(off).min(axis=0)))  # the column the window is around
        w = np.abs(off[:, col]).min() * 8  # the innermost offset is w/8
        assert np.abs(off[:, col]).max() > 15 * w  # ... the outermost 16 w
        elbow, wrist, bottom = col % 2, col >= 4, (col // 2) % 2 == 1
        c = centres[t, col]
        sol = all_solutions(arm, poses[t : t + 1], np.array([[c, c + w, c - w]]))
        f = alignment(arm, sol.q[0, :, 4 * elbow])[int(wrist)]
        theta = np.arccos(np.clip(-f if bottom else f, -1.0, 1.0))
        assert theta[0] < math.radians(5.0), (t, theta)
        assert np.abs(theta[1:] / theta[0] - math.sqrt(2.0)).max() < 0.05, (t, theta)


def test_components_cover_the_feasible_set_exactly(arms: dict, rng: np.random.Generator) -> None:
    arm = arms["human-left"]
    poses = arm.fk(arm.random_q(30, rng))
    part = arm_ik.analytic.swivel_partition(arm, poses)
    comps = components(part)
    for t in range(30):
        for b in range(8):
            ref = part.swivel_set(t, b)
            lo, hi = comps.lower[t, b], comps.upper[t, b]
            keep = ~np.isnan(lo)
            total = float(np.sum(np.minimum(hi[keep], 1e9) - np.maximum(lo[keep], -1e9)))
            if np.isinf(lo[keep]).any():
                total = 2 * math.pi
            assert abs(total - ref.total_length) < 1e-12, (t, b)


def test_paths() -> None:
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    seg = line((0, 0, 0), (1, 2, 2), 11, rotation=np.eye(3), end_rotation=rot)
    assert np.allclose(seg.positions[[0, -1]], [[0, 0, 0], [1, 2, 2]])
    assert np.allclose(np.diff(seg.positions, axis=0), [0.1, 0.2, 0.2])
    mid = seg.poses[5, :3, :3]  # slerp: halfway along the geodesic, 45° about z
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    assert np.allclose(mid, [[c, -s, 0], [s, c, 0], [0, 0, 1]])
    ring = circle((1, 1, 1), 0.5, 50, normal=(0, 0, 2), rotation=rot)
    assert np.allclose(np.linalg.norm(ring.positions - 1.0, axis=1), 0.5)
    assert np.allclose(ring.positions[:, 2], 1.0) and np.allclose(ring.poses[:, :3, :3], rot)
    eight = figure_eight((0, 0, 0), 0.2, 41, normal=(1, 0, 0))
    assert np.allclose(eight.positions[:, 0], 0.0) and np.allclose(eight.positions[[0, 20, 40]], 0)
    with pytest.raises(InvalidPoseError):
        line((0, 0, 0), (1, 0, 0), 5, rotation=2 * np.eye(3))
    with pytest.raises(InvalidInputError):
        circle((0, 0, 0), -1.0, 5)


@pytest.mark.parametrize("name", ARMS)
def test_random_joint_paths_are_smooth_and_in_limits(arms: dict, name: str) -> None:
    arm = arms[name]
    path = _path(arm, 7, 400)
    assert arm.within_limits(path.q).all() and path.poses.shape == (400, 4, 4)
    second = np.abs(np.diff(path.q, 2, axis=0)).max()
    assert second < 1e-3 and path.max_step < 0.1
    assert np.abs(arm.fk(path.q) - path.poses).max() == 0.0


def test_demo_paths_are_tracked(arms: dict) -> None:
    arm = arms["human-right"]
    for kind in ("line", "figure8"):
        res = track(arm, demo_path(arm, kind, 30).poses)
        assert res.success.all() and res.reconfigurations.size == 0, kind


def test_csv_round_trip_and_missing_columns(tmp_path: Path) -> None:
    path = demo_path(arm_ik.load_arm("human-left"), "circle", 12)
    from scipy.spatial.transform import Rotation

    quat = Rotation.from_matrix(path.poses[:, :3, :3]).as_quat()
    values = np.concatenate([path.positions, quat], axis=1)
    rows = ["x,y,z,qx,qy,qz,qw"] + [",".join(f"{v:.17g}" for v in row) for row in values]
    good = tmp_path / "path.csv"
    good.write_text("\n".join(rows) + "\n")
    back = read_csv(good)
    assert np.abs(back.poses - path.poses).max() < 1e-12
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,qw\n0,0,1\n0,0,1\n")
    with pytest.raises(ArmIKError, match=r"bad\.csv: missing columns z, qx, qy, qz"):
        read_csv(bad)
    # A row with a value more than the header (its extra value was dropped, silently) or fewer,
    # and a value that is not finite: each named by its row.
    head = "x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,1\n"
    for body, message in (
        ("0,0,0,0,0,0,1,5\n", "row 2 has 8 values, the header 7"),
        ("0,0,0,0,0,1\n", "row 2 has 6 values, the header 7"),
        ("0,nan,0,0,0,0,1\n", "row 2: values of columns x, .* must be finite"),
    ):
        bad.write_text(head + body)
        with pytest.raises(ArmIKError, match=message):
            read_csv(bad)


def test_cli_writes_table_plots_and_animation(tmp_path: Path, capsys) -> None:
    import pyarrow.parquet as pq
    from PIL import Image

    out = tmp_path / "out"
    code = main(["track", "--model", "human-left", "--path", "circle", "--frames", "16",
                 "--out", str(out), "--fps", "8"])  # fmt: skip
    assert code == 0
    printed = capsys.readouterr().out
    assert "16 solved, 0 reconfigurations" in printed
    # The time per frame is the tracking's; loading the compiled kernels is reported apart.
    assert re.search(r"\d+\.\d\d ms/frame \(compiled kernels loaded first in \d+\.\d s\)", printed)
    table = pq.read_table(out / "track.parquet")
    assert table.num_rows == 16 and {"q1", "q7", "swivel", "status", "joint_step"} <= set(
        table.column_names
    )
    assert (out / "track.csv").read_text().splitlines()[0].startswith('"frame","x","y","z"')
    for name in ("joints.png", "swivel.png", "joints.svg", "swivel.svg"):
        assert (out / name).stat().st_size > 10_000, name
    with Image.open(out / "track.gif") as gif:
        assert gif.n_frames == 16 and gif.size[0] >= 400


def test_the_plots_mark_many_reconfigurations_as_a_band_and_one_unreachable_frame(
    arms: dict,
) -> None:
    # A threshold below the path's own steps marks most frames: as lines (one per frame) the
    # swivel plot was a wall of dashes; above MARKED_LINES they are one band, with their count.
    # A single unreachable frame (filled between frame centres) was a band of zero width.
    from arm_ik.plots import plot_track_swivel
    from arm_ik.plots.track import MARKED_LINES

    arm = arms["human-left"]
    path = demo_path(arm, "circle", 30)
    tight = track(arm, path.poses, max_joint_step=0.001)
    assert tight.reconfigurations.size > MARKED_LINES
    ax = plot_track_swivel(tight).axes[0]
    labels = ax.get_legend_handles_labels()[1]
    assert f"reconfigure ({tight.reconfigurations.size} frames)" in labels
    assert "reconfigure" not in [line.get_label() for line in ax.lines]
    poses = path.poses.copy()
    poses[12, :3, 3] *= 5.0  # out of reach
    gap = track(arm, poses)
    assert gap.status[12] == "too_far" and (np.delete(gap.status, 12) != "too_far").all()
    ax = plot_track_swivel(gap).axes[0]
    band = [p for p in ax.patches if p.get_label() == "unreachable"]
    assert len(band) == 1
    xs = band[0].get_path().transformed(band[0].get_patch_transform()).vertices[:, 0]
    assert xs.min() == pytest.approx(11.5) and xs.max() == pytest.approx(12.5)


def test_cli_q0_starts_the_path_there(tmp_path: Path, capsys) -> None:
    # A hand path from a file (here a random smooth joint path's, its tip poses written as
    # x, y, z, qx, qy, qz, qw) followed from the configuration the arm is in.
    from scipy.spatial.transform import Rotation

    arm = arm_ik.load_arm("human-left")
    path = random_joint_path(arm, 60, np.random.default_rng(3))
    quat = Rotation.from_matrix(path.poses[:, :3, :3]).as_quat()  # scalar last
    rows = np.hstack([path.poses[:, :3, 3], quat])
    hand = tmp_path / "hand.csv"
    hand.write_text("x,y,z,qx,qy,qz,qw\n" + "".join(
        ",".join(repr(float(v)) for v in row) + "\n" for row in rows))  # fmt: skip
    q_cols = [f"q{j}" for j in range(1, 8)]

    def first_row(*extra: str) -> np.ndarray:
        out = tmp_path / f"o{len(extra)}"
        code = main(["track", "--path", str(hand), "--out", str(out), "--no-animation", *extra])
        assert code == 0
        capsys.readouterr()
        import pyarrow.parquet as pq

        table = pq.read_table(out / "track.parquet").to_pydict()
        assert all(table["success"]) and table["status"] == ["ok"] * 60
        return np.array([table[c][0] for c in q_cols])

    free = first_row()
    started = first_row("--q0", *(repr(float(v)) for v in path.q[0]))
    assert np.abs(started - path.q[0]).max() < 1e-6  # pinned: q0 solves frame 0
    assert np.abs(free - path.q[0]).max() > 0.1  # without it the path starts elsewhere
    for bad, message in ((["0"] * 6 + ["nan"], "'--q0': expected finite joint angles"),
                         (["0"] * 3, "argument --q0: expected 7 arguments")):  # fmt: skip
        with pytest.raises(SystemExit) if len(bad) != 7 else contextlib.nullcontext():
            code = main(["track", "--frames", "4", "--no-animation", "--q0", *bad,
                         "--out", str(tmp_path / "bad")])  # fmt: skip
            assert code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert message in err[-1] and (len(err) == 1 or len(bad) != 7), err
    assert not (tmp_path / "bad").exists()


def test_cli_bad_csv_is_one_line_exit_2(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "hand.csv"
    bad.write_text("x,y,z\n0.1,0.2,0.3\n0.1,0.2,0.4\n")
    code = main(["track", "--path", str(bad), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "hand.csv" in err[0] and "missing columns qx, qy, qz, qw" in err[0]


def test_cli_bad_fps_is_one_line_exit_2_before_tracking(tmp_path: Path, capsys) -> None:
    # --fps 0 and -3 raised ZeroDivisionError and OverflowError from the GIF writer (exit 1),
    # after the table and plots were written.
    for fps in ("0", "-3"):
        out = tmp_path / f"o{fps}"
        code = main(["track", "--frames", "8", "--fps", fps, "--out", str(out)])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and f"--fps must be >= 1, got {fps}" in err[0], err
        assert not out.exists()
    from arm_ik.plots import animate_track

    arm = arm_ik.load_arm("human-left")
    circle4 = demo_path(arm, "circle", 4)
    res = track(arm, circle4.poses)
    for bad in (0, -1.0, math.nan, True):
        with pytest.raises(InvalidInputError, match="fps"):
            animate_track(arm, res, circle4.positions, tmp_path / "a.gif", fps=bad)
    with pytest.raises(InvalidInputError, match="frames"):
        animate_track(arm, res, circle4.positions, tmp_path / "a.gif", frames=0)
    assert not (tmp_path / "a.gif").exists()


def test_swivel_of_agrees_with_the_reported_swivel(arms: dict) -> None:
    arm = arms["human-left"]
    path = _path(arm, 108, 30)
    res = track(arm, path.poses, q0=path.q[0])
    diff = np.angle(np.exp(1j * (swivel_of(arm, res.q) - res.swivel)))
    assert np.abs(diff).max() < 1e-9


def test_an_arm_with_a_base_tracks_world_poses_like_root_poses(arms: dict) -> None:
    root = arms["human-left"]
    world = arm_ik.load_arm("human-left", frame="world")
    path = _path(root, 109, 20)
    res_root = track(root, path.poses, q0=path.q[0])
    res_world = track(world, np.asarray(world.base) @ path.poses, q0=path.q[0])
    assert res_world.success.all()
    # The poses differ by round-off (the base product); the polish's end point follows it
    # (measured 2.3e-9 rad with the Newton polish, which stops at a relative gain of 1e-8).
    assert np.abs(res_world.q - res_root.q).max() < 1e-8
    assert np.abs(world.fk(res_world.q) - world.base @ path.poses).max() < 1e-12
