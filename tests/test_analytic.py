"""Exact closed-form IK (``arm_ik.analytic``), judged by Pinocchio FK.

Accuracy: every existing branch of FK(q) reproduces the target; completeness: with the swivel of
q, one branch equals q (mod 2π) and the feasible swivel set contains that swivel.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from analytic_checks import direct_masks, srs_tables
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from tolerances import AGREEMENT, ANALYTIC

import arm_ik
from arm_ik.analytic import (
    all_solutions,
    feasible,
    feasible_swivel,
    feasible_swivels,
    swivel_of,
    swivel_profile,
)
from arm_ik.analytic.swivel import swivel_frames
from arm_ik.dh import Convention, DHRow, DHTable, transform_from_xyz_rpy
from arm_ik.exceptions import ArmIKError, InvalidInputError, InvalidPoseError, NotSRSError
from arm_ik.model import Arm, arm_from_dh, load_arm
from arm_ik.pose import orientation_error, position_error

# Sizes of this module, in one place (tolerances: tests/tolerances.py).
N_ACCURACY = 100_000  # random configurations per arm
N_FEASIBLE_PAPER = 100_000
N_FEASIBLE_HUMAN = 100_000
SINGULAR_MARGIN = 1e-2  # [rad] random tables: joint-space completeness checked this far from
# singular joint values (pose accuracy is checked everywhere)
MIN_LIMB = 0.05  # [m] shortest limb (and elbow lever) of the random S-R-S tables
SOLVER = "analytic"


def _wrapped_distance(q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return np.abs((q - ref + math.pi) % (2 * math.pi) - math.pi).max(axis=-1)


def _regular(arm: Arm, q: np.ndarray, margin: float) -> np.ndarray:
    """Configurations farther than ``margin`` [rad] from every singular joint value.

    The singular values are the elbow's straight/folded angles ``γ4, γ4 + π`` and each
    spherical joint's aligned-axes middle angles ``g, g + π``. Near them the joint angles of a
    pose are ill-conditioned (error ≈ rounding / distance), though the pose stays exact.
    """
    geom = arm_ik.analytic.geometry.srs_geometry(arm)
    ok = np.ones(len(q), dtype=bool)
    for joint, centre in ((3, geom.reach_sq[2]), (1, geom.shoulder.g), (5, geom.wrist.g)):
        off = np.abs((q[:, joint] - centre + math.pi / 2) % math.pi - math.pi / 2)
        ok &= off > margin
    return ok


def _check_accuracy_and_completeness(
    arm: Arm, q: np.ndarray, *, singular_margin: float = 0.0
) -> None:
    """Pose accuracy of every existing branch; completeness for q away from singularities."""
    solver = SOLVER
    targets = arm.fk(q)
    phi = swivel_of(arm, q)
    sol = all_solutions(arm, targets, phi)
    assert np.isfinite(sol.q).all(), f"{solver=} returned NaN"
    reached = arm.fk(sol.q[sol.exists]).reshape(-1, 4, 4)
    expected = np.repeat(targets[:, None], 8, axis=1)[sol.exists]
    pos = position_error(expected, reached)
    ori = orientation_error(expected, reached)
    assert pos.max() <= ANALYTIC.position, f"{solver=} {arm.name=} position error {pos.max():.3g} m"
    assert ori.max() <= ANALYTIC.orientation, (
        f"{solver=} {arm.name=} orientation error {ori.max():.3g}"
    )
    regular = _regular(arm, q, singular_margin)
    dist = _wrapped_distance(sol.q, q[:, None, :])
    best = dist.argmin(axis=1)
    worst = dist.min(axis=1)[regular].max()
    assert worst <= ANALYTIC.same_q, (
        f"{solver=} {arm.name=} misses the generating q by {worst:.3g} rad"
    )
    assert sol.valid[np.arange(len(q)), best].all(), f"{solver=} {arm.name=} marks q invalid"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", "human-left", "human-right"])
def test_accuracy_and_completeness(name: str, rng: np.random.Generator) -> None:
    arm = load_arm(name)
    _check_accuracy_and_completeness(arm, arm.random_q(N_ACCURACY, rng))


@pytest.mark.slow
@pytest.mark.parametrize(("name", "count"),
                         [("paper", N_FEASIBLE_PAPER), ("human-left", N_FEASIBLE_HUMAN),
                          ("human-right", N_FEASIBLE_HUMAN)])  # fmt: skip
def test_feasible_swivel_contains_generating_swivel(
    name: str, count: int, rng: np.random.Generator
) -> None:
    arm = load_arm(name)
    q = arm.random_q(count, rng)
    phi = swivel_of(arm, q)
    sets = feasible_swivels(arm, arm.fk(q))
    inside = np.array(
        [s.contains(p, tolerance=ANALYTIC.contains) for s, p in zip(sets, phi, strict=True)]
    )
    solver = SOLVER
    assert inside.all(), f"{solver=} {name=}: {np.count_nonzero(~inside)} swivels not contained"


@pytest.mark.parametrize("name", ["paper", "human-left"])
def test_solve_reaches_random_targets(name: str, rng: np.random.Generator) -> None:
    arm = load_arm(name)
    q = arm.random_q(500, rng)
    targets = arm.fk(q)
    for policy in ("centre", "seed"):
        res = arm_ik.solve(arm, targets, SOLVER, policy=policy, seed=q,
                           position_tolerance=ANALYTIC.position,
                           orientation_tolerance=ANALYTIC.orientation)  # fmt: skip
        solver = f"{SOLVER}/{policy}"
        assert res.success.all(), f"{solver=} {name=} statuses {set(res.status)}"
        assert set(res.details) >= {"swivel", "branch"}, f"{solver=} details {set(res.details)}"
        phi = res.details["swivel"]
        sets = feasible_swivels(arm, targets)
        assert all(s.contains(p) for s, p in zip(sets, phi, strict=True)), f"{solver=}"
    # The seed policy with the generating q as seed returns q itself.
    res = arm_ik.solve(arm, targets, SOLVER, policy="seed", seed=q)
    assert _wrapped_distance(res.q, q).max() <= ANALYTIC.same_q, f"{solver=} seed not returned"


def test_centre_is_middle_of_widest_interval(rng: np.random.Generator) -> None:
    arm = load_arm("human-right")
    q = arm.random_q(50, rng)
    targets = arm.fk(q)
    res = arm_ik.solve(arm, targets, SOLVER)
    for s, phi in zip(feasible_swivels(arm, targets), res.details["swivel"], strict=True):
        centre = s.centre()
        assert centre is not None, f"{SOLVER=}"
        assert abs((phi - centre + math.pi) % (2 * math.pi) - math.pi) < ANALYTIC.swivel, (
            f"{SOLVER=}"
        )


# --------------------------------------------------------------------------- singularities


def _assert_solves(arm: Arm, q: np.ndarray, *, must_contain: bool = True) -> None:
    """All existing branches accurate and finite; q's pose is reproduced by some branch."""
    solver = SOLVER
    targets = arm.fk(np.atleast_2d(q))
    for phi in (swivel_of(arm, q), 0.0, 1.0, -2.5, math.pi):
        sol = all_solutions(arm, targets, phi)
        assert np.isfinite(sol.q).all(), f"{solver=} NaN at {phi=}"
        assert sol.exists.any(), f"{solver=} no branch at {phi=}"
        reached = arm.fk(sol.q[sol.exists])
        exp = np.repeat(targets, 8, axis=0)[sol.exists.ravel()]
        assert position_error(exp, reached).max() <= ANALYTIC.position, f"{solver=} {phi=}"
        assert orientation_error(exp, reached).max() <= ANALYTIC.orientation, f"{solver=} {phi=}"
    if must_contain:
        res = arm_ik.solve(arm, targets, SOLVER, position_tolerance=ANALYTIC.position,
                           orientation_tolerance=ANALYTIC.orientation)  # fmt: skip
        assert res.success.all(), f"{solver=} status {res.status}"


