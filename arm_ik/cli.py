"""The ``arm-ik`` command line: thin wrappers over the library, testable as ``main([...])``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from arm_ik.dh import load_dh
from arm_ik.exceptions import ArmIKError
from arm_ik.model import BUILTIN_MODELS, load_arm
from arm_ik.urdf import urdf_from_dh

_COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {}


def _command(name: str) -> Callable[[Callable[[argparse.Namespace], int]], Callable[..., int]]:
    def decorate(fn: Callable[[argparse.Namespace], int]) -> Callable[..., int]:
        _COMMANDS[name] = fn
        return fn

    return decorate


@_command("urdf")
def _urdf(args: argparse.Namespace) -> int:
    table = load_dh(args.table)
    text = urdf_from_dh(table)
    if args.output is None:
        sys.stdout.write(text)
        return 0
    out = Path(args.output)
    if args.check:
        if not out.is_file() or out.read_text() != text:
            print(f"arm-ik: {out} is stale; regenerate it with `arm-ik urdf {args.table} -o "
                  f"{out}`", file=sys.stderr)  # fmt: skip
            return 1
        print(f"{out} is up to date")
        return 0
    try:
        out.write_text(text)
    except OSError as err:
        raise ArmIKError(f"cannot write {out}: {err.strerror}") from None
    print(f"wrote {out} ({table.n} revolute joints, {table.convention.value} DH)")
    return 0


@_command("fk")
def _fk(args: argparse.Namespace) -> int:
    arm = load_arm(args.model)
    q = np.array(args.q, dtype=np.float64)
    pose = arm.fk(q)
    np.set_printoptions(precision=6, suppress=True)
    print(f"model: {arm.name} ({arm.source})")
    print(f"q [rad]: {q}")
    print(f"Pinocchio FK of '{arm.tip_frame}' in '{arm.root_frame}' (translation in m):")
    print(pose)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``arm-ik``."""
    parser = argparse.ArgumentParser(
        prog="arm-ik",
        description="Inverse kinematics of the 7-DOF human arm, checked by Pinocchio.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("urdf", help="generate the URDF of a DH table file")
    p.add_argument("table", help="DH table file (.toml), e.g. models/paper_arm.toml")
    p.add_argument("-o", "--output", help="output .urdf path (default: standard output)")
    p.add_argument("--check", action="store_true",
                   help="fail if OUTPUT differs from what would be generated")  # fmt: skip

    p = sub.add_parser("fk", help="print the Pinocchio FK of a configuration")
    p.add_argument("model", help=f"{' | '.join(BUILTIN_MODELS)} | PATH (.toml or .urdf)")
    p.add_argument("--q", type=float, nargs=7, required=True, metavar="Q",
                   help="the 7 joint angles [rad]")  # fmt: skip
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``arm-ik``; returns the exit code (errors print one line, no traceback)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return _COMMANDS[args.command](args)
    except ArmIKError as err:
        print(f"arm-ik: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("arm-ik: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
