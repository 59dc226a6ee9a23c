r"""The global search: dynamic programming over branch × swivel bin, frame by frame.

A state of frame ``t`` is an exact closed-form configuration: a swivel ``φ`` inside the feasible
set, a branch valid there, its joint angles ``q`` and the least cost of any path reaching it.
States are kept one per *bin* — branch × a swivel interval of :data:`BIN_WIDTH` — the cheapest
in each (a DP over the discretised (branch, swivel) grid whose representatives keep their exact
swivels), at most ``max_states`` of them. The successors of frame ``t + 1`` are

* **continuations** of every state: its swivel held, and its swivel moved by one Gauss–Newton
  step that cancels the joint motion the hand imposes (``Δφ = −g·r/|g|²`` with ``r`` the joint
  change at the held swivel and ``g = ∂q/∂φ``, by a forward difference), for its two best
  branches and, where the branch nearest the state (angles compared modulo 2π) is across a
  joint's ±π wrap from it, on the residual wrapped into [−π, π) (the plain one holds the 2π);
  a second such step from each, and that swivel spread by :data:`SPREAD` — so a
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
  the others), so they add candidates near a crossing and never crowd out the rest;
* **carried states** (:func:`_carry`): a state inside a singular window narrower than
  :data:`CARRY_WIDTH` continues from the same place in that window at the next frame, not from
  its swivel (the hand moves such a window by 10⁴ widths or more per frame), its spread scaled
  to turn the split by :data:`SPREAD`; and within 1e-3 rad of alignment the moves' difference
  steps shrink (:func:`~arm_ik.trajectory.candidates.swivel_scale`). A path that keeps a joint
  nearly aligned lies in such a window the whole way;
* **free splits** (:mod:`~arm_ik.trajectory.splits`): a sample whose spherical joint is exactly
  aligned is also offered with that joint's free split moved towards each of the
  :data:`SPLIT_REFS` cheapest states, and by :data:`SPREAD` from there; that frame's states are
  pruned with sheets of :data:`FREE_SHEET_WIDTH`, so a band of splits survives.

Every successor is scored by its step from its predecessor (the squared step norm plus
``s⁴/STEEP_STEP²`` of its L∞ norm ``s``, plus :data:`RECONFIGURE_PENALTY` per threshold of
``s`` beyond the continuity threshold) and the objective's weighted squared residual; each
successor is valid within all joint limits. :func:`sweep` runs the DP, :func:`backtrack` reads
a route out of it and :func:`meet` joins a forward sweep to a backward one at their best
meeting frame.

Each frame's successors and their pruning are compiled (:mod:`arm_ik.trajectory.kernels`); the
objective's residuals are added between the two in numpy. The continuations evaluate only the
elbow signs the frame can use (those of its valid samples, which cover every feasible piece,
and of the states): on the paper and human arms, whose elbow limits admit one sign, half the
evaluations of both signs. The Gauss–Newton moves then choose their best branches among those
signs only (a branch of the other sign, never valid, could take the second move before).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic import compiled
from arm_ik.model import Arm
from arm_ik.numeric import TWO_PI, wrap
from arm_ik.trajectory import objectives, splits
from arm_ik.trajectory.candidates import (
    Prepared,
    Windows,
    closest_alignment,
    kernels,
    match_seams,
    seam_joints,
    swivel_scale,
    usable_elbows,
)
from arm_ik.trajectory.objectives import Context

BIN_WIDTH = math.radians(3.0)
"""Width [rad] of the swivel bins of the search (one state per branch and bin)."""
SHEET_WIDTH = 0.5
"""Width [rad] of the bins of the first angle of each spherical joint (joints 1 and 5) that
also tell states apart: near a singularity, configurations a tiny swivel apart split those
angles very differently (two sheets of one branch), and both must survive the pruning."""
FREE_SHEET_WIDTH = 0.05
"""Sheet width [rad] at frames with an exactly aligned joint, whose split is then the free
motion (:mod:`~arm_ik.trajectory.splits`): one state per 0.5 rad of split would keep only the
least-motion split, which can drift into a joint limit."""
SPLIT_REFS = 8
"""States of the frame before (the cheapest) towards which each free sample's split is moved
(:mod:`~arm_ik.trajectory.splits`). On 30 paths per case that keep a joint exactly aligned,
4 lost one more path than 8 (the paper arm with both joints aligned); all 44 states still lost
8's one (checked on seeds 0–9, 16 and 24), at up to 2.4x the time (``docs/trajectories.md``)."""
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
"""Forward-difference step [rad] of ``∂q/∂φ`` (times
:func:`~arm_ik.trajectory.candidates.swivel_scale` within a singular window)."""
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
"""Cost [rad²] per threshold of a step's L∞ norm beyond the continuity threshold: a jump costs
more than any continuous route, and a larger jump more than a smaller one. (A cost per jump
instead, whatever its size, made a threshold below the path's own steps gather the motion into
a few large jumps to save the count: human-left seed 7, whose steps are 0.016 rad, at
``max_joint_step=0.01`` took a 0.51 rad step.)"""
CARRY_WIDTH = 1e-3
"""Widest window [rad] :func:`_carry` carries states in (the hand moves a window by ~0.02 rad
of swivel per frame: a wider one keeps its states by holding their swivels)."""
HELD_NARROW = 20
"""Consecutive frames with a narrow singular window (:func:`_narrow`) from which on a path holds
a joint nearly aligned (:func:`holds_narrow`). The random smooth paths of the benchmark seeds
0–999 cross such windows in at most 17 consecutive frames (human-left seed 70), and paths that
hold the paper arm's wrist 1e-3 rad from straight stay in them for 31–200 frames."""
CARRY = 32.0
"""Window widths from its singular swivel within which :func:`_carry` carries a state (twice
the farthest window sample, :data:`~arm_ik.trajectory.candidates.WINDOW_OFFSETS`)."""
N_BINS = math.ceil(TWO_PI / BIN_WIDTH)
"""Swivel bins around the circle."""
N_SHEETS = math.ceil(2.0 * TWO_PI / SHEET_WIDTH)
"""Sheet bins of joints 1 and 5 (their angles lie within (−2π, 2π))."""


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
        excess = np.maximum(linf - self.threshold, 0.0) / self.threshold
        return np.asarray(base + RECONFIGURE_PENALTY * excess)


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
    free: NDArray[np.bool_] | None,
) -> tuple[States, int]:  # fmt: skip
    """The first frame's states, and how many of them (the first) are its samples."""
    j, b = np.nonzero(valid)
    phi_s, b_s, qs = phi[j], b, q[j, b]
    count = j.size
    if q_prev is not None and free is not None and free.any():
        e_phi, e_b, e_q = _resplit(scorer.arm, phi, q, free, q_prev[None])
        phi_s, b_s, qs = (
            np.concatenate([phi_s, e_phi]),
            np.concatenate([b_s, e_b]),
            np.vstack([qs, e_q]),
        )
    if q_prev is not None:  # an angle at ±π written on q_prev's side (match_seams)
        qs = match_seams(seam_joints(scorer.arm), qs, q_prev)
    cost = np.zeros(b_s.size) if q_prev is None else scorer.step(qs - q_prev)
    cost = cost + scorer.objective(frame, b_s, phi_s, qs)
    return States(phi_s, b_s, qs, cost, np.full(b_s.size, -1)), count


