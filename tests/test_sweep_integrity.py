"""Sweeps never mix, duplicate or silently lose results: fingerprints, verified parts, the lock,
determinism, and real signals (SIGINT, SIGKILL) against an uninterrupted run."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from sweep_checks import same_rows

from arm_ik import Arm, load_arm
from arm_ik.cli import main
from arm_ik.exceptions import InvalidInputError, OutputError, OutputInUseError, SweepError
from arm_ik.sweep import integrity
from arm_ik.sweep.config import SWEEP_DLS_OPTIONS, SweepConfig, build_targets, sweep_meta
from arm_ik.sweep.parts import part_fingerprint
from arm_ik.sweep.run import run_sweep

ARM_IK = str(Path(sys.executable).with_name("arm-ik"))
SMALL = ["--solvers", "analytic", "--targets", "joint", "--samples", "200", "--part-size", "50",
         "--no-plots", "--no-progress", "--workers", "1"]  # fmt: skip
SIGNAL_SWEEP = ["--model", "human-left", "--solvers", "analytic,dls", "--targets", "grid",
                "--samples", "600", "--orientations", "4", "--part-size", "25", "--no-plots",
                "--no-progress", "--workers", "1"]  # fmt: skip
"""Long enough to interrupt (about 2 s of DLS on unreachable grid targets), short enough; in this
process (tests/test_cluster.py interrupts a sweep on a local Dask cluster)."""
PARTS_BEFORE_SIGNAL = 4
"""Part files written before each signal is sent (of 2 × 24)."""
POLL = 0.02  # [s]
FK_AGREEMENT = 1e-12
"""A joint target's stored q reaches it by FK to round-off [m]."""


def _err_lines(capsys: pytest.CaptureFixture[str]) -> list[str]:
    return [line for line in capsys.readouterr().err.splitlines() if line]


# --------------------------------------------------------------------------- integrity module


def test_fingerprint_separates_items_and_types() -> None:
    a = integrity.fingerprint("ab", "c")
    assert a == integrity.fingerprint("ab", "c") and len(a) == 64
    assert a != integrity.fingerprint("a", "bc")
    assert integrity.fingerprint(1) != integrity.fingerprint("1") != integrity.fingerprint(b"1")
    x = np.arange(6, dtype=np.float64)
    assert integrity.fingerprint(x) != integrity.fingerprint(x.reshape(2, 3))
    assert integrity.fingerprint(x) != integrity.fingerprint(x.astype(np.float32))
    assert integrity.fingerprint({"a": 1, "b": 2}) == integrity.fingerprint({"b": 2, "a": 1})
    assert integrity.fingerprint(float("inf")) != integrity.fingerprint(1e308)
    with pytest.raises(TypeError):
        integrity.fingerprint(object())


def test_atomic_write_leaves_no_partial_file(tmp_path: Path) -> None:
    target = tmp_path / "f.txt"

    def interrupted(p: Path) -> None:
        p.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        integrity.atomic_write(target, interrupted)
    assert list(tmp_path.iterdir()) == []
    integrity.atomic_write_text(target, "whole")
    assert target.read_text() == "whole" and [p.name for p in tmp_path.iterdir()] == ["f.txt"]
    (tmp_path / ".f.txt.123-abcd.tmp").write_text("left by a killed writer")
    assert [p.name for p in integrity.remove_temporaries(tmp_path)] == [".f.txt.123-abcd.tmp"]
    with pytest.raises(OutputError, match="cannot write"):
        integrity.atomic_write_text(tmp_path / "no" / "dir.txt", "x")


