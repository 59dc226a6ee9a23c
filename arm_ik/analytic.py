"""Exact closed-form IK of any S-R-S arm: every branch for a swivel angle, and the feasible swivels.

For a target, the wrist centre fixes the elbow angle up to its sign (``q_4 = γ_4 ± δ``); the
swivel ``φ`` (see :mod:`arm_ik.swivel` for its zero) fixes the shoulder rotation ``R_s(φ)`` and
hence the wrist rotation ``R_w(φ)``; each spherical joint ``Rot(a, t1) Rot(b, t2) Rot(c, t3)``
then has two solutions (``t2 = g ± δ``). Branch index ``4·e + 2·s + w`` with bits
``e`` (elbow ``+δ``/``−δ``), ``s`` (shoulder), ``w`` (wrist), so 8 branches per swivel.
Everything is vectorised over targets and swivel angles; per-arm constants come from
:func:`arm_ik.srs.srs_geometry` (cached on the arm).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.exceptions import InvalidInputError
from arm_ik.model import LIMIT_TOLERANCE, Arm
from arm_ik.pose import as_poses
from arm_ik.solve import RawSolution, register_solver
from arm_ik.srs import EulerAxes, SRSGeometry, srs_geometry
from arm_ik.swivel import (
    REACH_TOLERANCE,
    TWO_PI,
    SwivelFrames,
    SwivelSet,
    _cross,
    _dot,
    breakpoints,
    local_frame,
    nearest_feasible,
    select_elbows,
    swivel_frames,
    widest_centers,
    world_frame,
    wrap,
)

EXIST_TOLERANCE = 1e-12
"""Slack (dimensionless, on ``cos``) before a spherical-joint branch stops existing."""
CHUNK = 1024
"""Targets processed at once by the feasible-swivel search (bounds memory use)."""
N_BRANCHES = 8
STATUS_TOO_FAR = "too_far"
STATUS_TOO_CLOSE = "too_close"
STATUS_WRIST_RANGE = "wrist_range"
STATUS_NO_SWIVEL = "no_feasible_swivel"


@dataclass(frozen=True)
class BranchSolutions:
    """All 8 closed-form branches of N targets at given swivel angles.

    Attributes:
        q: joint angles [rad], shape (N, 8, 7), always finite; each angle is the representative
            in ``[lower − tol, lower − tol + 2π)`` (``tol`` = ``LIMIT_TOLERANCE``; a full-circle
            joint keeps its atan2 value in ``[−π, π]``). Where a branch does not exist, the
            closest configuration (clipped arccos) is returned.
        exists: the branch exists (target reachable and both spherical joints can realise their
            rotations), ignoring joint limits, shape (N, 8). Every existing branch reproduces
            the target to rounding.
        valid: the branch exists **and** is within the joint limits (± ``LIMIT_TOLERANCE``),
            shape (N, 8).
        swivel: the (wrapped) swivel angles used [rad], shape (N,).
    """

    q: NDArray[np.float64]
    exists: NDArray[np.bool_]
    valid: NDArray[np.bool_]
    swivel: NDArray[np.float64]


_SIGN = np.array([1.0, -1.0])


def _euler(ax: EulerAxes, rc: NDArray[np.float64], rn: NDArray[np.float64]) -> tuple:
    """Both solutions ``(t1, t2, t3)`` (each (…, 2)) and existence (…) of ``R = Rot·Rot·Rot``.

    Args:
        ax: the joint's axes.
        rc: ``R c``, component-first, shape (3, …).
        rn: ``R n``, component-first, shape (3, …).
    """
    a0, a1, a2 = (float(x) for x in ax.a)
    acol = ax.a.reshape((3,) + (1,) * (rc.ndim - 1))
    d = acol - rc
    h_plus = 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - ax.m_plus)
    d = acol + rc
    h_minus = 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - ax.m_minus)
    exists = (h_plus >= -EXIST_TOLERANCE) & (h_minus >= -EXIST_TOLERANCE)
    hp, hm = np.maximum(h_plus, 0.0), np.maximum(h_minus, 0.0)
    y, x = 2.0 * np.sqrt(hp * hm), hm - hp
    total = np.maximum(hp + hm, 1e-300)  # = 2ρ: cos δ = x / total, sin δ = y / total
    t2 = ax.g + np.arctan2(y, x)[..., None] * _SIGN
    cd, sd = (x / total)[..., None], (y / total)[..., None] * _SIGN
    cg, sg = math.cos(ax.g), math.sin(ax.g)
    ct, st = cg * cd - sg * sd, sg * cd + cg * sd
    # t1 maps a × v2 onto a × Rc (both ⊥ a): exact even when both are tiny (aligned axes).
    p = [ax.cross_v2[0, j] + ct * ax.cross_v2[1, j] + st * ax.cross_v2[2, j] for j in range(3)]
    q0, q1, q2 = a1 * rc[2] - a2 * rc[1], a2 * rc[0] - a0 * rc[2], a0 * rc[1] - a1 * rc[0]
    u0, u1, u2 = q1 * a2 - q2 * a1, q2 * a0 - q0 * a2, q0 * a1 - q1 * a0
    num = p[0] * u0[..., None] + p[1] * u1[..., None] + p[2] * u2[..., None]
    den = p[0] * q0[..., None] + p[1] * q1[..., None] + p[2] * q2[..., None]
    norm = np.hypot(num, den)
    tiny = norm < 1e-30
    t1 = np.arctan2(num, den)
    if tiny.any():  # exactly aligned axes: only t1 + t3 matters, t1 takes its default
        t1 = np.where(tiny, ax.default_first, t1)
        num = np.where(tiny, math.sin(ax.default_first), num)
        den = np.where(tiny, math.cos(ax.default_first), den)
        norm = np.where(tiny, 1.0, norm)
    c1, s1 = den / norm, num / norm
    # t3 from the residual Rot(b, −t2) Rot(a, −t1) R n, so R is reproduced whatever t1 is.
    arn = a0 * rn[0] + a1 * rn[1] + a2 * rn[2]
    cross = (a1 * rn[2] - a2 * rn[1], a2 * rn[0] - a0 * rn[2], a0 * rn[1] - a1 * rn[0])
    y_n = 0.0
    y_cn = 0.0
    for j, aj in enumerate((a0, a1, a2)):
        z = (arn * aj)[..., None] + c1 * (rn[j] - arn * aj)[..., None] - s1 * cross[j][..., None]
        ns, cs = ax.n_split[:, j], ax.cn_split[:, j]
        y_n = y_n + (ns[0] + ct * ns[1] + st * ns[2]) * z
        y_cn = y_cn + (cs[0] + ct * cs[1] + st * cs[2]) * z
    t3 = np.arctan2(y_cn, y_n)
    return t1, t2, t3, exists


def _wrap_joint(geom: SRSGeometry, t: NDArray[np.float64], j: int, atan2: bool) -> Any:
    """Representative of ``t`` in ``[lower − tol, lower − tol + 2π)`` (atan2 output kept)."""
    low = geom.lower[j] - LIMIT_TOLERANCE
    if atan2 and low <= -math.pi and low + TWO_PI >= math.pi:
        return t
    return t - TWO_PI * np.floor((t - low) * (1.0 / TWO_PI))


@dataclass(frozen=True)
class _Angles:
    """Branch angles before assembly: spherical joints (N, M, 2e, 2), elbow (N, 2e)."""

    shoulder: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    wrist: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    q4: NDArray[np.float64]
    exists: NDArray[np.bool_]  # (N, M, 2e): elbow, shoulder and wrist all exist


def _angles(geom: SRSGeometry, fr: SwivelFrames, phi: NDArray[np.float64]) -> _Angles:
    """Wrapped joint angles of every branch at swivel angles ``phi`` (N, M)."""
    sh, wr = geom.shoulder, geom.wrist
    c, s = np.cos(phi)[:, :, None], np.sin(phi)[:, :, None]
    wh, rp, k = (x.T[:, :, None, None] for x in (fr.w_hat, fr.r_perp, fr.k))

    def shoulder_vec(v: NDArray[np.float64]) -> NDArray[np.float64]:
        lv = fr.frame_local[..., 0, :] * v[0] + fr.frame_local[..., 1, :] * v[1]
        lv = lv + fr.frame_local[..., 2, :] * v[2]  # F_locᵀ v, (N, 2e, 3)
        l0, l1, l2 = lv[:, None, :, 0], lv[:, None, :, 1], lv[:, None, :, 2]
        return np.asarray(wh * l0 + rp * (l1 * c - l2 * s) + k * (l1 * s + l2 * c))

    gmap = np.moveaxis(fr.wrist_map, 2, 0)[:, :, None]  # (3, N, 1, 2e, 3)

    def wrist_vec(v: NDArray[np.float64]) -> NDArray[np.float64]:
        t = fr.rotation @ (geom.rotation_tip_home.T @ v)
        al = [_dot(t, x)[:, None, None] for x in (fr.w_hat, fr.r_perp, fr.k)]
        v1, v2 = c * al[1] + s * al[2], c * al[2] - s * al[1]
        return np.asarray(gmap[..., 0] * al[0] + gmap[..., 1] * v1 + gmap[..., 2] * v2)

    t1, t2, t3, ex_s = _euler(sh, shoulder_vec(sh.c), shoulder_vec(sh.n))
    t5, t6, t7, ex_w = _euler(wr, wrist_vec(wr.c), wrist_vec(wr.n))
    shoulder = tuple(_wrap_joint(geom, t, j, j != 1) for j, t in enumerate((t1, t2, t3)))
    wrist = tuple(_wrap_joint(geom, t, 4 + j, j != 1) for j, t in enumerate((t5, t6, t7)))
    q4 = _wrap_joint(geom, fr.q4, 3, False)
    return _Angles(shoulder, wrist, q4, fr.elbow_exists[:, None, :] & ex_s & ex_w)


def _per_joint(geom: SRSGeometry, ang: _Angles, fn: Any) -> tuple:
    """Sum of ``fn(angle, joint)`` over the bounded joints, per part (shoulder, elbow, wrist)."""
    parts = []
    for group, offset in ((ang.shoulder, 0), (ang.wrist, 4)):
        total: Any = 0.0
        for j, t in enumerate(group):
            if geom.bounded[offset + j]:
                total = total + fn(t, offset + j)
        parts.append(total)
    elbow = fn(ang.q4, 3) if geom.bounded[3] else 0.0
    return parts[0], elbow, parts[1]


def _valid(geom: SRSGeometry, ang: _Angles) -> NDArray[np.bool_]:
    """Exists and within limits, shape (N, M, 8)."""
    over = _per_joint(geom, ang, lambda t, j: t > geom.upper[j] + LIMIT_TOLERANCE)
    ok_s, ok_e, ok_w = (~np.asarray(x, dtype=bool) for x in over)
    n, m, e = ang.exists.shape
    ok = ang.exists[..., None, None] & np.broadcast_to(ok_s, (n, m, e, 2))[..., None]
    ok = ok & np.broadcast_to(ok_w, (n, m, e, 2))[..., None, :]
    ok = ok & np.broadcast_to(ok_e, (n, e))[:, None, :, None, None]
    return ok.reshape(n, m, 4 * e)


def _violation(geom: SRSGeometry, ang: _Angles) -> NDArray[np.float64]:
    """Total joint-limit violation [rad] plus 10 where the branch does not exist, (N, M, 8)."""

    def over(t: NDArray[np.float64], j: int) -> Any:
        return np.maximum(np.minimum(t - geom.upper[j], geom.lower[j] + TWO_PI - t), 0.0)

    v_s, v_e, v_w = _per_joint(geom, ang, over)
    n, m, e = ang.exists.shape
    total = 10.0 * ~ang.exists[..., None, None] + np.broadcast_to(v_s, (n, m, e, 2))[..., None]
    total = total + np.broadcast_to(v_w, (n, m, e, 2))[..., None, :]
    total = total + np.broadcast_to(v_e, (n, e))[:, None, :, None, None]
    return total.reshape(n, m, 4 * e)


def _assemble(ang: _Angles) -> NDArray[np.float64]:
    """Joint angles of the 8 branches, shape (N, M, 8, 7)."""
    n, m, e = ang.exists.shape
    q = np.empty((n, m, e, 2, 2, 7))
    for j, t in enumerate(ang.shoulder):
        q[..., j] = t[..., None]
    q[..., 3] = ang.q4[:, None, :, None, None]
    for j, t in enumerate(ang.wrist):
        q[..., 4 + j] = t[..., None, :]
    return q.reshape(n, m, 4 * e, 7)


def _evaluate(geom: SRSGeometry, fr: SwivelFrames, phi: NDArray[np.float64]) -> tuple:
    """``(q (N, M, 4E, 7), exists, valid (N, M, 4E))`` at swivel angles ``phi`` (N, M).

    ``E`` is the number of elbow branches in ``fr`` (2 unless restricted by ``select_elbows``).
    """
    ang = _angles(geom, fr, phi)
    n, m, e = ang.exists.shape
    exists = np.broadcast_to(ang.exists[..., None, None], (n, m, e, 2, 2)).reshape(n, m, -1)
    return _assemble(ang), exists, _valid(geom, ang)


def _swivel_arg(swivel: ArrayLike, n: int) -> NDArray[np.float64]:
    arr = np.asarray(swivel, dtype=np.float64)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != n):
        raise InvalidInputError("swivel", f"a scalar or shape ({n},) [rad]", f"shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError("swivel", "finite swivel angles [rad]", "NaN or inf")
    return wrap(np.broadcast_to(arr, (n,)))


def all_solutions(arm: Arm, targets: ArrayLike, swivel: ArrayLike) -> BranchSolutions:
    """Every closed-form branch of each target at the given swivel angle.

    Args:
        arm: an S-R-S arm.
        targets: ``transform_tip_to_root`` poses, shape (4, 4) or (N, 4, 4).
        swivel: swivel angle(s) [rad], scalar or shape (N,); wrapped into ``[−π, π]``.

    Returns:
        The :class:`BranchSolutions`, always with a leading N axis (N = 1 for one pose).

    Raises:
        InvalidInputError, InvalidPoseError: bad targets or swivel.
        NotSRSError: the arm is not S-R-S.
    """
    poses, _ = as_poses(targets)
    n = poses.shape[0]
    phi = _swivel_arg(swivel, n)
    geom = srs_geometry(arm)
    q = np.empty((n, N_BRANCHES, 7))
    exists = np.empty((n, N_BRANCHES), dtype=bool)
    valid = np.empty((n, N_BRANCHES), dtype=bool)
    step = 4096
    for i in range(0, n, step):
        sl = slice(i, i + step)
        qi, ei, vi = _evaluate(geom, swivel_frames(geom, poses[sl]), phi[sl, None])
        q[sl], exists[sl], valid[sl] = qi[:, 0], ei[:, 0], vi[:, 0]
    for arr in (q, exists, valid, phi):
        arr.setflags(write=False)
    return BranchSolutions(q=q, exists=exists, valid=valid, swivel=phi)


def _rotate(axis: NDArray[np.float64], t: NDArray[np.float64], v: NDArray[np.float64]) -> Any:
    c, s = np.cos(t)[:, None], np.sin(t)[:, None]
    return c * v + s * _cross(axis, v) + (1 - c) * _dot(v, axis)[:, None] * axis


def swivel_of(arm: Arm, q: ArrayLike) -> float | NDArray[np.float64]:
    """Swivel angle [rad] in ``[−π, π]`` of configurations (zero: see :mod:`arm_ik.swivel`).

    Args:
        arm: an S-R-S arm.
        q: joint angles [rad], shape (7,) or (N, 7).

    Returns:
        A float for one configuration, else shape (N,).
    """
    arr, single = arm.check_q(q)
    geom = srs_geometry(arm)
    floc = local_frame(geom, arr[:, 3])
    base, perp, cross = geom.elbow_split
    x4 = base + np.cos(arr[:, 3:4]) * perp + np.sin(arr[:, 3:4]) * cross
    e = floc[..., 1]
    for j in (2, 1, 0):
        x4 = _rotate(geom.axes[j], arr[:, j], x4)
        e = _rotate(geom.axes[j], arr[:, j], e)
    _, r_perp, k = world_frame(geom, x4)
    phi = np.arctan2(_dot(k, e), _dot(r_perp, e))
    return float(phi[0]) if single else phi


@dataclass(frozen=True)
class _Search:
    """Result of the feasible-swivel search for a chunk of targets."""

    breaks: NDArray[np.float64]  # (N, K) sorted breakpoints, NaN-padded
    flags: NDArray[np.bool_]  # (N, K − 1) some branch valid in the gap
    exists_any: NDArray[np.bool_]  # (N,) some branch exists somewhere (limits ignored)
    angles: _Angles  # branch angles at the gap midpoints
    frames: SwivelFrames  # the frames restricted to the searched elbow branches
    elbow: NDArray[np.int64]  # (N, E) original elbow index of each searched branch


def _feasibility(geom: SRSGeometry, fr: SwivelFrames) -> _Search:
    """Breakpoints and the feasibility of every gap between them.

    Only the elbow branches within the elbow limits are searched (both if some target of the
    chunk needs both).
    """
    sub, elbow = select_elbows(geom, fr)
    br = breakpoints(geom, sub)
    mids = 0.5 * (br[:, :-1] + br[:, 1:])
    real = ~np.isnan(mids)
    ang = _angles(geom, sub, np.where(real, mids, 0.0))
    flags = _valid(geom, ang).any(axis=-1) & real
    exists_any = np.asarray((ang.exists.any(axis=-1) & real).any(axis=-1))
    return _Search(br, flags, exists_any, ang, sub, elbow)


def feasible_swivels(arm: Arm, targets: ArrayLike) -> list[SwivelSet]:
    """:func:`feasible_swivel` of N targets (4, 4)/(N, 4, 4), one :class:`SwivelSet` each."""
    poses, _ = as_poses(targets)
    geom = srs_geometry(arm)
    out: list[SwivelSet] = []
    for i in range(0, poses.shape[0], CHUNK):
        found = _feasibility(geom, swivel_frames(geom, poses[i : i + CHUNK]))
        out.extend(
            SwivelSet.from_gaps(b, f) for b, f in zip(found.breaks, found.flags, strict=True)
        )
    return out


def feasible_swivel(arm: Arm, target: ArrayLike) -> SwivelSet:
    """Swivel angles [rad] at which some branch reaches ``target`` within the joint limits.

    Computed analytically: every limit crossing and branch boundary is a root of
    ``k + C cos φ + S sin φ = 0`` (closed form), and each gap between roots is decided by one
    evaluation of all 8 branches, so no interval is missed and the ends are exact to rounding.

    Args:
        arm: an S-R-S arm.
        target: one pose, shape (4, 4).

    Returns:
        The union of closed intervals (merged, sorted, within ``[−π, π]``).
    """
    poses, _ = as_poses(target, "target")
    if poses.shape[0] != 1:
        raise InvalidInputError("target", "one pose of shape (4, 4)", f"shape {poses.shape}")
    return feasible_swivels(arm, poses)[0]


def _margin(geom: SRSGeometry, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Smallest distance [rad] to a joint limit over the bounded joints, shape q.shape[:-1]."""
    gap = np.minimum(q - geom.lower, geom.upper - q)
    return np.asarray(np.where(geom.bounded, gap, np.inf).min(axis=-1))


