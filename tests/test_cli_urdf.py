"""`arm-ik urdf` and `arm-ik fk` through cli.main."""

from __future__ import annotations

from pathlib import Path

import pytest

from arm_ik.catalog import models_dir
from arm_ik.cli import main


def test_urdf_command_writes_and_checks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "arm.urdf"
    table = str(models_dir() / "paper_arm.toml")
    assert main(["urdf", table, "-o", str(out)]) == 0
    assert out.read_text() == (models_dir() / "paper_arm.urdf").read_text()
    assert main(["urdf", table, "-o", str(out), "--check"]) == 0
    out.write_text(out.read_text().replace("0.2", "0.3"))
    assert main(["urdf", table, "-o", str(out), "--check"]) == 1
    assert "stale" in capsys.readouterr().err


def test_committed_urdf_passes_check() -> None:
    table, urdf = models_dir() / "paper_arm.toml", models_dir() / "paper_arm.urdf"
    assert main(["urdf", str(table), "-o", str(urdf), "--check"]) == 0


def test_bad_table_is_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('convention = "sideways"\n')
    assert main(["urdf", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "sideways" in err and "Traceback" not in err


def test_fk_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["fk", "paper", "--q", "0", "0", "0", "0", "0", "0", "0"]) == 0
    assert "0.45" in capsys.readouterr().out