def test_read_parquet_trusts_only_complete_files_with_their_fingerprint(tmp_path: Path) -> None:
    table = pa.table({"v": np.arange(10.0)})
    good = tmp_path / "good.parquet"
    integrity.write_parquet(good, table, "f" * 64)
    check = integrity.read_parquet(good, "f" * 64, num_rows=10)
    assert check.valid and check.table is not None and check.table.equals(table)
    assert integrity.stored_fingerprint(good) == "f" * 64
    data = good.read_bytes()
    cases = {
        "missing": None,
        "empty": b"",
        "truncated": data[: len(data) // 2],
        "not Parquet": b"PAR1 but not really",
    }
    for name, content in cases.items():
        path = tmp_path / f"{name}.parquet"
        if content is not None:
            path.write_bytes(content)
        check = integrity.read_parquet(path, "f" * 64)
        assert not check.valid and check.table is None and check.problem, f"{name=}"
    assert "fingerprint differs" in str(integrity.read_parquet(good, "e" * 64).problem)
    assert "rows" in str(integrity.read_parquet(good, "f" * 64, num_rows=9).problem)
    plain = tmp_path / "plain.parquet"
    pq.write_table(table, plain)
    assert "no fingerprint" in str(integrity.read_parquet(plain, "f" * 64).problem)


def test_lock_is_exclusive_released_and_never_stale(tmp_path: Path) -> None:
    with integrity.OutputLock(tmp_path) as lock:
        assert lock.held and (tmp_path / integrity.LOCK_NAME).read_text().strip() == str(
            os.getpid()
        )
        with pytest.raises(OutputInUseError, match=rf"in use by process {os.getpid()}"):
            integrity.OutputLock(tmp_path).acquire()
    assert not (tmp_path / integrity.LOCK_NAME).exists()
    # A holder killed by SIGKILL leaves its lock file behind, but not its lock.
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from arm_ik.sweep.integrity import OutputLock; "
         f"OutputLock({str(tmp_path)!r}).acquire(); print('held', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(OutputInUseError, match=rf"process {holder.pid}"):
            integrity.OutputLock(tmp_path).acquire()
    finally:
        holder.kill()
        holder.wait()
    assert (tmp_path / integrity.LOCK_NAME).exists()  # stale file ...
    with integrity.OutputLock(tmp_path):  # ... that does not block
        pass


def test_check_resources_refuses_with_the_estimate(tmp_path: Path) -> None:
    integrity.check_resources("small", memory=1.0, disk=1.0, directory=tmp_path)
    with pytest.raises(OutputError, match=r"job X is too large.*PiB of memory.*available"):
        integrity.check_resources("job X", memory=2.0**60, disk=1.0, directory=tmp_path / "a")
    with pytest.raises(OutputError, match=r"PiB of disk"):
        integrity.check_resources("job X", memory=1.0, disk=2.0**60, directory=tmp_path)


# --------------------------------------------------------------------------- sweep rules


def test_parts_carry_their_fingerprint(paper_arm: Arm, tmp_path: Path) -> None:
    config = SweepConfig(solvers=("analytic",), targets=("joint",), samples=100, part_size=50)
    run_sweep(paper_arm, config, tmp_path)
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["fingerprint"] == sweep_meta(paper_arm, config)["fingerprint"]
    ts = build_targets(paper_arm, config)["joint"]
    for i, start in enumerate((0, 50)):
        path = tmp_path / "parts" / f"joint-{i:05d}-analytic.parquet"
        expected = part_fingerprint(meta["fingerprint"], ts, start, start + 50, "analytic")
        assert integrity.stored_fingerprint(path) == expected
    assert integrity.stored_fingerprint(tmp_path / "results.parquet") == meta["fingerprint"]
    other = SweepConfig(solvers=("analytic",), targets=("joint",), samples=100, part_size=50,
                        seed=1)  # fmt: skip
    assert sweep_meta(paper_arm, other)["fingerprint"] != meta["fingerprint"]


@pytest.mark.parametrize("damage", ["truncated", "empty", "garbage", "copied from another part",
                                    "from another sweep"])  # fmt: skip
def test_bad_part_is_recomputed_and_said(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], damage: str
) -> None:
    out = tmp_path / "s"
    assert main(["sweep", *SMALL, "--out", str(out)]) == 0
    whole = pq.read_table(out / "results.parquet")
    victim = out / "parts" / "joint-00002-analytic.parquet"
    if damage == "truncated":
        victim.write_bytes(victim.read_bytes()[:300])
    elif damage == "empty":
        victim.write_bytes(b"")
    elif damage == "garbage":
        victim.write_bytes(b"not parquet at all\n" * 10)
    elif damage == "copied from another part":
        shutil.copy(out / "parts" / "joint-00000-analytic.parquet", victim)
    else:
        other = tmp_path / "other"
        assert main(["sweep", *SMALL, "--seed", "1", "--out", str(other)]) == 0
        shutil.copy(other / "parts" / victim.name, victim)
    capsys.readouterr()
    assert main(["sweep", *SMALL, "--out", str(out)]) == 0
    said = [line for line in _err_lines(capsys) if "recomputing" in line]
    assert len(said) == 1 and victim.name in said[0], said
    same_rows(pq.read_table(out / "results.parquet"), whole)
    assert integrity.read_parquet(victim, integrity.stored_fingerprint(victim) or "").valid


