"""Pose errors, target validation and the common success rule of arm_ik.solve."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arm_ik import (
    SOLVERS,
    Arm,
    InvalidInputError,
    InvalidPoseError,
    RawSolution,
    UnknownSolverError,
    register_solver,
    solve,
)
from arm_ik.pose import as_poses, orientation_error, rotation_angle
from arm_ik.solve import SolverSpec


def _random_rotations(rng: np.random.Generator, n: int, angle: float | None = None) -> np.ndarray:
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(0, np.pi, n) if angle is None else np.full(n, angle)
    return np.array([pin.exp3(a * w) for a, w in zip(angles, axes, strict=True)])


@pytest.mark.parametrize("angle", [None, 1e-9, 1e-4, np.pi - 1e-7])
def test_rotation_angle_matches_log3(rng: np.random.Generator, angle: float | None) -> None:
    rot = _random_rotations(rng, 200, angle)
    expected = np.array([np.linalg.norm(pin.log3(r)) for r in rot])
    # relative accuracy: near 0 an arccos of the trace would lose ~8 digits here
    np.testing.assert_allclose(rotation_angle(rot), expected, rtol=1e-9, atol=1e-15)


def test_orientation_error_small_angle_is_accurate() -> None:
    target = np.eye(4)
    reached = np.eye(4)
    reached[:3, :3] = pin.exp3(np.array([0.0, 0.0, 3e-12]))
    assert orientation_error(target, reached) == pytest.approx(3e-12, rel=1e-6)


@pytest.mark.parametrize(
    ("targets", "error", "match"),
    [
        (np.zeros((3, 4)), InvalidInputError, r"\(4, 4\) or \(N, 4, 4\)"),
        (np.full((2, 4, 4), np.nan), InvalidInputError, "NaN or inf at index 0"),
        (np.diag([1.0, 1.0, 2.0, 1.0]), InvalidPoseError, "orthonormal"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), InvalidPoseError, "det"),
        (np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [1, 0, 0, 1]]), InvalidPoseError,
         "last row"),
    ],
)  # fmt: skip
def test_as_poses_refuses(targets: np.ndarray, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        as_poses(targets)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_as_poses_refuses_a_non_finite_translation(value: float) -> None:
    # The batch check once looked only at the rotation and the last row: a NaN position went
    # through, and the solvers returned NaN joint angles for it.
    one = np.eye(4)
    one[1, 3] = value
    for targets, index in ((one, 0), (np.stack([np.eye(4), np.eye(4), one]), 2)):
        with pytest.raises(InvalidInputError, match=f"NaN or inf at index {index}"):
            as_poses(targets)


def test_as_poses_names_an_overflowing_rotation() -> None:
    # Finite entries whose dot products overflow with both signs give NaN, not inf: still the
    # rotation's error, at its own index (not "last row" of another pose).
    bad = np.eye(4)
    bad[:2, :2] = [[1e200, 1e200], [-1e200, 1e200]]
    for targets, index in ((bad, 0), (np.stack([np.eye(4), bad]), 1)):
        with pytest.raises(InvalidPoseError, match=f"orthonormal.*at index {index}"):
            as_poses(targets)


@pytest.fixture
def oracle() -> str:
    """A test-only solver returning the q it is told, to exercise the success rule."""

    @register_solver("_oracle", "test solver returning options['q']")
    def _solve(arm: Arm, targets: np.ndarray, *, q: np.ndarray) -> RawSolution:
        n = targets.shape[0]
        return RawSolution(q=np.asarray(q, float), status=np.full(n, "ok"),
                           solve_time=np.zeros(n), iterations=np.zeros(n, int))  # fmt: skip

    yield "_oracle"
    del SOLVERS["_oracle"]


def test_success_rule(paper_arm: Arm, oracle: str, rng: np.random.Generator) -> None:
    q = paper_arm.random_q(6, rng)
    targets = paper_arm.fk(q)
    answer = q.copy()
    answer[1, 0] += 1e-4  # inaccurate
    answer[2, 3] = paper_arm.upper[3] + 1e-3  # outside the elbow limit
    answer[3] = np.nan  # no answer
    answer[4, 6] += 2 * np.pi  # same pose, outside the limits
    res = solve(paper_arm, targets, method=oracle, q=answer)
    assert res.success.tolist() == [True, False, False, False, False, True]
    assert res.status.tolist() == ["ok", "inaccurate", "joint_limits", "no_solution",
                                   "joint_limits", "ok"]  # fmt: skip
    assert np.isinf(res.position_error[3])
    assert res.position_error[0] < 1e-14 and res.orientation_error[0] < 1e-14
    assert res.success_rate == pytest.approx(2 / 6)
    assert not res.q.flags.writeable


def test_bytes_status_reads_the_same_for_one_target_and_a_batch(paper_arm: Arm) -> None:
    @register_solver("_bytes", "test solver answering q_mid with a bytes status")
    def _solve(arm: Arm, targets: np.ndarray) -> RawSolution:
        n = targets.shape[0]
        return RawSolution(q=np.tile(arm.q_mid + 1e-3, (n, 1)), status=np.full(n, b"stalled"),
                           solve_time=np.zeros(n), iterations=np.zeros(n, int))  # fmt: skip

    try:
        targets = paper_arm.fk(np.tile(paper_arm.q_mid, (2, 1)))
        one, batch = solve(paper_arm, targets[0], "_bytes"), solve(paper_arm, targets, "_bytes")
        assert one.status.tolist() == ["stalled"] == batch.status.tolist()[:1]
    finally:
        del SOLVERS["_bytes"]


def test_a_spec_built_directly_receives_the_judges_tolerances(paper_arm: Arm) -> None:
    seen = {}

    def _solve(arm: Arm, targets: np.ndarray, *, position_tolerance: float = 1.0) -> RawSolution:
        seen["position_tolerance"] = position_tolerance
        n = targets.shape[0]
        return RawSolution(q=np.tile(arm.q_mid, (n, 1)), status=np.full(n, "ok"),
                           solve_time=np.zeros(n), iterations=np.zeros(n, int))  # fmt: skip

    SOLVERS["_direct"] = SolverSpec("_direct", _solve, "a spec not made by SolverSpec.of",
                                    {"position_tolerance": 1.0})  # fmt: skip
    try:
        solve(paper_arm, paper_arm.fk(paper_arm.q_mid), "_direct", position_tolerance=3e-3)
        assert seen == {"position_tolerance": 3e-3}
    finally:
        del SOLVERS["_direct"]


def test_tolerance_keyword_tightens(paper_arm: Arm, oracle: str, rng: np.random.Generator) -> None:
    q = paper_arm.random_q(1, rng)
    answer = q.copy()
    answer[0, 0] += 1e-7
    loose = solve(paper_arm, paper_arm.fk(q), method=oracle, q=answer)
    tight = solve(paper_arm, paper_arm.fk(q), method=oracle, q=answer, position_tolerance=1e-9,
                  orientation_tolerance=1e-9)  # fmt: skip
    assert loose.success[0] and not tight.success[0]
    with pytest.raises(InvalidInputError, match="position_tolerance"):
        solve(paper_arm, paper_arm.fk(q), method=oracle, q=answer, position_tolerance=-1)


def test_single_pose_is_batch_of_one(paper_arm: Arm, oracle: str) -> None:
    q = paper_arm.q_mid[None]
    res = solve(paper_arm, paper_arm.fk(q[0]), method=oracle, q=q)
    assert len(res) == 1 and res.q.shape == (1, 7)


def test_unknown_method(paper_arm: Arm) -> None:
    with pytest.raises(UnknownSolverError, match="available methods"):
        solve(paper_arm, np.eye(4), method="magic")


def test_one_pose_paths_equal_the_batch_ones(paper_arm: Arm, oracle: str) -> None:
    """A lone pose is checked and judged in Python floats: the same verdicts, errors to
    rounding, the same refusals."""
    rng = np.random.default_rng(7)
    q = paper_arm.random_q(40, rng)
    targets = paper_arm.fk(q)
    answer = q + rng.normal(0.0, 1e-5, q.shape) * (rng.uniform(size=(40, 1)) < 0.5)
    answer[::7] = np.nan
    answer[3::9, 3] = paper_arm.upper[3] + 1e-3
    answer[5, 2:4] = 1e308  # finite, but its sum overflows: out of limits, not "no q"
    batch = solve(paper_arm, targets, method=oracle, q=answer)
    for i in range(40):
        one = solve(paper_arm, targets[i], method=oracle, q=answer[i : i + 1])
        assert one.success[0] == batch.success[i] and one.status[0] == batch.status[i], i
        for key in ("position_error", "orientation_error"):
            a, b = getattr(one, key)[0], getattr(batch, key)[i]
            assert a == b or abs(a - b) <= 1e-15, (i, key, a, b)  # rounding of entries ~1
    for bad in (np.diag([1.0, 1.0, 1.0 + 2e-6, 1.0]), np.diag([1.0, -1.0, -1.0, 1.0]) @
                np.diag([1.0, 1.0, -1.0, 1.0])):  # fmt: skip
        with pytest.raises(InvalidPoseError):
            as_poses(bad)
    fine = np.eye(4)
    fine[:3, :3] = pin.exp3(np.array([0.3, -1.2, 2.0]))
    got, single = as_poses(fine)
    assert single and got.shape == (1, 4, 4) and np.array_equal(got[0], fine)
    assert not got.flags.writeable and not np.shares_memory(got, fine)
    for value in (np.nan, np.inf):
        bad = fine.copy()
        bad[1, 2] = value
        with pytest.raises(InvalidInputError, match="finite"):
            as_poses(bad)
    # Translations whose sum overflows are finite: the one-pose check hands them to the batch.
    far = fine.copy()
    far[:3, 3] = [1e308, 1e308, 0.0]
    assert np.array_equal(as_poses(far)[0][0], far)
    assert np.array_equal(as_poses(np.eye(4, dtype=int))[0][0], np.eye(4))
