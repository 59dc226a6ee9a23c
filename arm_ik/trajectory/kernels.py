"""Compiled steps of the tracker's search (:mod:`arm_ik.trajectory.search`).

One frame of the dynamic programme, in numba: :func:`successors` (every continuation of every
state and every sample of the next frame, with its step cost and its predecessor) and
:func:`prune` (the cheapest state per bin). They do what the search's module docstring says,
in the same order and with the same arithmetic as the numpy code they replaced (its routes on
the benchmark paths are reproduced, ``tests/test_track.py``); the closed form is the exact
solver's own kernel (:func:`arm_ik.analytic.kernels.branches_batch`), so every state stays an
exact configuration. The objective's residuals stay in numpy (:mod:`~arm_ik.trajectory.objectives`):
the search adds them between the two calls. Imported on first use (it imports numba).
"""

from __future__ import annotations

import math

import numpy as np

from arm_ik.analytic.kernels import (
    L_COVERS,
    LIMIT_TOL,
    W_EX,
    W_FL,
    W_FR,
    W_GM,
    W_Q4,
    W_QB,
    W_TW,
    W_V,
    W_WF,
    _jit,
    _jit_inline,
    _valid_q,
    branches_at,
    frames,
    workspace,
    wrap_pi,
    wrist_dots,
)


@_jit
def prepare(geo: np.ndarray, jt: np.ndarray, poses: np.ndarray) -> tuple:
    """The per-pose part of the closed form of poses (N, 4, 4), computed once.

    Returns ``(wf, fl, gm, q4, tw, live)``: the frames :func:`~arm_ik.analytic.kernels.frames`
    and :func:`~arm_ik.analytic.kernels.wrist_dots` write for each pose, and whether its elbow
    exists. :func:`branches` then evaluates any swivel of any of these poses from them.
    """
    n = poses.shape[0]
    wf = np.empty((n, 3, 3))
    fl = np.empty((n, 2, 3, 3))
    gm = np.empty((n, 2, 3, 3))
    q4 = np.empty((n, 2))
    tw = np.empty((n, 2, 3))
    live = np.empty(n, dtype=np.bool_)
    ws = workspace()
    for i in range(n):
        frames(geo, poses[i], False, ws[W_WF], ws[W_FL], ws[W_GM], ws[W_Q4], ws[W_FR], ws[W_V])
        wrist_dots(jt[1], poses[i], ws[W_WF], ws[W_TW])
        wf[i], fl[i], gm[i], q4[i], tw[i] = ws[W_WF], ws[W_FL], ws[W_GM], ws[W_Q4], ws[W_TW]
        live[i] = ws[W_FR][1] != 0.0
    return wf, fl, gm, q4, tw, live


@_jit_inline
def _load(ws: tuple, prep: tuple, i: int) -> bool:
    """Put pose ``i`` of :func:`prepare`'s output in the workspace; whether its elbow exists."""
    ws[W_WF][:] = prep[0][i]
    ws[W_FL][:] = prep[1][i]
    ws[W_GM][:] = prep[2][i]
    ws[W_Q4][:] = prep[3][i]
    ws[W_TW][:] = prep[4][i]
    return bool(prep[5][i])


@_jit_inline
def _branches_into(
    jt: np.ndarray, lim: np.ndarray, ws: tuple, live: bool, phi: float, elbows: np.ndarray,
    q: np.ndarray, exists: np.ndarray, valid: np.ndarray,
) -> None:  # fmt: skip
    """The 8 branches at ``phi`` of the pose loaded in ``ws``, into ``q`` (8, 7) and (8,) flags.

    Only the elbow signs ``elbows`` (2,) allows are evaluated (the others' branches do not
    exist). The ``q`` of a branch that does not exist is NaN.
    """
    qb, ex = ws[W_QB], ws[W_EX]
    for e in range(2):
        if not elbows[e]:
            for b in range(4):
                exists[4 * e + b] = False
                valid[4 * e + b] = False
                for j in range(7):
                    q[4 * e + b, j] = np.nan
            continue
        branches_at(jt, lim, ws, e, phi, LIMIT_TOL, False)
        ok = live and ex[0] and ex[1]
        for b in range(4):
            full = 4 * e + b
            for j in range(7):
                q[full, j] = qb[b, j] if ok else np.nan
            exists[full] = ok
            valid[full] = ok and _valid_q(lim, qb[b], LIMIT_TOL)


