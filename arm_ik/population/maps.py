"""Population maps: one exact capability map per arm of a population, then their combination.

:func:`build_population` rebuilds the model once per row of a population file
(:func:`~arm_ik.population.segments.with_segments`), builds every row's capability map as
*one* job (:func:`arm_ik.capability.build_maps`: the chunks of all arms interleaved on the
same workers, each map in its own store ``OUT/arms/NN-name/`` with its own fingerprint, lock
and resume; the row is part of that fingerprint, so a store of another arm is refused), and
combines them into ``OUT/population.zarr``:

* ``population_fraction`` (x, y, z): the weighted fraction of the population for which the
  voxel has at least one reachable cell (any orientation);
* ``reachability_index_mean`` (x, y, z): the weighted mean of the arms' reachability index
  (fraction of orientations reachable; 0 outside an arm's grid);
* ``arms_reaching`` (x, y, z): how many arms reach the voxel at all;
* ``reachability_index`` (arm, x, y, z): each arm's reachability index, on the common grid.

The arms share the shoulder centre and the voxel lattice (a grid is centred on the shoulder
with the map's resolution; a longer arm's grid only has more voxels around it), so the
combination is exact voxel by voxel. Weights are the file's, normalised to sum 1.
"""

from __future__ import annotations

import datetime
import json
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.capability import MapJob, MapSpec, MapSummary, build_maps, load
from arm_ik.capability.spec import CapabilityMapError
from arm_ik.cluster import IN_PROCESS, ClusterSpec, Executor
from arm_ik.model import Arm
from arm_ik.population.segments import with_segments
from arm_ik.population.table import Population
from arm_ik.sweep import integrity

if TYPE_CHECKING:
    import xarray as xr

POPULATION_NAME = "population.zarr"
SUMMARY_NAME = "population_summary"
ARMS_DIR = "arms"
INPUT_COPY = "population_input.csv"
LEVELS = (0.05, 0.5, 0.95)
"""Fractions of the population drawn and summarised: reachable by ≥ 5 %, 50 %, 95 %."""
_SHOULDER_TOLERANCE = 1e-12  # [m]


@dataclass(frozen=True)
class PopulationSummary:
    """The totals of a population map and of the run that made it.

    Attributes:
        model: the model every arm was rebuilt from.
        arms: rows of the population.
        resolution: voxel edge [m].
        orientation_set: the orientation set in words.
        voxels: voxels of the common grid.
        voxels_at_level: level → voxels reachable by at least that fraction of the population.
        voxels_any: voxels reachable by at least one arm.
        cells: cells of all the maps together.
        chunks: chunks of all the maps; chunks_computed: those computed by this run.
        cells_computed: cells of the chunks computed by this run.
        seconds: wall time of this run [s].
        workers: worker threads of this run (1 in this process).
        path: the population map's Zarr store.
    """

    model: str
    arms: int
    resolution: float
    orientation_set: str
    voxels: int
    voxels_at_level: dict[str, int]
    voxels_any: int
    cells: int
    chunks: int
    chunks_computed: int
    cells_computed: int
    seconds: float
    workers: int
    path: str

    @property
    def cells_per_second(self) -> float:
        """Cells computed by this run per second of its wall time."""
        return self.cells_computed / self.seconds if self.seconds > 0 else float("inf")

    def volume(self, voxels: int) -> float:
        """The volume [m³] of ``voxels`` voxels."""
        return voxels * self.resolution**3

    def line(self) -> str:
        """The one-line summary printed at the end of a run."""
        levels = ", ".join(f"≥ {100 * float(k):g} %: {v:,} voxels ({1e3 * self.volume(v):.0f} L)"
                           for k, v in self.voxels_at_level.items())  # fmt: skip
        resumed = self.chunks - self.chunks_computed
        tail = f", {resumed} of {self.chunks} chunks resumed" if resumed else ""
        return (f"population map {self.model} × {self.arms} arms, {self.resolution:g} m × "
                f"{self.orientation_set}: reachable by {levels}; {self.cells:,} cells, "
                f"{self.seconds:.1f} s, {self.cells_per_second:,.0f} cells/s on "
                f"{self.workers} worker(s){tail}")  # fmt: skip

    def as_dict(self) -> dict[str, Any]:
        """The fields and the derived rate, as JSON values."""
        return asdict(self) | {"cells_per_second": self.cells_per_second}

    def markdown(self, members: Sequence[dict[str, Any]]) -> str:
        """A Markdown page: the levels, then one row per arm."""
        lines = ["# Population map", "",
                 f"{self.model} rebuilt for {self.arms} arms, {self.resolution:g} m voxels × "
                 f"{self.orientation_set}.", "", "| reachable by | voxels | volume |",
                 "|---|---|---|"]  # fmt: skip
        for k, v in self.voxels_at_level.items():
            lines.append(f"| ≥ {100 * float(k):g} % of the population | {v:,} | "
                         f"{1e3 * self.volume(v):.1f} L |")  # fmt: skip
        lines.append(f"| at least one arm | {self.voxels_any:,} | "
                     f"{1e3 * self.volume(self.voxels_any):.1f} L |")  # fmt: skip
        lines += ["", "| arm | upper arm [m] | forearm [m] | hand [m] | weight | voxels "
                  "reachable | source |", "|---|---|---|---|---|---|---|"]  # fmt: skip
        for m in members:
            hand = "—" if m["hand_m"] is None else f"{m['hand_m']:.4f}"
            lines.append(f"| {m['name']} | {m['upper_arm_m']:.4f} | {m['forearm_m']:.4f} | "
                         f"{hand} | {m['weight']:.4g} | {m['voxels_reachable']:,} | "
                         f"{m['source']} |")  # fmt: skip
        lines += [
            "",
            f"This run: {self.seconds:.1f} s, {self.chunks_computed} of {self.chunks} "
            f"chunks, {self.cells_per_second:,.0f} cells/s, {self.workers} worker(s).",
        ]
        return "\n".join(lines) + "\n"


