"""Figures of sweep results and of the arm; the only module of arm-ik that imports matplotlib.

Figures are built on :class:`matplotlib.figure.Figure` directly, never through ``pyplot``, so
no GUI backend is ever selected: saving uses the Agg (PNG) and SVG canvases whether or not a
display exists. Every ``plot_*`` function returns a figure; :func:`save` writes it as PNG
and SVG, and :func:`plot_sweep` draws everything a sweep directory supports.

Slices of the workspace are named for a root frame with x forward, y left and z up (as in
example-robot-data's human): sagittal is the x–z plane, frontal y–z, transverse x–y, each
through the shoulder centre.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pyarrow as pa
import pyarrow.parquet as pq
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from arm_ik import analytic
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.reach import ReachTask
from arm_ik.solve import SOLVERS, STATUS_OK
from arm_ik.targets import shoulder_centre

ERROR_FLOOR = 1e-16
"""Errors below this [m or rad] are drawn at it on log axes (a CDF cannot show 0)."""
DISTANCE_BINS = 12
"""Bins of distance from the shoulder in the success/error-vs-distance plot."""
GROUND_TRUTH = "analytic"
"""The exact solver, whose successes are the reachability ground truth."""
ARM_3D_DISTANCE = 0.6
"""The 3D arm figure shows the solved joint target nearest this fraction of the largest distance."""
SLICES = {"sagittal": (0, 2, 1), "frontal": (1, 2, 0), "transverse": (0, 1, 2)}
"""Plane name → (horizontal axis, vertical axis, axis held at the shoulder), 0/1/2 = x/y/z."""
_AXIS = "xyz"
_STYLE = {"joint": "-", "grid": "--"}
STATUS_POINTS = 5_000
"""Targets drawn by :func:`plot_paper_statuses` (the first ones): enough to see the regions."""
_STATUS_COLOURS = ("tab:blue", "tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:gray")


def save(fig: Figure, out_dir: str | Path, stem: str) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.svg`` in ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}.png", out / f"{stem}.svg"]
    for path in paths:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return paths


def _columns(table: pa.Table, *names: str) -> dict[str, NDArray[Any]]:
    return {n: table.column(n).to_numpy(zero_copy_only=False) for n in names}


def _solvers(cols: dict[str, NDArray[Any]]) -> list[str]:
    return list(dict.fromkeys(cols["solver"].tolist()))


def plot_error_cdfs(table: pa.Table, *, tolerances: tuple[float, float] = (1e-5, 1e-5)) -> Figure:
    """Empirical CDFs of position and orientation error per solver and target set (log x).

    The CDF is over all targets: those without a ``q`` (infinite error) never enter it, so a
    curve ends below 1 by the fraction of such failures (given in the legend).
    """
    cols = _columns(table, "solver", "target_set", "position_error", "orientation_error")
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, err, unit, tol in zip(
        axes, ("position_error", "orientation_error"), ("m", "rad"), tolerances, strict=True
    ):
        for ci, name in enumerate(_solvers(cols)):
            for kind in dict.fromkeys(cols["target_set"].tolist()):
                mask = (cols["solver"] == name) & (cols["target_set"] == kind)
                values = cols[err][mask].astype(np.float64)
                if values.size == 0:
                    continue
                finite = np.sort(np.maximum(values[np.isfinite(values)], ERROR_FLOOR))
                frac = np.arange(1, finite.size + 1) / values.size
                missing = 100.0 * (1.0 - finite.size / values.size)
                ax.step(
                    np.r_[ERROR_FLOOR, finite],
                    np.r_[0.0, frac],
                    where="post",
                    color=f"C{ci}",
                    ls=_STYLE.get(kind, ":"),
                    label=f"{name}, {kind} ({missing:.0f} % no q)",
                )
        ax.axvline(tol, color="grey", lw=0.8, ls=":", label=f"tolerance {tol:g} {unit}")
        ax.set_xscale("log")
        ax.set_ylim(0, 1.02)
        ax.set_xlabel(
            f"{err.replace('_', ' ')} [{unit}] (Pinocchio FK; 0 drawn at {ERROR_FLOOR:g})"
        )
        ax.set_ylabel("fraction of targets ≤ error")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8)
    fig.suptitle("IK error CDFs (curves end below 1 where targets got no configuration)")
    return fig


def reachability_fractions(table: pa.Table, solver: str, plane: str) -> NDArray[np.float64]:
    """Fraction of orientations ``solver`` solved per grid cell of a plane through the shoulder.

    Returns:
        Shape (side, side), indexed ``[vertical, horizontal]`` (NaN where no target).
    """
    cols = _columns(table, "solver", "target_set", "success", "grid_i", "grid_j", "grid_k")
    h, v, held = SLICES[plane]
    cells = np.stack([cols["grid_i"], cols["grid_j"], cols["grid_k"]], axis=1)
    mask = (cols["solver"] == solver) & (cols["target_set"] == "grid") & (cells[:, held] == 0)
    half = int(np.abs(cells[cols["target_set"] == "grid"]).max())
    hits = np.zeros((2 * half + 1, 2 * half + 1))
    count = np.zeros_like(hits)
    rows, cols_ = cells[mask, v] + half, cells[mask, h] + half
    np.add.at(hits, (rows, cols_), cols["success"][mask].astype(np.float64))
    np.add.at(count, (rows, cols_), 1.0)
    with np.errstate(invalid="ignore"):
        return np.where(count > 0, hits / np.maximum(count, 1.0), np.nan)


def plot_reachability(table: pa.Table, spacing: float) -> Figure:
    """Slices through the shoulder of the fraction of orientations reached per grid cell.

    Columns: the exact solver (ground truth) first, then the others; rows: the three planes.
    """
    solvers = _solvers(_columns(table, "solver"))
    order = sorted(solvers, key=lambda s: s != GROUND_TRUTH)
    fig = Figure(figsize=(3.3 * len(order) + 1, 9.5), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(SLICES), len(order), squeeze=False))
    image = None
    for r, plane in enumerate(SLICES):
        h, v, held = SLICES[plane]
        for c, name in enumerate(order):
            frac = reachability_fractions(table, name, plane)
            half = (frac.shape[0] // 2 + 0.5) * spacing
            ax = axes[r, c]
            image = ax.imshow(
                frac,
                origin="lower",
                extent=(-half, half, -half, half),
                vmin=0.0,
                vmax=1.0,
                cmap="viridis",
            )
            ax.plot(0, 0, "r+", ms=8, label="shoulder")
            solved = np.nanmean(frac) if np.isfinite(frac).any() else np.nan
            ax.text(0.03, 0.03, f"{100 * solved:.1f} % solved", transform=ax.transAxes,
                    color="w", fontsize=8)  # fmt: skip
            title = f"{name} (ground truth)" if name == GROUND_TRUTH else name
            ax.set_title(f"{title}\n{plane} ({_AXIS[h]}–{_AXIS[v]}, {_AXIS[held]} = 0)", fontsize=9)
            ax.set_xlabel(f"{_AXIS[h]} − shoulder [m]")
            ax.set_ylabel(f"{_AXIS[v]} − shoulder [m]")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.6, label="fraction of orientations solved")
    return fig


def plot_vs_distance(table: pa.Table) -> Figure:
    """Success rate and median position error against distance from the shoulder."""
    cols = _columns(table, "solver", "target_set", "success", "position_error", "distance")
    edges = np.linspace(0.0, float(cols["distance"].max()) * 1.0001, DISTANCE_BINS + 1)
    mids = 0.5 * (edges[1:] + edges[:-1])
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax_s, ax_e = fig.subplots(1, 2)
    for ci, name in enumerate(_solvers(cols)):
        for kind in dict.fromkeys(cols["target_set"].tolist()):
            mask = (cols["solver"] == name) & (cols["target_set"] == kind)
            which = np.digitize(cols["distance"][mask], edges) - 1
            rate = np.full(DISTANCE_BINS, np.nan)
            median = np.full(DISTANCE_BINS, np.nan)
            for b in range(DISTANCE_BINS):
                in_bin = which == b
                if in_bin.any():
                    rate[b] = cols["success"][mask][in_bin].mean()
                    median[b] = np.median(cols["position_error"][mask][in_bin])
            style = {"color": f"C{ci}", "ls": _STYLE.get(kind, ":"), "ms": 6 - ci % 3,
                     "marker": "osD^v"[ci % 5], "mfc": "none",
                     "lw": 2.4 - 0.6 * (ci % 3)}  # fmt: skip
            ax_s.plot(mids, 100.0 * rate, label=f"{name}, {kind}", **style)
            shown = np.where(np.isfinite(median), np.maximum(median, ERROR_FLOOR), np.nan)
            ax_e.plot(mids, shown, label=f"{name}, {kind}", **style)
    ax_s.set_ylabel("success rate [%]")
    ax_s.set_ylim(-2, 102)
    ax_e.set_yscale("log")
    ax_e.set_ylabel("median position error [m] (gaps: median is ∞)")
    for ax in (ax_s, ax_e):
        ax.set_xlabel("target distance from the shoulder [m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return fig


def plot_times(table: pa.Table) -> Figure:
    """Distribution of solve time per target for each solver (log-spaced histogram)."""
    cols = _columns(table, "solver", "solve_time")
    times = cols["solve_time"].astype(np.float64) * 1e3
    positive = times[times > 0]
    low = float(positive.min()) if positive.size else 1e-3
    bins = np.geomspace(low, max(float(times.max()), low * 10), 60)
    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = fig.subplots()
    for ci, name in enumerate(_solvers(cols)):
        t = np.maximum(times[cols["solver"] == name], low)
        ax.hist(
            t,
            bins=bins.tolist(),
            histtype="step",
            lw=1.5,
            color=f"C{ci}",
            label=f"{name} (median {np.median(t):.3g} ms, n = {t.size})",
        )
    ax.set_xscale("log")
    ax.set_xlabel("solve time per target [ms]")
    ax.set_ylabel("number of targets")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _joint_points(arm: Arm, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Joint origins 1..7 and the tip [m] at configuration ``q``, shape (8, 3)."""
    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, q)
    tip = pin.updateFramePlacement(arm.model, data, arm.tip_frame_id).translation
    return np.array([data.oMi[j].translation for j in range(1, 8)] + [tip])