@_jit
def branches(
    jt: np.ndarray, lim: np.ndarray, prep: tuple, rows: np.ndarray, swivels: np.ndarray,
    elbows: np.ndarray,
) -> tuple:  # fmt: skip
    """The 8 branches of prepared poses ``rows`` (N,) at ``swivels`` (N, M), signs ``elbows``.

    Returns ``(q (N, M, 8, 7), exists, valid)``, as
    :func:`arm_ik.analytic.kernels.branches_batch` where an elbow sign (``elbows`` (N, 2)) is
    evaluated.
    """
    n, m = swivels.shape
    q = np.empty((n, m, 8, 7))
    exists = np.empty((n, m, 8), dtype=np.bool_)
    valid = np.empty((n, m, 8), dtype=np.bool_)
    ws = workspace()
    for i in range(n):
        live = _load(ws, prep, rows[i])
        for k in range(m):
            _branches_into(jt, lim, ws, live, swivels[i, k], elbows[i], q[i, k], exists[i, k],
                           valid[i, k])  # fmt: skip
    return q, exists, valid


@_jit
def one_pose(
    jt: np.ndarray, lim: np.ndarray, ws: tuple, live: bool, swivels: np.ndarray,
    elbows: np.ndarray,
) -> tuple:  # fmt: skip
    """The 8 branches of the pose loaded in ``ws`` at ``swivels`` (M,)."""
    m = swivels.size
    q = np.empty((m, 8, 7))
    exists = np.empty((m, 8), dtype=np.bool_)
    valid = np.empty((m, 8), dtype=np.bool_)
    for k in range(m):
        _branches_into(jt, lim, ws, live, swivels[k], elbows, q[k], exists[k], valid[k])
    return q, exists, valid


SEAM = 1e-10
""":data:`arm_ik.trajectory.candidates.SEAM`."""


@_jit_inline
def _at_seam(lim: np.ndarray, x: np.ndarray) -> bool:
    """Whether an angle of ``x`` (7,) lies at its joint's seam: within ``SEAM`` of ±π."""
    for j in range(7):
        if abs(x[j]) > math.pi - SEAM and lim[j, L_COVERS] != 0.0:
            return True
    return False


@_jit
def any_at_seam(q: np.ndarray, seams: np.ndarray) -> bool:
    """Whether an angle of ``q`` (N, 7) lies at its joint's seam (``seams`` (7,)); NaN is not."""
    for i in range(q.shape[0]):
        for j in range(7):
            if seams[j] and abs(q[i, j]) > math.pi - SEAM:
                return True
    return False


@_jit_inline
def _match_seams(lim: np.ndarray, x: np.ndarray, ref: np.ndarray) -> None:
    """:func:`arm_ik.trajectory.candidates.match_seams` of ``x`` (7,) on ``ref`` (7,), in place."""
    for j in range(7):
        if abs(x[j]) > math.pi - SEAM and lim[j, L_COVERS] != 0.0 and abs(x[j] - ref[j]) > math.pi:
            x[j] -= 2.0 * math.pi if x[j] > 0 else -2.0 * math.pi


@_jit
def _seam_samples(
    lim: np.ndarray, sample_q: np.ndarray, in_window: np.ndarray, near: np.ndarray,
    q: np.ndarray, cost: np.ndarray, w: np.ndarray, weighted: bool, threshold: float,
    steep: float, penalty: float, out_q: np.ndarray, out_cost: np.ndarray,
    out_back: np.ndarray, first: int,
) -> None:  # fmt: skip
    """The samples at a seam costed again with their angles there on each state's side.

    Their candidates are ``out_*[first + c]``, written as the sample loop of :func:`successors`
    wrote them; each is replaced by its cheapest predecessor's, its ``q`` on that side.
    """
    matched = np.empty(7)
    for c in range(sample_q.shape[0]):
        if not _at_seam(lim, sample_q[c]):
            continue
        best, arg = np.inf, 0
        for s in range(q.shape[0]):
            if in_window[c] and not near[s]:
                total = np.inf
            else:
                matched[:] = sample_q[c]
                _match_seams(lim, matched, q[s])
                total = cost[s] + step_cost(matched, q[s], w, weighted, threshold, steep, penalty)
            if total < best or s == 0:
                best, arg = total, s
        out_q[first + c] = sample_q[c]
        _match_seams(lim, out_q[first + c], q[arg])
        out_cost[first + c], out_back[first + c] = best, arg


