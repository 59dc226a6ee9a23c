"""One chunk of a capability map as a task: computed and written by the worker that runs it.

:func:`map_chunk` is what :meth:`arm_ik.cluster.Executor.run` runs for every chunk still to
do, in this process or on a Dask worker: it rebuilds the arm from its spec (once per worker,
:func:`arm_ik.cluster.resolve_arm`), computes the chunk (:func:`compute_chunk`, a pure function)
and writes it into its own region of the Zarr store with its record
(:func:`~arm_ik.capability.store.write_chunk`). It sends back only a small
:class:`ChunkOutcome`; the client then reads the chunk back from the store and checks it
against its record before counting it, so a chunk is used only from the store, wherever it
was computed. A task may run twice (its worker died after writing): both runs write the same
bytes.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

from arm_ik.capability.compute import MapPlan, compute_chunk
from arm_ik.capability.store import write_chunk
from arm_ik.cluster import ArmRef, resolve_arm


@dataclass(frozen=True)
class ChunkTask:
    """Everything a worker needs to compute and write one chunk (it pickles).

    Attributes:
        out_dir: the map's output directory (absolute; on a file system the workers share).
        arm: the arm seen from its root, or its spec on a worker.
        plan: the map's plan.
        map_fingerprint: the map's fingerprint (the chunk's record carries one made from it).
        index: the chunk index.
        threads: threads of the exact solver (``None``: its own choice, every core).
    """

    out_dir: str
    arm: ArmRef
    plan: MapPlan
    map_fingerprint: str
    index: int
    threads: int | None = None


@dataclass(frozen=True)
class ChunkOutcome:
    """What :func:`map_chunk` sends back.

    Attributes:
        index: the chunk index.
        cells: cells of the chunk.
        seconds: time in :func:`compute_chunk` [s].
        task_seconds: wall time of the whole task on its worker (arm, compute, write) [s].
        pid: the worker's process id.
    """

    index: int
    cells: int
    seconds: float
    task_seconds: float
    pid: int


def map_chunk(task: ChunkTask) -> ChunkOutcome:
    """Compute chunk ``task.index`` and write it to the store (the task a worker runs).

    Raises:
        CapabilityMapError: the store cannot be written.
    """
    start = time.perf_counter()
    arm = resolve_arm(task.arm)
    result = compute_chunk(arm, task.plan, task.index, threads=task.threads)
    write_chunk(task.out_dir, task.plan, task.map_fingerprint, result)
    return ChunkOutcome(index=result.index, cells=result.counts["cells"], seconds=result.seconds,
                        task_seconds=time.perf_counter() - start, pid=os.getpid())  # fmt: skip
