"""DLS baseline benchmark, TRAC-IK protocol.

Per arm: ``n`` random configurations uniform within the joint limits → target poses by
Pinocchio FK; DLS seeded at the middle of the limits, and separately at the neutral (zero)
configuration; success judged by :func:`arm_ik.solve` (Pinocchio FK within 1e-5 m and
1e-5 rad, within limits); a 5 ms budget per target. Reported per row: success rate, mean /
median / p95 time per target (failures included), median iterations, mean attempts.

Usage::

    .venv/bin/python scripts/bench_dls.py --n 200            # smoke run
    .venv/bin/python scripts/bench_dls.py --write            # full run, updates the docs

``run(arms, n_targets, ...)`` is importable (``scripts/bench.py`` uses it) and returns rows.
"""

from __future__ import annotations

import argparse
import math
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import arm_ik
from arm_ik.dls import PRESETS

ARMS = ("paper", "human-left", "human-right")
N_TARGETS = 10_000
TIME_BUDGET = 5e-3
"""Budget per target [s] (TRAC-IK protocol)."""
JUDGE_TOLERANCE = 1e-5
"""Success tolerance [m] and [rad] (TRAC-IK protocol), applied by the common judge."""
STOP_TOLERANCE = PRESETS["tuned"].tolerance
"""The solvers' own stopping test on ‖log6‖, strictly below the judge's so that it agrees."""
SEEDS = ("mid", "zero")
DOC_PATH = Path(__file__).resolve().parent.parent / "docs" / "benchmarks.md"
HEADING = "## DLS baseline (TRAC-IK protocol)"


@dataclass(frozen=True)
class Variant:
    """One benchmarked solver configuration."""

    label: str
    preset: str
    restarts: bool
    options: dict[str, Any] = field(default_factory=dict)


VARIANTS = (
    Variant("doc", "doc", False),
    Variant("doc", "doc", True, {"restarts": PRESETS["tuned"].restarts}),
    Variant("tuned", "tuned", False, {"restarts": 0}),
    Variant("tuned", "tuned", True),
)

ABLATION = (
    Variant("tuned", "tuned", True),
    Variant("joint_limits=clip", "tuned", True, {"joint_limits": "clip"}),
    Variant("max_step=inf", "tuned", True, {"max_step": math.inf}),
    Variant("max_step=0.5", "tuned", True, {"max_step": 0.5}),
    Variant("damping=1e-12", "tuned", True, {"damping": 1e-12}),
    Variant("damping=1e-4", "tuned", True, {"damping": 1e-4}),
    Variant("stall_iterations=10", "tuned", True, {"stall_iterations": 10}),
    Variant(
        "no stall test, max_iterations=12",
        "tuned",
        True,
        {"stall_iterations": 0, "max_iterations": 12},
    ),
    Variant("no stall test, max_iterations=100", "tuned", True, {"stall_iterations": 0}),
    Variant("step_size=0.5", "tuned", True, {"step_size": 0.5}),
)
"""One change at a time from the tuned preset (all with restarts): why tuned is tuned."""


def run(
    arms: Sequence[str] = ARMS,
    n_targets: int = N_TARGETS,
    *,
    seed: int = 0,
    workers: int = 1,
    progress: bool = True,
    variants: Sequence[Variant] = VARIANTS,
) -> list[dict[str, Any]]:
    """Run the benchmark, print the Markdown table and return its rows (one dict per row)."""
    rows = []
    for name in arms:
        arm = arm_ik.load_arm(name)
        q_true = arm.random_q(n_targets, np.random.default_rng(seed))
        targets = arm.fk(q_true)
        for start in SEEDS:
            q0 = arm.q_mid if start == "mid" else np.zeros(arm.nq)
            for v in variants:
                result = arm_ik.solve(
                    arm, targets, "dls", preset=v.preset, q0=q0, tolerance=STOP_TOLERANCE,
                    time_budget=TIME_BUDGET, position_tolerance=JUDGE_TOLERANCE,
                    orientation_tolerance=JUDGE_TOLERANCE, rng_seed=seed, workers=workers,
                    progress=progress, **v.options,
                )  # fmt: skip
                t = result.solve_time * 1e3
                statuses, counts = np.unique(result.status[~result.success], return_counts=True)
                rows.append({
                    "arm": name, "preset": v.label, "restarts": v.restarts, "seed": start,
                    "n": n_targets, "success": 100.0 * result.success_rate,
                    "mean_ms": float(t.mean()), "median_ms": float(np.median(t)),
                    "p95_ms": float(np.percentile(t, 95)),
                    "median_iterations": float(np.median(result.iterations)),
                    "mean_attempts": float(np.mean(result.details["attempts"])),
                    "failures": dict(zip(statuses.tolist(), counts.tolist(), strict=True)),
                })  # fmt: skip
    print(table(rows))
    return rows


def table(rows: Sequence[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    lines = [
        "| arm | preset | restarts | seed | success [%] | mean [ms] | median [ms] | p95 [ms] "
        "| median iterations | mean attempts | failures |",
        "|---|---|---|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        failures = ", ".join(f"{k}: {c}" for k, c in r["failures"].items()) or "—"
        lines.append(
            f"| {r['arm']} | {r['preset']} | {'yes' if r['restarts'] else 'no'} | {r['seed']} "
            f"| {r['success']:.2f} | {r['mean_ms']:.3f} | {r['median_ms']:.3f} "
            f"| {r['p95_ms']:.3f} | {r['median_iterations']:.0f} | {r['mean_attempts']:.2f} "
            f"| {failures} |"
        )
    return "\n".join(lines)


BEGIN, END = "<!-- bench_dls: begin (generated) -->", "<!-- bench_dls: end -->"


def write_section(rows: Sequence[dict[str, Any]], note: str, path: Path = DOC_PATH) -> None:
    """Put the table between the generated-block markers of the :data:`HEADING` section.

    Text around the markers (the discussion) is kept; without a section, one is appended.
    """
    block = f"{BEGIN}\n{note}\n\n{table(rows)}\n{END}"
    text = path.read_text() if path.exists() else "# Benchmarks\n"
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        text = head + block + rest.split(END, 1)[1]
    else:
        text = text.rstrip() + f"\n\n{HEADING}\n\n{block}\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def main(argv: Sequence[str] | None = None) -> list[dict[str, Any]]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=N_TARGETS, help="targets per arm")
    parser.add_argument("--arms", nargs="+", default=list(ARMS))
    parser.add_argument("--workers", type=int, default=1, choices=(1, 2))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--write", action="store_true", help=f"update {DOC_PATH.name}")
    parser.add_argument("--ablation", action="store_true",
                        help="one change at a time from the tuned preset")  # fmt: skip
    args = parser.parse_args(argv)
    start = time.perf_counter()
    rows = run(args.arms, args.n, seed=args.seed, workers=args.workers,
               progress=not args.no_progress,
               variants=ABLATION if args.ablation else VARIANTS)  # fmt: skip
    elapsed = time.perf_counter() - start
    print(f"total {elapsed:.0f} s")
    if args.write and not args.ablation:
        note = (
            f"Measured by `scripts/bench_dls.py --n {args.n} --seed {args.seed} --workers "
            f"{args.workers}` ({elapsed / 60:.0f} min, {platform.machine()}, Python "
            f"{platform.python_version()}, Pinocchio {pin.__version__})."
        )
        write_section(rows, note)
    return rows


if __name__ == "__main__":
    main()