def test_straight_arm_human(rng: np.random.Generator) -> None:
    arm = load_arm("human-left")
    q = arm.q_mid.copy()
    q[3] = 0.0  # elbow straight: exactly full reach, at the elbow limit
    _assert_solves(arm, q)


@pytest.mark.parametrize("name", ["human-left", "paper"])
def test_near_singular_stress(name: str, rng: np.random.Generator) -> None:
    """Elbow within 1e-6 rad of straight (human) and wrist axes within 1e-7 rad of aligned."""
    arm = load_arm(name)
    q = arm.random_q(2000, rng)
    if name == "human-left":
        q[:, 3] = np.abs(rng.normal(0.0, 1e-6, len(q)))
    else:
        q[:, 5] = rng.normal(0.0, 1e-7, len(q))
    targets = arm.fk(q)
    sol = all_solutions(arm, targets, swivel_of(arm, q))
    reached = arm.fk(sol.q[sol.exists])
    expected = np.repeat(targets[:, None], 8, axis=1)[sol.exists]
    pos, ori = position_error(expected, reached).max(), orientation_error(expected, reached).max()
    assert pos <= ANALYTIC.tight and ori <= ANALYTIC.tight, (
        f"{SOLVER=} {name=} {pos=:.3g} {ori=:.3g}"
    )


