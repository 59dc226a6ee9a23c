"""Reading and writing capability maps: a Zarr store through xarray, chunk records, resume.

An output directory holds:

* ``capmap.zarr``: the map, an xarray ``Dataset`` in Zarr (format 3), dims
  ``(x, y, z, orientation)`` (and ``direction`` for a Zacharias set), coordinates in metres in
  the arm's root frame, the orientations as quaternions ``quat_x … quat_w``, attributes with the
  model, resolution, orientation set and package versions. Its arrays are created empty (from
  a lazy template, ``to_zarr(compute=False)``) and every chunk is written into its own region;
  a chunk of the computation is exactly one Zarr chunk of every variable, so writers never
  share a Zarr chunk;
* ``capmap.json``: the settings and the map's fingerprint (the resume rule);
* ``capmap_chunks/NNNNNN.json``: one record per finished chunk, written after its data: the
  chunk's fingerprint (job fingerprint + chunk index and voxel slices) and the SHA-256 of its
  arrays as written. On resume a chunk is trusted only when its record parses, carries the
  expected fingerprint and the arrays read back from the store hash to the recorded digest;
  anything else (missing, damaged, foreign) is recomputed;
* ``capmap_summary.json`` / ``.md``: the totals, once the map is complete.

The rules are the sweeps' (:mod:`arm_ik.sweep.integrity`): SHA-256 fingerprints, every small
file written atomically (temporary name, then ``os.replace``), the directory locked
(:class:`~arm_ik.sweep.integrity.OutputLock`) while a run writes it, temporaries of a killed
run removed, and a map larger than the machine's memory or disk refused before anything is
written.
"""

from __future__ import annotations

import datetime
import hashlib
import importlib.metadata
import json
import platform
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic import srs_geometry
from arm_ik.capability.compute import (
    BATCH_POSES,
    COUNTS,
    VARIABLES,
    ChunkResult,
    MapPlan,
    chunk_edge,
)
from arm_ik.capability.grid import VoxelGrid
from arm_ik.capability.orientations import quaternion_to_matrix
from arm_ik.capability.spec import CapabilityMapError, MapSpec
from arm_ik.exceptions import InvalidInputError, NotSRSError
from arm_ik.model import Arm
from arm_ik.sweep import integrity

if TYPE_CHECKING:
    import xarray as xr

MAP_NAME = "capmap.zarr"
META_NAME = "capmap.json"
CHUNKS_DIR = "capmap_chunks"
SUMMARY_NAME = "capmap_summary"
FORMAT = 1
"""Version of the layout; part of the fingerprint, so a change of layout never resumes."""
CELL_WORKING_BYTES = 64
"""Working memory per cell of a chunk in flight [bytes] (its arrays and reach tests)."""
BATCH_WORKING_BYTES = 1536
"""Peak working memory per pose of one :func:`swivel_partition` batch [bytes]; measured with
tracemalloc: 42 MB for a chunk of 102,400 human-left cells (88,600 solved, batches of 32,768),
i.e. about 1,270 bytes per batch pose."""


# --------------------------------------------------------------------------- resources


@dataclass(frozen=True)
class ResourceEstimate:
    """What a map needs: memory while it is built, disk once written (upper bounds).

    Attributes:
        voxels: voxels of the grid.
        cells: voxels × orientations.
        memory: peak memory [bytes] (chunks in flight, batches, orientation set).
        disk: uncompressed size of every variable [bytes] (Zarr compresses it).
    """

    voxels: int
    cells: int
    memory: float
    disk: float

    def describe(self) -> str:
        """E.g. ``"117,649 voxels × 200 orientations = 23,529,800 cells"``."""
        per = self.cells // max(self.voxels, 1)
        return f"{self.voxels:,} voxels × {per:,} orientations = {self.cells:,} cells"


