"""Target sets, sweeps (files, summaries, resume) and sweep plots, with tiny test solvers."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from tolerances import AGREEMENT

from arm_ik import SOLVERS, Arm, RawSolution, register_solver
from arm_ik.exceptions import InvalidInputError, SweepError, UnsupportedArmError
from arm_ik.plots import plot_sweep
from arm_ik.pose import rotation_angle
from arm_ik.sweep.config import SweepConfig, build_targets
from arm_ik.sweep.run import TIME_COLUMNS, run_sweep
from arm_ik.sweep.targets import (
    arm_reach,
    grid_side,
    grid_targets,
    joint_targets,
    so3_orientations,
)

PAPER_REACH = 0.45
"""Reach [m] of the paper arm: a3 + a4 = 0.20 + 0.25 (a straight elbow is outside 15°-160°)."""
MIN_ORIENTATION_SPREAD = 0.5
"""Smallest angle [rad] between two of 24 super-Fibonacci orientations."""
MAX_ORIENTATION_GAP = 1.5
"""Largest angle [rad] from a random rotation to the nearest of 24 orientations."""

_ORACLE: dict[bytes, np.ndarray] = {}
_CALLS = {"flaky": 0}
_FLAKY_INTERRUPT_AT = 3


def _key(pose: np.ndarray) -> bytes:
    return np.round(pose, 9).tobytes()


def _oracle(arm: Arm, targets: np.ndarray) -> RawSolution:
    """Returns the generating q of known targets and nothing (NaN) for the others."""
    n = targets.shape[0]
    q = np.array([_ORACLE.get(_key(t), np.full(7, np.nan)) for t in targets])
    return RawSolution(q, np.full(n, "ok"), np.full(n, 1e-5), np.ones(n, dtype=np.int64))


def _flaky(arm: Arm, targets: np.ndarray) -> RawSolution:
    """The oracle on every other target, q_mid beyond the limits elsewhere; interrupts once."""
    _CALLS["flaky"] += 1
    if _CALLS["flaky"] == _FLAKY_INTERRUPT_AT:
        raise KeyboardInterrupt
    raw = _oracle(arm, targets)
    q = raw.q.copy()
    q[1::2] = arm.q_mid
    q[1::2, 3] = arm.upper[3] + 0.25
    return RawSolution(q, raw.status, np.full(len(q), 2e-5), np.full(len(q), 3, dtype=np.int64))


def _picky(arm: Arm, targets: np.ndarray) -> RawSolution:
    raise UnsupportedArmError("picky", "it only handles other arms")


@pytest.fixture
def test_solvers(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Registers "oracle" and "flaky" for one test only."""
    monkeypatch.setitem(SOLVERS, "oracle", SOLVERS.get("oracle"))  # restored afterwards
    monkeypatch.setitem(SOLVERS, "flaky", SOLVERS.get("flaky"))
    monkeypatch.setitem(SOLVERS, "picky", SOLVERS.get("picky"))
    register_solver("picky", "refuses every arm")(_picky)
    register_solver("oracle", "generating q of joint targets")(_oracle)
    register_solver("flaky", "half oracle, half beyond the limits")(_flaky)
    _CALLS["flaky"] = _FLAKY_INTERRUPT_AT  # past the interrupt unless a test resets it
    yield
    _ORACLE.clear()


def _learn(arm: Arm, config: SweepConfig) -> None:
    for ts in build_targets(arm, config).values():
        for pose, q in zip(ts.poses, ts.q_source, strict=True):
            if np.isfinite(q).all():
                _ORACLE[_key(pose)] = q


# --------------------------------------------------------------------------- targets


def test_joint_targets_are_fk_of_q_within_limits(paper_arm: Arm) -> None:
    ts = joint_targets(paper_arm, 50, np.random.default_rng(7))
    assert paper_arm.within_limits(ts.q_source).all()
    assert np.abs(paper_arm.fk(ts.q_source) - ts.poses).max() < AGREEMENT.fk
    again = joint_targets(paper_arm, 50, np.random.default_rng(7))
    assert np.array_equal(ts.poses, again.poses)


def test_shoulder_and_reach_of_paper_arm(paper_arm: Arm) -> None:
    assert np.abs(paper_arm.shoulder_centre).max() < AGREEMENT.fk
    reach = arm_reach(paper_arm)
    assert 0.97 * PAPER_REACH < reach <= PAPER_REACH + AGREEMENT.fk, f"{reach=}"