def population_arms(arm: Arm, population: Population) -> list[Arm]:
    """``arm`` rebuilt for every row of ``population``, named ``"<arm>/<row name>"``."""
    return [with_segments(arm, m.upper_arm, m.forearm, m.hand, name=f"{arm.name}/{m.name}")
            for m in population]  # fmt: skip


def build_population(
    arm: Arm,
    population: Population,
    spec: MapSpec,
    out_dir: str | Path,
    *,
    cluster: ClusterSpec | Executor = IN_PROCESS,
    overwrite: bool = False,
    progress: bool | None = None,
    report: Callable[[str], None] | None = None,
) -> PopulationSummary:
    """Build (or resume) the map of every row of ``population``, then the population map.

    Args:
        arm: the model every row rebuilds (an S-R-S arm).
        population: the rows (:func:`~arm_ik.population.read_population`).
        spec: the map settings, the same for every arm.
        out_dir: output directory: ``arms/NN-name/`` per row, ``population.zarr``,
            ``population_summary.json/.md`` and a copy of the population file.
        cluster: where the chunks run (see :func:`arm_ik.capability.build_map`).
        overwrite: replace maps of other settings found under ``out_dir/arms``.
        progress: show a progress bar (``None``: only when stderr is a terminal).
        report: receives where the tasks run.

    Raises:
        SegmentError: the model cannot be rebuilt with a row's lengths.
        CapabilityMapError, OutputError, ClusterError: see :func:`arm_ik.capability.build_map`.
        KeyboardInterrupt: finished chunks stay; rerun to resume.
    """
    start = time.perf_counter()
    out = Path(out_dir)
    arms = population_arms(arm, population)
    members = [m.as_dict() for m in population]
    jobs = [MapJob(a, spec, out / ARMS_DIR / population.directory(i),
                   extra={"population_member": members[i]})
            for i, a in enumerate(arms)]  # fmt: skip
    summaries = build_maps(jobs, cluster=cluster, overwrite=overwrite, progress=progress,
                           report=report, desc=f"population {arm.name}")  # fmt: skip
    with integrity.OutputLock(out):
        ds = combine(arm, population, [j.out_dir for j in jobs], spec)
        path = out / POPULATION_NAME
        write_population(ds, path)
        shutil.copyfile(population.path, out / INPUT_COPY)
        summary = _summary(arm, population, spec, ds, summaries, path,
                           time.perf_counter() - start)  # fmt: skip
        rows = [m | {"voxels_reachable": s.voxels_reachable}
                for m, s in zip(members, summaries, strict=True)]  # fmt: skip
        integrity.atomic_write_text(out / f"{SUMMARY_NAME}.json", json.dumps(
            summary.as_dict() | {"members": rows}, indent=2) + "\n")  # fmt: skip
        integrity.atomic_write_text(out / f"{SUMMARY_NAME}.md", summary.markdown(rows))
    return summary


