r"""Where the tracker looks: the feasible pieces of each branch, and swivel samples inside them.

Everything here is vectorised over the T frames of a path and built only from the public
exact-solver API (:func:`arm_ik.analytic.swivel_partition`, :func:`arm_ik.analytic.all_solutions`).

* :func:`components` — for every frame and branch, the maximal closed swivel intervals on which
  that branch is valid (the connected pieces of its feasible set, joined across ±π; an isolated
  point is a piece of zero length). A piece is where the branch's joint angles can move
  continuously; the refinement keeps each frame's swivel inside its piece.
* :func:`feasible_samples` — swivels spread evenly inside every piece, at most ``spacing`` apart,
  never on an end (so each sample is valid by the partition, not by rounding).
* :func:`singular_samples` — per frame, the swivels at which the shoulder and the wrist come
  closest to their singular (aligned-axes) configurations. A smooth joint path can pass a
  spherical joint's singularity only by going through it, where two branches meet and their
  labels swap; these samples let the search find such crossings. They come from the fact
  that, for a spherical joint ``Rot(a, t1) Rot(b, t2) Rot(c, t3)``, ``a·R(φ) c`` is affine in
  ``(1, cos φ, sin φ)`` (``docs/analytic.md`` §4): its extremes over φ are closed-form once
  three swivels are evaluated.
* :func:`window_samples` — where a spherical joint comes within :data:`WINDOW_ANGLE` of
  alignment, swivels spread geometrically across that singular window (from 1/8 to 16 times
  its width on both sides): there the joint's first and last angles turn by up to π within a
  fraction of a degree of swivel, and a continuous path through the window lies at a swivel
  that neither the even samples nor the singular swivel itself resolves. Their widths
  (:func:`singular_windows`) come from :func:`alignment_angle` where the fit cannot resolve them,
  and :func:`swivel_scale` shrinks the tracker's swivel lengths inside a narrow one.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic import N_BRANCHES, SwivelPartition, compiled, srs_geometry
from arm_ik.model import Arm
from arm_ik.numeric import TWO_PI, wrap

FIT_SWIVELS = (0.0, 2.0 * math.pi / 3.0, -2.0 * math.pi / 3.0)
"""Swivels [rad] at which the alignment sinusoids of :func:`singular_samples` are fitted."""
WINDOW_ANGLE = math.radians(5.0)
"""Closest angular distance [rad] to a spherical joint's alignment below which
:func:`window_samples` resolves that joint's singular swivel window."""
WINDOW_OFFSETS = tuple(2.0**k for k in range(-3, 5))
"""Offsets of :func:`window_samples` from the singular swivel, in units of the window's width."""
WINDOW_MAX = 0.1
"""Largest window width [rad] of :func:`window_samples`."""


