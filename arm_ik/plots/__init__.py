"""Figures of sweep results and of the arm; the only package of arm-ik that imports matplotlib.

Figures are built on :class:`matplotlib.figure.Figure` directly, never through ``pyplot``, so
no GUI backend is ever selected: saving uses the Agg (PNG) and SVG canvases whether or not a
display exists. Every ``plot_*`` function returns a figure; :func:`save` writes it as PNG
and SVG, and :func:`plot_sweep` draws everything a sweep directory supports.

Slices of the workspace are named for a root frame with x forward, y left and z up (as in
example-robot-data's human): sagittal is the x–z plane, frontal y–z, transverse x–y, each
through the shoulder centre.
"""

from arm_ik.plots._common import STATUS_POINTS, save
from arm_ik.plots.arm import (
    plot_arm_3d,
    plot_feasible_swivel,
    plot_paper_statuses,
    plot_reach_swivel,
)
from arm_ik.plots.capability import (
    plot_capability,
    plot_capability_3d,
    plot_capability_slices,
    plot_cells_found,
    plot_orientation_sphere,
    plot_reachability_histogram,
    voxel_at,
)
from arm_ik.plots.population import (
    plot_population,
    plot_population_index,
    plot_population_levels,
)
from arm_ik.plots.sweep import (
    plot_error_cdfs,
    plot_reachability,
    plot_sweep,
    plot_times,
    plot_vs_distance,
    reachability_fractions,
)
from arm_ik.plots.track import (
    animate_track,
    plot_objective_swivels,
    plot_step_comparison,
    plot_track_joints,
    plot_track_swivel,
)

__all__ = [
    "STATUS_POINTS",
    "animate_track",
    "plot_arm_3d",
    "plot_capability",
    "plot_capability_3d",
    "plot_capability_slices",
    "plot_cells_found",
    "plot_error_cdfs",
    "plot_feasible_swivel",
    "plot_objective_swivels",
    "plot_orientation_sphere",
    "plot_paper_statuses",
    "plot_population",
    "plot_population_index",
    "plot_population_levels",
    "plot_reach_swivel",
    "plot_reachability",
    "plot_reachability_histogram",
    "plot_step_comparison",
    "plot_sweep",
    "plot_times",
    "plot_track_joints",
    "plot_track_swivel",
    "plot_vs_distance",
    "reachability_fractions",
    "save",
    "voxel_at",
]