def _elbows(arm: Arm, target: NDArray[np.float64], psi: NDArray[np.float64]) -> NDArray[Any]:
    """Elbow positions [m] of the exact solutions at swivel angles ``psi`` (NaN if none)."""
    sols = analytic.all_solutions(arm, np.repeat(target[None], psi.size, axis=0), psi)
    q, valid = np.asarray(sols.q), np.asarray(sols.valid)
    out = np.full((psi.size, 3), np.nan)
    for i in np.flatnonzero(valid.any(axis=1)):
        out[i] = _joint_points(arm, q[i, int(np.argmax(valid[i]))])[3]
    return out


def plot_arm_3d(arm: Arm, target: NDArray[np.float64], q: NDArray[np.float64]) -> Figure:
    """The arm at ``q`` reaching ``target``, its swivel circle and the feasible swivel arcs.

    The circle is the elbow's path when it turns about the shoulder–wrist line; the arcs are
    the elbow positions of the exact solutions over the feasible swivel intervals
    (:func:`arm_ik.analytic.feasible_swivel`).
    """
    pts = _joint_points(arm, q)
    shoulder, elbow, wrist = pts[0], pts[3], pts[5]
    axis = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
    centre = shoulder + axis * np.dot(elbow - shoulder, axis)
    radial = elbow - centre
    t = np.linspace(0.0, 2.0 * np.pi, 181)
    circle = centre + np.outer(np.cos(t), radial) + np.outer(np.sin(t), np.cross(axis, radial))
    fig = Figure(figsize=(7, 6.5), layout="constrained")
    ax: Any = fig.add_subplot(projection="3d")
    ax.plot(*pts.T, "-o", color="k", lw=2.5, ms=4, label="arm (joint origins)")
    ax.plot(*circle.T, color="grey", lw=1, ls="--", label="swivel circle")
    intervals = np.asarray(analytic.feasible_swivel(arm, target).intervals).reshape(-1, 2)
    for k, (lo, hi) in enumerate(intervals):
        arc = _elbows(arm, target, np.linspace(lo, hi, 60))
        ax.plot(*arc.T, color="C2", lw=4, alpha=0.8, label="feasible swivel" if k == 0 else None)
    ax.scatter(*target[:3, 3], color="C3", s=40, label="target")
    ax.plot(*np.stack([shoulder, wrist]).T, color="C0", lw=0.8, ls=":", label="shoulder–wrist")
    for point, name in ((shoulder, "S"), (elbow, "E"), (wrist, "W")):
        ax.text(*point, f"  {name}", fontsize=10)
    span = np.ptp(np.vstack([pts, circle]), axis=0).max() / 2
    mid = np.vstack([pts, circle]).mean(axis=0)
    for setter, m in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, strict=True):
        setter(m - span, m + span)
    # Look at 45° between the shoulder–wrist line and the arm plane's normal, so that both
    # the circle and the bent arm show.
    normal = np.cross(axis, radial / np.linalg.norm(radial))
    view = (axis + normal) / np.linalg.norm(axis + normal)
    ax.view_init(elev=np.degrees(np.arcsin(view[2])), azim=np.degrees(np.arctan2(view[1], view[0])))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{arm.name}: exact solution, swivel circle and feasible arcs")
    ax.legend(fontsize=8, loc="upper left")
    return fig