def _pick(
    geom: SRSGeometry, fr: SwivelFrames, phi: NDArray[np.float64], seed: NDArray[np.float64] | None
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.int64]]:
    """Evaluate at ``phi`` (n,), choose a branch per target: ``(q (n, 4E, 7), any valid, b)``."""
    q, _, valid = _evaluate(geom, fr, phi[:, None])
    q, valid = q[:, 0], valid[:, 0]
    if seed is None:
        key = _margin(geom, q)
    else:
        key = -np.abs(wrap(q - seed[:, None, :])).sum(axis=-1)
    branch = np.argmax(np.where(valid, key, -np.inf), axis=1)
    return q, valid.any(axis=1), branch


def _solve_chunk(
    geom: SRSGeometry, arm: Arm, poses: NDArray[np.float64], seed: NDArray[np.float64] | None
) -> tuple:
    fr = swivel_frames(geom, poses)
    found = _feasibility(geom, fr)
    br, flags = found.breaks, found.flags
    n = poses.shape[0]
    rows = np.arange(n)
    mids = np.nan_to_num(0.5 * (br[:, :-1] + br[:, 1:]))
    if seed is None:
        phi, _ = widest_centers(br, flags)
    else:
        phi, _ = nearest_feasible(br, flags, np.asarray(swivel_of(arm, seed)))
    feasible = flags.any(axis=1)
    worst = np.zeros(n, dtype=np.int64)
    if not feasible.all():
        # Unsolvable targets: the gap and branch closest to feasible (finite, never NaN).
        score = _violation(geom, found.angles)
        score = np.where(np.isnan(br[:, 1:])[..., None], np.inf, score)
        gap, worst = np.divmod(score.reshape(n, -1).argmin(axis=1), score.shape[-1])
        phi = np.where(feasible, phi, mids[rows, gap])
    q, ok, branch = _pick(geom, found.frames, phi, seed)
    retry = feasible & ~ok
    if retry.any():
        # The chosen swivel fell on a breakpoint within rounding: use the widest gap's middle.
        width = np.nan_to_num(np.diff(br, axis=1))
        best_gap = np.argmax(np.where(flags, width, -1.0), axis=1)
        phi[retry] = mids[rows, best_gap][retry]
        q2, _, b2 = _pick(geom, found.frames, phi, seed)
        q[retry], branch[retry] = q2[retry], b2[retry]
    branch = np.where(feasible, branch, worst)
    full = 4 * found.elbow[rows, branch // 4] + branch % 4  # index among all 8 branches
    status = np.full(n, "ok", dtype=object)
    status[~feasible] = STATUS_NO_SWIVEL
    status[~feasible & ~found.exists_any] = STATUS_WRIST_RANGE
    status[fr.distance < geom.reach_min - REACH_TOLERANCE] = STATUS_TOO_CLOSE
    status[fr.distance > geom.reach_max + REACH_TOLERANCE] = STATUS_TOO_FAR
    return q[rows, branch], status, wrap(phi), full


@register_solver(
    "analytic", "exact closed form for any S-R-S arm, joint limits via the swivel angle"
)
def solve_analytic(
    arm: Arm, targets: NDArray[np.float64], *, policy: str = "center", seed: ArrayLike | None = None
) -> RawSolution:
    """Closed-form IK choosing one limit-respecting solution per target.

    Args:
        arm: an S-R-S arm.
        targets: validated poses, shape (N, 4, 4).
        policy: ``"center"`` — middle of the widest feasible swivel interval, branch with the
            largest joint-limit margin; ``"seed"`` — the feasible swivel closest to the seed's
            own swivel, branch closest to the seed (wrapped joint distance).
        seed: configuration(s) [rad] for ``"seed"``, shape (7,) or (N, 7).

    Returns:
        The raw solution; ``details`` holds ``swivel`` (N,) [rad] and ``branch`` (N,).
        Failures carry ``"too_far"``, ``"too_close"``, ``"wrist_range"`` (no swivel at which
        both spherical joints can realise the orientation) or ``"no_feasible_swivel"``
        (joint limits), with a finite closest configuration.
    """
    start = time.perf_counter()
    n = targets.shape[0]
    if policy not in ("center", "seed"):
        raise InvalidInputError("policy", "'center' or 'seed'", repr(policy))
    seeds = None
    if policy == "seed":
        if seed is None:
            raise InvalidInputError("seed", "joint angles [rad] of shape (7,) or (N, 7)", "None")
        arr, _ = arm.check_q(seed, "seed")
        if arr.shape[0] not in (1, n):
            raise InvalidInputError("seed", f"shape (7,) or ({n}, 7)", f"shape {arr.shape}")
        seeds = np.broadcast_to(arr, (n, 7))
    geom = srs_geometry(arm)
    q = np.empty((n, 7))
    status = np.empty(n, dtype=object)
    phi = np.empty(n)
    branch = np.empty(n, dtype=np.int64)
    for i in range(0, n, CHUNK):
        sl = slice(i, i + CHUNK)
        sd = None if seeds is None else seeds[sl]
        q[sl], status[sl], phi[sl], branch[sl] = _solve_chunk(geom, arm, targets[sl], sd)
    per = (time.perf_counter() - start) / n
    return RawSolution(q=q, status=status.astype(str), solve_time=np.full(n, per),
                       iterations=np.zeros(n, dtype=np.int64),
                       details={"swivel": phi, "branch": branch})  # fmt: skip


@dataclass(frozen=True)
class SwivelProfile:
    """Data for a feasible-swivel plot of one target (drawn by :mod:`arm_ik.plots`).

    Attributes:
        swivel: swivel angles [rad] of the drawing grid, shape (M,).
        q: joint angles [rad] of the 8 branches along the grid, shape (M, 8, 7).
        exists: branch exists, shape (M, 8). valid: exists and within limits, shape (M, 8).
        feasible: the exact feasible set (not from the grid).
        lower, upper: joint limits [rad], shape (7,).
        elbow: elbow point [m] of both elbow branches along the grid, shape (M, 2, 3).
        shoulder: shoulder centre [m], shape (3,). wrist: the target's wrist centre [m], (3,).
    """

    swivel: NDArray[np.float64]
    q: NDArray[np.float64]
    exists: NDArray[np.bool_]
    valid: NDArray[np.bool_]
    feasible: SwivelSet
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    elbow: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    wrist: NDArray[np.float64]


def swivel_profile(arm: Arm, target: ArrayLike, num: int = 721) -> SwivelProfile:
    """Joint angles of every branch along the swivel circle, and the exact feasible set.

    Args:
        arm: an S-R-S arm.
        target: one pose, shape (4, 4).
        num: number of grid points from −π to π (for drawing only).
    """
    poses, _ = as_poses(target, "target")
    if poses.shape[0] != 1:
        raise InvalidInputError("target", "one pose of shape (4, 4)", f"shape {poses.shape}")
    geom = srs_geometry(arm)
    grid = np.linspace(-math.pi, math.pi, int(num))
    fr = swivel_frames(geom, poses)
    q, exists, valid = _evaluate(geom, fr, grid[None])
    rel = geom.elbow_point_home - geom.shoulder_center
    loc = np.einsum("eij,i->ej", fr.frame_local[0], rel)  # (2, 3) in F_loc coordinates
    c, s = np.cos(grid)[:, None], np.sin(grid)[:, None]
    wh, rp, k = fr.w_hat[0], fr.r_perp[0], fr.k[0]
    b1, b2 = loc[None, :, 1] * c - loc[None, :, 2] * s, loc[None, :, 1] * s + loc[None, :, 2] * c
    elbow = (geom.shoulder_center + loc[None, :, 0, None] * wh + b1[..., None] * rp
             + b2[..., None] * k)  # fmt: skip
    wrist = geom.shoulder_center + fr.distance[0] * wh
    return SwivelProfile(swivel=grid, q=q[0], exists=exists[0], valid=valid[0],
                         feasible=feasible_swivel(arm, poses[0]), lower=geom.lower,
                         upper=geom.upper, elbow=elbow, shoulder=geom.shoulder_center,
                         wrist=wrist)  # fmt: skip