def test_full_and_minimum_reach_paper(paper_arm: Arm) -> None:
    for elbow in (math.radians(15), math.radians(160), 0.0, math.pi):
        q = np.array([0.3, -0.4, 0.5, elbow, 0.2, -0.7, 0.1])
        _assert_solves(paper_arm, q, must_contain=paper_arm.within_limits(q))


def test_reach_statuses(paper_arm: Arm) -> None:
    geom = arm_ik.analytic.geometry.srs_geometry(paper_arm)
    results = {}
    for label, dist in (("far", geom.reach_max * (1 + 1e-9)), ("full", geom.reach_max),
                        ("min", geom.reach_min), ("close", geom.reach_min * (1 - 1e-9)),
                        ("beyond", geom.reach_max + 2e-5), ("inside", geom.reach_min - 2e-5),
                        ("zero", 0.0), ("huge", 10.0)):  # fmt: skip
        target = np.eye(4)
        target[:3, 3] = dist * np.array([0.6, 0.0, 0.8])
        res = arm_ik.solve(paper_arm, target, SOLVER)
        assert np.isfinite(res.q).all(), f"{SOLVER=} {label=}"
        results[label] = res.status[0]
    # Within the judge's 1e-5 m of the reach, the closest configuration is a success.
    expected = {"far": "ok", "full": "ok", "min": "ok", "close": "ok", "beyond": "too_far",
                "inside": "too_close", "zero": "too_close", "huge": "too_far"}  # fmt: skip
    assert results == expected, f"{SOLVER=} {results=}"


def test_wrist_centre_on_first_shoulder_axis(paper_arm: Arm, rng: np.random.Generator) -> None:
    axis = arm_ik.analytic.geometry.srs_geometry(paper_arm).axes[0]
    for sign in (1.0, -1.0):
        target = np.eye(4)
        target[:3, :3] = transform_from_xyz_rpy([0, 0, 0], rng.uniform(-3, 3, 3))[:3, :3]
        target[:3, 3] = sign * 0.3 * axis
        sol = all_solutions(paper_arm, target, 0.7)
        q = sol.q[sol.valid][0]
        _assert_solves(paper_arm, q)


ALIGNED = [("paper", 5, 0.0), ("paper", 5, math.pi), ("paper", 1, 0.0),
           ("human-left", 5, math.pi / 2), ("human-left", 5, -math.pi / 2)]  # fmt: skip


@pytest.mark.parametrize(("name", "joint", "value"), ALIGNED)
def test_aligned_axes(name: str, joint: int, value: float, rng: np.random.Generator) -> None:
    arm = load_arm(name)
    q = arm.random_q(1, rng)[0]
    q[joint] = value  # first and last axes of a spherical joint aligned
    _assert_solves(arm, q, must_contain=bool(arm.within_limits(q)))


# --------------------------------------------------------------------------- statuses, input


