"""Speed of the exact capability map, measured side by side with its unit in one run.

Builds the map from scratch (``--overwrite``) with ``arm_ik.capability.build_map`` and prints,
in one run:

* the unit: one ``pin.framesForwardKinematics`` call from Python on the arm's model (as
  ``scripts/bench.py`` times it, best of ``--repeat``);
* the map: wall time, cells, cells/s; the cost per cell in wall time × threads (everything
  included: the goal, ≤ 3 FK calls) and inside the chunks (thread-seconds), and where the time
  goes (the exact solver, the rest of the chunks, setup and writes);
* the goal for the human-left map at 2.5 cm × 200 orientations: ≤ 60 s on the 2-core machine;
* Kempfle's published ``capability_map`` times for the PR2 (2.5 cm: 184,281 voxels × 200
  orientations in 3 h 07 min; 5 cm: 24 min 54 s) beside ours (other arm, other machine: the
  ratio is indicative only).

Usage::

    .venv/bin/python scripts/bench_capability.py                     # 2.5 cm × 200, in process
    .venv/bin/python scripts/bench_capability.py --resolution 0.05 --workers 2  # LocalCluster

In this process (``--workers 1``, the default) the exact solver splits each batch over every
core, so "threads" below is the machine's core count; with ``--workers N`` the chunks run on a
LocalCluster of N single-thread workers, started before the clock.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from arm_ik import load_arm
from arm_ik.capability import MapSpec, build_map
from arm_ik.cluster import ClusterSpec, Executor

FK_CALLS = 20_000
GOAL_SECONDS = 60.0
GOAL_FK_CALLS = 3.0
KEMPFLE = {  # PR2, Kempfle's capability_map reimplementation, 200 orientations per voxel
    0.025: {"voxels": 184_281, "seconds": 3 * 3600 + 7 * 60, "text": "3 h 07 min"},
    0.05: {"voxels": None, "seconds": 24 * 60 + 54, "text": "24 min 54 s"},
}


def fk_call_time(model: pin.Model, data: pin.Data, qs: np.ndarray, repeat: int) -> float:
    """Best time [s] of one ``pin.framesForwardKinematics`` call from Python."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(FK_CALLS // len(qs)):
            for q in qs:
                pin.framesForwardKinematics(model, data, q)
        best = min(best, time.perf_counter() - start)
    return best / (FK_CALLS // len(qs) * len(qs))


def cpu_time(executor: Executor) -> float:
    """CPU seconds used so far by this process and, on a cluster, by every worker process."""
    total = time.process_time()
    if not executor.in_process:
        total += sum(executor.client.run(time.process_time).values())
    return total


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default="human-left")
    p.add_argument("--resolution", type=float, default=0.025)
    p.add_argument("--orientations", type=int, default=200)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--repeat", type=int, default=5, help="runs of the FK unit (best kept)")
    p.add_argument("--out", default=None, help="keep the map here (default: a temporary dir)")
    args = p.parse_args(argv)
    arm = load_arm(args.model)
    spec = MapSpec(model=args.model, resolution=args.resolution, orientations=args.orientations)
    qs = arm.random_q(1000, np.random.default_rng(0))
    fk_before = fk_call_time(arm.model, arm.data, qs, args.repeat)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_capmap_"))
    executor = Executor.open(ClusterSpec(workers=args.workers))  # started before the clock
    threads = args.workers if args.workers > 1 else (os.cpu_count() or 1)
    load_before = os.getloadavg()[0]
    try:
        start, cpu_start = time.perf_counter(), cpu_time(executor)
        s = build_map(arm, spec, out, cluster=executor, overwrite=True, progress=False)
        wall, cpu = time.perf_counter() - start, cpu_time(executor) - cpu_start
    finally:
        executor.close()
        if args.out is None:
            shutil.rmtree(out, ignore_errors=True)
    fk_after = fk_call_time(arm.model, arm.data, qs, args.repeat)
    fk = min(fk_before, fk_after)
    per_core = wall * threads / s.cells  # core-seconds per cell, everything included
    per_thread = s.compute_seconds / s.cells  # thread-seconds in the chunks (I/O excluded)
    solved = s.compute_seconds / max(s.cells_solved, 1)
    print(f"{s.line()}")
    print(f"unit: one pin.framesForwardKinematics call from Python on {arm.name}: "
          f"{fk * 1e6:.3f} µs (best of {args.repeat}, before and after the map)")  # fmt: skip
    print(f"map: {wall:.1f} s wall on {threads} thread(s), {s.cells:,} cells "
          f"({s.cells_solved:,} solved), {s.cells / wall:,.0f} cells/s; load average "
          f"{load_before:.2f} before, {os.getloadavg()[0]:.2f} after (2 cores)")  # fmt: skip
    print(f"cost per cell, CPU time of this process and its workers (threads summed, robust to "
          f"other load): "
          f"{cpu / s.cells * 1e6:.3f} µs = {cpu / s.cells / fk:.2f} FK calls; {cpu:.1f} CPU-s "
          f"in {wall:.1f} s wall")  # fmt: skip
    print(f"cost per cell, wall × threads (everything): {per_core * 1e6:.3f} µs = "
          f"{per_core / fk:.2f} FK calls (goal <= {GOAL_FK_CALLS:g}: "
          f"{'met' if per_core / fk <= GOAL_FK_CALLS else 'NOT met'})")  # fmt: skip
    print(f"cost per cell inside the chunks (thread-seconds): {per_thread * 1e6:.3f} µs = "
          f"{per_thread / fk:.2f} FK calls; per solved cell {solved * 1e6:.3f} µs = "
          f"{solved / fk:.2f} FK calls")  # fmt: skip
    io = max(wall * threads - s.compute_seconds, 0.0)
    print(f"where the time goes: exact solver {s.solver_seconds:.1f} s "
          f"({100 * s.solver_seconds / s.compute_seconds:.1f} % of the chunks), the rest of the "
          f"chunks {s.compute_seconds - s.solver_seconds:.1f} s, outside the chunks (setup, "
          f"writes, records) {io:.1f} s (thread-seconds)")  # fmt: skip
    if args.model == "human-left" and args.resolution == 0.025 and args.orientations == 200:
        verdict = "met" if wall <= GOAL_SECONDS else "NOT met"
        print(f"goal: human-left 2.5 cm × 200 in <= {GOAL_SECONDS:g} s on this machine: "
              f"{wall:.1f} s, {verdict}")  # fmt: skip
    ref = KEMPFLE.get(args.resolution)
    if ref is not None and args.orientations == 200:
        line = (f"Kempfle's capability_map, PR2 at {args.resolution:g} m × 200 orientations: "
                f"{ref['text']} ({ref['seconds']:,} s")  # fmt: skip
        if ref["voxels"]:
            cells = int(ref["voxels"]) * 200
            line += f", {ref['voxels']:,} voxels, {cells / ref['seconds']:,.0f} cells/s"
        line += f"); this map: {wall:.1f} s, {ref['seconds'] / wall:,.0f}× less time"
        print(line + " (other arm and machine: indicative)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
