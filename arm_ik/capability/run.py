"""The driver of capability maps: every chunk a task, computed once, written, verified.

:func:`build_maps` is thin on purpose. It checks what the maps will cost, opens where the
tasks run (:mod:`arm_ik.cluster`: this process by default, a LocalCluster of this machine, or
a Dask scheduler), opens each output (:class:`~arm_ik.capability.store.MapStore`: lock,
settings, resume) and runs :func:`~arm_ik.capability.tasks.map_chunk` for every chunk not
already done and verified, the chunks of several maps interleaved in one job. Each task
computes its chunk and writes it into its own region of its map's Zarr store with its record;
the client reads every chunk back and checks it against its record, and sums the records into
one :class:`MapSummary` per map. In this process the exact solver splits each batch over every
core; on a cluster each task's solver runs on one thread (one task per worker thread).
Results do not depend on where the chunks ran. Interrupted, a run keeps every finished chunk;
rerun, it resumes. :func:`build_map` is the one-map case.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from arm_ik.analytic import srs_geometry
from arm_ik.capability.compute import MapPlan, plan_map
from arm_ik.capability.resources import ResourceEstimate, estimate_resources
from arm_ik.capability.spec import CapabilityMapError, MapSpec
from arm_ik.capability.store import MapStore
from arm_ik.capability.tasks import ChunkTask, map_chunk
from arm_ik.cluster import IN_PROCESS, ClusterSpec, Executor, arm_ref, open_executor
from arm_ik.cluster.arm import WORKER_ARMS
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm
from arm_ik.sweep import integrity

INTERLEAVE = WORKER_ARMS // 2
"""Maps whose chunks are interleaved at a time: few enough that every worker keeps their
arms rebuilt (:data:`~arm_ik.cluster.arm.WORKER_ARMS`)."""

_log = logging.getLogger("arm_ik.capability")


@dataclass(frozen=True)
class MapSummary:
    """The totals of a map and of the run that finished it.

    Attributes:
        model: the arm's name.
        resolution: voxel edge [m].
        orientation_set: the set in words.
        voxels: voxels of the grid.
        voxels_in_reach: voxels whose cube meets the reach shell (solved).
        voxels_reachable: voxels with at least one reachable cell.
        cells: voxels × orientations.
        cells_solved: cells given to the exact solver (the rest are out of reach).
        cells_reachable: reachable cells.
        chunks: chunks of the map.
        chunks_computed: chunks computed by this run (the others were resumed).
        cells_computed: cells of the chunks computed by this run.
        seconds: wall time of this run [s].
        compute_seconds: time spent in :func:`compute_chunk` over every chunk (all runs) [s].
        solver_seconds: the part of it spent in the exact solver [s].
        workers: worker threads of this run (1 in this process).
        path: the Zarr store.
    """

    model: str
    resolution: float
    orientation_set: str
    voxels: int
    voxels_in_reach: int
    voxels_reachable: int
    cells: int
    cells_solved: int
    cells_reachable: int
    chunks: int
    chunks_computed: int
    cells_computed: int
    seconds: float
    compute_seconds: float
    solver_seconds: float
    workers: int
    path: str

    @property
    def reachable_fraction(self) -> float:
        """Reachable cells / all cells."""
        return self.cells_reachable / self.cells if self.cells else 0.0

    @property
    def cells_per_second(self) -> float:
        """Cells computed by this run per second of its wall time."""
        return self.cells_computed / self.seconds if self.seconds > 0 else float("inf")

    def line(self) -> str:
        """The one-line summary printed at the end of a run."""
        resumed = self.chunks - self.chunks_computed
        tail = f", {resumed} of {self.chunks} chunks resumed" if resumed else ""
        return (
            f"capmap {self.model} {self.resolution:g} m × {self.orientation_set}: "
            f"{self.voxels:,} voxels ({self.voxels_in_reach:,} in reach, "
            f"{self.voxels_reachable:,} reachable), {self.cells:,} cells, "
            f"{100 * self.reachable_fraction:.2f} % reachable, {self.seconds:.1f} s, "
            f"{self.cells_per_second:,.0f} cells/s{tail}"
        )

    def as_dict(self) -> dict[str, Any]:
        """The fields and the derived rates, as JSON values."""
        return asdict(self) | {"reachable_fraction": self.reachable_fraction,
                               "cells_per_second": self.cells_per_second}  # fmt: skip

    def markdown(self) -> str:
        """A small Markdown table of the totals."""
        rows = [
            ("model", self.model),
            ("resolution", f"{self.resolution:g} m"),
            ("orientations", self.orientation_set),
            ("voxels", f"{self.voxels:,}"),
            ("voxels in reach (solved)", f"{self.voxels_in_reach:,}"),
            ("voxels with a reachable cell", f"{self.voxels_reachable:,}"),
            ("cells", f"{self.cells:,}"),
            ("cells solved", f"{self.cells_solved:,}"),
            (
                "cells reachable",
                f"{self.cells_reachable:,} ({100 * self.reachable_fraction:.2f} %)",
            ),
            (
                "this run",
                f"{self.seconds:.1f} s, {self.chunks_computed} of {self.chunks} "
                f"chunks, {self.cells_per_second:,.0f} cells/s, {self.workers} worker(s)",
            ),
        ]
        body = "\n".join(f"| {k} | {v} |" for k, v in rows)
        return f"# Capability map\n\n| | |\n|---|---|\n{body}\n"


@dataclass(frozen=True)
class MapJob:
    """One map of a job: an arm, its settings and its output directory.

    Attributes:
        arm: the arm (an S-R-S arm; mapped in its root frame whatever its base).
        spec: the settings.
        out_dir: output directory; the map is ``out_dir/capmap.zarr``.
        extra: JSON values made part of the map's identity (e.g. a population row), or
            ``None``.
    """

    arm: Arm
    spec: MapSpec
    out_dir: Path
    extra: Mapping[str, Any] | None = field(default=None)

    def __post_init__(self) -> None:
        if not isinstance(self.arm, Arm):
            raise InvalidInputError("arm", "an arm_ik.Arm", type(self.arm).__name__)
        if not isinstance(self.spec, MapSpec):
            raise InvalidInputError("spec", "an arm_ik.capability.MapSpec",
                                    type(self.spec).__name__)  # fmt: skip
        object.__setattr__(self, "out_dir", Path(self.out_dir))


def build_map(
    arm: Arm,
    spec: MapSpec,
    out_dir: str | Path,
    *,
    cluster: ClusterSpec | Executor = IN_PROCESS,
    overwrite: bool = False,
    progress: bool | None = None,
    report: Callable[[str], None] | None = None,
) -> MapSummary:
    """Build (or resume) the capability map of ``arm`` in ``out_dir``.

    Args:
        arm: the arm ``spec.model`` names (an S-R-S arm).
        spec: the settings.
        out_dir: output directory (created if missing); the map is ``out_dir/capmap.zarr``.
        cluster: where the chunks run (results do not depend on it):
            :data:`~arm_ik.cluster.IN_PROCESS` (default), a
            :class:`~arm_ik.cluster.ClusterSpec` (opened before anything is written, closed at
            the end) or an open :class:`~arm_ik.cluster.Executor` (left open). On a cluster,
            ``out_dir`` must be on a file system the workers share.
        overwrite: replace a map with other settings found in ``out_dir``.
        progress: show a progress bar (``None``: only when stderr is a terminal).
        report: receives where the tasks run (default: the ``arm_ik.capability`` logger).

    Returns:
        The :class:`MapSummary` (also written to ``capmap_summary.json`` / ``.md``).

    Raises:
        CapabilityMapError: not an S-R-S arm, an output holding another map, an unwritable
            output, or a chunk that does not verify after its worker wrote it.
        OutputError: the map is too large for this machine (the estimate is in the message).
        ClusterError: the cluster cannot be reached, or a chunk kept killing its workers.
        KeyboardInterrupt: finished chunks stay; rerun to resume.
    """
    job = MapJob(arm, spec, Path(out_dir))
    return build_maps([job], cluster=cluster, overwrite=overwrite, progress=progress,
                      report=report)[0]  # fmt: skip


def build_maps(
    jobs: Sequence[MapJob],
    *,
    cluster: ClusterSpec | Executor = IN_PROCESS,
    overwrite: bool = False,
    progress: bool | None = None,
    report: Callable[[str], None] | None = None,
    desc: str | None = None,
) -> list[MapSummary]:
    """Build (or resume) several maps as one job; their chunks are interleaved.

    Every map keeps its own output directory, lock, fingerprint and resume rules (see
    :func:`build_map`, whose arguments these are); the tasks of up to :data:`INTERLEAVE` maps
    at a time are interleaved, so a cluster's workers stay busy across maps.

    Returns:
        One :class:`MapSummary` per job, in order.
    """
    if not isinstance(cluster, (ClusterSpec, Executor)):
        raise InvalidInputError("cluster", "an arm_ik.cluster.ClusterSpec or Executor",
                                repr(cluster))  # fmt: skip
    jobs = list(jobs)
    if not jobs:
        raise InvalidInputError("jobs", "at least one map", "none")
    dirs = [j.out_dir.absolute() for j in jobs]
    if len(set(dirs)) != len(dirs):
        raise CapabilityMapError("two maps of one job share an output directory")
    _check_resources(jobs, workers=1)  # refused before a cluster starts
    note = report if report is not None else _log.info
    with open_executor(cluster, note) as executor:
        threads = sum(executor.worker_threads.values()) or 1
        local = executor.in_process or executor.spec.scheduler is None
        _check_resources(jobs, workers=threads if local else 1)
        return _run(jobs, executor, threads, overwrite=overwrite, progress=progress,
                    desc=desc)  # fmt: skip


def _check_resources(jobs: Sequence[MapJob], *, workers: int) -> None:
    """Refuse jobs whose peak memory (one map at a time) or total disk exceed the machine's."""
    estimates: list[ResourceEstimate] = [estimate_resources(j.arm, j.spec, workers=workers)
                                         for j in jobs]  # fmt: skip
    first = jobs[0]
    what = (f"the map of {first.arm.name} at {first.spec.resolution:g} m × "
            f"{first.spec.describe()}") if len(jobs) == 1 else f"{len(jobs)} maps"  # fmt: skip
    voxels = sum(e.voxels for e in estimates)
    cells = sum(e.cells for e in estimates)
    per = cells // max(voxels, 1)
    integrity.check_resources(
        f"{what} ({voxels:,} voxels × {per:,} orientations = {cells:,} cells)",
        memory=max(e.memory for e in estimates) * (1 + 0.25 * (len(jobs) > 1)),
        disk=sum(e.disk for e in estimates), directory=first.out_dir,
    )  # fmt: skip