def test_no_feasible_swivel_is_true(rng: np.random.Generator) -> None:
    """Human wrist limits: targets declared infeasible have no valid branch on a fine grid."""
    arm = load_arm("human-left")
    q = arm.random_q(300, rng)
    targets = arm.fk(q)
    rot = np.array([transform_from_xyz_rpy([0, 0, 0], r)[:3, :3]
                    for r in rng.uniform(-math.pi, math.pi, (300, 3))])  # fmt: skip
    targets[:, :3, :3] = rot  # same wrist centres, random orientations
    res = arm_ik.solve(arm, targets, SOLVER)
    bad = np.flatnonzero(res.status == "no_feasible_swivel")
    assert 0 < len(bad) < 300 and np.isfinite(res.q).all(), f"{SOLVER=} {len(bad)=}"
    grid = np.linspace(-math.pi, math.pi, 3601)
    for i in bad[:20]:
        sol = all_solutions(arm, np.repeat(targets[i : i + 1], grid.size, axis=0), grid)
        assert not sol.valid.any(), f"{SOLVER=} target {i} has a valid branch on the grid"
    ok = res.status == "ok"
    assert res.success[ok].all(), f"{SOLVER=}"


def _wrist_limited_arm() -> Arm:
    rows = [DHRow(0, math.pi / 2, 0, name="j1"), DHRow(0, math.pi / 2, 0, name="j2"),
            DHRow(0.2, -math.pi / 2, 0, name="j3"), DHRow(0.25, math.pi / 2, 0, name="j4"),
            DHRow(0, 0.4, 0, name="j5"), DHRow(0, 0.4, 0, name="j6"),
            DHRow(0, 0, 0.05, name="j7")]  # fmt: skip
    return arm_from_dh(DHTable(tuple(rows), Convention.STANDARD, name="tilted_wrist"))


def test_wrist_range_status(rng: np.random.Generator) -> None:
    arm = _wrist_limited_arm()
    targets = np.repeat(np.eye(4)[None], 400, axis=0)
    targets[:, :3, :3] = [transform_from_xyz_rpy([0, 0, 0], r)[:3, :3]
                          for r in rng.uniform(-math.pi, math.pi, (400, 3))]  # fmt: skip
    targets[:, :3, 3] = [0.3, 0.1, 0.05]
    res = arm_ik.solve(arm, targets, SOLVER)
    out = np.flatnonzero(res.status == "wrist_range")
    assert 0 < len(out) < 400, f"{SOLVER=} {len(out)=}"
    grid = np.linspace(-math.pi, math.pi, 721)
    for i in out[:10]:
        sol = all_solutions(arm, np.repeat(targets[i : i + 1], grid.size, axis=0), grid)
        assert not sol.exists.any(), f"{SOLVER=} target {i} has a branch on the grid"
    assert res.success[res.status == "ok"].all(), f"{SOLVER=}"


def test_bad_input(paper_arm: Arm) -> None:
    pose = np.eye(4)
    with pytest.raises(InvalidInputError, match="targets"):
        all_solutions(paper_arm, np.eye(3), 0.0)
    with pytest.raises(InvalidInputError, match="targets"):
        all_solutions(paper_arm, np.full((4, 4), np.nan), 0.0)
    skew = pose.copy()
    skew[0, 1] = 0.1
    with pytest.raises(InvalidPoseError):
        all_solutions(paper_arm, skew, 0.0)
    with pytest.raises(InvalidInputError, match="swivel") as info:
        all_solutions(paper_arm, np.repeat(pose[None], 3, axis=0), [0.0, 1.0])
    assert "(3,)" in str(info.value), f"{SOLVER=} {info.value=}"
    with pytest.raises(InvalidInputError, match="swivel"):
        all_solutions(paper_arm, pose, np.nan)
    with pytest.raises(InvalidInputError, match="target"):
        feasible_swivel(paper_arm, np.repeat(pose[None], 2, axis=0))
    with pytest.raises(InvalidInputError, match="policy"):
        arm_ik.solve(paper_arm, pose, SOLVER, policy="widest")
    with pytest.raises(InvalidInputError, match="seed"):
        arm_ik.solve(paper_arm, pose, SOLVER, policy="seed")
    with pytest.raises(InvalidInputError, match="q"):
        swivel_of(paper_arm, np.zeros(6))


