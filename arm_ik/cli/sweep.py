"""``arm-ik sweep``: every solver over workspace targets; tables, a summary and plots."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

from arm_ik.catalog import BUILTIN_MODELS
from arm_ik.cli._common import add_cluster_arguments, cluster_from_args, sigterm_interrupts
from arm_ik.exceptions import ArmIKError, InvalidInputError
from arm_ik.sweep import config as sweep_config
from arm_ik.sweep.run import run_sweep

HELP = "run solvers over workspace targets; write tables and plots"
DESCRIPTION = (
    "Run IK solvers over target sets, write results.parquet, meta.json, summary.json/.md and "
    "plots/ to OUT. Each part is a task run on Dask: a local cluster of one worker per core by "
    "default, this process with --workers 1, or an existing cluster with --scheduler. "
    "Interrupted sweeps resume when rerun with the same arguments; every part on disk is "
    "verified first (docs/sweeps.md, docs/scaling.md)."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The command's arguments."""
    p.add_argument(
        "--model",
        default="paper",
        help=f"{' | '.join(BUILTIN_MODELS)} | PATH (.toml or .urdf) (default: paper)",
    )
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
    p.add_argument(
        "--solvers",
        default=",".join(sweep_config.DEFAULT_SOLVERS),
        help="comma-separated registered solvers, each once (default: %(default)s)",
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
        default=sweep_config.DEFAULT_SAMPLES,
        metavar="N",
        help="at most N targets per target set: joint has N, grid the largest full grid of "
        "<= N targets (at least 19 x orientations) (default: %(default)s)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the joint targets (default: 0)")
    p.add_argument(
        "--orientations",
        type=int,
        default=sweep_config.DEFAULT_ORIENTATIONS,
        metavar="K",
        help="orientations per grid position (default: %(default)s)",
    )
    p.add_argument(
        "--part-size",
        type=int,
        default=sweep_config.DEFAULT_PART_SIZE,
        metavar="M",
        help="targets per part file, the unit of resuming (default: %(default)s)",
    )
    p.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="SOLVER.KEY=VALUE",
        help="solver keyword option, e.g. dls.restarts=50 (repeatable)",
    )
    add_cluster_arguments(p, "part")
    p.add_argument("--out", default="results", help="output directory (default: results)")
    p.add_argument("--overwrite", action="store_true",
                   help="discard the sweep OUT holds (other settings, or no valid meta.json) "
                   "instead of refusing it")  # fmt: skip
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")  # fmt: skip


def solver_options(items: Sequence[str]) -> dict[str, dict[str, object]]:
    """Parse ``SOLVER.KEY=VALUE`` items; values are JSON when they parse, else strings."""
    options: dict[str, dict[str, object]] = {}
    for item in items:
        head, sep, raw = item.partition("=")
        solver, dot, key = head.partition(".")
        if not (sep and dot and solver and key):
            raise InvalidInputError("--option", "SOLVER.KEY=VALUE, e.g. dls.restarts=9", repr(item))
        try:
            value: object = json.loads(raw)
        except ValueError:
            value = float(raw) if raw.lower() in ("inf", "-inf") else raw
        options.setdefault(solver, {})[key] = value
    return options


def run(args: argparse.Namespace) -> int:
    """Run (or resume) the sweep, print its summary and draw its plots."""
    from tqdm import tqdm  # imported here: ``import arm_ik`` stays light

    config = sweep_config.SweepConfig(
        model=args.model,
        solvers=tuple(s.strip() for s in args.solvers.split(",") if s.strip()),
        targets=tuple(t.strip() for t in args.targets.split(",") if t.strip()),
        samples=args.samples, seed=args.seed, n_orientations=args.orientations,
        part_size=args.part_size, solver_options=solver_options(args.option),
        root=args.root, tip=args.tip,
    )  # fmt: skip
    cluster = cluster_from_args(args)
    arm = config.load_arm()
    out = Path(args.out)

    def progress(n: int) -> Iterable[int]:
        return tqdm(range(n), desc=f"sweep {arm.name}", unit="part",
                    disable=True if args.no_progress else None)  # fmt: skip

    def report(line: str) -> None:
        tqdm.write(f"arm-ik: {line}", file=sys.stderr)

    try:
        with sigterm_interrupts():
            run_sweep(arm, config, out, overwrite=args.overwrite, progress=progress,
                            report=report, cluster=cluster)  # fmt: skip
    except KeyboardInterrupt:
        print(f"arm-ik: interrupted; finished parts are kept in {out / 'parts'}; "
              "rerun the same command to resume", file=sys.stderr)  # fmt: skip
        return 130
    print((out / "summary.md").read_text(), end="")
    if not args.no_plots:
        from arm_ik import plots  # matplotlib is slow to import: only when drawing

        try:
            paths = plots.plot_sweep(out, arm)
        except OSError as err:
            raise ArmIKError(f"cannot write plots to {out / 'plots'}: {err.strerror}") from None
        print(f"plots: {', '.join(p.name for p in paths if p.suffix == '.png')} in {out / 'plots'}")
    print(f"results: {out / 'results.parquet'} ({out / 'meta.json'}, {out / 'summary.json'})")
    return 0
