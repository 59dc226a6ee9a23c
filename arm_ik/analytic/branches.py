"""The 8 closed-form branches of an S-R-S arm at given swivel angles (the numerical kernel).

For a target, the wrist centre fixes the elbow angle up to its sign (``q_4 = γ_4 ± δ``); the
swivel ``φ`` (see :mod:`arm_ik.analytic.swivel` for its zero) fixes the shoulder rotation
``R_s(φ)`` and
hence the wrist rotation ``R_w(φ)``; each spherical joint ``Rot(a, t1) Rot(b, t2) Rot(c, t3)``
then has two solutions (``t2 = g ± δ``). Branch index ``4·e + 2·s + w`` with bits
``e`` (elbow ``+δ``/``−δ``), ``s`` (shoulder), ``w`` (wrist), so 8 branches per swivel.

Written for speed in plain numpy: every product is spelled out on component arrays (no
``einsum`` on tiny trailing axes), the dot products of ``R c`` and ``R n`` with the per-arm
constant vectors are one small matrix product, and each sine and cosine is computed once.
Everything is vectorised over targets (N), swivel angles (M) and elbow branches (E).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.analytic.euler import EulerSolution, deficit, euler_angles, margins
from arm_ik.analytic.geometry import SRSGeometry, srs_geometry
from arm_ik.analytic.limits import fit_split, within, wrap_joint
from arm_ik.analytic.swivel import SwivelFrames, swivel_frames
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import LIMIT_TOLERANCE, Arm
from arm_ik.numeric import TWO_PI, wrap
from arm_ik.pose import as_poses

STEP = 4096
"""Targets per pass of :func:`all_solutions` (keeps the temporaries in cache)."""
N_BRANCHES = 8


@dataclass(frozen=True)
class BranchSolutions:
    """All 8 closed-form branches of N targets at given swivel angles.

    Attributes:
        q: joint angles [rad], shape (N, 8, 7) (or (N, M, 8, 7) for M swivels per target),
            always finite; each angle is the representative in ``[lower − tol, lower − tol + 2π)``
            (``tol`` = :data:`~arm_ik.analytic.limits.POINT_TOLERANCE`; a full-circle joint keeps
            its atan2 value in ``[−π, π]``). Where a branch does not exist, the closest
            configuration (clipped arccos) is returned.
        exists: the branch exists (target reachable and both spherical joints can realise their
            rotations), ignoring joint limits, shape (N, 8). Every existing branch reproduces
            the target to rounding.
        valid: the branch exists **and** is within the joint limits (± ``LIMIT_TOLERANCE``),
            shape (N, 8) (or (N, M, 8)).
        swivel: the (wrapped) swivel angles used [rad], shape (N,) (or (N, M)).
    """

    q: NDArray[np.float64]
    exists: NDArray[np.bool_]
    valid: NDArray[np.bool_]
    swivel: NDArray[np.float64]


@dataclass(frozen=True)
class BranchAngles:
    """Wrapped angles of every branch: spherical joints (N, M, E, 2), elbow (N, E).

    ``exists`` (N, M, E): elbow, shoulder and wrist all exist; ``deficit`` (N, M, E): the
    summed angles [rad] by which the two spherical joints miss their target rotations
    (:func:`arm_ik.analytic.euler.deficit`; 0 where they exist).
    """

    shoulder: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    wrist: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    q4: NDArray[np.float64]
    exists: NDArray[np.bool_]
    deficit: NDArray[np.float64]


def _shoulder_vectors(
    geom: SRSGeometry, fr: SwivelFrames, phi: NDArray[np.float64], rows: Any = None
) -> tuple:
    """``R_s(φ) c, R_s(φ) n`` of the shoulder at swivels ``phi``, each (3, N, M, E).

    ``R_s(φ) v = F_w(φ) F_locᵀ v = l_0 ŵ + (c l_1 − s l_2) r⊥ + (s l_1 + c l_2) k`` with
    ``l = F_locᵀ v`` per target and elbow branch. With ``rows`` (P,), row ``p`` of ``phi``
    (P, M) belongs to target ``rows[p]`` (only the small per-target factors are gathered).
    """
    floc = fr.frame_local.transpose(2, 3, 0, 1)  # (3, 3, N, E) view: floc[j, i] = F[j, i]
    world = np.stack([fr.w_hat, fr.r_perp, fr.k])  # (3 columns, N, 3)
    ls = np.stack([
        [v[0] * floc[0, i] + v[1] * floc[1, i] + v[2] * floc[2, i] for i in range(3)]
        for v in (geom.shoulder.c, geom.shoulder.n)
    ])  # fmt: skip  # (2 vectors, 3, N, E)
    if rows is not None:
        world, ls = world[:, rows], ls[:, :, rows]
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]  # (N, M, 1)
    n, m = phi.shape
    out = []
    for lv in ls:
        l0, l1, l2 = lv[0][:, None], lv[1][:, None], lv[2][:, None]  # (N, 1, E)
        u, v = c * l1 - s * l2, s * l1 + c * l2
        vec = np.empty((3, n, m, lv.shape[-1]))
        for j in range(3):
            w0, w1, w2 = (world[i, :, j, None, None] for i in range(3))
            np.multiply(l0, w0, out=vec[j])
            vec[j] += u * w1
            vec[j] += v * w2
        out.append(vec)
    return tuple(out)


def _wrist_vectors(
    geom: SRSGeometry, fr: SwivelFrames, phi: NDArray[np.float64], rows: Any = None
) -> tuple:
    """``R_w(φ) c, R_w(φ) n`` of the wrist, each (3, N, M, E): ``G F_w(φ)ᵀ R_t M_Rᵀ v``.

    ``F_w(φ)ᵀ t = (ŵ·t, c r⊥·t + s k·t, c k·t − s r⊥·t)`` with ``t = R_t M_Rᵀ v`` per target;
    ``rows`` as in :func:`_shoulder_vectors`.
    """
    gmap = fr.wrist_map.transpose(3, 2, 0, 1)  # (3 columns, 3, N, E)
    dots = []
    for v in (geom.wrist.c, geom.wrist.n):
        t = fr.rotation @ (geom.rotation_tip_home.T @ v)  # (N, 3)
        dots.append([(x * t).sum(axis=1) for x in (fr.w_hat, fr.r_perp, fr.k)])
    tw = np.array(dots)  # (2 vectors, 3, N)
    if rows is not None:
        gmap, tw = gmap[:, :, rows], tw[:, :, rows]
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]  # (N, M, 1)
    n, m = phi.shape
    out = []
    for t0, t1, t2 in tw:
        a0 = t0[:, None, None]
        t1, t2 = t1[:, None, None], t2[:, None, None]
        a1, a2 = c * t1 + s * t2, c * t2 - s * t1  # (N, M, 1)
        vec = np.empty((3, n, m, gmap.shape[-1]))
        for j in range(3):
            np.multiply(gmap[0, j][:, None], a0, out=vec[j])
            vec[j] += gmap[1, j][:, None] * a1
            vec[j] += gmap[2, j][:, None] * a2
        out.append(vec)
    return tuple(out)


def joint_angles(
    geom: SRSGeometry, part: str, sol: EulerSolution, tolerance: float = LIMIT_TOLERANCE
) -> tuple[Any, Any, Any]:
    """The wrapped angles of one spherical joint's two branches, split fitted into the limits."""
    offset = 0 if part == "shoulder" else 4
    t1, t2, t3 = (wrap_joint(geom, t, offset + j, j != 1)
                  for j, t in enumerate((sol.t1, sol.t2, sol.t3)))  # fmt: skip
    t1, t3 = fit_split(geom, offset, t1, t3, sol.kappa, sol.sigma, tolerance)
    return t1, t2, t3


