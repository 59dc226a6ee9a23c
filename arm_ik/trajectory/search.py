r"""The global search: dynamic programming over branch × swivel bin, frame by frame.

A state of frame ``t`` is an exact closed-form configuration: a swivel ``φ`` inside the feasible
set, a branch valid there, its joint angles ``q`` and the least cost of any path reaching it.
States are kept one per *bin* — branch × a swivel interval of :data:`BIN_WIDTH` — the cheapest
in each (a DP over the discretised (branch, swivel) grid whose representatives keep their exact
swivels), at most ``max_states`` of them. The successors of frame ``t + 1`` are

* **continuations** of every state: its swivel held, and its swivel moved by one Gauss–Newton
  step that cancels the joint motion the hand imposes (``Δφ = −g·r/|g|²`` with ``r`` the joint
  change at the held swivel and ``g = ∂q/∂φ``, by a forward difference), for its two best
  branches, a second such step from there, and that swivel spread by :data:`SPREAD` — so a
  path can drift continuously in swivel, which a fixed grid would make a staircase of jumps,
  and the states keep a band of swivels around the least-motion one (a least-motion path that
  heads into a joint limit, or a joint at ±π, then has neighbours that do not);
* **samples** of the feasible set of frame ``t + 1`` (every feasible piece, and the swivels
  nearest the spherical joints' singularities, :mod:`arm_ik.trajectory.candidates`), reached
  from the state that makes them cheapest — how a path changes piece, crosses a singularity
  (where two branches meet) or recovers after a feasible set closes;
* **window samples** (:func:`~arm_ik.trajectory.candidates.window_samples`): swivels spread
  geometrically across a sharp singular window, where the joints turn by up to π within a
  fraction of a degree of swivel and a continuous path through the window lies at a swivel
  nothing else resolves. They are reached only from states within :data:`WINDOW_NEAR` of an
  alignment, and the states they reach are pruned apart (:data:`WINDOW_STATES` kept besides
  the others), so they add candidates near a crossing and never crowd out the rest.

Every successor is scored by its step from its predecessor (the squared step norm plus
``s⁴/STEEP_STEP²`` of its L∞ norm ``s``, plus :data:`RECONFIGURE_PENALTY` when ``s`` exceeds the
continuity threshold) and the objective's weighted squared residual; each successor is valid
within all joint limits. :func:`sweep` runs the DP, :func:`backtrack` reads a route out of it and
:func:`meet` joins a forward sweep to a backward one at their best meeting frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_ik.model import Arm
from arm_ik.numeric import TWO_PI, wrap
from arm_ik.trajectory import objectives
from arm_ik.trajectory.candidates import alignment, evaluate_one
from arm_ik.trajectory.objectives import Context

BIN_WIDTH = math.radians(3.0)
"""Width [rad] of the swivel bins of the search (one state per branch and bin)."""
SHEET_WIDTH = 0.5
"""Width [rad] of the bins of the first angle of each spherical joint (joints 1 and 5) that
also tell states apart: near a singularity, configurations a tiny swivel apart split those
angles very differently (two sheets of one branch), and both must survive the pruning."""
MAX_STATES = 40
"""States kept per frame (the cheapest bins). 16 lost four paper paths of
``scripts/bench_track.py`` to pruning and 32 one (``docs/trajectories.md``): a wide band of one
family of states can fill the budget while a family that is dearer early and cheaper overall is
dropped. 40 follows all 200 benchmark paths of each arm and the 200 held-out paper paths
(seeds 200–399), where 32 lost one."""
WINDOW_STATES = 4
"""States reached from window samples kept per frame besides the :data:`MAX_STATES` others."""
WINDOW_NEAR = math.radians(10.0)
"""Window samples are reached only from states whose shoulder or wrist is this close [rad] to
alignment (a path crosses a window only from near it)."""
FD_STEP = 1e-6
"""Forward-difference step [rad] of ``∂q/∂φ``."""
MAX_TURN = 0.3
"""Largest swivel change [rad] of one continuation step."""
SPREAD = (-0.05, 0.05)
"""Swivel offsets [rad] of the spread continuations around each Gauss–Newton move."""
CONTINUED_BRANCHES = 2
"""Branches per state whose Gauss–Newton continuation is evaluated."""
STEEP_STEP = 0.1
"""Step [rad] at which the quartic term of a step's cost equals its square: the cost
``s² + s⁴/STEEP_STEP²`` of an L∞ step ``s`` makes a few large steps dearer than many small ones
(the continuity goal is on the largest step), while a path of small steps still costs its
squared motion."""
RECONFIGURE_PENALTY = 100.0
"""Cost [rad²] added to a step whose L∞ norm exceeds the continuity threshold, so the search
minimises the number of reconfigurations before the joint motion."""


@dataclass(frozen=True)
class StepCost:
    """The cost of one step: the squared step norm, plus a penalty beyond the threshold.

    Attributes:
        weights: joint weights of the ``"l2"`` norm, shape (7,); ``None`` for L∞.
        threshold: L∞ step [rad] above which a step is a reconfiguration.
    """

    weights: NDArray[np.float64] | None
    threshold: float

    def __call__(self, diff: NDArray[np.float64]) -> NDArray[np.float64]:
        """Cost of joint steps ``diff`` (..., 7) [rad²]."""
        linf = np.abs(diff).max(axis=-1)
        base = linf**2 if self.weights is None else (self.weights * diff**2).sum(axis=-1)
        base = base + (linf / STEEP_STEP) ** 4 * STEEP_STEP**2
        return np.asarray(base + RECONFIGURE_PENALTY * (linf > self.threshold))


@dataclass(frozen=True)
class Route:
    """The path the search chose: per frame the swivel, branch and configuration."""

    swivel: NDArray[np.float64]
    branch: NDArray[np.int64]
    q: NDArray[np.float64]


@dataclass
class States:
    """The states of one frame: swivel, branch, configuration, least cost so far, predecessor."""

    phi: NDArray[np.float64]
    branch: NDArray[np.int64]
    q: NDArray[np.float64]
    cost: NDArray[np.float64]
    back: NDArray[np.int64]

    def pruned(self, max_states: int) -> States:
        """The cheapest state per (branch, swivel bin), at most ``max_states`` of them."""
        n_bins = math.ceil(TWO_PI / BIN_WIDTH)
        n_sheets = math.ceil(2.0 * TWO_PI / SHEET_WIDTH)  # angles lie within (−2π, 2π)
        cell = np.floor((self.phi + math.pi) / BIN_WIDTH).astype(np.int64) % n_bins
        sheet = np.floor((self.q[:, [0, 4]] + TWO_PI) / SHEET_WIDTH).astype(np.int64)
        sheet = np.clip(sheet, 0, n_sheets - 1)
        key = ((self.branch * n_bins + cell) * n_sheets + sheet[:, 0]) * n_sheets + sheet[:, 1]
        order = np.lexsort((self.cost, key))
        first = np.ones(order.size, dtype=bool)
        first[1:] = key[order][1:] != key[order][:-1]
        idx = order[first]
        idx = idx[np.argsort(self.cost[idx], kind="stable")][:max_states]
        return self.take(idx)

    def take(self, idx: NDArray[np.intp]) -> States:
        """The states ``idx``."""
        return States(self.phi[idx], self.branch[idx], self.q[idx], self.cost[idx],
                       self.back[idx])  # fmt: skip

    def __add__(self, other: States) -> States:
        return States(*(np.concatenate([getattr(self, f), getattr(other, f)])
                        for f in ("phi", "branch", "q", "cost", "back")))  # fmt: skip


class Scorer:
    """Step and objective costs of candidate states of one path."""

    def __init__(self, arm: Arm, ctx: Context, weight: float, step: StepCost) -> None:
        self.arm, self.ctx, self.weight, self.step = arm, ctx, weight, step

    def objective(
        self, frame: int | NDArray[np.intp], branch: NDArray[np.int64],
        phi: NDArray[np.float64], q: NDArray[np.float64],
    ) -> NDArray[np.float64]:  # fmt: skip
        """Weighted squared residual of each candidate [rad²]."""
        if self.ctx.name == "smooth":
            return np.zeros(branch.size)
        frames = np.broadcast_to(np.asarray(frame, dtype=np.intp), branch.shape)
        r = objectives.residual(self.arm, self.ctx, frames, branch, phi, q)
        return np.asarray(self.weight * r**2)


def _start(
    scorer: Scorer, frame: int, phi: NDArray[np.float64], q: NDArray[np.float64],
    valid: NDArray[np.bool_], q_prev: NDArray[np.float64] | None,
) -> States:  # fmt: skip
    j, b = np.nonzero(valid)
    qs = q[j, b]
    cost = np.zeros(j.size) if q_prev is None else scorer.step(qs - q_prev)
    cost = cost + scorer.objective(frame, b, phi[j], qs)
    return States(phi[j], b, qs, cost, np.full(j.size, -1))


def _near(arm: Arm, q: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which configurations (N, 7) have the shoulder or wrist within :data:`WINDOW_NEAR`."""
    fs, fw = alignment(arm, q)
    return np.asarray(np.maximum(np.abs(fs), np.abs(fw)) > math.cos(WINDOW_NEAR))