@_jit
def step_cost(
    a: np.ndarray, b: np.ndarray, w: np.ndarray, weighted: bool, threshold: float,
    steep: float, penalty: float,
) -> float:  # fmt: skip
    """The search's cost [rad²] of the step ``a − b`` (7,) (``search.StepCost``).

    ``penalty`` is added per ``threshold`` of L∞ step beyond the threshold.
    """
    linf = 0.0
    total = 0.0
    for j in range(7):
        d = a[j] - b[j]
        if abs(d) > linf:
            linf = abs(d)
        total += w[j] * (d * d)
    base = total if weighted else linf * linf
    base = base + math.pow(linf / steep, 4.0) * (steep * steep)
    return base + penalty * ((linf - threshold) / threshold) if linf > threshold else base


@_jit
def _wrapped_move(
    here: np.ndarray, ahead: np.ndarray, exists: np.ndarray, target: np.ndarray,
    fd_step: float, max_turn: float,
) -> float:  # fmt: skip
    """The Gauss–Newton move [rad] towards ``target`` (7,) on the residual wrapped into [−π, π).

    Of the branches ``here`` (8, 7) (``ahead``: at the swivel plus ``fd_step``), the one nearest
    the target with angles compared modulo 2π; NaN unless it differs from the target by more
    than π in a joint. The target then lies across that joint's wrap at ±π, where the move on
    the plain residual (which holds the 2π) is meaningless; this one heads for the swivel at
    which the joint stays on the target's side.
    """
    near, near_size, across = -1, math.inf, False
    for b in range(8):
        if not exists[b]:
            continue
        size = 0.0
        wraps = False
        for j in range(7):
            r = here[b, j] - target[j]
            size += wrap_pi(r) ** 2
            wraps = wraps or abs(r) > math.pi
        if size < near_size:
            near, near_size, across = b, size, wraps
    if not across:
        return math.nan
    gg = 0.0
    gr = 0.0
    for j in range(7):
        g = (ahead[near, j] - here[near, j]) / fd_step
        gg += g * g
        gr += g * wrap_pi(here[near, j] - target[j])
    if not gg > 0:
        return math.nan
    return min(max(-gr / gg, -max_turn), max_turn)


@_jit
def _newton(
    jt: np.ndarray, lim: np.ndarray, ws: tuple, live: bool, elbows: np.ndarray,
    phi: np.ndarray, target: np.ndarray, k_best: int, fd_step: np.ndarray, max_turn: float,
    wrapped: bool,
) -> tuple:  # fmt: skip
    """The 8 branches at swivels ``phi`` (M,) and Gauss–Newton moves towards ``target`` (M, 7).

    ``fd_step`` (M,) is each swivel's forward-difference step. Returns ``(q (M, 8, 7),
    valid (M, 8), moved (P,), row (P,))``: for each swivel, the moves of its ``k_best``
    branches of least predicted joint change and, with ``wrapped``, the move across a joint's
    ±π wrap where there is one (:func:`_wrapped_move`).
    """
    m = phi.size
    sw = np.empty(2 * m)
    for i in range(m):
        sw[i] = phi[i]
        sw[m + i] = phi[i] + fd_step[i]
    q, exists, valid = one_pose(jt, lim, ws, live, sw, elbows)
    moved = np.empty(m * (k_best + 1 if wrapped else k_best))
    row = np.empty(moved.size, dtype=np.int64)
    left = np.empty(8)
    delta = np.empty(8)
    g = np.empty(7)
    r = np.empty(7)
    p = 0
    for i in range(m):
        for b in range(8):
            gg = 0.0
            gr = 0.0
            for j in range(7):
                g[j] = (q[m + i, b, j] - q[i, b, j]) / fd_step[i]
                r[j] = q[i, b, j] - target[i, j]
                gg += g[j] * g[j]
                gr += g[j] * r[j]
            d = -gr / max(gg, 1e-300) if gg > 0 else 0.0
            d = min(max(d, -max_turn), max_turn)
            delta[b] = d
            s = 0.0
            for j in range(7):
                e = r[j] + g[j] * d
                s += e * e
            left[b] = s if exists[i, b] else np.inf
        order = np.argsort(left, kind="mergesort")
        for kk in range(k_best):
            b = order[kk]
            if np.isfinite(left[b]):
                moved[p] = phi[i] + delta[b]
                row[p] = i
                p += 1
        if wrapped:
            d = _wrapped_move(q[i], q[m + i], exists[i], target[i], fd_step[i], max_turn)
            if d == d:  # not NaN
                moved[p] = phi[i] + d
                row[p] = i
                p += 1
    return q[:m], valid[:m], moved[:p], row[:p]


