r"""Refinement of the searched route: continuous swivels, exact configurations at every frame.

The search's route is exact at every frame (each state is a closed-form solution), but its
swivels are those of a finite candidate set. Two refinements follow, both evaluating only the
closed form (the exact solver's kernel, through
:meth:`~arm_ik.trajectory.candidates.Prepared.branches`), so every frame stays exact to
round-off:

* :func:`polish` — Newton on all swivels at once, each kept inside its branch's feasible piece.
  The cost is ``Σ m_t |W^{1/2}(q_{t+1} − q_t)|² + w Σ r_t²`` (``W`` the joint weights,
  ``m_t = 0`` on a reconfiguration step, whose jump the search has already made as small as it
  could); ``∂q_t/∂φ_t`` and ``∂²q_t/∂φ_t²`` by central differences, so the Hessian has the
  curvature of the closed form as well as the Gauss–Newton term (the cost's residuals, the
  joint steps, do not vanish at the optimum, and Gauss–Newton alone converged linearly, at
  relative gains of 1e-5 per iteration). The normal equations are tridiagonal (one swivel per
  frame, neighbours coupled), solved in O(T) with Levenberg–Marquardt damping scaled by the
  Gauss–Newton diagonal. A frame whose move would leave its piece is fixed at the piece's end
  and the others solved again (a pinned ``q0`` is such a frame), and a frame already at its
  piece's end whose gradient points out of the piece is held before the solve (projected
  Newton); a frame whose move jumps (a joint wrapping at ±π) goes most of the way to the wrap
  as its slopes estimate it, then half as far, then is held, and stays short of that wrap in
  later steps. A step is kept only if it lowers the cost and keeps every step within its cap
  (:func:`_caps`: the threshold, or a jump's own size — a jump is out of the cost, and one the
  refinement made or let grow would grow unchecked); after each step every frame may switch
  to the valid branch at its swivel that joins its neighbours best (how labels swap at a
  singular crossing), under the same caps.
* :func:`local` — where a step is still much larger than the path's typical step (at a
  spherical joint's singularity the joints are very sensitive to the swivel), a pattern search
  on those frames alone, frames of one parity at a time (each frame's cost then depends on fixed
  neighbours), over every valid branch, with radius halving from 0.2 rad to 1e-9 rad; a
  candidate must keep both its steps within their caps.

Within 1e-3 rad of a spherical joint's alignment both scale their swivel lengths (difference
steps, radii, the polish's stopping move) with the distance to it
(:func:`~arm_ik.trajectory.candidates.swivel_scale`): a path that stays nearly aligned lies in
a singular window narrower than the fixed lengths.

Frames whose configuration is split unlike the closed form at its swivel (a spherical joint
exactly aligned, :mod:`~arm_ik.trajectory.splits`; a pinned ``q0`` at such a joint) are held by
both: :meth:`Problem.holding` marks them, and :func:`smooth_held` then solves their free splits
for least motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from arm_ik.model import Arm
from arm_ik.trajectory import splits
from arm_ik.trajectory.banded import bounded_step as _bounded_step
from arm_ik.trajectory.candidates import (
    Components,
    Prepared,
    closest_alignment,
    match_seams,
    seam_joints,
    swivel_scale,
)
from arm_ik.trajectory.search import MAX_TURN, Route, Scorer

POLISH_ITERATIONS = 30
"""Newton iterations of :func:`polish` at most."""
EDGE = 1e-7
"""How far [rad] inside its feasible piece a polished swivel stays (at most half the piece)."""
CURVE_STEP = 1e-6
"""Central-difference step [rad] of ``∂q/∂φ`` and ``∂²q/∂φ²`` in :func:`polish` (within a
spherical joint's singular window the joints turn by up to π within a fraction of a degree of
swivel: 1e-4 rad straddled such windows)."""
TRIALS = 6
"""Levenberg–Marquardt dampings tried per iteration of :func:`polish` (×10 each)."""
JUMP = 3.0
"""A frame whose trial configuration differs from the linear prediction by more than this
[rad] (or is not valid) jumped: a joint wrapped at ±π, by 2π less its move (a fast continuous
turn near a singularity is not a jump)."""
WALL_SHARE = 0.99
"""Share of the way to a joint's estimated ±π wrap a frame moves in one step of :func:`polish`."""
HALVINGS = 8
"""Times a jumping frame's move is halved within one trial; after them it is held."""
GAIN = 1e-8
""":func:`polish` stops after a step that lowers the cost by less than this share (Newton's
next step would gain about its square; a frame creeping towards a wrap or a piece's end gains
less and less)."""
CONVERGED = 1e-8
""":func:`polish` stops after a step that moves no frame further than this [rad] (a frame against
a wrap creeps towards it by ever smaller moves), or when no trial move this large lowers the
cost."""
LOCAL_RADIUS = (0.2, 1e-9)
"""First and last radius [rad] of the pattern search of :func:`local` (times the frame's
:func:`~arm_ik.trajectory.candidates.swivel_scale`)."""
LOCAL_FACTOR = 2.0
"""A step is refined by :func:`local` when it exceeds this many times the median step."""
LOCAL_SPREAD = 3
"""Frames on each side of a large step that :func:`local` moves too."""


