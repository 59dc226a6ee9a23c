"""The common solver entry: :func:`solve`, the success rule (:func:`judge`) and the result types.

Every solver has one signature, ``fn(arm, targets, **options) -> RawSolution``, and is listed
under a name in the registry :data:`arm_ik.solvers.SOLVERS` (``"paper"``, ``"analytic"``,
``"dls"``), which drives the sweeps, the CLI choices and the parametrised tests alike.
:func:`solve` looks the name up there, runs the solver and judges its answer. One success rule
holds for every solver and is applied here, never by a solver about itself: the Pinocchio FK of
the returned ``q`` reaches the target within ``position_tolerance`` [m] and
``orientation_tolerance`` [rad], and ``q`` is within the joint limits. The rule looks at ``q``
alone: a solver that returns its closest configuration and a reason (``"too_far"``, a DLS
iteration cap) is judged on that configuration, and its reason is kept only where it fails.

Targets are given in the arm's frame (its ``world_frame``, see :attr:`arm_ik.model.Arm.base`);
:func:`solve` moves them into the root frame (``base⁻¹ · T``) and hands the solver the arm as
seen from its root (:meth:`~arm_ik.model.Arm.in_root`), so no solver knows about the base.

Options are checked before anything runs: their names against the solver's signature, and
their values by the solver module's ``check_options(options)`` when it defines one
(:func:`check_solver_options`).
"""

from __future__ import annotations

import functools
import inspect
import math
import numbers
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from arm_ik.exceptions import ArmIKError, InvalidInputError, UnknownSolverError
from arm_ik.model import LIMIT_TOLERANCE, Arm
from arm_ik.numeric import readonly
from arm_ik.pose import as_poses, orientation_error, position_error

POSITION_TOLERANCE = 1e-5
"""Default success tolerance on position [m] (the TRAC-IK protocol's)."""
ORIENTATION_TOLERANCE = 1e-5
"""Default success tolerance on orientation [rad]."""

STATUS_OK = "ok"
"""The target is solved (the success rule holds)."""
STATUS_INACCURATE = "inaccurate"
"""The solver claimed success but its ``q`` misses the target by more than the tolerances."""
STATUS_JOINT_LIMITS = "joint_limits"
"""The solver claimed success but its ``q`` is outside the joint limits."""
STATUS_NO_SOLUTION = "no_solution"
"""The solver claimed success but returned no ``q``."""
STATUS_TOO_FAR = "too_far"
"""The target is beyond the arm's reach (a solver's reason)."""
STATUS_TOO_CLOSE = "too_close"
"""The target is inside the hole the elbow limits leave around the shoulder (a solver's reason)."""