@_jit
def successors(
    jt: np.ndarray, lim: np.ndarray, prep: tuple, t: int, elbows: np.ndarray,
    phi: np.ndarray, q: np.ndarray, cost: np.ndarray,
    sample_phi: np.ndarray, sample_q: np.ndarray, sample_branch: np.ndarray,
    in_window: np.ndarray, near: np.ndarray,
    w: np.ndarray, weighted: bool, threshold: float, steep: float, penalty: float,
    fd_step: np.ndarray, max_turn: float, spread: np.ndarray, continued: int,
) -> tuple:  # fmt: skip
    """Every candidate state of frame ``t`` from the states ``(phi, q, cost)`` of frame ``t − 1``.

    Continuations (held swivels; one Gauss–Newton move for the ``continued`` best branches and
    one across a joint's ±π wrap where the nearest branch lies across one; a second move from
    each, spread by its state's offsets ``spread`` (S, K)), then the frame's samples ``(sample_phi,
    sample_q, sample_branch)``, each from the state that makes it cheapest (window samples,
    ``in_window``, only from states ``near`` an alignment). ``fd_step`` (S,) is each state's
    forward-difference step (its moves' too).

    Returns:
        ``(phi, branch, q, cost, back, from_window, swivels)``: the candidates (``phi`` not
        wrapped, ``cost`` without the objective) and how many swivels were evaluated (each at
        the elbow signs ``elbows`` allows).
    """
    s_count = phi.size
    ws = workspace()
    live = _load(ws, prep, t)
    held_q, held_valid, moved, row = _newton(jt, lim, ws, live, elbows, phi, q, continued,
                                             fd_step, max_turn, True)  # fmt: skip
    target = np.empty((moved.size, 7))
    fd_moved = np.empty(moved.size)
    for p in range(moved.size):
        target[p] = q[row[p]]
        fd_moved[p] = fd_step[row[p]]
    moved_q, moved_valid, moved2, row2 = _newton(jt, lim, ws, live, elbows, moved, target, 1,
                                                 fd_moved, max_turn, False)  # fmt: skip
    n2 = moved2.size
    n_spread = 1 + spread.shape[1]
    last_phi = np.empty(n2 * n_spread)
    for s in range(n_spread):
        for p in range(n2):
            off = 0.0 if s == 0 else spread[row[row2[p]], s - 1]
            last_phi[s * n2 + p] = moved2[p] + off
    last_q, _, last_valid = one_pose(jt, lim, ws, live, last_phi, elbows)

    size = 8 * (s_count + moved.size + last_phi.size) + sample_phi.size
    out_phi = np.empty(size)
    out_b = np.empty(size, dtype=np.int64)
    out_q = np.empty((size, 7))
    out_cost = np.empty(size)
    out_back = np.empty(size, dtype=np.int64)
    out_window = np.zeros(size, dtype=np.bool_)
    n = 0
    # An angle at its seam (a joint held at ±π) is written on its predecessor's side.
    seam_samples = False
    for c in range(sample_phi.size):
        seam_samples = seam_samples or _at_seam(lim, sample_q[c])
    for part in range(3):
        count = s_count if part == 0 else (moved.size if part == 1 else last_phi.size)
        for i in range(count):
            for b in range(8):
                if part == 0:
                    ok, ph, pred = held_valid[i, b], phi[i], i
                elif part == 1:
                    ok, ph, pred = moved_valid[i, b], moved[i], row[i]
                else:
                    ok, ph, pred = last_valid[i, b], last_phi[i], row[row2[i % n2]]
                if not ok:
                    continue
                for j in range(7):
                    if part == 0:
                        out_q[n, j] = held_q[i, b, j]
                    elif part == 1:
                        out_q[n, j] = moved_q[i, b, j]
                    else:
                        out_q[n, j] = last_q[i, b, j]
                out_phi[n], out_b[n], out_back[n] = ph, b, pred
                _match_seams(lim, out_q[n], q[pred])
                out_cost[n] = cost[pred] + step_cost(out_q[n], q[pred], w, weighted, threshold,
                                                     steep, penalty)  # fmt: skip
                n += 1
    for c in range(sample_phi.size):
        best, arg = np.inf, 0
        for s in range(s_count):
            if in_window[c] and not near[s]:
                total = np.inf
            else:
                total = cost[s] + step_cost(sample_q[c], q[s], w, weighted, threshold, steep,
                                            penalty)  # fmt: skip
            if total < best or s == 0:
                best, arg = total, s
        out_phi[n], out_b[n], out_back[n], out_cost[n] = sample_phi[c], sample_branch[c], arg, best
        out_q[n] = sample_q[c]
        out_window[n] = in_window[c]
        n += 1
    if seam_samples:  # samples at a seam: costed, and written, on each state's side of it
        _seam_samples(lim, sample_q, in_window, near, q, cost, w, weighted, threshold, steep,
                      penalty, out_q, out_cost, out_back, n - sample_phi.size)  # fmt: skip
    swivels = 2 * (s_count + moved.size) + last_phi.size
    return (out_phi[:n], out_b[:n], out_q[:n], out_cost[:n], out_back[:n], out_window[:n],
            swivels)  # fmt: skip


