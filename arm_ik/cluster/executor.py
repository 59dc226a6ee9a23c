"""Where tasks run: in this process, on a LocalCluster of this machine, or on a Dask cluster.

A chunked job (a sweep's parts, DLS's target tasks) hands :meth:`Executor.run` a picklable
module-level function and the arguments of each task, and gets each task's result back with
its index as the tasks finish. A :class:`ClusterSpec` says where they run:

* ``workers=1``: no cluster; the tasks run here, one after the other, in order (what Dask's
  synchronous scheduler does, without importing Dask);
* ``workers=N``, or ``None`` for one per core: a ``distributed.LocalCluster`` of N worker
  processes of one thread each, listening on the loopback interface only, closed at the end;
* ``scheduler=ADDRESS``: a ``distributed.Client`` connected to that scheduler within
  ``timeout`` seconds; the cluster is someone else's and is left running.

Faults. A worker process that dies loses its tasks to the scheduler, which runs them again on
another worker; a task that was on ``distributed.scheduler.allowed-failures`` dying workers
(3 by default) is given up (:class:`~arm_ik.exceptions.ClusterError`). An exception raised by
a task is not retried (the tasks are deterministic, so it would only happen again) and reaches
the caller as itself (arm-ik's errors pickle intact). At most :attr:`Executor.window` tasks are
submitted at a time, so memory stays bounded for any number of tasks; leaving :meth:`Executor.run`
early (an error, Ctrl-C) cancels the tasks not yet finished.

Dask is imported only when a cluster is used, so ``import arm_ik`` stays light. LocalCluster
starts its workers by ``spawn``: a script that starts one needs an
``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import math
import numbers
import os
import secrets
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from types import TracebackType
from typing import Any

from arm_ik.exceptions import ClusterError, InvalidInputError

SCHEDULER_ENV = "ARM_IK_SCHEDULER"
"""Environment variable holding a Dask scheduler address for the ``arm-ik`` commands."""
CONNECT_TIMEOUT = 10.0
"""Default time [s] allowed to connect to a scheduler."""
WINDOW_PER_THREAD = 4
"""Tasks submitted ahead per worker thread (at least 4 in all): enough to keep the workers
busy while results come back, few enough to keep the client's memory small."""


@dataclass(frozen=True)
class ClusterSpec:
    """Where tasks run (validated on creation); see the module's docstring.

    Attributes:
        workers: ``1``: in this process; ``N > 1``: a LocalCluster of N single-thread worker
            processes; ``None``: a LocalCluster of one worker per core. Must be ``None`` with
            a ``scheduler``.
        scheduler: address of a running Dask scheduler (``tcp://host:port``), or ``None``.
        timeout: time [s] allowed to connect to ``scheduler``.
    """

    workers: int | None = None
    scheduler: str | None = None
    timeout: float = CONNECT_TIMEOUT

    def __post_init__(self) -> None:
        w = self.workers
        if w is not None and (isinstance(w, bool) or not isinstance(w, numbers.Integral) or w < 1):
            raise InvalidInputError("workers", "a positive integer, or None (one per core)",
                                    repr(w))  # fmt: skip
        if w is not None:
            object.__setattr__(self, "workers", int(w))
        s = self.scheduler
        if s is not None and (not isinstance(s, str) or not s.strip()):
            raise InvalidInputError("scheduler", "a Dask scheduler address like "
                                    "tcp://host:8786, or None", repr(s))  # fmt: skip
        if s is not None:
            object.__setattr__(self, "scheduler", s.strip())
            if w is not None:
                raise InvalidInputError(
                    "workers",
                    "no worker count together with a scheduler address (its cluster has its own)",
                    repr(w),
                )
        t = self.timeout
        ok = not isinstance(t, bool) and isinstance(t, numbers.Real) and math.isfinite(t) and t > 0
        if not ok:
            raise InvalidInputError("timeout", "a positive number of seconds", repr(t))
        object.__setattr__(self, "timeout", float(t))

    @classmethod
    def from_environment(
        cls,
        workers: int | None = None,
        scheduler: str | None = None,
        *,
        timeout: float = CONNECT_TIMEOUT,
        environ: Mapping[str, str] | None = None,
    ) -> ClusterSpec:
        """The spec the commands use: ``scheduler``, else ``workers``, else :data:`SCHEDULER_ENV`.

        An explicit ``scheduler`` or ``workers`` wins over the environment variable; with
        neither, a non-empty ``ARM_IK_SCHEDULER`` names the scheduler, and without it the
        default is a LocalCluster of one worker per core.
        """
        env = os.environ if environ is None else environ
        if scheduler is None and workers is None:
            scheduler = env.get(SCHEDULER_ENV, "").strip() or None
        return cls(workers=workers, scheduler=scheduler, timeout=timeout)

    @property
    def in_process(self) -> bool:
        """Whether the tasks run in this process (no cluster)."""
        return self.scheduler is None and self.workers == 1


