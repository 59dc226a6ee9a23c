"""``arm-ik capmap``: the exact capability map of an S-R-S arm; a Zarr store, a summary, plots."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from arm_ik.capability.spec import DEFAULT_ORIENTATIONS, DEFAULT_RESOLUTION, MapSpec
from arm_ik.catalog import BUILTIN_MODELS
from arm_ik.cli._common import add_cluster_arguments, cluster_from_args, sigterm_interrupts
from arm_ik.cluster import ClusterSpec
from arm_ik.exceptions import ArmIKError, InvalidInputError
from arm_ik.model import Arm, load_arm

HELP = "build the exact capability map (voxels × orientations) of an S-R-S arm"
DESCRIPTION = (
    "Solve every cell (voxel × hand orientation) of the reach of an S-R-S arm exactly and "
    "write OUT/capmap.zarr (xarray/Zarr), capmap_summary.json/.md and plots/. Each chunk is a "
    "task run on Dask: a local cluster of one worker per core by default, this process with "
    "--workers 1, or an existing cluster with --scheduler; workers write their chunks to the "
    "store. An interrupted map resumes when rerun with the same arguments."
)
DEFAULT_OUT = "results/capmap"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The command's arguments."""
    p.add_argument("--model", default="human-left",
                   help=f"{' | '.join(BUILTIN_MODELS)} | PATH (.toml or .urdf) "
                        "(default: human-left)")  # fmt: skip
    p.add_argument("--resolution", type=float, default=DEFAULT_RESOLUTION, metavar="M",
                   help="voxel edge [m] (default: %(default)s; 0.025 for research)")  # fmt: skip
    p.add_argument("--orientations", type=int, default=None, metavar="N",
                   help="uniform SO(3) orientations per voxel, super-Fibonacci "
                        f"(default: {DEFAULT_ORIENTATIONS})")  # fmt: skip
    p.add_argument(
        "--directions",
        type=int,
        default=None,
        metavar="K",
        help="Zacharias set: approach directions per voxel (with --rolls)",
    )
    p.add_argument(
        "--rolls",
        type=int,
        default=None,
        metavar="R",
        help="Zacharias set: rolls about each approach direction (with --directions)",
    )
    add_cluster_arguments(p, "chunk")
    p.add_argument("--chunk-voxels", type=int, default=None, metavar="B",
                   help="edge of a chunk's voxel block, the unit of resuming (default: about "
                        "131,072 cells per chunk)")  # fmt: skip
    p.add_argument("--population", default=None, metavar="FILE.csv",
                   help="one map per row of segment lengths (name, upper_arm_m, forearm_m, "
                        "optional hand_m, source, weight), all rows one job, combined into "
                        "OUT/population.zarr and plots of the share of the population reaching "
                        "each voxel (example: models/population/)")  # fmt: skip
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default: {DEFAULT_OUT})")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the map in OUT (even with other settings)")  # fmt: skip
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--sphere-at", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="root-frame point [m] whose voxel's orientation sphere is drawn "
                        "(default: the voxel of largest reachability index)")  # fmt: skip
    bar = p.add_mutually_exclusive_group()
    bar.add_argument("--progress", action="store_true", default=None,
                     help="show a progress bar (default: when stderr is a terminal)")  # fmt: skip
    bar.add_argument("--no-progress", action="store_false", dest="progress",
                     help="no progress bar")  # fmt: skip