@_jit
def _pruned(
    idx: np.ndarray, phi: np.ndarray, branch: np.ndarray, q: np.ndarray, cost: np.ndarray,
    keep: int, bin_width: float, n_bins: int, sheet_width: float, n_sheets: int,
) -> np.ndarray:  # fmt: skip
    """Of the candidates ``idx``, the cheapest per bin, at most ``keep`` of them, cheapest first."""
    m = idx.size
    key = np.empty(m, dtype=np.int64)
    sub_cost = np.empty(m)
    two_pi = 2.0 * math.pi
    for i in range(m):
        c = idx[i]
        cell = math.floor((phi[c] + math.pi) / bin_width) % n_bins
        s0 = min(max(math.floor((q[c, 0] + two_pi) / sheet_width), 0), n_sheets - 1)
        s1 = min(max(math.floor((q[c, 4] + two_pi) / sheet_width), 0), n_sheets - 1)
        key[i] = ((branch[c] * n_bins + cell) * n_sheets + s0) * n_sheets + s1
        sub_cost[i] = cost[c]
    # Per key, the cheapest candidate, the first of equal ones (numpy's lexsort((cost, key))
    # order; the sort need not be stable, the ties are broken here).
    order = np.argsort(key)
    firsts = np.empty(m, dtype=np.int64)
    f = 0
    for i in range(m):
        o = order[i]
        if i == 0 or key[o] != key[firsts[f - 1]]:
            firsts[f] = o
            f += 1
        else:
            best = firsts[f - 1]
            if sub_cost[o] < sub_cost[best] or (sub_cost[o] == sub_cost[best] and o < best):
                firsts[f - 1] = o
    firsts = firsts[:f]
    ranked = firsts[np.argsort(sub_cost[firsts], kind="mergesort")][:keep]
    return idx[ranked]


@_jit
def prune(
    phi: np.ndarray, branch: np.ndarray, q: np.ndarray, cost: np.ndarray,
    from_window: np.ndarray, max_states: int, window_states: int, bin_width: float,
    n_bins: int, sheet_width: float, n_sheets: int,
) -> np.ndarray:  # fmt: skip
    """The states kept of candidates (``phi`` wrapped): indices, in the order they are kept.

    The cheapest ``max_states`` bins of the candidates not from window samples, then the
    cheapest ``window_states`` bins of those from window samples at a finite cost.
    """
    plain = np.flatnonzero(~from_window)
    reached = np.flatnonzero(from_window & np.isfinite(cost))
    kept = _pruned(plain, phi, branch, q, cost, max_states, bin_width, n_bins, sheet_width,
                   n_sheets)  # fmt: skip
    if reached.size == 0:
        return kept
    extra = _pruned(reached, phi, branch, q, cost, window_states, bin_width, n_bins,
                    sheet_width, n_sheets)  # fmt: skip
    return np.concatenate((kept, extra))