def evaluate(
    arm: Arm, poses: NDArray[np.float64], swivels: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """The 8 branches of poses (N, 4, 4) at swivels (N, M): ``(q (N, M, 8, 7), exists, valid)``.

    :func:`arm_ik.analytic.all_solutions` without its checks, through the compiled kernels
    (:func:`arm_ik.analytic.compiled.branches`): the tracker's poses are validated once and
    already in the root frame, and it calls this thousands of times per path.
    """
    # The kernels are compiled for writeable C arrays: a read-only view would compile anew.
    return compiled.branches(arm, np.require(poses, np.float64, ("C", "W")),
                             np.require(swivels, np.float64, ("C", "W")))  # fmt: skip


@dataclass(frozen=True, eq=False)
class Prepared:
    """The per-pose part of the closed form of a path's poses, computed once.

    :meth:`branches` evaluates swivels of any of the poses from it, and only the elbow signs
    asked for, where :func:`evaluate` recomputes each pose's frames on every call and evaluates
    both signs: the tracker evaluates each pose at hundreds of swivels, and on an arm whose
    elbow limits admit one sign the other's branches are never valid.
    """

    arm: Arm
    data: tuple[NDArray[np.generic], ...]

    @classmethod
    def of(cls, arm: Arm, poses: NDArray[np.float64]) -> Prepared:
        """The prepared ``poses`` (N, 4, 4) of ``arm`` (root frame, already validated)."""
        c = compiled.arm_constants(arm)
        data = kernels().prepare(c.geo, c.joints, np.require(poses, np.float64, ("C", "W")))
        return cls(arm, tuple(data))

    def branches(
        self, rows: NDArray[np.intp], swivels: NDArray[np.float64], elbows: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """The 8 branches of poses ``rows`` (N,) at ``swivels`` (N, M), signs ``elbows`` (N, 2).

        Returns ``(q (N, M, 8, 7), exists, valid)``: :func:`evaluate`'s values where a sign is
        evaluated; the other sign's branches do not exist (their ``q`` is NaN).
        """
        c = compiled.arm_constants(self.arm)
        return kernels().branches(c.joints, c.limits, self.data,
                                   np.require(rows, np.int64, ("C", "W")),
                                   np.require(swivels, np.float64, ("C", "W")),
                                   np.require(elbows, np.bool_, ("C", "W")))  # fmt: skip


SEAM = 1e-10
"""How near [rad] to ±π a joint whose limits hold the whole circle is at its seam, where ``π`` and
``−π`` are one angle and both within the limits (their tolerance,
:data:`arm_ik.model.LIMIT_TOLERANCE`)."""


_SEAMS: weakref.WeakKeyDictionary[Arm, NDArray[np.bool_]] = weakref.WeakKeyDictionary()


def seam_joints(arm: Arm) -> NDArray[np.bool_]:
    """Which joints' limits hold the whole circle ``[−π, π]``, shape (7,) (cached per arm)."""
    seams = _SEAMS.get(arm)
    if seams is None:
        from arm_ik.analytic.limits import covers_circle

        geom = srs_geometry(arm)
        seams = _SEAMS[arm] = np.array([covers_circle(geom, j) for j in range(7)])
        seams.flags.writeable = False
    return seams


def match_seams(
    seams: NDArray[np.bool_], q: NDArray[np.float64], ref: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``q`` (..., 7) with each angle at its joint's seam written on ``ref``'s side of it.

    An angle within :data:`SEAM` of ±π whose joint's limits hold the whole circle (``seams``) is
    the same angle as its value ∓ 2π, also within the limits' tolerance; where ``ref`` (broadcast
    against ``q``) lies more than π from it, that other value is the one continuous with
    ``ref``. The closed form's ``atan2`` returns ``π`` or ``−π`` there at random with the sign of
    a rounding error, and a path holding the paper arm's ``q7`` at its limit −π took 2π steps
    (``docs/trajectories.md``). Returns ``q`` itself where nothing changes.
    """
    if not seams.any() or not kernels().any_at_seam(np.ascontiguousarray(q).reshape(-1, 7), seams):
        return q  # the usual case, checked without temporaries
    with np.errstate(invalid="ignore"):  # NaN (no branch) stays NaN
        flip = seams & (np.abs(q) > math.pi - SEAM) & (np.abs(q - ref) > math.pi)
    if not flip.any():
        return q
    return np.where(flip, q - TWO_PI * np.sign(q), q)


def usable_elbows(valid: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Per frame, the elbow signs with a valid sample: ``valid`` (T, J, 8) → (T, 2).

    Every feasible piece of every branch is sampled, so a sign without one has no feasible
    swivel at that frame.
    """
    return np.asarray(valid.reshape(*valid.shape[:2], 2, 4).any(axis=(1, 3)))


_KERNELS: list[ModuleType] = []


def kernels() -> ModuleType:
    """The compiled steps, :mod:`arm_ik.trajectory.kernels` (imports numba on first use)."""
    if not _KERNELS:
        from arm_ik.trajectory import kernels as module

        _KERNELS.append(module)
    return _KERNELS[0]


def evaluate_table(
    arm: Arm, poses: NDArray[np.float64], table: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """:func:`evaluate` of a NaN-padded swivel table (T, J), padding skipped: ``(q, valid)``.

    ``q`` has shape (T, J, 8, 7) (zero at padding), ``valid`` (T, J, 8) (False at padding).
    """
    t_idx, j_idx = np.nonzero(np.isfinite(table))
    q = np.zeros((*table.shape, N_BRANCHES, 7))
    valid = np.zeros((*table.shape, N_BRANCHES), dtype=bool)
    if t_idx.size:
        q_e, _, v_e = evaluate(arm, poses[t_idx], table[t_idx, j_idx][:, None])
        q[t_idx, j_idx], valid[t_idx, j_idx] = q_e[:, 0], v_e[:, 0]
    return q, valid


@dataclass(frozen=True)
class Components:
    """The connected feasible pieces of every branch, frame by frame.

    Attributes:
        lower: start of each piece [rad] (unwrapped: ``upper`` may exceed π for a piece across
            ±π), shape (T, 8, C), NaN-padded; ``-inf`` for a piece that is the whole circle.
        upper: end of each piece [rad], shape (T, 8, C); ``+inf`` for the whole circle.
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]

    def piece(
        self, frame: NDArray[np.intp], branch: NDArray[np.intp], phi: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """The piece of ``branch`` holding swivel ``phi`` at ``frame``, as bounds around ``phi``.

        Args:
            frame: frame indices, shape (N,).
            branch: branch indices, shape (N,).
            phi: swivels [rad], any real value (wrapped for the look-up), shape (N,).

        Returns:
            ``(lo, hi, found)``, shape (N,) each: bounds shifted by a multiple of 2π so that
            ``lo <= phi <= hi`` (± 1e-9 rad); ``(-inf, inf)`` for the whole circle;
            ``found`` False (and ``lo = hi = phi``) where no piece holds ``phi``.
        """
        lo, hi = self.lower[frame, branch], self.upper[frame, branch]  # (N, C)
        p = wrap(phi)[:, None]
        best = np.full(p.shape[0], -1)
        shift = np.zeros(p.shape[0])
        for s in (0.0, TWO_PI):  # a piece across ±π is stored as [a, b + 2π], a in [−π, π]
            inside = (lo - 1e-9 <= p + s) & (p + s <= hi + 1e-9)
            hit = inside.any(axis=1) & (best < 0)
            shift = np.where(hit, s, shift)
            best = np.where(hit, np.argmax(inside, axis=1), best)
        rows = np.arange(p.shape[0])
        found = best >= 0
        k = np.maximum(best, 0)
        base = np.asarray(phi, dtype=np.float64) - p[:, 0] - shift  # unwrap back around phi
        out_lo = np.where(found, lo[rows, k] + base, phi)
        out_hi = np.where(found, hi[rows, k] + base, phi)
        return out_lo, out_hi, found


def _branch_bits(masks: NDArray[np.uint8]) -> NDArray[np.bool_]:
    """Bit ``b`` of every mask, shape (..., 8)."""
    return np.asarray(((masks[..., None] >> np.arange(N_BRANCHES)) & 1).astype(bool))


def components(partition: SwivelPartition) -> Components:
    """The connected feasible pieces of every branch (see :class:`Components`).

    A run of valid gaps is not broken by a gap of zero width (a double root); a run that ends
    at π and one that starts at −π are one piece across ±π, and a run from −π to π is the whole
    circle. A breakpoint valid for a branch whose neighbouring gaps are not is an isolated
    point (a piece ``[φ, φ]``).
    """
    br = partition.breaks
    t_count, k_count = br.shape
    width = np.diff(br, axis=1)  # NaN where padded
    real = np.isfinite(width)
    on = _branch_bits(partition.gaps) & (width > 0)[..., None]  # (T, K−1, 8)
    transparent = (real & (width == 0))[..., None]
    breaker = ~on & ~transparent
    run = np.cumsum(breaker, axis=1)  # run id along the gaps
    t_idx, k_idx, b_idx = np.nonzero(on)
    key = (t_idx * N_BRANCHES + b_idx) * (k_count + 1) + run[t_idx, k_idx, b_idx]
    order = np.lexsort((k_idx, key))
    key, t_idx, k_idx, b_idx = key[order], t_idx[order], k_idx[order], b_idx[order]
    first = np.ones(key.size, dtype=bool)
    first[1:] = key[1:] != key[:-1]
    last = np.ones(key.size, dtype=bool)
    last[:-1] = first[1:]
    ct, cb = t_idx[first], b_idx[first]
    lo, hi = br[ct, k_idx[first]], br[t_idx[last], k_idx[last] + 1]
    # Isolated points: a valid breakpoint with no valid gap of positive width on either side.
    pts = _branch_bits(partition.points) & np.isfinite(br)[..., None]
    left = np.zeros_like(pts)
    right = np.zeros_like(pts)
    left[:, 1:] = on
    right[:, :-1] = on
    pt, pk, pb = np.nonzero(pts & ~left & ~right)
    ct, cb = np.concatenate([ct, pt]), np.concatenate([cb, pb])
    lo, hi = np.concatenate([lo, br[pt, pk]]), np.concatenate([hi, br[pt, pk]])
    # Join a piece ending at π with the one of the same frame and branch starting at −π.
    cell = ct * N_BRANCHES + cb
    at_end, at_start = hi >= math.pi, lo <= -math.pi
    start_of = np.full(t_count * N_BRANCHES, -1)
    start_of[cell[at_start]] = np.flatnonzero(at_start)
    partner = start_of[cell]
    join = at_end & (partner >= 0) & (partner != np.arange(cell.size))
    whole = at_end & at_start
    hi = np.where(join, hi[np.maximum(partner, 0)] + TWO_PI, hi)
    keep = np.ones(cell.size, dtype=bool)
    keep[partner[join]] = False
    lo, hi = np.where(whole, -np.inf, lo), np.where(whole, np.inf, hi)
    cell, lo, hi = cell[keep], lo[keep], hi[keep]
    order = np.argsort(cell, kind="stable")
    cell, lo, hi = cell[order], lo[order], hi[order]
    counts = np.bincount(cell, minlength=t_count * N_BRANCHES)
    slot = np.arange(cell.size) - np.repeat(np.cumsum(counts) - counts, counts)
    width_c = max(1, int(counts.max(initial=0)))
    lower = np.full((t_count * N_BRANCHES, width_c), np.nan)
    upper = np.full((t_count * N_BRANCHES, width_c), np.nan)
    lower[cell, slot], upper[cell, slot] = lo, hi
    shape = (t_count, N_BRANCHES, width_c)
    return Components(lower.reshape(shape), upper.reshape(shape))


def _pad_rows(frame: NDArray[np.intp], phi: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """Distinct swivels per frame as a NaN-padded (n, J) table."""
    phi = wrap(phi)
    order = np.lexsort((phi, frame))
    frame, phi = frame[order], phi[order]
    keep = np.ones(frame.size, dtype=bool)
    keep[1:] = (frame[1:] != frame[:-1]) | (phi[1:] != phi[:-1])
    frame, phi = frame[keep], phi[keep]
    counts = np.bincount(frame, minlength=n)
    slot = np.arange(frame.size) - np.repeat(np.cumsum(counts) - counts, counts)
    table = np.full((n, max(1, int(counts.max(initial=0)))), np.nan)
    table[frame, slot] = phi
    return table


def feasible_samples(comps: Components, spacing: float) -> NDArray[np.float64]:
    """Swivels [rad] inside every feasible piece, at most ``spacing`` apart, shape (T, J).

    A piece of width ``w`` gets ``max(2, ceil(w / spacing))`` samples at the middles of equal
    cells (an isolated point gets itself); samples shared by several branches appear once.
    NaN-padded.
    """
    t_count = comps.lower.shape[0]
    lo, hi = comps.lower, comps.upper
    t_idx, b_idx, c_idx = np.nonzero(~np.isnan(lo))
    a, z = lo[t_idx, b_idx, c_idx], hi[t_idx, b_idx, c_idx]
    a, z = np.where(np.isinf(a), -math.pi, a), np.where(np.isinf(z), math.pi, z)
    width = z - a
    count = np.where(width > 0, np.maximum(2, np.ceil(width / spacing)), 1).astype(np.int64)
    piece = np.repeat(np.arange(count.size), count)
    cell = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    phi = a[piece] + width[piece] * (cell + 0.5) / count[piece]
    return _pad_rows(t_idx[piece], phi, t_count)


def _rotate(
    axis: NDArray[np.float64], angle: NDArray[np.float64], v: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Rodrigues: ``Rot(axis, angle) v`` for angles (...,) and vectors (..., 3)."""
    c, s = np.cos(angle)[..., None], np.sin(angle)[..., None]
    return np.asarray(v * c + np.cross(axis, v) * s + axis * (v @ axis)[..., None] * (1.0 - c))


def _alignment_terms(arm: Arm) -> NDArray[np.float64]:
    """Per spherical joint, ``a·R c`` and ``a × R c`` as ``X cos t + Y sin t + Z (1 − cos t)``.

    Shape (2, 3, 4): joint (shoulder, wrist) × term (X, Y, Z) × (dot, cross x, y, z), with ``t``
    the joint's middle angle (Rodrigues). Cached on the arm.
    """
    cached = _TERMS.get(arm)
    if cached is not None:
        return cached
    axes = srs_geometry(arm).axes
    out = np.empty((2, 3, 4))
    for n, (i, j, k) in enumerate(((0, 1, 2), (4, 5, 6))):
        a, b, c = axes[i], axes[j], axes[k]
        for m, v in enumerate((c, np.cross(b, c), b * float(b @ c))):
            out[n, m, 0], out[n, m, 1:] = float(a @ v), np.cross(a, v)
    _TERMS[arm] = out
    return out


_TERMS: weakref.WeakKeyDictionary[Arm, NDArray[np.float64]] = weakref.WeakKeyDictionary()


def _aligned_parts(arm: Arm, q: NDArray[np.float64], joint: int) -> NDArray[np.float64]:
    """``(a·R c, a × R c)`` of the shoulder (``joint`` 0) or the wrist (1) at ``q`` (..., 7).

    Shape (..., 4), from :func:`_alignment_terms` and the joint's middle angle.
    """
    terms = _alignment_terms(arm)[joint]
    cos, sin = np.cos(q[..., 4 * joint + 1]), np.sin(q[..., 4 * joint + 1])
    v = np.multiply.outer(cos, terms[0]) + np.multiply.outer(sin, terms[1])
    v += np.multiply.outer(1.0 - cos, terms[2])
    return v


def alignment(arm: Arm, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``a·R c`` of the shoulder and of the wrist at configurations ``q`` (..., 7).

    ``R = Rot(ω_i, q_i) Rot(ω_j, q_j) Rot(ω_k, q_k)`` with the home axes of joints 1–3 (5–7);
    the spherical joint is singular where this reaches one of its two extreme values. ``c = ω_k``
    is fixed by its own rotation and ``a = ω_i`` by its own, so ``a·R c = ω_i·Rot(ω_j, q_j) ω_k``
    (Rodrigues): ``cos q_j (ω_i·ω_k) + sin q_j ω_i·(ω_j × ω_k) + (1 − cos q_j)(ω_i·ω_j)(ω_j·ω_k)``.
    """
    return _aligned_parts(arm, q, 0)[..., 0], _aligned_parts(arm, q, 1)[..., 0]


def alignment_angle(arm: Arm, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """The angles [rad] of the shoulder's and the wrist's ``R c`` from ``±a``, at ``q`` (..., 7).

    ``(near_s, far_s, near_w, far_w)``: from ``a`` (the aligned configuration) and from ``−a``
    (the anti-aligned one), ``atan2(|a × R c|, ±a·R c)``, exact to round-off at any angle, where
    ``arccos`` of :func:`alignment` loses everything below ~1e-8 rad (``cos`` of it is 1).
    """
    out = []
    for joint in (0, 1):
        v = _aligned_parts(arm, q, joint)
        across = np.sqrt((v[..., 1:] ** 2).sum(axis=-1))
        out += [np.arctan2(across, v[..., 0]), np.arctan2(across, -v[..., 0])]
    return tuple(out)


WINDOW_SCALE = 1e-3
"""Alignment angle [rad] below which a frame's swivel lengths shrink with it
(:func:`swivel_scale`)."""
MIN_SCALE = 1e-6
"""Smallest :func:`swivel_scale`: a difference step of 1e-6 rad times it stays ~10³ units in
the last place of a swivel."""
SHARP_REFIT = 1e-5
"""Closest distances to alignment [rad] below which :func:`window_samples` measures them at the
singular swivel itself (:func:`alignment_angle`) instead of from the fitted sinusoid's peak."""


def closest_alignment(arm: Arm, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per configuration (..., 7), how near [rad] its shoulder or wrist is to alignment.

    The least of :func:`alignment_angle`'s four angles (either joint, aligned or anti-aligned).
    """
    return np.asarray(np.min(np.stack(alignment_angle(arm, q)), axis=0))


def swivel_scale(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """The factor, in (0, 1], of the tracker's swivel lengths ``theta`` [rad] from alignment.

    ``theta``: :func:`closest_alignment` of the configurations.

    Within ``θ`` of a spherical joint's alignment the joint's first and last angles turn by up
    to π over a swivel window of width ~θ (``docs/analytic.md`` §4): a path that stays near
    alignment (a wrist held at 1e-9 rad from straight) lies inside such a window, which fixed
    difference steps (1e-6 rad) and pattern-search radii straddle. Below :data:`WINDOW_SCALE`
    they shrink in proportion, ``θ / WINDOW_SCALE``, down to :data:`MIN_SCALE`; elsewhere the
    factor is 1 and nothing changes. The search's Gauss–Newton moves and the refinement's
    polish and pattern search use it.
    """
    return np.asarray(np.clip(theta / WINDOW_SCALE, MIN_SCALE, 1.0))


def _alignment_fit(
    arm: Arm, poses: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """``a·R(φ) c = k + A cos(φ − φ_top)`` of the shoulder and the wrist, per elbow branch.

    Returns:
        ``(k, A, top, exists)``, each shape (T, 2, 2): joint (shoulder, wrist) × elbow branch.
    """
    base = np.array(FIT_SWIVELS)
    q_all, exists_all, _ = evaluate(arm, poses, np.broadcast_to(base, (poses.shape[0], base.size)))
    q = q_all[:, :, [0, 4], :]  # one branch per elbow sign: R_s and R_w do not depend on s, w
    exists = np.asarray(exists_all[:, :, [0, 4]].all(axis=1))  # (T, 2)
    fit = np.linalg.inv(np.stack([np.ones(3), np.cos(base), np.sin(base)], axis=1))
    coef = np.stack([np.einsum("ij,tje->tie", fit, f) for f in alignment(arm, q)], axis=1)
    top = np.arctan2(coef[:, :, 2], coef[:, :, 1])
    amp = np.hypot(coef[:, :, 1], coef[:, :, 2])
    return coef[:, :, 0], amp, top, np.broadcast_to(exists[:, None, :], top.shape)


AlignmentFit = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                     NDArray[np.bool_]]  # fmt: skip
"""``(k, A, top, exists)`` of :func:`alignment_fit`."""


def alignment_fit(arm: Arm, poses: NDArray[np.float64]) -> AlignmentFit:
    """``a·R(φ) c = k + A cos(φ − φ_top)`` of the shoulder and the wrist, per elbow branch.

    What :func:`singular_samples` and :func:`window_samples` are built from (computed once,
    it may be given to both). Returns ``(k, A, top, exists)``, each shape (T, 2, 2): joint
    (shoulder, wrist) × elbow branch.
    """
    return _alignment_fit(arm, poses)


def singular_samples(
    arm: Arm, poses: NDArray[np.float64], fit: AlignmentFit | None = None
) -> NDArray[np.float64]:
    """Per frame, the swivels [rad] nearest the shoulder's and the wrist's singularities.

    For each elbow branch and each spherical joint, ``a·R(φ) c = k + C cos φ + S sin φ`` is
    fitted exactly from three swivels (:data:`FIT_SWIVELS`); its maximum ``atan2(S, C)`` and
    minimum (``+ π``) are the two swivels closest to the joint's two aligned configurations.

    Returns:
        Shape (T, 8): NaN where the elbow branch does not exist.
    """
    _, _, top, exists = _alignment_fit(arm, poses) if fit is None else fit
    out = []
    for j in range(2):
        out += [np.where(exists[:, j], wrap(top[:, j]), np.nan),
                np.where(exists[:, j], wrap(top[:, j] + math.pi), np.nan)]  # fmt: skip
    return np.concatenate(out, axis=1)


@dataclass(frozen=True)
class Windows:
    """The singular swivel windows of a path, per frame × joint × elbow × (aligned, anti-aligned).

    Attributes:
        centre: the singular swivel [rad], shape (T, 2, 2, 2).
        width: the window's width ``w = ε/√A`` [rad] (:func:`window_samples`).
        sharp: where the joint comes within :data:`WINDOW_ANGLE` of that alignment.
    """

    centre: NDArray[np.float64]
    width: NDArray[np.float64]
    sharp: NDArray[np.bool_]


def singular_windows(
    arm: Arm, poses: NDArray[np.float64], fit: AlignmentFit | None = None
) -> Windows:
    """The singular swivel windows of ``poses`` (T, 4, 4) (see :func:`window_samples`).

    A closest distance ``ε`` below :data:`SHARP_REFIT` is measured at the singular swivel
    itself (:func:`alignment_angle`): ``arccos`` of the fitted peak is 0 or ~1e-8 rad at random
    there.
    """
    k, amp, top, exists = _alignment_fit(arm, poses) if fit is None else fit
    near = np.arccos(np.clip(k + amp, -1.0, 1.0))  # to the aligned configuration
    far = np.arccos(np.clip(amp - k, -1.0, 1.0))  # to the anti-aligned one (at the minimum)
    eps = np.stack([near, far], axis=-1)  # (T, 2, 2, 2)
    centre = np.stack([top, top + math.pi], axis=-1)
    _refit(arm, poses, centre, eps, exists)
    width = np.minimum(eps / np.sqrt(np.maximum(amp, 1e-12))[..., None], WINDOW_MAX)
    return Windows(centre, width, np.asarray(exists[..., None] & (eps < WINDOW_ANGLE)))


def window_samples(
    arm: Arm,
    poses: NDArray[np.float64],
    fit: AlignmentFit | None = None,
    found: Windows | None = None,
) -> NDArray[np.float64]:
    """Swivels [rad] spread geometrically around the singular swivels of sharp windows, (T, J).

    Near an aligned configuration the spherical joint's first and last angles turn by up to π
    over a swivel window of width ``w = ε/√A`` (``ε`` the joint's closest angular distance to
    alignment over the swivel circle, ``A`` the amplitude of ``a·R(φ) c``: there
    ``θ(φ)² ≈ ε² + A (φ − φ_top)²``). A continuous path through the window lies at a swivel that
    no fixed spacing resolves; where ``ε`` < :data:`WINDOW_ANGLE`, this gives the swivels
    ``φ_top ± w·`` :data:`WINDOW_OFFSETS`, which do. NaN-padded.
    """
    w = singular_windows(arm, poses, fit) if found is None else found
    t_idx = np.nonzero(w.sharp)[0]
    offs = np.concatenate([-np.asarray(WINDOW_OFFSETS), np.asarray(WINDOW_OFFSETS)])
    phi = w.centre[w.sharp][:, None] + w.width[w.sharp][:, None] * offs
    return _pad_rows(np.repeat(t_idx, offs.size), phi.ravel(), poses.shape[0])


def _refit(
    arm: Arm,
    poses: NDArray[np.float64],
    centre: NDArray[np.float64],
    eps: NDArray[np.float64],
    exists: NDArray[np.bool_],
) -> None:
    """``eps`` (T, 2, 2, 2) below :data:`SHARP_REFIT` measured at the singular swivels, in place.

    The sinusoid's peak ``k + A`` is 1 to round-off there, and ``arccos`` of it 0 or ~1e-8 rad
    at random: a window a path follows at 1e-9 rad from alignment was given no width.
    """
    t, j, e, s = np.nonzero(exists[..., None] & (eps < SHARP_REFIT))
    if t.size == 0:
        return
    q, ok, _ = evaluate(arm, poses[t], centre[t, j, e, s][:, None])
    rows = np.arange(t.size)
    angles = alignment_angle(arm, q[rows, 0, 4 * e])  # R_s and R_w do not depend on s, w
    measured = np.stack(angles, axis=-1)[rows, 2 * j + s]
    eps[t, j, e, s] = np.where(ok[rows, 0, 4 * e], measured, eps[t, j, e, s])