def plot_feasible_swivel(arm: Arm, targets: NDArray[np.float64]) -> Figure:
    """Feasible swivel-angle intervals of a few targets (one bar row per target)."""
    poses = np.asarray(targets, dtype=np.float64).reshape(-1, 4, 4)
    shoulder = shoulder_centre(arm)
    fig = Figure(figsize=(8, 0.45 * len(poses) + 1.6), layout="constrained")
    ax = fig.subplots()
    labels = []
    for i, pose in enumerate(poses):
        intervals = np.degrees(np.asarray(analytic.feasible_swivel(arm, pose).intervals))
        intervals = intervals.reshape(-1, 2)
        ax.broken_barh(
            [(lo, hi - lo) for lo, hi in intervals],
            (i - 0.35, 0.7),
            color="C2",
            label="feasible" if i == 0 else None,
        )
        total = float(np.sum(intervals[:, 1] - intervals[:, 0]))
        labels.append(f"target {i}: {np.linalg.norm(pose[:3, 3] - shoulder):.2f} m, {total:.0f}°")
    ax.set_yticks(range(len(poses)), labels, fontsize=8)
    ax.set_xlim(-180, 180)
    ax.set_xticks(range(-180, 181, 45))
    ax.set_xlabel("swivel angle ψ [deg]")
    ax.set_ylabel("target (distance from shoulder, feasible total)")
    ax.set_title(f"{arm.name}: feasible swivel intervals (exact solver)")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return fig