def _run(jobs: Sequence[MapJob], executor: Executor, threads: int, *, overwrite: bool,
         progress: bool | None, desc: str | None) -> list[MapSummary]:  # fmt: skip
    start = time.perf_counter()
    arms = [j.arm.in_root() for j in jobs]  # a map is in the arm's root frame, whatever its base
    plans = [plan_map(arm, j.spec) for arm, j in zip(arms, jobs, strict=True)]
    for arm in arms:
        srs_geometry(arm)  # cached here, before any task reads it
    with contextlib.ExitStack() as stack:
        stores = [stack.enter_context(MapStore.open(j.out_dir, arm, plan, overwrite=overwrite,
                                                    extra=j.extra))
                  for j, arm, plan in zip(jobs, arms, plans, strict=True)]  # fmt: skip
        todo = [[i for i in range(store.n_chunks) if not store.is_done(i)] for store in stores]
        order = interleave(todo)
        total = sum(p.n_chunks for p in plans)
        bar = _progress_bar(total, len(order), progress,
                            desc or f"capmap {jobs[0].spec.model}")  # fmt: skip
        refs = [arm_ref(arm, executor) for arm in arms]
        cells_computed = [0] * len(jobs)

        def tasks() -> Iterator[tuple[ChunkTask]]:
            for k, i in order:
                yield (ChunkTask(out_dir=str(stores[k].out.absolute()), arm=refs[k],
                                 plan=plans[k], map_fingerprint=stores[k].fingerprint,
                                 index=i, threads=executor.task_threads),)  # fmt: skip

        try:
            for n, outcome in executor.run(map_chunk, tasks(), name="capmap-chunk"):
                k, i = order[n]
                if not stores[k].is_done(i):
                    raise CapabilityMapError(
                        f"chunk {i} of {stores[k].path} does not verify after its worker wrote "
                        "it (on a cluster, --out must be on a file system the workers share)"
                    )
                cells_computed[k] += outcome.cells
                bar.update(1)
        finally:
            bar.close()
        seconds = time.perf_counter() - start
        summaries = []
        for k, (arm, plan, store) in enumerate(zip(arms, plans, stores, strict=True)):
            summary = _summary(arm, plan, store, len(todo[k]), cells_computed[k], seconds,
                               threads)  # fmt: skip
            store.finish(summary.as_dict(), summary.markdown())
            summaries.append(summary)
    return summaries