def combine(arm: Arm, population: Population, dirs: Sequence[Path], spec: MapSpec) -> xr.Dataset:
    """The population map of the finished per-arm maps in ``dirs`` (in ``population`` order).

    Raises:
        CapabilityMapError: the maps do not share the shoulder centre, resolution or
            orientation set (they were not made by one population run).
    """
    import xarray as xr

    maps = [load(d) for d in dirs]
    halves = [m.sizes["x"] // 2 for m in maps]
    big = int(np.argmax(halves))
    n = halves[big]
    ref = maps[big]
    shoulder = np.asarray(ref.attrs["shoulder_centre_m"])
    quats = np.stack([ref[f"quat_{c}"].values for c in "xyzw"])
    for d, m in zip(dirs, maps, strict=True):
        moved = np.abs(np.asarray(m.attrs["shoulder_centre_m"]) - shoulder).max()
        q = np.stack([m[f"quat_{c}"].values for c in "xyzw"])
        same = (moved <= _SHOULDER_TOLERANCE and np.array_equal(q, quats)
                and m.attrs["resolution_m"] == ref.attrs["resolution_m"])  # fmt: skip
        if not same:
            raise CapabilityMapError(
                f"the map in {d} does not share the shoulder centre, resolution and "
                "orientations of the others; rebuild the population with --overwrite"
            )
    side = 2 * n + 1
    weights = population.weights
    index = np.zeros((len(maps), side, side, side), dtype=np.float32)
    fraction = np.zeros((side, side, side), dtype=np.float64)
    mean = np.zeros_like(fraction)
    count = np.zeros((side, side, side), dtype=np.int32)
    for k, (m, h) in enumerate(zip(maps, halves, strict=True)):
        o = n - h
        block = (slice(o, o + 2 * h + 1),) * 3
        ri = np.asarray(m["reachability_index"].values, dtype=np.float32)
        index[(k, *block)] = ri
        fraction[block] += weights[k] * (ri > 0)
        mean[block] += weights[k] * ri
        count[block] += ri > 0
    members = list(population)
    coords: dict[str, Any] = {d: (d, ref[d].values, {"units": "m"}) for d in "xyz"}
    coords |= {
        "arm": ("arm", np.arange(len(maps), dtype=np.int64)),
        "arm_name": ("arm", np.array([m.name for m in members], dtype=object)),
        "upper_arm_m": ("arm", np.array([m.upper_arm for m in members]), {"units": "m"}),
        "forearm_m": ("arm", np.array([m.forearm for m in members]), {"units": "m"}),
        "hand_m": ("arm", np.array([np.nan if m.hand is None else m.hand for m in members]),
                   {"units": "m", "description": "NaN: the model's tip"}),
        "weight": ("arm", np.array(weights), {"description": "normalised to sum 1"}),
    }  # fmt: skip
    dims3 = ("x", "y", "z")
    data = {
        "population_fraction": (dims3, fraction.astype(np.float32), {"description":
            "weighted fraction of the population reaching the voxel with some orientation"}),
        "reachability_index_mean": (dims3, mean.astype(np.float32), {"description":
            "weighted mean over the population of the reachability index"}),
        "arms_reaching": (dims3, count, {"description": "arms reaching the voxel at all"}),
        "reachability_index": (("arm", *dims3), index, {"description":
            "each arm's reachability index (0 outside its grid)"}),
    }  # fmt: skip
    attrs = {
        "title": f"population map of {arm.name}",
        "model": arm.name,
        "resolution_m": float(ref.attrs["resolution_m"]),
        "orientation_set": str(ref.attrs["orientation_set"]),
        "shoulder_centre_m": shoulder.tolist(),
        "spec": json.dumps(spec.as_dict()),
        "population_file": str(population.path),
        "population_sha256": population.sha256,
        "map_fingerprints": json.dumps([str(m.attrs["fingerprint"]) for m in maps]),
        "levels": list(LEVELS),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_population(ds: xr.Dataset, path: Path) -> None:
    """Write the population map to ``path`` (replaced), Zarr format 3."""
    tmp = path.with_name(path.name + integrity.TMP_SUFFIX)
    shutil.rmtree(tmp, ignore_errors=True)
    ds.to_zarr(tmp, mode="w", consolidated=False, zarr_format=3)
    shutil.rmtree(path, ignore_errors=True)
    tmp.rename(path)


def load_population(path: str | Path) -> xr.Dataset:
    """Open a population map (the output directory or its ``population.zarr``).

    Raises:
        CapabilityMapError: no population map there.
    """
    import xarray as xr

    p = Path(path)
    if (p / POPULATION_NAME).is_dir():
        p = p / POPULATION_NAME
    try:
        ds = xr.open_zarr(p, consolidated=False, zarr_format=3)
    except Exception as err:  # any failure to open: one message
        raise CapabilityMapError(f"no readable population map at {path} ({err})") from None
    if "population_fraction" not in ds:
        raise CapabilityMapError(f"{path} is a Zarr store but not a population map")
    return ds.load()


def _summary(
    arm: Arm, population: Population, spec: MapSpec, ds: xr.Dataset,
    summaries: Sequence[MapSummary], path: Path, seconds: float,
) -> PopulationSummary:  # fmt: skip
    fraction: NDArray[np.float32] = np.asarray(ds["population_fraction"].values)
    eps = 1e-6  # float32 sums of weights: 0.95 may read 0.9499999
    return PopulationSummary(
        model=arm.name, arms=len(population), resolution=float(spec.resolution),
        orientation_set=spec.describe(), voxels=int(fraction.size),
        voxels_at_level={f"{p:g}": int(np.count_nonzero(fraction >= p - eps)) for p in LEVELS},
        voxels_any=int(np.count_nonzero(fraction > 0)),
        cells=sum(s.cells for s in summaries), chunks=sum(s.chunks for s in summaries),
        chunks_computed=sum(s.chunks_computed for s in summaries),
        cells_computed=sum(s.cells_computed for s in summaries), seconds=seconds,
        workers=summaries[0].workers, path=str(path),
    )  # fmt: skip
