"""Compiled kernels of the exact solver (numba): the numpy modules, one target at a time.

Every function here transcribes one numpy function of :mod:`arm_ik.analytic` into scalar code
over a single target, so that a batch costs a loop and no temporaries: :func:`frames`
(:func:`~arm_ik.analytic.swivel.swivel_frames`), :func:`euler`
(:mod:`~arm_ik.analytic.euler`), :func:`joint_angles` and :func:`fit_split`
(:mod:`~arm_ik.analytic.branches`), :func:`roots` (:func:`~arm_ik.analytic.swivel.joint_roots`),
:func:`search_one` (:func:`~arm_ik.analytic.feasible.search`), :func:`widest_centre`,
:func:`nearest_point` (:mod:`~arm_ik.analytic.intervals`) and :func:`solve_one`
(:mod:`~arm_ik.analytic.solver`). The numpy modules stay the reference: the tests hold the two
equal (``tests/test_kernels.py``). The per-arm constants are packed once by
:mod:`arm_ik.analytic.compiled` into the arrays described by the ``G_*``, ``J_*`` and ``L_*``
offsets below. Every kernel is ``nogil``, so batches split across threads.

This module imports numba; nothing imports it until a compiled function is first called. It is
one file (longer than the house's ~400 lines) on purpose: numba's on-disk cache of a function is
invalidated by changes to the file that defines it, not to the files of the functions it calls
(numba/numba#8396, not merged), so kernels split across files could run stale cached code.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

# --------------------------------------------------------------------------- layout
# geo (float64): the arm's constants.
G_S = 0  # shoulder centre (3)
G_WC = 3  # wrist centre in the tip frame (3)
G_ASQ, G_RHO, G_GAMMA = 6, 7, 8  # |x4|² = A + ρ cos(q4 − γ)
G_RMIN, G_RMAX = 9, 10  # shoulder–wrist distance range within the elbow limits [m]
G_SPLIT = 11  # x4(q4) = base + cos q4 · along + sin q4 · across (3 rows of 3)
G_OMEGA = 20  # elbow axis (3)
G_ECROSS = 23  # elbow-bend reference (3)
G_REF, G_FALLBACK = 26, 29  # swivel reference and its fallback (3 each)
G_MR = 32  # rotation of the tip at q = 0 (3 × 3, row-major)
G_SIZE = 41
# joint (float64, 2 rows: shoulder, wrist): one spherical joint.
J_A, J_B, J_C, J_N = 0, 3, 6, 9
J_K0, J_RHO, J_G, J_MP, J_MM, J_DEF, J_CG, J_SG = 12, 13, 14, 15, 16, 17, 18, 19
J_DC = 20  # 6 × 3
J_DN = 38  # 13 × 3
J_MA = 77  # 2 × 3
J_NEAR, J_FAR = 83, 84  # acos(k0 + ρ), acos(k0 − ρ)
J_MRC, J_MRN = 85, 88  # M_Rᵀ c and M_Rᵀ n (the wrist's; 3 each)
J_SIZE = 91
# lim (float64, 7 rows): lower, upper, bounded, covers the circle.
L_LO, L_HI, L_BOUNDED, L_COVERS = 0, 1, 2, 3
# eqs (float64, (2 joints, 2 kinds, EQ_MAX, 4)): vec · form = const; kind 0 on R c, 1 on Rᵀ a.
EQ_MAX = 8
ROOTS_MAX = 2 * EQ_MAX * 2 * 4  # per joint: 2 kinds' equations, 2 elbows, 2 roots + tangent ×2
K_MAX = 2 * ROOTS_MAX + 2  # merged breakpoints, the ends −π and π included

# --------------------------------------------------------------------------- tolerances
# The same values as the numpy modules (tests/test_kernels.py checks that they agree).
PI = math.pi
TWO_PI = 2.0 * math.pi
LIMIT_TOL = 1e-10
POINT_TOL = 1e-8
EXIST_TOL = 1e-12
REACH_TOL = 1e-12
STRAIGHT_TOL = 1e-15
TANGENT_TOL = 1e-9
SPLIT_BUDGET = 1e-12
POINT_NEAR = 1e-6
NUDGE = 1e-7
NEAR_REACH = 1e-3
MOVES = (0.3, 0.6, 0.9)

_UNCACHED: list[str] = []


def _compiled(**flags: Any) -> Callable[[Callable[..., Any]], Any]:
    """``njit`` cached on disk, releasing the GIL, with numpy's floating-point error model.

    numba caches next to this file, or, where that is read-only (a system install), in the
    user's cache directory; where neither is writable (and ``NUMBA_CACHE_DIR`` is unset) it
    refuses to cache, and the kernels then compile in each process, with one warning.
    """

    def decorate(fn: Callable[..., Any]) -> Any:
        try:
            return njit(cache=True, nogil=True, error_model="numpy", **flags)(fn)
        except RuntimeError as err:  # numba: "cannot cache function ...: no locator available"
            if not _UNCACHED:
                _UNCACHED.append(str(err))
                warnings.warn(
                    f"arm_ik kernels: numba cannot write a cache ({err}); they compile in "
                    "each process (~30 s). Set NUMBA_CACHE_DIR to a writable directory.",
                    RuntimeWarning, stacklevel=3,
                )  # fmt: skip
            return njit(nogil=True, error_model="numpy", **flags)(fn)

    return decorate


_jit = _compiled()
"""Every kernel."""
_jit_inline = _compiled(inline="always")
"""For a small function taking the workspace tuple, called in a loop: inlined, passing the
tuple costs nothing."""


# --------------------------------------------------------------------------- small helpers
@_jit
def wrap_pi(x: float) -> float:
    """``x`` [rad] wrapped into ``[−π, π]`` (as :func:`arm_ik.numeric.wrap`)."""
    return (x + PI) % TWO_PI - PI


@_jit
def wrap_joint(lim: np.ndarray, j: int, t: float, atan2: bool) -> float:
    """:func:`arm_ik.analytic.limits.wrap_joint` for one angle."""
    if lim[j, L_COVERS] != 0.0:
        return t if atan2 else wrap_pi(t)
    low = lim[j, L_LO] - POINT_TOL
    return t - TWO_PI * math.floor((t - low) * (1.0 / TWO_PI))


@_jit
def within(lim: np.ndarray, j: int, t: float, tol: float) -> bool:
    """:func:`arm_ik.analytic.limits.within` for one angle."""
    if tol >= POINT_TOL:
        return t <= lim[j, L_HI] + tol
    return t >= lim[j, L_LO] - tol and t <= lim[j, L_HI] + tol


@_jit
def nearest_in_limits(lim: np.ndarray, q: np.ndarray) -> None:
    """:func:`arm_ik.analytic.limits.nearest_in_limits`, in place on ``q`` (7,)."""
    for j in range(7):
        lo, hi = lim[j, L_LO], lim[j, L_HI]
        x = q[j]
        if x >= lo and x <= hi:
            continue
        t = wrap_joint(lim, j, x, False)
        if lim[j, L_COVERS] == 0.0:
            below = t - TWO_PI
            if lo - below < t - hi:
                t = below
        q[j] = min(max(t, lo), hi)


@_jit
def _unit3(v: np.ndarray, fallback: np.ndarray, fb: int) -> None:
    """``v`` (3,) normalised in place, ``fallback[fb:fb + 3]`` where it is ~0."""
    norm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if norm < 1e-12:
        v[0], v[1], v[2] = fallback[fb], fallback[fb + 1], fallback[fb + 2]
    else:
        inv = 1.0 / norm
        v[0] *= inv
        v[1] *= inv
        v[2] *= inv


@_jit
def _normalize(v: np.ndarray, fallback: np.ndarray, fb: int) -> None:
    """:func:`arm_ik.analytic._vec.normalize` in place: ``v / |v|`` (a division, as numpy)."""
    norm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if norm < 1e-12:
        v[0], v[1], v[2] = fallback[fb], fallback[fb + 1], fallback[fb + 2]
    else:
        v[0] /= norm
        v[1] /= norm
        v[2] /= norm


@_jit
def _world(geo: np.ndarray, wh: np.ndarray, rp: np.ndarray, k: np.ndarray) -> None:
    """:func:`~arm_ik.analytic.swivel.world_frame`: ``wh`` in, normalised; ``rp``, ``k`` out."""
    _normalize(wh, geo, G_FALLBACK)
    for j in range(3):
        rp[j] = geo[G_REF + j]
    _perp3(rp, wh)
    if rp[0] * rp[0] + rp[1] * rp[1] + rp[2] * rp[2] < 1e-12:
        for j in range(3):
            rp[j] = geo[G_FALLBACK + j]
        _perp3(rp, wh)
    _normalize(rp, geo, G_REF)
    _perp3(rp, wh)
    _normalize(rp, geo, G_REF)
    k[0] = wh[1] * rp[2] - wh[2] * rp[1]
    k[1] = wh[2] * rp[0] - wh[0] * rp[2]
    k[2] = wh[0] * rp[1] - wh[1] * rp[0]


@_jit
def _perp3(v: np.ndarray, u: np.ndarray) -> None:
    """``v − (v·u) u`` in place (``u`` a unit vector)."""
    d = v[0] * u[0] + v[1] * u[1] + v[2] * u[2]
    v[0] -= d * u[0]
    v[1] -= d * u[1]
    v[2] -= d * u[2]


# --------------------------------------------------------------------------- frames
@_jit
def frames(
    geo: np.ndarray, pose: np.ndarray, within_limits: bool,
    wf: np.ndarray, fl: np.ndarray, gm: np.ndarray, q4: np.ndarray, out: np.ndarray,
    v: np.ndarray,
) -> None:  # fmt: skip
    """:func:`~arm_ik.analytic.swivel.swivel_frames` of one target.

    Writes ``wf`` (3, 3): rows ``ŵ, r⊥, k``; ``fl`` and ``gm`` (2, 3, 3): ``F_loc`` and
    ``G`` per elbow; ``q4`` (2,); ``out`` (3,): distance [m], elbow exists, in reach. ``v``
    (18,) is scratch.
    """
    w = v[0:3]
    for j in range(3):
        w[j] = (pose[j, 0] * geo[G_WC] + pose[j, 1] * geo[G_WC + 1] + pose[j, 2] * geo[G_WC + 2]
                + pose[j, 3] - geo[G_S + j])  # fmt: skip
    scale = max(abs(w[0]), max(abs(w[1]), abs(w[2])))
    dist = 0.0
    if scale > 0.0:
        u0, u1, u2 = w[0] / scale, w[1] / scale, w[2] / scale
        dist = scale * math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    a_sq, rho, gamma = geo[G_ASQ], geo[G_RHO], geo[G_GAMMA]
    far = math.sqrt(a_sq + rho)
    close = math.sqrt(max(a_sq - rho, 0.0))
    lo, hi = (geo[G_RMIN], geo[G_RMAX]) if within_limits else (close, far)
    reach = min(max(dist, lo), hi)
    d_sq = reach * reach
    h_far = max(a_sq + rho - d_sq, 0.0)
    h_close = max(d_sq - (a_sq - rho), 0.0)
    snap = STRAIGHT_TOL * (a_sq + rho)
    if h_far <= snap:
        h_far = 0.0
    if h_close <= snap:
        h_close = 0.0
    delta = math.atan2(2.0 * math.sqrt(h_far * h_close), h_close - h_far)
    q4[0] = gamma + delta
    q4[1] = gamma - delta
    out[0] = dist
    out[1] = 1.0 if (dist <= far + REACH_TOL and dist >= close - REACH_TOL) else 0.0
    out[2] = 1.0 if (dist <= geo[G_RMAX] + REACH_TOL and dist >= geo[G_RMIN] - REACH_TOL) else 0.0
    d1 = dist if dist > 0.0 else 1.0
    wh, rp, kk = v[3:6], v[6:9], v[9:12]
    for j in range(3):
        wh[j] = w[j] / d1
    _world(geo, wh, rp, kk)
    for j in range(3):
        wf[0, j], wf[1, j], wf[2, j] = wh[j], rp[j], kk[j]
    om0, om1, om2 = geo[G_OMEGA], geo[G_OMEGA + 1], geo[G_OMEGA + 2]
    x, e = v[12:15], v[15:18]
    for b in range(2):
        c, s = math.cos(q4[b]), math.sin(q4[b])
        for j in range(3):
            x[j] = geo[G_SPLIT + j] + c * geo[G_SPLIT + 3 + j] + s * geo[G_SPLIT + 6 + j]
        _unit3(x, geo, G_REF)
        for j in range(3):
            e[j] = geo[G_ECROSS + j]
        _perp3(e, x)
        if e[0] * e[0] + e[1] * e[1] + e[2] * e[2] < 1e-18:  # elbow on the S–W line
            for j in range(3):
                e[j] = geo[G_OMEGA + j]
            _perp3(e, x)
        _unit3(e, geo, G_REF)
        _perp3(e, x)
        _unit3(e, geo, G_REF)
        f0 = x[1] * e[2] - x[2] * e[1]
        f1 = x[2] * e[0] - x[0] * e[2]
        f2 = x[0] * e[1] - x[1] * e[0]
        one_c = 1.0 - c
        for i in range(3):
            if i == 0:
                v0, v1, v2 = x[0], x[1], x[2]
            elif i == 1:
                v0, v1, v2 = e[0], e[1], e[2]
            else:
                v0, v1, v2 = f0, f1, f2
            t = (om0 * v0 + om1 * v1 + om2 * v2) * one_c
            ov0, ov1, ov2 = om1 * v2 - om2 * v1, om2 * v0 - om0 * v2, om0 * v1 - om1 * v0
            fl[b, 0, i], fl[b, 1, i], fl[b, 2, i] = v0, v1, v2
            gm[b, 0, i] = c * v0 + om0 * t - s * ov0
            gm[b, 1, i] = c * v1 + om1 * t - s * ov1
            gm[b, 2, i] = c * v2 + om2 * t - s * ov2


# --------------------------------------------------------------------------- one joint
@_jit
def shoulder_vectors(
    jt: np.ndarray, fl: np.ndarray, wf: np.ndarray, e: int, phi: float, rc: np.ndarray,
    rn: np.ndarray,
) -> None:  # fmt: skip
    """``R_s(φ) c`` and ``R_s(φ) n`` of the shoulder for elbow ``e``."""
    cp, sp = math.cos(phi), math.sin(phi)
    for vec in (J_C, J_N):
        out = rc if vec == J_C else rn
        v0, v1, v2 = jt[vec], jt[vec + 1], jt[vec + 2]
        l0 = v0 * fl[e, 0, 0] + v1 * fl[e, 1, 0] + v2 * fl[e, 2, 0]
        l1 = v0 * fl[e, 0, 1] + v1 * fl[e, 1, 1] + v2 * fl[e, 2, 1]
        l2 = v0 * fl[e, 0, 2] + v1 * fl[e, 1, 2] + v2 * fl[e, 2, 2]
        u = cp * l1 - sp * l2
        v = sp * l1 + cp * l2
        for j in range(3):
            out[j] = l0 * wf[0, j] + u * wf[1, j] + v * wf[2, j]


@_jit
def wrist_dots(jt: np.ndarray, pose: np.ndarray, wf: np.ndarray, tw: np.ndarray) -> None:
    """``(ŵ, r⊥, k) · R_t M_Rᵀ v`` for ``v`` = the wrist's ``c`` and ``n``: ``tw`` (2, 3)."""
    for r, off in ((0, J_MRC), (1, J_MRN)):
        t0 = pose[0, 0] * jt[off] + pose[0, 1] * jt[off + 1] + pose[0, 2] * jt[off + 2]
        t1 = pose[1, 0] * jt[off] + pose[1, 1] * jt[off + 1] + pose[1, 2] * jt[off + 2]
        t2 = pose[2, 0] * jt[off] + pose[2, 1] * jt[off + 1] + pose[2, 2] * jt[off + 2]
        for i in range(3):
            tw[r, i] = wf[i, 0] * t0 + wf[i, 1] * t1 + wf[i, 2] * t2


