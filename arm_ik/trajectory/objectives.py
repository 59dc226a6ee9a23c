r"""What the tracker trades against joint motion: one residual per frame, inside the feasible set.

The tracker minimises, over the branch and swivel of every frame,

.. math::

    \sum_t \left( \lVert q_{t+1} - q_t \rVert^2 + s_t^4 / s_0^2 \right) + w \sum_t r_t^2 ,

where ``‖·‖`` is the step norm (L∞ by default), ``s_t`` the L∞ step, ``s_0`` =
:data:`~arm_ik.trajectory.search.STEEP_STEP` (the quartic term makes a few large steps dearer
than many small ones), and ``r_t ≥ 0`` is the residual of the objective
at frame ``t``, a function of that frame's configuration alone. Every candidate the tracker
scores is an exact closed-form solution *valid within all joint limits* (inside the exact
feasible set), so no objective can push a joint past a limit; an objective only chooses among
configurations that already respect them. The residuals are squared so that the refinement can
be a Gauss–Newton step; minimising ``r²`` or ``r`` per frame picks the same swivel.

None of these criteria is validated against human motion data here: they are implemented as
their sources describe them, on the arm's kinematic model, and only their definitions and
their effect on the chosen swivel are tested.

* ``"smooth"``: ``r = 0`` — least joint motion only.
* ``"centre"``: ``r = (φ − m)/(ℓ/2)`` with ``m`` and ``ℓ`` the middle and length of the branch's
  feasible piece holding ``φ``: stay mid-interval, away from the swivels where a joint reaches
  a limit (the analytic solver's ``"centre"`` policy, made a cost). 0 on a whole circle.
* ``"potential"``: potential energy of the upper arm and forearm in gravity. With segment
  masses ``m_u, m_f`` and centres of mass at fractions ``c_u, c_f`` of each segment from its
  proximal end, ``U = g·up·(m_u c_u E + m_f ((1 − c_f) E + c_f W)) + const``; the shoulder ``S``
  and the wrist ``W`` are fixed by the pose, so ``U = g (m_u c_u + m_f (1 − c_f)) up·E + const``:
  for any masses and any ``c_f < 1``, least potential energy is the lowest elbow ``E``. The
  residual is the elbow's height above the lowest point of its swivel circle, over the upper-arm
  length: ``r = (up·E − min_φ up·E)/|SE|`` in ``[0, 2]``. ``up = −down``; ``down`` defaults to
  ``(0, −1, 0)``, the gravity direction of the human arms' clavicle frame (y up,
  ``docs/human_arm.md``); pass it for any other root frame.
* ``"manipulability"``: the hand-towards-head criterion of Kim, Miller, Byl, Abrams & Rosen,
  *Redundancy resolution of the human arm and an upper limb exoskeleton*, IEEE TBME 59(6):1770,
  2012: choose the swivel that maximises the projection of the longest principal axis of the
  arm's manipulability ellipsoid on the unit vector from the wrist to a target point on the head
  (as that criterion is summarised in the abstracts of the paper and of its follow-ups; the
  formula below is this toolkit's reading of it). With ``J`` the 3×4 Jacobian of the wrist
  centre over the shoulder and elbow joints, ``J Jᵀ = Σ σ_i² u_i u_iᵀ`` (σ₁ largest) and
  ``v = (H − W)/|H − W|``, the criterion is ``c = σ₁ |u₁·v|`` [m/rad] and the residual
  ``r = 1 − c / c̄`` with the bound ``c̄ = (3 d_max² + |EW|²)^{1/2} ≥ ‖J‖_F ≥ σ₁``. ``head``
  defaults to the head's centre of mass in the clavicle frame of the human arms (
  :data:`HEAD_IN_CLAVICLE`, from ``human.urdf``); other arms must pass it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.analytic import srs_geometry
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.trajectory.candidates import Components, _rotate

OBJECTIVES = ("smooth", "centre", "potential", "manipulability")
"""The objectives :func:`arm_ik.track` accepts."""
DEFAULT_WEIGHT = 0.1
"""Default weight ``w`` of an objective's squared residual against the squared joint steps
[rad² per frame]: a residual of 0.1 at a frame costs as much as a step of 0.03 rad."""
DOWN = (0.0, -1.0, 0.0)
"""Default gravity direction: ``−y`` of the human arms' clavicle frame (x forward, y up)."""
HEAD_IN_CLAVICLE = (-0.015, 0.205, 0.0)
"""Centre of mass [m] of ``middle_head`` in ``left_clavicle`` / ``right_clavicle`` of
example-robot-data's ``human.urdf`` with the neck and clavicle joints at 0 (0.074 m from the
clavicle origin to the neck joint, plus the link's ``<inertial>`` origin (−0.015, 0.131, 0));
``tests/test_track.py`` recomputes it from the URDF."""


@dataclass(frozen=True)
class Context:
    """What the objectives need about a path, computed once per call.

    Attributes:
        name: the objective.
        comps: the feasible pieces of every branch and frame.
        shoulder: shoulder centre S [m], shape (3,).
        elbow_home: ``E_0 − S`` [m], shape (3,).
        wrist: wrist centre W of every frame [m], shape (T, 3).
        up: unit vector opposite to gravity, shape (3,).
        lowest: lowest elbow height ``min_φ up·E`` of every frame [m], shape (T,).
        head: the head target point H [m], shape (3,).
    """

    name: str
    comps: Components
    shoulder: NDArray[np.float64]
    elbow_home: NDArray[np.float64]
    wrist: NDArray[np.float64]
    up: NDArray[np.float64]
    lowest: NDArray[np.float64]
    head: NDArray[np.float64]


