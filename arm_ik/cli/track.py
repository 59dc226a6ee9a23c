"""``arm-ik track``: follow a hand path; write the joint table, plots and an animation."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from arm_ik.catalog import BUILTIN_MODELS
from arm_ik.exceptions import ArmIKError
from arm_ik.model import load_arm
from arm_ik.trajectory import OBJECTIVES, TrackResult, demo_path, read_csv, track
from arm_ik.trajectory.objectives import DOWN
from arm_ik.trajectory.paths import CSV_POSITION, CSV_QUATERNION, KINDS, HandPath

HELP = "follow a hand path with a continuous exact joint path; write table, plots, animation"
DESCRIPTION = (
    "Track a hand path (a line, circle or figure-eight in front of the arm, or a CSV file with "
    f"columns {', '.join(CSV_POSITION + CSV_QUATERNION)}) and write track.parquet, track.csv, "
    "joints.png, swivel.png (and .svg) and track.gif to OUT."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The command's arguments."""
    p.add_argument("--model", default="human-left",
                   help=f"{' | '.join(BUILTIN_MODELS)} | PATH (.toml or .urdf) "
                        "(default: human-left)")  # fmt: skip
    p.add_argument("--path", default="circle", metavar="|".join(KINDS) + "|FILE.csv",
                   help="the hand path (default: circle)")  # fmt: skip
    p.add_argument("--frames", type=int, default=120, metavar="N",
                   help="frames of a generated path (default: %(default)s)")  # fmt: skip
    p.add_argument("--objective", default="smooth", choices=OBJECTIVES,
                   help="what to trade against joint motion (default: smooth)")  # fmt: skip
    p.add_argument("--weight", type=float, default=None,
                   help="weight of the objective (default: the library's)")  # fmt: skip
    p.add_argument("--max-joint-step", type=float, default=None, metavar="RAD",
                   help="largest joint step between frames [rad]")  # fmt: skip
    p.add_argument("--q0", type=float, nargs=7, default=None, metavar="Q",
                   help="the configuration the arm starts from, 7 joint angles [rad]; where it "
                        "solves the first frame, the path starts at it exactly")  # fmt: skip
    p.add_argument("--out", default="results/track", help="output directory")
    p.add_argument("--no-animation", action="store_true", help="skip the GIF")
    p.add_argument("--fps", type=int, default=12, help="frames per second of the GIF")


def _path(arm_spec: str, args: argparse.Namespace) -> tuple[HandPath, object]:
    arm = load_arm(arm_spec)
    if args.path in KINDS:
        if args.frames < 2:
            raise ArmIKError(f"--frames must be >= 2, got {args.frames}")
        return demo_path(arm, args.path, args.frames), arm
    return read_csv(args.path), arm


def write_table(result: TrackResult, path: HandPath, out: Path) -> list[Path]:
    """``track.parquet`` and ``track.csv``: one row per frame."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    n = len(result)
    cols: dict[str, object] = {"frame": np.arange(n)}
    for axis, values in zip("xyz", path.positions.T, strict=True):
        cols[axis] = values
    for j in range(7):
        cols[f"q{j + 1}"] = result.q[:, j]
    cols |= {
        "swivel": result.swivel, "branch": result.branch, "status": result.status.astype(str),
        "success": result.success, "position_error": result.position_error,
        "orientation_error": result.orientation_error,
        "joint_step": np.concatenate([[math.nan], result.joint_step]),
    }  # fmt: skip
    table = pa.table(cols)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "track.parquet", out / "track.csv"]
    pq.write_table(table, files[0])
    pacsv.write_csv(table, files[1])
    return files


def run(args: argparse.Namespace) -> int:
    """Track the path, write the table, the figures and the animation; print a summary."""
    if not args.no_animation and args.fps < 1:  # checked before the tracking, not after it
        raise ArmIKError(f"--fps must be >= 1, got {args.fps}")
    path, arm_obj = _path(args.model, args)
    from arm_ik.model import Arm

    assert isinstance(arm_obj, Arm)
    arm = arm_obj
    q0 = None if args.q0 is None else arm.check_q(args.q0, "--q0")[0][0]
    # Load (on a fresh machine, compile) the tracker's numba kernels before the timed call, so
    # that the time per frame printed is the tracking's: a two-frame call touches every one.
    loading = time.perf_counter()
    track(arm, path.poses[:2])
    loading = time.perf_counter() - loading
    result = track(arm, path.poses, q0=q0, objective=args.objective, weight=args.weight,
                   max_joint_step=args.max_joint_step)  # fmt: skip
    out = Path(args.out)
    try:
        files = write_table(result, path, out)
        from arm_ik import plots  # matplotlib only when drawing

        files += plots.save(plots.plot_track_joints(arm, result), out, "joints")[:1]
        files += plots.save(plots.plot_track_swivel(result), out, "swivel")[:1]
        if not args.no_animation:
            vertical = int(np.argmax(np.abs(DOWN))) if arm.name.startswith("human") else 2
            positions = arm.to_root(path.poses)[:, :3, 3]  # drawn in the root frame
            files.append(plots.animate_track(arm, result, positions, out / "track.gif",
                                             fps=args.fps, vertical=vertical))  # fmt: skip
    except OSError as err:
        raise ArmIKError(f"cannot write to {out}: {err.strerror}") from None
    solved = int(result.success.sum())
    per_frame = result.solve_time / len(result) * 1e3
    print(f"{arm.name}, {path.name}, {len(result)} frames, objective {result.objective}: "
          f"{solved} solved, {result.reconfigurations.size} reconfigurations, max joint step "
          f"{result.max_step:.4f} rad, {per_frame:.2f} ms/frame (compiled kernels loaded "
          f"first in {loading:.1f} s)")  # fmt: skip
    print(f"wrote {', '.join(f.name for f in files)} in {out}")
    return 0