@_jit
def wrist_vectors(
    gm: np.ndarray, tw: np.ndarray, e: int, phi: float, rc: np.ndarray, rn: np.ndarray
) -> None:
    """``R_w(φ) c`` and ``R_w(φ) n`` of the wrist for elbow ``e``: ``G F_w(φ)ᵀ R_t M_Rᵀ v``."""
    cp, sp = math.cos(phi), math.sin(phi)
    for r in range(2):
        out = rc if r == 0 else rn
        a0 = tw[r, 0]
        a1 = cp * tw[r, 1] + sp * tw[r, 2]
        a2 = cp * tw[r, 2] - sp * tw[r, 1]
        for j in range(3):
            out[j] = gm[e, j, 0] * a0 + gm[e, j, 1] * a1 + gm[e, j, 2] * a2


@_jit
def _dot3(jt: np.ndarray, o: int, v: np.ndarray) -> float:
    return jt[o] * v[0] + jt[o + 1] * v[1] + jt[o + 2] * v[2]


@_jit
def euler(jt: np.ndarray, rc: np.ndarray, rn: np.ndarray, t: np.ndarray) -> tuple:
    """:func:`~arm_ik.analytic.euler.euler_angles` of one joint.

    ``t`` (3, 2) gets ``(t1, t2, t3)`` of both branches. Returns ``(exists, kappa, sigma)``.
    """
    hp = 0.0
    hm = 0.0
    for j in range(3):
        d = rc[j] - jt[J_A + j]
        hp += d * d
        d = rc[j] + jt[J_A + j]
        hm += d * d
    hp = (hp - jt[J_MP]) * 0.5
    hm = (hm - jt[J_MM]) * 0.5
    exists = hp >= -EXIST_TOL and hm >= -EXIST_TOL
    hp = max(hp, 0.0)
    hm = max(hm, 0.0)
    y = math.sqrt(hp * hm) * 2.0
    x = hm - hp
    inv = 1.0 / max(hp + hm, 1e-300)
    delta = math.atan2(y, x)
    g = jt[J_G]
    t[1, 0] = g + delta
    t[1, 1] = g - delta
    x *= inv
    y *= inv
    cg, sg = jt[J_CG], jt[J_SG]
    dc0, dc1, dc2 = _dot3(jt, J_DC, rc), _dot3(jt, J_DC + 3, rc), _dot3(jt, J_DC + 6, rc)
    dc3, dc4, dc5 = _dot3(jt, J_DC + 9, rc), _dot3(jt, J_DC + 12, rc), _dot3(jt, J_DC + 15, rc)
    arn = _dot3(jt, J_DN, rn)
    for b in range(2):
        if b == 0:
            ct, st = cg * x - sg * y, sg * x + cg * y
        else:
            ct, st = cg * x + sg * y, sg * x - cg * y
        num = dc0 + ct * dc1 + st * dc2
        den = dc3 + ct * dc4 + st * dc5
        norm = math.sqrt(num * num + den * den)
        t1 = math.atan2(num, den)
        if norm < 1e-30:  # exactly aligned axes: only t1 + t3 matters, t1 takes its default
            t1 = jt[J_DEF]
            num = math.sin(t1)
            den = math.cos(t1)
            norm = 1.0
        inv_n = 1.0 / norm
        c1, s1 = den * inv_n, num * inv_n
        out0 = 0.0
        out1 = 0.0
        for k in range(2):
            base = 1 if k == 0 else 7
            ma = J_MA + 3 * k
            o = J_DN + 3 * base
            m_a = (jt[ma] + ct * jt[ma + 1] + st * jt[ma + 2]) * arn
            m_rn = _dot3(jt, o, rn) + ct * _dot3(jt, o + 3, rn) + st * _dot3(jt, o + 6, rn)
            m_x = _dot3(jt, o + 9, rn) + ct * _dot3(jt, o + 12, rn) + st * _dot3(jt, o + 15, rn)
            val = m_a + (m_rn - m_a) * c1 - m_x * s1
            if k == 0:
                out0 = val
            else:
                out1 = val
        t[0, b] = t1
        t[2, b] = math.atan2(out1, out0)
    a0, a1, a2 = jt[J_A], jt[J_A + 1], jt[J_A + 2]
    cos_a = a0 * rc[0] + a1 * rc[1] + a2 * rc[2]
    kx, ky, kz = a1 * rc[2] - a2 * rc[1], a2 * rc[0] - a0 * rc[2], a0 * rc[1] - a1 * rc[0]
    kappa = math.sqrt(kx * kx + ky * ky + kz * kz)
    sigma = 1.0 if cos_a >= 0.0 else -1.0
    return exists, kappa, sigma


