"""The ``arm-ik`` command line: thin wrappers over the library, testable as ``main([...])``."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from arm_ik import sweep
from arm_ik.dh_file import load_dh
from arm_ik.exceptions import ArmIKError, InvalidInputError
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


def _solver_options(items: Sequence[str]) -> dict[str, dict[str, object]]:
    """Parse ``SOLVER.KEY=VALUE`` items; values are JSON when they parse, else strings."""
    options: dict[str, dict[str, object]] = {}
    for item in items:
        head, sep, raw = item.partition("=")
        solver, dot, key = head.partition(".")
        if not (sep and dot and solver and key):
            raise InvalidInputError("--option", "SOLVER.KEY=VALUE, e.g. dls.workers=2", repr(item))
        try:
            value: object = json.loads(raw)
        except ValueError:
            value = float(raw) if raw.lower() in ("inf", "-inf") else raw
        options.setdefault(solver, {})[key] = value
    return options


@_command("sweep")
def _sweep(args: argparse.Namespace) -> int:
    from arm_ik import plots  # matplotlib is slow to import: only when sweeping

    config = sweep.SweepConfig(
        model=args.model,
        solvers=tuple(s.strip() for s in args.solvers.split(",") if s.strip()),
        targets=tuple(t.strip() for t in args.targets.split(",") if t.strip()),
        samples=args.samples, seed=args.seed, n_orientations=args.orientations,
        chunk_size=args.chunk_size, solver_options=_solver_options(args.option),
    )  # fmt: skip
    arm = load_arm(args.model)
    out = Path(args.out)

    def progress(n: int) -> tqdm[int]:
        return tqdm(range(n), desc=f"sweep {arm.name}", unit="chunk",
                    disable=True if args.no_progress else None)  # fmt: skip

    try:
        sweep.run_sweep(arm, config, out, progress=progress)
    except KeyboardInterrupt:
        print(f"arm-ik: interrupted; finished chunks are kept in {out / 'parts'}; "
              "rerun the same command to resume", file=sys.stderr)  # fmt: skip
        return 130
    print((out / "summary.md").read_text(), end="")
    if not args.no_plots:
        try:
            paths = plots.plot_sweep(out, arm)
        except OSError as err:
            raise ArmIKError(f"cannot write plots to {out / 'plots'}: {err.strerror}") from None
        print(f"plots: {', '.join(p.name for p in paths if p.suffix == '.png')} in {out / 'plots'}")
    print(f"results: {out / 'results.parquet'} ({out / 'meta.json'}, {out / 'summary.json'})")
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
    _add_sweep_parser(sub)
    return parser


def _add_sweep_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("sweep", help="run solvers over workspace targets; write tables and plots",
                       description="Run IK solvers over target sets, write results.parquet, "
                       "meta.json, summary.json/.md and plots/ to OUT. Interrupted sweeps "
                       "resume when rerun with the same arguments.")  # fmt: skip
    p.add_argument(
        "--model",
        default="paper",
        help=f"{' | '.join(BUILTIN_MODELS)} | PATH (.toml or .urdf) (default: paper)",
    )
    p.add_argument(
        "--solvers",
        default=",".join(sweep.DEFAULT_SOLVERS),
        help="comma-separated registered solvers (default: %(default)s)",
    )
    p.add_argument(
        "--targets",
        default="joint,grid",
        help="comma-separated target sets: joint (FK of random q within limits), "
        "grid (Cartesian grid around the shoulder × orientations) (default: "
        "%(default)s)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=sweep.DEFAULT_SAMPLES,
        metavar="N",
        help="targets per target set; a grid takes the largest full grid <= N "
        "(default: %(default)s)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the joint targets (default: 0)")
    p.add_argument(
        "--orientations",
        type=int,
        default=sweep.DEFAULT_ORIENTATIONS,
        metavar="K",
        help="orientations per grid position (default: %(default)s)",
    )
    p.add_argument(
        "--chunk-size",
        type=int,
        default=sweep.DEFAULT_CHUNK_SIZE,
        metavar="M",
        help="targets per written chunk (default: %(default)s)",
    )
    p.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="SOLVER.KEY=VALUE",
        help="solver keyword option, e.g. dls.workers=2 (repeatable)",
    )
    p.add_argument("--out", default="results", help="output directory (default: results)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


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
