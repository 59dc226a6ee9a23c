"""`arm-ik sweep` through cli.main: end to end, Ctrl-C and resume, and every bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from tolerances import ANALYTIC, DLS

from arm_ik import SOLVERS, Arm, RawSolution, register_solver
from arm_ik.cli import main
from arm_ik.sweep.summary import SUMMARY_FIELDS

REAL_SOLVERS = ("paper", "analytic", "dls")
SWEEP_ARGS = ["--samples", "40", "--orientations", "2", "--part-size", "20", "--no-progress",
              "--workers", "1"]  # fmt: skip
"""In this process: the test solver `mid` is registered here only (tests/test_cluster.py runs
sweeps on Dask)."""
_STATE = {"interrupt": False}


def _mid(arm: Arm, targets: np.ndarray) -> RawSolution:
    """q_mid for every target (a solver that is almost always wrong); can raise Ctrl-C."""
    if _STATE["interrupt"]:
        _STATE["interrupt"] = False
        raise KeyboardInterrupt
    n = targets.shape[0]
    q = np.tile(arm.q_mid, (n, 1))
    return RawSolution(q, np.full(n, "ok"), np.full(n, 1e-6), np.zeros(n, dtype=np.int64))


@pytest.fixture
def mid_solver(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setitem(SOLVERS, "mid", SOLVERS.get("mid"))
    register_solver("mid", "q_mid for every target")(_mid)
    yield
    _STATE["interrupt"] = False


def _one_line_error(capsys: pytest.CaptureFixture[str], *words: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, f"not one line: {err!r}"
    assert "Traceback" not in err
    for word in words:
        assert word in err, f"{word=} missing from {err!r}"
    return err


def test_sweep_end_to_end(
    tmp_path: Path, mid_solver: None, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "results"
    assert main(["sweep", "--solvers", "mid", "--out", str(out), *SWEEP_ARGS]) == 0
    printed = capsys.readouterr().out
    assert "| mid | 40 |" in printed and "plots:" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) >= {"model", "solvers"} and summary["model"] == "paper"
    assert set(SUMMARY_FIELDS) <= set(summary["solvers"]["mid"])
    table = pq.read_table(out / "results.parquet")
    assert summary["solvers"]["mid"]["n"] == table.num_rows
    for stem in ("error_cdfs", "success_vs_distance", "time_per_target", "reachability"):
        for ext in ("png", "svg"):
            assert (out / "plots" / f"{stem}.{ext}").stat().st_size > 1000, f"{stem=}"


def test_ctrl_c_keeps_parts_and_rerun_resumes(
    tmp_path: Path, mid_solver: None, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r"
    args = ["sweep", "--solvers", "mid", "--targets", "joint", "--out", str(out), "--no-plots",
            *SWEEP_ARGS]  # fmt: skip
    assert main(args) == 0
    whole = pq.read_table(out / "results.parquet")
    (out / "parts" / "joint-00001-mid.parquet").unlink()
    (out / "results.parquet").unlink()
    _STATE["interrupt"] = True
    assert main(args) == 130
    assert "rerun the same command to resume" in _one_line_error(capsys)
    assert (out / "parts" / "joint-00000-mid.parquet").is_file()
    assert main(args) == 0
    resumed = pq.read_table(out / "results.parquet")
    assert resumed.drop_columns(["solve_time"]).equals(whole.drop_columns(["solve_time"]))


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--model", "no-such-arm"], ["unknown model", "no-such-arm"]),
        (["--solvers", "mid,nosuch"], ["unknown IK method", "nosuch"]),
        (["--samples", "0"], ["samples", "positive integer"]),
        (["--samples", "-3"], ["samples", "-3"]),
        (["--orientations", "0"], ["n_orientations"]),
        (["--targets", "moon"], ["targets", "moon"]),
        (["--option", "mid.nope=1"], ["nope"]),
        (["--option", "garbage"], ["--option", "SOLVER.KEY=VALUE"]),
    ],
)
def test_bad_input_is_one_line_error(
    tmp_path: Path, mid_solver: None, capsys: pytest.CaptureFixture[str],
    extra: list[str], words: list[str],
) -> None:  # fmt: skip
    args = ["sweep", "--solvers", "mid", "--out", str(tmp_path / "o"), *SWEEP_ARGS, *extra]
    assert main(args) == 2
    _one_line_error(capsys, *words)


def test_unwritable_output_dir(
    tmp_path: Path, mid_solver: None, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    for out in (blocker, blocker / "sub"):
        assert main(["sweep", "--solvers", "mid", "--out", str(out), *SWEEP_ARGS]) == 2
        _one_line_error(capsys, "output directory", str(out))


@pytest.mark.parametrize(
    ("name", "text", "words"),
    [
        ("bad.toml", 'convention = "sideways"\n', ["bad.toml", "sideways"]),
        ("bad.urdf", "<robot name='x'><link", ["bad.urdf", "URDF"]),
        ("six.toml", None, ["six.toml", "found 6"]),
    ],
)
def test_model_file_that_fails_to_load(
    tmp_path: Path, mid_solver: None, capsys: pytest.CaptureFixture[str],
    name: str, text: str | None, words: list[str],
) -> None:  # fmt: skip
    path = tmp_path / name
    if text is None:  # the paper table without its last joint
        lines = (Path(__file__).parents[1] / "models" / "paper_arm.toml").read_text()
        text = lines[: lines.rindex("[[joints]]")]
    path.write_text(text)
    args = ["sweep", "--model", str(path), "--solvers", "mid", "--out", str(tmp_path / "o"),
            *SWEEP_ARGS]  # fmt: skip
    assert main(args) == 2
    _one_line_error(capsys, *words)


def test_script_is_the_cli() -> None:
    script = Path(__file__).parents[1] / "scripts" / "sweep.py"
    done = subprocess.run([sys.executable, str(script), "--help"], capture_output=True,
                          text=True, check=False)  # fmt: skip
    assert done.returncode == 0 and "usage: arm-ik sweep" in done.stdout


@pytest.mark.slow
def test_real_solvers_sweep(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = [s for s in REAL_SOLVERS if s not in SOLVERS]
    assert not missing, f"solvers not registered: {missing}"
    out = tmp_path / "real"
    args = ["sweep", "--out", str(out), "--samples", "60", "--orientations", "3",
            "--no-progress", "--workers", "1"]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["solvers"]) == list(REAL_SOLVERS)
    joint = {s: v["by_target_set"]["joint"] for s, v in summary["solvers"].items()}
    assert joint["analytic"]["success_rate"] == ANALYTIC.success, f"{joint['analytic']=}"
    assert joint["dls"]["success_rate"] >= DLS.joint_target_success, f"{joint['dls']=}"
    for stem in ("reachability", "arm_3d", "feasible_swivel"):
        assert (out / "plots" / f"{stem}.png").is_file(), f"{stem=}"
