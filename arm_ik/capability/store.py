"""Writing capability maps: the output directory, a Zarr store, chunk records, resume.

The map's layout as a Dataset, and reading it back, are :mod:`arm_ik.capability.layout`.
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

import hashlib
import json
import shutil
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.capability.compute import (
    COUNTS,
    VARIABLES,
    ChunkResult,
    MapPlan,
)
from arm_ik.capability.layout import MAP_NAME, versions, zarr_chunks
from arm_ik.capability.layout import template as dataset_template
from arm_ik.capability.spec import CapabilityMapError
from arm_ik.model import Arm
from arm_ik.sweep import integrity

if TYPE_CHECKING:
    pass

META_NAME = "capmap.json"
CHUNKS_DIR = "capmap_chunks"
SUMMARY_NAME = "capmap_summary"
FORMAT = 1
"""Version of the layout; part of the fingerprint, so a change of layout never resumes."""
# --------------------------------------------------------------------------- identity


def map_identity(arm: Arm, plan: MapPlan, extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Everything that determines the map's values and layout, as JSON values.

    ``extra`` (e.g. a population row: its name and segment lengths) is added under
    ``"extra"`` when given, so a map made for it is told apart from any other; without it the
    identity (and the fingerprint) is what it always was.
    """
    oset = plan.orientations
    identity = {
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
    if extra is not None:
        identity["extra"] = json.loads(json.dumps(dict(extra)))
    return identity


# --------------------------------------------------------------------------- the store


class MapStore:
    """The output directory of one map, locked while open (``with MapStore.open(...)``).

    Use :meth:`open`; then :meth:`is_done` / :meth:`write` per chunk and :meth:`finish`.
    """

    def __init__(self, out_dir: Path, arm: Arm, plan: MapPlan, lock: integrity.OutputLock,
                 extra: Mapping[str, Any] | None = None) -> None:  # fmt: skip
        self.out = out_dir
        self.arm = arm
        self.plan = plan
        self.identity = map_identity(arm, plan, extra)
        self.fingerprint = integrity.fingerprint(self.identity)
        self._lock = lock
        self._group: Any = None

    @property
    def path(self) -> Path:
        """The Zarr store, ``out/capmap.zarr``."""
        return self.out / MAP_NAME

    @property
    def n_chunks(self) -> int:
        """Chunks of the map."""
        return self.plan.n_chunks

    @property
    def chunks_dir(self) -> Path:
        """Where the chunk records are."""
        return self.out / CHUNKS_DIR

    @classmethod
    def open(cls, out_dir: str | Path, arm: Arm, plan: MapPlan, *, overwrite: bool = False,
             extra: Mapping[str, Any] | None = None) -> MapStore:  # fmt: skip
        """Lock ``out_dir``, check it holds this map or none, create the store if needed.

        ``extra`` is part of the map's identity (:func:`map_identity`).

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
            store = cls(out, arm, plan, lock, extra)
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
        self._remove_temporaries()  # left by a killed run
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

    def _remove_temporaries(self) -> None:
        """Delete the temporary files killed writers left (this store holds the lock)."""
        for d in (self.out, self.chunks_dir):
            integrity.remove_temporaries(d)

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
        template = dataset_template(self.arm, self.plan, self.fingerprint)
        encoding = {str(n): {"chunks": zarr_chunks(self.plan, str(n))} for n in template.data_vars}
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
        return record_path(self.out, index)

    def chunk_fingerprint(self, index: int) -> str:
        """Fingerprint of chunk ``index`` (:func:`chunk_fingerprint`)."""
        return chunk_fingerprint(self.fingerprint, self.plan, index)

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
        """Write the chunk's arrays into its region, then its record (see :func:`write_chunk`)."""
        write_chunk(self.out, self.plan, self.fingerprint, result, group=self.group)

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
        """Mark the store complete and write the summary files.

        Every chunk is done, so a temporary file left now is a dead writer's (a worker killed
        while it wrote a chunk record, whose chunk another worker then wrote): it is removed,
        as :meth:`open` removes those of a killed run.
        """
        import zarr

        self._remove_temporaries()
        self.group.attrs.update({"complete": True, "summary": dict(summary)})
        self._group = None
        zarr.open_group(self.path, mode="r")  # re-read: the attributes parse
        integrity.atomic_write_text(
            self.out / f"{SUMMARY_NAME}.json", json.dumps(summary, indent=2) + "\n"
        )
        integrity.atomic_write_text(self.out / f"{SUMMARY_NAME}.md", markdown)

    def _names(self) -> list[str]:
        return variable_names(self.plan)

    def close(self) -> None:
        """Release the lock."""
        self._group = None
        self._lock.release()

    def __enter__(self) -> MapStore:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:  # fmt: skip
        self.close()


def variable_names(plan: MapPlan) -> list[str]:
    """The data variables a map of ``plan`` stores (``direction_reachable`` for Zacharias)."""
    names = [n for n in VARIABLES if n != "direction_reachable"]
    return names + (["direction_reachable"] if plan.orientations.directions is not None
                    else [])  # fmt: skip


def chunk_fingerprint(map_fingerprint: str, plan: MapPlan, index: int) -> str:
    """Fingerprint of chunk ``index``: the map's, the index and the voxel slices."""
    block = [[s.start, s.stop] for s in plan.block(index)]
    return integrity.fingerprint(map_fingerprint, int(index), block)


def record_path(out_dir: str | Path, index: int) -> Path:
    """The record file of chunk ``index`` in the output directory ``out_dir``."""
    return Path(out_dir) / CHUNKS_DIR / f"{int(index):06d}.json"


def write_chunk(out_dir: str | Path, plan: MapPlan, map_fingerprint: str, result: ChunkResult,
                *, group: Any = None) -> None:  # fmt: skip
    """Write a chunk's arrays into its region of ``out_dir/capmap.zarr``, then its record.

    What a worker runs, in this process or on a Dask worker: the region is exactly one Zarr
    chunk of every variable, so writers of different chunks never touch the same object; the
    record (the chunk's fingerprint and the SHA-256 of its arrays) is written atomically after
    the data, so a chunk is never recorded before it is complete.

    Args:
        out_dir: the map's output directory (on a file system the workers share).
        plan: the map's plan.
        map_fingerprint: the map's fingerprint (``capmap.json``).
        result: the chunk.
        group: the store's open Zarr group (``None``: opened here).

    Raises:
        CapabilityMapError: the store cannot be written.
    """
    path = Path(out_dir) / MAP_NAME
    try:
        if group is None:
            import zarr

            group = zarr.open_group(path, mode="r+")
        for name in variable_names(plan):
            group[name][result.block] = result.arrays[name]
    except OSError as err:
        raise CapabilityMapError(f"cannot write {path}: {err.strerror or err}") from None
    rec = {"index": result.index,
           "fingerprint": chunk_fingerprint(map_fingerprint, plan, result.index),
           "digest": _digest(result.arrays), "counts": result.counts,
           "seconds": result.seconds, "solver_seconds": result.solver_seconds}  # fmt: skip
    integrity.atomic_write_text(record_path(out_dir, result.index), json.dumps(rec) + "\n")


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
