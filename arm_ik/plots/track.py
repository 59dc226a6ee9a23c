"""Figures of a tracked path (:func:`arm_ik.track`).

Joint angles against their limits, the swivel inside its exact feasible band, and an animation
of the arm following the path (a GIF through matplotlib's Pillow writer).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from matplotlib.figure import Figure
from numpy.typing import NDArray

from arm_ik.analytic import N_BRANCHES
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.solve import STATUS_OK
from arm_ik.trajectory import STATUS_RECONFIGURE, TrackResult

ANIMATION_FRAMES = 60
"""Frames of the animation at most (the path's frames are subsampled evenly)."""


MARKED_LINES = 10
"""Reconfigurations drawn as lines at most; more (a threshold below the path's own steps marks
most frames) are drawn as a band, which stays readable."""


def _spans(ax: Any, mask: NDArray[np.bool_], label: str | None, **style: Any) -> None:
    """Shade every run of frames where ``mask`` holds, each frame ±0.5 around its centre."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    for k, (a, z) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        ax.axvspan(a - 0.5, z - 0.5, lw=0, label=label if k == 0 else None, **style)


def _mark_events(ax: Any, result: TrackResult, *, label: bool) -> None:
    """Reconfigurations (orange lines, or a band) and unreachable frames (red band)."""
    jumps = result.reconfigurations
    if jumps.size > MARKED_LINES:
        _spans(ax, result.status == STATUS_RECONFIGURE,
               f"reconfigure ({jumps.size} frames)" if label else None, color="C1",
               alpha=0.2)  # fmt: skip
    for k, t in enumerate(jumps if jumps.size <= MARKED_LINES else []):
        ax.axvline(t, color="C1", lw=1.2, ls="--",
                   label="reconfigure" if label and k == 0 else None)  # fmt: skip
    bad = (result.status != STATUS_OK) & (result.status != STATUS_RECONFIGURE)
    _spans(ax, bad, "unreachable" if label else None, color="C3", alpha=0.15)


def plot_track_joints(arm: Arm, result: TrackResult, *, title: str | None = None) -> Figure:
    """Each joint angle over the frames, between its limits (grey), with events marked."""
    fig = Figure(figsize=(9, 10), layout="constrained")
    axes = fig.subplots(7, 1, sharex=True)
    frames = np.arange(len(result))
    for j, ax in enumerate(axes):
        lo, hi = np.degrees(arm.lower[j]), np.degrees(arm.upper[j])
        span = hi - lo
        ax.axhspan(
            lo - 0.08 * span, lo, color="0.85", lw=0, label="beyond limits" if j == 0 else None
        )
        ax.axhspan(hi, hi + 0.08 * span, color="0.85", lw=0)
        ax.axhline(lo, color="0.4", lw=0.8)
        ax.axhline(hi, color="0.4", lw=0.8)
        ax.plot(frames, np.degrees(result.q[:, j]), color="C0", lw=1.4,
                label="joint angle" if j == 0 else None)  # fmt: skip
        ax.set_ylim(lo - 0.08 * span, hi + 0.08 * span)
        ax.set_ylabel(f"q{j + 1} [deg]\n{arm.joint_names[j]}", fontsize=8)
        ax.grid(alpha=0.3)
        _mark_events(ax, result, label=j == 0)
    axes[-1].set_xlabel("frame")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=4,
               fontsize=8)  # fmt: skip
    fig.suptitle(title or f"{arm.name}: joint angles along the path (limits in grey), "
                 f"max step {np.degrees(result.max_step):.2f}°", fontsize=10)  # fmt: skip
    return fig


def _window(intervals: NDArray[np.float64], start: float) -> list[tuple[float, float]]:
    """Intervals [deg] of ``[−180, 180]`` re-expressed in ``[start, start + 360]``."""
    out = []
    for lo, hi in intervals:
        for shift in (-360.0, 0.0, 360.0):
            a, b = max(lo + shift, start), min(hi + shift, start + 360.0)
            if b > a or (b == a and lo == hi):
                out.append((a, b))
    return out


def plot_track_swivel(result: TrackResult, *, title: str | None = None) -> Figure:
    """The exact feasible swivel set of every frame (green band) and the chosen swivel.

    The swivel axis spans 360° centred on the chosen swivels' circular mean, so a path does
    not appear to jump where it crosses ±180°. The chosen swivel is coloured by branch;
    reconfigurations and unreachable frames are marked.
    """
    fig = Figure(figsize=(9, 4.5), layout="constrained")
    ax = fig.subplots()
    part = result.partition
    chosen = np.degrees(result.swivel)
    ok = np.isfinite(chosen)
    rad = np.radians(chosen[ok])
    centre = np.degrees(np.arctan2(np.sin(rad).mean(), np.cos(rad).mean())) if ok.any() else 0.0
    start = centre - 180.0
    labelled = False
    for t in range(len(result)):
        for lo, hi in _window(np.degrees(part.swivel_set(t).intervals), start):
            ax.bar(t, max(hi - lo, 0.4), bottom=lo, width=1.0, color="C2", alpha=0.35, lw=0,
                   label=None if labelled else "feasible swivel (any branch)")  # fmt: skip
            labelled = True
    shown = start + np.mod(chosen - start, 360.0)
    frames = np.arange(len(result))
    for b in range(N_BRANCHES):
        on = result.branch == b
        if on.any():
            ax.plot(frames[on], shown[on], ".", ms=3.5, color=f"C{b % 10}",
                    label=f"chosen swivel, branch {b}")  # fmt: skip
    _mark_events(ax, result, label=True)
    ax.set_xlim(-0.5, len(result) - 0.5)
    ax.set_ylim(start, start + 360.0)
    ax.set_yticks(np.arange(np.ceil(start / 45.0) * 45.0, start + 360.1, 45.0))
    ax.set_xlabel("frame")
    ax.set_ylabel("swivel angle φ [deg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(title or f"swivel inside its exact feasible set (objective: {result.objective})",
                 fontsize=10)  # fmt: skip
    return fig


def _chain_points(arm: Arm, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Shoulder, elbow, wrist and tip points [m] of configurations q (N, 7): (N, 4, 3).

    The joint origins of joints 1, 4 and 5 and the tip frame (for an S-R-S arm with its joint
    frames on the centres: shoulder, elbow, wrist).
    """
    data = arm.model.createData()
    out = np.empty((q.shape[0], 4, 3))
    for i, qi in enumerate(q):
        pin.forwardKinematics(arm.model, data, qi)
        tip = pin.updateFramePlacement(arm.model, data, arm.tip_frame_id).translation
        out[i] = [data.oMi[1].translation, data.oMi[4].translation, data.oMi[5].translation, tip]
    return out


def animate_track(
    arm: Arm,
    result: TrackResult,
    positions: NDArray[np.float64],
    out: str | Path,
    *,
    fps: int = 12,
    frames: int = ANIMATION_FRAMES,
    vertical: int = 2,
) -> Path:
    """Write a GIF of the arm following the path (matplotlib's ``PillowWriter``).

    Args:
        arm: the arm.
        result: the tracked path.
        positions: the target tip positions [m] in the root frame, shape (T, 3) (the path).
        out: the GIF file to write.
        fps: frames per second.
        frames: frames of the animation at most (the path is subsampled evenly).
        vertical: the root-frame axis drawn upwards (0, 1, 2 for x, y, z; 1 for the human
            arms, whose root frame has y up); the three axes keep their cyclic order.

    Returns:
        The path of the GIF.

    Raises:
        InvalidInputError: ``fps`` not a positive number, or ``frames`` not an integer >= 1.
    """
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not 0 < fps < math.inf:
        raise InvalidInputError("fps", "a positive frame rate [1/s]", repr(fps))
    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
        raise InvalidInputError("frames", "an integer >= 1", repr(frames))
    from matplotlib.animation import PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    idx = np.unique(np.linspace(0, len(result) - 1, min(frames, len(result))).round().astype(int))
    order = [(vertical + 1) % 3, (vertical + 2) % 3, vertical]  # right-handed, vertical last
    pts = _chain_points(arm, result.q[idx])[..., order]
    positions = np.asarray(positions)[:, order]
    fig = Figure(figsize=(6, 6), dpi=90)
    FigureCanvasAgg(fig)
    ax: Any = fig.add_subplot(projection="3d")
    every = np.concatenate([pts.reshape(-1, 3), positions])
    mid, span = every.mean(axis=0), np.ptp(every, axis=0).max() / 2 * 1.1
    ax.plot(*positions.T, color="C3", lw=1, ls="--", label="hand path (target)")
    trace, = ax.plot([], [], [], color="C0", lw=1.5, label="hand reached")  # fmt: skip
    arm_line, = ax.plot([], [], [], "-o", color="k", lw=3, ms=5,
                        label="arm: S, E, W, tip")  # fmt: skip
    text = ax.text2D(0.02, 0.95, "", transform=ax.transAxes, fontsize=9)
    for setter, m in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, strict=True):
        setter(m - span, m + span)
    names = "xyz"
    ax.set_xlabel(f"{names[order[0]]} [m]")
    ax.set_ylabel(f"{names[order[1]]} [m]")
    ax.set_zlabel(f"{names[order[2]]} [m] (up)")
    ax.view_init(elev=20, azim=-60)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"{arm.name}: tracking ({result.objective})", fontsize=10)
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi=90):
        for k, t in enumerate(idx):
            arm_line.set_data_3d(*pts[k].T)
            trace.set_data_3d(*pts[: k + 1, 3].T)
            status = result.status[t]
            text.set_text(f"frame {t}/{len(result) - 1}  swivel {np.degrees(result.swivel[t]):.1f}°"
                          f"  {status}")  # fmt: skip
            writer.grab_frame()
    return path


