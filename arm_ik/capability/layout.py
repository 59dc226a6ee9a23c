"""What a capability map holds, as an xarray Dataset: its layout, opening it, a cell's pose.

:func:`template` is the map before any chunk is computed — dims ``(x, y, z, orientation)``
(and ``direction`` for a Zacharias set), coordinates in metres in the arm's root frame, the
orientations as quaternions, attributes with the model, resolution, orientation set and
package versions — as lazy zeros chunked so that a chunk of the computation is exactly one
Zarr chunk of every variable (:func:`zarr_chunks`). :func:`load` opens a written map lazily;
:func:`cell_pose` gives the exact target of one cell, to re-check it with any solver.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import json
import platform
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.capability.compute import VARIABLES, MapPlan
from arm_ik.capability.orientations import quaternion_to_matrix
from arm_ik.capability.spec import CapabilityMapError
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm

if TYPE_CHECKING:
    import xarray as xr

MAP_NAME = "capmap.zarr"
"""The map's Zarr store in its output directory."""


def versions() -> dict[str, str | None]:
    """Versions of Python and of the packages that make a map."""
    found: dict[str, str | None] = {"python": platform.python_version()}
    for dist in ("arm-ik", "numpy", "pin", "numba", "xarray", "zarr", "dask"):
        try:
            found[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:  # pragma: no cover
            found[dist] = None
    return found


def zarr_chunks(plan: MapPlan, name: str) -> tuple[int, ...]:
    """Zarr chunk shape of variable ``name``: ``chunk_voxels`` per spatial axis, whole otherwise."""
    b = plan.chunk_voxels
    dims = VARIABLES[name][0]
    last = {"orientation": len(plan.orientations), "direction": plan.orientations.n_directions}
    return tuple(last.get(d, b) for d in dims)


def template(arm: Arm, plan: MapPlan, fingerprint: str) -> xr.Dataset:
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
        data = da.zeros(shape, dtype=dtype, chunks=zarr_chunks(plan, name))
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
