"""The IK algorithm of Al-Faiz & Al-Mashhadany (2010), steps one to five, as printed.

This module reproduces the paper's "Proposed Algorithm of Analytical Solution" and the
closed forms of its case study *exactly as printed*, errors included, so that its failures are
the paper's and not ours (``docs/errata.md`` lists them, each with a test). It is vectorised
over N targets; :mod:`arm_ik.paper.solver` registers it as ``solve(method="paper")`` and the
common entry judges every answer by Pinocchio FK.

Reading choices where the text is ambiguous (each repeated where it is used):

* ``tan⁻¹(y/x)`` is the one-argument arctangent (MATLAB ``atan``), range (−π/2, π/2): the
  paper writes the inverse tangent of a single quotient and simulates in MATLAB, whose
  ``atan2`` takes two arguments the text never shows.
* Lengths are the arm's own (metres for the built-in paper arm; the paper prints cm).

The printed formulas run unchanged on any arm of Table 1's *structure*
(:func:`arm_ik.paper.geometry.paper_geometry`), such as the human arms of
``docs/human_arm.md``: targets are expressed in DH frame 0 (``G0 = base⁻¹ G tool⁻¹``),
``a3, a4`` become ``L_a, L_b``, and ``q = θ − θ_offset``. For Table 1 nothing changes.
The case study lives in :mod:`arm_ik.paper.case_study`.

Where the printed algorithm has no answer for a target, ``q`` holds its partial result with
DH angle θ = 0 in the undefined places (``q = 0`` for Table 1, never NaN) and the status names
the step that failed.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from arm_ik.dh import DHTable
from arm_ik.exceptions import InvalidInputError
from arm_ik.numeric import TWO_PI
from arm_ik.paper.geometry import PaperGeometry, paper_geometry
from arm_ik.solve import STATUS_OK, STATUS_TOO_CLOSE, STATUS_TOO_FAR

ELBOW_RANGE = (math.radians(15.0), math.radians(160.0))
"""The paper's elbow range ``15° < θ4 < 160°`` (Step two) [rad]."""
STRUCTURE_TOLERANCE = 1e-5
"""Default tolerance [m] of the Step-four check ``|A1 A2 A3 A4 [0 0 0 1]ᵀ − t_g|``."""
STATUS_ELBOW_RANGE = "elbow_range"
STATUS_Q1_UNDEFINED = "q1_undefined"
STATUS_Q3_UNDEFINED = "q3_undefined"
STATUS_STRUCTURE = "structure_check_failed"
STATUS_WRIST_UNDEFINED = "wrist_undefined"
STEP_TWO_STATUSES = (STATUS_TOO_FAR, STATUS_TOO_CLOSE, STATUS_ELBOW_RANGE)
"""Statuses of Step two: the target is out of reach or needs θ4 outside the elbow range."""
FALLBACK_STATUSES = (STATUS_Q1_UNDEFINED, STATUS_Q3_UNDEFINED, STATUS_STRUCTURE)
"""Statuses meaning "eq. (8) has no solution", which Step four sends to another IK method."""


def joint_angles(theta: NDArray[np.float64], table: DHTable) -> NDArray[np.float64]:
    """Joint angles ``q = θ − θ_offset`` of DH angles θ [rad], shape (N, 7).

    A ``q`` outside its joint's limits is wrapped to (−π, π] when that lands inside them (the
    same pose); otherwise it is left as is for the common success rule to judge.
    """
    q = theta - np.array([r.theta_offset for r in table.rows])
    wrapped = np.pi - np.mod(np.pi - q, TWO_PI)
    lower, upper = table.lower, table.upper
    inside = (q >= lower) & (q <= upper)
    return np.where(~inside & (wrapped >= lower) & (wrapped <= upper), wrapped, q)