@_jit
def deficit(jt: np.ndarray, rc: np.ndarray) -> float:
    """:func:`~arm_ik.analytic.euler.deficit` of one joint's ``R c``."""
    cos_a = jt[J_A] * rc[0] + jt[J_A + 1] * rc[1] + jt[J_A + 2] * rc[2]
    theta = math.acos(min(max(cos_a, -1.0), 1.0))
    return max(max(jt[J_NEAR] - theta, theta - jt[J_FAR]), 0.0)


@_jit
def fit_split(
    lim: np.ndarray, first: int, t1: float, t3: float, kappa: float, sigma: float, tol: float
) -> tuple:
    """:func:`~arm_ik.analytic.limits.fit_split` for one branch: ``(t1, t3)``."""
    last = first + 2
    b1, b3 = lim[first, L_BOUNDED] != 0.0, lim[last, L_BOUNDED] != 0.0
    if not (b1 or b3):
        return t1, t3
    bad = (b1 and not within(lim, first, t1, tol)) or (b3 and not within(lim, last, t3, tol))
    if not bad:
        return t1, t3
    inf = math.inf
    best = inf
    for ka in range(3 if b1 else 1):
        a_lo, a_hi = -inf, inf
        if b1:
            shift = (ka - 1) * TWO_PI
            a_lo, a_hi = lim[first, L_LO] - t1 + shift, lim[first, L_HI] - t1 + shift
        for kb in range(3 if b3 else 1):
            c_lo, c_hi = -inf, inf
            if b3:
                shift = (kb - 1) * TWO_PI
                lo3, hi3 = lim[last, L_LO] - t3 + shift, lim[last, L_HI] - t3 + shift
                c_lo, c_hi = (-hi3, -lo3) if sigma > 0 else (lo3, hi3)
            lo, hi = max(a_lo, c_lo), min(a_hi, c_hi)
            lam = min(max(0.0, lo), hi) if lo <= hi else inf
            if abs(lam) < abs(best):
                best = lam
    lam = 0.0
    if best != inf and abs(best) * kappa <= SPLIT_BUDGET:
        lam = best
    return wrap_joint(lim, first, t1 + lam, True), wrap_joint(lim, last, t3 - sigma * lam, True)


@_jit
def joint_angles(
    lim: np.ndarray, offset: int, t: np.ndarray, kappa: float, sigma: float, tol: float
) -> None:
    """:func:`~arm_ik.analytic.branches.joint_angles`, in place on ``t`` (3, 2)."""
    for b in range(2):
        t1 = wrap_joint(lim, offset, t[0, b], True)
        t[1, b] = wrap_joint(lim, offset + 1, t[1, b], False)
        t3 = wrap_joint(lim, offset + 2, t[2, b], True)
        t[0, b], t[2, b] = fit_split(lim, offset, t1, t3, kappa, sigma, tol)