def estimate_resources(arm: Arm, spec: MapSpec, *, workers: int = 1) -> ResourceEstimate:
    """Memory and disk a map needs, from the grid and the counts alone (nothing is built).

    Raises:
        CapabilityMapError: the arm is not S-R-S.
    """
    try:
        geom = srs_geometry(arm)
    except NotSRSError as err:
        raise CapabilityMapError(
            f"capability maps need the exact S-R-S solver, and arm '{arm.name}' is not S-R-S "
            f"({err})"
        ) from None
    grid = VoxelGrid.around(geom, spec.resolution)
    m = spec.n_orientations
    edge = min(spec.chunk_voxels or chunk_edge(m), grid.side)
    chunk_cells = edge**3 * m
    in_flight = 2 * workers + 1  # computing, queued and being written
    memory = (in_flight * chunk_cells * CELL_WORKING_BYTES
              + workers * min(chunk_cells, BATCH_POSES) * BATCH_WORKING_BYTES
              + m * 8 * (4 + 9 + 3 + 6) + 3 * grid.side * 8)  # fmt: skip
    k = int(spec.directions or 0)
    disk = grid.n_voxels * (m * (1 + 4 + 1) + 13 + k) + m * 8 * 9
    return ResourceEstimate(voxels=grid.n_voxels, cells=grid.n_voxels * m, memory=float(memory),
                            disk=float(disk))  # fmt: skip


def check_resources(estimate: ResourceEstimate, directory: str | Path, what: str) -> None:
    """Refuse a map whose memory or disk estimate exceeds what this machine has.

    Raises:
        OutputError: naming the map, both estimates and what is available.
    """
    integrity.check_resources(f"{what} ({estimate.describe()})", memory=estimate.memory,
                              disk=estimate.disk, directory=directory)  # fmt: skip


# --------------------------------------------------------------------------- identity


def map_identity(arm: Arm, plan: MapPlan) -> dict[str, Any]:
    """Everything that determines the map's values and layout, as JSON values."""
    oset = plan.orientations
    return {
        "format": FORMAT,
        "spec": plan.spec.as_dict(),
        "model": {
            "name": arm.name, "root_frame": arm.root_frame,
            "tip_frame": arm.tip_frame, "joint_names": list(arm.joint_names),
            "lower_rad": arm.lower.tolist(), "upper_rad": arm.upper.tolist(),
            "urdf_sha256": hashlib.sha256(arm.urdf.encode()).hexdigest(),
        },
        "grid": {"origin_m": plan.grid.origin.tolist(), "resolution_m": plan.grid.resolution,
                 "half": plan.grid.half, "r_min_m": plan.grid.r_min, "r_max_m": plan.grid.r_max},
        "orientations": {"kind": oset.kind, "count": len(oset), "approach_axis": oset.axis.tolist(),
                         "sha256": integrity.fingerprint(oset.quaternions)},
        "chunk_voxels": plan.chunk_voxels,
    }  # fmt: skip


