"""Batch runner: a per-target solver over many targets, in tasks, here or on a Dask cluster.

A solver hands :func:`map_targets` a module-level function that solves a contiguous task of
targets given their global indices; every random choice it makes must come from an RNG seeded
by ``(seed, target index)`` (see :func:`target_rng`), so the result does not depend on how the
targets are split into tasks nor on where the tasks run. The tasks run where a
:class:`~arm_ik.cluster.ClusterSpec` says (:mod:`arm_ik.cluster`): in this process by default,
or on Dask workers, which rebuild the arm from its :class:`~arm_ik.cluster.ArmSpec` once each;
the outputs are put back in target order.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.cluster import (
    IN_PROCESS,
    ArmRef,
    ClusterSpec,
    Executor,
    arm_ref,
    open_executor,
    resolve_arm,
)
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm

TASK_SIZE = 64
"""Targets per task: large enough to hide a task's overhead on a cluster (docs/scaling.md)."""

TaskFunction = Callable[..., dict[str, NDArray[Any]]]
"""``fn(arm, targets (n,4,4), q0 (n,7), indices (n,), **payload) -> {name: (n, ...) array}``."""


def target_rng(seed: int, index: int) -> np.random.Generator:
    """The RNG of target ``index``: independent of the worker count and of the split into tasks."""
    return np.random.default_rng([seed, index])


def _run_task(
    fn: TaskFunction,
    arm: ArmRef,
    targets: NDArray[np.float64],
    q0: NDArray[np.float64],
    indices: NDArray[np.int64],
    payload: dict[str, Any],
) -> dict[str, NDArray[Any]]:
    return fn(resolve_arm(arm), targets, q0, indices, **payload)


def _tasks(n: int, size: int) -> Iterator[slice]:
    for start in range(0, n, size):
        yield slice(start, min(start + size, n))


class _NoProgress:
    def __enter__(self) -> _NoProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def update(self, n: int) -> None:
        return None


def _progress(show: bool, total: int, description: str) -> Any:
    """A tqdm bar in targets, or a stand-in that does nothing (a disabled bar costs ~9 µs)."""
    if not show:
        return _NoProgress()
    from tqdm import tqdm  # only when shown: keeps ``import arm_ik`` light

    return tqdm(total=total, desc=description, unit="target")


def map_targets(
    arm: Arm,
    fn: TaskFunction,
    targets: NDArray[np.float64],
    q0: NDArray[np.float64],
    payload: dict[str, Any],
    *,
    cluster: ClusterSpec | Executor = IN_PROCESS,
    progress: bool = False,
    task_size: int = TASK_SIZE,
    description: str = "IK",
) -> dict[str, NDArray[Any]]:
    """Run ``fn`` over all targets in tasks and concatenate its outputs in target order.

    Args:
        arm: the arm (used as it is in this process; rebuilt from its spec on workers).
        fn: a module-level (picklable) task solver, see :data:`TaskFunction`.
        targets: target poses, shape (N, 4, 4).
        q0: seed configurations [rad], shape (N, 7).
        payload: keyword arguments passed to every ``fn`` call (must pickle for a cluster).
        cluster: where the tasks run: a :class:`~arm_ik.cluster.ClusterSpec` (opened and
            closed here) or an open :class:`~arm_ik.cluster.Executor` (left open).
        progress: show a tqdm progress bar (in targets).
        task_size: targets per task.
        description: label of the progress bar.

    Returns:
        ``fn``'s outputs, each concatenated along the target axis to a leading N.

    Raises:
        InvalidInputError: ``task_size`` is not a positive integer.
        ClusterError: the cluster cannot be reached, or a task kept killing its workers.
    """
    if isinstance(task_size, bool) or not isinstance(task_size, (int, np.integer)) or (
        task_size < 1
    ):  # fmt: skip
        raise InvalidInputError("task_size", "a positive integer", repr(task_size))
    n = targets.shape[0]
    indices = np.arange(n, dtype=np.int64)
    if n <= task_size and not progress and isinstance(cluster, ClusterSpec) and (
        cluster.in_process
    ):  # fmt: skip
        # One task here (a target per call): the task itself, without the executor's machinery.
        return fn(arm, targets, q0, indices, **payload)
    slices = list(_tasks(n, int(task_size)))
    parts: list[dict[str, NDArray[Any]] | None] = [None] * len(slices)
    with open_executor(cluster) as executor, _progress(progress, n, description) as bar:
        ref = arm_ref(arm, executor)
        tasks = ((fn, ref, targets[s], q0[s], indices[s], payload) for s in slices)
        for i, out in executor.run(_run_task, tasks, name="targets"):
            parts[i] = out
            bar.update(slices[i].stop - slices[i].start)
    done = [p for p in parts if p is not None]
    return {key: np.concatenate([p[key] for p in done]) for key in done[0]}