def plot_sweep(out_dir: str | Path, arm: Arm | None = None, *, n_swivel: int = 8) -> list[Path]:
    """Draw every figure a sweep directory supports into ``out_dir/plots``; returns the paths.

    Args:
        out_dir: a directory written by :func:`arm_ik.sweep.run_sweep`.
        arm: the sweep's arm; needed (with the analytic solver) for the 3D and swivel figures.
        n_swivel: targets shown in the feasible-swivel figure.
    """
    out = Path(out_dir)
    table = pq.read_table(out / "results.parquet")
    targets = pq.read_table(out / "targets.parquet")
    config = json.loads((out / "meta.json").read_text())["config"]
    plots = out / "plots"
    tol = (config["position_tolerance"], config["orientation_tolerance"])
    paths = save(plot_error_cdfs(table, tolerances=tol), plots, "error_cdfs")
    paths += save(plot_vs_distance(table), plots, "success_vs_distance")
    paths += save(plot_times(table), plots, "time_per_target")
    kinds = _columns(targets, "target_set", "grid_spacing")
    if "grid" in kinds["target_set"]:
        spacing = float(kinds["grid_spacing"][kinds["target_set"] == "grid"][0])
        paths += save(plot_reachability(table, spacing), plots, "reachability")
    if arm is None or GROUND_TRUTH not in SOLVERS or not hasattr(analytic, "feasible_swivel"):
        return paths
    poses = _target_poses(targets, "joint" if "joint" in kinds["target_set"] else "grid")
    paths += save(plot_feasible_swivel(arm, poses[:n_swivel]), plots, "feasible_swivel")
    cols = _columns(
        table,
        "solver",
        "target_set",
        "target_index",
        "success",
        "distance",
        *(f"q_{i}" for i in range(7)),
    )
    solved = np.flatnonzero(
        (cols["solver"] == GROUND_TRUTH) & cols["success"] & (cols["target_set"] == "joint")
    )
    if solved.size:
        # A target at 60 % of the largest distance: the elbow is visibly bent.
        dist = cols["distance"][solved]
        row = solved[int(np.argmin(np.abs(dist - ARM_3D_DISTANCE * dist.max())))]
        q = np.array([cols[f"q_{i}"][row] for i in range(7)], dtype=np.float64)
        pose = poses[int(cols["target_index"][row])]
        paths += save(plot_arm_3d(arm, pose, q), plots, "arm_3d")
    return paths