def versions() -> dict[str, str | None]:
    """Versions of Python and of the packages that make a map."""
    found: dict[str, str | None] = {"python": platform.python_version()}
    for dist in ("arm-ik", "numpy", "pin", "numba", "xarray", "zarr", "dask"):
        try:
            found[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:  # pragma: no cover
            found[dist] = None
    return found


# --------------------------------------------------------------------------- the store


class MapStore:
    """The output directory of one map, locked while open (``with MapStore.open(...)``).

    Use :meth:`open`; then :meth:`is_done` / :meth:`write` per chunk and :meth:`finish`.
    """

    def __init__(self, out_dir: Path, arm: Arm, plan: MapPlan,
                 lock: integrity.OutputLock) -> None:  # fmt: skip
        self.out = out_dir
        self.arm = arm
        self.plan = plan
        self.identity = map_identity(arm, plan)
        self.fingerprint = integrity.fingerprint(self.identity)
        self._lock = lock
        self._group: Any = None

    @property
    def path(self) -> Path:
        """The Zarr store, ``out/capmap.zarr``."""
        return self.out / MAP_NAME

    @property
    def chunks_dir(self) -> Path:
        """Where the chunk records are."""
        return self.out / CHUNKS_DIR

    @classmethod
    def open(cls, out_dir: str | Path, arm: Arm, plan: MapPlan, *,
             overwrite: bool = False) -> MapStore:  # fmt: skip
        """Lock ``out_dir``, check it holds this map or none, create the store if needed.

        Raises:
            CapabilityMapError: the directory cannot be created, or holds a map with other
                settings (unless ``overwrite``: that map is deleted).
            OutputInUseError: another run holds the directory.
        """
        out = Path(out_dir)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise CapabilityMapError(f"cannot create output directory {out}: "
                                     f"{err.strerror or err}") from None  # fmt: skip
        lock = integrity.OutputLock(out).acquire()
        try:
            store = cls(out, arm, plan, lock)
            store._prepare(overwrite)
        except BaseException:
            lock.release()
            raise
        return store

    def _prepare(self, overwrite: bool) -> None:
        meta_path = self.out / META_NAME
        old = _read_json(meta_path) if meta_path.exists() else None
        if meta_path.exists() and (old is None or old.get("fingerprint") != self.fingerprint):
            if not overwrite:
                differ = _differences(old.get("identity", {}) if old else {}, self.identity)
                raise CapabilityMapError(
                    f"{self.out} holds a capability map with other settings "
                    f"({', '.join(differ) or 'unreadable ' + META_NAME}); use another --out, "
                    "or --overwrite to replace it"
                )
            self._remove_outputs()
        elif overwrite:
            self._remove_outputs()
        self.chunks_dir.mkdir(exist_ok=True)
        for d in (self.out, self.chunks_dir):
            integrity.remove_temporaries(d)  # left by a killed writer (we hold the lock)
        state = self._store_state()
        if state == "other" and not overwrite:
            raise CapabilityMapError(
                f"{self.path} holds a capability map with other settings (its fingerprint "
                "differs); use another --out, or --overwrite to replace it"
            )
        if state != "match":
            shutil.rmtree(self.path, ignore_errors=True)
            for rec in self.chunks_dir.glob("*.json"):
                rec.unlink()
            self._create_store()
        meta = {"fingerprint": self.fingerprint, "identity": self.identity,
                "versions": versions()}  # fmt: skip
        integrity.atomic_write_text(meta_path, json.dumps(meta, indent=2) + "\n")

    def _remove_outputs(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)
        shutil.rmtree(self.chunks_dir, ignore_errors=True)
        for name in (META_NAME, f"{SUMMARY_NAME}.json", f"{SUMMARY_NAME}.md"):
            (self.out / name).unlink(missing_ok=True)

    def _store_state(self) -> str:
        """``"match"``, ``"missing"``, ``"damaged"`` (recreated) or ``"other"`` (another map)."""
        import zarr

        if not self.path.exists():
            return "missing"
        try:
            group = zarr.open_group(self.path, mode="r")
            found = group.attrs.get("fingerprint")
            names = set(group.array_keys())
        except Exception:  # unreadable: recreate it
            return "damaged"
        if found is None:
            return "damaged"
        if found != self.fingerprint:
            return "other"
        return "match" if set(self._names()) <= names else "damaged"

    def _create_store(self) -> None:
        template = _template(self.arm, self.plan, self.fingerprint)
        encoding = {str(n): {"chunks": _chunks(self.plan, str(n))} for n in template.data_vars}
        try:
            template.to_zarr(self.path, mode="w", compute=False, encoding=encoding,
                             consolidated=False, zarr_format=3)  # fmt: skip
        except OSError as err:
            raise CapabilityMapError(f"cannot write {self.path}: {err.strerror or err}") from None

    @property
    def group(self) -> Any:
        """The open Zarr group (read and write)."""
        import zarr

        if self._group is None:
            self._group = zarr.open_group(self.path, mode="r+")
        return self._group

    def _record_path(self, index: int) -> Path:
        return self.chunks_dir / f"{index:06d}.json"

    def chunk_fingerprint(self, index: int) -> str:
        """Fingerprint of chunk ``index``: the map's, the index and the voxel slices."""
        block = [[s.start, s.stop] for s in self.plan.block(index)]
        return integrity.fingerprint(self.fingerprint, int(index), block)

    def record(self, index: int) -> dict[str, Any] | None:
        """The record of chunk ``index`` if it parses and carries the expected fingerprint."""
        rec = _read_json(self._record_path(index))
        if rec is None or rec.get("fingerprint") != self.chunk_fingerprint(index):
            return None
        return rec

    def read_chunk(self, index: int) -> dict[str, NDArray[np.generic]]:
        """The arrays of chunk ``index`` as stored."""
        block = self.plan.block(index)
        return {name: np.asarray(self.group[name][block]) for name in self._names()}

    def is_done(self, index: int) -> bool:
        """Whether chunk ``index`` is written, recorded and verified against its record."""
        rec = self.record(index)
        if rec is None:
            return False
        try:
            stored = self.read_chunk(index)
        except Exception:  # an undecodable chunk is recomputed
            return False
        return bool(_digest(stored) == rec.get("digest"))

    def write(self, result: ChunkResult) -> None:
        """Write the chunk's arrays into its region, then its record (atomically)."""
        try:
            for name in self._names():
                self.group[name][result.block] = result.arrays[name]
        except OSError as err:
            raise CapabilityMapError(f"cannot write {self.path}: {err.strerror or err}") from None
        rec = {"index": result.index, "fingerprint": self.chunk_fingerprint(result.index),
               "digest": _digest(result.arrays), "counts": result.counts,
               "seconds": result.seconds, "solver_seconds": result.solver_seconds}  # fmt: skip
        integrity.atomic_write_text(self._record_path(result.index), json.dumps(rec) + "\n")

    def totals(self) -> dict[str, float]:
        """Sums of every record's counts and seconds (only valid records)."""
        sums: dict[str, float] = dict.fromkeys((*COUNTS, "seconds", "solver_seconds", "chunks"), 0)
        for i in range(self.plan.n_chunks):
            rec = self.record(i)
            if rec is None:
                continue
            for k in COUNTS:
                sums[k] += int(rec["counts"][k])
            sums["seconds"] += float(rec["seconds"])
            sums["solver_seconds"] += float(rec.get("solver_seconds", 0.0))
            sums["chunks"] += 1
        return sums

    def finish(self, summary: Mapping[str, Any], markdown: str) -> None:
        """Mark the store complete and write the summary files."""
        import zarr

        self.group.attrs.update({"complete": True, "summary": dict(summary)})
        self._group = None
        zarr.open_group(self.path, mode="r")  # re-read: the attributes parse
        integrity.atomic_write_text(
            self.out / f"{SUMMARY_NAME}.json", json.dumps(summary, indent=2) + "\n"
        )
        integrity.atomic_write_text(self.out / f"{SUMMARY_NAME}.md", markdown)

    def _names(self) -> list[str]:
        names = [n for n in VARIABLES if n != "direction_reachable"]
        return names + (["direction_reachable"] if self.plan.orientations.directions is not None
                        else [])  # fmt: skip

    def close(self) -> None:
        """Release the lock."""
        self._group = None
        self._lock.release()

    def __enter__(self) -> MapStore:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:  # fmt: skip
        self.close()


def _chunks(plan: MapPlan, name: str) -> tuple[int, ...]:
    b = plan.chunk_voxels
    dims = VARIABLES[name][0]
    last = {"orientation": len(plan.orientations), "direction": plan.orientations.n_directions}
    return tuple(last.get(d, b) for d in dims)


def _template(arm: Arm, plan: MapPlan, fingerprint: str) -> xr.Dataset:
    """The map as a lazy Dataset (dask zeros): only its metadata and coordinates get written."""
    import dask.array as da
    import xarray as xr

    grid, oset = plan.grid, plan.orientations
    m = len(oset)
    sizes = {"x": grid.side, "y": grid.side, "z": grid.side, "orientation": m,
             "direction": oset.n_directions}  # fmt: skip
    data_vars = {}
    for name, (dims, dtype, description) in VARIABLES.items():
        if "direction" in dims and oset.directions is None:
            continue
        shape = tuple(sizes[d] for d in dims)
        data = da.zeros(shape, dtype=dtype, chunks=_chunks(plan, name))
        var_attrs = {"description": description}
        if "measure" in name:
            var_attrs["units"] = "rad"
        data_vars[name] = xr.Variable(dims, data, attrs=var_attrs)
    coords: dict[str, Any] = {
        "x": ("x", grid.axis(0), {"units": "m", "description": "voxel centre, root frame"}),
        "y": ("y", grid.axis(1), {"units": "m", "description": "voxel centre, root frame"}),
        "z": ("z", grid.axis(2), {"units": "m", "description": "voxel centre, root frame"}),
        "orientation": ("orientation", np.arange(m, dtype=np.int64)),
    }
    quat_attrs = {"description": "hand orientation (x, y, z, w), w >= 0"}
    approach_attrs = {"description": "approach axis in the root frame, R a"}
    for k, c in enumerate("xyzw"):
        coords[f"quat_{c}"] = ("orientation", oset.quaternions[:, k], quat_attrs)
    for k, c in enumerate("xyz"):
        coords[f"approach_{c}"] = ("orientation", oset.approach[:, k], approach_attrs)
    if oset.directions is not None and oset.direction_index is not None:
        coords["direction"] = ("direction", np.arange(oset.n_directions, dtype=np.int64))
        for k, c in enumerate("xyz"):
            coords[f"direction_{c}"] = ("direction", oset.directions[:, k])
        coords["orientation_direction"] = ("orientation", oset.direction_index)
        coords["orientation_roll"] = ("orientation", np.asarray(oset.roll), {"units": "rad"})
    attrs: dict[str, Any] = {
        "title": f"exact capability map of {arm.name}",
        "model": arm.name, "model_source": str(arm.source), "root_frame": arm.root_frame,
        "tip_frame": arm.tip_frame, "resolution_m": grid.resolution,
        "orientation_set": plan.spec.describe(), "orientation_set_kind": oset.kind,
        "n_orientations": m, "directions": plan.spec.directions or 0,
        "rolls": plan.spec.rolls or 0, "approach_axis_in_tip": oset.axis.tolist(),
        "shoulder_centre_m": grid.origin.tolist(), "reach_min_m": plan.reach_min,
        "reach_max_m": plan.reach_max, "wrist_centre_in_tip_m": plan.wrist_offset.tolist(),
        "tip_distance_range_m": [grid.r_min, grid.r_max],
        "chunk_voxels": plan.chunk_voxels, "fingerprint": fingerprint,
        "spec": json.dumps(plan.spec.as_dict()), "versions": versions(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "conventions": "cell target = voxel centre (x, y, z) with rotation of quat_*; poses "
                       "are transform_tip_to_root; reachable = non-empty feasible swivel set "
                       "of arm_ik.analytic.swivel_partition",
        "complete": False,
    }  # fmt: skip
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


# --------------------------------------------------------------------------- reading


def load(path: str | Path, *, allow_incomplete: bool = False) -> xr.Dataset:
    """Open a capability map lazily (xarray over Zarr).

    Args:
        path: the output directory or its ``capmap.zarr``.
        allow_incomplete: open a map whose run has not finished (unwritten cells read as
            unreachable, their ``swivel_measure`` as NaN).

    Raises:
        CapabilityMapError: no map there, or (unless ``allow_incomplete``) an unfinished one.
    """
    import xarray as xr

    p = Path(path)
    if (p / MAP_NAME).is_dir():
        p = p / MAP_NAME
    try:
        ds = xr.open_zarr(p, consolidated=False, zarr_format=3)
    except Exception as err:  # any failure to open: one message
        raise CapabilityMapError(f"no readable capability map at {path} ({err})") from None
    if "reachable" not in ds or "fingerprint" not in ds.attrs:
        raise CapabilityMapError(f"{path} is a Zarr store but not a capability map")
    for name in list(ds.coords):
        ds[name].load()  # 1-D and small (quaternions, approach axes): keep them in memory
    if not allow_incomplete and not ds.attrs.get("complete", False):
        raise CapabilityMapError(
            f"the capability map at {path} is incomplete (its run was interrupted); rerun the "
            "same arm-ik capmap command to resume it, or pass allow_incomplete=True"
        )
    return ds


def cell_pose(ds: xr.Dataset, ix: int, iy: int, iz: int, io: int) -> NDArray[np.float64]:
    """The target ``transform_tip_to_root`` (4, 4) of cell ``(ix, iy, iz, io)`` of a map.

    Exactly the pose the map was computed for: the voxel centre and the rotation of the
    stored quaternion (:func:`~arm_ik.capability.orientations.quaternion_to_matrix`).
    """
    idx = {"x": ix, "y": iy, "z": iz, "orientation": io}
    for dim, i in idx.items():
        n = ds.sizes[dim]
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n:
            raise InvalidInputError(f"i{dim[0]}" if dim != "orientation" else "io",
                                    f"an index in 0..{n - 1}", repr(i))  # fmt: skip
    quat = np.array([float(ds[f"quat_{c}"].values[io]) for c in "xyzw"])
    pose = np.eye(4)
    pose[:3, :3] = quaternion_to_matrix(quat[None])[0]
    pose[:3, 3] = [float(ds[d].values[idx[d]]) for d in "xyz"]
    return pose


# --------------------------------------------------------------------------- private helpers


def _digest(arrays: Mapping[str, NDArray[np.generic]]) -> str:
    items: list[Any] = []
    for name in sorted(arrays):
        items += [name, np.asarray(arrays[name])]
    return integrity.fingerprint(*items)


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def _differences(old: Mapping[str, Any], new: Mapping[str, Any], prefix: str = "") -> list[str]:
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            out += _differences(a, b, f"{prefix}{key}.")
        elif json.dumps(a, sort_keys=True) != json.dumps(b, sort_keys=True):
            out.append(f"{prefix}{key}")
    return out
