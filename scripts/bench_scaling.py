"""Scaling of sweeps on Dask: cost per target, Dask's overhead per task, 1 vs 2 workers.

Prints, for this machine (the numbers behind docs/scaling.md):

1. the cost of one target per solver and target set, solved in this process on one thread,
   in parts of the sweep's part size (what one task does, without writing);
2. Dask's own costs on a loopback LocalCluster: starting it (the spawned workers import this
   script, hence arm_ik), the first task on fresh workers (the arm rebuilt from its spec), an
   empty task's round trip (one at a time), and the time per empty task when many are in
   flight (:meth:`arm_ik.cluster.Executor.run`, windowed);
3. one sweep run three ways, each into a fresh directory: in this process, on a LocalCluster
   of 1 worker and of 2 workers (started beforehand, so start-up is not counted), plus the
   client's own share (a rerun over the finished store: targets, verification, assembly);
4. a projection of the sweep's time on N workers from those numbers (model in docs/scaling.md).

Usage::

    .venv/bin/python scripts/bench_scaling.py                 # about 2 minutes on 2 cores
    .venv/bin/python scripts/bench_scaling.py --samples 2000  # quicker
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import arm_ik
from arm_ik.cluster import ClusterSpec, Executor, worker_arm
from arm_ik.cluster.arm import ArmSpec
from arm_ik.sweep.config import SweepConfig, build_targets
from arm_ik.sweep.run import run_sweep

EMPTY_TASKS = 2000
ROUND_TRIPS = 100
PROJECTED = (1, 2, 4, 8, 16, 64, 256)


def _noop(x: int) -> int:
    return x


def _warm(spec: ArmSpec) -> float:
    start = time.perf_counter()
    import arm_ik.sweep.parts  # noqa: F401 - what a sweep's first task imports

    worker_arm(spec)
    return time.perf_counter() - start


def _local(n_workers: int) -> Executor:
    """A LocalCluster of ``n_workers`` as the sweeps start it (1 worker included)."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=":0",
                           silence_logs=logging.ERROR)  # fmt: skip
    return Executor(ClusterSpec(), Client(cluster, set_as_default=False), cluster)


def cost_per_target(config: SweepConfig, limit: int) -> dict[tuple[str, str], float]:
    """Seconds per target of each (target set, solver), in parts of ``config.part_size``."""
    arm = config.load_arm().in_root()
    sets = build_targets(arm, config)
    cost: dict[tuple[str, str], float] = {}
    for kind, ts in sets.items():
        n = min(limit, len(ts))
        for solver in config.solvers:
            options = dict(config.solver_options.get(solver, {}))
            if "threads" in arm_ik.solver_options(solver):
                options["threads"] = 1
            arm_ik.solve(arm, ts.poses[:2], solver, **options)  # warm (numba, caches)
            start = time.perf_counter()
            for s in range(0, n, config.part_size):
                arm_ik.solve(arm, ts.poses[s : min(s + config.part_size, n)], solver, **options)
            cost[kind, solver] = (time.perf_counter() - start) / n
    return cost


def dask_overhead() -> dict[str, float]:
    """Start-up, cold first task, empty round trip and pipelined empty task [s]."""
    start = time.perf_counter()
    executor = _local(2)
    out = {"start": time.perf_counter() - start}
    with executor:
        client = executor.client
        spec = ArmSpec.of(arm_ik.load_arm("paper"))
        start = time.perf_counter()
        client.run(_warm, spec)
        out["cold_first_task"] = time.perf_counter() - start
        client.submit(_noop, -1, pure=False).result()
        start = time.perf_counter()
        for i in range(ROUND_TRIPS):
            client.submit(_noop, i, pure=False).result()
        out["round_trip"] = (time.perf_counter() - start) / ROUND_TRIPS
        start = time.perf_counter()
        n = sum(1 for _ in executor.run(_noop, ((i,) for i in range(EMPTY_TASKS)), name="noop"))
        out["pipelined_task"] = (time.perf_counter() - start) / n
        start = time.perf_counter()
    out["close"] = time.perf_counter() - start
    return out