def _target_poses(targets: pa.Table, kind: str) -> NDArray[np.float64]:
    cols = _columns(targets, "target_set", "x", "y", "z", "quat_x", "quat_y", "quat_z", "quat_w")
    mask = cols["target_set"] == kind
    poses = np.tile(np.eye(4), (int(mask.sum()), 1, 1))
    for i, k in enumerate(np.flatnonzero(mask)):
        quat = pin.Quaternion(*(float(cols[f"quat_{c}"][k]) for c in "wxyz"))
        poses[i, :3, :3] = quat.normalized().toRotationMatrix()
        poses[i, :3, 3] = [cols[c][k] for c in "xyz"]
    return poses


def _swivel_window(intervals: NDArray[np.float64], start: float) -> list[tuple[float, float]]:
    """Intervals [rad] of ``[−π, π]`` re-expressed in the window ``[start, start + 2π]``."""
    pieces: list[tuple[float, float]] = []
    for lo, hi in np.asarray(intervals, dtype=np.float64).reshape(-1, 2):
        for shift in (-2 * np.pi, 0.0, 2 * np.pi):
            a, b = max(lo + shift, start), min(hi + shift, start + 2 * np.pi)
            if b > a:
                pieces.append((float(a), float(b)))
    return pieces


def plot_reach_swivel(
    tasks: ReachTask | Sequence[ReachTask],
    *,
    titles: Sequence[str] | None = None,
    swivel_from: float = -np.pi,
) -> Figure:
    """Feasible swivel intervals along reach tasks (:func:`arm_ik.reach.reach_task`).

    One pair of panels per task: the swivel intervals against the position along the path
    (green: within all joint limits; grey: without the limits of the task's relaxed joints;
    dots: the analytic solver's choice; red marks: points with no feasible swivel), and the
    total feasible length of both sets.

    Args:
        tasks: one task or several (drawn one under the other).
        titles: one title per task (default: the arm's name).
        swivel_from: lower edge [rad] of the drawn swivel window ``[swivel_from, +2π]``.
    """
    items = [tasks] if isinstance(tasks, ReachTask) else list(tasks)
    names = list(titles) if titles is not None else [t.arm_name for t in items]
    fig = Figure(figsize=(9, 4.6 * len(items)), layout="constrained")
    grid = fig.add_gridspec(2 * len(items), 1, height_ratios=[3.0, 1.0] * len(items))
    lo_deg = np.degrees(swivel_from)
    for k, (task, title) in enumerate(zip(items, names, strict=True)):
        ax = fig.add_subplot(grid[2 * k])
        ax_len = fig.add_subplot(grid[2 * k + 1], sharex=ax)
        s = task.arc_length
        width = float(np.min(np.diff(s))) if len(s) > 1 else 0.01
        relaxed = ", ".join(str(j + 1) for j in task.relaxed_joints)
        layers = (
            (task.relaxed_sets, "0.82", f"without limits of joints {relaxed}"),
            (task.swivel_sets, "C2", "within all joint limits"),
        )
        for sets, colour, label in layers:
            for i, swivel_set in enumerate(sets):
                bars = [(np.degrees(a), np.degrees(b - a))
                        for a, b in _swivel_window(swivel_set.intervals, swivel_from)]  # fmt: skip
                for y0, dy in bars:
                    ax.broken_barh([(s[i] - width / 2, width)], (y0, dy), color=colour, lw=0,
                                   label=label if label else None)  # fmt: skip
                    label = ""
        shown = np.degrees(swivel_from + np.mod(task.solved_swivel - swivel_from, 2 * np.pi))
        ax.plot(s, shown, ".", color="k", ms=3, label="analytic solver's choice")
        empty, closed = task.empty, task.closed_by_relaxed
        if empty.any():
            ax.plot(s[closed], np.full(int(closed.sum()), lo_deg + 8), "|", color="C3", ms=9,
                    mew=1.5, label=f"empty: closed by the limits of joints {relaxed}")  # fmt: skip
            other = empty & ~closed
            if other.any():
                ax.plot(s[other], np.full(int(other.sum()), lo_deg + 8), "x", color="k", ms=5,
                        label="empty: closed by the other limits or out of reach")  # fmt: skip
        ax.set_ylim(lo_deg, lo_deg + 360)
        ax.set_yticks(np.arange(lo_deg, lo_deg + 361, 45))
        ax.set_ylabel("swivel angle φ [deg]")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        ax_len.plot(s, np.degrees(task.relaxed_total_length), color="0.5",
                    label=f"without limits of joints {relaxed}")  # fmt: skip
        ax_len.plot(s, np.degrees(task.total_length), color="C2", label="within all limits")
        ax_len.set_ylim(0, 370)
        ax_len.set_yticks([0, 90, 180, 270, 360])
        ax_len.set_ylabel("feasible total [deg]")
        ax_len.set_xlabel("position along the path from its start [m]")
        ax_len.grid(alpha=0.3)
        ax.tick_params(labelbottom=False)
        ax.set_xlim(s[0] - width, s[-1] + width)
    # One legend for all panels; the small panels' lines share the colours of the shading.
    entries: dict[str, Any] = {}
    for a in fig.axes[::2]:
        for handle, label in zip(*a.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
    fig.legend(list(entries.values()), list(entries), loc="outside lower center", ncol=2,
               fontsize=8)  # fmt: skip
    return fig


def plot_paper_statuses(
    targets_xyz: ArrayLike,
    status: ArrayLike,
    *,
    ratio: float,
    max_points: int = STATUS_POINTS,
    title: str = "Judged status per target",
) -> Figure:
    r"""Judged status of each target in the root frame's x–z plane, with the line |z / x| = ratio.

    Made for the printed algorithm (``method="paper"``) on the paper arm: its q3 is undefined
    exactly where :math:`|t_{gz} / t_{gx}| > a_4 / a_3` (erratum E6), so ``ratio = a4 / a3``
    draws the border of that region. Statuses are drawn most frequent first; ``"ok"`` (solved)
    is green. The title counts the solved targets over all of them, not only those drawn.

    Args:
        targets_xyz: target positions [m] in the root frame, shape (N, 3).
        status: the judged status of each target (``IKResult.status``), shape (N,).
        ratio: slope of the dashed border lines :math:`z = \pm \mathrm{ratio} \cdot x` (> 0).
        max_points: draw the first this many targets (> 0).
        title: first line of the title; the second gives the solved count.

    Raises:
        InvalidInputError: on a wrong shape, non-finite positions or a bad ratio/max_points.
    """
    xyz = np.asarray(targets_xyz, dtype=np.float64)
    labels = np.asarray(status).astype(str)
    if xyz.ndim != 2 or xyz.shape[1] != 3 or not np.isfinite(xyz).all():
        raise InvalidInputError("targets_xyz", "finite positions of shape (N, 3)", f"{xyz.shape}")
    if labels.shape != (len(xyz),):
        raise InvalidInputError("status", f"shape ({len(xyz)},)", f"{labels.shape}")
    if not (math.isfinite(ratio) and ratio > 0):
        raise InvalidInputError("ratio", "a finite number > 0", f"{ratio!r}")
    if max_points <= 0:
        raise InvalidInputError("max_points", "an integer > 0", f"{max_points!r}")
    shown_xyz, shown = xyz[:max_points], labels[:max_points]
    fig = Figure(figsize=(7.5, 5), layout="constrained")
    ax = fig.subplots()
    names, counts = np.unique(shown, return_counts=True)
    others = iter(_STATUS_COLOURS)
    for name in names[np.argsort(-counts, kind="stable")]:
        mask = shown == name
        colour = "tab:green" if name == STATUS_OK else next(others, "k")
        ax.scatter(shown_xyz[mask, 0], shown_xyz[mask, 2], s=4, c=colour,
                   label=f"{name} ({int(mask.sum()):,})")  # fmt: skip
    lim = 1.02 * float(np.abs(shown_xyz[:, [0, 2]]).max(initial=0.0)) or 1.0
    x = np.array([-lim, lim])
    for sign in (1, -1):
        ax.plot(x, sign * ratio * x, "k--", lw=1,
                label=f"|t_gz / t_gx| = {ratio:g}" if sign > 0 else None)  # fmt: skip
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", xlabel="target $t_{gx}$ [m]",
           ylabel="target $t_{gz}$ [m]")  # fmt: skip
    solved = int(np.count_nonzero(labels == STATUS_OK))
    ax.set_title(f"{title}: {solved:,} of {len(labels):,} solved\n(first {len(shown):,} drawn)",
                 fontsize=10)  # fmt: skip
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), fontsize=8, markerscale=3,
              title="status (targets drawn)", title_fontsize=8)  # fmt: skip
    return fig
