"""Sweeps and DLS on Dask: a real LocalCluster on loopback (2 workers), never mocked.

The same sweep in this process and on the cluster writes the same Parquet (times aside); a worker
killed mid-run loses its parts to the other one and the run still equals the reference; a client
stopped by SIGTERM leaves its finished parts and the rerun solves only the rest; a bad scheduler
address is one line and exit 2; ``ARM_IK_SCHEDULER`` is honoured.
"""

from __future__ import annotations

import os
import pickle
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import dask
import numpy as np
import psutil
import pyarrow.parquet as pq
import pytest
from cluster_faults import POLL, assert_one_busy_worker_died, killing_the_busiest_worker
from sweep_checks import same_rows

import arm_ik
from arm_ik import exceptions
from arm_ik.cli import main
from arm_ik.cluster import IN_PROCESS, SCHEDULER_ENV, ClusterSpec, Executor
from arm_ik.exceptions import ClusterError, InvalidInputError, SweepError
from arm_ik.sweep import integrity
from arm_ik.sweep.config import SweepConfig
from arm_ik.sweep.run import run_sweep

ARM_IK = str(Path(sys.executable).with_name("arm-ik"))
MIXED = SweepConfig(model="human-left", solvers=("paper", "analytic", "dls"), samples=150,
                    n_orientations=2, part_size=40)  # fmt: skip
"""Every solver, both target sets, 24 parts."""
LONG = ["--model", "human-left", "--solvers", "analytic,dls", "--targets", "grid",
        "--samples", "600", "--orientations", "4", "--part-size", "25", "--no-plots",
        "--no-progress"]  # fmt: skip
"""2 × 21 parts, a few seconds of DLS on unreachable targets: long enough to interrupt."""
QUICK = ["--solvers", "analytic", "--targets", "joint", "--samples", "120", "--part-size", "40",
         "--no-plots", "--no-progress"]  # fmt: skip


def _same_store(a: Path, b: Path) -> None:
    """Two sweep directories hold the same parts, targets and results, times aside."""
    names = sorted(p.name for p in (a / "parts").glob("*.parquet"))
    assert names == sorted(p.name for p in (b / "parts").glob("*.parquet"))
    for name in names:
        same_rows(pq.read_table(a / "parts" / name), pq.read_table(b / "parts" / name))
    for name in ("targets.parquet", "results.parquet"):
        same_rows(pq.read_table(a / name), pq.read_table(b / name))
    assert not list(b.rglob(f"*{integrity.TMP_SUFFIX}")), "temporary files left"


def _n_parts(out: Path) -> int:
    parts = out / "parts"
    return sum(1 for _ in parts.glob("*.parquet")) if parts.is_dir() else 0


@pytest.fixture(scope="module")
def cluster() -> Iterator[Executor]:
    """A LocalCluster of 2 single-thread worker processes on 127.0.0.1, shared by the tests."""
    with Executor.open(ClusterSpec(workers=2)) as executor:
        yield executor