def _prune(st: States, from_window: NDArray[np.bool_], max_states: int) -> States:
    """The cheapest ``max_states`` bins of states not from window samples, plus windows'.

    Of the states reached from window samples, the cheapest :data:`WINDOW_STATES` bins.
    """
    kept = st.take(np.flatnonzero(~from_window)).pruned(max_states)
    reached = from_window & np.isfinite(st.cost)
    if reached.any():
        kept = kept + st.take(np.flatnonzero(reached)).pruned(WINDOW_STATES)
    return kept


def _newton(
    arm: Arm,
    pose: NDArray[np.float64],
    phi: NDArray[np.float64],
    target: NDArray[np.float64],
    branches: int,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64], NDArray[np.int64],
           NDArray[np.int64]]:  # fmt: skip
    """The 8 branches at swivels ``phi`` (M,), and Gauss–Newton moves towards ``target`` (M, 7).

    Returns:
        ``(q (M, 8, 7), valid (M, 8), moved (P,), row (P,), branch (P,))``: for each swivel,
        the moves of its ``branches`` best branches (least predicted joint change), ``row`` the
        swivel each move came from and ``branch`` the branch it followed.
    """
    m = phi.size
    q_all, exists, valid = evaluate_one(arm, pose, np.concatenate([phi, phi + FD_STEP]))
    qa, qb = q_all[:m], q_all[m:]
    g = (qb - qa) / FD_STEP  # (M, 8, 7)
    r = qa - target[:, None, :]
    gg = (g * g).sum(axis=-1)
    delta = -(g * r).sum(axis=-1) / np.maximum(gg, 1e-300)
    delta = np.clip(np.where(gg > 0, delta, 0.0), -MAX_TURN, MAX_TURN)
    left = ((r + g * delta[..., None]) ** 2).sum(axis=-1)
    left[~exists[:m]] = np.inf
    best = np.argsort(left, axis=1)[:, :branches]  # (M, K)
    rows = np.arange(m)[:, None]
    keep = np.isfinite(left[rows, best])
    moved = (phi[:, None] + delta[rows, best])[keep]
    return (qa, valid[:m], moved, np.broadcast_to(rows, best.shape)[keep], best[keep])