def joint_ok(
    geom: SRSGeometry,
    part: str,
    fr: SwivelFrames,
    phi: NDArray[np.float64],
    rows: Any = None,
    tolerance: float = LIMIT_TOLERANCE,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """One spherical joint at swivels ``phi``: ``(ok (N, M, E, 2), exists (N, M, E))``.

    ``ok``: the branch of that joint exists and its three angles are within their limits
    ± ``tolerance`` (the other joints are not looked at). Angles are computed only if a joint
    is bounded. ``rows`` as in :func:`_shoulder_vectors`.
    """
    ax, offset = (geom.shoulder, 0) if part == "shoulder" else (geom.wrist, 4)
    vectors = _shoulder_vectors if part == "shoulder" else _wrist_vectors
    bounded = [bool(geom.bounded[offset + j]) for j in range(3)]
    rc, rn = vectors(geom, fr, phi, rows)
    if not any(bounded):
        exists = margins(ax, rc)[2]
        return np.repeat(exists[..., None], 2, axis=-1), exists
    sol = euler_angles(ax, rc, rn)
    ok = np.repeat(sol.exists[..., None], 2, axis=-1)
    for j, t in enumerate(joint_angles(geom, part, sol, tolerance)):
        if bounded[j]:
            ok &= within(geom, t, offset + j, tolerance)
    return ok, sol.exists


def angles(
    geom: SRSGeometry,
    fr: SwivelFrames,
    phi: NDArray[np.float64],
    tolerance: float = LIMIT_TOLERANCE,
) -> BranchAngles:
    """Wrapped joint angles of every branch at swivel angles ``phi`` (N, M).

    ``tolerance`` [rad]: the slack of the limits a near-singular split is fitted into.
    """
    sc, sn = _shoulder_vectors(geom, fr, phi)
    wc, wn = _wrist_vectors(geom, fr, phi)
    s_sol = euler_angles(geom.shoulder, sc, sn)
    w_sol = euler_angles(geom.wrist, wc, wn)
    shoulder = joint_angles(geom, "shoulder", s_sol, tolerance)
    wrist = joint_angles(geom, "wrist", w_sol, tolerance)
    q4 = wrap_joint(geom, fr.q4, 3, False)
    exists = s_sol.exists & w_sol.exists & fr.elbow_exists[:, None, :]
    miss = deficit(geom.shoulder, sc) + deficit(geom.wrist, wc)
    return BranchAngles(shoulder, wrist, q4, exists, miss)


def _per_joint(geom: SRSGeometry, ang: BranchAngles, fn: Any) -> tuple:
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


def validity(
    geom: SRSGeometry, ang: BranchAngles, tolerance: float = LIMIT_TOLERANCE
) -> NDArray[np.bool_]:
    """Exists and within limits ± ``tolerance``, shape (N, M, 4E)."""
    n, m, e = ang.exists.shape
    ok = np.empty((n, m, e, 2, 2), dtype=bool)
    ok[...] = ang.exists[..., None, None]
    for group, offset, axis in ((ang.shoulder, 0, -1), (ang.wrist, 4, -2)):
        part = None
        for j, t in enumerate(group):
            if geom.bounded[offset + j]:
                below = within(geom, t, offset + j, tolerance)
                part = below if part is None else part & below
        if part is not None:
            ok &= np.expand_dims(part, axis)
    if geom.bounded[3]:
        ok &= within(geom, ang.q4, 3, tolerance)[:, None, :, None, None]
    return ok.reshape(n, m, 4 * e)


def violation(geom: SRSGeometry, ang: BranchAngles) -> NDArray[np.float64]:
    """How far each branch is from valid [rad], shape (N, M, 4E).

    The branch's total joint-limit violation plus the angles by which its spherical joints
    miss their rotations (``deficit``).
    """

    def over(t: NDArray[np.float64], j: int) -> Any:
        return np.maximum(np.minimum(t - geom.upper[j], geom.lower[j] + TWO_PI - t), 0.0)

    v_s, v_e, v_w = _per_joint(geom, ang, over)
    n, m, e = ang.exists.shape
    total = ang.deficit[..., None, None] + np.broadcast_to(v_s, (n, m, e, 2))[..., None]
    total = total + np.broadcast_to(v_w, (n, m, e, 2))[..., None, :]
    total = total + np.broadcast_to(v_e, (n, e))[:, None, :, None, None]
    return total.reshape(n, m, 4 * e)


def assemble(ang: BranchAngles, out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Joint angles of the 8 branches, shape (N, M, 8, 7) (written into ``out`` if given)."""
    n, m, e = ang.exists.shape
    q = np.empty((n, m, e, 2, 2, 7)) if out is None else out.reshape(n, m, e, 2, 2, 7)
    for j, t in enumerate(ang.shoulder):
        q[..., j] = t[..., None]
    q[..., 3] = ang.q4[:, None, :, None, None]
    for j, t in enumerate(ang.wrist):
        q[..., 4 + j] = t[..., None, :]
    return q.reshape(n, m, 4 * e, 7)


def evaluate(geom: SRSGeometry, fr: SwivelFrames, phi: NDArray[np.float64]) -> tuple:
    """``(q (N, M, 4E, 7), exists, valid (N, M, 4E))`` at swivel angles ``phi`` (N, M).

    ``E`` is the number of elbow branches in ``fr`` (2 unless restricted by ``select_elbows``).
    """
    ang = angles(geom, fr, phi)
    n, m, e = ang.exists.shape
    exists = np.broadcast_to(ang.exists[..., None, None], (n, m, e, 2, 2)).reshape(n, m, -1)
    return assemble(ang), exists, validity(geom, ang)


def _swivel_arg(swivel: ArrayLike, n: int) -> NDArray[np.float64]:
    """Swivels as (N, M): a scalar or (N,) gives M = 1."""
    arr = np.asarray(swivel, dtype=np.float64)
    if arr.ndim > 2 or (arr.ndim >= 1 and arr.shape[0] != n):
        raise InvalidInputError("swivel", f"a scalar, shape ({n},) or ({n}, M) [rad]",
                                f"shape {arr.shape}")  # fmt: skip
    if not np.isfinite(arr).all():
        raise InvalidInputError("swivel", "finite swivel angles [rad]", "NaN or inf")
    arr = arr.reshape(n, -1) if arr.ndim else np.full((n, 1), float(arr))
    return wrap(arr)


def all_solutions(
    arm: Arm, targets: ArrayLike, swivel: ArrayLike, *, backend: str = "compiled"
) -> BranchSolutions:
    """Every closed-form branch of each target at the given swivel angle(s).

    Args:
        arm: an S-R-S arm.
        targets: tip poses in the arm's frame (see :func:`arm_ik.solve`), shape (4, 4) or
            (N, 4, 4).
        swivel: swivel angle(s) [rad], scalar, shape (N,) (one per target) or (N, M) (M per
            target); wrapped into ``[−π, π]``.
        backend: ``"compiled"`` (numba kernels) or ``"numpy"`` (the reference).

    Returns:
        The :class:`BranchSolutions`, always with a leading N axis (N = 1 for one pose); with
        (N, M) swivels every array has an M axis after it (``q`` (N, M, 8, 7)).

    Raises:
        InvalidInputError, InvalidPoseError: bad targets or swivel.
        NotSRSError: the arm is not S-R-S.
    """
    poses = arm.to_root(as_poses(targets)[0])
    n = poses.shape[0]
    per_target = np.asarray(swivel).ndim == 2
    phi = _swivel_arg(swivel, n)
    geom = srs_geometry(arm)
    if backend == "compiled":
        from arm_ik.analytic import compiled

        q, exists, valid = compiled.branches(arm.in_root(), poses, phi)
    elif backend != "numpy":
        raise InvalidInputError("backend", "'compiled' or 'numpy'", repr(backend))
    else:
        q, exists, valid = _all_numpy(geom, poses, phi)
    if not per_target:
        q, exists, valid, phi = q[:, 0], exists[:, 0], valid[:, 0], phi[:, 0]
    for arr in (q, exists, valid, phi):
        arr.setflags(write=False)
    return BranchSolutions(q=q, exists=exists, valid=valid, swivel=phi)


def _all_numpy(geom: SRSGeometry, poses: NDArray[np.float64], phi: NDArray[np.float64]) -> tuple:
    """The numpy reference of :func:`all_solutions`: ``(q, exists, valid)`` for (N, M) swivels."""
    n, m = phi.shape
    q = np.empty((n, m, N_BRANCHES, 7))
    exists = np.empty((n, m, N_BRANCHES), dtype=bool)
    valid = np.empty((n, m, N_BRANCHES), dtype=bool)
    step = max(1, STEP // m)
    for i in range(0, n, step):
        sl = slice(i, i + step)
        ang = angles(geom, swivel_frames(geom, poses[sl]), phi[sl])
        assemble(ang, out=q[sl])
        k, e = ang.exists.shape[0], ang.exists.shape[2]
        exists[sl].reshape(k, m, e, 4)[...] = ang.exists[..., None]
        valid[sl] = validity(geom, ang)
    return q, exists, valid
