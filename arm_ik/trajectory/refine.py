r"""Refinement of the searched route: continuous swivels, exact configurations at every frame.

The search's route is exact at every frame (each state is a closed-form solution), but its
swivels are those of a finite candidate set. Two refinements follow, both evaluating only the
closed form (the exact solver's kernel, through
:meth:`~arm_ik.trajectory.candidates.Prepared.branches`), so every frame stays exact to
round-off:

* :func:`polish` — Gauss–Newton on all swivels at once, each kept inside its branch's feasible
  piece. The cost is ``Σ m_t |W^{1/2}(q_{t+1} − q_t)|² + w Σ r_t²`` (``W`` the joint weights,
  ``m_t = 0`` on a reconfiguration step, whose jump the search has already made as small as it
  could), its Jacobian ``∂q_t/∂φ_t`` by forward differences; the normal equations are
  tridiagonal (one swivel per frame, neighbours coupled), solved in O(T) with Levenberg–Marquardt
  damping. A step is kept only if it lowers the cost and makes no continuous step exceed the
  threshold; after each step every frame may switch to the valid branch at its swivel that
  joins its neighbours best (how labels swap at a singular crossing).
* :func:`local` — where a step is still much larger than the path's typical step (at a
  spherical joint's singularity the joints are very sensitive to the swivel), a pattern search
  on those frames alone, frames of one parity at a time (each frame's cost then depends on fixed
  neighbours), over every valid branch, with radius halving from 0.2 rad to 1e-9 rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_ik.model import Arm
from arm_ik.trajectory.candidates import Components, Prepared
from arm_ik.trajectory.search import FD_STEP, MAX_TURN, Route, Scorer

POLISH_ITERATIONS = 30
"""Gauss–Newton iterations of :func:`polish` at most."""
EDGE = 1e-7
"""How far [rad] inside its feasible piece a polished swivel stays (at most half the piece)."""
LOCAL_RADIUS = (0.2, 1e-9)
"""First and last radius [rad] of the pattern search of :func:`local`."""
LOCAL_FACTOR = 2.0
"""A step is refined by :func:`local` when it exceeds this many times the median step."""
LOCAL_SPREAD = 3
"""Frames on each side of a large step that :func:`local` moves too."""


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

    def branches(
        self, idx: NDArray[np.intp], swivels: NDArray[np.float64], b: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """The 8 branches of run frames ``idx`` (N,) at ``swivels`` (N, M), ``b`` their branches.

        Evaluated at every elbow sign with a valid sample at the frame, and at ``b``'s (the
        other sign's branches are invalid there).
        """
        elbows = self.sampled[self.frames[idx]].copy()
        elbows[np.arange(idx.size), b // 4] = True
        return self.prepared.branches(self.frames[idx], swivels, elbows)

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
    return lo, hi


def _at(
    p: Problem, phi: NDArray[np.float64], b: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    q, _, valid = p.branches(np.arange(phi.size), phi[:, None], b)
    return q[:, 0], valid[:, 0]


def _steps(q: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(np.abs(np.diff(q, axis=0)).max(axis=1))


def polish(p: Problem, route: Route, *, iterations: int = POLISH_ITERATIONS) -> Route:
    """Gauss–Newton on the swivels of ``route`` (see the module docstring)."""
    from scipy.linalg import solveh_banded  # SciPy only when tracking: import arm_ik stays light

    n = route.swivel.size
    rows = np.arange(n)
    phi, b, q = route.swivel.copy(), route.branch.copy(), route.q.copy()
    threshold = p.scorer.step.threshold
    mask = _steps(q) <= threshold  # reconfiguration steps stay out of the cost
    wts = p.joint_weights
    lo, hi = _boxes(p, b, phi)
    res = p.residual(b, phi, q)
    cost = p.total(q, res, mask)
    mu = 1e-3
    for it in range(iterations):
        h = np.where(phi + FD_STEP <= hi, FD_STEP, -FD_STEP)
        if it == 0:  # the route's q may come from an unwrapped swivel: evaluate it here once
            q_fd, _, _ = p.branches(rows, np.stack([phi, phi + h], axis=1), b)
            q, q_h = q_fd[rows, 0, b], q_fd[rows, 1, b]
            q_h = np.where(np.isfinite(q_h), q_h, q)  # b may not exist at phi + h: no slope
        else:  # q is already the closed form at phi (the accepted step's, or the relabelled)
            q_fd, _, _ = p.branches(rows, (phi + h)[:, None], b)
            q_h = q_fd[rows, 0, b]
            q_h = np.where(np.isfinite(q_h), q_h, q)
        g = (q_h - q) / h[:, None]
        res = p.residual(b, phi, q)
        dres = (p.residual(b, phi + h, q_h) - res) / h
        e = np.diff(q, axis=0)
        wg = wts * g
        gg = (wg * g).sum(axis=1)
        diag, grad = dres**2, res * dres
        diag[1:] += gg[1:] * mask
        diag[:-1] += gg[:-1] * mask
        grad[1:] += (wg[1:] * e).sum(axis=1) * mask
        grad[:-1] -= (wg[:-1] * e).sum(axis=1) * mask
        if p.q_prev is not None:
            diag[0] += gg[0]
            grad[0] += (wg[0] * (q[0] - p.q_prev)).sum()
        off = -(wg[:-1] * g[1:]).sum(axis=1) * mask
        improved = False
        for _ in range(6):
            band = np.zeros((2, n))
            band[1] = diag * (1.0 + mu) + 1e-12
            band[0, 1:] = off
            # One frame: a 1 × 1 system (SciPy's banded solver refuses an empty off-diagonal).
            step = -grad / band[1] if n == 1 else solveh_banded(band, -grad)
            delta = np.clip(step, -MAX_TURN, MAX_TURN)
            phi_n = np.clip(phi + delta, lo, hi)
            q_all, valid = _at(p, phi_n, b)
            q_n = q_all[rows, b]
            ok = valid[rows, b]
            phi_n, q_n = np.where(ok, phi_n, phi), np.where(ok[:, None], q_n, q)
            res_n = p.residual(b, phi_n, q_n)
            cost_n = p.total(q_n, res_n, mask)
            if cost_n < cost and (_steps(q_n)[mask] <= threshold).all():
                improved = True
                break
            mu *= 10.0
        if not improved:
            break
        gain = (cost - cost_n) / max(cost, 1e-300)
        phi, q, cost, mu = phi_n, q_n, cost_n, max(mu / 10.0, 1e-9)
        b, q, cost = _relabel(p, phi, b, q, q_all, valid, mask, cost)
        lo, hi = _boxes(p, b, phi)
        if gain < 1e-10:
            break
    return Route(phi, b, q)


def _relabel(
    p: Problem, phi: NDArray[np.float64], b: NDArray[np.int64], q: NDArray[np.float64],
    q_all: NDArray[np.float64], valid: NDArray[np.bool_], mask: NDArray[np.bool_], cost: float,
) -> tuple[NDArray[np.int64], NDArray[np.float64], float]:  # fmt: skip
    """Switch each frame to the valid branch at its swivel joining its neighbours best."""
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
    if (nb == b).all():
        return b, q, cost
    rows = np.arange(n)
    q_n = q_all[rows, nb]
    cost_n = p.total(q_n, p.residual(nb, phi, q_n), mask)
    if cost_n < cost:
        return nb, q_n, cost_n
    return b, q, cost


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
    mask = np.concatenate([steps <= threshold, [False]])  # step t → t + 1 counts
    mask_prev = np.concatenate([[p.q_prev is not None], steps <= threshold])
    offsets = np.array([-1.0, -0.5, 0.5, 1.0])
    wts = p.joint_weights
    radius = LOCAL_RADIUS[0]
    while radius >= LOCAL_RADIUS[1]:
        for parity in (0, 1):
            f = frames[frames % 2 == parity]
            if f.size == 0:
                continue
            cand = phi[f, None] + radius * offsets
            sol_q, _, sol_valid = p.branches(f, cand, b[f])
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