def sweep(
    arm: Arm,
    poses: NDArray[np.float64],
    samples: NDArray[np.float64],
    q_all: NDArray[np.float64],
    valid_all: NDArray[np.bool_],
    scorer: Scorer,
    frames: NDArray[np.intp],
    q_prev: NDArray[np.float64] | None,
    *,
    max_states: int = MAX_STATES,
    windows: int = 0,
) -> list[States]:
    """The DP through a run of reachable frames (see the module docstring): every frame's states.

    Args:
        arm: the arm.
        poses: the frames' poses, shape (n, 4, 4).
        samples: candidate swivels [rad] of each frame, NaN-padded, shape (n, J).
        q_all: the 8 branches at every sample, shape (n, J, 8, 7).
        valid_all: which are valid (False at padding), shape (n, J, 8); every frame has one.
        scorer: the step and objective costs.
        frames: the frames' indices in the whole path (for the objective), shape (n,).
        q_prev: the configuration before the first frame (``q0`` or the end of the previous
            run), or ``None``.
        max_states: states kept per frame.
        windows: the first ``windows`` columns of ``samples`` are window samples
            (:func:`~arm_ik.trajectory.candidates.window_samples`): the states they reach are
            pruned apart, :data:`WINDOW_STATES` of them kept besides the ``max_states`` others,
            so that they add states near a singular crossing and never crowd out the others.
    """
    n = poses.shape[0]
    history: list[States] = []
    st = _start(scorer, int(frames[0]), samples[0], q_all[0], valid_all[0], q_prev)
    st = _prune(st, np.nonzero(valid_all[0])[0] < windows, max_states)
    history.append(st)
    for t in range(1, n):
        frame = int(frames[t])
        # Continuations: the held swivels, one Gauss–Newton move for the two best branches, a
        # second one from there (near a singularity the first is far from linear), and that
        # swivel spread by ±SPREAD: so the states keep a band of swivels, not only the
        # least-motion one, and a path heading into a joint limit has neighbours that do not.
        held_q, held_valid, moved, row, _ = _newton(arm, poses[t], st.phi, st.q,
                                                    CONTINUED_BRANCHES)  # fmt: skip
        moved_q, moved_valid, moved2, row2, _ = _newton(arm, poses[t], moved, st.q[row], 1)
        last_phi = np.concatenate([moved2 + s for s in (0.0, *SPREAD)])
        last_q, _, last_valid = evaluate_one(arm, poses[t], last_phi)
        phis = (st.phi, moved, last_phi)
        qs = (held_q, moved_q, last_q)
        valids = (held_valid, moved_valid, last_valid)
        preds = (np.arange(st.phi.size), row, np.tile(row[row2], 1 + len(SPREAD)))
        parts = [(np.nonzero(v), ph, qq, pr)
                 for v, ph, qq, pr in zip(valids, phis, qs, preds, strict=True)]  # fmt: skip
        phi_c = np.concatenate([ph[i] for (i, _), ph, _, _ in parts])
        b_c = np.concatenate([b for (_, b), _, _, _ in parts])
        q_c = np.concatenate([qq[i, b] for (i, b), _, qq, _ in parts])
        back_c = np.concatenate([pr[i] for (i, _), _, _, pr in parts])
        cost_c = st.cost[back_c] + scorer.step(q_c - st.q[back_c])
        # Samples of this frame, each from the state that makes it cheapest.
        j, b = np.nonzero(valid_all[t])
        q_s = q_all[t, j, b]
        total = st.cost[:, None] + scorer.step(q_s[None, :, :] - st.q[:, None, :])
        in_window = j < windows
        if in_window.any():  # window samples only from states near an alignment
            total[:, in_window] += np.where(_near(arm, st.q), 0.0, np.inf)[:, None]
        back_s = np.argmin(total, axis=0)
        cost_s = total[back_s, np.arange(j.size)]
        phi_n = np.concatenate([phi_c, samples[t, j]])
        b_n = np.concatenate([b_c, b])
        q_n = np.concatenate([q_c, q_s])
        cost_n = np.concatenate([cost_c, cost_s]) + scorer.objective(frame, b_n, phi_n, q_n)
        nxt = States(wrap(phi_n), b_n, q_n, cost_n, np.concatenate([back_c, back_s]))
        st = _prune(nxt, np.concatenate([np.zeros(phi_c.size, dtype=bool), j < windows]),
                    max_states)  # fmt: skip
        history.append(st)
    return history