def test_issue_mix_is_refused_and_overwrite_recomputes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Issue 12: seed 0, ``rm meta.json``, seed 1 gave seed 0's rows labelled seed 1."""
    out = tmp_path / "mix"
    assert main(["sweep", *SMALL, "--out", str(out)]) == 0
    (out / "meta.json").unlink()
    before = sorted(p.name for p in out.rglob("*"))
    capsys.readouterr()
    assert main(["sweep", *SMALL, "--seed", "1", "--out", str(out)]) == 2
    err = _err_lines(capsys)
    assert len(err) == 1 and "no meta.json" in err[0] and "--overwrite" in err[0], err
    assert sorted(p.name for p in out.rglob("*")) == before  # nothing touched
    assert main(["sweep", *SMALL, "--seed", "1", "--out", str(out), "--overwrite"]) == 0
    assert any("--overwrite: removed" in line for line in _err_lines(capsys))
    rows = pq.read_table(out / "results.parquet").to_pydict()
    arm = load_arm("paper")
    seed1 = build_targets(arm, SweepConfig(solvers=("analytic",), targets=("joint",),
                                           samples=200, seed=1))["joint"]  # fmt: skip
    q = np.column_stack([rows[f"q_{i}"] for i in range(7)])
    gap = np.linalg.norm(arm.fk(q)[:, :3, 3] - seed1.poses[:, :3, 3], axis=1)
    assert gap.max() < FK_AGREEMENT, f"{gap.max()=}"
    assert json.loads((out / "meta.json").read_text())["config"]["seed"] == 1


@pytest.mark.parametrize("meta", ["[]", "{}", "not json", '{"config": [], "model": {}}'])
def test_invalid_meta_json_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], meta: str
) -> None:
    out = tmp_path / "m"
    assert main(["sweep", *SMALL, "--out", str(out)]) == 0
    (out / "meta.json").write_text(meta)
    capsys.readouterr()
    assert main(["sweep", *SMALL, "--out", str(out)]) == 2
    err = _err_lines(capsys)
    assert len(err) == 1 and "meta.json" in err[0] and "Traceback" not in err[0], err
    assert (out / "meta.json").read_text() == meta


def test_other_settings_are_refused_unless_overwrite(paper_arm: Arm, tmp_path: Path) -> None:
    config = SweepConfig(solvers=("analytic",), targets=("joint",), samples=100)
    run_sweep(paper_arm, config, tmp_path)
    other = SweepConfig(solvers=("analytic",), targets=("joint",), samples=120)
    with pytest.raises(SweepError, match=r"config\.samples.*--overwrite"):
        run_sweep(paper_arm, other, tmp_path)
    lines: list[str] = []
    table = run_sweep(paper_arm, other, tmp_path, overwrite=True, report=lines.append)
    assert table.num_rows == 120 and len(lines) == 1 and "removed" in lines[0]
    assert len(list((tmp_path / "parts").iterdir())) == 1


def test_second_sweep_into_the_same_out_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "busy"
    out.mkdir()
    with integrity.OutputLock(out):
        assert main(["sweep", *SMALL, "--out", str(out)]) == 2
        err = _err_lines(capsys)
        assert len(err) == 1 and "in use by process" in err[0], err
        assert [p.name for p in out.iterdir()] == [integrity.LOCK_NAME]  # nothing written
    assert main(["sweep", *SMALL, "--out", str(out)]) == 0
    assert not (out / integrity.LOCK_NAME).exists()


def test_samples_bounds_every_target_set() -> None:
    for samples, k in ((152, 8), (1000, 8), (10000, 8), (40, 2), (5000, 3)):
        config = SweepConfig(solvers=("analytic",), samples=samples, n_orientations=k)
        counts = {kind: len(ts) for kind, ts in build_targets(load_arm("paper"), config).items()}
        assert counts["joint"] == samples and counts["grid"] <= samples, f"{samples=} {counts=}"
    with pytest.raises(InvalidInputError, match=r"at least 152 .*19 positions × 8"):
        SweepConfig(samples=1, targets=("grid",))
    assert SweepConfig(samples=1, targets=("joint",)).samples == 1


def test_solvers_are_each_named_once() -> None:
    with pytest.raises(InvalidInputError, match="analytic more than once"):
        SweepConfig(solvers=("analytic", "analytic"))