def timed_sweep(config: SweepConfig, out: Path, executor: Executor | None) -> float:
    arm = config.load_arm()
    start = time.perf_counter()
    if executor is None:
        run_sweep(arm, config, out, report=lambda line: None)
    else:
        run_sweep(arm, config, out, cluster=executor, report=lambda line: None)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="paper")
    parser.add_argument(
        "--samples",
        type=int,
        default=5000,
        help="targets per set of the timed sweep (default: %(default)s)",
    )
    parser.add_argument(
        "--cost-targets",
        type=int,
        default=2000,
        help="targets per set for the cost per target (default: %(default)s)",
    )
    args = parser.parse_args()
    config = SweepConfig(model=args.model, samples=args.samples)
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at start, "
          f"Python {platform.python_version()}")  # fmt: skip

    print(f"\n1. cost per target ({config.model} arm, parts of {config.part_size}, one thread)")
    cost = cost_per_target(SweepConfig(model=args.model, samples=args.cost_targets),
                           args.cost_targets)  # fmt: skip
    for (kind, solver), seconds in cost.items():
        print(f"   {kind:5s} {solver:9s} {seconds * 1e6:10.1f} µs/target")

    print("\n2. Dask overhead (LocalCluster on 127.0.0.1, 2 workers of 1 thread)")
    over = dask_overhead()
    print(f"   start-up                  {over['start']:8.2f} s  (workers import arm_ik)")
    print(f"   first task, fresh workers {over['cold_first_task']:8.2f} s  (arm rebuilt)")
    print(f"   empty task round trip     {over['round_trip'] * 1e3:8.2f} ms (one at a time)")
    print(f"   empty task, pipelined     {over['pipelined_task'] * 1e3:8.2f} ms "
          f"({EMPTY_TASKS} tasks through Executor.run)")  # fmt: skip
    print(f"   close                     {over['close']:8.2f} s")

    sets = build_targets(config.load_arm().in_root(), config)
    n_targets = sum(len(ts) for ts in sets.values())
    rows = n_targets * len(config.solvers)
    tasks = sum(-(-len(ts) // config.part_size) for ts in sets.values()) * len(config.solvers)
    print(f"\n3. one sweep: {config.model}, {', '.join(config.solvers)}, {n_targets} targets "
          f"({rows} rows), {tasks} parts of {config.part_size} targets")  # fmt: skip
    root = Path(tempfile.mkdtemp(prefix="bench_scaling_"))
    times: dict[str, float] = {}
    warm = SweepConfig(model=args.model, solvers=config.solvers, samples=38, n_orientations=2)
    try:
        times["in this process"] = timed_sweep(config, root / "here", None)
        times["client only"] = timed_sweep(config, root / "here", None)  # everything reused
        for n in (1, 2):
            with _local(n) as executor:
                timed_sweep(warm, root / f"warm{n}", executor)  # imports, numba caches
                label = f"{n} Dask worker{'s' if n > 1 else ''}"
                times[label] = timed_sweep(config, root / f"dask{n}", executor)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    for label, seconds in times.items():
        rate = "" if label == "client only" else f"  {rows / seconds:9.0f} rows/s"
        print(f"   {label:18s} {seconds:8.2f} s{rate}")
    print(f"   speed-up 1 -> 2 workers: x{times['1 Dask worker'] / times['2 Dask workers']:.2f}")

    client = times["client only"]
    spread = times["1 Dask worker"] - client  # solving, writing, Dask's cost per task
    longest = config.part_size * max(cost.values())
    floor = tasks * over["pipelined_task"]
    print("\n4. projection: T(N) = max(client + spread / N, client + longest part, parts x "
          "pipelined task)")  # fmt: skip
    print(f"   client {client:.2f} s, spread {spread:.2f} s (1 worker), longest part "
          f"{longest:.2f} s, {tasks} parts x {over['pipelined_task'] * 1e3:.2f} ms = "
          f"{floor:.2f} s; start-up ({over['start']:.2f} s) not included")  # fmt: skip
    for n in PROJECTED:
        t = max(client + spread / n, client + longest, floor)
        print(f"   N = {n:4d}: {t:8.2f} s  {rows / t:10.0f} rows/s")
    model = max(client + spread / 2, client + longest, floor)
    print(f"   check: 2 workers measured {times['2 Dask workers']:.2f} s, model {model:.2f} s")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