def spec_from_args(args: argparse.Namespace) -> MapSpec:
    """The :class:`~arm_ik.capability.MapSpec` the arguments describe."""
    zacharias = args.directions is not None or args.rolls is not None
    if zacharias and args.orientations is not None:
        raise InvalidInputError("--orientations", "either --orientations N or --directions K "
                                "--rolls R", "both")  # fmt: skip
    if zacharias and (args.directions is None or args.rolls is None):
        raise InvalidInputError("--directions/--rolls", "both --directions K and --rolls R",
                                "only one")  # fmt: skip
    orientations = None if zacharias else (
        DEFAULT_ORIENTATIONS if args.orientations is None else args.orientations)  # fmt: skip
    return MapSpec(model=args.model, resolution=args.resolution, orientations=orientations,
                   directions=args.directions, rolls=args.rolls,
                   chunk_voxels=args.chunk_voxels)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Build (or resume) the map, print its one-line summary and draw its plots."""
    from arm_ik.capability import build_map

    spec = spec_from_args(args)
    arm = load_arm(args.model)
    out = Path(args.out)
    cluster = cluster_from_args(args)
    if args.population is not None:
        if args.sphere_at is not None:  # it would be ignored: the population has no such plot
            raise InvalidInputError("--sphere-at", "no --sphere-at with --population (it picks "
                                    "one map's orientation sphere)", "both")  # fmt: skip
        return _run_population(args, spec, arm, out, cluster)
    if args.sphere_at is not None:  # checked on the plan's grid before the map is computed
        from arm_ik.capability.compute import plan_map
        from arm_ik.capability.grid import voxel_index

        grid = plan_map(arm, spec).grid
        voxel_index([grid.axis(k) for k in range(3)], grid.resolution, args.sphere_at,
                    "--sphere-at")  # fmt: skip
    try:
        with sigterm_interrupts():
            summary = build_map(arm, spec, out, cluster=cluster, overwrite=args.overwrite,
                                progress=args.progress, report=_report)  # fmt: skip
    except KeyboardInterrupt:
        print(f"arm-ik: interrupted; finished chunks are kept in {out}; rerun the same command "
              "to resume", file=sys.stderr)  # fmt: skip
        return 130
    print(summary.line())
    if not args.no_plots:
        from arm_ik import plots  # matplotlib is slow to import: only when drawing

        voxel = (None if args.sphere_at is None
                 else plots.voxel_at(out, args.sphere_at, "--sphere-at"))  # fmt: skip
        try:
            paths = plots.plot_capability(out, voxel=voxel)
        except OSError as err:
            raise ArmIKError(f"cannot write plots to {out / 'plots'}: {err.strerror}") from None
        print(f"plots: {', '.join(p.name for p in paths if p.suffix == '.png')} in {out / 'plots'}")
    print(f"map: {summary.path} (arm_ik.capability.load); summary: {out / 'capmap_summary.md'}")
    return 0


def _report(line: str) -> None:
    print(f"arm-ik: {line}", file=sys.stderr)


def _run_population(args: argparse.Namespace, spec: MapSpec, arm: Arm, out: Path,
                    cluster: ClusterSpec) -> int:  # fmt: skip
    """``--population FILE``: every row's map as one job, the population map, its plots."""
    from arm_ik.population import build_population, read_population

    population = read_population(args.population)  # bad rows: one line, exit 2
    try:
        with sigterm_interrupts():
            summary = build_population(arm, population, spec, out, cluster=cluster,
                                       overwrite=args.overwrite, progress=args.progress,
                                       report=_report)  # fmt: skip
    except KeyboardInterrupt:
        print(f"arm-ik: interrupted; finished chunks are kept in {out / 'arms'}; rerun the same "
              "command to resume", file=sys.stderr)  # fmt: skip
        return 130
    print(summary.line())
    if not args.no_plots:
        from arm_ik import plots  # matplotlib is slow to import: only when drawing

        try:
            paths = plots.plot_population(out)
        except OSError as err:
            raise ArmIKError(f"cannot write plots to {out / 'plots'}: {err.strerror}") from None
        print(f"plots: {', '.join(p.name for p in paths if p.suffix == '.png')} in {out / 'plots'}")
    print(f"population map: {summary.path} (arm_ik.population.load_population); per-arm maps "
          f"in {out / 'arms'}; summary: {out / 'population_summary.md'}")  # fmt: skip
    return 0