def plot_step_comparison(
    steps: dict[str, NDArray[np.float64]],
    *,
    reference: NDArray[np.float64] | None = None,
    title: str = "per-step joint jump along one path",
) -> Figure:
    """The L∞ joint step of each frame for several solvers on one path (log scale).

    Args:
        steps: solver name → per-step L∞ joint jumps [rad], shape (T − 1,) each.
        reference: the generating joint path's steps [rad], drawn dashed, shape (T − 1,).
        title: the title.
    """
    fig = Figure(figsize=(9, 4), layout="constrained")
    ax = fig.subplots()
    floor = 1e-6
    if reference is not None:
        ax.plot(np.arange(1, reference.size + 1), np.maximum(reference, floor), "k--", lw=1.2,
                label="generating joint path")  # fmt: skip
    for k, (name, s) in enumerate(steps.items()):
        ax.plot(np.arange(1, s.size + 1), np.maximum(s, floor), color=f"C{k}", lw=1.2,
                label=f"{name} (max {np.max(s):.3g} rad)")  # fmt: skip
    for level in (0.1, 0.5):
        ax.axhline(level, color="0.5", lw=0.8, ls=":")
        ax.text(0.5, level * 1.08, f"{level} rad", fontsize=7, color="0.4")
    ax.set_yscale("log")
    ax.set_xlabel("frame")
    ax.set_ylabel("joint step max_j |Δq_j| [rad]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(title, fontsize=10)
    return fig


def plot_objective_swivels(
    results: dict[str, TrackResult], *, title: str = "swivel chosen by each objective"
) -> Figure:
    """The swivel of several tracks of one path (one per objective) over its feasible band."""
    first = next(iter(results.values()))
    fig = Figure(figsize=(9, 4.5), layout="constrained")
    ax = fig.subplots()
    every = np.concatenate([r.swivel[np.isfinite(r.swivel)] for r in results.values()])
    centre = np.degrees(np.arctan2(np.sin(every).mean(), np.cos(every).mean())) if every.size else 0
    start = centre - 180.0
    labelled = False
    for t in range(len(first)):
        for lo, hi in _window(np.degrees(first.partition.swivel_set(t).intervals), start):
            ax.bar(t, max(hi - lo, 0.4), bottom=lo, width=1.0, color="C2", alpha=0.25, lw=0,
                   label=None if labelled else "feasible swivel (any branch)")  # fmt: skip
            labelled = True
    frames = np.arange(len(first))
    for k, (name, res) in enumerate(results.items()):
        shown = start + np.mod(np.degrees(res.swivel) - start, 360.0)
        ax.plot(frames, shown, "-", color=f"C{(k + 3) % 10}", lw=1.6,
                label=f"{name} (max step {np.degrees(res.max_step):.2f}°)")  # fmt: skip
    ax.set_xlim(-0.5, len(first) - 0.5)
    ax.set_ylim(start, start + 360.0)
    ax.set_yticks(np.arange(np.ceil(start / 45.0) * 45.0, start + 360.1, 45.0))
    ax.set_xlabel("frame")
    ax.set_ylabel("swivel angle φ [deg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(title, fontsize=10)
    return fig