def _resplit(
    arm: Arm, phi: NDArray[np.float64], q: NDArray[np.float64], free: NDArray[np.bool_],
    refs: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:  # fmt: skip
    """Each free sample (``free`` (J, 8) of ``q`` (J, 8, 7)) split towards each of ``refs`` (S, 7).

    Returns ``(phi, branch, q)`` of those that moved (:func:`arm_ik.trajectory.splits.towards`).
    """
    fj, fb = np.nonzero(free)
    s = refs.shape[0]
    src = np.repeat(q[fj, fb], s, axis=0)
    ref = np.tile(refs, (fj.size, 1))
    moved = splits.towards(arm, src, ref, (0.0, *SPREAD))  # a band of splits, as of swivels
    changed = np.abs(moved - src).max(axis=2) > 0.0
    k = moved.shape[0]
    return (np.tile(np.repeat(phi[fj], s), k)[changed.ravel()],
            np.tile(np.repeat(fb, s), k)[changed.ravel()], moved[changed])  # fmt: skip


def _carry(
    win: Windows, narrow: NDArray[np.bool_], st: States, before: int, now: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where each state ``st`` of frame ``before`` continues from at frame ``now``: its swivel.

    Or, for a state inside a singular window ``narrow`` at both frames (:func:`_narrow`),
    ``u`` window widths from its singular swivel (``|u|`` within :data:`CARRY`), the swivel
    ``u`` widths from that window's singular swivel at ``now`` (the nearest window's, if
    several). Inside a window the joints turn by up to π within its width, and as the hand
    moves the window moves by far more than that (0.024 rad of swivel per frame, against a
    width of 1e-7 rad, on a paper path holding its wrist 1e-7 rad from straight): a held swivel
    leaves it, and a Gauss–Newton move from there cannot land back inside. This keeps the
    state's place in the window (its split), and the moves start from there.

    Also returns the factor of each state's :data:`SPREAD`: 1, or for a carried state the
    swivel that turns the joint's split by :data:`SPREAD` there, ``w (1 + u²)`` per radian (the
    split is ``atan u`` across the window), at most 1.
    """
    phi, factor = st.phi.copy(), np.ones(st.phi.size)
    both = narrow[before] & narrow[now]  # (2, 2, 2): joint × elbow × alignment
    if not both.any():
        return phi, factor
    j, e, a = np.nonzero(both)
    u = wrap(st.phi[:, None] - win.centre[before, j, e, a]) / win.width[before, j, e, a]
    u = np.where((np.abs(u) <= CARRY) & (st.branch[:, None] // 4 == e), u, np.inf)  # (S, K)
    k = np.argmin(np.abs(u), axis=1)
    rows = np.flatnonzero(np.isfinite(u[np.arange(phi.size), k]))
    k = k[rows]
    u = u[rows, k]
    width = win.width[now, j[k], e[k], a[k]]
    phi[rows] = win.centre[now, j[k], e[k], a[k]] + u * width
    factor[rows] = np.minimum(width * (1.0 + u**2), 1.0)
    return phi, factor


def _narrow(win: Windows) -> NDArray[np.bool_]:
    """The windows :func:`_carry` carries states through: of width in (0, :data:`CARRY_WIDTH`].

    (A joint aligned exactly has a window of no width: its split is free,
    :mod:`~arm_ik.trajectory.splits`.)
    """
    return np.asarray(win.sharp & (win.width > 0.0) & (win.width <= CARRY_WIDTH))


def holds_narrow(win: Windows, frames: NDArray[np.intp]) -> bool:
    """Whether ``frames`` hold a joint in narrow singular windows for :data:`HELD_NARROW` frames.

    There the free frames' sheets (:data:`FREE_SHEET_WIDTH`) may keep the joint's split where the
    usual ones lose it (``sweep(..., fine_narrow=True)``).
    """
    narrow = np.asarray(_narrow(win).any(axis=(1, 2, 3)))[frames]
    run = 0
    for x in narrow:
        run = run + 1 if x else 0
        if run >= HELD_NARROW:
            return True
    return False


def sweep(
    arm: Arm,
    prepared: Prepared,
    samples: NDArray[np.float64],
    q_all: NDArray[np.float64],
    valid_all: NDArray[np.bool_],
    scorer: Scorer,
    frames: NDArray[np.intp],
    q_prev: NDArray[np.float64] | None,
    *,
    max_states: int = MAX_STATES,
    windows: int = 0,
    free: NDArray[np.bool_] | None = None,
    carried: Windows | None = None,
    fine_narrow: bool = False,
) -> list[States]:
    """The DP through a run of reachable frames (see the module docstring): every frame's states.

    Args:
        arm: the arm.
        prepared: the poses of the whole path (:class:`~arm_ik.trajectory.candidates.Prepared`).
        samples: candidate swivels [rad] of each frame, NaN-padded, shape (n, J).
        q_all: the 8 branches at every sample, shape (n, J, 8, 7).
        valid_all: which are valid (False at padding), shape (n, J, 8); every frame has one.
        scorer: the step and objective costs.
        frames: the frames' indices in the whole path (their poses in ``prepared``; the
            objective's frames), shape (n,).
        q_prev: the configuration before the first frame (``q0`` or the end of the previous
            run), or ``None``.
        max_states: states kept per frame.
        windows: the first ``windows`` columns of ``samples`` are window samples
            (:func:`~arm_ik.trajectory.candidates.window_samples`): the states they reach are
            pruned apart, :data:`WINDOW_STATES` of them kept besides the ``max_states`` others,
            so that they add states near a singular crossing and never crowd out the others.
        free: which valid samples have a spherical joint exactly aligned
            (:func:`arm_ik.trajectory.splits.free`), shape (n, J, 8), or ``None``. Each such
            sample is also offered split towards each state of the frame before
            (:mod:`~arm_ik.trajectory.splits`): along a hand path that keeps a joint aligned,
            the closed form's own splits jump from frame to frame.
        carried: the path's singular windows
            (:func:`~arm_ik.trajectory.candidates.singular_windows`), or ``None``: a state
            inside a narrow one continues from the same place in that window at the next
            frame (:func:`_carry`), not from its swivel.
        fine_narrow: prune the frames with a narrow window of ``carried`` on the free frames'
            sheets (:data:`FREE_SHEET_WIDTH`), a band of the joint's splits: along a path that
            holds a joint nearly aligned, 0.5 rad sheets keep only the least-motion split,
            which can drift into a joint's wrap at ±π.
    """
    k = kernels()
    c = compiled.arm_constants(arm)
    rows = np.require(frames, np.int64, ("C", "W"))
    weighted = scorer.step.weights is not None
    w = np.ones(7) if scorer.step.weights is None else scorer.step.weights
    costs = (w, weighted, scorer.step.threshold, STEEP_STEP, RECONFIGURE_PENALTY)
    bins = (BIN_WIDTH, N_BINS, SHEET_WIDTH, N_SHEETS)
    fine_bins = (BIN_WIDTH, N_BINS, FREE_SHEET_WIDTH, math.ceil(2.0 * TWO_PI / FREE_SHEET_WIDTH))
    spread = np.array(SPREAD)
    sampled = usable_elbows(valid_all)
    # The windows narrow enough to carry states through (_carry), and the frames with one.
    narrow = np.zeros((0, 2, 2, 2), dtype=bool) if carried is None else _narrow(carried)
    carries = np.asarray(narrow.any(axis=(1, 2, 3)))
    n = rows.size
    history: list[States] = []
    st, count = _start(scorer, int(frames[0]), samples[0], q_all[0], valid_all[0], q_prev,
                       None if free is None else free[0])  # fmt: skip
    in_window0 = np.zeros(st.phi.size, dtype=bool)
    in_window0[:count] = np.nonzero(valid_all[0])[0] < windows
    keep = k.prune(st.phi, st.branch, st.q, st.cost, in_window0, max_states, WINDOW_STATES,
                   *bins)  # fmt: skip
    st = st.take(keep)
    history.append(st)
    for t in range(1, n):
        # Continuations (held, moved by Gauss–Newton for the best branches, moved again and
        # spread) and the frame's samples, each from the state that makes it cheapest.
        j, b = np.nonzero(valid_all[t])
        in_window = j < windows
        sample_phi, sample_q, sample_b = samples[t, j], q_all[t, j, b], b.astype(np.int64)
        if free is not None and free[t].any():  # a joint aligned: splits towards the states
            refs = st.q[np.argsort(st.cost, kind="stable")[:SPLIT_REFS]]
            e_phi, e_b, e_q = _resplit(arm, samples[t], q_all[t], free[t], refs)
            sample_phi = np.concatenate([sample_phi, e_phi])
            sample_b = np.concatenate([sample_b, e_b])
            sample_q = np.vstack([sample_q, e_q])
            in_window = np.concatenate([in_window, np.zeros(e_phi.size, dtype=bool)])
        # Window samples only from states near an alignment, and inside a singular window
        # difference steps shrink (only a frame with window samples has one: its joint comes
        # within WINDOW_ANGLE of alignment).
        near, fd = np.ones(st.phi.size, dtype=bool), np.full(st.phi.size, FD_STEP)
        if in_window.any():
            theta = closest_alignment(arm, st.q)
            near, fd = theta < WINDOW_NEAR, FD_STEP * swivel_scale(theta)
        # Continuations evaluate the elbow signs of this frame's samples and of the states.
        elbows = sampled[t] | np.bincount(st.branch // 4, minlength=2).astype(bool)
        # States inside a narrow singular window continue from their place in it (_carry).
        held, factor = st.phi, np.ones(st.phi.size)
        if carried is not None and carries[frames[t - 1]] and carries[frames[t]]:
            held, factor = _carry(carried, narrow, st, int(frames[t - 1]), int(frames[t]))
        phi_n, b_n, q_n, cost_n, back_n, from_window, _ = k.successors(
            c.joints, c.limits, prepared.data, rows[t], elbows, held, st.q, st.cost,
            sample_phi, np.ascontiguousarray(sample_q), sample_b,
            in_window, near, *costs, fd, MAX_TURN, factor[:, None] * spread, CONTINUED_BRANCHES,
        )  # fmt: skip
        cost_n = cost_n + scorer.objective(int(frames[t]), b_n, phi_n, q_n)
        phi_n = wrap(phi_n)
        # Where a joint is aligned, its split is the free motion: finer sheets keep a band of it.
        fine = (free is not None and free[t].any()) or (fine_narrow and carries[frames[t]])
        keep = k.prune(phi_n, b_n, q_n, cost_n, from_window, max_states, WINDOW_STATES,
                       *(fine_bins if fine else bins))  # fmt: skip
        st = States(phi_n[keep], b_n[keep], q_n[keep], cost_n[keep], back_n[keep])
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
