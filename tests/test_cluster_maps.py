"""Capability and population maps on Dask: a real LocalCluster on loopback (2 workers).

The same map in this process and on the cluster is the same bytes (arrays and chunk records);
a population's maps as one job on the cluster equal the in-process population map; a worker
killed mid-map loses its chunks to the other and the map still equals the reference; a client
stopped by SIGTERM keeps its finished chunks and the rerun computes only the rest.
"""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import psutil
import pytest
from cluster_faults import POLL, assert_one_busy_worker_died, killing_the_busiest_worker

from arm_ik import load_arm
from arm_ik.capability import MapSpec, build_map, load
from arm_ik.cli import main
from arm_ik.cluster import ClusterSpec, Executor
from arm_ik.population import build_population, load_population, read_population
from arm_ik.sweep import integrity

ARM_IK = str(Path(sys.executable).with_name("arm-ik"))
SMALL = MapSpec(model="human-left", resolution=0.2, orientations=8, chunk_voxels=3)
"""27 chunks."""
MANY = MapSpec(model="human-left", resolution=0.1, orientations=20, chunk_voxels=3)
"""125 small chunks: long enough on 2 workers to kill one, or the client, mid-map."""
MANY_ARGS = ["capmap", "--model", "human-left", "--resolution", "0.1", "--orientations", "20",
             "--chunk-voxels", "3", "--no-plots", "--no-progress"]  # fmt: skip


def _records(out: Path) -> int:
    d = out / "capmap_chunks"
    return sum(1 for _ in d.glob("*.json")) if d.is_dir() else 0


def _same_map(a: Path, b: Path) -> None:
    ra, rb = load(a), load(b)
    for name in ra.data_vars:
        x, y = np.asarray(ra[name].values), np.asarray(rb[name].values)
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), f"{name=} differs"
    for rec in sorted((a / "capmap_chunks").glob("*.json")):
        one, two = (json.loads(p.read_text()) for p in (rec, b / "capmap_chunks" / rec.name))
        assert one["digest"] == two["digest"] and one["fingerprint"] == two["fingerprint"]
    assert not list(b.rglob(f"*{integrity.TMP_SUFFIX}")), "temporary files left"


@pytest.fixture(scope="module")
def cluster() -> Iterator[Executor]:
    """A LocalCluster of 2 single-thread worker processes on 127.0.0.1, shared by the tests."""
    with Executor.open(ClusterSpec(workers=2)) as executor:
        yield executor


@pytest.fixture(scope="module")
def many_reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The MANY map, uninterrupted, in this process."""
    out = tmp_path_factory.mktemp("many") / "reference"
    build_map(load_arm("human-left"), MANY, out, progress=False)
    return out


def test_map_in_process_equals_map_on_two_workers(tmp_path: Path, cluster: Executor) -> None:
    arm = load_arm("human-left")
    here = build_map(arm, SMALL, tmp_path / "here", progress=False)
    lines: list[str] = []
    there = build_map(arm, SMALL, tmp_path / "there", cluster=cluster, progress=False,
                      report=lines.append)  # fmt: skip
    assert here.workers == 1 and there.workers == 2 and there.chunks_computed == 27
    assert not lines, f"an open executor is used silently: {lines}"
    _same_map(tmp_path / "here", tmp_path / "there")
    assert (here.cells_reachable, here.cells_solved) == (there.cells_reachable, there.cells_solved)


def test_population_on_two_workers_equals_population_in_process(
    tmp_path: Path, cluster: Executor
) -> None:
    csv = tmp_path / "pop.csv"
    csv.write_text("name,upper_arm_m,forearm_m,hand_m\na,0.25,0.24,\nb,0.33,0.30,0.07\n")
    arm, pop = load_arm("human-left"), read_population(csv)
    build_population(arm, pop, SMALL, tmp_path / "here", progress=False)
    build_population(arm, pop, SMALL, tmp_path / "there", cluster=cluster, progress=False)
    a, b = load_population(tmp_path / "here"), load_population(tmp_path / "there")
    for name in a.data_vars:
        assert np.asarray(a[name].values).tobytes() == np.asarray(b[name].values).tobytes(), name
    for d in sorted((tmp_path / "here" / "arms").iterdir()):
        _same_map(d, tmp_path / "there" / "arms" / d.name)


def test_client_stopped_by_sigterm_resumes_from_the_store(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], many_reference: Path
) -> None:
    out = tmp_path / "stopped"
    proc = subprocess.Popen([ARM_IK, *MANY_ARGS, "--workers", "2", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    deadline = time.monotonic() + 90
    while _records(out) < 10:
        assert proc.poll() is None, "the map ended before it could be stopped"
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
    kept = _records(out)
    assert 10 <= kept < 125, f"{kept=}"
    # The rerun, in this process: where the chunks run is no part of a map's fingerprint.
    assert main([*MANY_ARGS, "--workers", "1", "--out", str(out)]) == 0
    found = re.search(r"(\d+) of 125 chunks resumed", capsys.readouterr().out)
    assert found and int(found[1]) >= kept - 2, (found, kept)  # a chunk may lose its record
    _same_map(many_reference, out)
    assert not (out / integrity.LOCK_NAME).exists()


def test_killed_worker_loses_its_chunks_to_the_other(
    tmp_path: Path, cluster: Executor, many_reference: Path
) -> None:
    """Last in this file: the nanny replaces the killed worker, but it starts cold."""
    out = tmp_path / "killed"
    with killing_the_busiest_worker(cluster.client, lambda: _records(out) >= 10) as killed:
        summary = build_map(load_arm("human-left"), MANY, out, cluster=cluster, progress=False)
    assert_one_busy_worker_died(killed)
    assert summary.chunks_computed == 125 and _records(out) == 125
    _same_map(many_reference, out)