Held = tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]
"""Held frames of a run: ``(rows, swivels, branches, q)``, rows ascending."""


@dataclass(frozen=True)
class Problem:
    """One run of reachable frames to refine.

    Attributes:
        arm: the arm.
        frames: their indices in the whole path, shape (n,).
        comps: the feasible pieces of the whole path.
        scorer: step and objective costs.
        q_prev: configuration before the run, or ``None``.
        joint_weights: weights of the squared joint steps, shape (7,).
        prepared: the poses of the whole path, for the closed form.
        sampled: per frame of the whole path, the elbow signs with a valid sample, (T, 2).
        pinned: the first frame is fixed (it is ``q0`` itself).
        pin_exact: ``q0`` is the first frame but not the closed form at its swivel (a
            singular spherical joint, whose first and third angles the closed form splits its
            own way): the refinement holds it (:meth:`holding`).
        held: frames the refinement keeps as they are, ``(rows, swivels, branches, q)``: at
            each held row's swivel its branch is its ``q`` in every evaluation
            (:meth:`branches`), and its swivel is fixed (:func:`_boxes`).
    """

    arm: Arm
    frames: NDArray[np.intp]
    comps: Components
    scorer: Scorer
    q_prev: NDArray[np.float64] | None
    joint_weights: NDArray[np.float64]
    prepared: Prepared
    sampled: NDArray[np.bool_]
    pinned: bool = False
    pin_exact: bool = False
    held: Held | None = None

    def branches(
        self, idx: NDArray[np.intp], swivels: NDArray[np.float64], b: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """The 8 branches of run frames ``idx`` (N,) at ``swivels`` (N, M), ``b`` their branches.

        Evaluated at every elbow sign with a valid sample at the frame, and at ``b``'s (the
        other sign's branches are invalid there). At a :attr:`held` frame's own swivel, its
        branch is its held configuration.
        """
        elbows = self.sampled[self.frames[idx]].copy()
        elbows[np.arange(idx.size), b // 4] = True
        q, exists, valid = self.prepared.branches(self.frames[idx], swivels, elbows)
        if self.held is not None:
            rows, phi_h, b_h, q_h = self.held
            pos = np.minimum(np.searchsorted(rows, idx), rows.size - 1)
            at = (rows[pos] == idx)[:, None] & (np.abs(swivels - phi_h[pos][:, None]) <= 1e-12)
            i, m = np.nonzero(at)
            q[i, m, b_h[pos[i]]] = q_h[pos[i]]
            exists[i, m, b_h[pos[i]]] = valid[i, m, b_h[pos[i]]] = True
        return q, exists, valid

    def holding(self, route: Route) -> Problem:
        """This problem with ``route``'s held frames: those split unlike the closed form.

        A frame whose configuration is one of :func:`arm_ik.trajectory.splits.towards`'s (a
        joint exactly aligned, its split moved towards its neighbour by the search), and the
        first frame where it is ``q0`` itself (:attr:`pin_exact`).
        """
        rows = np.arange(route.swivel.size)
        closed = replace(self, held=None).branches(rows, route.swivel[:, None], route.branch)[0]
        mask = splits.held(self.arm, route.q, closed[rows, 0, route.branch])
        if self.pin_exact:
            mask[0] = True
        if not mask.any():
            return replace(self, held=None)
        idx = np.flatnonzero(mask)
        return replace(self, held=(idx, route.swivel[idx].copy(), route.branch[idx].copy(),
                                   route.q[idx].copy()))  # fmt: skip

    def residual(
        self, b: NDArray[np.int64], phi: NDArray[np.float64], q: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The objective's residual times ``√w`` per frame."""
        if self.scorer.ctx.name == "smooth":
            return np.zeros(b.size)
        from arm_ik.trajectory.objectives import residual

        r = residual(self.arm, self.scorer.ctx, self.frames, b, phi, q)
        return np.asarray(np.sqrt(self.scorer.weight) * r)

    def total(
        self, q: NDArray[np.float64], res: NDArray[np.float64], mask: NDArray[np.bool_]
    ) -> float:
        """The polish cost of configurations ``q`` (n, 7) with residuals ``res`` (n,)."""
        d = np.diff(q, axis=0)
        cost = float(((self.joint_weights * d**2).sum(axis=1) * mask).sum() + (res**2).sum())
        if self.q_prev is not None:
            cost += float((self.joint_weights * (q[0] - self.q_prev) ** 2).sum())
        return cost


def _boxes(
    p: Problem, b: NDArray[np.int64], phi: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    lo, hi, found = p.comps.piece(p.frames, b, phi)
    lo, hi = np.where(found, lo, phi), np.where(found, hi, phi)
    margin = np.minimum(EDGE, 0.5 * (hi - lo))
    lo, hi = np.minimum(lo + margin, phi), np.maximum(hi - margin, phi)
    if p.pinned:
        lo[0] = hi[0] = phi[0]
    if p.held is not None:
        rows = p.held[0]
        lo[rows] = hi[rows] = phi[rows]
    return lo, hi


def _at(
    p: Problem, phi: NDArray[np.float64], b: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    q, _, valid = p.branches(np.arange(phi.size), phi[:, None], b)
    return q[:, 0], valid[:, 0]


def _steps(q: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(np.abs(np.diff(q, axis=0)).max(axis=1))


def _caps(p: Problem, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """How large each step of ``q`` may become in a refinement.

    The threshold, or the step's own size where it is already larger (a jump). Returns the caps
    of the steps ``t → t + 1`` and of the step from ``p.q_prev`` (``inf`` without one).

    A refinement leaves jumps out of its cost (the search already made them as small as it
    could), so a jump it made, or let grow, would grow unchecked: with the potential objective,
    human-left seed 7 from its ``q0`` took a 1.199 rad step out of a 0.264 rad one that the
    pattern search had made from a continuous route.
    """
    threshold = p.scorer.step.threshold
    first = math.inf if p.q_prev is None else max(np.abs(q[0] - p.q_prev).max(), threshold)
    return np.maximum(_steps(q), threshold), float(first)


def _within(p: Problem, q: NDArray[np.float64], caps: tuple[NDArray[np.float64], float]) -> bool:
    """Every step of ``q`` within its cap (:func:`_caps`)."""
    if p.q_prev is not None and np.abs(q[0] - p.q_prev).max() > caps[1]:
        return False
    return bool((_steps(q) <= caps[0]).all())


def polish(p: Problem, route: Route, *, iterations: int = POLISH_ITERATIONS) -> Route:
    """Newton on the swivels of ``route`` (see the module docstring)."""
    n = route.swivel.size
    rows = np.arange(n)
    phi, b, q = route.swivel.copy(), route.branch.copy(), route.q.copy()
    threshold = p.scorer.step.threshold
    mask = _steps(q) <= threshold  # reconfiguration steps stay out of the cost
    caps = _caps(p, q)
    wts = p.joint_weights
    lo, hi = _boxes(p, b, phi)
    if (lo >= hi).all():  # every frame fixed (a path of one pinned frame): nothing can move
        return route
    res = p.residual(b, phi, q)
    cost = p.total(q, res, mask)
    mu = 1.0  # short first steps: the route's own basin (Newton from 1e-3 left it)
    # Where each frame's branch wraps at ±π, as far as the moves found it (absolute swivels).
    wall_lo, wall_hi, wall_b = np.full(n, -np.inf), np.full(n, np.inf), b.copy()
    # Lengths shrink inside a singular window (as near alignment as the route is at the start).
    unit = swivel_scale(closest_alignment(p.arm, q))
    h = CURVE_STEP * unit
    seams = seam_joints(p.arm)
    for it in range(iterations):
        moved_b = b != wall_b  # a relabelled frame's walls are another branch's
        wall_lo[moved_b], wall_hi[moved_b], wall_b = -np.inf, np.inf, b.copy()
        q, q_m, q_p, span, g, curve, wraps_m, wraps_p = _around(p, phi, b, q, lo, hi, h,
                                                                 first=it == 0)  # fmt: skip
        # A joint wraps within h of the frame: a wall on that side, where the slope from the
        # other side reaches ±π (at most h away).
        ones = np.ones(n)
        near_lo = phi - np.minimum(_to_wrap(q, g, -ones), h)
        near_hi = phi + np.minimum(_to_wrap(q, g, ones), h)
        wall_lo = np.where(wraps_m, np.maximum(wall_lo, near_lo), wall_lo)
        wall_hi = np.where(wraps_p, np.minimum(wall_hi, near_hi), wall_hi)
        res = p.residual(b, phi, q)
        dres = (p.residual(b, phi + h, q_p) - p.residual(b, phi - h, q_m)) / span
        e = np.diff(q, axis=0)
        wg = wts * g
        gg = (wg * g).sum(axis=1)
        diag, grad = dres**2, res * dres
        diag[1:] += gg[1:] * mask
        diag[:-1] += gg[:-1] * mask
        gauss = diag.copy()  # the Gauss–Newton part, positive: the damping's scale
        diag[1:] += (wts * e * curve[1:]).sum(axis=1) * mask
        diag[:-1] -= (wts * e * curve[:-1]).sum(axis=1) * mask
        grad[1:] += (wg[1:] * e).sum(axis=1) * mask
        grad[:-1] -= (wg[:-1] * e).sum(axis=1) * mask
        if p.q_prev is not None:
            gauss[0] += gg[0]
            diag[0] += gg[0] + (wts * (q[0] - p.q_prev) * curve[0]).sum()
            grad[0] += (wg[0] * (q[0] - p.q_prev)).sum()
        off = -(wg[:-1] * g[1:]).sum(axis=1) * mask
        improved = False
        # Per frame, the move allowed this step: the box, short of the wraps found so far, and
        # shortened again where a move jumps (_shorten): the closed form is discontinuous
        # there, and the frame approaches that wall without crossing it.
        lo_d = np.maximum(np.maximum(lo - phi, -MAX_TURN), WALL_SHARE * (wall_lo - phi))
        hi_d = np.minimum(np.minimum(hi - phi, MAX_TURN), WALL_SHARE * (wall_hi - phi))
        # A frame at a bound whose gradient points out of it is held before the solve (projected
        # Newton): solved free, its row (one-sided differences, no curvature) drew its
        # neighbours to their bounds too, and the polish crept (human-left seed 8: 30
        # iterations at relative gains ~1e-6, 8 of 20 such paths; 8-18 iterations held).
        held = ((lo_d >= 0.0) & (grad > 0.0)) | ((hi_d <= 0.0) & (grad < 0.0))
        lo_d, hi_d = np.where(held, 0.0, lo_d), np.where(held, 0.0, hi_d)
        for _ in range(TRIALS):
            band = np.zeros((2, n))
            band[1] = diag + mu * gauss + 1e-12
            band[0, 1:] = off
            try:
                for k in range(HALVINGS + 1):
                    delta = _bounded_step(band, grad, lo_d, hi_d)
                    phi_n = np.clip(phi + delta, lo, hi)
                    q_all, valid = _at(p, phi_n, b)
                    q_all = match_seams(seams, q_all, q[:, None, :])
                    q_n, ok = q_all[rows, b], valid[rows, b]
                    linear = q + g * (phi_n - phi)[:, None]
                    jumped = ~ok | (np.abs(q_n - linear).max(axis=1) > JUMP)
                    if not jumped.any():
                        break
                    lo_d, hi_d, wall_lo, wall_hi = _shorten(q, g, phi, delta, jumped, k, lo_d, hi_d,
                                                            wall_lo, wall_hi)  # fmt: skip
            except np.linalg.LinAlgError:  # not positive definite: damp more
                mu *= 10.0
                continue
            phi_n, q_n = np.where(ok, phi_n, phi), np.where(ok[:, None], q_n, q)
            res_n = p.residual(b, phi_n, q_n)
            cost_n = p.total(q_n, res_n, mask)
            if cost_n < cost and _within(p, q_n, caps):
                improved = True
                break
            if (np.abs(phi_n - phi) / unit).max() <= CONVERGED:  # no move left that lowers the cost
                break
            mu *= 10.0
        if not improved:
            break
        gain = (cost - cost_n) / max(cost, 1e-300)
        step_size = float((np.abs(phi_n - phi) / unit).max())
        phi, q, cost, mu = phi_n, q_n, cost_n, max(mu / 10.0, 1e-9)
        b, q, cost = _relabel(p, phi, b, q, q_all, valid, mask, caps, cost)
        lo, hi = _boxes(p, b, phi)
        if gain < GAIN or step_size <= CONVERGED:
            break
    return Route(phi, b, q)


def _around(
    p: Problem, phi: NDArray[np.float64], b: NDArray[np.int64], q: NDArray[np.float64],
    lo: NDArray[np.float64], hi: NDArray[np.float64], h: NDArray[np.float64], *, first: bool,
) -> tuple[NDArray[np.float64], ...]:  # fmt: skip
    """The route's branches around ``phi`` and where a joint wraps within the difference step.

    Returns ``(q, q_minus, q_plus, span, slope, curvature, wraps_minus, wraps_plus)``.

    ``q_minus`` and ``q_plus`` are at ``phi`` ∓ ``h`` (per frame, :data:`CURVE_STEP` times
    :func:`~arm_ik.trajectory.candidates.swivel_scale`) and ``span`` is the swivel
    between them (``2h``; ``h`` where one side is ``q`` itself, the branch not existing there,
    the side beyond the frame's piece, where its label may swap at a singularity, or a joint
    wrapping at ±π between ``q`` and that side, ``wraps_minus``/``wraps_plus``; 1 with neither,
    a slope of 0); the curvature ``∂²q/∂φ²`` is 0 unless both sides are. On the first
    iteration ``q`` is evaluated at ``phi`` too (the route's may come from an unwrapped swivel);
    after, it is already the closed form there.

    A route can lie within ``h`` of a wrap over many frames (paper seed 2: ``q7`` within 8e-7
    rad of −π at frames 88–113, pressed against it), and a difference across the wrap holds its
    2π: slopes of ~6e6 rad/rad, which made the polish's model predict decreases that raised the
    cost, and it crept to its iteration limit.
    """
    rows = np.arange(phi.size)
    seams = seam_joints(p.arm)  # an angle at ±π is written on the route's side (match_seams)
    if first:
        q_fd, _, _ = p.branches(rows, np.stack([phi, phi - h, phi + h], axis=1), b)
        q_fd = match_seams(seams, q_fd, q[:, None, None, :])
        q, q_m, q_p = q_fd[rows, 0, b], q_fd[rows, 1, b], q_fd[rows, 2, b]
    else:
        q_fd, _, _ = p.branches(rows, np.stack([phi - h, phi + h], axis=1), b)
        q_fd = match_seams(seams, q_fd, q[:, None, None, :])
        q_m, q_p = q_fd[rows, 0, b], q_fd[rows, 1, b]
    with np.errstate(invalid="ignore"):  # NaN sides (no branch) compare False
        wraps_m = np.abs(q_m - q).max(axis=1) > JUMP
        wraps_p = np.abs(q_p - q).max(axis=1) > JUMP
    has_m = np.isfinite(q_m).all(axis=1) & (phi - h >= lo) & ~wraps_m
    has_p = np.isfinite(q_p).all(axis=1) & (phi + h <= hi) & ~wraps_p
    both = has_m & has_p
    span = np.where(both, 2.0 * h, np.where(has_m | has_p, h, 1.0))
    q_m, q_p = np.where(has_m[:, None], q_m, q), np.where(has_p[:, None], q_p, q)
    curve = np.where(both[:, None], (q_p - 2.0 * q + q_m) / h[:, None] ** 2, 0.0)
    return q, q_m, q_p, span, (q_p - q_m) / span[:, None], curve, wraps_m, wraps_p


def _shorten(
    q: NDArray[np.float64], g: NDArray[np.float64], phi: NDArray[np.float64],
    delta: NDArray[np.float64], jumped: NDArray[np.bool_], k: int, lo_d: NDArray[np.float64],
    hi_d: NDArray[np.float64], wall_lo: NDArray[np.float64], wall_hi: NDArray[np.float64],
) -> tuple[NDArray[np.float64], ...]:  # fmt: skip
    """Shorter moves for the frames whose move ``delta`` jumped (round ``k`` of a trial).

    The wrap lies at the slopes' linear estimate where that is within the move, else somewhere
    before the move's end: it becomes the frame's wall (``wall_lo``/``wall_hi``, absolute
    swivels). The frame then goes :data:`WALL_SHARE` of the way to the estimate in the first
    round, half as far in the later ones, and after :data:`HALVINGS` it is held. Returns the
    new ``(lo_d, hi_d, wall_lo, wall_hi)``.
    """
    est = _to_wrap(q, g, np.sign(delta))
    seen = jumped & (est < np.abs(delta))
    reach = np.where(seen, est, np.abs(delta)) * np.sign(delta)
    up, down = jumped & (delta > 0), jumped & (delta < 0)
    wall_hi = np.where(up, np.minimum(wall_hi, phi + reach), wall_hi)
    wall_lo = np.where(down, np.maximum(wall_lo, phi + reach), wall_lo)
    cap = np.where(seen & (k == 0), WALL_SHARE * reach, 0.5 * delta)
    if k >= HALVINGS - 1:
        cap = np.zeros_like(cap)
    return (np.where(down, np.maximum(lo_d, cap), lo_d), np.where(up, np.minimum(hi_d, cap), hi_d),
            wall_lo, wall_hi)  # fmt: skip


def _to_wrap(
    q: NDArray[np.float64], g: NDArray[np.float64], direction: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per frame, the swivel distance [rad] at which a joint reaches ±π along ``direction``.

    ``direction`` (N,) is ±1; the estimate is linear in the slopes ``g`` (N, 7) (``inf`` where
    no joint moves towards ±π).
    """
    s = g * direction[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(s > 0, (np.pi - q) / s, np.where(s < 0, (q + np.pi) / -s, np.inf))
    return np.asarray(np.where(d >= 0, d, np.inf).min(axis=1))


def _relabel(
    p: Problem, phi: NDArray[np.float64], b: NDArray[np.int64], q: NDArray[np.float64],
    q_all: NDArray[np.float64], valid: NDArray[np.bool_], mask: NDArray[np.bool_],
    caps: tuple[NDArray[np.float64], float], cost: float,
) -> tuple[NDArray[np.int64], NDArray[np.float64], float]:  # fmt: skip
    """Switch each frame to the valid branch at its swivel joining its neighbours best.

    Only if that lowers the cost and keeps every step within its cap (:func:`_caps`).
    """
    n = b.size
    prev = np.concatenate([q[:1] if p.q_prev is None else p.q_prev[None], q[:-1]])
    nxt = np.concatenate([q[1:], q[-1:]])
    w_prev = np.concatenate([[p.q_prev is not None], mask]).astype(float)
    w_next = np.concatenate([mask, [False]]).astype(float)
    wts = p.joint_weights
    local = ((wts * (q_all - prev[:, None]) ** 2).sum(-1) * w_prev[:, None]
             + (wts * (q_all - nxt[:, None]) ** 2).sum(-1) * w_next[:, None])  # fmt: skip
    local[~valid] = np.inf
    nb = np.argmin(local, axis=1)
    if p.pinned:
        nb[0] = b[0]
    if p.held is not None:
        nb[p.held[0]] = b[p.held[0]]
    if (nb == b).all():
        return b, q, cost
    rows = np.arange(n)
    q_n = q_all[rows, nb]
    cost_n = p.total(q_n, p.residual(nb, phi, q_n), mask)
    if cost_n < cost and _within(p, q_n, caps):
        return nb, q_n, cost_n
    return b, q, cost


def smooth_held(p: Problem, route: Route) -> Route:
    """The held frames' free splits made continuous (:func:`~arm_ik.trajectory.splits.smooth`).

    Kept if that lowers the polish's cost and keeps every step within its cap (:func:`_caps`);
    a pinned first frame (``q0``) stays as it is.
    """
    if p.held is None:
        return route
    rows = p.held[0][p.held[0] > 0] if p.pinned else p.held[0]
    q = route.q
    mask = _steps(q) <= p.scorer.step.threshold
    q_n = splits.smooth(p.arm, q, rows, mask, p.joint_weights, p.q_prev)
    b, phi = route.branch, route.swivel
    if p.total(q_n, p.residual(b, phi, q_n), mask) < p.total(q, p.residual(b, phi, q), mask) and (
        _within(p, q_n, _caps(p, q))
    ):
        return Route(phi, b, q_n)
    return route


def local(p: Problem, route: Route) -> Route:
    """Pattern search on the frames around steps much larger than the median step."""
    phi, b, q = route.swivel.copy(), route.branch.copy(), route.q.copy()
    n = phi.size
    steps = _steps(q)
    if n < 2:
        return route
    threshold = p.scorer.step.threshold
    large = np.flatnonzero((steps > LOCAL_FACTOR * np.median(steps)) & (steps > 1e-9))
    if large.size == 0:
        return route
    near = np.concatenate([large + k for k in range(-LOCAL_SPREAD, LOCAL_SPREAD + 2)])
    frames = np.unique(np.clip(near, 1 if p.pinned else 0, n - 1))
    if p.held is not None:
        frames = np.setdiff1d(frames, p.held[0])
    mask = np.concatenate([steps <= threshold, [False]])  # step t → t + 1 counts
    mask_prev = np.concatenate([[p.q_prev is not None], steps <= threshold])
    caps, cap_first = _caps(p, q)
    cap_prev, cap_next = np.concatenate([[cap_first], caps]), np.concatenate([caps, [np.inf]])
    offsets = np.array([-1.0, -0.5, 0.5, 1.0])
    seams = seam_joints(p.arm)
    unit = swivel_scale(closest_alignment(p.arm, q))  # lengths shrink inside a singular window
    wts = p.joint_weights
    radius = LOCAL_RADIUS[0]
    while radius >= LOCAL_RADIUS[1]:
        for parity in (0, 1):
            f = frames[frames % 2 == parity]
            if f.size == 0:
                continue
            cand = phi[f, None] + radius * unit[f, None] * offsets
            sol_q, _, sol_valid = p.branches(f, cand, b[f])
            sol_q = match_seams(seams, sol_q, q[f][:, None, None, :])
            prev = np.where((f > 0)[:, None], q[np.maximum(f - 1, 0)],
                            q[f] if p.q_prev is None else p.q_prev)  # fmt: skip
            nxt = q[np.minimum(f + 1, n - 1)]

            def cost_of(
                qc: NDArray[np.float64], ff: NDArray[np.intp] = f,
                prev: NDArray[np.float64] = prev, nxt: NDArray[np.float64] = nxt,
            ) -> NDArray[np.float64]:  # fmt: skip
                ones = (1,) * (qc.ndim - 2)
                d1 = (wts * (qc - prev.reshape((ff.size, *ones, 7))) ** 2).sum(-1)
                d2 = (wts * (qc - nxt.reshape((ff.size, *ones, 7))) ** 2).sum(-1)
                return np.asarray(d1 * mask_prev[ff].reshape((ff.size, *ones))
                                  + d2 * mask[ff].reshape((ff.size, *ones)))  # fmt: skip

            c = cost_of(sol_q)  # (F, 4, 8)
            c[~sol_valid] = np.inf
            with np.errstate(invalid="ignore"):  # NaN candidates (no branch) are invalid anyway
                to_prev = np.abs(sol_q - prev[:, None, None]).max(-1)
                to_next = np.abs(sol_q - nxt[:, None, None]).max(-1)
            beyond = (to_prev > cap_prev[f][:, None, None]) | (to_next > cap_next[f][:, None, None])
            c[beyond] = np.inf  # every step within its cap (_caps)
            if p.scorer.ctx.name != "smooth":  # on valid candidates only (the others are NaN)
                fr = np.broadcast_to(f[:, None, None], c.shape)[sol_valid]
                br = np.broadcast_to(np.arange(8), c.shape)[sol_valid]
                ph = np.broadcast_to(cand[:, :, None], c.shape)[sol_valid]
                c[sol_valid] += p.scorer.objective(p.frames[fr], br, ph, sol_q[sol_valid])
            cur = cost_of(q[f]) + p.scorer.objective(p.frames[f], b[f], phi[f], q[f])
            flat = c.reshape(f.size, -1)
            k = np.argmin(flat, axis=1)
            better = flat[np.arange(f.size), k] < cur
            ki, kb = np.divmod(k[better], 8)
            fb = f[better]
            phi[fb], b[fb] = cand[better, ki], kb
            q[fb] = sol_q[better, ki, kb]
        radius /= 2.0
    return Route(phi, b, q)
