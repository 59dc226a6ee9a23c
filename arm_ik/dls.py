r"""Damped-least-squares IK: Pinocchio's closed-loop IK (CLIK) example, as the numerical baseline.

Each iteration follows Pinocchio's documented ``inverse-kinematics.py`` example, with the tip
frame in place of the example's joint and the root frame as Pinocchio's world:

.. math::

    {}^{i}M_{d} = ({}^{o}M_{i})^{-1}\,{}^{o}M_{d}, \qquad
    e = \log_6({}^{i}M_{d}), \qquad
    J = -J_{\log_6}\big(({}^{i}M_{d})^{-1}\big)\, {}^{i}J_{i}(q),

.. math::

    v = -J^\top (J J^\top + \lambda I_6)^{-1} e, \qquad
    q \leftarrow \mathrm{integrate}(q, \Delta t\, v),

stopping when ``‖e‖ < tolerance``. Everything Lie-group is Pinocchio's (``log6``, ``Jlog6``,
``integrate``, the ``LOCAL`` frame Jacobian). On top of the example, each optional: a cap on
the joint change per step, joint limits kept after each step (clipping, and a clamping loop
that re-solves the step without the joints pushed against a limit), attempts that end when
they stall, random restarts within the limits, a wall-clock budget per target; the best
configuration seen is returned when the target is not reached.

Two presets: ``"doc"`` is the example verbatim (``IT_MAX = 1000``, ``DT = 0.1``,
``damp = 1e-12``, ``eps = 1e-4``, neutral seed, no limits); ``"tuned"`` (the default) is the
strongest DLS measured in ``docs/benchmarks.md`` (one change at a time): full steps,
``λ = 1e-6``, steps capped at 1 rad, the clamping loop, attempts ended when ``‖e‖`` has not
halved in 5 steps, and random restarts within a 5 ms budget.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from arm_ik.batch import map_targets, target_rng
from arm_ik.cluster import IN_PROCESS, ClusterSpec, Executor
from arm_ik.dh import real_array
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.numeric import TWO_PI
from arm_ik.solve import STATUS_OK, RawSolution

STATUS_MAX_ITERATIONS = "max_iterations"
"""Every attempt used its iterations without reaching the tolerance."""
STATUS_STALLED = "stalled"
"""The last attempt stopped making progress (see ``stall_iterations``)."""
STATUS_TIME_BUDGET = "time_budget"
"""The time budget ran out before the tolerance was reached."""

STALL_FACTOR = 0.5
"""An attempt progresses while ``‖e‖`` keeps falling below this fraction of its last mark."""

JOINT_LIMIT_MODES = ("freeze", "clip", "none")
SEED_MODES = ("mid", "neutral")


@dataclass(frozen=True)
class DLSOptions:
    """Tuning of the DLS solver (validated on creation).

    Attributes:
        damping: λ added to the diagonal of ``J Jᵀ`` [m² or rad², mixed as in ``log6``].
        step_size: Δt, the fraction of the DLS step taken each iteration.
        tolerance: stop when ``‖log6(current⁻¹ target)‖`` falls below it [m, rad].
        max_iterations: steps per attempt (the example's ``IT_MAX``).
        stall_iterations: end an attempt (and restart) when ``‖e‖`` has not halved in this
            many steps; 0 for never.
        max_step: largest joint change per step, ``max |Δq_j|`` [rad]; longer DLS steps are
            scaled down (``inf`` for none).
        joint_limits: ``"clip"``: after every step, move each joint outside its limits by
            ±2π when that lands inside them (same pose), else clip it; ``"freeze"``: clip,
            and also drop from the step the joints that sit on a limit and would be pushed
            past it (see :func:`_freeze_blocked`); or ``"none"``.
        seed: default start when no ``q0`` is given: ``"mid"`` (middle of the limits) or
            ``"neutral"`` (``pin.neutral``, all zeros).
        restarts: random restarts allowed after the first attempt fails.
        time_budget: wall-clock budget per target, all attempts included [s]; ``inf`` for none.
        rng_seed: seed of the restart RNG, combined with the target index.
    """

    damping: float = 1e-6
    step_size: float = 1.0
    tolerance: float = 5e-6
    max_iterations: int = 100
    stall_iterations: int = 5
    max_step: float = 1.0
    joint_limits: str = "freeze"
    seed: str = "mid"
    restarts: int = 500
    time_budget: float = 5e-3
    rng_seed: int = 0

    def __post_init__(self) -> None:
        # Finite: damping, step_size, tolerance; positive infinity means "none": max_step,
        # time_budget.
        reals = {"damping": False, "step_size": False, "tolerance": False, "max_step": True,
                 "time_budget": True}  # fmt: skip
        for name, inf_ok in reals.items():
            value = getattr(self, name)
            ok = (
                not isinstance(value, bool)
                and isinstance(value, numbers.Real)
                and (float(value) > 0)
            )
            if not ok or math.isnan(value) or (math.isinf(value) and not inf_ok):
                kind = "a positive number or math.inf (none)" if inf_ok else (
                    "a positive finite number")  # fmt: skip
                raise InvalidInputError(name, kind, repr(value))
        counts = {"max_iterations": self.max_iterations, "restarts": self.restarts,
                  "stall_iterations": self.stall_iterations, "rng_seed": self.rng_seed}  # fmt: skip
        for name, count in counts.items():
            if not isinstance(count, (int, np.integer)) or isinstance(count, bool) or count < 0:
                raise InvalidInputError(name, "a non-negative integer", repr(count))
        if not isinstance(self.joint_limits, str) or self.joint_limits not in JOINT_LIMIT_MODES:
            raise InvalidInputError("joint_limits", f"one of {JOINT_LIMIT_MODES}",
                                    repr(self.joint_limits))  # fmt: skip
        if not isinstance(self.seed, str) or self.seed not in SEED_MODES:
            raise InvalidInputError("seed", f"one of {SEED_MODES}", repr(self.seed))


PRESETS: dict[str, DLSOptions] = {
    "doc": DLSOptions(damping=1e-12, step_size=0.1, tolerance=1e-4, max_iterations=1000,
                      stall_iterations=0, max_step=math.inf, joint_limits="none",
                      seed="neutral", restarts=0, time_budget=math.inf),
    "tuned": DLSOptions(),
}  # fmt: skip
"""Named option sets; ``"doc"`` is Pinocchio's example verbatim, ``"tuned"`` the default."""


_OPTION_NAMES = frozenset(f.name for f in dataclasses.fields(DLSOptions))


def dls_options(preset: str = "tuned", **overrides: Any) -> DLSOptions:
    """A preset with some fields replaced (``None`` values keep the preset's).

    Raises:
        InvalidInputError: unknown preset or option name, or an invalid value.
    """
    if not isinstance(preset, str) or preset not in PRESETS:
        raise InvalidInputError("preset", f"one of {sorted(PRESETS)}", repr(preset))
    unknown = sorted(set(overrides) - _OPTION_NAMES)
    if unknown:
        raise InvalidInputError("options", f"DLS options among {sorted(_OPTION_NAMES)}",
                                str(unknown))  # fmt: skip
    given = {k: v for k, v in overrides.items() if v is not None}
    # The presets are checked once, when built: re-checking them costs ~10 µs a call.
    return dataclasses.replace(PRESETS[preset], **given) if given else PRESETS[preset]


def check_options(options: Mapping[str, Any]) -> None:
    """Refuse bad values among the keyword options of :func:`solve_dls`, before it runs.

    :func:`arm_ik.solve` and sweeps call it (see :func:`arm_ik.solve.check_solver_options`);
    the shape of ``q0`` is checked against the targets when solving.

    Raises:
        InvalidInputError: naming the option.
    """
    given = dict(options)
    preset = given.pop("preset", "tuned")
    q0 = given.pop("q0", None)
    workers = given.pop("workers", 1)
    cluster = given.pop("cluster", None)
    progress = given.pop("progress", False)
    dls_options(preset, **given)
    if q0 is not None:
        real_array(q0, "q0", "joint angles [rad] of shape (7,) or (N, 7)")
    _cluster(workers, cluster)
    if not isinstance(progress, (bool, np.bool_)):
        raise InvalidInputError("progress", "True or False", repr(progress))


def _cluster(workers: int, cluster: ClusterSpec | Executor | None) -> ClusterSpec | Executor:
    """Where the targets are solved: ``cluster``, else ``workers`` (1: in this process)."""
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InvalidInputError("workers", "a positive integer", repr(workers))
    if cluster is None:
        return IN_PROCESS if workers == 1 else ClusterSpec(workers=int(workers))
    if not isinstance(cluster, (ClusterSpec, Executor)):
        raise InvalidInputError("cluster", "an arm_ik.cluster.ClusterSpec or Executor, or None",
                                repr(cluster))  # fmt: skip
    if workers != 1:
        raise InvalidInputError("workers", "1 (the default) together with cluster=",
                                repr(workers))  # fmt: skip
    return cluster


class _Limits:
    """Joint limits as Python floats: the per-step checks are scalar, and faster so."""

    def __init__(self, lower: NDArray[np.float64], upper: NDArray[np.float64]) -> None:
        self.lower = lower
        self.upper = upper
        self.pairs = list(zip(lower.tolist(), upper.tolist(), strict=True))

    def project(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each joint outside its limits: its 2π-equivalent inside them if any, else the bound."""
        out = q
        for j, (x, (lo, up)) in enumerate(zip(q.tolist(), self.pairs, strict=True)):
            if x < lo or x > up:
                if out is q:
                    out = q.copy()
                # The smallest angle >= lo equal to x modulo 2π: the same joint rotation.
                wrapped = lo + (x - lo) % TWO_PI
                out[j] = wrapped if wrapped <= up else (lo if x < lo else up)
        return out

    def blocked(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> list[int]:
        """Joints that sit on a limit and that ``v`` pushes past it."""
        moves = zip(q.tolist(), v.tolist(), self.pairs, strict=True)
        return [j for j, (x, dx, (lo, up)) in enumerate(moves)
                if (x <= lo and dx < 0.0) or (x >= up and dx > 0.0)]  # fmt: skip


@functools.cache
def _posv() -> Any:
    """LAPACK ``posv`` for 6×6 systems (SciPy is imported on the first DLS solve, not before)."""
    from scipy.linalg import lapack

    return lapack.get_lapack_funcs("posv", (np.empty((6, 6)),))


def _dls_step(
    jac: NDArray[np.float64], err: NDArray[np.float64], damp_eye: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``Jᵀ (J Jᵀ + λI)⁻¹ e`` by a Cholesky solve (LAPACK ``posv``: no NumPy call overhead)."""
    gram = jac @ jac.T + damp_eye
    _, x, info = _posv()(gram, err)
    if info != 0:  # not numerically positive definite (λ ≈ 0 at a singularity)
        x = np.linalg.lstsq(gram, err, rcond=None)[0]
    return jac.T @ x


def _freeze_blocked(
    q: NDArray[np.float64], v: NDArray[np.float64], jac: NDArray[np.float64],
    err: NDArray[np.float64], limits: _Limits, damp_eye: NDArray[np.float64],
    step_size: float,
) -> NDArray[np.float64]:  # fmt: skip
    """Re-solve the DLS step without the joints that sit on a limit and are pushed past it.

    Clipping alone stalls: the blocked joint's share of the step is lost every iteration.
    Zeroing its Jacobian column hands that share to the free joints (a clamping loop); it is
    repeated until no further joint is blocked, at most once per joint.
    """
    blocked = limits.blocked(q, v)
    if not blocked:
        return v
    free = np.ones(q.shape[0])
    for _ in range(q.shape[0]):
        free[blocked] = 0.0
        v = -step_size * _dls_step(jac * free, err, damp_eye)
        blocked = limits.blocked(q, v)  # frozen joints have v = 0 and never reappear
        if not blocked:
            break
    return v


def _solve_one(
    arm: Arm, target: pin.SE3, q_start: NDArray[np.float64], opts: DLSOptions, index: int,
) -> tuple[NDArray[np.float64], str, int, int, float]:  # fmt: skip
    """One target (number ``index``): attempts from ``q_start`` then random restarts.

    The restarts draw from :func:`~arm_ik.batch.target_rng` of ``(rng_seed, index)``, made at
    the first restart (it costs ~9 µs, as much as a few steps).

    Returns:
        ``(best q, status, steps taken, attempts, best ‖e‖)``.
    """
    model, data, fid = arm.model, arm.data, arm.tip_frame_id
    clip = opts.joint_limits in ("clip", "freeze")
    freeze = opts.joint_limits == "freeze"
    limit_step = math.isfinite(opts.max_step)
    limits = _Limits(arm.lower, arm.upper)
    damp_eye = opts.damping * np.eye(6)
    stall = opts.stall_iterations if opts.stall_iterations > 0 else opts.max_iterations + 1
    deadline = time.perf_counter() + opts.time_budget
    q = limits.project(q_start) if clip else q_start.copy()
    best_q, best_err = q.copy(), math.inf
    steps, ended = 0, STATUS_MAX_ITERATIONS
    rng = None
    for attempt in range(1, opts.restarts + 2):
        if attempt > 1:
            rng = target_rng(opts.rng_seed, index) if rng is None else rng
            q = rng.uniform(limits.lower, limits.upper)
        mark_err, mark_i = math.inf, 0
        for i in range(opts.max_iterations + 1):
            pin.computeJointJacobians(model, data, q)
            current_to_target = pin.updateFramePlacement(model, data, fid).actInv(target)
            err = pin.log6(current_to_target).vector
            err_norm = math.sqrt(err @ err)
            if err_norm < best_err:
                best_q, best_err = q, err_norm
            if err_norm < opts.tolerance:
                return best_q, STATUS_OK, steps, attempt, best_err
            if err_norm < STALL_FACTOR * mark_err:
                mark_err, mark_i = err_norm, i
            if i == opts.max_iterations:
                ended = STATUS_MAX_ITERATIONS
                break
            if i - mark_i >= stall:
                ended = STATUS_STALLED
                break
            if time.perf_counter() > deadline:
                return best_q, STATUS_TIME_BUDGET, steps, attempt, best_err
            jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL)
            jac = -pin.Jlog6(current_to_target.inverse()) @ jac
            v = -opts.step_size * _dls_step(jac, err, damp_eye)
            if freeze:
                v = _freeze_blocked(q, v, jac, err, limits, damp_eye, opts.step_size)
            if limit_step:
                largest = max(map(abs, v.tolist()))
                if largest > opts.max_step:
                    v *= opts.max_step / largest
            q = pin.integrate(model, q, v)
            if clip:
                q = limits.project(q)
            steps += 1
    return best_q, ended, steps, opts.restarts + 1, best_err


def _solve_task(
    arm: Arm, targets: NDArray[np.float64], q0: NDArray[np.float64],
    indices: NDArray[np.int64], *, options: DLSOptions,
) -> dict[str, NDArray[Any]]:  # fmt: skip
    n = targets.shape[0]
    out: dict[str, NDArray[Any]] = {
        "q": np.empty((n, 7)), "status": np.empty(n, dtype=object),
        "solve_time": np.empty(n), "iterations": np.empty(n, dtype=np.int64),
        "attempts": np.empty(n, dtype=np.int64), "error": np.empty(n),
    }  # fmt: skip
    # The one-time imports of a process (SciPy's LAPACK ~0.3 s, numpy.random ~5 ms) happen
    # here, not inside the first target's time budget.
    _posv()
    if options.restarts:
        import numpy.random  # noqa: F401
    for k in range(n):
        start = time.perf_counter()
        result = _solve_one(arm, pin.SE3(targets[k]), q0[k], options, int(indices[k]))
        out["solve_time"][k] = time.perf_counter() - start
        out["q"][k], out["status"][k], out["iterations"][k], out["attempts"][k], out["error"][k] = (
            result
        )
    return out


def _seeds(arm: Arm, q0: ArrayLike | None, n: int, opts: DLSOptions) -> NDArray[np.float64]:
    if q0 is None:
        start = arm.q_mid if opts.seed == "mid" else pin.neutral(arm.model)
        return np.tile(np.asarray(start, dtype=np.float64), (n, 1))
    seeds, single = arm.check_q(q0, name="q0")
    if single:
        return np.tile(seeds[0], (n, 1))
    if seeds.shape[0] != n:
        raise InvalidInputError("q0", f"shape (7,) or ({n}, 7), one seed per target",
                                f"shape {seeds.shape}")  # fmt: skip
    return seeds


def solve_dls(
    arm: Arm,
    targets: NDArray[np.float64],
    *,
    preset: str = "tuned",
    q0: ArrayLike | None = None,
    damping: float | None = None,
    step_size: float | None = None,
    tolerance: float | None = None,
    max_iterations: int | None = None,
    stall_iterations: int | None = None,
    max_step: float | None = None,
    joint_limits: str | None = None,
    restarts: int | None = None,
    rng_seed: int | None = None,
    time_budget: float | None = None,
    workers: int = 1,
    cluster: ClusterSpec | Executor | None = None,
    progress: bool = False,
) -> RawSolution:
    """Solve IK by damped least squares for N targets (``method="dls"`` of :func:`solve`).

    Options left at ``None`` take the preset's value (see :class:`DLSOptions`).

    Args:
        arm: the arm.
        targets: validated ``transform_tip_to_root`` poses, shape (N, 4, 4).
        preset: ``"tuned"`` (default) or ``"doc"`` (Pinocchio's example verbatim).
        q0: seed configuration [rad], shape (7,) or (N, 7); default per the preset's ``seed``.
        damping: λ.
        step_size: Δt.
        tolerance: stopping threshold on ``‖log6‖`` [m, rad]; keep it below the judge's.
        max_iterations: steps per attempt.
        stall_iterations: restart when ``‖e‖`` has not halved in this many steps (0: never).
        max_step: largest joint change per step [rad]; ``math.inf`` for none.
        joint_limits: ``"freeze"`` (clip and clamp), ``"clip"`` or ``"none"``.
        restarts: random restarts after a failed attempt.
        rng_seed: restart RNG seed (the RNG of target i is seeded by ``(rng_seed, i)``).
        time_budget: per target [s]; ``math.inf`` for none. Results are reproducible for any
            worker count only when the budget is not what stops the solver.
        workers: 1 solves in this process; N > 1 on a local Dask cluster of N worker
            processes started for this call (:mod:`arm_ik.cluster`). Results do not depend
            on it.
        cluster: where to solve instead of ``workers``: an
            :class:`~arm_ik.cluster.ClusterSpec` (e.g. ``ClusterSpec(scheduler="tcp://…")``)
            or an open :class:`~arm_ik.cluster.Executor`, shared between calls.
        progress: show a tqdm progress bar.

    Returns:
        ``RawSolution`` with the best ``q`` found per target, status ``"ok"``,
        ``"max_iterations"``, ``"stalled"`` (how the last attempt ended) or ``"time_budget"``,
        and details ``attempts`` and ``error`` (best ``‖log6‖``).
    """
    opts = dls_options(preset, damping=damping, step_size=step_size, tolerance=tolerance,
                       max_iterations=max_iterations, stall_iterations=stall_iterations,
                       max_step=max_step, joint_limits=joint_limits, restarts=restarts,
                       rng_seed=rng_seed, time_budget=time_budget)  # fmt: skip
    n = targets.shape[0]
    out = map_targets(arm, _solve_task, np.asarray(targets), _seeds(arm, q0, n, opts),
                      {"options": opts}, cluster=_cluster(workers, cluster), progress=progress,
                      description=f"dls[{preset}] {arm.name}")  # fmt: skip
    return RawSolution(
        q=out["q"],
        status=out["status"].astype(str),
        solve_time=out["solve_time"],
        iterations=out["iterations"],
        details={"attempts": out["attempts"], "error": out["error"]},
    )
