"""The driver of a capability map: every chunk computed once, written, recorded; a summary.

:func:`build_map` is thin on purpose: it checks what the map will cost, opens the output
(:class:`~arm_ik.capability.store.MapStore`: lock, settings, resume), maps
:func:`~arm_ik.capability.compute.compute_chunk` over the chunks not already done and verified
— in this thread (the compiled exact solver then splits each batch over every core), or over
``workers`` threads, each solver on one thread (the kernels release the GIL), with at most two
chunks per worker in flight, so memory stays bounded — writes each result
as it comes, in chunk order, and sums the chunk records into a :class:`MapSummary`. Results do
not depend on the worker count. Interrupted, it keeps every finished chunk; rerun, it resumes.
"""

from __future__ import annotations

import sys
import time
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from arm_ik.analytic import srs_geometry
from arm_ik.capability.compute import ChunkResult, MapPlan, compute_chunk, plan_map
from arm_ik.capability.spec import MapSpec
from arm_ik.capability.store import MapStore, check_resources, estimate_resources
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm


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
        workers: threads used by this run.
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


def build_map(
    arm: Arm,
    spec: MapSpec,
    out_dir: str | Path,
    *,
    workers: int = 1,
    overwrite: bool = False,
    progress: bool | None = None,
) -> MapSummary:
    """Build (or resume) the capability map of ``arm`` in ``out_dir``.

    Args:
        arm: the arm ``spec.model`` names (an S-R-S arm).
        spec: the settings.
        out_dir: output directory (created if missing); the map is ``out_dir/capmap.zarr``.
        workers: threads computing chunks (results do not depend on it).
        overwrite: replace a map with other settings found in ``out_dir``.
        progress: show a progress bar (``None``: only when stderr is a terminal).

    Returns:
        The :class:`MapSummary` (also written to ``capmap_summary.json`` / ``.md``).

    Raises:
        CapabilityMapError: not an S-R-S arm, too large for this machine, an output holding
            another map, or an unwritable output.
        InvalidInputError: ``workers`` < 1.
        KeyboardInterrupt: finished chunks stay; rerun to resume.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError("workers", "an integer >= 1", repr(workers))
    estimate = estimate_resources(arm, spec, workers=workers)
    check_resources(estimate, out_dir, f"the map of {arm.name} at {spec.resolution:g} m × "
                    f"{spec.describe()}")  # fmt: skip
    arm = arm.in_root()  # a map is in the arm's root frame, whatever its base
    plan = plan_map(arm, spec)
    srs_geometry(arm)  # cached here, before any thread reads it
    start = time.perf_counter()
    with MapStore.open(out_dir, arm, plan, overwrite=overwrite) as store:
        todo = [i for i in range(plan.n_chunks) if not store.is_done(i)]
        bar = _progress_bar(plan, len(todo), progress)
        cells_computed = 0
        try:
            for result in run_chunks(arm, plan, todo, workers=workers):
                store.write(result)
                cells_computed += result.counts["cells"]
                bar.update(1)
        finally:
            bar.close()
        totals = store.totals()
        summary = MapSummary(
            model=arm.name, resolution=float(spec.resolution), orientation_set=spec.describe(),
            voxels=int(totals["voxels"]), voxels_in_reach=int(totals["voxels_in_reach"]),
            voxels_reachable=int(totals["voxels_reachable"]), cells=int(totals["cells"]),
            cells_solved=int(totals["cells_solved"]),
            cells_reachable=int(totals["cells_reachable"]), chunks=plan.n_chunks,
            chunks_computed=len(todo), cells_computed=cells_computed,
            seconds=time.perf_counter() - start, compute_seconds=float(totals["seconds"]),
            solver_seconds=float(totals["solver_seconds"]),
            workers=workers, path=str(store.path),
        )  # fmt: skip
        store.finish(summary.as_dict(), summary.markdown())
    return summary


def run_chunks(
    arm: Arm, plan: MapPlan, indices: Sequence[int], *, workers: int = 1
) -> Iterator[ChunkResult]:
    """:func:`compute_chunk` of each index, yielded in order; ``workers`` threads at most.

    With one worker the exact solver splits each batch over every core itself; with more,
    each worker's solver runs on one thread. At most ``2 × workers`` chunks are in flight, so
    memory stays bounded however many chunks there are.
    """
    if workers == 1:
        for i in indices:
            yield compute_chunk(arm, plan, i)
        return
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="capmap") as pool:
        pending: deque[Future[ChunkResult]] = deque()
        it = iter(indices)
        try:
            for i in it:
                pending.append(pool.submit(compute_chunk, arm, plan, i, threads=1))
                if len(pending) >= 2 * workers:
                    yield pending.popleft().result()
            while pending:
                yield pending.popleft().result()
        finally:
            for f in pending:
                f.cancel()


class _NoBar:
    def update(self, n: int) -> None:
        """Nothing to show."""

    def close(self) -> None:
        """Nothing to close."""


def _progress_bar(plan: MapPlan, todo: int, progress: bool | None) -> Any:
    show = sys.stderr.isatty() if progress is None else bool(progress)
    if not show:
        return _NoBar()
    from tqdm import tqdm  # imported here: ``import arm_ik`` stays light

    return tqdm(total=plan.n_chunks, initial=plan.n_chunks - todo, unit="chunk",
                desc=f"capmap {plan.spec.model}", file=sys.stderr)  # fmt: skip
