"""Accuracy regression: pinned sweeps, their committed baselines, and the comparison.

A baseline (``tests/baselines/<model>.json``) holds, per solver and target set, the success
rate and error percentiles of a pinned sweep (fixed seeds and sizes, DLS stopped by an
iteration cap rather than a clock, so the numbers are reproducible). ``tests/test_regression.py``
re-runs the sweeps and fails, naming metric, model, solver, baseline and new value, when
accuracy worsens beyond the tolerances below. ``scripts/update_baselines.py`` rewrites the
files when a change is intentional; their diff is the review.
"""

from __future__ import annotations

import json
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arm_ik.catalog import BUILTIN_MODELS
from arm_ik.model import load_arm
from arm_ik.sweep.config import SweepConfig
from arm_ik.sweep.run import run_sweep

MODELS = tuple(BUILTIN_MODELS)
"""The models with a committed baseline: every built-in model."""
METRICS = (
    "success_rate",
    "position_error_p50",
    "position_error_p99",
    "orientation_error_p50",
    "orientation_error_p99",
)
SUCCESS_RATE_DROP = 0.005
"""Largest accepted fall of a success rate (absolute)."""
ERROR_GROWTH = 10.0
"""Largest accepted growth factor of an error percentile ..."""
ERROR_SLACK = 1e-13
"""... beyond this absolute slack [m or rad], so round-off-level errors may move freely."""


def pinned_config(model: str) -> SweepConfig:
    """The pinned sweep of ``model``: all three solvers, joint and grid targets."""
    return SweepConfig(
        model=model,
        solvers=("paper", "analytic", "dls"),
        targets=("joint", "grid"),
        samples=1000,
        seed=2010,
        n_orientations=4,
        part_size=500,
        solver_options={"dls": {"time_budget": math.inf, "restarts": 4, "rng_seed": 0}},
    )


def measure(model: str) -> dict[str, Any]:
    """Run the pinned sweep of ``model`` and return its baseline record."""
    config = pinned_config(model)
    with tempfile.TemporaryDirectory(prefix="arm-ik-baseline-") as tmp:
        run_sweep(load_arm(model), config, tmp)
        summary = json.loads((Path(tmp) / "summary.json").read_text())
    solvers = {
        solver: {
            kind: {m: stats[m] for m in (*METRICS, "n")}
            for kind, stats in record["by_target_set"].items()
        }
        for solver, record in summary["solvers"].items()
    }
    return {
        "model": model,
        "config": {
            "samples": config.samples,
            "seed": config.seed,
            "n_orientations": config.n_orientations,
            "solver_options": {k: dict(v) for k, v in config.solver_options.items()},
        },
        "solvers": solvers,
    }


@dataclass(frozen=True)
class Regression:
    """One metric that got worse than its baseline allows."""

    model: str
    solver: str
    target_set: str
    metric: str
    baseline: float | None
    value: float | None

    def __str__(self) -> str:
        return (
            f"{self.metric} of solver '{self.solver}' on model '{self.model}' "
            f"({self.target_set} targets) worsened: baseline {self.baseline}, now {self.value}"
        )


def _worse(metric: str, old: float | None, new: float | None) -> bool:
    if metric == "success_rate":
        return new is None or (old is not None and new < old - SUCCESS_RATE_DROP)
    if old is None:  # an infinite percentile cannot get worse
        return False
    return new is None or new > max(old * ERROR_GROWTH, old + ERROR_SLACK)


def compare(baseline: dict[str, Any], measured: dict[str, Any]) -> list[Regression]:
    """Metrics of ``measured`` worse than ``baseline`` allows (missing entries count)."""
    out = []
    for solver, sets in baseline["solvers"].items():
        for kind, stats in sets.items():
            new = measured["solvers"].get(solver, {}).get(kind, {})
            for metric in METRICS:
                value = new.get(metric) if new else None
                if _worse(metric, stats[metric], value):
                    out.append(
                        Regression(baseline["model"], solver, kind, metric, stats[metric], value)
                    )
    return out
