"""Scale of population maps on Dask: 20 arms × 5 cm × 50 orientations, measured on this machine.

Prints (the numbers behind docs/scaling.md, "Capability maps and population maps"), each
timing with the load average (1 min) before and after it, since the machine may be shared:

1. the cost per cell, in this process on one thread: every chunk of one arm's map computed
   (:func:`compute_chunk`), written (:func:`write_chunk`, what a worker does after) and read
   back and verified (what the client does per chunk), each timed separately;
2. Dask's own costs on a loopback LocalCluster: start-up and an empty task's time when many are
   in flight (:meth:`arm_ik.cluster.Executor.run`, windowed);
3. the population map (every arm's map as one job) run three ways, each into a fresh
   directory: in this process (the compiled solver then splits each batch over every core),
   on a LocalCluster of 1 worker and of 2 workers (started before the clock): wall time,
   cells/s, cells/s per worker, the overhead per task (wall × workers − compute, per chunk);
   plus the client's own share (a rerun over the finished stores, plus creating the empty
   stores of a fresh run);
4. a projection to N workers (the model and its assumptions are in docs/scaling.md).

Usage::

    .venv/bin/python scripts/bench_population.py          # a few minutes on 2 cores
    .venv/bin/python scripts/bench_population.py --resolution 0.1   # quicker
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

from arm_ik import load_arm
from arm_ik.capability import MapSpec, compute_chunk, plan_map
from arm_ik.capability.store import MapStore, write_chunk
from arm_ik.catalog import models_dir
from arm_ik.cluster import ClusterSpec, Executor
from arm_ik.population import build_population, population_arms, read_population

POPULATION = models_dir() / "population" / "human_urdf_scaled_20.csv"
EMPTY_TASKS = 2000
PROJECTED = (1, 2, 4, 8, 16, 64, 256)


def _noop(x: int) -> int:
    return x


def _load() -> float:
    return os.getloadavg()[0]


def _local(n_workers: int) -> Executor:
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=":0",
                           silence_logs=logging.ERROR)  # fmt: skip
    return Executor(ClusterSpec(), Client(cluster, set_as_default=False), cluster)


def cost_per_cell(spec: MapSpec, root: Path) -> dict[str, float]:
    """Seconds per cell computing, writing and verifying the chunks of one (median) arm."""
    pop = read_population(POPULATION)
    arm = population_arms(load_arm(spec.model), pop)[len(pop) // 2].in_root()
    plan = plan_map(arm, spec)
    compute_chunk(arm, plan, 0, threads=1)  # warm: numba kernels, caches
    out = {"compute": 0.0, "solver": 0.0, "write": 0.0, "verify": 0.0, "cells": 0.0,
           "solved": 0.0, "chunks": float(plan.n_chunks)}  # fmt: skip
    with MapStore.open(root / "warm", arm, plan):  # imports xarray, zarr, dask
        pass
    start = time.perf_counter()
    with MapStore.open(root / "cost", arm, plan) as store:
        out["create"] = time.perf_counter() - start  # the empty Zarr store, by the client
        for i in range(plan.n_chunks):
            t0 = time.perf_counter()
            result = compute_chunk(arm, plan, i, threads=1)
            t1 = time.perf_counter()
            write_chunk(store.out, plan, store.fingerprint, result)
            t2 = time.perf_counter()
            assert store.is_done(i)
            t3 = time.perf_counter()
            out["compute"] += t1 - t0
            out["solver"] += result.solver_seconds
            out["write"] += t2 - t1
            out["verify"] += t3 - t2
            out["cells"] += result.counts["cells"]
            out["solved"] += result.counts["cells_solved"]
    return out


def dask_overhead() -> dict[str, float]:
    """Start-up of a 2-worker LocalCluster and the time per pipelined empty task [s]."""
    start = time.perf_counter()
    executor = _local(2)
    out = {"start": time.perf_counter() - start}
    with executor:
        list(executor.run(_noop, ((i,) for i in range(100)), name="warm"))
        start = time.perf_counter()
        n = sum(1 for _ in executor.run(_noop, ((i,) for i in range(EMPTY_TASKS)), name="noop"))
        out["pipelined_task"] = (time.perf_counter() - start) / n
    return out


def timed_population(spec: MapSpec, out: Path, executor: Executor | None) -> dict[str, float]:
    arm = load_arm(spec.model)
    pop = read_population(POPULATION)
    load_before = _load()
    start = time.perf_counter()
    cluster = executor if executor is not None else ClusterSpec(workers=1)
    s = build_population(arm, pop, spec, out, cluster=cluster, progress=False)
    wall = time.perf_counter() - start
    compute = sum(json.loads(p.read_text())["compute_seconds"]
                  for p in (out / "arms").glob("*/capmap_summary.json"))  # fmt: skip
    return {"wall": wall, "cells": float(s.cells), "chunks": float(s.chunks),
            "workers": float(s.workers), "compute": compute, "load_before": load_before,
            "load_after": _load()}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="human-left")
    parser.add_argument("--resolution", type=float, default=0.05)
    parser.add_argument("--orientations", type=int, default=50)
    args = parser.parse_args()
    spec = MapSpec(model=args.model, resolution=args.resolution, orientations=args.orientations)
    n_arms = len(read_population(POPULATION))
    print(f"machine: {os.cpu_count()} CPUs, load average {_load():.2f} at start, Python "
          f"{platform.python_version()}; population {POPULATION.name} ({n_arms} arms), "
          f"{spec.resolution:g} m × {spec.describe()}")  # fmt: skip
    root = Path(tempfile.mkdtemp(prefix="bench_population_"))
    try:
        lb = _load()
        c = cost_per_cell(spec, root)
        print(
            f"\n1. cost per cell (one arm, {c['chunks']:.0f} chunks, {c['cells']:,.0f} cells, "
            f"{c['solved']:,.0f} solved; one thread; load {lb:.2f} -> {_load():.2f})"
        )
        for key in ("compute", "solver", "write", "verify"):
            print(f"   {key:8s} {c[key]:7.3f} s  {c[key] / c['cells'] * 1e6:7.3f} µs/cell  "
                  f"{c[key] / c['chunks'] * 1e3:8.2f} ms/chunk")  # fmt: skip
        print(f"   per solved cell (compute) {c['compute'] / c['solved'] * 1e6:.3f} µs; creating "
              f"the empty store (client, once per map) {c['create'] * 1e3:.1f} ms")  # fmt: skip

        lb = _load()
        over = dask_overhead()
        print(f"\n2. Dask (LocalCluster on 127.0.0.1, 2 workers of 1 thread; load {lb:.2f} -> "
              f"{_load():.2f})")  # fmt: skip
        print(f"   start-up              {over['start']:7.2f} s")
        print(f"   empty task, pipelined {over['pipelined_task'] * 1e3:7.2f} ms "
              f"({EMPTY_TASKS} tasks through Executor.run)")  # fmt: skip

        print(f"\n3. the population map: {n_arms} arms as one job")
        runs: dict[str, dict[str, float]] = {}
        runs["in this process"] = timed_population(spec, root / "here", None)
        runs["client only"] = timed_population(spec, root / "here", None)  # all resumed
        for n in (1, 2):
            with _local(n) as executor:
                warm = MapSpec(model=spec.model, resolution=0.3, orientations=4)
                build_population(load_arm(spec.model), read_population(POPULATION), warm,
                                 root / f"warm{n}", cluster=executor, progress=False)  # fmt: skip
                runs[f"{n} Dask worker{'s' if n > 1 else ''}"] = timed_population(
                    spec, root / f"dask{n}", executor)  # fmt: skip
        client = runs["client only"]["wall"] + n_arms * c["create"]  # a fresh run's client
        for label, r in runs.items():
            if label == "client only":
                print(f"   {label:16s} {r['wall']:7.1f} s  (a rerun over the finished stores: "
                      "arms rebuilt, stores opened and every chunk verified, population map "
                      f"combined and written)  load {r['load_before']:.2f} -> "
                      f"{r['load_after']:.2f}")  # fmt: skip
                continue
            w = r["workers"]
            overhead = ((r["wall"] - client) * w - r["compute"]) / r["chunks"]
            print(f"   {label:16s} {r['wall']:7.1f} s  {r['cells'] / r['wall']:10,.0f} cells/s  "
                  f"{r['cells'] / r['wall'] / w:10,.0f} cells/s/worker  compute "
                  f"{r['compute']:6.1f} s  overhead {overhead * 1e3:6.1f} ms/task "
                  f"({r['chunks']:.0f} tasks)  load {r['load_before']:.2f} -> "
                  f"{r['load_after']:.2f}")  # fmt: skip
        one, two = runs["1 Dask worker"], runs["2 Dask workers"]
        print(f"   speed-up 1 -> 2 workers: x{one['wall'] / two['wall']:.2f}")

        cells, chunks = one["cells"], one["chunks"]
        spread = one["wall"] - client  # computing, writing, Dask's cost per task (1 worker)
        per_cell = one["compute"] / cells
        per_task = (spread - one["compute"]) / chunks
        floor = chunks * over["pipelined_task"]
        print("\n4. projection: T(N) = client + max(spread / N, longest chunk, chunks × "
              "pipelined empty task)")  # fmt: skip
        longest = per_cell * cells / chunks * 2  # chunks differ in size: twice the mean
        print(f"   client {client:.1f} s (rerun + {n_arms} × store creation), spread "
              f"{spread:.1f} s on 1 worker = cells × "
              f"{per_cell * 1e6:.3f} µs + chunks × {per_task * 1e3:.1f} ms; {chunks:.0f} chunks, "
              f"{cells:,.0f} cells; start-up ({over['start']:.1f} s) not included")  # fmt: skip
        for n in PROJECTED:
            t = client + max(spread / n, longest, floor)
            print(f"   N = {n:4d}: {t:8.1f} s  {cells / t:12,.0f} cells/s")
        model = client + max(spread / 2, longest, floor)
        print(f"   check: 2 workers measured {two['wall']:.1f} s, model {model:.1f} s")
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"load average at the end {_load():.2f}")


if __name__ == "__main__":
    main()