@_jit
def joint_ok(
    jt: np.ndarray, lim: np.ndarray, offset: int, rc: np.ndarray, rn: np.ndarray,
    tol: float, ok: np.ndarray, t: np.ndarray,
) -> bool:  # fmt: skip
    """:func:`~arm_ik.analytic.branches.joint_ok` at one swivel: ``ok`` (2,) per branch.

    The same angles as :func:`euler` and :func:`joint_angles`, computed only as far as needed:
    nothing past a joint that does not exist, no ``t1``/``t3`` for a branch whose ``t2`` is out
    of its limits. ``t`` (3, 2) is scratch. Returns whether the joint exists (limits ignored).
    """
    hp = 0.0
    hm = 0.0
    for j in range(3):
        d = rc[j] - jt[J_A + j]
        hp += d * d
        d = rc[j] + jt[J_A + j]
        hm += d * d
    hp = (hp - jt[J_MP]) * 0.5
    hm = (hm - jt[J_MM]) * 0.5
    exists = hp >= -EXIST_TOL and hm >= -EXIST_TOL
    ok[0] = ok[1] = exists
    b1 = lim[offset, L_BOUNDED] != 0.0
    b2 = lim[offset + 1, L_BOUNDED] != 0.0
    b3 = lim[offset + 2, L_BOUNDED] != 0.0
    if not exists or not (b1 or b2 or b3):
        return exists
    hp = max(hp, 0.0)
    hm = max(hm, 0.0)
    y = math.sqrt(hp * hm) * 2.0
    x = hm - hp
    inv = 1.0 / max(hp + hm, 1e-300)
    delta = math.atan2(y, x)
    g = jt[J_G]
    for b in range(2):
        t2 = wrap_joint(lim, offset + 1, g + delta if b == 0 else g - delta, False)
        if b2 and not within(lim, offset + 1, t2, tol):
            ok[b] = False
    if not (ok[0] or ok[1]) or not (b1 or b3):
        return exists
    x *= inv
    y *= inv
    cg, sg = jt[J_CG], jt[J_SG]
    dc0, dc1, dc2 = _dot3(jt, J_DC, rc), _dot3(jt, J_DC + 3, rc), _dot3(jt, J_DC + 6, rc)
    dc3, dc4, dc5 = _dot3(jt, J_DC + 9, rc), _dot3(jt, J_DC + 12, rc), _dot3(jt, J_DC + 15, rc)
    arn = _dot3(jt, J_DN, rn)
    a0, a1, a2 = jt[J_A], jt[J_A + 1], jt[J_A + 2]
    cos_a = a0 * rc[0] + a1 * rc[1] + a2 * rc[2]
    kx, ky, kz = a1 * rc[2] - a2 * rc[1], a2 * rc[0] - a0 * rc[2], a0 * rc[1] - a1 * rc[0]
    kappa = math.sqrt(kx * kx + ky * ky + kz * kz)
    sigma = 1.0 if cos_a >= 0.0 else -1.0
    for b in range(2):
        if not ok[b]:
            continue
        if b == 0:
            ct, st = cg * x - sg * y, sg * x + cg * y
        else:
            ct, st = cg * x + sg * y, sg * x - cg * y
        num = dc0 + ct * dc1 + st * dc2
        den = dc3 + ct * dc4 + st * dc5
        norm = math.sqrt(num * num + den * den)
        t1 = math.atan2(num, den)
        if norm < 1e-30:
            t1 = jt[J_DEF]
            num = math.sin(t1)
            den = math.cos(t1)
            norm = 1.0
        inv_n = 1.0 / norm
        c1, s1 = den * inv_n, num * inv_n
        vals = 0.0
        val0 = 0.0
        for k in range(2):
            base = 1 if k == 0 else 7
            ma = J_MA + 3 * k
            o = J_DN + 3 * base
            m_a = (jt[ma] + ct * jt[ma + 1] + st * jt[ma + 2]) * arn
            m_rn = _dot3(jt, o, rn) + ct * _dot3(jt, o + 3, rn) + st * _dot3(jt, o + 6, rn)
            m_x = _dot3(jt, o + 9, rn) + ct * _dot3(jt, o + 12, rn) + st * _dot3(jt, o + 15, rn)
            if k == 0:
                val0 = m_a + (m_rn - m_a) * c1 - m_x * s1
            else:
                vals = m_a + (m_rn - m_a) * c1 - m_x * s1
        t1w = wrap_joint(lim, offset, t1, True)
        t3w = wrap_joint(lim, offset + 2, math.atan2(vals, val0), True)
        t1w, t3w = fit_split(lim, offset, t1w, t3w, kappa, sigma, tol)
        if (b1 and not within(lim, offset, t1w, tol)) or (
            b3 and not within(lim, offset + 2, t3w, tol)):  # fmt: skip
            ok[b] = False
    return exists


# --------------------------------------------------------------------------- roots
@_jit
def _add_roots(k: float, c: float, s: float, out: np.ndarray, n: int) -> int:
    """Roots of ``k + c cos φ + s sin φ`` and its tangent point appended to ``out``."""
    amp = math.sqrt(c * c + s * s)
    if not amp > 1e-14:
        return n
    x = -k / amp
    if abs(x) > 1.0 + max(1e-12, TANGENT_TOL):
        return n  # no root and no tangent point (most equations of a target): no atan2
    psi = math.atan2(s, c)
    if abs(x) <= 1.0 + 1e-12:
        half = math.acos(min(max(x, -1.0), 1.0))
        out[n] = wrap_pi(psi + half)
        out[n + 1] = wrap_pi(psi - half)
        n += 2
    if abs(abs(x) - 1.0) <= TANGENT_TOL:  # the extremum, listed twice (a double root)
        out[n] = wrap_pi(psi + (PI if x < 0 else 0.0))
        out[n + 1] = out[n]
        n += 2
    return n


@_jit
def roots(
    geo: np.ndarray, jt: np.ndarray, eqs: np.ndarray, neq: np.ndarray, part: int,
    pose: np.ndarray, wf: np.ndarray, fl: np.ndarray, gm: np.ndarray, e: int,
    out: np.ndarray, n: int, forms: np.ndarray, world: np.ndarray, v: np.ndarray,
) -> int:  # fmt: skip
    """:func:`~arm_ik.analytic.swivel.joint_roots` of one joint and one elbow branch.

    The roots of joint ``part`` (0 shoulder, 1 wrist) are appended to ``out`` from ``n``;
    returns the new count. ``forms`` (2, 3, 3) (kind: R c, Rᵀ a; V0, Vc, Vs; xyz),
    ``world`` (3, 3) and ``v`` (12,) are scratch.
    """
    if part == 0:
        lc = v[0:3]
        for i in range(3):
            lc[i] = (jt[J_C] * fl[e, 0, i] + jt[J_C + 1] * fl[e, 1, i]
                     + jt[J_C + 2] * fl[e, 2, i])  # fmt: skip
        beta = v[3:6]
        for i in range(3):
            beta[i] = jt[J_A] * wf[i, 0] + jt[J_A + 1] * wf[i, 1] + jt[J_A + 2] * wf[i, 2]
        for j in range(3):
            forms[0, 0, j] = lc[0] * wf[0, j]
            forms[0, 1, j] = lc[1] * wf[1, j] + lc[2] * wf[2, j]
            forms[0, 2, j] = lc[1] * wf[2, j] - lc[2] * wf[1, j]
            forms[1, 0, j] = beta[0] * fl[e, j, 0]
            forms[1, 1, j] = beta[1] * fl[e, j, 1] + beta[2] * fl[e, j, 2]
            forms[1, 2, j] = beta[2] * fl[e, j, 1] - beta[1] * fl[e, j, 2]
    else:
        t = v[0:3]
        for j in range(3):
            t[j] = pose[j, 0] * jt[J_MRC] + pose[j, 1] * jt[J_MRC + 1] + pose[j, 2] * jt[J_MRC + 2]
        alpha = v[3:6]
        for i in range(3):
            alpha[i] = t[0] * wf[i, 0] + t[1] * wf[i, 1] + t[2] * wf[i, 2]
        lam = v[6:9]
        for i in range(3):
            lam[i] = gm[e, 0, i] * jt[J_A] + gm[e, 1, i] * jt[J_A + 1] + gm[e, 2, i] * jt[J_A + 2]
        for j in range(3):
            forms[0, 0, j] = alpha[0] * gm[e, j, 0]
            forms[0, 1, j] = alpha[1] * gm[e, j, 1] + alpha[2] * gm[e, j, 2]
            forms[0, 2, j] = alpha[2] * gm[e, j, 1] - alpha[1] * gm[e, j, 2]
            world[0, j] = lam[0] * wf[0, j]
            world[1, j] = lam[1] * wf[1, j] + lam[2] * wf[2, j]
            world[2, j] = lam[1] * wf[2, j] - lam[2] * wf[1, j]
        # H = M_R R_tᵀ applied to each of the three forms.
        for f in range(3):
            for i in range(3):
                acc = 0.0
                for kk in range(3):
                    h = (geo[G_MR + 3 * i] * pose[kk, 0] + geo[G_MR + 3 * i + 1] * pose[kk, 1]
                         + geo[G_MR + 3 * i + 2] * pose[kk, 2])  # fmt: skip
                    acc += h * world[f, kk]
                forms[1, f, i] = acc
    for kind in range(2):
        for q in range(neq[part, kind]):
            v0, v1, v2, const = (eqs[part, kind, q, 0], eqs[part, kind, q, 1],
                                 eqs[part, kind, q, 2], eqs[part, kind, q, 3])  # fmt: skip
            k = forms[kind, 0, 0] * v0 + forms[kind, 0, 1] * v1 + forms[kind, 0, 2] * v2 - const
            c = forms[kind, 1, 0] * v0 + forms[kind, 1, 1] * v1 + forms[kind, 1, 2] * v2
            s = forms[kind, 2, 0] * v0 + forms[kind, 2, 1] * v1 + forms[kind, 2, 2] * v2
            n = _add_roots(k, c, s, out, n)
    return n


