"""Capability maps (arm_ik.capability): exact cells, layout, resume and integrity, bad input, CLI.

Every map here is small (0.2 m voxels, a few orientations) and written with the real xarray
and zarr; the cells are checked against the exact solver called directly at ``cell_pose``.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import zarr

import arm_ik.capability.tasks as capmap_tasks
from arm_ik import load_arm
from arm_ik.analytic import srs_geometry, swivel_partition
from arm_ik.capability import (
    CapabilityMapError,
    MapSpec,
    build_map,
    cell_pose,
    load,
    plan_map,
)
from arm_ik.capability.grid import VoxelGrid
from arm_ik.capability.orientations import (
    approach_axis,
    covering_bound,
    fibonacci_sphere,
    matrix_to_quaternion,
    quaternion_to_matrix,
    super_fibonacci,
    zacharias,
)
from arm_ik.capability.sampled import compare_sampled_maps
from arm_ik.capability.store import MapStore
from arm_ik.capability.validate import (
    check_completeness,
    check_soundness,
    diagnose,
    orientation_uniformity,
    sample_cells,
    smallest_limit_violation,
)
from arm_ik.catalog import models_dir
from arm_ik.cli import main
from arm_ik.exceptions import InvalidInputError, OutputError, OutputInUseError
from arm_ik.sweep import integrity
from arm_ik.sweep.targets import so3_orientations

SPECS = {
    "human-so3": MapSpec(model="human-left", resolution=0.2, orientations=8, chunk_voxels=3),
    "human-zacharias": MapSpec(
        model="human-left", resolution=0.2, orientations=None, directions=6, rolls=3, chunk_voxels=4
    ),
    "paper-so3": MapSpec(model="paper", resolution=0.15, orientations=6, chunk_voxels=4),
}
CELL_VARIABLES = ("reachable", "swivel_measure", "n_branches")


@pytest.fixture(scope="module")
def maps(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("capmaps")
    out = {}
    for name, spec in SPECS.items():
        build_map(load_arm(spec.model), spec, root / name, progress=False)
        out[name] = root / name
    return out


def _arrays(path: Path) -> dict[str, np.ndarray]:
    ds = load(path)
    return {str(k): np.asarray(v.values) for k, v in ds.data_vars.items()}


# --------------------------------------------------------------------------- exact cells


@pytest.mark.parametrize("name", SPECS)
def test_every_cell_is_the_exact_solver_at_cell_pose(maps: dict[str, Path], name: str) -> None:
    spec = SPECS[name]
    arm = load_arm(spec.model)
    ds = load(maps[name])
    reach = np.asarray(ds["reachable"].values)
    cells = np.argwhere(np.ones(reach.shape, dtype=bool))
    poses = np.stack([cell_pose(ds, *(int(v) for v in c)) for c in cells])
    part = swivel_partition(arm, poses)
    shape = reach.shape
    assert np.array_equal(part.feasible.reshape(shape), reach), f"{name=}"
    measure = part.measure.reshape(shape).astype(np.float32)
    assert np.array_equal(measure, ds["swivel_measure"].values), f"{name=}"
    assert np.array_equal(part.n_branches.reshape(shape), ds["n_branches"].values), f"{name=}"
    assert 0.05 < reach.mean() < 0.9, f"{name=}: a map with both kinds of cells"
    assert (measure[reach] >= 0).all() and (measure <= 2 * math.pi).all(), f"{name=}"


@pytest.mark.parametrize("name", SPECS)
def test_voxel_variables_follow_from_the_cells(maps: dict[str, Path], name: str) -> None:
    a = _arrays(maps[name])
    reach, measure = a["reachable"], a["swivel_measure"]
    if "direction_reachable" in a:
        k = a["direction_reachable"].shape[-1]
        per_dir = reach.reshape(*reach.shape[:3], k, -1).any(axis=-1)
        assert np.array_equal(per_dir, a["direction_reachable"]), f"{name=}"
        index = per_dir.mean(axis=-1)
    else:
        index = reach.mean(axis=-1)
    assert np.array_equal(index.astype(np.float32), a["reachability_index"]), f"{name=}"
    mean = measure.mean(axis=-1, dtype=np.float64).astype(np.float32)
    assert np.array_equal(mean, a["swivel_measure_mean"]), f"{name=}"
    assert np.array_equal(measure.max(axis=-1), a["swivel_measure_max"]), f"{name=}"
    assert not reach[~a["in_reach"]].any(), f"{name=}: voxels out of reach hold no reachable cell"


def test_a_world_frame_arm_gives_the_same_map_in_its_root_frame(
    maps: dict[str, Path], tmp_path: Path
) -> None:
    arm = load_arm("human-left", frame="world")
    assert arm.base is not None and not np.allclose(arm.base, np.eye(4))
    build_map(arm, SPECS["human-so3"], tmp_path / "world", progress=False)
    ref, got = _arrays(maps["human-so3"]), _arrays(tmp_path / "world")
    assert all(ref[k].tobytes() == got[k].tobytes() for k in ref)
    assert load(tmp_path / "world").attrs["root_frame"] == "left_clavicle"


def test_voxels_out_of_reach_are_unreachable_everywhere_in_their_cube(
    rng: np.random.Generator,
) -> None:
    arm = load_arm("human-left")
    grid = VoxelGrid.around(srs_geometry(arm), 0.2)
    centres = grid.centres((slice(None),) * 3).reshape(-1, 3)
    out = centres[~grid.in_reach(centres)]
    assert 0 < len(out) < len(centres)
    n = 4000
    points = out[rng.integers(0, len(out), n)] + rng.uniform(-0.1, 0.1, (n, 3))
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = quaternion_to_matrix(matrix_to_quaternion(so3_orientations(64)))[
        rng.integers(0, 64, n)]  # fmt: skip
    poses[:, :3, 3] = points
    assert not swivel_partition(arm, poses).feasible.any()
    # The grid is the smallest holding every cube that meets the reach ball.
    beyond = grid.origin + np.array([(grid.half + 1) * grid.resolution, 0.0, 0.0])
    assert (grid.half + 0.5) * grid.resolution > grid.r_max
    assert not grid.in_reach(beyond[None])[0]
    assert grid.in_reach(grid.origin[None] + [[grid.half * grid.resolution, 0, 0]])[0]


# --------------------------------------------------------------------------- orientations


def test_quaternions_round_trip_and_match_pinocchio(rng: np.random.Generator) -> None:
    rot = np.stack([pin.Quaternion(*q).normalized().toRotationMatrix()
                    for q in rng.normal(size=(500, 4))])  # fmt: skip
    rot[:4] = [np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])]
    quat = matrix_to_quaternion(rot)
    assert np.allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-15)
    assert (quat[:, 3] >= 0).all()
    assert np.allclose(quaternion_to_matrix(quat), rot, atol=2e-15)
    ref = np.array([pin.Quaternion(r).coeffs() for r in rot])
    ref *= np.where(ref[:, 3:] < 0, -1.0, 1.0)
    assert np.allclose(quat[4:], ref[4:], atol=1e-15)


def test_super_fibonacci_reuses_the_sweep_set_and_covers_so3() -> None:
    axis = approach_axis(load_arm("human-left"))
    assert np.allclose(axis, [0, -1, 0], atol=1e-12), "the forearm at q = 0 is −y of left_hand"
    oset = super_fibonacci(200, axis)
    assert np.allclose(oset.rotations, so3_orientations(200), atol=2e-15)
    assert np.allclose(oset.approach, oset.rotations @ axis)
    u = orientation_uniformity(oset, probes=20000, seed=1)
    assert u.bound == pytest.approx(covering_bound(200))
    assert math.radians(26) < u.bound < u.covering_radius < 1.6 * u.bound
    assert u.covering_radius < 0.8 * u.random_covering_radius
    assert 0.6 < u.smallest_cell < 1.0 < u.largest_cell < 1.5, "near-equal orientation bins"


def test_zacharias_sets_point_the_approach_axis_at_each_direction() -> None:
    axis = np.array([0.0, -1.0, 0.0])
    oset = zacharias(12, 5, axis)
    assert len(oset) == 60 and oset.n_directions == 12
    dirs = fibonacci_sphere(12)
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0)
    assert np.allclose(oset.approach, dirs[oset.direction_index], atol=1e-14)
    assert oset.roll is not None and np.allclose(oset.roll[:5], 2 * np.pi * np.arange(5) / 5)
    # Consecutive rolls about one direction differ by a rotation of 2π/5 about it.
    r0, r1 = oset.rotations[0], oset.rotations[1]
    angle = math.acos(np.clip((np.trace(r1 @ r0.T) - 1) / 2, -1, 1))
    assert angle == pytest.approx(2 * math.pi / 5, abs=1e-12)


# --------------------------------------------------------------------------- the dataset


def test_dataset_layout_coordinates_and_attributes(maps: dict[str, Path]) -> None:
    path = maps["human-so3"]
    ds = load(path / "capmap.zarr")
    plan = plan_map(load_arm("human-left"), SPECS["human-so3"])
    side, m = plan.grid.side, 8
    assert dict(ds.sizes) == {"x": side, "y": side, "z": side, "orientation": m}
    assert ds["reachable"].dims == ("x", "y", "z", "orientation")
    for k, d in enumerate("xyz"):
        assert np.array_equal(ds[d].values, plan.grid.axis(k)) and ds[d].attrs["units"] == "m"
        assert ds[d].values[plan.grid.half] == plan.grid.origin[k], "shoulder is a voxel centre"
    quat = np.stack([ds[f"quat_{c}"].values for c in "xyzw"], axis=1)
    assert np.allclose(np.linalg.norm(quat, axis=1), 1.0) and (quat[:, 3] >= 0).all()
    assert ds["swivel_measure"].attrs["units"] == "rad"
    attrs = ds.attrs
    assert attrs["model"] == "human-left" and attrs["resolution_m"] == 0.2
    assert attrs["orientation_set"] == "8 super-fibonacci" and attrs["complete"] is True
    assert {"xarray", "zarr", "numpy", "pin", "arm-ik"} <= set(attrs["versions"])
    assert attrs["summary"]["cells"] == side**3 * m
    group = zarr.open_group(path / "capmap.zarr", mode="r")
    assert group.metadata.zarr_format == 3
    assert group["reachable"].chunks == (3, 3, 3, m)
    assert group["reachability_index"].chunks == (3, 3, 3)
    pose = cell_pose(ds, 1, 2, 3, 4)
    assert np.allclose(pose[:3, 3], [ds.x.values[1], ds.y.values[2], ds.z.values[3]], atol=0)
    assert np.array_equal(pose[:3, :3], plan.orientations.rotations[4])
    with pytest.raises(InvalidInputError, match="io"):
        cell_pose(ds, 0, 0, 0, m)


def test_summary_counts_and_one_line(maps: dict[str, Path]) -> None:
    summary = json.loads((maps["human-so3"] / "capmap_summary.json").read_text())
    a = _arrays(maps["human-so3"])
    assert summary["cells_reachable"] == int(a["reachable"].sum())
    assert summary["voxels_in_reach"] == int(a["in_reach"].sum())
    assert summary["voxels_reachable"] == int((a["reachability_index"] > 0).sum())
    assert summary["cells_solved"] < summary["cells"], "cells out of reach are not solved"
    assert summary["reachable_fraction"] == pytest.approx(a["reachable"].mean())


# --------------------------------------------------------------------------- resume, integrity


def test_interrupted_map_resumes_to_the_same_map(
    maps: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    spec = SPECS["human-so3"]
    arm = load_arm(spec.model)
    calls = {"n": 0}
    real = capmap_tasks.compute_chunk

    def flaky(*args: object, **kwargs: object) -> object:
        calls["n"] += 1
        if calls["n"] == 6:
            raise KeyboardInterrupt
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(capmap_tasks, "compute_chunk", flaky)
    with pytest.raises(KeyboardInterrupt):
        build_map(arm, spec, tmp_path / "m", progress=False)
    with pytest.raises(CapabilityMapError, match="incomplete"):
        load(tmp_path / "m")
    partial = load(tmp_path / "m", allow_incomplete=True)
    assert np.isnan(partial["swivel_measure_mean"].values).any(), "unwritten voxels read NaN"
    monkeypatch.setattr(capmap_tasks, "compute_chunk", real)
    summary = build_map(arm, spec, tmp_path / "m", progress=False)
    assert summary.chunks_computed == 27 - 5 and "5 of 27 chunks resumed" in summary.line()
    ref, got = _arrays(maps["human-so3"]), _arrays(tmp_path / "m")
    assert all(ref[k].tobytes() == got[k].tobytes() for k in ref)


def test_a_record_left_half_written_by_a_dead_worker_is_removed(
    maps: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A worker killed while it writes a chunk record leaves that record's temporary file (the
    # chunk is then computed by another worker). Seen once in CI, where test_cluster_maps kills
    # a busy worker: the finished map kept ".000009.json.<pid>-<hex>.tmp". Here the dead
    # writer's file appears mid-run, after the store was opened (which removes older ones).
    spec = SPECS["human-so3"]
    arm = load_arm(spec.model)
    out = tmp_path / "m"
    real = capmap_tasks.compute_chunk
    left = out / "capmap_chunks" / f".000003.json.999999-dead0000{integrity.TMP_SUFFIX}"

    def dying_writer(*args: object, **kwargs: object) -> object:
        if not left.exists():
            left.write_text('{"index": 3')  # cut off mid-write
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(capmap_tasks, "compute_chunk", dying_writer)
    summary = build_map(arm, spec, out, progress=False)
    assert summary.chunks_computed == 27
    assert not list(out.rglob(f"*{integrity.TMP_SUFFIX}")), "temporary files left"
    ref, got = _arrays(maps["human-so3"]), _arrays(out)
    assert all(ref[k].tobytes() == got[k].tobytes() for k in ref)


def test_damaged_or_foreign_chunks_are_recomputed(maps: dict[str, Path], tmp_path: Path) -> None:
    spec = SPECS["human-so3"]
    out = tmp_path / "m"
    shutil.copytree(maps["human-so3"], out)
    store = out / "capmap.zarr"
    # chunk 13 = (1, 1, 1): garbage bytes in its Zarr chunk of `reachable`
    (store / "reachable/c/1/1/1/0").write_bytes(b"not zstd")
    # chunk 0: its record deleted; chunk 1: a record of another chunk copied over it
    (out / "capmap_chunks/000000.json").unlink()
    shutil.copy(out / "capmap_chunks/000002.json", out / "capmap_chunks/000001.json")
    # chunk 26 = (2, 2, 2): valid data, but not what was computed
    group = zarr.open_group(store, mode="r+")
    block = group["n_branches"][6:7, 6:7, 6:7]
    group["n_branches"][6:7, 6:7, 6:7] = block + 1
    summary = build_map(load_arm(spec.model), spec, out, progress=False)
    assert summary.chunks_computed == 4, summary.line()
    ref, got = _arrays(maps["human-so3"]), _arrays(out)
    assert all(ref[k].tobytes() == got[k].tobytes() for k in ref)


def test_a_damaged_store_is_rebuilt(maps: dict[str, Path], tmp_path: Path) -> None:
    spec = SPECS["paper-so3"]
    out = tmp_path / "m"
    shutil.copytree(maps["paper-so3"], out)
    (out / "capmap.zarr/zarr.json").write_text("{ not json")
    with pytest.raises(CapabilityMapError, match="no readable capability map"):
        load(out)
    summary = build_map(load_arm(spec.model), spec, out, progress=False)
    assert summary.chunks_computed == summary.chunks == 8
    ref, got = _arrays(maps["paper-so3"]), _arrays(out)
    assert all(ref[k].tobytes() == got[k].tobytes() for k in ref)


def test_other_settings_are_refused_unless_overwrite(maps: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "m"
    shutil.copytree(maps["human-so3"], out)
    other = MapSpec(model="human-left", resolution=0.25, orientations=8, chunk_voxels=3)
    arm = load_arm("human-left")
    with pytest.raises(CapabilityMapError, match=r"other settings \(.*spec.resolution"):
        build_map(arm, other, out, progress=False)
    assert load(out).attrs["resolution_m"] == 0.2, "the old map is untouched"
    (out / "capmap.json").unlink()  # the store alone still tells: refused too
    with pytest.raises(CapabilityMapError, match="its fingerprint differs"):
        build_map(arm, other, out, progress=False)
    summary = build_map(arm, other, out, overwrite=True, progress=False)
    assert summary.chunks_computed == summary.chunks and load(out).attrs["resolution_m"] == 0.25


def test_a_locked_directory_is_refused(maps: dict[str, Path], tmp_path: Path) -> None:
    spec = SPECS["paper-so3"]
    arm = load_arm(spec.model)
    with MapStore.open(tmp_path / "m", arm, plan_map(arm, spec)):
        with pytest.raises(OutputInUseError, match="in use by process"):
            build_map(arm, spec, tmp_path / "m", progress=False)
    assert not (tmp_path / "m/.arm-ik.lock").exists()


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "kwargs",
    [
        {"resolution": 0.0}, {"resolution": -0.05}, {"resolution": math.nan},
        {"resolution": math.inf}, {"resolution": True}, {"resolution": "0.05"},
        {"orientations": 0}, {"orientations": -3}, {"orientations": 2.5},
        {"orientations": None, "directions": 10}, {"orientations": None, "rolls": 4},
        {"orientations": 10, "directions": 10, "rolls": 4},
        {"orientations": None, "directions": 0, "rolls": 4}, {"chunk_voxels": 0},
    ],
)  # fmt: skip
def test_bad_specs_are_refused(kwargs: dict[str, object]) -> None:
    with pytest.raises(InvalidInputError):
        MapSpec(**kwargs)  # type: ignore[arg-type]


def _non_srs_model(tmp_path: Path) -> Path:
    text = (models_dir() / "paper_arm.toml").read_text()
    moved = text.replace('name = "wrist_2"\ntheta_offset = 0\nd = 0\na = 0',
                         'name = "wrist_2"\ntheta_offset = 0\nd = 0\na = 3')  # fmt: skip
    assert moved != text
    path = tmp_path / "offset_wrist.toml"
    path.write_text(moved)
    return path


def test_unaffordable_or_non_srs_maps_are_refused_before_writing(tmp_path: Path) -> None:
    arm = load_arm("human-left")
    with pytest.raises(OutputError, match=r"too large.*TiB of disk"):
        build_map(arm, MapSpec(resolution=2e-4), tmp_path / "fine")
    with pytest.raises(OutputError, match=r"1,000,000,000 orientations.*GiB of memory"):
        build_map(arm, MapSpec(resolution=0.5, orientations=10**9), tmp_path / "many")
    with pytest.raises(CapabilityMapError, match="need the exact S-R-S solver"):
        build_map(load_arm(_non_srs_model(tmp_path)), MapSpec(), tmp_path / "bent")
    with pytest.raises(InvalidInputError, match="cluster"):
        build_map(arm, MapSpec(), tmp_path / "w", cluster=2)  # type: ignore[arg-type]
    assert not any(tmp_path.glob("*/capmap.json")), "nothing was written"


def _one_line_error(capsys: pytest.CaptureFixture[str], *words: str) -> None:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for word in words:
        assert word in err, f"{word=} missing from {err!r}"


def test_cli_end_to_end_resume_and_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "cm"
    args = ["capmap", "--model", "paper", "--resolution", "0.15", "--orientations", "6",
            "--chunk-voxels", "4", "--out", str(out), "--no-progress",
            "--workers", "1"]  # fmt: skip
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("capmap paper 0.15 m × 6 super-fibonacci: 343 voxels")
    assert "cells/s" in printed and "plots: capmap_slices.png" in printed
    for stem in ("capmap_slices", "capmap_3d", "capmap_histogram", "capmap_sphere"):
        for ext in ("png", "svg"):
            assert (out / "plots" / f"{stem}.{ext}").stat().st_size > 5000, f"{stem}.{ext}"
    assert main([*args, "--sphere-at", "0.2", "0", "0"]) == 0
    assert "8 of 8 chunks resumed" in capsys.readouterr().out
    assert main([*args, "--sphere-at", "5", "0", "0"]) == 2
    _one_line_error(capsys, "--sphere-at", "within the grid")
    # Checked on the plan's grid before the map is computed (a NaN was a ValueError traceback
    # once the map was built): a new OUT stays without a map.
    fresh = [*args[:-5], "--out", str(tmp_path / "fresh"), "--no-progress", "--workers", "1"]
    for point, word in ((("5", "0", "0"), "within the grid"), (("0", "0", "nan"), "finite")):
        assert main([*fresh, "--sphere-at", *point]) == 2
        _one_line_error(capsys, "--sphere-at", word)
        assert not (tmp_path / "fresh" / "capmap.zarr").exists()
    bad = {
        "--resolution 0": ("resolution", "> 0"),
        "--orientations 0": ("orientations", ">= 1"),
        "--directions 4": ("--rolls",),
        "--orientations 8 --directions 4 --rolls 2": ("either",),
        "--resolution 0.0002": ("too large", "TiB"),
        "--resolution 0.2": ("other settings", "--overwrite"),
        # (checked before the population file is read)
        f"--population {tmp_path / 'any.csv'} --sphere-at 0 0 0": ("--sphere-at", "--population"),
    }
    base = ["capmap", "--model", "paper", "--out", str(out), "--no-plots", "--no-progress",
            "--workers", "1"]  # fmt: skip
    for extra, words in bad.items():
        assert main([*base, *extra.split()]) == 2, extra
        _one_line_error(capsys, *words)
    assert main([*base, "--model", str(_non_srs_model(tmp_path))]) == 2
    _one_line_error(capsys, "exact S-R-S solver", "not S-R-S")


# --------------------------------------------------------------------------- validation


def test_soundness_and_completeness_on_a_small_map(maps: dict[str, Path]) -> None:
    arm = load_arm("human-left")
    ds = load(maps["human-so3"])
    sound = check_soundness(arm, ds, 100, seed=3)
    assert len(sound.cells) == 100 and sound.success.all(), sound.failures
    assert sound.position_error.max() <= 1e-10 and sound.orientation_error.max() <= 1e-10
    complete = check_completeness(arm, ds, 12, seed=3, time_budget=0.002)
    assert len(complete.cells) == 12 and not complete.success.any() and not complete.bugs
    reach = np.asarray(ds["reachable"].values)
    assert reach[tuple(sound.cells.T)].all() and not reach[tuple(complete.cells.T)].any()
    again = sample_cells(ds, 100, kind="reachable", seed=3)
    assert np.array_equal(again, sound.cells) and len(np.unique(again, axis=0)) == 100


def test_a_reached_unreachable_cell_is_diagnosed(maps: dict[str, Path]) -> None:
    arm = load_arm("human-left")
    ds = load(maps["human-so3"])
    cell = sample_cells(ds, 1, kind="unreachable", seed=5)[0]
    q = arm.q_mid  # any configuration within the limits: FK(q) is reachable by construction
    d = diagnose(arm, ds, cell, q, 1e-6, 1e-6, samples=2001)
    assert d.reached_pose_feasible and d.violation > 1e-3 and d.joints and d.explained
    violation, joints = smallest_limit_violation(arm, arm.fk(q), samples=2001)
    assert violation == 0.0 and joints == ()


def test_sampled_maps_at_equal_time() -> None:
    arm = load_arm("human-left")
    spec = MapSpec(model="human-left", resolution=0.25, orientations=6)
    cmp = compare_sampled_maps(arm, spec, budget=0.4, fk_batch=5000, dls_batch=8)
    assert cmp.found("exact (this map)") == 1.0 and cmp.truly_reachable > 100
    assert 0 < cmp.found("FK-sampled (RM4D style)") <= 1.0 and cmp.fk_samples >= 5000
    assert cmp.dls_false == 0 and cmp.dls_cells > 0
    for seconds, found in cmp.curves.values():
        assert np.all(np.diff(seconds) >= 0) and np.all(np.diff(found) >= 0)
    from arm_ik.plots import plot_cells_found

    fig = plot_cells_found(cmp.curves, cmp.truly_reachable)
    ax = fig.axes[0]
    assert ax.get_xlabel().startswith("compute time [s]") and len(ax.get_lines()) == 3
    assert ax.get_ylabel() == "cells [% of the truly reachable cells]"


def test_plots_of_both_kinds_of_set(maps: dict[str, Path]) -> None:
    from arm_ik.plots import (
        plot_capability_slices,
        plot_orientation_sphere,
        plot_reachability_histogram,
    )

    for name in ("human-so3", "human-zacharias"):
        ds = load(maps[name])
        fig = plot_capability_slices(ds)
        labels = [ax.get_xlabel() for ax in fig.axes if ax.get_xlabel()]
        assert "x − shoulder [m]" in labels and "y − shoulder [m]" in labels, name
        hist = plot_reachability_histogram(ds).axes[0]
        assert hist.get_xlabel().startswith("reachability index")
        sphere = plot_orientation_sphere(ds, (3, 2, 2))
        assert "voxel (3, 2, 2)" in sphere.texts[0].get_text() if sphere.texts else True
        assert any("azimuth" in ax.get_xlabel() for ax in sphere.axes), name


def test_import_stays_light() -> None:
    code = ("import sys, arm_ik.capability, arm_ik.cli; "
            "print(sorted(m for m in ('xarray', 'zarr', 'dask', 'matplotlib', 'scipy', 'tqdm') "
            "if m in sys.modules))")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)  # fmt: skip
    assert done.stdout.strip() == "[]", done.stdout
