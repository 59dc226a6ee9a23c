"""The ``arm-ik`` command line: thin wrappers over the library, testable as ``main([...])``.

One module per command, listed in :data:`COMMANDS`; each has ``HELP``, ``add_arguments(parser)``
and ``run(args) -> exit code``. Errors print one line and exit 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from types import ModuleType

from arm_ik.cli import capmap, fk, sweep, track, urdf
from arm_ik.exceptions import ArmIKError

COMMANDS: dict[str, ModuleType] = {
    "urdf": urdf, "fk": fk, "sweep": sweep, "track": track, "capmap": capmap,
}  # fmt: skip
"""Command name → module."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``arm-ik``."""
    parser = argparse.ArgumentParser(
        prog="arm-ik",
        description="Inverse kinematics of the 7-DOF human arm, checked by Pinocchio.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for name, module in COMMANDS.items():
        p = sub.add_parser(name, help=module.HELP,
                           description=getattr(module, "DESCRIPTION", module.HELP))  # fmt: skip
        module.add_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``arm-ik``; returns the exit code (errors print one line, no traceback)."""
    args = build_parser().parse_args(argv)
    try:
        return int(COMMANDS[args.command].run(args))
    except ArmIKError as err:
        print(f"arm-ik: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("arm-ik: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