def elbow_angle(
    lt: NDArray[np.float64], la: float, lb: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Step two: the elbow angle θ4 from eq. (7) and the branch the text takes.

    .. math::  q_4 = \cos^{-1}\frac{L_a^2 + L_b^2 - L_t^2}{2 L_a L_b} \quad (7)

    "will be taken the first value of θ4 (i.e. θ4 = π − cos…)": θ4 = π − cos⁻¹(…).

    Args:
        lt: ``L_t = |t_g|`` [m] (eq. (6)), shape (N,).
        la: upper-arm length ``L_a`` [m] (``a3`` for Table 1).
        lb: forearm length ``L_b`` [m] (``a4`` for Table 1).

    Returns:
        ``(theta4, cosine)``: θ4 [rad] (0 where ``|cosine| > 1``) and the argument of cos⁻¹.
    """
    cosine = (la**2 + lb**2 - lt**2) / (2.0 * la * lb)
    defined = np.abs(cosine) <= 1.0
    theta4 = np.where(defined, np.pi - np.arccos(np.clip(cosine, -1.0, 1.0)), 0.0)
    return theta4, cosine


def shoulder_angles(
    t: NDArray[np.float64], la: float, lb: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    r"""Step three: θ1, θ2, θ3 from the closed forms printed after eq. (8).

    .. math::
        q_1 = \tan^{-1}(t_{gz} / t_{gx}), \qquad
        q_3 = \cos^{-1}\Big(\tan q_1 \cdot
              \frac{a_3 t_{gz} - a_3 t_{gx}}{a_4 t_{gx} - a_4 t_{gz}}\Big)

    ``tan⁻¹`` is the one-argument ``atan`` (the text writes the arctangent of one quotient).
    ``q3`` is computed literally as printed (algebraically ``−tan(q1) a3/a4``). ``q2`` is
    printed only as a garbled fragment (``tan⁻¹(… a4 cos(θ3) … a3 t_gy)``, which
    leaked into the last row of the printed G), so it is read from the first two printed
    equations after eq. (8): with ``k = a4 c3 + a3`` they give ``s2 k`` and ``c2 k``, and q2 is
    the angle of that vector (the least-squares q2 of both equations; ``atan2`` keeps the
    quadrant the fragment's ``tan⁻¹`` cannot be read for). ``c1 > 0`` under the ``atan`` q1.

    .. math::
        t_{gx} = -c_1 (s_2 k + a_4 s_3), \quad t_{gy} = -c_2 k
        \;\Rightarrow\; q_2 = \operatorname{atan2}\big(-\sigma (t_{gx}/c_1 + a_4 s_3),
        -\sigma t_{gy}\big), \ \sigma = \operatorname{sign} k.

    Args:
        t: wrist (end-effector) positions ``t_g`` in DH frame 0 [m], shape (N, 3).
        la: ``a3``, or ``L_a`` of :class:`PaperGeometry` [m].
        lb: ``a4``, or ``L_b`` [m].

    Returns:
        ``(q1, q2, q3)`` [rad], NaN where a printed formula is undefined (0/0, |cos| > 1).
    """
    tx, ty, tz = t[:, 0], t[:, 1], t[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        q1 = np.arctan(tz / tx)
        q3 = np.arccos(np.tan(q1) * (la * tz - la * tx) / (lb * tx - lb * tz))
        c1, s3 = np.cos(q1), np.sin(q3)
        sigma = np.sign(lb * np.cos(q3) + la)
        q2 = np.arctan2(-(tx / c1 + lb * s3) * sigma, -ty * sigma)
    return q1, q2, q3


def wrist_rotation(
    rotation_4_to_root: NDArray[np.float64], rotation_g: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Step five, eq. (11): ``R_w = R4ᵀ R3ᵀ R2ᵀ R1ᵀ R_g`` (the paper's ``'`` is a transpose).

    Args:
        rotation_4_to_root: ``R1 R2 R3 R4`` [-], shape (N, 3, 3).
        rotation_g: target rotations ``R_g``, shape (N, 3, 3).

    Returns:
        ``R_w``, shape (N, 3, 3); by eq. (10) it should equal ``R5 R6 R7``.
    """
    return np.einsum("nji,njk->nik", rotation_4_to_root, rotation_g)


def wrist_angles(
    rw: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    r"""Step five: θ5, θ6, θ7 from ``R_w`` by the three formulas printed in the case study.

    .. math::
        q_5 = \tan^{-1}\frac{-R_w(3,3)}{R_w(1,3)}, \quad
        q_7 = \tan^{-1}\frac{R_w(2,2)}{-R_w(2,1)}, \quad
        q_6 = \tan^{-1}\frac{R_w(2,3)}{-R_w(3,3) / \sin q_5}

    Indices are the paper's (1-based); ``tan⁻¹`` is the one-argument ``atan``.

    Args:
        rw: ``R_w`` of eq. (11), shape (N, 3, 3).

    Returns:
        ``(q5, q6, q7)`` [rad], NaN where a quotient is 0/0.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        q5 = np.arctan(-rw[:, 2, 2] / rw[:, 0, 2])
        q7 = np.arctan(rw[:, 1, 1] / -rw[:, 1, 0])
        q6 = np.arctan(rw[:, 1, 2] / (-rw[:, 2, 2] / np.sin(q5)))
    return q5, q6, q7


@dataclasses.dataclass(frozen=True)
class PaperSteps:
    """Every intermediate quantity of the printed algorithm for N targets.

    Attributes:
        q: joint angles ``θ − θ_offset`` [rad] (:func:`joint_angles`), shape (N, 7), never NaN;
            equal to θ for Table 1.
        theta: the DH angles θ1..θ7 the printed formulas give [rad], shape (N, 7), 0 where a
            formula is undefined (later steps use that 0).
        status: ``"ok"`` or the first step that failed, shape (N,).
        geometry: the arm's :class:`PaperGeometry`.
        targets_frame0: ``G0 = base⁻¹ G tool⁻¹``, the targets in DH frame 0, shape (N, 4, 4).
        lt: ``L_t = |t_g|`` of eq. (6) (in frame 0) [m], shape (N,).
        elbow_cosine: the argument of cos⁻¹ in eq. (7), shape (N,).
        wrist_position: ``A1 A2 A3 A4 [wrist_offset; 1]`` at the computed angles, in frame 0
            [m], shape (N, 3).
        structure_error: ``|wrist_position − t_g|`` of Step four [m], shape (N,).
        rw: ``R_w`` of eq. (11), shape (N, 3, 3).
    """

    q: NDArray[np.float64]
    theta: NDArray[np.float64]
    status: NDArray[np.str_]
    geometry: PaperGeometry
    targets_frame0: NDArray[np.float64]
    lt: NDArray[np.float64]
    elbow_cosine: NDArray[np.float64]
    wrist_position: NDArray[np.float64]
    structure_error: NDArray[np.float64]
    rw: NDArray[np.float64]

    def __post_init__(self) -> None:
        for name in ("q", "theta", "status", "targets_frame0", "lt", "elbow_cosine",
                     "wrist_position", "structure_error", "rw"):  # fmt: skip
            getattr(self, name).setflags(write=False)


def check_structure_tolerance(value: object) -> float:
    """``value`` as a Step-four tolerance [m]: a number ``>= 0`` (``inf`` disables the check).

    Raises:
        InvalidInputError: negative, NaN, or not a number.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not float(value) >= 0:
        raise InvalidInputError("structure_tolerance", "a number >= 0 [m]", repr(value))
    return float(value)


def check_elbow_range(value: object) -> tuple[float, float]:
    """``value`` as the open elbow interval ``(low, high)`` [rad], finite with ``low < high``.

    Raises:
        InvalidInputError: not two finite numbers in increasing order.
    """
    expected = "(low, high) [rad], two finite numbers with low < high"
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise InvalidInputError("elbow_range", expected, repr(value))
    low, high = value
    for v in (low, high):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            raise InvalidInputError("elbow_range", expected, repr(value))
    if not float(low) < float(high):
        raise InvalidInputError("elbow_range", expected, f"{value!r} (inverted or empty)")
    return float(low), float(high)


def printed_algorithm(
    table: DHTable | None,
    targets: NDArray[np.float64],
    *,
    structure_tolerance: float = STRUCTURE_TOLERANCE,
    elbow_range: tuple[float, float] = ELBOW_RANGE,
) -> PaperSteps:
    """Run steps one to five of the paper on N targets (no fallback).

    The targets are first expressed in DH frame 0 (``G0 = base⁻¹ G tool⁻¹``); the printed
    formulas then run unchanged with ``a3 → L_a``, ``a4 → L_b`` and give DH angles θ.

    Args:
        table: the arm's DH table (the paper's structure, see :func:`paper_geometry`).
        targets: validated target poses ``G`` (eq. (5)), shape (N, 4, 4) [m].
        structure_tolerance: Step-four tolerance [m].
        elbow_range: open interval allowed for θ4 [rad] (Step two).

    Returns:
        The :class:`PaperSteps`.

    Raises:
        InvalidInputError: a bad ``structure_tolerance`` or ``elbow_range``.
        UnsupportedArmError: the table is missing or not of the paper's structure.
    """
    structure_tolerance = check_structure_tolerance(structure_tolerance)
    elbow_range = check_elbow_range(elbow_range)
    geometry = paper_geometry(table)
    assert table is not None  # for mypy; paper_geometry raised otherwise
    la, lb = geometry.la, geometry.lb
    n = targets.shape[0]
    g0 = geometry.to_frame0(targets)
    t, rg = g0[:, :3, 3], g0[:, :3, :3]
    status = np.full(n, STATUS_OK, dtype=object)

    def fail(mask: NDArray[np.bool_], reason: str) -> None:
        status[mask & (status == STATUS_OK)] = reason

    lt = np.linalg.norm(t, axis=1)  # Step one, eq. (6)
    theta4, cosine = elbow_angle(lt, la, lb)  # Step two, eq. (7)
    fail(cosine < -1.0, STATUS_TOO_FAR)
    fail(cosine > 1.0, STATUS_TOO_CLOSE)
    fail((theta4 <= elbow_range[0]) | (theta4 >= elbow_range[1]), STATUS_ELBOW_RANGE)
    q1, q2, q3 = shoulder_angles(t, la, lb)  # Step three
    fail(np.isnan(q1), STATUS_Q1_UNDEFINED)
    fail(np.isnan(q3) | np.isnan(q2), STATUS_Q3_UNDEFINED)
    theta = np.zeros((n, 7))
    theta[:, 0], theta[:, 1], theta[:, 2], theta[:, 3] = q1, q2, q3, theta4
    theta = np.nan_to_num(theta, nan=0.0)
    frame4 = geometry.chain.fk(theta - geometry.theta_offset, all_frames=True)[:, 3]
    wrist = geometry.wrist(frame4)  # A1 A2 A3 A4 [wrist_offset; 1], eq. (8)
    structure_error = np.linalg.norm(wrist - t, axis=1)  # Step four
    fail(structure_error > structure_tolerance, STATUS_STRUCTURE)
    rw = wrist_rotation(frame4[:, :3, :3], rg)  # Step five, eq. (11)
    q5, q6, q7 = wrist_angles(rw)
    fail(np.isnan(q5) | np.isnan(q6) | np.isnan(q7), STATUS_WRIST_UNDEFINED)
    theta[:, 4], theta[:, 5], theta[:, 6] = q5, q6, q7
    theta = np.nan_to_num(theta, nan=0.0)
    q = joint_angles(theta, table)
    return PaperSteps(q, theta, status.astype(str), geometry, g0, lt, cosine, wrist,
                      structure_error, rw)  # fmt: skip