def test_dls_runs_on_caps_not_a_clock() -> None:
    config = SweepConfig(solvers=("dls",))
    assert dict(config.solver_options["dls"]) == dict(SWEEP_DLS_OPTIONS)
    kept = SweepConfig(solvers=("dls",), solver_options={"dls": {"time_budget": 5e-3}})
    assert dict(kept.solver_options["dls"]) == {"time_budget": 5e-3}
    doc = SweepConfig(solvers=("dls",), solver_options={"dls": {"preset": "doc"}})
    assert dict(doc.solver_options["dls"]) == {"preset": "doc"}  # no clock to replace
    mine = SweepConfig(solvers=("dls",), solver_options={"dls": {"restarts": 3}})
    assert dict(mine.solver_options["dls"]) == {"time_budget": float("inf"), "restarts": 3}
    fallback = SweepConfig(solvers=("paper",), solver_options={"paper": {"fallback": "dls"}})
    assert fallback.solver_options["paper"]["fallback_options"] == dict(SWEEP_DLS_OPTIONS)


def test_identical_sweeps_are_identical(tmp_path: Path) -> None:
    arm = load_arm("human-left")
    config = SweepConfig(model="human-left", solvers=("dls",), samples=120, n_orientations=2,
                         part_size=40)  # fmt: skip
    first = run_sweep(arm, config, tmp_path / "a")
    second = run_sweep(arm, config, tmp_path / "b")
    same_rows(first, second)
    status = set(first.column("status").to_pylist())
    assert "ok" in status and status - {"ok"}, f"{status=}: need failures for the caps to matter"


# --------------------------------------------------------------------------- real signals


def _start(out: Path) -> subprocess.Popen[bytes]:
    """``arm-ik sweep`` with SIGINT as a terminal leaves it, whatever started the suite.

    A shell's ``cmd &`` without job control (a script's, some CI runners') starts its job with
    SIGINT ignored, and an ignored signal stays ignored across exec: the sweep never saw the
    Ctrl-C and ran to its end (exit 0; its SigIgn mask had SIGINT). A handled signal is reset to
    its default across exec instead, and the child's Python then installs its KeyboardInterrupt
    handler. (Run in one process from the background, the suite still passed: an earlier test
    file must have installed a handler first; with a file per xdist worker, not always.)
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return subprocess.Popen([ARM_IK, "sweep", *SIGNAL_SWEEP, "--out", str(out)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    finally:
        signal.signal(signal.SIGINT, previous)


def _n_parts(out: Path) -> int:
    parts = out / "parts"
    return sum(1 for p in parts.glob("*.parquet")) if parts.is_dir() else 0


def _signals_of(pid: int) -> str:
    """The process's blocked and ignored signal masks (Linux), for a failure's message."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return "no /proc status"
    return ", ".join(line for line in lines if line.startswith(("SigBlk", "SigIgn")))


def _signal_after(proc: subprocess.Popen[bytes], out: Path, n: int, sig: int) -> int:
    """Send ``sig`` once ``n`` parts are written; the exit code.

    A SIGINT whose exit is not 130 fails here, with the child's signal masks and stderr.
    """
    deadline = time.monotonic() + 30
    while _n_parts(out) < n:
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        assert time.monotonic() < deadline, "no progress"
        time.sleep(POLL)
    masks = _signals_of(proc.pid)
    proc.send_signal(sig)
    code = proc.wait(timeout=30)
    if sig == signal.SIGINT and code != 130:
        err = proc.stderr.read().decode(errors="replace")[-2000:] if proc.stderr else ""
        pytest.fail(f"exit {code} after SIGINT at {_n_parts(out)} parts; child's {masks}; "
                    f"stderr: {err!r}")  # fmt: skip
    return code


def test_sigint_and_sigkill_then_rerun_equal_an_uninterrupted_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    reference = tmp_path / "reference"
    assert main(["sweep", *SIGNAL_SWEEP, "--out", str(reference)]) == 0
    out = tmp_path / "interrupted"
    first = _start(out)
    assert _signal_after(first, out, PARTS_BEFORE_SIGNAL, signal.SIGINT) == 130
    assert first.stderr is not None and b"rerun the same command" in first.stderr.read()
    kept = _n_parts(out)
    second = _start(out)  # resumes, and is killed mid-run
    assert _signal_after(second, out, kept + PARTS_BEFORE_SIGNAL, signal.SIGKILL) == -9
    assert not (out / "results.parquet").exists()
    capsys.readouterr()
    assert main(["sweep", *SIGNAL_SWEEP, "--out", str(out)]) == 0  # lock and temporaries gone
    assert "recomputing" not in capsys.readouterr().err
    assert not list(out.rglob(f"*{integrity.TMP_SUFFIX}"))
    assert not (out / integrity.LOCK_NAME).exists()
    same_rows(pq.read_table(out / "results.parquet"), pq.read_table(reference / "results.parquet"))