def _unit3(value: ArrayLike | None, default: tuple[float, ...], name: str) -> NDArray[np.float64]:
    arr = np.asarray(default if value is None else value, dtype=np.float64)
    if arr.shape != (3,) or not np.isfinite(arr).all() or np.linalg.norm(arr) < 1e-12:
        raise InvalidInputError(name, "a finite non-zero 3-vector in the root frame",
                                f"{np.asarray(value).tolist()!r}")  # fmt: skip
    return np.asarray(arr / np.linalg.norm(arr))


def context(
    arm: Arm,
    poses: NDArray[np.float64],
    comps: Components,
    name: str,
    *,
    down: ArrayLike | None = None,
    head: ArrayLike | None = None,
) -> Context:
    """The :class:`Context` of objective ``name`` on a path (validates ``down`` and ``head``)."""
    if name not in OBJECTIVES:
        raise InvalidInputError("objective", f"one of {', '.join(OBJECTIVES)}", repr(name))
    geom = srs_geometry(arm)
    s = np.asarray(geom.shoulder_centre)
    wrist = poses[:, :3, 3] + poses[:, :3, :3] @ geom.wrist_centre_in_tip
    up = -_unit3(down, DOWN, "down")
    if head is None:
        if name == "manipulability" and not arm.name.startswith("human"):
            raise InvalidInputError(
                "head", f"the head point [m] in the root frame of arm '{arm.name}'", "None"
            )
        target = np.array(HEAD_IN_CLAVICLE)
    else:
        target = np.asarray(head, dtype=np.float64)
        if target.shape != (3,) or not np.isfinite(target).all():
            raise InvalidInputError("head", "a finite point [m] of shape (3,)", repr(head))
    # The elbow's swivel circle: |E − S| = |SE|, |W − E| = |EW|.
    upper, fore = geom.upper_arm_length, geom.forearm_length
    w = wrist - s
    d = np.maximum(np.linalg.norm(w, axis=1), 1e-12)
    w_hat = w / d[:, None]
    along = (upper**2 - fore**2 + d**2) / (2.0 * d)
    radius = np.sqrt(np.maximum(upper**2 - along**2, 0.0))
    tilt = np.sqrt(np.maximum(1.0 - (w_hat @ up) ** 2, 0.0))
    lowest = (s + along[:, None] * w_hat) @ up - radius * tilt
    return Context(name, comps, s, np.asarray(geom.elbow_point_home) - s, wrist, up, lowest,
                   target)  # fmt: skip


def elbow_points(arm: Arm, ctx: Context, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Elbow point E [m] of configurations ``q`` (..., 7), shape (..., 3)."""
    axes = srs_geometry(arm).axes
    v = np.broadcast_to(ctx.elbow_home, (*q.shape[:-1], 3))
    for j in (2, 1, 0):
        v = _rotate(axes[j], q[..., j], v)
    return ctx.shoulder + v


def kim_criterion(
    arm: Arm, ctx: Context, frame: NDArray[np.intp], q: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Kim et al. (2012)'s ``c = σ₁ |u₁·v|`` [m/rad] at configurations ``q`` (N, 7) of ``frame``."""
    axes = srs_geometry(arm).axes
    wrist = ctx.wrist[frame]
    cols = []
    rot_axes = [np.broadcast_to(axes[j], (*q.shape[:-1], 3)) for j in range(4)]
    for j in range(4):  # ω_j in the root frame: rotated by the joints before it
        a = rot_axes[j]
        for i in range(j - 1, -1, -1):
            a = _rotate(axes[i], q[:, i], a)
        point = ctx.shoulder if j < 3 else elbow_points(arm, ctx, q)
        cols.append(np.cross(a, wrist - point))
    jac = np.stack(cols, axis=-1)  # (N, 3, 4)
    values, vectors = np.linalg.eigh(jac @ np.swapaxes(jac, 1, 2))
    sigma = np.sqrt(np.maximum(values[:, -1], 0.0))
    v = ctx.head - wrist
    v = v / np.maximum(np.linalg.norm(v, axis=1), 1e-12)[:, None]
    return np.asarray(sigma * np.abs(np.einsum("ni,ni->n", vectors[:, :, -1], v)))


def residual(
    arm: Arm,
    ctx: Context,
    frame: NDArray[np.intp],
    branch: NDArray[np.intp],
    phi: NDArray[np.float64],
    q: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The objective's residual ``r ≥ 0`` (signed for ``"centre"``) of N candidate states.

    Args:
        arm: the arm.
        ctx: the path's :class:`Context`.
        frame: frame indices, shape (N,).
        branch: branch indices, shape (N,).
        phi: swivels [rad], shape (N,).
        q: their configurations [rad], shape (N, 7).
    """
    if ctx.name == "smooth" or frame.size == 0:
        return np.zeros(frame.size)
    if ctx.name == "centre":
        lo, hi, found = ctx.comps.piece(frame, branch, phi)
        half = 0.5 * (hi - lo)
        bounded = found & np.isfinite(half) & (half > 0)
        safe = np.where(bounded, half, 1.0)
        return np.where(bounded, (phi - np.where(bounded, lo, 0.0) - safe) / safe, 0.0)
    if ctx.name == "potential":
        height = elbow_points(arm, ctx, q) @ ctx.up
        upper = float(np.linalg.norm(ctx.elbow_home))
        return np.maximum(height - ctx.lowest[frame], 0.0) / upper
    geom = srs_geometry(arm)
    bound = math.sqrt(3.0 * geom.reach_max**2 + geom.forearm_length**2)
    return np.asarray(1.0 - kim_criterion(arm, ctx, frame, q) / bound)
