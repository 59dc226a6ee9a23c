"""``arm-ik urdf``: the URDF of a DH table file, printed, written, or checked against a file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from arm_ik.dh_file import load_dh
from arm_ik.exceptions import ArmIKError
from arm_ik.urdf import urdf_from_dh

HELP = "generate the URDF of a DH table file"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The command's arguments."""
    p.add_argument("table", help="DH table file (.toml), e.g. models/paper_arm.toml")
    p.add_argument("-o", "--output", help="output .urdf path (default: standard output)")
    p.add_argument(
        "--check",
        action="store_true",
        help="fail (exit 1) if OUTPUT differs from what would be generated; needs -o",
    )


def run(args: argparse.Namespace) -> int:
    """Print, write or check the URDF."""
    if args.check and args.output is None:
        raise ArmIKError("--check compares with a file: name it with -o OUTPUT "
                         f"(e.g. arm-ik urdf {args.table} -o arm.urdf --check)")  # fmt: skip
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
