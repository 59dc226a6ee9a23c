"""Killing a worker of a real LocalCluster mid-job, shared by the sweep and the map tests."""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import psutil

POLL = 0.02  # [s]
KILL_DEADLINE = 60.0
"""Longest wait [s] for the job to be ready to lose a worker."""


@contextlib.contextmanager
def killing_the_busiest_worker(
    client: Any, ready: Callable[[], bool]
) -> Iterator[list[tuple[str, int, int]]]:
    """Run the ``with`` body while a thread SIGKILLs the worker holding most tasks.

    The thread waits until ``ready()`` (e.g. some results are in the store) and a worker holds
    a task, then kills that worker's process. Yields the list it appends ``(address, pid, tasks
    it held)`` to. (The executor submits a window of tasks and refills it as results come back
    in batches: right after a batch every worker can be idle for a moment. Killing on the first
    ``ready()`` alone once caught such a moment, and the victim held no task.)
    """
    before = client.run(os.getpid)  # worker address -> pid
    killed: list[tuple[str, int, int]] = []

    def kill_one() -> None:
        deadline = time.monotonic() + KILL_DEADLINE
        busy: dict[str, int] = {}
        while time.monotonic() < deadline:
            if ready():
                busy = {w: len(keys) for w, keys in client.processing().items() if keys}
                if busy:
                    break
            time.sleep(POLL)
        victim = max(busy, key=busy.__getitem__) if busy else next(iter(before))
        killed.append((victim, before[victim], busy.get(victim, 0)))
        os.kill(before[victim], signal.SIGKILL)

    killer = threading.Thread(target=kill_one)
    killer.start()
    try:
        yield killed
    finally:
        killer.join()


def assert_one_busy_worker_died(killed: list[tuple[str, int, int]]) -> None:
    """Exactly one worker was killed, it held a task, and its process is gone."""
    ((_, pid, tasks),) = killed
    assert tasks > 0, "the killed worker held no task"
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
