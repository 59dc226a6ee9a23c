"""What several commands share: the cluster flags, and SIGTERM acting as Ctrl-C."""

from __future__ import annotations

import argparse
import contextlib
import signal
from collections.abc import Iterator
from types import FrameType

from arm_ik.cluster import SCHEDULER_ENV, ClusterSpec
from arm_ik.cluster.executor import CONNECT_TIMEOUT


def add_cluster_arguments(p: argparse.ArgumentParser, what: str) -> None:
    """``--workers``, ``--scheduler`` and ``--connect-timeout``; ``what`` names the tasks."""
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help=f"worker processes of a local Dask cluster; 1 runs every {what} in this process "
        "(default: one per core, unless --scheduler or $" + SCHEDULER_ENV + " is given)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786; OUT must be on a "
        "file system its workers share (default: $" + SCHEDULER_ENV + ")",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=CONNECT_TIMEOUT,
        metavar="S",
        help="seconds allowed to reach the scheduler (default: %(default)g)",
    )


def cluster_from_args(args: argparse.Namespace) -> ClusterSpec:
    """The :class:`~arm_ik.cluster.ClusterSpec` of the cluster flags (and the environment)."""
    return ClusterSpec.from_environment(args.workers, args.scheduler,
                                        timeout=args.connect_timeout)  # fmt: skip


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """SIGTERM acts as Ctrl-C while a job runs: the cluster is closed, finished work kept."""

    def interrupt(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave SIGTERM alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