@_jit
def _insertion_sort(a: np.ndarray, n: int) -> None:
    for i in range(1, n):
        x = a[i]
        j = i - 1
        while j >= 0 and a[j] > x:
            a[j + 1] = a[j]
            j -= 1
        a[j + 1] = x


# --------------------------------------------------------------------------- the workspace
# One target's scratch arrays, allocated once per batch (``workspace()``) and passed down, so
# that no kernel allocates inside the loops.
W_V, W_FORMS, W_WORLD, W_RTS, W_NR, W_OWN, W_NO = 0, 1, 2, 3, 4, 5, 6
W_OKG, W_EXG, W_OKB, W_OKS, W_EXS, W_T, W_T2, W_RC, W_RN = 7, 8, 9, 10, 11, 12, 13, 14, 15
W_QB, W_EX, W_DE, W_QT = 16, 17, 18, 19
W_BREAKS, W_GAPS, W_POINTS, W_WF, W_FL, W_GM, W_Q4, W_TW, W_OKE, W_INFO = range(20, 30)
W_MOVED, W_QM, W_FR, W_DONE = 30, 31, 32, 33


@_jit
def workspace() -> tuple:
    """Every scratch array one target needs (the ``W_*`` indices)."""
    return (
        np.empty(18), np.empty((2, 3, 3)), np.empty((3, 3)),
        np.empty((2, ROOTS_MAX)), np.zeros(2, dtype=np.int64),
        np.empty((2, ROOTS_MAX + 2)), np.zeros(2, dtype=np.int64),
        np.zeros((2, ROOTS_MAX + 1, 2, 2), dtype=np.bool_),
        np.zeros((2, ROOTS_MAX + 1, 2), dtype=np.bool_),
        np.empty(2, dtype=np.bool_), np.empty((2, 2, 2), dtype=np.bool_),
        np.empty((2, 2), dtype=np.bool_), np.empty((3, 2)), np.empty((3, 2)),
        np.empty(3), np.empty(3), np.empty((4, 7)), np.empty(2, dtype=np.bool_),
        np.empty(2), np.empty(7),
        np.empty(K_MAX), np.empty(K_MAX, dtype=np.uint8), np.empty(K_MAX, dtype=np.uint8),
        np.empty((3, 3)), np.empty((2, 3, 3)), np.empty((2, 3, 3)), np.empty(2),
        np.empty((2, 3)), np.empty(2, dtype=np.bool_), np.empty(4),
        np.empty((4, 4)), np.empty(7), np.empty(3),
        np.zeros((2, ROOTS_MAX + 1), dtype=np.bool_),
    )  # fmt: skip


# --------------------------------------------------------------------------- the search
@_jit
def elbow_ok(lim: np.ndarray, q4: float) -> bool:
    """:func:`~arm_ik.analytic.feasible.elbow_within_limits` of one elbow angle."""
    if lim[3, L_BOUNDED] == 0.0:
        return True
    return within(lim, 3, wrap_joint(lim, 3, q4, False), LIMIT_TOL)


@_jit
def _joint_at(
    jt: np.ndarray, lim: np.ndarray, part: int, wf: np.ndarray, fl: np.ndarray,
    gm: np.ndarray, tw: np.ndarray, e: int, phi: float, tol: float, ok: np.ndarray,
    rc: np.ndarray, rn: np.ndarray, t: np.ndarray,
) -> bool:  # fmt: skip
    """One spherical joint (0 shoulder, 1 wrist) of elbow ``e`` at swivel ``phi``."""
    if part == 0:
        shoulder_vectors(jt, fl, wf, e, phi, rc, rn)
    else:
        wrist_vectors(gm, tw, e, phi, rc, rn)
    return joint_ok(jt, lim, 4 * part, rc, rn, tol, ok, t)


@_jit
def _gap_of(own: np.ndarray, n: int, x: float) -> int:
    """The own gap holding ``x`` (the last one for π)."""
    count = 0
    for i in range(n):
        if own[i] <= x:
            count += 1
    return min(max(count - 1, 0), n - 2)


@_jit
def _near(rts: np.ndarray, n: int, x: float) -> bool:
    for i in range(n):
        d = abs(x - rts[i])
        if min(d, TWO_PI - d) <= POINT_NEAR:
            return True
    return False


@_jit
def _clustered(breaks: np.ndarray, m: int, k: int) -> bool:
    """:func:`~arm_ik.analytic.feasible.clustered` of breakpoint ``k``."""
    for j in range(m):
        if j != k:
            d = abs(breaks[j] - breaks[k])
            if min(d, TWO_PI - d) <= POINT_NEAR:
                return True
    return False


