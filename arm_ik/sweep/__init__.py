"""Workspace sweeps: target sets, resumable runs of every solver, summaries, accuracy baselines.

* :mod:`~arm_ik.sweep.targets`: reachable joint targets and Cartesian-grid targets;
* :mod:`~arm_ik.sweep.config`: :class:`SweepConfig`, what determines a sweep, its targets,
  size and ``meta.json``;
* :mod:`~arm_ik.sweep.run`: :func:`run_sweep` writes Parquet parts and resumes from them;
* :mod:`~arm_ik.sweep.integrity`: the rules it follows, for any chunked job: fingerprints,
  verified Parquet parts, atomic writes, an exclusive directory lock, resource checks;
* :mod:`~arm_ik.sweep.summary`: per-solver statistics as JSON and Markdown;
* :mod:`~arm_ik.sweep.baseline`: the pinned sweeps behind ``tests/baselines/``.
"""

from arm_ik.sweep.config import DEFAULT_SOLVERS, SweepConfig
from arm_ik.sweep.run import run_sweep
from arm_ik.sweep.targets import TargetSet, grid_targets, joint_targets

__all__ = [
    "DEFAULT_SOLVERS",
    "SweepConfig",
    "TargetSet",
    "grid_targets",
    "joint_targets",
    "run_sweep",
]
