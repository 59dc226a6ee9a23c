"""One part of a sweep: its fingerprint, its file, and the task that solves and writes it.

A part is (target set, part index, solver): ``part_size`` consecutive targets of one set,
solved by one solver. :func:`solve_part` is the task a worker runs, in this process or on a
Dask worker (:mod:`arm_ik.cluster`): it solves the part's targets, builds its rows of
``results.parquet`` and writes them to ``parts/`` under the integrity rules
(:func:`~arm_ik.sweep.integrity.write_parquet`: atomic, with the part's fingerprint). It
returns a small :class:`PartOutcome`; the client then reads the file back and verifies it
before using it, so a part is used only from the store, wherever it was computed.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from arm_ik.cluster import ArmRef, resolve_arm
from arm_ik.exceptions import ArmIKError, NotSRSError, SweepError, UnsupportedArmError
from arm_ik.solve import solve
from arm_ik.sweep import integrity
from arm_ik.sweep.targets import TargetSet


def part_name(kind: str, index: int, solver: str) -> str:
    """File name of a part in ``parts/``, e.g. ``joint-00003-dls.parquet``."""
    return f"{kind}-{index:05d}-{solver}.parquet"


def part_fingerprint(
    sweep_fingerprint: str, ts: TargetSet, start: int, stop: int, solver: str
) -> str:
    """Fingerprint of one part: the sweep's, the part's identity and its targets' bytes."""
    return integrity.fingerprint(
        sweep_fingerprint, "part", ts.kind, start, stop, solver,
        np.asarray(ts.poses[start:stop]), np.arange(start, stop, dtype=np.int64),
    )  # fmt: skip


@dataclass(frozen=True)
class PartTask:
    """Everything a worker needs to solve and write one part (it pickles).

    Attributes:
        path: the part's file (absolute; on a file system the workers share).
        fingerprint: the part's :func:`part_fingerprint`.
        arm: the arm seen from its root, or its spec on a worker.
        arm_name: the arm's name, for messages.
        solver: registered solver name.
        poses: the part's targets in the root frame, shape (n, 4, 4).
        columns: the part's target columns (:meth:`TargetSet.columns`), each of length n.
        position_tolerance: success tolerance [m].
        orientation_tolerance: success tolerance [rad].
        options: the solver's keyword options.
    """

    path: str
    fingerprint: str
    arm: ArmRef
    arm_name: str
    solver: str
    poses: NDArray[np.float64]
    columns: Mapping[str, Any]
    position_tolerance: float
    orientation_tolerance: float
    options: Mapping[str, Any]


@dataclass(frozen=True)
class PartOutcome:
    """What :func:`solve_part` sends back.

    Attributes:
        rows: rows written (0 when skipped).
        seconds: wall time of the task on its worker [s].
        skipped: why the solver does not apply to this arm, or ``None`` (the part is written).
    """

    rows: int
    seconds: float
    skipped: str | None = None


def solve_part(task: PartTask) -> PartOutcome:
    """Solve one part and write it (the task run by a worker).

    Raises:
        SweepError: the solver failed on this arm (other than not applying to it).
        OutputError: the part cannot be written.
    """
    start = time.perf_counter()
    arm = resolve_arm(task.arm)
    try:
        table = part_table(arm, task)
    except (UnsupportedArmError, NotSRSError) as err:  # the solver does not apply
        return PartOutcome(0, time.perf_counter() - start, str(err))
    integrity.write_parquet(task.path, table, task.fingerprint)
    return PartOutcome(table.num_rows, time.perf_counter() - start)


def part_table(arm: Any, task: PartTask) -> pa.Table:
    """The part's rows of ``results.parquet`` (see :data:`arm_ik.sweep.run.RESULT_COLUMNS`).

    Raises:
        UnsupportedArmError, NotSRSError: the solver does not apply to this arm.
        SweepError: the solver failed otherwise.
    """
    try:
        res = solve(
            arm,
            task.poses,
            task.solver,
            position_tolerance=task.position_tolerance,
            orientation_tolerance=task.orientation_tolerance,
            **task.options,
        )
    except (UnsupportedArmError, NotSRSError):
        raise
    except ArmIKError as err:
        raise SweepError(
            f"solver '{task.solver}' failed on model '{task.arm_name}': {err} "
            "(leave it out with --solvers)"
        ) from None
    q = np.asarray(res.q)
    violation = np.maximum(np.maximum(arm.lower - q, q - arm.upper), 0.0).max(axis=1)
    n = q.shape[0]
    cols: dict[str, Any] = {
        "solver": [task.solver] * n,
        "success": res.success,
        "status": res.status.tolist(),
        "position_error": res.position_error,
        "orientation_error": res.orientation_error,
        "solve_time": res.solve_time,
        "iterations": res.iterations,
        "joint_limit_violation": violation,
    }
    cols.update({f"q_{i}": q[:, i] for i in range(7)})
    cols.update(task.columns)
    return pa.table(cols)


def part_path(parts: Path, kind: str, index: int, solver: str) -> Path:
    """Absolute path of a part file in the ``parts/`` directory ``parts``."""
    return parts.absolute() / part_name(kind, index, solver)