@_jit
def search_one(
    geo: np.ndarray, jt: np.ndarray, lim: np.ndarray, eqs: np.ndarray, neq: np.ndarray,
    pose: np.ndarray, ws: tuple,
) -> int:  # fmt: skip
    """:func:`~arm_ik.analytic.feasible.search` of one target, on frames clamped into reach.

    Writes into the workspace the partition (``W_BREAKS``, ``W_GAPS``, ``W_POINTS``, first
    ``count`` entries), the frames (``W_WF``, ``W_FL``, ``W_GM``, ``W_Q4``, ``W_TW``), the
    searched elbows ``W_OKE`` and ``W_INFO``: distance [m], elbow exists, in reach, some branch
    exists somewhere. Returns the number of breakpoints.
    """
    breaks, gaps, points = ws[W_BREAKS], ws[W_GAPS], ws[W_POINTS]
    wf, fl, gm, q4, tw, ok_e, info = (ws[W_WF], ws[W_FL], ws[W_GM], ws[W_Q4], ws[W_TW],
                                      ws[W_OKE], ws[W_INFO])  # fmt: skip
    fr = ws[W_FR]
    frames(geo, pose, True, wf, fl, gm, q4, fr, ws[W_V])
    wrist_dots(jt[1], pose, wf, tw)
    ok_e[0] = elbow_ok(lim, q4[0])
    ok_e[1] = elbow_ok(lim, q4[1])
    searched_ok = ok_e[0] or ok_e[1]
    rts, nr, own, no, done = ws[W_RTS], ws[W_NR], ws[W_OWN], ws[W_NO], ws[W_DONE]
    for part in range(2):
        n = 0
        for e in range(2):
            if ok_e[e]:
                n = roots(geo, jt[part], eqs, neq, part, pose, wf, fl, gm, e, rts[part], n,
                          ws[W_FORMS], ws[W_WORLD], ws[W_V])  # fmt: skip
        nr[part] = n
    if not searched_ok:
        ok_e[0] = True  # never with frames clamped into the reach; keep one (as numpy)
    breaks[0] = -PI
    breaks[1] = PI
    m = 2
    for part in range(2):
        for i in range(nr[part]):
            breaks[m] = rts[part, i]
            m += 1
    _insertion_sort(breaks, m)
    for part in range(2):
        own[part, 0] = -PI
        own[part, 1] = PI
        for i in range(nr[part]):
            own[part, 2 + i] = rts[part, i]
        no[part] = nr[part] + 2
        _insertion_sort(own[part], no[part])
        for g in range(no[part] - 1):
            done[part, g] = False
    okg, exg, okb = ws[W_OKG], ws[W_EXG], ws[W_OKB]
    rc, rn, t = ws[W_RC], ws[W_RN], ws[W_T]
    # Each joint at the midpoint of each of its own gaps (for the searched elbows).
    for part in range(2):
        for g in range(no[part] - 1):
            mid = 0.5 * (own[part, g] + own[part, g + 1])
            for e in range(2):
                if ok_e[e] and searched_ok:
                    if part == 0:
                        shoulder_vectors(jt[0], fl, wf, e, mid, rc, rn)
                    else:
                        wrist_vectors(gm, tw, e, mid, rc, rn)
                    exg[part, g, e] = joint_ok(jt[part], lim, 4 * part, rc, rn, LIMIT_TOL, okb, t)
                    okg[part, g, e, 0], okg[part, g, e, 1] = okb[0], okb[1]
                else:
                    exg[part, g, e] = okg[part, g, e, 0] = okg[part, g, e, 1] = False
            done[part, g] = True
    # Merged gaps: walk both joints' own gaps along the merged breakpoints.
    any_live = False
    gs = 0
    gw = 0
    for k in range(m - 1):
        x = breaks[k]
        while gs < no[0] - 2 and own[0, gs + 1] <= x:
            gs += 1
        while gw < no[1] - 2 and own[1, gw + 1] <= x:
            gw += 1
        bits = 0
        if breaks[k + 1] - x > 0.0:
            for e in range(2):
                if ok_e[e] and searched_ok:
                    for sb in range(2):
                        if okg[0, gs, e, sb]:
                            for wb in range(2):
                                if okg[1, gw, e, wb]:
                                    bits |= 1 << (4 * e + 2 * sb + wb)
        gaps[k] = bits
        any_live = any_live or bits != 0
    # Points: the closure of the gaps either side; isolated points where breakpoints meet.
    exists_any = False
    oks, exs = ws[W_OKS], ws[W_EXS]  # (part, elbow, branch), (part, elbow)
    for k in range(m):
        closure = (gaps[k - 1] if k > 0 else 0) | (gaps[k] if k < m - 1 else 0)
        points[k] = closure
        if closure != 0 or not searched_ok or not _clustered(breaks, m, k):
            continue
        x = breaks[k]
        for part in range(2):
            near = _near(rts[part], nr[part], x)
            g = _gap_of(own[part], no[part], x)
            for e in range(2):
                if not ok_e[e]:
                    continue
                if near:
                    exs[part, e] = _joint_at(jt[part], lim, part, wf, fl, gm, tw, e, x, POINT_TOL,
                                             okb, rc, rn, t)  # fmt: skip
                    oks[part, e, 0], oks[part, e, 1] = okb[0], okb[1]
                else:
                    exs[part, e] = exg[part, g, e]
                    oks[part, e, 0], oks[part, e, 1] = okg[part, g, e, 0], okg[part, g, e, 1]
        bits = 0
        for e in range(2):
            if ok_e[e]:
                if exs[0, e] and exs[1, e]:
                    exists_any = True
                for sb in range(2):
                    for wb in range(2):
                        if oks[0, e, sb] and oks[1, e, wb]:
                            bits |= 1 << (4 * e + 2 * sb + wb)
        points[k] = bits
    if searched_ok and not (exists_any or any_live):
        # Existence matters only when nothing is valid: every wide gap, both joints.
        gs = 0
        gw = 0
        for k in range(m - 1):
            x = breaks[k]
            while gs < no[0] - 2 and own[0, gs + 1] <= x:
                gs += 1
            while gw < no[1] - 2 and own[1, gw + 1] <= x:
                gw += 1
            if breaks[k + 1] - x > 0.0:
                for e in range(2):
                    if ok_e[e] and exg[0, gs, e] and exg[1, gw, e]:
                        exists_any = True
    info[0], info[1], info[2] = fr[0], fr[1], fr[2]
    info[3] = 1.0 if (exists_any or any_live) else 0.0
    return m


# --------------------------------------------------------------------------- choosing
@_jit
def widest_centre(breaks: np.ndarray, gaps: np.ndarray, points: np.ndarray, m: int) -> tuple:
    """:func:`~arm_ik.analytic.intervals.widest_centres` of one target: ``(centre, feasible)``."""
    ng = m - 1
    best_len = -2.0
    best_lo = 0.0
    best_hi = 0.0
    first = 0
    has_gap = False
    for p in range(2 * ng):
        g = p % ng
        copy = p // ng
        width = breaks[g + 1] - breaks[g]
        on = gaps[g] != 0 and width > 0.0
        has_gap = has_gap or on
        joined = on or width == 0.0
        if not joined:
            first = p + 1
            continue
        if first >= ng:
            continue  # a run is taken where it starts in the first copy
        lo = breaks[first % ng] + TWO_PI * (first // ng)
        hi = breaks[g + 1] + TWO_PI * copy
        length = hi - lo
        if length > best_len:
            best_len, best_lo, best_hi = length, lo, hi
    if has_gap:
        if min(best_len, TWO_PI) >= TWO_PI:
            return 0.0, True
        mid = 0.5 * (best_lo + best_hi)
        if mid > PI:
            mid -= TWO_PI
        return mid, True
    for k in range(m):
        if points[k] != 0:
            return breaks[k], True
    return 0.0, False


@_jit
def nearest_point(
    breaks: np.ndarray, gaps: np.ndarray, points: np.ndarray, m: int, phi: float
) -> tuple:
    """:func:`~arm_ik.analytic.intervals.nearest_feasible` of one target: ``(point, feasible)``."""
    p = wrap_pi(phi)
    best = math.inf
    j = 0
    inside_j = False
    d_lo_j = d_hi_j = 0.0
    any_gap = False
    for g in range(m - 1):
        lo, hi = breaks[g], breaks[g + 1]
        if not (gaps[g] != 0 and hi - lo > 0.0):
            continue
        any_gap = True
        inside = lo <= p and p <= hi
        d_lo, d_hi = abs(p - lo), abs(p - hi)
        d_lo = min(d_lo, TWO_PI - d_lo)
        d_hi = min(d_hi, TWO_PI - d_hi)
        dist = 0.0 if inside else min(d_lo, d_hi)
        if dist < best:
            best, j, inside_j, d_lo_j, d_hi_j = dist, g, inside, d_lo, d_hi
    if any_gap:
        lo, hi = breaks[j], breaks[j + 1]
        nudge = min(NUDGE, 0.5 * (hi - lo))
        on_gap = (lo + nudge if d_lo_j <= d_hi_j else hi - nudge) if not inside_j else p
    else:
        on_gap = 0.0
    best_pt = math.inf
    k_pt = 0
    for k in range(m):
        if points[k] != 0:
            d = abs(p - breaks[k])
            d = min(d, TWO_PI - d)
            if d < best_pt:
                best_pt, k_pt = d, k
    feasible = any_gap or best_pt < math.inf
    if not feasible:
        return 0.0, False
    if best_pt < best:
        return breaks[k_pt], True
    return on_gap, True


@_jit
def mask_at(breaks: np.ndarray, gaps: np.ndarray, points: np.ndarray, m: int, phi: float) -> int:
    """:func:`~arm_ik.analytic.solver.mask_at` of one target."""
    count = 0
    below = 0
    for i in range(m):
        if breaks[i] <= phi:
            count += 1
        if breaks[i] < phi:
            below += 1
    k = min(max(count - 1, 0), m - 1)
    g = min(k, m - 2)
    if breaks[k] == phi:
        bits = 0
        for j in range(below, k + 1):
            bits |= points[j]
        if below > 0:
            bits |= gaps[below - 1]
        if k < m - 1:
            bits |= gaps[g]
        return bits
    return gaps[g]


@_jit
def _rotate(axis: np.ndarray, t: float, v: np.ndarray) -> None:
    """``v`` rotated about the unit ``axis`` by ``t``, in place (Rodrigues)."""
    c, s = math.cos(t), math.sin(t)
    d = v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2]
    x0 = axis[1] * v[2] - axis[2] * v[1]
    x1 = axis[2] * v[0] - axis[0] * v[2]
    x2 = axis[0] * v[1] - axis[1] * v[0]
    v[0] = c * v[0] + s * x0 + (1 - c) * d * axis[0]
    v[1] = c * v[1] + s * x1 + (1 - c) * d * axis[1]
    v[2] = c * v[2] + s * x2 + (1 - c) * d * axis[2]