IN_PROCESS = ClusterSpec(workers=1)
"""Tasks run in this process, in order: the default of the library's functions."""


class Executor:
    """Runs tasks where a :class:`ClusterSpec` says; closes what it started.

    Use as ``with Executor.open(spec) as ex: for i, result in ex.run(fn, tasks): ...``.
    """

    def __init__(self, spec: ClusterSpec, client: Any = None, cluster: Any = None) -> None:
        self.spec = spec
        self._client = client
        self._cluster = cluster

    @classmethod
    def open(cls, spec: ClusterSpec) -> Executor:
        """Start (or connect to) what ``spec`` names.

        Raises:
            ClusterError: the scheduler cannot be reached within ``spec.timeout`` seconds, its
                address is malformed, or the LocalCluster cannot start.
        """
        if not isinstance(spec, ClusterSpec):
            raise InvalidInputError("cluster", "a ClusterSpec or an open Executor", repr(spec))
        if spec.in_process:
            return cls(spec)
        from distributed import Client

        if spec.scheduler is not None:
            problem = None
            try:
                client = Client(spec.scheduler, timeout=spec.timeout, set_as_default=False)
            except (OSError, ValueError, TypeError) as err:
                problem = _first_line(err)
            if problem is not None:
                gc.collect()  # the half-built client closes now, not noisily at exit
                raise ClusterError(
                    f"cannot connect to the Dask scheduler at {spec.scheduler!r}: {problem}; "
                    f"check --scheduler or ${SCHEDULER_ENV}"
                )
            return cls(spec, client)
        from dask.system import CPU_COUNT
        from distributed import LocalCluster

        try:
            cluster = LocalCluster(
                n_workers=spec.workers or CPU_COUNT, threads_per_worker=1, processes=True,
                host="127.0.0.1", dashboard_address=":0", silence_logs=logging.ERROR,
            )  # fmt: skip
        except (OSError, RuntimeError) as err:
            raise ClusterError(
                f"cannot start a local Dask cluster: {_first_line(err)} (a script that starts "
                'one needs an `if __name__ == "__main__":` guard)'
            ) from None
        return cls(spec, Client(cluster, set_as_default=False), cluster)

    # ------------------------------------------------------------------ what it is

    @property
    def in_process(self) -> bool:
        """Whether tasks run in this process."""
        return self.spec.in_process

    @property
    def client(self) -> Any:
        """The ``distributed.Client``, or ``None`` in this process."""
        return self._client

    @property
    def worker_threads(self) -> dict[str, int]:
        """Threads of each connected worker (``{}`` in this process)."""
        return {} if self._client is None else dict(self._client.nthreads())

    @property
    def task_threads(self) -> int | None:
        """Threads a task may use: 1 on a cluster (one task per worker thread), else ``None``.

        ``None`` leaves the choice to the solver, as when it is called directly.
        """
        return None if self._client is None else 1

    @property
    def window(self) -> int:
        """Tasks kept submitted at a time (the tasks run here one at a time: 1)."""
        if self._client is None:
            return 1
        return max(4, WINDOW_PER_THREAD * sum(self.worker_threads.values()))

    @property
    def dashboard_link(self) -> str | None:
        """The Dask dashboard's address, when the scheduler serves one."""
        if self._client is None:
            return None
        try:
            services = self._client.scheduler_info(n_workers=0).get("services", {})
            return str(self._client.dashboard_link) if "dashboard" in services else None
        except (KeyError, OSError):  # pragma: no cover - a scheduler without the service
            return None

    def describe(self) -> str:
        """One line: where the tasks run, and the dashboard when there is one."""
        if self._client is None:
            return "tasks run in this process"
        threads = self.worker_threads
        where = ("a local Dask cluster" if self._cluster is not None
                 else f"the Dask scheduler at {self.spec.scheduler}")  # fmt: skip
        text = f"tasks run on {where}: {len(threads)} workers, {sum(threads.values())} threads"
        link = self.dashboard_link
        if link is not None:
            text += f"; dashboard {link}"
            if self._cluster is not None and not _has_bokeh():
                text += " (its plots need bokeh: pip install 'arm-ik[dashboard]')"
        return text

    # ------------------------------------------------------------------ running

    def run(
        self, fn: Callable[..., Any], tasks: Iterable[tuple[Any, ...]], *, name: str = "task"
    ) -> Iterator[tuple[int, Any]]:
        """Run ``fn(*args)`` for each ``args`` of ``tasks``; yield ``(index, result)``.

        In this process the tasks run in order as the iterator is advanced; on a cluster they
        are submitted :attr:`window` at a time (``tasks`` is read as they are) and yielded as
        they finish. Stopping the iteration cancels the tasks still pending.

        Args:
            fn: a module-level (picklable) function.
            tasks: the arguments of each task (they must pickle to reach a cluster).
            name: prefix of the tasks' keys on the dashboard.

        Raises:
            ClusterError: a task was on too many workers that died (``KilledWorker``).
            Exception: whatever a task raised, as itself.
        """
        if self.spec.in_process:
            for i, args in enumerate(tasks):
                yield i, fn(*args)
            return
        if self._client is None:
            raise ClusterError("this executor is closed")
        yield from self._run_on_cluster(fn, tasks, name)

    def _run_on_cluster(
        self, fn: Callable[..., Any], tasks: Iterable[tuple[Any, ...]], name: str
    ) -> Iterator[tuple[int, Any]]:
        from distributed import KilledWorker, as_completed

        client = self._client
        source = enumerate(tasks)
        token = secrets.token_hex(4)
        pending: dict[Any, tuple[int, Any]] = {}
        # Results come back in batches, gathered by the client's own loop: fewer round trips
        # between threads than a ``future.result()`` per task.
        finished = as_completed(loop=client.loop, with_results=True)

        def submit_next() -> None:
            item = next(source, None)
            if item is not None:
                i, args = item
                future = client.submit(fn, *args, key=f"{name}-{token}-{i}", retries=0)
                pending[future.key] = (i, future)
                finished.add(future)

        for _ in range(self.window):
            submit_next()
        try:
            for batch in finished.batches():
                done = [(pending.pop(future.key)[0], result) for future, result in batch]
                for future, _ in batch:
                    future.release()
                for _ in done:
                    submit_next()
                yield from done
        except KilledWorker as err:
            raise ClusterError(
                f"a task of {name} was given up: every worker it ran on died ({_first_line(err)})"
            ) from None
        finally:
            if pending:
                client.cancel([f for _, f in pending.values()])

    # ------------------------------------------------------------------ closing

    def close(self) -> None:
        """Close the client, and the LocalCluster when this executor started it."""
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()

    def __enter__(self) -> Executor:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


@contextlib.contextmanager
def open_executor(
    cluster: ClusterSpec | Executor, report: Callable[[str], None] | None = None
) -> Iterator[Executor]:
    """An executor for ``cluster``, closed at the end only if it is opened here.

    An open :class:`Executor` is used as it is and left open; a :class:`ClusterSpec` is
    opened, and closed when the block ends.

    Args:
        cluster: where to run.
        report: receives :meth:`Executor.describe` (dashboard included) when a cluster is
            opened here.

    Raises:
        ClusterError: see :meth:`Executor.open`.
    """
    if isinstance(cluster, Executor):
        yield cluster
        return
    with Executor.open(cluster) as executor:
        if report is not None and not executor.in_process:
            report(executor.describe())
        yield executor


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def _has_bokeh() -> bool:
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None