def test_swivel_is_wrapped(paper_arm: Arm, rng: np.random.Generator) -> None:
    q = paper_arm.random_q(20, rng)
    targets = paper_arm.fk(q)
    phi = swivel_of(paper_arm, q)
    a = all_solutions(paper_arm, targets, phi)
    b = all_solutions(paper_arm, targets, phi + 4 * math.pi)
    assert np.abs(a.q - b.q).max() < ANALYTIC.swivel and (a.valid == b.valid).all(), f"{SOLVER=}"
    assert np.all(np.abs(b.swivel) <= math.pi), f"{SOLVER=}"
    single = swivel_of(paper_arm, q[0])
    assert isinstance(single, float) and abs(single - phi[0]) < AGREEMENT.rounding, f"{SOLVER=}"


def test_swivel_profile(rng: np.random.Generator) -> None:
    arm = load_arm("human-left")
    q = arm.random_q(1, rng)[0]
    prof = swivel_profile(arm, arm.fk(q), num=361)
    assert prof.q.shape == (361, 8, 7) and prof.elbow.shape == (361, 2, 3), f"{SOLVER=}"
    grid_feasible = prof.valid.any(axis=1)
    exact = np.asarray(prof.feasible.contains(prof.swivel, tolerance=0.0))
    assert (grid_feasible <= exact).all(), f"{SOLVER=} grid feasible outside the exact set"
    # Elbow on the sphere of radius upper_arm_length around the shoulder.
    geom = arm_ik.analytic.geometry.srs_geometry(arm)
    radius = np.linalg.norm(prof.elbow - prof.shoulder, axis=-1)
    assert np.abs(radius - geom.upper_arm_length).max() < AGREEMENT.geometry, f"{SOLVER=}"


# --------------------------------------------------------------------------- random S-R-S arms


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(table=srs_tables(), seed=st.integers(0, 2**32 - 1))
def test_random_srs_tables(table: DHTable, seed: int) -> None:
    try:
        arm = arm_from_dh(table)
        arm_ik.analytic.geometry.srs_geometry(arm)
    except NotSRSError:
        assume(False)  # e.g. an elbow that cannot change the shoulder–wrist distance
        return
    geom = arm_ik.analytic.geometry.srs_geometry(arm)
    # Keep the elbow well conditioned: limbs of at least MIN_LIMB, not folded onto its axis.
    assume(min(geom.upper_arm_length, geom.forearm_length) > MIN_LIMB)
    assume(geom.reach_sq[1] > MIN_LIMB**2)
    rng = np.random.default_rng(seed)
    q = arm.random_q(200, rng)
    _check_accuracy_and_completeness(arm, q, singular_margin=SINGULAR_MARGIN)
    phi = swivel_of(arm, q[:20])
    # The per-joint search agrees with all 8 branches evaluated at every merged gap.
    found = feasible.search(geom, swivel_frames(geom, arm.fk(q[:20]), within_limits=True))
    points, gaps, _ = direct_masks(geom, found)
    wide = found.partition.width > 0  # zero-width gaps belong to no interval
    assert (found.partition.gaps == gaps)[wide].all(), f"{SOLVER=} search gap masks"
    real = ~np.isnan(found.partition.breaks)
    assert (found.partition.points == points)[real].all(), f"{SOLVER=} search point masks"
    sets = feasible_swivels(arm, arm.fk(q[:20]))
    contained = [s.contains(p, tolerance=ANALYTIC.contains) for s, p in zip(sets, phi, strict=True)]
    assert all(contained), f"{SOLVER=} {table.convention=}"
    for policy in ("centre", "seed"):
        res = arm_ik.solve(arm, arm.fk(q[:20]), SOLVER, policy=policy, seed=q[:20],
                           position_tolerance=ANALYTIC.position,
                           orientation_tolerance=ANALYTIC.orientation)  # fmt: skip
        assert res.success.all(), f"{SOLVER=} {policy=} {set(res.status)}"


def test_not_srs_raises_armik_error() -> None:
    rows = [DHRow(0.1, math.pi / 2, 0, name=f"j{i}") for i in range(1, 8)]
    arm = arm_from_dh(DHTable(tuple(rows), Convention.STANDARD, name="not_srs"))
    with pytest.raises(ArmIKError):
        all_solutions(arm, np.eye(4), 0.0)