def test_so3_orientations_are_spread(rng: np.random.Generator) -> None:
    rot = so3_orientations(24)
    assert np.abs(np.einsum("nji,njk->nik", rot, rot) - np.eye(3)).max() < AGREEMENT.fk
    pair = rotation_angle(np.einsum("aji,bjk->abik", rot, rot))
    np.fill_diagonal(pair, np.inf)
    assert pair.min() > MIN_ORIENTATION_SPREAD, f"{pair.min()=}"
    quat = rng.normal(size=(500, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    w, x, y, z = quat.T
    probes = np.stack(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    ).transpose(2, 0, 1)
    gap = rotation_angle(np.einsum("aji,bjk->abik", probes, rot)).min(axis=1).max()
    assert gap < MAX_ORIENTATION_GAP, f"{gap=}"


def test_grid_targets_cover_slices_and_beyond_reach(paper_arm: Arm) -> None:
    side, k = grid_side(2000, 8), 8
    assert side % 2 == 1 and (3 * side**2 - 3 * side + 1) * k <= 2000
    ts = grid_targets(paper_arm, side, k)
    assert len(ts) == (3 * side**2 - 3 * side + 1) * k
    assert ((ts.grid_index == 0).any(axis=1)).all()
    assert ts.distance.max() > PAPER_REACH and ts.distance.min() == 0.0
    assert set(ts.orientation_index.tolist()) == set(range(k))
    assert np.isnan(ts.q_source).all()
    cells = ts.grid_index[ts.orientation_index == 0]
    np.testing.assert_allclose(ts.poses[ts.orientation_index == 0, :3, 3], ts.spacing * cells)


@pytest.mark.parametrize("bad", [{"side": 4}, {"side": 1}, {"n_orientations": 0}])
def test_grid_targets_refuse_bad_sizes(paper_arm: Arm, bad: dict[str, int]) -> None:
    args = {"side": 5, "n_orientations": 4} | bad
    with pytest.raises(InvalidInputError):
        grid_targets(paper_arm, **args)


# --------------------------------------------------------------------------- sweeps


def _config(**kw: object) -> SweepConfig:
    base: dict[str, object] = {"solvers": ("oracle", "flaky"), "samples": 80, "part_size": 25,
                               "n_orientations": 4, "seed": 3}  # fmt: skip
    return SweepConfig(**(base | kw))  # type: ignore[arg-type]


def _recomputed(table_rows: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, float]:
    out = {"success_rate": float(np.mean(table_rows["success"][mask])), "n": int(mask.sum())}
    for err in ("position_error", "orientation_error"):
        v = table_rows[err][mask]
        for p, name in ((0.5, "p50"), (0.99, "p99"), (1.0, "max")):
            out[f"{err}_{name}"] = float(np.sort(v)[int(np.ceil(p * v.size)) - 1])
    out["time_per_target_p50_s"] = float(np.sort(table_rows["solve_time"][mask])[
        int(np.ceil(0.5 * mask.sum())) - 1])  # fmt: skip
    return out


def test_sweep_files_and_summary_match_table(
    paper_arm: Arm, tmp_path: Path, test_solvers: None
) -> None:
    config = _config()
    _learn(paper_arm, config)
    table = run_sweep(paper_arm, config, tmp_path)
    n_grid = len(build_targets(paper_arm, config)["grid"])
    assert table.num_rows == 2 * (80 + n_grid)
    files = {p.name for p in tmp_path.iterdir()}
    assert {"meta.json", "results.parquet", "targets.parquet", "summary.json",
            "summary.md"} <= files  # fmt: skip
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["model"]["urdf_sha256"] == hashlib.sha256(paper_arm.urdf.encode()).hexdigest()
    assert meta["model"]["dh_table"]["convention"] == "standard"
    assert meta["config"]["seed"] == 3 and "pinocchio" in meta["versions"] and meta["date"]

    rows = pq.read_table(tmp_path / "results.parquet").to_pydict()
    cols = {k: np.array(v) for k, v in rows.items()}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["model"] == "paper" and list(summary["solvers"]) == ["oracle", "flaky"]
    for solver, stats in summary["solvers"].items():
        for kind, by_set in stats["by_target_set"].items():
            mask = (cols["solver"] == solver) & (cols["target_set"] == kind)
            for field, value in _recomputed(cols, mask).items():
                got = by_set[field]
                if np.isinf(value):
                    assert got is None, f"{solver=} {kind=} {field=}"
                else:
                    assert got == pytest.approx(value, rel=AGREEMENT.summary), f"{solver=} {field=}"
    joint_oracle = (cols["solver"] == "oracle") & (cols["target_set"] == "joint")
    assert cols["success"][joint_oracle].all()
    assert (cols["position_error"][joint_oracle] < AGREEMENT.fk).all()
    grid_oracle = (cols["solver"] == "oracle") & (cols["target_set"] == "grid")
    assert not cols["success"][grid_oracle].any()
    assert np.isinf(cols["position_error"][grid_oracle]).all()
    assert set(cols["status"][grid_oracle]) == {"no_solution"}
    beyond = (cols["solver"] == "flaky") & (cols["target_set"] == "joint") & ~cols["success"]
    assert set(cols["status"][beyond]) == {"joint_limits"}
    np.testing.assert_allclose(cols["joint_limit_violation"][beyond], 0.25, rtol=1e-12)
    assert "| oracle | 80 | 100.0 % |" in (tmp_path / "summary.md").read_text()


def test_resumed_sweep_equals_uninterrupted(
    paper_arm: Arm, tmp_path: Path, test_solvers: None
) -> None:
    config = _config()
    _learn(paper_arm, config)
    whole = run_sweep(paper_arm, config, tmp_path / "whole")
    _CALLS["flaky"] = 0
    with pytest.raises(KeyboardInterrupt):
        run_sweep(paper_arm, config, tmp_path / "resumed")
    kept = sorted(p.name for p in (tmp_path / "resumed" / "parts").iterdir())
    assert kept and not any(p.endswith(".tmp") for p in kept)
    assert not (tmp_path / "resumed" / "results.parquet").exists()
    resumed = run_sweep(paper_arm, config, tmp_path / "resumed")
    assert resumed.column_names == whole.column_names
    for name in whole.column_names:
        if name in TIME_COLUMNS:
            continue
        a, b = (t.column(name).to_numpy(zero_copy_only=False) for t in (resumed, whole))
        same = np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
        assert same, f"column {name=} differs after resuming"
    again = json.loads((tmp_path / "resumed" / "summary.json").read_text())
    first = json.loads((tmp_path / "whole" / "summary.json").read_text())
    for solver in first["solvers"]:
        assert again["solvers"][solver]["success_rate"] == first["solvers"][solver][
            "success_rate"], f"{solver=}"  # fmt: skip


def test_sweep_refuses_to_resume_other_settings(
    paper_arm: Arm, tmp_path: Path, test_solvers: None
) -> None:
    run_sweep(paper_arm, _config(targets=("joint",)), tmp_path)
    with pytest.raises(SweepError, match=r"config\.seed"):
        run_sweep(paper_arm, _config(targets=("joint",), seed=4), tmp_path)


@pytest.mark.parametrize(
    "bad", [{"samples": 0}, {"samples": -5}, {"part_size": 0}, {"targets": ("moon",)},
            {"solver_options": {"oracle": {"nope": 1}}}],
)  # fmt: skip
def test_sweep_config_refuses(bad: dict[str, object], test_solvers: None) -> None:
    with pytest.raises(InvalidInputError):
        _config(**bad)


def test_sweep_plots_are_written(paper_arm: Arm, tmp_path: Path, test_solvers: None) -> None:
    config = _config()
    _learn(paper_arm, config)
    run_sweep(paper_arm, config, tmp_path)
    paths = plot_sweep(tmp_path)
    stems = {p.stem for p in paths}
    assert {"error_cdfs", "success_vs_distance", "time_per_target", "reachability"} <= stems
    assert {p.suffix for p in paths} == {".png", ".svg"}
    assert all(p.stat().st_size > 1000 for p in paths)


def test_solver_that_does_not_apply_is_skipped(
    paper_arm: Arm, tmp_path: Path, test_solvers: None
) -> None:
    table = run_sweep(paper_arm, _config(solvers=("picky", "oracle")), tmp_path / "a")
    assert set(table.column("solver").to_pylist()) == {"oracle"}
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert list(summary["solvers"]) == ["oracle"]
    assert "only handles other arms" in summary["skipped"]["picky"]
    assert "Skipped `picky`" in (tmp_path / "a" / "summary.md").read_text()
    with pytest.raises(SweepError, match="no solver can handle"):
        run_sweep(paper_arm, _config(solvers=("picky",)), tmp_path / "b")


ON_CIRCLE = 1e-9
"""Elbows of exact solutions at any swivel angle lie on the swivel circle [m]."""


@pytest.mark.parametrize("model", ["paper", "human-left"])
def test_swivel_arcs_lie_on_the_swivel_circle(model: str, tmp_path: Path) -> None:
    import pinocchio as pin

    from arm_ik import load_arm
    from arm_ik.analytic import feasible_swivel, swivel_profile
    from arm_ik.plots import plot_arm_3d, plot_feasible_swivel, save

    arm = load_arm(model)
    ts = joint_targets(arm, 4, np.random.default_rng(11))
    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, ts.q_source[0])
    shoulder, elbow, wrist = (np.array(data.oMi[j].translation) for j in (1, 4, 6))
    axis = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
    radius = np.linalg.norm(np.cross(elbow - shoulder, axis))
    lo, hi = feasible_swivel(arm, ts.poses[0]).intervals[0]
    profile = swivel_profile(arm, ts.poses[0], swivel=np.linspace(lo, hi, 7))
    assert profile.valid.any(axis=1).all(), f"{model=}: no exact solution in a feasible interval"
    elbow_branch = np.argmax(profile.valid, axis=1) // 4
    arc = profile.elbow[np.arange(7), elbow_branch]
    off_axis = np.linalg.norm(np.cross(arc - shoulder, axis), axis=1)
    along = (arc - shoulder) @ axis
    assert np.abs(off_axis - radius).max() < ON_CIRCLE, f"{model=}"
    assert np.abs(along - (elbow - shoulder) @ axis).max() < ON_CIRCLE, f"{model=}"
    paths = save(plot_arm_3d(arm, ts.poses[0], ts.q_source[0]), tmp_path, "arm")
    paths += save(plot_feasible_swivel(arm, ts.poses), tmp_path, "swivel")
    assert all(p.stat().st_size > 1000 for p in paths)