def interleave(todo: Sequence[Sequence[int]]) -> list[tuple[int, int]]:
    """``(map, chunk)`` pairs: round robin over the maps, :data:`INTERLEAVE` maps at a time."""
    order: list[tuple[int, int]] = []
    for g in range(0, len(todo), INTERLEAVE):
        group = range(g, min(g + INTERLEAVE, len(todo)))
        for r in range(max((len(todo[k]) for k in group), default=0)):
            order += [(k, todo[k][r]) for k in group if r < len(todo[k])]
    return order


def _summary(arm: Arm, plan: MapPlan, store: MapStore, computed: int, cells: int,
             seconds: float, threads: int) -> MapSummary:  # fmt: skip
    totals = store.totals()
    spec = plan.spec
    return MapSummary(
        model=arm.name, resolution=float(spec.resolution), orientation_set=spec.describe(),
        voxels=int(totals["voxels"]), voxels_in_reach=int(totals["voxels_in_reach"]),
        voxels_reachable=int(totals["voxels_reachable"]), cells=int(totals["cells"]),
        cells_solved=int(totals["cells_solved"]),
        cells_reachable=int(totals["cells_reachable"]), chunks=plan.n_chunks,
        chunks_computed=computed, cells_computed=cells, seconds=seconds,
        compute_seconds=float(totals["seconds"]),
        solver_seconds=float(totals["solver_seconds"]), workers=threads, path=str(store.path),
    )  # fmt: skip


class _NoBar:
    def update(self, n: int) -> None:
        """Nothing to show."""

    def close(self) -> None:
        """Nothing to close."""


def _progress_bar(total: int, todo: int, progress: bool | None, desc: str) -> Any:
    show = sys.stderr.isatty() if progress is None else bool(progress)
    if not show:
        return _NoBar()
    from tqdm import tqdm  # imported here: ``import arm_ik`` stays light

    return tqdm(total=total, initial=total - todo, unit="chunk", desc=desc,
                file=sys.stderr)  # fmt: skip
