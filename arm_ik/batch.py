"""Batch runner: a per-target solver over many targets, in one or two processes.

A solver hands :func:`map_targets` a module-level function that solves a contiguous task of
targets given their global indices; every random choice it makes must come from an RNG seeded
by ``(seed, target index)`` (see :func:`target_rng`), so the result does not depend on how the
targets are split between workers. Worker processes rebuild the arm from its URDF text once
each (Pinocchio objects are not shipped; the spec is), and the tasks come back in order.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.dh import DHTable
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm, arm_from_urdf_text

TASK_SIZE = 64
"""Targets per task sent to a worker: large enough to hide the inter-process overhead."""

TaskFunction = Callable[..., dict[str, NDArray[Any]]]
"""``fn(arm, targets (n,4,4), q0 (n,7), indices (n,), **payload) -> {name: (n, ...) array}``."""


@dataclass(frozen=True)
class ArmSpec:
    """What a worker process needs to rebuild an :class:`~arm_ik.model.Arm`.

    Attributes:
        urdf: URDF text of the full model.
        name: the arm's name.
        source: where the arm came from.
        root: root frame in the full URDF (``"universe"`` for the model's world).
        tip: tip frame.
        dh: the DH table, if the arm was built from one.
        base: the arm's ``transform_root_to_world``, shape (4, 4).
        world_frame: the name of that world frame.
    """

    urdf: str
    name: str
    source: str
    root: str
    tip: str
    dh: DHTable | None
    base: NDArray[np.float64] | None = None
    world_frame: str | None = None

    @classmethod
    def of(cls, arm: Arm) -> ArmSpec:
        """The spec of ``arm``."""
        return cls(arm.urdf, arm.name, arm.source, arm.root_frame, arm.tip_frame, arm.dh,
                   arm.base, arm.world_frame)  # fmt: skip

    def build(self) -> Arm:
        """Rebuild the arm (same URDF, root, tip and base, hence the same Pinocchio model)."""
        arm = arm_from_urdf_text(self.urdf, name=self.name, source=self.source,
                                 root=self.root, tip=self.tip, dh=self.dh)  # fmt: skip
        return dataclasses.replace(arm, base=self.base, world_frame=self.world_frame)


def target_rng(seed: int, index: int) -> np.random.Generator:
    """The RNG of target ``index``: independent of the worker count and of the split into tasks."""
    return np.random.default_rng([seed, index])


_WORKER_ARM: Arm | None = None


def _init_worker(spec: ArmSpec) -> None:
    global _WORKER_ARM
    _WORKER_ARM = spec.build()


def _run_task(
    fn: TaskFunction,
    targets: NDArray[np.float64],
    q0: NDArray[np.float64],
    indices: NDArray[np.int64],
    payload: dict[str, Any],
) -> dict[str, NDArray[Any]]:
    assert _WORKER_ARM is not None, "worker not initialised"
    return fn(_WORKER_ARM, targets, q0, indices, **payload)


def _context() -> multiprocessing.context.BaseContext:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else "spawn")


def _tasks(n: int, size: int) -> Iterator[slice]:
    for start in range(0, n, size):
        yield slice(start, min(start + size, n))


def map_targets(
    arm: Arm,
    fn: TaskFunction,
    targets: NDArray[np.float64],
    q0: NDArray[np.float64],
    payload: dict[str, Any],
    *,
    workers: int = 1,
    progress: bool = False,
    task_size: int = TASK_SIZE,
    description: str = "IK",
) -> dict[str, NDArray[Any]]:
    """Run ``fn`` over all targets in tasks and concatenate its outputs in target order.

    Args:
        arm: the arm (used directly with one worker; rebuilt from :class:`ArmSpec` in each
            worker process otherwise).
        fn: a module-level (picklable) task solver, see :data:`TaskFunction`.
        targets: target poses, shape (N, 4, 4).
        q0: seed configurations [rad], shape (N, 7).
        payload: keyword arguments passed to every ``fn`` call (must pickle).
        workers: number of processes: 1 runs in this process, 2 or more use a process pool.
        progress: show a tqdm progress bar (in targets).
        task_size: targets per task.
        description: label of the progress bar.

    Returns:
        ``fn``'s outputs, each concatenated along the target axis to a leading N.

    Raises:
        InvalidInputError: ``workers`` or ``task_size`` is not a positive integer.
    """
    for name, value in (("workers", workers), ("task_size", task_size)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InvalidInputError(name, "a positive integer", repr(value))
    n = targets.shape[0]
    indices = np.arange(n, dtype=np.int64)
    slices = list(_tasks(n, int(task_size)))
    from tqdm import tqdm  # only when solving: keeps ``import arm_ik`` light

    parts: list[dict[str, NDArray[Any]]] = []
    if workers == 1:
        with tqdm(total=n, desc=description, unit="target", disable=not progress) as bar:
            for s in slices:
                parts.append(fn(arm, targets[s], q0[s], indices[s], **payload))
                bar.update(s.stop - s.start)
    else:
        # The pool exists before tqdm starts its monitor thread, so forking is safe; fork
        # (where available) also spares callers the ``if __name__ == "__main__"`` guard.
        with ProcessPoolExecutor(
            max_workers=int(workers),
            mp_context=_context(),
            initializer=_init_worker,
            initargs=(ArmSpec.of(arm),),
        ) as pool:
            futures = [pool.submit(_run_task, fn, targets[s], q0[s], indices[s], payload)
                       for s in slices]  # fmt: skip
            with tqdm(total=n, desc=description, unit="target", disable=not progress) as bar:
                for s, future in zip(slices, futures, strict=True):
                    parts.append(future.result())
                    bar.update(s.stop - s.start)
    return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