def backtrack(history: list[States], k: int, stop: int = 0) -> Route:
    """The route ending at state ``k`` of the last frame, back to frame ``stop`` of ``history``."""
    n = len(history) - stop
    phi_out, b_out, q_out = np.empty(n), np.empty(n, dtype=np.int64), np.empty((n, 7))
    for t in range(len(history) - 1, stop - 1, -1):
        h = history[t]
        phi_out[t - stop], b_out[t - stop], q_out[t - stop] = h.phi[k], h.branch[k], h.q[k]
        k = int(h.back[k])
    return Route(phi_out, b_out, q_out)


def meet(scorer: Scorer, forward: list[States], backward: list[States]) -> Route:
    """The least-cost route joining a forward state of frame ``t`` to a backward one of ``t + 1``.

    ``forward[t]`` holds the states of frame ``t`` with their least cost from the run's start,
    ``backward[t]`` (a sweep of the reversed run, re-indexed to the frames) those with their
    least cost to the run's end. The route may follow the forward DP up to any frame and the
    backward one after it: a forward path heading into a dead end (a limit, or a joint at ±π,
    that only a reconfiguration leaves) joins the backward path that came around it. The
    forward DP alone (its cheapest end state) is one of the candidates.
    """
    n = len(forward)
    best, where = float(np.min(forward[-1].cost)), (n - 1, int(np.argmin(forward[-1].cost)), -1)
    for t in range(n - 1):
        f, g = forward[t], backward[t + 1]
        total = f.cost[:, None] + scorer.step(f.q[:, None, :] - g.q[None, :, :]) + g.cost[None]
        i, j = (int(x) for x in np.unravel_index(int(np.argmin(total)), total.shape))
        if total[i, j] < best - 1e-12:
            best, where = float(total[i, j]), (t, i, j)
    t, i, j = where
    head = backtrack(forward[: t + 1], i)
    if j < 0:
        return head
    rev = backward[::-1]  # the backward sweep in its own (reversed) frame order
    tail = backtrack(rev[: n - t - 1], j)
    return Route(np.concatenate([head.swivel, tail.swivel[::-1]]),
                 np.concatenate([head.branch, tail.branch[::-1]]),
                 np.concatenate([head.q, tail.q[::-1]]))  # fmt: skip
