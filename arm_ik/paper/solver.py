"""The printed algorithm as a solver: ``solve(method="paper")`` and the single-pose ``paper_ik``.

Step four of the paper sends the targets whose eq. (8) has no solution "to any other method for
IK solution"; ``fallback=`` names that method (a registered solver), off by default so that
the printed algorithm is measured on its own.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.paper.algorithm import (
    ELBOW_RANGE,
    FALLBACK_STATUSES,
    STRUCTURE_TOLERANCE,
    PaperSteps,
    check_elbow_range,
    check_structure_tolerance,
    printed_algorithm,
)
from arm_ik.pose import as_poses
from arm_ik.solve import (
    ORIENTATION_TOLERANCE,
    POSITION_TOLERANCE,
    RawSolution,
    check_solver_options,
    solve,
    solver_spec,
)


def check_options(options: Mapping[str, Any]) -> None:
    """Refuse bad values among the keyword options of :func:`solve_paper` before it runs.

    ``fallback_options`` must be a mapping of the fallback's own options (checked by
    :func:`arm_ik.solve.check_solver_options`), and is refused without a ``fallback``.

    Raises:
        InvalidInputError: naming the option.
        UnknownSolverError: ``fallback`` names no registered solver.
    """
    if "structure_tolerance" in options:
        check_structure_tolerance(options["structure_tolerance"])
    if "elbow_range" in options:
        check_elbow_range(options["elbow_range"])
    fallback = options.get("fallback")
    fallback_options = options.get("fallback_options")
    if fallback is None:
        if fallback_options is not None:
            raise InvalidInputError("fallback_options", "options only together with fallback=",
                                    repr(fallback_options))  # fmt: skip
        return
    if not isinstance(fallback, str):
        raise InvalidInputError("fallback", "a registered solver name or None", repr(fallback))
    if fallback == "paper":
        raise InvalidInputError("fallback", "another registered solver than 'paper'", "'paper'")
    if fallback_options is None:
        fallback_options = {}
    if not isinstance(fallback_options, Mapping):
        raise InvalidInputError("fallback_options", f"a mapping of options of '{fallback}'",
                                type(fallback_options).__name__)  # fmt: skip
    check_solver_options(fallback, fallback_options)


def solve_paper(
    arm: Arm,
    targets: NDArray[np.float64],
    *,
    structure_tolerance: float = STRUCTURE_TOLERANCE,
    elbow_range: tuple[float, float] = ELBOW_RANGE,
    fallback: str | None = None,
    fallback_options: Mapping[str, Any] | None = None,
) -> RawSolution:
    """The printed algorithm as a registered solver (``method="paper"``).

    Args:
        arm: an arm with a DH table of the paper's structure
            (:func:`~arm_ik.paper.geometry.paper_geometry`).
        targets: validated poses, shape (N, 4, 4).
        structure_tolerance: Step-four tolerance [m].
        elbow_range: open interval allowed for θ4 [rad].
        fallback: ``None`` (report Step-four failures) or a registered solver name
            (``"dls"``) that receives the targets whose eq. (8) has no solution, as Step four
            says ("solved by using any other method for IK solution").
        fallback_options: keyword options for the fallback solver.

    Returns:
        The raw solution; ``details`` holds ``paper_status``, ``structure_error`` [m],
        ``elbow_cosine``, ``lt`` [m] and ``fallback`` (bool, which targets went to it).

    Raises:
        InvalidInputError: a bad option (see :func:`check_options`).
        UnsupportedArmError: the arm has no DH table of the paper's structure.
        UnknownSolverError: ``fallback`` names no registered solver.
    """
    check_options({"structure_tolerance": structure_tolerance, "elbow_range": elbow_range,
                   "fallback": fallback, "fallback_options": fallback_options})  # fmt: skip
    fallback_fn = None if fallback is None else solver_spec(fallback).function
    start = time.perf_counter()
    steps = printed_algorithm(arm.dh, targets, structure_tolerance=structure_tolerance,
                              elbow_range=elbow_range)  # fmt: skip
    n = targets.shape[0]
    q, status = steps.q.copy(), steps.status.astype(object)
    solve_time = np.full(n, (time.perf_counter() - start) / n)
    iterations = np.zeros(n, dtype=np.int64)
    sent = np.isin(steps.status, FALLBACK_STATUSES) & (fallback_fn is not None)
    if fallback_fn is not None and sent.any():
        subset = np.ascontiguousarray(targets[sent])
        subset.setflags(write=False)
        raw = fallback_fn(arm, subset, **dict(fallback_options or {}))
        got = np.asarray(raw.q, dtype=np.float64)
        finite = np.isfinite(got).all(axis=1)
        q[np.flatnonzero(sent)[finite]] = got[finite]
        status[sent] = np.asarray(raw.status, dtype=object)
        solve_time[sent] += np.asarray(raw.solve_time, dtype=np.float64)
        iterations[sent] = np.asarray(raw.iterations, dtype=np.int64)
    details = {"paper_status": steps.status, "structure_error": steps.structure_error,
               "elbow_cosine": steps.elbow_cosine, "lt": steps.lt, "fallback": sent}  # fmt: skip
    return RawSolution(q, status.astype(str), solve_time, iterations, details)


@dataclasses.dataclass(frozen=True)
class PaperPose:
    """The printed algorithm on one target, judged by Pinocchio FK.

    Attributes:
        q: θ1..θ7 [rad], shape (7,).
        success: the common success rule of :func:`arm_ik.solve`.
        status: ``"ok"`` or why not.
        position_error: Pinocchio-FK position error [m].
        orientation_error: Pinocchio-FK orientation error [rad].
        steps: the intermediate quantities (arrays with N = 1).
    """

    q: NDArray[np.float64]
    success: bool
    status: str
    position_error: float
    orientation_error: float
    steps: PaperSteps


def paper_ik(
    arm: Arm,
    target: ArrayLike,
    *,
    structure_tolerance: float = STRUCTURE_TOLERANCE,
    elbow_range: tuple[float, float] = ELBOW_RANGE,
    position_tolerance: float = POSITION_TOLERANCE,
    orientation_tolerance: float = ORIENTATION_TOLERANCE,
    fallback: str | None = None,
) -> PaperPose:
    """Single-pose entry: the batch solver with N = 1, plus every intermediate quantity.

    Args:
        arm: an arm with a DH table of the paper's structure
            (:func:`~arm_ik.paper.geometry.paper_geometry`).
        target: the pose ``G`` (eq. (5)) [m] in the arm's frame, shape (4, 4).
        structure_tolerance: Step-four tolerance [m].
        elbow_range: open interval allowed for θ4 [rad].
        position_tolerance: success tolerance [m].
        orientation_tolerance: success tolerance [rad].
        fallback: see :func:`solve_paper`.

    Returns:
        The :class:`PaperPose`.

    Raises:
        InvalidInputError, InvalidPoseError: ``target`` is not one valid pose.
        UnsupportedArmError: the arm has no DH table of the paper's structure.
    """
    poses, single = as_poses(target, "target")
    if not single:
        raise InvalidInputError("target", "one pose of shape (4, 4)", f"shape {poses.shape}")
    opts = {"structure_tolerance": structure_tolerance, "elbow_range": elbow_range}
    result = solve(arm, poses, "paper", position_tolerance=position_tolerance,
                   orientation_tolerance=orientation_tolerance,
                   fallback=fallback, **opts)  # fmt: skip
    steps = printed_algorithm(arm.dh, arm.to_root(poses), structure_tolerance=structure_tolerance,
                              elbow_range=elbow_range)  # fmt: skip
    return PaperPose(
        q=result.q[0],
        success=bool(result.success[0]),
        status=str(result.status[0]),
        position_error=float(result.position_error[0]),
        orientation_error=float(result.orientation_error[0]),
        steps=steps,
    )
