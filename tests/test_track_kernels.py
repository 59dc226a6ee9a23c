"""The tracker's compiled steps against the exact solver and against plain numpy statements of
the same rules (:mod:`arm_ik.trajectory.kernels`, :class:`~arm_ik.trajectory.candidates.Prepared`).

The search's routes themselves are tested in ``tests/test_track.py`` (goals on real paths).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import arm_ik
from arm_ik.analytic import all_solutions, compiled, srs_geometry, swivel_of
from arm_ik.trajectory import random_joint_path, search
from arm_ik.trajectory.candidates import Prepared, alignment, kernels
from arm_ik.trajectory.search import StepCost

ARMS = ("paper", "human-left", "human-right")


@pytest.fixture(scope="module", params=ARMS)
def root(request: pytest.FixtureRequest) -> arm_ik.Arm:
    return arm_ik.load_arm(request.param).in_root()


def test_prepared_branches_are_the_exact_solver(root: arm_ik.Arm) -> None:
    rng = np.random.default_rng(3)
    poses = root.fk(root.random_q(25, rng))
    swivels = rng.uniform(-math.pi, math.pi, (25, 6))
    sol = all_solutions(root, poses, swivels)
    prepared = Prepared.of(root, poses)
    rows = np.arange(25)[::-1]  # any pose of the prepared ones, in any order
    q, exists, valid = prepared.branches(rows, swivels[::-1], np.ones((25, 2), dtype=bool))
    want_q, want_exists = sol.q[::-1], sol.exists[::-1]
    assert np.array_equal(exists, want_exists)
    assert np.array_equal(valid, sol.valid[::-1])
    assert np.array_equal(q[exists], want_q[want_exists])  # bit for bit
    assert np.isnan(q[~exists]).all()
    assert exists.mean() > 0.5 and valid.any()

    one = np.zeros((25, 2), dtype=bool)
    one[:, 0] = True  # the first elbow sign only
    q1, exists1, valid1 = prepared.branches(rows, swivels[::-1], one)
    assert np.array_equal(exists1[..., :4], want_exists[..., :4])
    first = want_exists[..., :4]
    assert np.array_equal(q1[..., :4, :][exists1[..., :4]], want_q[..., :4, :][first])
    assert not exists1[..., 4:].any() and not valid1[..., 4:].any()
    assert np.isnan(q1[..., 4:, :]).all()


def test_step_cost_kernel_is_the_numpy_step_cost() -> None:
    rng = np.random.default_rng(4)
    diff = rng.normal(0.0, 0.2, (500, 7)) * rng.uniform(0.0, 1.0, (500, 1))
    w = rng.uniform(0.5, 2.0, 7)
    k = kernels()
    for weights, threshold in ((None, 0.25), (w, 0.1)):
        step = StepCost(weights, threshold)
        want = step(diff)
        got = np.array([
            k.step_cost(d, np.zeros(7), np.ones(7) if weights is None else weights,
                        weights is not None, threshold, search.STEEP_STEP,
                        search.RECONFIGURE_PENALTY)
            for d in diff
        ])  # fmt: skip
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=0.0)
        linf = np.abs(diff).max(axis=1)
        above = linf > threshold
        assert above.any() and (~above).any()  # both sides of the penalty were checked
        # The penalty: RECONFIGURE_PENALTY per threshold of excess, on top of the plain cost.
        plain = StepCost(weights, math.inf)(diff)
        np.testing.assert_allclose(
            got - plain, search.RECONFIGURE_PENALTY * np.maximum(linf - threshold, 0.0) / threshold,
            rtol=1e-12, atol=1e-12)  # fmt: skip


def _numpy_prune(
    phi: np.ndarray, branch: np.ndarray, q: np.ndarray, cost: np.ndarray,
    from_window: np.ndarray, max_states: int, window_states: int,
) -> np.ndarray:  # fmt: skip
    """The pruning rule as the numpy search stated it (lexsort by bin, then cost)."""

    def pruned(idx: np.ndarray, keep: int) -> np.ndarray:
        cell = np.floor((phi[idx] + math.pi) / search.BIN_WIDTH).astype(np.int64) % search.N_BINS
        sheet = np.floor((q[idx][:, [0, 4]] + 2 * math.pi) / search.SHEET_WIDTH).astype(np.int64)
        sheet = np.clip(sheet, 0, search.N_SHEETS - 1)
        key = ((branch[idx] * search.N_BINS + cell) * search.N_SHEETS + sheet[:, 0]) \
            * search.N_SHEETS + sheet[:, 1]  # fmt: skip
        order = np.lexsort((cost[idx], key))
        first = np.ones(order.size, dtype=bool)
        first[1:] = key[order][1:] != key[order][:-1]
        best = order[first]
        return idx[best[np.argsort(cost[idx][best], kind="stable")][:keep]]

    plain = pruned(np.flatnonzero(~from_window), max_states)
    reached = np.flatnonzero(from_window & np.isfinite(cost))
    return np.concatenate([plain, pruned(reached, window_states)]) if reached.size else plain


def test_prune_keeps_the_cheapest_state_per_bin() -> None:
    rng = np.random.default_rng(5)
    k = kernels()
    bins = (search.BIN_WIDTH, search.N_BINS, search.SHEET_WIDTH, search.N_SHEETS)
    for trial in range(20):
        n = int(rng.integers(1, 400))
        # Few bins, so that many candidates share one (and tie on cost).
        phi = rng.choice(np.linspace(-math.pi, math.pi, 6, endpoint=False), n)
        phi = phi + rng.uniform(0.0, 0.01, n)
        branch = rng.integers(0, 3, n)
        q = rng.choice(np.array([-2.0, 0.3, 2.9]), (n, 7))
        cost = rng.choice([0.1, 0.2, 0.3, np.inf], n) if trial % 2 else rng.uniform(0, 1, n)
        from_window = rng.uniform(size=n) < 0.2
        got = k.prune(phi, branch, q, cost, from_window, 40, search.WINDOW_STATES, *bins)
        want = _numpy_prune(phi, branch, q, cost, from_window, 40, search.WINDOW_STATES)
        assert np.array_equal(got, want), trial


def test_alignment_is_the_spherical_joints_rotation_chain(root: arm_ik.Arm) -> None:
    # a·R c with R = Rot(a, q_i) Rot(b, q_j) Rot(c, q_k), built from rotation vectors.
    axes = np.array(srs_geometry(root).axes)  # scipy wants writeable arrays
    q = np.random.default_rng(6).uniform(-4.0, 4.0, (200, 7))
    got = alignment(root, q)
    for (i, j, k), value in zip(((0, 1, 2), (4, 5, 6)), got, strict=True):
        r = (Rotation.from_rotvec(axes[i] * q[:, i, None])
             * Rotation.from_rotvec(axes[j] * q[:, j, None])
             * Rotation.from_rotvec(axes[k] * q[:, k, None]))  # fmt: skip
        want = r.apply(axes[k]) @ axes[i]
        np.testing.assert_allclose(value, want, rtol=0.0, atol=1e-14)


def test_a_held_step_across_a_wrap_gets_a_move_on_the_wrapped_residual() -> None:
    # Paper seed 492 (fresh seeds 400-599): q3 = 3.07 rad at frame 0, and at the same swivel in
    # frame 1 the branch is at q3 = -3.14, across the wrap. The Gauss-Newton move on that
    # residual (2pi in it) is meaningless; the move on the residual wrapped into [-pi, pi) is
    # stated here in numpy and must be a successor, the continuous one.
    arm = arm_ik.load_arm("paper")
    root = arm.in_root()
    path = random_joint_path(arm, 200, np.random.default_rng(492))  # the benchmark's length
    poses = arm.to_root(path.poses[:2])
    q0 = path.q[0]
    phi0 = float(swivel_of(root, q0))
    fd = search.FD_STEP
    sol = all_solutions(root, poses[1:2], np.array([[phi0, phi0 + fd]]))
    held, ahead, exists = sol.q[0, 0], sol.q[0, 1], sol.exists[0, 0]
    r = held - q0
    wrapped = r - 2 * math.pi * np.floor(r / (2 * math.pi) + 0.5)
    size = np.where(exists, (wrapped**2).sum(axis=1), np.inf)
    near = int(np.argmin(size))
    assert np.abs(r[near]).max() > math.pi  # the nearest branch is across a wrap
    g = (ahead[near] - held[near]) / fd
    move = phi0 + np.clip(-(g @ wrapped[near]) / (g @ g), -search.MAX_TURN, search.MAX_TURN)

    k = kernels()
    c = compiled.arm_constants(root)
    prepared = Prepared.of(root, poses)
    none = np.zeros(0)
    out = k.successors(
        c.joints, c.limits, prepared.data, 1, np.array([True, False]), np.array([phi0]),
        q0[None].copy(), np.zeros(1), none, np.zeros((0, 7)), np.zeros(0, dtype=np.int64),
        np.zeros(0, dtype=bool), np.ones(1, dtype=bool), np.ones(7), False, 0.25,
        search.STEEP_STEP, search.RECONFIGURE_PENALTY, np.full(1, fd), search.MAX_TURN,
        np.array([search.SPREAD]), search.CONTINUED_BRANCHES,
    )  # fmt: skip
    phi, q = out[0], out[2]
    at = np.flatnonzero(np.abs(phi - move) < 1e-12)
    assert at.size, f"no successor at the wrapped move {move}"
    gaps = np.abs(q[at] - q0).max(axis=1)
    assert gaps.min() < 0.05  # continuous: the generating path's step is 0.0285 rad
    assert np.abs(q[at[np.argmin(gaps)]] - path.q[1]).max() < 0.01
    # (Without it, every state the search kept at frame 1 was 0.27 rad or more from the
    # generating configuration, and the route reconfigured there: docs/trajectories.md.)