@pytest.fixture(scope="module")
def long_reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The LONG sweep, uninterrupted, in this process."""
    out = tmp_path_factory.mktemp("long") / "reference"
    assert main(["sweep", *LONG, "--workers", "1", "--out", str(out)]) == 0
    return out


# --------------------------------------------------------------------------- no Dask needed


def test_cluster_spec_is_validated_and_reads_the_environment() -> None:
    assert IN_PROCESS.in_process and not ClusterSpec().in_process
    assert ClusterSpec(workers=np.int64(2)).workers == 2
    for bad in ({"workers": 0}, {"workers": True}, {"workers": 1.5}, {"scheduler": ""},
                {"scheduler": 8786}, {"workers": 2, "scheduler": "tcp://h:1"},
                {"timeout": 0}, {"timeout": float("nan")}):  # fmt: skip
        with pytest.raises(InvalidInputError):
            ClusterSpec(**bad)  # type: ignore[arg-type]
    env = {SCHEDULER_ENV: " tcp://10.0.0.5:8786 "}
    assert ClusterSpec.from_environment(environ=env).scheduler == "tcp://10.0.0.5:8786"
    assert ClusterSpec.from_environment(1, environ=env).in_process  # a flag beats the variable
    assert ClusterSpec.from_environment(None, "tcp://h:1", environ=env).scheduler == "tcp://h:1"
    default = ClusterSpec.from_environment(environ={SCHEDULER_ENV: ""})
    assert default.workers is None and default.scheduler is None  # one worker per core


@pytest.mark.parametrize(
    "err",
    [exceptions.InvalidInputError("a", "b", "c"), exceptions.UnsupportedArmError("s", "p"),
     exceptions.NotSRSError("x", ["j1", "j2"], 1e-3), exceptions.OutputInUseError("/d", 7),
     exceptions.DHTableError("p", source="f.toml", row=2), exceptions.ClusterError("m"),
     exceptions.UnknownFrameError("f", ["a", "b"]), exceptions.UnknownSolverError("n", ["x"])],
    ids=lambda e: type(e).__name__,
)  # fmt: skip
def test_errors_cross_processes_intact(err: exceptions.ArmIKError) -> None:
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is type(err) and str(back) == str(err) and back.__dict__ == err.__dict__


def test_import_arm_ik_loads_no_dask() -> None:
    code = ("import sys, arm_ik, arm_ik.cluster, arm_ik.batch, arm_ik.sweep, arm_ik.cli; "
            "print(sorted({'dask', 'distributed', 'numba'} & set(sys.modules)))")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)  # fmt: skip
    assert done.stdout.strip() == "[]", done.stdout


def test_a_sweep_leaves_parallelism_to_its_parts() -> None:
    with pytest.raises(InvalidInputError, match=r"dls\.workers.*--workers"):
        SweepConfig(solvers=("dls",), solver_options={"dls": {"workers": 2}})
    with pytest.raises(InvalidInputError, match=r"fallback_options\.cluster"):
        SweepConfig(solvers=("paper",), solver_options={
            "paper": {"fallback": "dls", "fallback_options": {"cluster": IN_PROCESS}}})  # fmt: skip


def test_a_solver_registered_here_only_is_refused_on_a_cluster(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(arm_ik.SOLVERS, "mine", arm_ik.SOLVERS["analytic"])
    config = SweepConfig(solvers=("mine",), targets=("joint",), samples=10)
    with pytest.raises(SweepError, match="registered in this process only"):  # before any start
        run_sweep(arm_ik.load_arm("paper"), config, tmp_path / "o", cluster=ClusterSpec(workers=2))
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("flags", "words"),
    [
        (["--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "0.5"],
         ["cannot connect", "tcp://127.0.0.1:1", "0.5 s"]),
        (["--scheduler", "no-port-here"], ["cannot connect", "no-port-here"]),
        (["--scheduler", "http://127.0.0.1:8786"], ["cannot connect", "scheme"]),
        (["--workers", "0"], ["workers", "positive integer"]),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], ["workers", "scheduler"]),
        (["--connect-timeout", "-1", "--scheduler", "tcp://127.0.0.1:1"], ["timeout"]),
    ],
)  # fmt: skip
def test_bad_cluster_flags_are_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flags: list[str], words: list[str]
) -> None:
    out = tmp_path / "o"
    assert main(["sweep", *QUICK, *flags, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("arm-ik: error: "), repr(err)
    for word in words:
        assert word in err, f"{word=} missing from {err!r}"
    assert not out.exists(), "nothing is written before the cluster is reached"


def test_bad_scheduler_variable_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(SCHEDULER_ENV, "tcp://127.0.0.1:1")
    assert main(["sweep", *QUICK, "--connect-timeout", "0.5", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"${SCHEDULER_ENV}" in err, repr(err)
    assert main(["sweep", *QUICK, "--workers", "1", "--out", str(tmp_path / "o")]) == 0


# --------------------------------------------------------------------------- on a LocalCluster


def test_sweep_in_process_equals_sweep_on_two_workers(tmp_path: Path, cluster: Executor) -> None:
    arm = arm_ik.load_arm(MIXED.model)
    here = run_sweep(arm, MIXED, tmp_path / "here")
    lines: list[str] = []
    there = run_sweep(arm, MIXED, tmp_path / "there", cluster=cluster, report=lines.append)
    same_rows(here, there)
    _same_store(tmp_path / "here", tmp_path / "there")
    assert not lines, f"an open executor is used silently: {lines}"
    statuses = set(there.column("status").to_pylist())
    assert {"ok", "too_far"} <= statuses, f"{statuses=}: both reachable and unreachable targets"
    assert len(cluster.worker_threads) == 2 and cluster.task_threads == 1


def test_dls_on_the_cluster_equals_dls_in_process(cluster: Executor) -> None:
    arm = arm_ik.load_arm("human-right")
    targets = arm.fk(arm.random_q(300, np.random.default_rng(5)))
    targets[:30, :3, 3] *= 3.0
    options = {"q0": np.zeros(arm.nq), "rng_seed": 7, "restarts": 5, "time_budget": float("inf")}
    here = arm_ik.solve(arm, targets, "dls", **options)
    there = arm_ik.solve(arm, targets, "dls", cluster=cluster, **options)
    for name in ("q", "status", "iterations", "success", "position_error"):
        assert np.array_equal(getattr(here, name), getattr(there, name)), f"{name=}"
    assert np.array_equal(here.details["attempts"], there.details["attempts"])
    assert 0 < here.success_rate < 1, f"{here.success_rate=}"


def test_scheduler_variable_is_honoured(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
    cluster: Executor,
) -> None:  # fmt: skip
    address = cluster.client.scheduler.address
    monkeypatch.setenv(SCHEDULER_ENV, address)
    assert main(["sweep", *QUICK, "--out", str(tmp_path / "there")]) == 0
    assert f"tasks run on the Dask scheduler at {address}: 2 workers" in capsys.readouterr().err
    assert main(["sweep", *QUICK, "--workers", "1", "--out", str(tmp_path / "here")]) == 0
    assert "tasks run" not in capsys.readouterr().err  # --workers 1 beats the variable
    _same_store(tmp_path / "here", tmp_path / "there")
    assert len(cluster.worker_threads) == 2, "the scheduler's cluster is left running"


def test_client_stopped_by_sigterm_resumes_from_the_store(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], long_reference: Path
) -> None:
    out = tmp_path / "stopped"
    proc = subprocess.Popen([ARM_IK, "sweep", *LONG, "--workers", "2", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    deadline = time.monotonic() + 60
    while _n_parts(out) < 6:
        assert proc.poll() is None, "the sweep ended before it could be stopped"
        assert time.monotonic() < deadline, "no progress"
        time.sleep(POLL)
    workers = psutil.Process(proc.pid).children(recursive=True)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 130
    assert proc.stderr is not None
    err = proc.stderr.read().decode()
    assert "local Dask cluster: 2 workers" in err and "rerun the same command" in err, err
    time.sleep(0.5)
    left = [p.pid for p in workers if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert not left, f"worker processes outlived their client: {left}"
    kept, total = _n_parts(out), _n_parts(long_reference)
    assert 6 <= kept < total, f"{kept=} {total=}"
    # The rerun, in this process: where the parts run is no part of a sweep's fingerprint.
    assert main(["sweep", *LONG, "--workers", "1", "--out", str(out)]) == 0
    found = re.search(r"resumed: (\d+) parts reused .*, (\d+) solved", capsys.readouterr().err)
    assert found and (int(found[1]), int(found[2])) == (kept, total - kept), found
    _same_store(long_reference, out)
    assert not (out / integrity.LOCK_NAME).exists()


def test_killed_worker_loses_its_parts_to_the_other(
    tmp_path: Path, cluster: Executor, long_reference: Path
) -> None:
    """Last in this file: the nanny replaces the killed worker, but it starts cold."""
    out = tmp_path / "killed"
    config = SweepConfig(model="human-left", solvers=("analytic", "dls"), targets=("grid",),
                         samples=600, n_orientations=4, part_size=25)  # fmt: skip
    with killing_the_busiest_worker(cluster.client, lambda: _n_parts(out) >= 4) as killed:
        run_sweep(arm_ik.load_arm("human-left"), config, out, cluster=cluster)
    assert_one_busy_worker_died(killed)
    assert _n_parts(out) == _n_parts(long_reference)
    _same_store(long_reference, out)


def test_a_task_that_kills_its_workers_is_given_up() -> None:
    import distributed  # noqa: F401 - its defaults must be loaded before one is overridden

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # its own scheduler
        executor = Executor.open(ClusterSpec(workers=2))
    assert not executor.in_process
    given_up = r"of exit was given up: every worker it ran on died"
    with executor, pytest.raises(ClusterError, match=given_up):
        list(executor.run(os._exit, [(3,)], name="exit"))
