"""Figures of capability maps (:mod:`arm_ik.capability`).

The reachability index and the mean swivel measure on the three planes through the shoulder, a
cut-away 3-D view, the histogram of the reachability index, the orientation sphere of one
voxel, and the cells-found-versus-time curves of the validation; :func:`plot_capability` draws
the first four for an output directory.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from arm_ik.plots._common import _AXIS, SLICES, save

if TYPE_CHECKING:
    import xarray as xr

HISTOGRAM_BINS = 40
"""Bins of the reachability-index histogram over [0, 1]."""
CUTAWAY_VIEW = (22.0, -58.0)
"""(elevation, azimuth) [deg] of the 3-D view; the octant facing it is cut away."""


def _voxel(ds: xr.Dataset, name: str) -> NDArray[np.float64]:
    return np.asarray(ds[name].values, dtype=np.float64)


def _half(ds: xr.Dataset) -> tuple[int, float]:
    res = float(ds.attrs["resolution_m"])
    return ds.sizes["x"] // 2, res


def plane_values(ds: xr.Dataset, name: str, plane: str) -> NDArray[np.float64]:
    """A voxel variable on a plane through the shoulder, indexed ``[vertical, horizontal]``."""
    h, v, held = SLICES[plane]
    n, _ = _half(ds)
    values = np.take(_voxel(ds, name), n, axis=held)  # remaining axes in order (h < v or not)
    kept = [a for a in range(3) if a != held]
    return np.asarray(values if kept == [v, h] else values.T)


def plot_capability_slices(ds: xr.Dataset) -> Figure:
    """Reachability index (top) and mean swivel measure (bottom) on the three shoulder planes."""
    n, res = _half(ds)
    ext = (n + 0.5) * res
    r_lo, r_hi = ds.attrs["tip_distance_range_m"]
    rows = (("reachability_index", "reachability index", "viridis", (0.0, 1.0)),
            ("swivel_measure_mean", "mean swivel measure [rad]", "magma",
             (0.0, float(np.nanmax(_voxel(ds, "swivel_measure_mean"))) or 1.0)))  # fmt: skip
    fig = Figure(figsize=(13.5, 8.6), layout="constrained")
    axes = fig.subplots(2, 3)
    t = np.linspace(0, 2 * np.pi, 361)
    for r, (name, label, cmap, (lo, hi)) in enumerate(rows):
        image = None
        for c, plane in enumerate(SLICES):
            h, v, _ = SLICES[plane]
            ax = axes[r, c]
            values = plane_values(ds, name, plane)
            image = ax.imshow(np.ma.masked_where(values <= 0, values), origin="lower",
                              extent=(-ext, ext, -ext, ext), vmin=lo, vmax=hi, cmap=cmap,
                              interpolation="nearest")  # fmt: skip
            ax.set_facecolor("0.92")
            ax.plot(r_hi * np.cos(t), r_hi * np.sin(t), "k--", lw=0.7, label="reach (max, min)")
            if r_lo > 0:
                ax.plot(r_lo * np.cos(t), r_lo * np.sin(t), "k--", lw=0.7)
            ax.plot(0, 0, "r+", ms=9, mew=1.5, label="shoulder centre")
            ax.set_title(f"{label}\n{plane} plane ({_AXIS[h]}–{_AXIS[v]} through the shoulder)",
                         fontsize=9)  # fmt: skip
            ax.set_xlabel(f"{_AXIS[h]} − shoulder [m]")
            ax.set_ylabel(f"{_AXIS[v]} − shoulder [m]")
            ax.set_aspect("equal")
        assert image is not None
        fig.colorbar(image, ax=axes[r], shrink=0.85, label=label)
    axes[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Exact capability map of {ds.attrs['model']}: {res:g} m voxels × "
                 f"{ds.attrs['orientation_set']} (grey: no reachable cell)")  # fmt: skip
    return fig


def plot_capability_3d(ds: xr.Dataset) -> Figure:
    """Voxels with a reachable cell as cubes coloured by reachability index, one octant cut away.

    The octant facing the viewer is removed, so its three faces show the inside of the map.
    Matplotlib draws only the exposed faces (rasterised in the SVG).
    """
    import matplotlib as mpl

    n, res = _half(ds)
    index = _voxel(ds, "reachability_index")
    elev, azim = CUTAWAY_VIEW
    eye = np.array(
        [
            np.cos(np.radians(azim)) * np.cos(np.radians(elev)),
            np.sin(np.radians(azim)) * np.cos(np.radians(elev)),
            np.sin(np.radians(elev)),
        ]
    )
    steps = np.arange(2 * n + 1) - n
    rel = np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), axis=-1) * res
    cut = np.all(rel * np.sign(eye) > 0, axis=-1)  # the octant facing the viewer
    filled = (index > 0) & ~cut
    corners = (np.arange(2 * n + 2) - n - 0.5) * res
    cx, cy, cz = np.meshgrid(corners, corners, corners, indexing="ij")
    cmap = mpl.colormaps["viridis"]
    norm = mpl.colors.Normalize(vmin=0.0, vmax=1.0)
    fig = Figure(figsize=(8.2, 7.2), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    faces = ax.voxels(cx, cy, cz, filled, facecolors=cmap(norm(index)), shade=True)
    for poly in faces.values():
        poly.set_rasterized(True)
    ax.scatter([0], [0], [0], color="r", marker="+", s=120, label="shoulder centre")
    ax.view_init(elev=elev, azim=azim)
    ext = (n + 0.5) * res
    ax.set(xlim=(-ext, ext), ylim=(-ext, ext), zlim=(-ext, ext))
    ax.set_box_aspect((1, 1, 1))
    for setter, axis in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), "xyz", strict=True):
        setter(f"{axis} − shoulder [m]")
    ax.legend(loc="upper left", fontsize=8)
    fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.6,
                 label="reachability index (fraction of orientations)")  # fmt: skip
    ax.set_title(f"{ds.attrs['model']}: the {int((index > 0).sum()):,} voxels with a reachable "
                 "cell, the octant facing the viewer cut away", fontsize=10)  # fmt: skip
    return fig


def plot_reachability_histogram(ds: xr.Dataset) -> Figure:
    """Histogram of the reachability index over the voxels in reach.

    The index is a multiple of ``1 / M`` (``1 / K`` for a Zacharias set); the bins group whole
    multiples (at most :data:`HISTOGRAM_BINS` bins) so that none is emptier by aliasing.
    """
    index = _voxel(ds, "reachability_index")
    in_reach = np.asarray(ds["in_reach"].values, dtype=bool)
    values = index[in_reach]
    zero = int(np.count_nonzero(values == 0))
    count = ds.sizes["direction"] if "direction" in ds.dims else ds.sizes["orientation"]
    group = -(-count // HISTOGRAM_BINS)
    edges = (np.arange(0, count + group, group) + 0.5) / count  # the last one is past 1
    positive = values[values > 0]
    fig = Figure(figsize=(7.2, 4.4), layout="constrained")
    ax = fig.subplots()
    ax.hist(positive, bins=edges.tolist(), color="C0", edgecolor="white",
            label=f"{positive.size:,} voxels with a reachable cell (mean index "
                  f"{positive.mean() if positive.size else 0.0:.3f})")  # fmt: skip
    ax.bar([0], [zero], width=1.0 / HISTOGRAM_BINS, color="0.6",
           label=f"{zero:,} voxels in reach without one (index 0)")  # fmt: skip
    ax.set_xlabel("reachability index (fraction of orientations reachable)")
    ax.set_ylabel("number of voxels")
    ax.set_xlim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{ds.attrs['model']}, {float(ds.attrs['resolution_m']):g} m × "
                 f"{ds.attrs['orientation_set']}: voxels whose cube meets the reach shell",
                 fontsize=10)  # fmt: skip
    return fig


def voxel_at(path: str | Path, point: Sequence[float], name: str = "point") -> tuple[int, int, int]:
    """Indices of the voxel of the map at ``path`` holding a root-frame ``point`` [m].

    Raises:
        InvalidInputError: the point is not finite or is outside the grid (the message names
            ``name``; :func:`arm_ik.capability.grid.voxel_index`).
    """
    from arm_ik.capability import load
    from arm_ik.capability.grid import voxel_index

    ds = load(path)
    axes = [np.asarray(ds[d].values) for d in "xyz"]
    return voxel_index(axes, float(ds.attrs["resolution_m"]), point, name)


def best_voxel(ds: xr.Dataset) -> tuple[int, int, int]:
    """The voxel of largest reachability index (ties: nearest the shoulder, then C order)."""
    index = _voxel(ds, "reachability_index")
    n, _ = _half(ds)
    ijk = np.argwhere(index == index.max())
    dist = np.linalg.norm(ijk - n, axis=1)
    return tuple(int(v) for v in ijk[int(np.argmin(dist))])  # type: ignore[return-value]


def plot_orientation_sphere(ds: xr.Dataset, voxel: Sequence[int] | None = None) -> Figure:
    """Which approach directions are reachable at one voxel: a sphere and an equal-area map.

    The map's vertical axis is ``sin(elevation)`` (Lambert's cylindrical projection), so evenly
    spread directions look evenly spread; its ticks are labelled in degrees.

    For an SO(3) set each orientation is a point at its approach direction (green reachable,
    grey not); for a Zacharias set each direction is coloured by the fraction of its rolls
    that are reachable (grey: none).
    """
    ix, iy, iz = best_voxel(ds) if voxel is None else (int(v) for v in voxel)
    reach = np.asarray(ds["reachable"].isel(x=ix, y=iy, z=iz).values, dtype=bool)
    approach = np.stack([np.asarray(ds[f"approach_{c}"].values) for c in "xyz"], axis=1)
    zach = "direction" in ds.dims
    if zach:
        dirs = np.stack([np.asarray(ds[f"direction_{c}"].values) for c in "xyz"], axis=1)
        of = np.asarray(ds["orientation_direction"].values)
        frac = np.bincount(of, weights=reach, minlength=len(dirs)) / np.bincount(of)
        points, colour = dirs, frac
    else:
        points, colour = approach, reach.astype(np.float64)
    fig = Figure(figsize=(12.5, 5.4), layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 37), np.linspace(0, np.pi, 19))
    ax3.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85",
                       lw=0.4)  # fmt: skip
    ok = colour > 0
    azimuth = np.degrees(np.arctan2(points[:, 1], points[:, 0]))
    elevation = np.clip(points[:, 2], -1, 1)  # sin(elevation): equal-area
    styles: dict[str, Any] = (
        {"c": colour[ok], "cmap": "viridis", "vmin": 0.0, "vmax": 1.0,
         "label": "reachable (colour: fraction of rolls)"} if zach
        else {"color": "tab:green", "label": "reachable"}
    )  # fmt: skip
    ax3.scatter(*points[~ok].T, color="0.6", s=14, label="not reachable")
    ax3.scatter(*points[ok].T, s=22, **styles)
    ax2.scatter(azimuth[~ok], elevation[~ok], color="0.6", s=14, label="not reachable")
    sc = ax2.scatter(azimuth[ok], elevation[ok], s=22, **styles)
    if zach:
        fig.colorbar(sc, ax=ax2, shrink=0.8, label="fraction of rolls reachable")
    ax3.set_box_aspect((1, 1, 1))
    for setter, axis in zip((ax3.set_xlabel, ax3.set_ylabel, ax3.set_zlabel), "xyz", strict=True):
        setter(f"approach {axis} (root frame)")
    ax2.set_xlabel("azimuth of the approach direction, atan2(y, x) [deg]")
    ax2.set_ylabel("elevation of the approach direction [deg] (equal-area axis)")
    ax2.set(xlim=(-180, 180), ylim=(-1.0, 1.0))
    ax2.set_xticks(np.arange(-180, 181, 60))
    ticks = np.arange(-90, 91, 30)
    ax2.set_yticks(np.sin(np.radians(ticks)), [f"{t}" for t in ticks])
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    centre = [float(ds[d].values[i]) for d, i in zip("xyz", (ix, iy, iz), strict=True)]
    index = float(ds["reachability_index"].values[ix, iy, iz])
    fig.suptitle(f"Approach directions at voxel ({ix}, {iy}, {iz}), centre "
                 f"({centre[0]:.3f}, {centre[1]:.3f}, {centre[2]:.3f}) m: reachability index "
                 f"{index:.3f} ({ds.attrs['orientation_set']})", fontsize=10)  # fmt: skip
    return fig


def plot_cells_found(curves: Mapping[str, tuple[Sequence[float], Sequence[float]]],
                     total: int, *, title: str = "",
                     false_marks: tuple[str, tuple[Sequence[float], Sequence[float]]] | None = None,
                     ) -> Figure:  # fmt: skip
    """Truly reachable cells found against compute time, one curve per method.

    Args:
        curves: method → (seconds, cells found) along its run.
        total: truly reachable cells of the map (the exact map finds all of them).
        title: the figure's title.
        false_marks: ``(label, (seconds, cells))`` of cells a method marks reachable that are
            not (drawn dotted, in the same unit: % of the truly reachable cells).
    """
    fig = Figure(figsize=(7.6, 4.6), layout="constrained")
    ax = fig.subplots()
    styles: tuple[dict[str, Any], ...] = (
        {"color": "C0", "lw": 2.2},
        {"color": "C1", "lw": 1.6, "ls": "--"},
        {"color": "C3", "lw": 1.6, "ls": "-."},
    )
    for (name, (sec, found)), style in zip(curves.items(), styles * 3, strict=False):
        found_arr = np.asarray(found, dtype=np.float64)
        last = 100.0 * found_arr[-1] / total if found_arr.size and total else 0.0
        ax.plot(np.asarray(sec), 100.0 * found_arr / max(total, 1),
                label=f"{name} ({last:.1f} %)", **style)  # fmt: skip
    if false_marks is not None:
        label, (sec, wrong) = false_marks
        wrong_arr = np.asarray(wrong, dtype=np.float64)
        last = 100.0 * wrong_arr[-1] / total if wrong_arr.size and total else 0.0
        ax.plot(np.asarray(sec), 100.0 * wrong_arr / max(total, 1), color="C1", lw=1.0, ls=":",
                label=f"{label} ({last:.1f} %)")  # fmt: skip
    ax.set_xlabel("compute time [s] (one core)")
    ax.set_ylabel("cells [% of the truly reachable cells]")
    ax.set_ylim(bottom=-2)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right", bbox_to_anchor=(1.0, 0.04))
    ax.set_title(title or f"{total:,} truly reachable cells", fontsize=10)
    return fig


def plot_capability(out_dir: str | Path, *, voxel: Sequence[int] | None = None) -> list[Path]:
    """Draw every capability-map figure of ``out_dir`` into ``out_dir/plots``; returns the paths.

    Args:
        out_dir: a directory written by :func:`arm_ik.capability.build_map`.
        voxel: the voxel of the orientation sphere (default: :func:`best_voxel`).
    """
    from arm_ik.capability import load

    out = Path(out_dir)
    ds = load(out)
    plots = out / "plots"
    figures: dict[str, Any] = {
        "capmap_slices": plot_capability_slices(ds),
        "capmap_3d": plot_capability_3d(ds),
        "capmap_histogram": plot_reachability_histogram(ds),
        "capmap_sphere": plot_orientation_sphere(ds, voxel),
    }
    paths: list[Path] = []
    for stem, fig in figures.items():
        paths += save(fig, plots, stem)
    return paths
