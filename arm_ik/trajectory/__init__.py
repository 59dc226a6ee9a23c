"""Trajectory IK: follow a hand path with a continuous joint path, exact at every frame.

* :mod:`~arm_ik.trajectory.tracker`: :func:`track`, the entry point;
* :mod:`~arm_ik.trajectory.candidates`: each frame's feasible pieces per branch and the swivel
  samples inside them;
* :mod:`~arm_ik.trajectory.search`: dynamic programming over branch × swivel bin;
* :mod:`~arm_ik.trajectory.refine`: Newton on the swivels, local search at large steps;
* :mod:`~arm_ik.trajectory.objectives`: ``"smooth"``, ``"centre"``, ``"potential"``,
  ``"manipulability"``;
* :mod:`~arm_ik.trajectory.result`: :class:`TrackResult`;
* :mod:`~arm_ik.trajectory.paths`: lines, circles, figure-eights, random smooth joint paths,
  CSV files.
"""

from arm_ik.trajectory.objectives import OBJECTIVES
from arm_ik.trajectory.paths import (
    HandPath,
    circle,
    demo_path,
    figure_eight,
    line,
    random_joint_path,
    read_csv,
)
from arm_ik.trajectory.result import STATUS_RECONFIGURE, TrackResult
from arm_ik.trajectory.tracker import RECONFIGURE_STEP, track

__all__ = [
    "OBJECTIVES",
    "RECONFIGURE_STEP",
    "STATUS_RECONFIGURE",
    "HandPath",
    "TrackResult",
    "circle",
    "demo_path",
    "figure_eight",
    "line",
    "random_joint_path",
    "read_csv",
    "track",
]
