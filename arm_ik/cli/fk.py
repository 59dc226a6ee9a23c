"""``arm-ik fk``: the Pinocchio FK of one configuration."""

from __future__ import annotations

import argparse

import numpy as np

from arm_ik.catalog import BUILTIN_MODELS
from arm_ik.model import FRAMES, load_arm

HELP = "print the Pinocchio FK of a configuration"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The command's arguments."""
    p.add_argument("model", help=f"{' | '.join(BUILTIN_MODELS)} | PATH (.toml or .urdf)")
    p.add_argument("--q", type=float, nargs=7, required=True, metavar="Q",
                   help="the 7 joint angles [rad]")  # fmt: skip
    p.add_argument(
        "--root",
        metavar="FRAME",
        help="root frame of the chain in a URDF model (default: the model's world)",
    )
    p.add_argument(
        "--tip",
        metavar="FRAME",
        help="tip frame of the chain in a URDF model (default: its only leaf body)",
    )
    p.add_argument("--frame", choices=FRAMES, default="root",
                   help="express the pose in the chain's root frame or in the model's world "
                   "frame (default: root)")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Print the tip pose."""
    arm = load_arm(args.model, root=args.root, tip=args.tip, frame=args.frame)
    q = np.array(args.q, dtype=np.float64)
    pose = arm.fk(q)
    np.set_printoptions(precision=6, suppress=True)
    print(f"model: {arm.name} ({arm.source})")
    print(f"q [rad]: {q}")
    print(f"Pinocchio FK of '{arm.tip_frame}' in '{arm.world_frame}' (translation in m):")
    print(pose)
    return 0