@_jit
def swivel_of(geo: np.ndarray, axes: np.ndarray, q: np.ndarray, v: np.ndarray) -> float:
    """:func:`~arm_ik.analytic.swivel.swivel_of` of one configuration.

    ``axes`` (7, 3): the home joint axes; ``v`` (18,) is scratch.
    """
    c, s = math.cos(q[3]), math.sin(q[3])
    x4, x, e = v[0:3], v[3:6], v[6:9]
    for j in range(3):
        x4[j] = geo[G_SPLIT + j] + c * geo[G_SPLIT + 3 + j] + s * geo[G_SPLIT + 6 + j]
        x[j] = x4[j]
    _unit3(x, geo, G_REF)
    for j in range(3):
        e[j] = geo[G_ECROSS + j]
    _perp3(e, x)
    if e[0] * e[0] + e[1] * e[1] + e[2] * e[2] < 1e-18:
        for j in range(3):
            e[j] = geo[G_OMEGA + j]
        _perp3(e, x)
    _unit3(e, geo, G_REF)
    _perp3(e, x)
    _unit3(e, geo, G_REF)
    for j in (2, 1, 0):
        _rotate(axes[j], q[j], x4)
        _rotate(axes[j], q[j], e)
    wh, rp, kk = v[9:12], v[12:15], v[15:18]
    for j in range(3):
        wh[j] = x4[j]
    _world(geo, wh, rp, kk)
    k0, k1, k2 = kk[0], kk[1], kk[2]
    return math.atan2(k0 * e[0] + k1 * e[1] + k2 * e[2], rp[0] * e[0] + rp[1] * e[1] + rp[2] * e[2])


@_jit_inline
def branches_at(
    jt: np.ndarray, lim: np.ndarray, ws: tuple, e: int, phi: float, tol: float,
    with_deficit: bool,
) -> None:  # fmt: skip
    """The 4 branches of elbow ``e`` at ``phi``, from the workspace's frames.

    Writes ``W_QB`` (4, 7) (index ``2·s + w``), the joints' existence ``W_EX`` (2,)
    (shoulder, wrist) and, with ``with_deficit``, their deficits ``W_DE`` (2,).
    """
    rc, rn, t_s, t_w = ws[W_RC], ws[W_RN], ws[W_T], ws[W_T2]
    q, exists, de = ws[W_QB], ws[W_EX], ws[W_DE]
    shoulder_vectors(jt[0], ws[W_FL], ws[W_WF], e, phi, rc, rn)
    ex_s, kappa, sigma = euler(jt[0], rc, rn, t_s)
    joint_angles(lim, 0, t_s, kappa, sigma, tol)
    if with_deficit:
        de[0] = deficit(jt[0], rc)
    wrist_vectors(ws[W_GM], ws[W_TW], e, phi, rc, rn)
    ex_w, kappa, sigma = euler(jt[1], rc, rn, t_w)
    joint_angles(lim, 4, t_w, kappa, sigma, tol)
    if with_deficit:
        de[1] = deficit(jt[1], rc)
    q4e = wrap_joint(lim, 3, ws[W_Q4][e], False)
    for sb in range(2):
        for wb in range(2):
            b = 2 * sb + wb
            q[b, 0], q[b, 1], q[b, 2] = t_s[0, sb], t_s[1, sb], t_s[2, sb]
            q[b, 3] = q4e
            q[b, 4], q[b, 5], q[b, 6] = t_w[0, wb], t_w[1, wb], t_w[2, wb]
    exists[0], exists[1] = ex_s, ex_w


@_jit
def _valid_q(lim: np.ndarray, q: np.ndarray, tol: float) -> bool:
    """Every bounded joint of ``q`` (7,) within its limits ± ``tol`` (:func:`validity`)."""
    for j in range(7):
        if lim[j, L_BOUNDED] != 0.0 and not within(lim, j, q[j], tol):
            return False
    return True


@_jit
def _over(lim: np.ndarray, q: np.ndarray, j: int) -> float:
    return max(min(q[j] - lim[j, L_HI], lim[j, L_LO] + TWO_PI - q[j]), 0.0)


@_jit
def _violation(lim: np.ndarray, q: np.ndarray, deficit: float) -> float:
    """:func:`~arm_ik.analytic.branches.violation` of one branch (summed in numpy's order)."""
    shoulder = 0.0
    for j in range(3):
        if lim[j, L_BOUNDED] != 0.0:
            shoulder = shoulder + _over(lim, q, j)
    wrist = 0.0
    for j in range(4, 7):
        if lim[j, L_BOUNDED] != 0.0:
            wrist = wrist + _over(lim, q, j)
    elbow = _over(lim, q, 3) if lim[3, L_BOUNDED] != 0.0 else 0.0
    return ((deficit + shoulder) + wrist) + elbow


@_jit
def _margin(lim: np.ndarray, q: np.ndarray, moved: np.ndarray) -> float:
    """Smallest distance [rad] to a limit of the bounded joints of ``q`` moved into them."""
    for j in range(7):
        moved[j] = q[j]
    nearest_in_limits(lim, moved)
    best = math.inf
    for j in range(7):
        if lim[j, L_BOUNDED] != 0.0:
            best = min(best, min(moved[j] - lim[j, L_LO], lim[j, L_HI] - moved[j]))
    return best


# --------------------------------------------------------------------------- the solver
@_jit
def _pick(
    geo: np.ndarray, jt: np.ndarray, lim: np.ndarray, axes: np.ndarray, m: int, ws: tuple,
    seed: np.ndarray, use_seed: bool, q: np.ndarray,
) -> tuple:  # fmt: skip
    """:func:`~arm_ik.analytic.solver._pick` of one target: ``(phi, branch, feasible)``."""
    breaks, gaps, points, ok_e = ws[W_BREAKS], ws[W_GAPS], ws[W_POINTS], ws[W_OKE]
    if use_seed:
        phi, feasible = nearest_point(breaks, gaps, points, m, swivel_of(geo, axes, seed,
                                                                          ws[W_V]))  # fmt: skip
    else:
        phi, feasible = widest_centre(breaks, gaps, points, m)
    mask = mask_at(breaks, gaps, points, m, phi)
    qb, moved = ws[W_QB], ws[W_QT]
    best_key = -math.inf
    best = -1
    first = -1
    for e in range(2):
        if not ok_e[e]:
            continue
        # Only valid branches can be picked, and with none valid only the first one counts:
        # an elbow that cannot change the answer is not evaluated.
        if (mask != 0 and (mask >> (4 * e)) & 15 == 0) or (mask == 0 and first >= 0):
            continue
        branches_at(jt, lim, ws, e, phi, LIMIT_TOL, False)
        for b in range(4):
            full = 4 * e + b
            if first < 0:
                first = full
                for j in range(7):
                    q[j] = qb[b, j]
            if (mask >> full) & 1 == 0:
                continue
            if use_seed:
                key = 0.0
                for j in range(7):
                    key -= abs(wrap_pi(qb[b, j] - seed[j]))
            else:
                key = _margin(lim, qb[b], moved)
            if best < 0 or key > best_key:
                best_key, best = key, full
                for j in range(7):
                    q[j] = qb[b, j]
    if best < 0:
        best = first
    return phi, best, feasible


