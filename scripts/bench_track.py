"""Trajectory IK on random smooth joint paths: ``arm_ik.track`` against sequential baselines.

For each arm (paper, human-left, human-right): ``--paths`` random smooth in-limit joint paths of
``--frames`` frames (:func:`arm_ik.trajectory.random_joint_path`, seeds ``--first-seed``, +1,
...: 0 by default, the benchmark's paths; e.g. 200 for paths no setting was tuned on), their FK
as the hand path, and three solvers, each given the generating path's first configuration:

* ``track``: :func:`arm_ik.track` with ``q0`` (objective ``"smooth"``);
* ``dls``: ``solve(method="dls")`` frame by frame, tuned preset, seeded with the previous
  frame's answer (frame 0: ``q0``), ``time_budget=inf`` and ``--restarts`` restarts so that the
  result does not depend on the machine's speed;
* ``analytic-seed``: ``solve(method="analytic", policy="seed")`` frame by frame, seeded likewise;
* ``track@REF`` (with ``--against REF``): ``track`` as it was at git revision ``REF`` (its
  ``arm_ik/trajectory`` loaded beside the current one, on the same exact solver), run on the
  same paths in the same process, alternating with ``track``: a before/after side by side.

Per solver: frames solved (the common success rule), the largest per-step joint jump (L∞, over
every path), the largest ratio of a path's largest step to its generating path's largest step,
steps > 0.1 rad and > 0.5 rad, the paths meeting the issue's goals (every frame
solved, no step larger than 1.5× the generating path's largest, no step > 0.1 rad) and the wall
time per frame. For ``track`` it also counts the closed-form work (elbow evaluations: pose ×
swivel × elbow sign, :class:`Meter`; and poses partitioned by ``swivel_partition``) and splits
its time into the time inside compiled code and the exact solver and the rest, so the time
with faster kernels can be bounded. ``--json`` also holds, per solver, every path's seed and
largest step ratio (``seeds``, ``ratios``), so that two runs compare path by path.

Usage::

    .venv/bin/python scripts/bench_track.py                     # 200 paths × 200 frames × 3 arms
    .venv/bin/python scripts/bench_track.py --paths 20 --arms human-left --json out.json
    .venv/bin/python scripts/bench_track.py --paths 50 --solvers track --against main
    .venv/bin/python scripts/bench_track.py --solvers track --max-states 16   # the old default
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import arm_ik
import arm_ik.trajectory.candidates as candidates
from arm_ik.trajectory import random_joint_path

ARMS = ("paper", "human-left", "human-right")
JUMPS = (0.1, 0.5)
GOAL_RATIO = 1.5


class Meter:
    """Wraps the calls of ``track`` into compiled code and the exact solver, counting their work.

    The work is counted in *elbow evaluations*: one pose at one swivel for one elbow sign, its
    4 branches (``all_solutions`` evaluates both signs, the search's continuations and the
    refinement only the signs a frame can use). The time inside these calls includes the
    search's compiled bookkeeping (:func:`arm_ik.trajectory.kernels.successors` scores and
    joins the candidates it evaluates); the rest is numpy and Python.
    """

    def __init__(self) -> None:
        self.time = 0.0
        self.calls = 0
        self.evaluations = 0  # (pose, swivel, elbow sign) triples
        self.partitioned = 0  # poses of swivel_partition
        tracker = sys.modules["arm_ik.trajectory.tracker"]
        kernels = candidates.kernels()
        self._patch(tracker, "all_solutions", lambda a, out: 2 * int(np.asarray(out.swivel).size))
        self._patch(tracker, "swivel_partition", None)
        self._patch(candidates, "evaluate",
                    lambda a, out: 2 * int(out[1].shape[0] * out[1].shape[1]))  # fmt: skip
        self._patch(kernels, "successors", lambda a, out: int(out[-1]) * int(np.sum(a[4])))
        self._patch(candidates.Prepared, "branches",
                    lambda a, out: int(np.asarray(a[2]).shape[1]) * int(np.sum(a[3])))  # fmt: skip

    def _patch(self, owner: Any, name: str, count: Callable[[tuple[Any, ...], Any], int] | None,
               ) -> None:  # fmt: skip
        fn = getattr(owner, name)

        def timed(*args: Any) -> Any:
            start = time.perf_counter()
            out = fn(*args)
            self.time += time.perf_counter() - start
            self.calls += 1
            if count is None:  # swivel_partition(arm, poses)
                self.partitioned += int(np.asarray(args[1]).reshape(-1, 4, 4).shape[0])
            else:
                self.evaluations += count(args, out)
            return out

        setattr(owner, name, timed)


def load_reference(ref: str) -> Callable[..., Any]:
    """``track`` of git revision ``ref``: its ``arm_ik/trajectory`` as a package of its own."""
    root = Path(__file__).resolve().parents[1]
    names = subprocess.run(["git", "-C", str(root), "ls-tree", "--name-only", ref,
                            "arm_ik/trajectory/"], check=True, capture_output=True,
                           text=True).stdout.split()  # fmt: skip
    package = "_track_" + "".join(c if c.isalnum() else "_" for c in ref)
    where = Path(tempfile.mkdtemp(prefix="bench_track_"))
    (where / package).mkdir()
    for name in names:
        text = subprocess.run(["git", "-C", str(root), "show", f"{ref}:{name}"], check=True,
                              capture_output=True, text=True).stdout  # fmt: skip
        text = text.replace("arm_ik.trajectory", package)
        (where / package / Path(name).name).write_text(text)
    sys.path.insert(0, str(where))
    module = importlib.import_module(package)
    return module.track  # type: ignore[no-any-return]


def sequential(arm: arm_ik.Arm, poses: np.ndarray, q0: np.ndarray, method: str,
               options: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Solve frame by frame, each seeded with the previous answer (frame 0: ``q0``)."""
    q = np.empty((poses.shape[0], 7))
    ok = np.empty(poses.shape[0], dtype=bool)
    seed = q0
    key = "q0" if method == "dls" else "seed"
    for t, pose in enumerate(poses):
        res = arm_ik.solve(arm, pose, method, **{key: seed}, **options)
        q[t], ok[t] = res.q[0], bool(res.success[0])
        if np.isfinite(q[t]).all():
            seed = q[t]
    return q, ok


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Aggregate per-path rows of one solver."""
    frames = sum(r["frames"] for r in rows)
    return {
        "paths": len(rows),
        "frames": frames,
        "solved": sum(r["solved"] for r in rows) / frames,
        "max_jump": max(r["max_jump"] for r in rows),
        "max_ratio": max(r["ratio"] for r in rows),
        **{f"jumps>{j}": sum(r[f"jumps>{j}"] for r in rows) for j in JUMPS},
        "paths_meeting_goals": sum(r["goal"] for r in rows),
        "paths_within_1.5x": sum(r["within"] for r in rows),
        "time_per_frame_us": 1e6 * sum(r["time"] for r in rows) / frames,
    }


def score(q: np.ndarray, ok: np.ndarray, gen_step: float, elapsed: float) -> dict[str, Any]:
    steps = np.abs(np.diff(q, axis=0)).max(axis=1)
    steps = np.where(np.isfinite(steps), steps, np.inf)
    within = bool(steps.max() <= GOAL_RATIO * gen_step)
    return {
        "frames": int(q.shape[0]), "solved": int(ok.sum()), "max_jump": float(steps.max()),
        "ratio": float(steps.max() / gen_step),
        **{f"jumps>{j}": int((steps > j).sum()) for j in JUMPS},
        "within": within, "goal": bool(ok.all() and within and (steps <= 0.1).all()),
        "time": elapsed,
    }  # fmt: skip


def run_arm(name: str, args: argparse.Namespace, meter: Meter) -> dict[str, Any]:
    arm = arm_ik.load_arm(name)
    solvers = [s for s in ("track", "dls", "analytic-seed") if s in args.solvers]
    reference = f"track@{args.against}" if args.against else None
    if reference:
        solvers.insert(1, reference)
    rows: dict[str, list[dict[str, Any]]] = {s: [] for s in solvers}
    gen_steps = []
    work = {"time": 0.0, "calls": 0, "evaluations": 0, "partitioned": 0, "wall": 0.0}
    dls_options = {"time_budget": math.inf, "restarts": args.restarts}
    track_options = {} if args.max_states is None else {"max_states": args.max_states}
    warm = random_joint_path(arm, 8, np.random.default_rng(10**6)).poses
    arm_ik.track(arm, warm, **track_options)  # warm-up
    if reference:
        args.reference_track(arm, warm)
    seeds = range(args.first_seed, args.first_seed + args.paths)
    for seed in seeds:
        path = random_joint_path(arm, args.frames, np.random.default_rng(seed))
        q0 = path.q[0]
        gen_steps.append(path.max_step)
        if "track" in rows:
            before = (meter.time, meter.calls, meter.evaluations, meter.partitioned)
            start = time.perf_counter()
            res = arm_ik.track(arm, path.poses, q0=q0, **track_options)
            elapsed = time.perf_counter() - start
            work["wall"] += elapsed
            for k, v0 in zip(("time", "calls", "evaluations", "partitioned"), before, strict=True):
                work[k] += getattr(meter, k) - v0
            rows["track"].append(score(res.q, res.success, path.max_step, elapsed))
        if reference:
            start = time.perf_counter()
            ref = args.reference_track(arm, path.poses, q0=q0)
            elapsed = time.perf_counter() - start
            rows[reference].append(score(ref.q, ref.success, path.max_step, elapsed))
        for solver, method in (("dls", "dls"), ("analytic-seed", "analytic")):
            if solver in rows:
                opts = dls_options if method == "dls" else {"policy": "seed"}
                start = time.perf_counter()
                q, ok = sequential(arm, path.poses, q0, method, opts)
                rows[solver].append(score(q, ok, path.max_step, time.perf_counter() - start))
        done = seed - args.first_seed + 1
        if args.progress and done % max(1, args.paths // 10) == 0:
            print(f"  {name}: {done}/{args.paths} paths", file=sys.stderr, flush=True)
    frames = args.paths * args.frames
    out = {s: summarise(r) for s, r in rows.items()}
    out["generating"] = {"max_step_max": float(max(gen_steps)),
                         "max_step_median": float(np.median(gen_steps))}  # fmt: skip
    if "track" in rows:
        out["track"] |= {
            "evaluations_per_frame": work["evaluations"] / frames,
            "partitioned_per_frame": work["partitioned"] / frames,
            "solver_calls_per_frame": work["calls"] / frames,
            "time_in_exact_solver_us": 1e6 * work["time"] / frames,
            "time_outside_us": 1e6 * (work["wall"] - work["time"]) / frames,
            "failing_paths": [
                i for i, r in zip(seeds, rows["track"], strict=True) if not r["goal"]
            ],
            "failing_ratios": [r["ratio"] for r in rows["track"] if not r["goal"]],
        }
    if reference:
        out[reference]["failing_paths"] = [i for i, r in zip(seeds, rows[reference], strict=True)
                                           if not r["goal"]]  # fmt: skip
    for solver, r in rows.items():  # per path, in seed order: two runs compare path by path
        out[solver]["seeds"] = list(seeds)
        out[solver]["ratios"] = [x["ratio"] for x in r]
    return out


def _misses(seeds: list[int], ratios: list[float]) -> str:
    return "[" + ", ".join(f"{i}: {r:.2f}" for i, r in zip(seeds, ratios, strict=True)) + "]"


def print_arm(name: str, out: dict[str, Any]) -> None:
    gen = out["generating"]
    print(f"\n## {name}: generating paths' largest step: median {gen['max_step_median']:.4f} rad, "
          f"max {gen['max_step_max']:.4f} rad\n")  # fmt: skip
    print(
        "| solver | frames solved | max jump [rad] | max step ratio | jumps > 0.1 rad | "
        "jumps > 0.5 rad | paths within 1.5× | paths meeting all goals | time / frame [µs] |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for solver in [k for k in out if k not in ("generating",)]:
        if "paths" in out[solver]:
            s = out[solver]
            n = s["paths"]
            print(f"| {solver} | {100 * s['solved']:.2f} % | {s['max_jump']:.4g} | "
                  f"{s['max_ratio']:.3g} | "
                  f"{s['jumps>0.1']} | {s['jumps>0.5']} | {s['paths_within_1.5x']}/{n} | "
                  f"{s['paths_meeting_goals']}/{n} | {s['time_per_frame_us']:.0f} |")  # fmt: skip
    if "track" in out:
        t = out["track"]
        print(f"\ntrack: {t['evaluations_per_frame']:.0f} elbow evaluations (pose × swivel × "
              f"elbow sign, 4 branches each) and {t['partitioned_per_frame']:.0f} partition per "
              f"frame in {t['solver_calls_per_frame']:.1f} calls; "
              f"{t['time_in_exact_solver_us']:.0f} µs inside compiled code and the exact "
              f"solver, {t['time_outside_us']:.0f} µs "
              f"outside, per frame; "
              f"paths missing a goal (seed: max step ratio): "
              f"{_misses(t['failing_paths'], t['failing_ratios'])}")  # fmt: skip
    for solver in [k for k in out if k.startswith("track@")]:
        print(f"{solver}: paths missing a goal: {out[solver]['failing_paths']}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", default=",".join(ARMS))
    parser.add_argument("--paths", type=int, default=200)
    parser.add_argument("--first-seed", type=int, default=0,
                        help="seed of the first path (then first + 1, ...)")  # fmt: skip
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--solvers", default="track,dls,analytic-seed")
    parser.add_argument("--restarts", type=int, default=50, help="DLS restarts per frame")
    parser.add_argument("--json", type=Path, default=None, help="write the summary here")
    parser.add_argument("--progress", action="store_true")
    parser.add_argument("--max-states", type=int, default=None,
                        help="track's max_states (default: its own default)")  # fmt: skip
    parser.add_argument("--against", default=None, metavar="REF",
                        help="also run track as at git revision REF, side by side")  # fmt: skip
    args = parser.parse_args(argv)
    if args.first_seed < 0:
        parser.error(f"--first-seed must be >= 0, got {args.first_seed}")
    args.solvers = args.solvers.split(",")
    args.reference_track = load_reference(args.against) if args.against else None
    meter = Meter()
    states = "" if args.max_states is None else f"; track max_states={args.max_states}"
    print(f"bench_track: {args.paths} paths (seeds {args.first_seed}–"
          f"{args.first_seed + args.paths - 1}) × {args.frames} frames per arm; numpy "
          f"{np.__version__}, arm-ik {arm_ik.__version__}{states}")  # fmt: skip
    results = {}
    for name in args.arms.split(","):
        results[name] = run_arm(name, args, meter)
        print_arm(name, results[name])
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