@dataclass(frozen=True)
class RawSolution:
    """What a solver returns before the common success rule is applied.

    Attributes:
        q: joint angles [rad], shape (N, 7); NaN rows where the solver has no answer.
        status: ``"ok"`` where the solver believes it solved the target, else a reason,
            shape (N,).
        solve_time: time spent per target [s], shape (N,) (batched solvers share it evenly).
        iterations: iterations per target, shape (N,) (0 for closed forms).
        details: solver-specific arrays with a leading N axis (e.g. ``swivel``).
    """

    q: NDArray[np.float64]
    status: NDArray[np.str_]
    solve_time: NDArray[np.float64]
    iterations: NDArray[np.int64]
    details: Mapping[str, NDArray[Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class IKResult:
    """Result of :func:`solve` for N targets; every array has a leading N axis.

    Attributes:
        method: the solver's registered name.
        q: joint angles [rad], shape (N, 7) (NaN where the solver returned nothing).
        success: the common success rule, shape (N,).
        status: ``"ok"`` or why not (the solver's reason, ``"inaccurate"``,
            ``"joint_limits"``), shape (N,).
        position_error: Pinocchio-FK position error [m], shape (N,) (inf without ``q``).
        orientation_error: Pinocchio-FK orientation error [rad], shape (N,).
        solve_time: solver time per target [s], shape (N,).
        iterations: solver iterations per target, shape (N,).
        details: solver-specific arrays.
    """

    method: str
    q: NDArray[np.float64]
    success: NDArray[np.bool_]
    status: NDArray[np.str_]
    position_error: NDArray[np.float64]
    orientation_error: NDArray[np.float64]
    solve_time: NDArray[np.float64]
    iterations: NDArray[np.int64]
    details: Mapping[str, NDArray[Any]] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.success.shape[0])

    @property
    def success_rate(self) -> float:
        """Fraction of targets solved."""
        return float(np.mean(self.success))


SolverFunction = Callable[..., RawSolution]
"""A solver: ``fn(arm, targets (N, 4, 4), **keyword_only_options) -> RawSolution``."""


@dataclass(frozen=True)
class SolverSpec:
    """A registered solver.

    Attributes:
        name: the name :func:`solve` takes as ``method``.
        function: the solver.
        description: one line.
        options: its keyword-only tuning options and their defaults, read from its signature
            once, when it is registered.
        check: its module's ``check_options(options)`` (values), if it defines one.
    """

    name: str
    function: SolverFunction
    description: str
    options: Mapping[str, Any]
    check: Callable[[Mapping[str, Any]], None] | None = None

    @classmethod
    def of(cls, name: str, function: SolverFunction, description: str) -> SolverSpec:
        """The spec of ``function``, its options read from its signature."""
        params = inspect.signature(function).parameters.values()
        options = {p.name: p.default for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY}
        check = getattr(inspect.getmodule(function), "check_options", None)
        return cls(name, function, description, options, check if callable(check) else None)

    @functools.cached_property
    def judged(self) -> tuple[str, ...]:
        """The judge's tolerances among its options: :func:`solve` passes those on."""
        return tuple(n for n in ("position_tolerance", "orientation_tolerance")
                     if n in self.options)  # fmt: skip


def solver_spec(method: str) -> SolverSpec:
    """The registered solver ``method``.

    Raises:
        UnknownSolverError: nothing is registered under that name.
    """
    if not _REGISTRY:
        # The registry imports every solver module, and those import this one: look it up
        # late, once (the dict itself, so later registrations are seen).
        from arm_ik.solvers import SOLVERS

        _REGISTRY.append(SOLVERS)
    solvers = _REGISTRY[0]
    spec = solvers.get(method) if isinstance(method, str) else None
    if spec is None:
        raise UnknownSolverError(str(method), list(solvers))
    return spec


_REGISTRY: list[dict[str, SolverSpec]] = []


def judge(
    arm: Arm,
    targets: NDArray[np.float64],
    q: ArrayLike,
    solver_status: ArrayLike | None = None,
    *,
    position_tolerance: float = POSITION_TOLERANCE,
    orientation_tolerance: float = ORIENTATION_TOLERANCE,
) -> tuple[NDArray[np.bool_], NDArray[np.str_], NDArray[np.float64], NDArray[np.float64]]:
    """Apply the common success rule to configurations ``q`` for ``targets``.

    Success is decided by ``q`` alone: finite, within the joint limits, and reaching the target
    within both tolerances by Pinocchio FK (in the root frame: ``targets`` are moved there by
    :meth:`~arm_ik.model.Arm.to_root`). The status is ``"ok"`` where it succeeds; where it
    fails, the solver's own reason if it gave one, else why the rule failed
    (``"no_solution"``, ``"joint_limits"``, ``"inaccurate"``).

    Args:
        arm: the arm.
        targets: validated target poses in the arm's frame, shape (N, 4, 4).
        q: joint angles [rad], shape (N, 7); NaN rows count as unsolved.
        solver_status: the solver's own status per target (``"ok"`` or a reason).
        position_tolerance: [m].
        orientation_tolerance: [rad].

    Returns:
        ``(success, status, position_error, orientation_error)``, each of shape (N,).
    """
    root = arm.in_root()
    targets = arm.to_root(targets)
    q_arr = np.asarray(q, dtype=np.float64)
    n = targets.shape[0]
    if n == 1:
        lone = None if solver_status is None else _text(np.asarray(solver_status).reshape(-1)[0])
        return _arrays_of_one(_judge_one(root, targets[0], q_arr[0], lone, position_tolerance,
                                         orientation_tolerance))  # fmt: skip
    has_q = np.isfinite(q_arr).all(axis=1)
    if has_q.all():
        reached = root.fk(q_arr)
        pos, ori = position_error(targets, reached), orientation_error(targets, reached)
    else:
        pos, ori = np.full(n, np.inf), np.full(n, np.inf)
        if has_q.any():
            reached = root.fk(q_arr[has_q])
            pos[has_q] = position_error(targets[has_q], reached)
            ori[has_q] = orientation_error(targets[has_q], reached)
    # NaN rows compare False: not within the limits.
    in_limits = ((q_arr >= root.lower - LIMIT_TOLERANCE)
                 & (q_arr <= root.upper + LIMIT_TOLERANCE)).all(axis=1)  # fmt: skip
    success = has_q & in_limits & (pos <= position_tolerance) & (ori <= orientation_tolerance)
    why = np.where(~has_q, STATUS_NO_SOLUTION,
                   np.where(~in_limits, STATUS_JOINT_LIMITS, STATUS_INACCURATE))  # fmt: skip
    if solver_status is None:
        status = np.where(success, STATUS_OK, why)
    else:
        given = np.asarray(solver_status).astype(str)
        status = np.where(success, STATUS_OK, np.where(given == STATUS_OK, why, given))
    return success, status, pos, ori


def _judge_one(
    root: Arm, target: NDArray[np.float64], q: NDArray[np.float64], given: str | None,
    position_tolerance: float, orientation_tolerance: float,
) -> tuple[bool, str, float, float]:  # fmt: skip
    """:func:`judge` of one target, in Python floats.

    A numpy call costs more than its arithmetic here. The errors equal the batch ones to
    rounding (``tests/test_pose_and_solve.py``).
    """
    qs = q.tolist()
    if not math.isfinite(sum(qs)) and not all(map(math.isfinite, qs)):  # a NaN or inf
        success, why, pos, ori = False, STATUS_NO_SOLUTION, math.inf, math.inf
    else:
        # q is finite and (7,), and ``root`` has no base: Pinocchio directly, without
        # Arm.fk's input checks (a third of this function's time).
        model, data = root.model, root.data
        pin.forwardKinematics(model, data, q)
        tip = pin.updateFramePlacement(model, data, root.tip_frame_id)
        (r0, r1, r2, _) = tip.homogeneous.tolist()
        (t0, t1, t2, _) = target.tolist()
        pos = math.hypot(r0[3] - t0[3], r1[3] - t1[3], r2[3] - t2[3])
        # M = R_targetᵀ R_reached, M[i][j] = Σ_k t_k[i] r_k[j]: the angle from its trace and
        # its antisymmetric part.
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = t0[:3], t1[:3], t2[:3]
        (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = r0[:3], r1[:3], r2[:3]
        trace = ((a0 * x0 + b0 * y0 + c0 * z0) + (a1 * x1 + b1 * y1 + c1 * z1)
                 + (a2 * x2 + b2 * y2 + c2 * z2))  # fmt: skip
        sin = 0.5 * math.hypot(
            (a2 * x1 + b2 * y1 + c2 * z1) - (a1 * x2 + b1 * y2 + c1 * z2),
            (a0 * x2 + b0 * y2 + c0 * z2) - (a2 * x0 + b2 * y0 + c2 * z0),
            (a1 * x0 + b1 * y0 + c1 * z0) - (a0 * x1 + b0 * y1 + c0 * z1),
        )
        ori = math.atan2(sin, 0.5 * (trace - 1.0))
        in_limits = True
        for v, lo, hi in zip(qs, root.lower.tolist(), root.upper.tolist(), strict=True):
            if not lo - LIMIT_TOLERANCE <= v <= hi + LIMIT_TOLERANCE:
                in_limits = False
                break
        success = in_limits and pos <= position_tolerance and ori <= orientation_tolerance
        why = STATUS_INACCURATE if in_limits else STATUS_JOINT_LIMITS
    if success:
        return True, STATUS_OK, pos, ori
    return False, why if given in (None, STATUS_OK) else str(given), pos, ori


def _text(status: object) -> str:
    """A solver's status as the batch judge reads it (``astype(str)``: bytes decoded)."""
    return status.decode() if isinstance(status, bytes) else str(status)


def _arrays_of_one(
    one: tuple[bool, str, float, float],
) -> tuple[NDArray[np.bool_], NDArray[np.str_], NDArray[np.float64], NDArray[np.float64]]:
    """:func:`_judge_one`'s verdict as :func:`judge`'s arrays of shape (1,)."""
    return np.array([one[0]]), np.array([one[1]]), np.array([one[2]]), np.array([one[3]])


def check_tolerance(name: str, value: object) -> float:
    """``value`` as a positive finite float, or :class:`InvalidInputError` naming ``name``."""
    if type(value) is float and 0.0 < value < math.inf:
        return value
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not (math.isfinite(value) and float(value) > 0)
    ):
        raise InvalidInputError(name, "a positive finite number", repr(value))
    return float(value)


def check_solver_options(method: str, options: Mapping[str, Any]) -> None:
    """Refuse unknown or bad solver options before anything runs.

    Names are checked against the solver's signature, values by the solver module's
    ``check_options(options)`` when it defines one.

    Raises:
        UnknownSolverError: ``method`` is not registered.
        InvalidInputError: ``options`` is not a mapping, names an unknown option, or holds a
            value its solver refuses.
    """
    spec = solver_spec(method)
    if not isinstance(options, Mapping):
        raise InvalidInputError(f"options of method '{method}'", "a mapping name → value",
                                type(options).__name__)  # fmt: skip
    _check_options(spec, options)
    if spec.check is not None:
        spec.check(options)


def solver_options(method: str) -> dict[str, Any]:
    """Keyword-only tuning options of a registered solver and their defaults."""
    return dict(solver_spec(method).options)


def _check_options(spec: SolverSpec, options: Mapping[str, Any]) -> None:
    unknown = sorted(set(options) - set(spec.options))
    if unknown:
        raise InvalidInputError(
            unknown[0],
            f"an option of method '{spec.name}' ({', '.join(spec.options) or 'none'})",
            "an unknown option",
        )


def solve(
    arm: Arm,
    targets: ArrayLike,
    method: str = "analytic",
    *,
    position_tolerance: float = POSITION_TOLERANCE,
    orientation_tolerance: float = ORIENTATION_TOLERANCE,
    **options: Any,
) -> IKResult:
    """Solve IK for N targets with a registered solver and judge it by Pinocchio FK.

    Args:
        arm: the arm (from :func:`arm_ik.load_arm`).
        targets: tip poses in the arm's frame (``transform_tip_to_root``, or to its
            ``world_frame`` for an arm with a ``base``), shape (4, 4) or (N, 4, 4), real;
            a single pose is the batch call with N = 1.
        method: a name in :data:`arm_ik.solvers.SOLVERS`.
        position_tolerance: success tolerance [m].
        orientation_tolerance: success tolerance [rad].
        **options: keyword-only tuning options of the solver. A solver with options named
            ``position_tolerance`` / ``orientation_tolerance`` receives the two above.

    Returns:
        The :class:`IKResult`, always with a leading N axis.

    Raises:
        UnknownSolverError: ``method`` is not registered.
        InvalidInputError, InvalidPoseError: a bad arm, targets, tolerance or option.
    """
    if not isinstance(arm, Arm):
        raise InvalidInputError("arm", "an arm_ik.Arm (from arm_ik.load_arm)",
                                f"{type(arm).__name__} {arm!r:.60}")  # fmt: skip
    spec = solver_spec(method)
    position_tolerance = check_tolerance("position_tolerance", position_tolerance)
    orientation_tolerance = check_tolerance("orientation_tolerance", orientation_tolerance)
    if options:  # names and values; nothing to check without any
        check_solver_options(method, options)
    # A solver that takes the judge's tolerances (to aim its closest configuration) gets them.
    tolerances = {"position_tolerance": position_tolerance,
                  "orientation_tolerance": orientation_tolerance}  # fmt: skip
    options = {**{k: tolerances[k] for k in spec.judged}, **options}
    poses, _ = as_poses(targets)
    root, poses_root = arm.in_root(), arm.to_root(poses)
    start = time.perf_counter()
    raw = spec.function(root, poses_root, **options)
    elapsed = time.perf_counter() - start
    _check_raw(method, raw, poses.shape[0])
    q = readonly(np.array(raw.q, dtype=np.float64))
    if q.shape[0] == 1:  # judge() of one target, without its wrapping
        success, status, pos, ori = _arrays_of_one(_judge_one(
            root, poses_root[0], q[0], _text(raw.status[0]), position_tolerance,
            orientation_tolerance))  # fmt: skip
    else:
        success, status, pos, ori = judge(
            root, poses_root, q, raw.status,
            position_tolerance=position_tolerance, orientation_tolerance=orientation_tolerance,
        )  # fmt: skip
    details = {k: readonly(np.asarray(v)) for k, v in raw.details.items()}
    details["wall_time"] = readonly(np.array(elapsed))
    return IKResult(
        method=method,
        q=q,
        success=readonly(success),
        status=readonly(status),
        position_error=readonly(pos),
        orientation_error=readonly(ori),
        solve_time=readonly(np.array(raw.solve_time, dtype=np.float64)),
        iterations=readonly(np.array(raw.iterations, dtype=np.int64)),
        details=details,
    )


def _check_raw(method: str, raw: object, n: int) -> None:
    """A solver's answer must be a :class:`RawSolution` with a leading N axis everywhere."""
    if not isinstance(raw, RawSolution):
        raise ArmIKError(f"solver '{method}' returned a {type(raw).__name__}, not a RawSolution")
    for name, shape in (("q", (n, 7)), ("status", (n,)), ("solve_time", (n,)),
                        ("iterations", (n,))):  # fmt: skip
        value = getattr(raw, name)
        got = value.shape if type(value) is np.ndarray else np.shape(value)
        if got != shape:
            raise ArmIKError(f"solver '{method}' returned {name} of shape {got}, not {shape}")