@_jit
def _closest(jt: np.ndarray, lim: np.ndarray, m: int, ws: tuple, searched_ok: bool,
             q: np.ndarray) -> tuple:  # fmt: skip
    """:func:`~arm_ik.analytic.solver._closest` of one target: ``(phi, branch)``."""
    breaks, ok_e, qb, de = ws[W_BREAKS], ws[W_OKE], ws[W_QB], ws[W_DE]
    best = math.inf
    best_phi = -PI
    best_b = -1
    for i in range(2 * m - 1):
        x = breaks[i] if i < m else 0.5 * (breaks[i - m] + breaks[i - m + 1])
        for e in range(2):
            if not ok_e[e]:
                continue
            branches_at(jt, lim, ws, e, x, LIMIT_TOL, True)
            for b in range(4):
                score = _violation(lim, qb[b], de[0] + de[1]) if searched_ok else math.inf
                if best_b < 0 or score < best:  # the first least score (numpy's argmin)
                    best, best_phi, best_b = score, x, 4 * e + b
                    for j in range(7):
                        q[j] = qb[b, j]
    return best_phi, best_b


@_jit
def _moved(geo: np.ndarray, pose: np.ndarray, dist: float, to: float, out: np.ndarray) -> None:
    """``pose`` moved radially so that its wrist centre is ``to`` [m] from the shoulder."""
    for r in range(4):
        for c in range(4):
            out[r, c] = pose[r, c]
    f = (to - dist) / (dist if dist > 0.0 else 1.0)
    for j in range(3):
        w = (pose[j, 0] * geo[G_WC] + pose[j, 1] * geo[G_WC + 1] + pose[j, 2] * geo[G_WC + 2]
             + pose[j, 3] - geo[G_S + j])  # fmt: skip
        out[j, 3] = pose[j, 3] + f * w


@_jit
def solve_one(
    geo: np.ndarray, jt: np.ndarray, lim: np.ndarray, eqs: np.ndarray, neq: np.ndarray,
    axes: np.ndarray, pose: np.ndarray, seed: np.ndarray, use_seed: bool, tolerance: float,
    q: np.ndarray, ws: tuple,
) -> tuple:  # fmt: skip
    """:func:`~arm_ik.analytic.solver._solve_block` of one target.

    Writes ``q`` (7,) (within the limits exactly, never NaN). Returns ``(code, phi, branch)``:
    code 0 ok, 1 no feasible swivel (limits), 2 wrist range, 3 too close, 4 too far.
    """
    m = search_one(geo, jt, lim, eqs, neq, pose, ws)
    q4, info = ws[W_Q4], ws[W_INFO]
    searched_ok = elbow_ok(lim, q4[0]) or elbow_ok(lim, q4[1])
    dist, exists_any = info[0], info[3] != 0.0
    phi, branch, feasible = _pick(geo, jt, lim, axes, m, ws, seed, use_seed, q)
    if not feasible:
        phi, branch = _closest(jt, lim, m, ws, searched_ok, q)
        window = tolerance + NEAR_REACH * geo[G_RMAX]
        d_out, d_in = abs(dist - geo[G_RMAX]), abs(dist - geo[G_RMIN])
        if d_out <= window or d_in <= window:
            moved, qm = ws[W_MOVED], ws[W_QM]
            for fraction in MOVES:
                step = fraction * tolerance
                to = dist - step if d_out <= d_in else dist + step
                _moved(geo, pose, dist, to, moved)
                m2 = search_one(geo, jt, lim, eqs, neq, moved, ws)
                phi2, branch2, ok2 = _pick(geo, jt, lim, axes, m2, ws, seed, use_seed, qm)
                if ok2:
                    phi, branch = phi2, branch2
                    for j in range(7):
                        q[j] = qm[j]
                    break
    nearest_in_limits(lim, q)
    code = 0 if feasible else (1 if exists_any else 2)
    if dist < geo[G_RMIN] - REACH_TOL:
        code = 3
    if dist > geo[G_RMAX] + REACH_TOL:
        code = 4
    return code, wrap_pi(phi), branch


@_jit
def solve_batch(
    geo: np.ndarray, jt: np.ndarray, lim: np.ndarray, eqs: np.ndarray, neq: np.ndarray,
    axes: np.ndarray, poses: np.ndarray, seeds: np.ndarray, use_seed: bool, tolerance: float,
    q: np.ndarray, code: np.ndarray, phi: np.ndarray, branch: np.ndarray,
) -> None:  # fmt: skip
    """:func:`solve_one` over a batch (``seeds`` (N, 7), or (1, 7): one seed for all)."""
    ws = workspace()
    one_seed = seeds.shape[0] == 1
    for i in range(poses.shape[0]):
        sd = seeds[0] if one_seed else seeds[i]
        c, p, b = solve_one(geo, jt, lim, eqs, neq, axes, poses[i], sd, use_seed, tolerance,
                            q[i], ws)  # fmt: skip
        code[i], phi[i], branch[i] = c, p, b


@_jit
def solve_single(
    geo: np.ndarray, jt: np.ndarray, lim: np.ndarray, eqs: np.ndarray, neq: np.ndarray,
    axes: np.ndarray, pose: np.ndarray, seed: np.ndarray, use_seed: bool, tolerance: float,
    q: np.ndarray,
) -> int:  # fmt: skip
    """:func:`solve_one` with its own workspace: the per-call entry of ``Solver``.

    (Handing a workspace tuple of ~35 arrays across the Python boundary costs more than
    allocating it here.) Returns the code, or −1 for a pose and −2 for a used seed with a NaN
    or inf (checked here: a numpy check from Python costs more than this whole loop).
    """
    for i in range(4):
        for j in range(4):
            if not math.isfinite(pose[i, j]):
                return -1
    if use_seed:
        for j in range(7):
            if not math.isfinite(seed[j]):
                return -2
    code, _, _ = solve_one(geo, jt, lim, eqs, neq, axes, pose, seed, use_seed, tolerance, q,
                           workspace())  # fmt: skip
    return code


@_jit
def partition_batch(
    geo: np.ndarray, jt: np.ndarray, lim: np.ndarray, eqs: np.ndarray, neq: np.ndarray,
    poses: np.ndarray, breaks: np.ndarray, gaps: np.ndarray, points: np.ndarray,
    count: np.ndarray, in_reach_only: bool,
) -> None:  # fmt: skip
    """The partition of every target into arrays of a fixed width W (NaN/0-padded).

    ``count`` gets each target's number of breakpoints; a target with more than W is written
    only up to W (the caller runs it again wider). With ``in_reach_only``, a target out of
    reach has no valid branch (:func:`~arm_ik.analytic.feasible.swivel_partition`).
    """
    ws = workspace()
    width = breaks.shape[1]
    for i in range(poses.shape[0]):
        m = search_one(geo, jt, lim, eqs, neq, poses[i], ws)
        count[i] = m
        keep = not (in_reach_only and ws[W_INFO][2] == 0.0)
        for k in range(width):
            breaks[i, k] = ws[W_BREAKS][k] if k < m else np.nan
            points[i, k] = ws[W_POINTS][k] if (k < m and keep) else 0
            gaps[i, k] = ws[W_GAPS][k] if (k < m - 1 and keep) else 0


@_jit
def branches_batch(
    geo: np.ndarray, jt: np.ndarray, lim: np.ndarray, poses: np.ndarray, swivels: np.ndarray,
    q: np.ndarray, exists: np.ndarray, valid: np.ndarray,
) -> None:  # fmt: skip
    """:func:`~arm_ik.analytic.branches.all_solutions` of a batch.

    ``swivels`` (N, M) → ``q`` (N, M, 8, 7), ``exists`` and ``valid`` (N, M, 8).
    """
    ws = workspace()
    fr, qb, ex = ws[W_FR], ws[W_QB], ws[W_EX]
    for i in range(poses.shape[0]):
        frames(geo, poses[i], False, ws[W_WF], ws[W_FL], ws[W_GM], ws[W_Q4], fr, ws[W_V])
        wrist_dots(jt[1], poses[i], ws[W_WF], ws[W_TW])
        elbow_exists = fr[1] != 0.0
        for k in range(swivels.shape[1]):
            for e in range(2):
                branches_at(jt, lim, ws, e, swivels[i, k], LIMIT_TOL, False)
                for b in range(4):
                    full = 4 * e + b
                    for j in range(7):
                        q[i, k, full, j] = qb[b, j]
                    live = elbow_exists and ex[0] and ex[1]
                    exists[i, k, full] = live
                    valid[i, k, full] = live and _valid_q(lim, qb[b], LIMIT_TOL)
