"""Figures of population maps (:mod:`arm_ik.population`).

:func:`plot_population_levels` draws, on the three planes through the shoulder, the voxels
reachable (with some orientation) by at least 5 %, 50 % and 95 % of the population as nested
filled levels; :func:`plot_population_index` the population's mean reachability index on the
same planes. :func:`plot_population` draws both for an output directory.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from arm_ik.exceptions import InvalidInputError
from arm_ik.plots._common import _AXIS, SLICES, save
from arm_ik.plots.capability import plane_values

if TYPE_CHECKING:
    import xarray as xr

LEVEL_COLOURS = ("#c6dbef", "#6baed6", "#08519c")
"""Fill of the bands ≥ p1, ≥ p2, ≥ p3 (light to dark: the darker, the more people reach it)."""


def _planes(fig: Figure) -> list[Axes]:
    return list(fig.subplots(1, 3))


def plot_population_levels(ds: xr.Dataset, levels: Sequence[float] | None = None) -> Figure:
    """Voxels reachable by ≥ each level of the population, on the three shoulder planes.

    Args:
        ds: a population map (:func:`arm_ik.population.load_population`).
        levels: three increasing fractions in (0, 1] (default: the map's ``levels``).
    """
    lv = [float(v) for v in (levels if levels is not None else ds.attrs["levels"])]
    if len(lv) != 3 or lv[-1] > 1 or not all(a < b for a, b in itertools.pairwise([0.0, *lv])):
        raise InvalidInputError("levels", "three increasing fractions in (0, 1]", repr(lv))
    res = float(ds.attrs["resolution_m"])
    n = ds.sizes["x"] // 2
    ext = (n + 0.5) * res
    eps = 1e-6  # float32 sums of weights
    cmap = ListedColormap(LEVEL_COLOURS)
    norm = BoundaryNorm([0.5, 1.5, 2.5, 3.5], cmap.N)
    fig = Figure(figsize=(15.0, 5.6), layout="constrained")
    arms = ds.sizes["arm"]
    for ax, plane in zip(_planes(fig), SLICES, strict=True):
        h, v, _ = SLICES[plane]
        frac = plane_values(ds, "population_fraction", plane)
        band = sum((frac >= p - eps).astype(int) for p in lv)
        ax.imshow(np.ma.masked_where(band == 0, band), origin="lower", cmap=cmap, norm=norm,
                  extent=(-ext, ext, -ext, ext), interpolation="nearest")  # fmt: skip
        ax.set_facecolor("0.95")
        ax.plot(0, 0, "r+", ms=10, mew=1.8)
        ax.set_title(f"{plane} plane ({_AXIS[h]}–{_AXIS[v]} through the shoulder)", fontsize=10)
        ax.set_xlabel(f"{_AXIS[h]} − shoulder [m]")
        ax.set_ylabel(f"{_AXIS[v]} − shoulder [m]")
        ax.set_aspect("equal")
        ax.set_xlim(-ext, ext)
        ax.set_ylim(-ext, ext)
    handles = [Patch(facecolor=c, edgecolor="k", lw=0.5,
                     label=f"reachable by ≥ {100 * p:g} % of the population")
               for c, p in zip(LEVEL_COLOURS, lv, strict=True)]  # fmt: skip
    handles.append(Patch(facecolor="0.95", edgecolor="k", lw=0.5, label="by fewer (or none)"))
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=9,
               title="red +: shoulder centre")  # fmt: skip
    fig.suptitle(f"Population map of {ds.attrs['model']}: {arms} arms, {res:g} m voxels × "
                 f"{ds.attrs['orientation_set']}; a voxel counts for an arm when some "
                 "orientation is reachable")  # fmt: skip
    return fig


def plot_population_index(ds: xr.Dataset) -> Figure:
    """The population's weighted mean reachability index on the three shoulder planes."""
    res = float(ds.attrs["resolution_m"])
    n = ds.sizes["x"] // 2
    ext = (n + 0.5) * res
    fig = Figure(figsize=(15.0, 5.2), layout="constrained")
    image = None
    axes = _planes(fig)
    for ax, plane in zip(axes, SLICES, strict=True):
        h, v, _ = SLICES[plane]
        values = plane_values(ds, "reachability_index_mean", plane)
        image = ax.imshow(np.ma.masked_where(values <= 0, values), origin="lower",
                          extent=(-ext, ext, -ext, ext), vmin=0.0, vmax=1.0, cmap="viridis",
                          interpolation="nearest")  # fmt: skip
        ax.set_facecolor("0.92")
        ax.plot(0, 0, "r+", ms=10, mew=1.8, label="shoulder centre")
        ax.set_title(f"{plane} plane ({_AXIS[h]}–{_AXIS[v]} through the shoulder)", fontsize=10)
        ax.set_xlabel(f"{_AXIS[h]} − shoulder [m]")
        ax.set_ylabel(f"{_AXIS[v]} − shoulder [m]")
        ax.set_aspect("equal")
    assert image is not None
    axes[0].legend(fontsize=8, loc="upper left")
    fig.colorbar(image, ax=axes, shrink=0.85,
                 label="mean reachability index (fraction of orientations)")  # fmt: skip
    fig.suptitle(f"Population map of {ds.attrs['model']}: mean reachability index over "
                 f"{ds.sizes['arm']} arms (grey: no arm reaches the voxel)")  # fmt: skip
    return fig


def plot_population(out_dir: str | Path) -> list[Path]:
    """Draw the population figures of ``out_dir`` into ``out_dir/plots``; returns the paths."""
    from arm_ik.population import load_population

    out = Path(out_dir)
    ds = load_population(out)
    paths = save(plot_population_levels(ds), out / "plots", "population_levels")
    paths += save(plot_population_index(ds), out / "plots", "population_index")
    return paths
