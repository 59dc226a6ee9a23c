"""Workspace sweeps: every solver over target sets, written in verified, resumable parts.

A sweep is a deterministic function of its :class:`~arm_ik.sweep.config.SweepConfig`
(:mod:`arm_ik.sweep.config`): the targets come from the seed, are cut into parts of
``part_size``, and each (target set, part, solver) result is written to its own Parquet file
under ``parts/`` as soon as it is done. Every part carries a
fingerprint of the sweep (settings, model, solver parameters) and of its own chunk of targets
(:mod:`arm_ik.sweep.integrity`); on resume a part is used only when it reads completely and its
fingerprint matches, and is recomputed otherwise, saying why. DLS runs on iteration and restart
caps (:data:`~arm_ik.sweep.config.SWEEP_DLS_OPTIONS`), not on a clock, so two runs of one
config write the same table apart from :data:`TIME_COLUMNS`, whether or not they were
interrupted and resumed, and wherever the parts ran. One sweep at a time writes to a directory
(:class:`~arm_ik.sweep.integrity.OutputLock`).

Each part still to compute is one task (:func:`arm_ik.sweep.parts.solve_part`), run where a
:class:`~arm_ik.cluster.ClusterSpec` says (:mod:`arm_ik.cluster`): in this process by default,
or on Dask workers, which solve it and write its file themselves. The client holds the lock,
schedules the parts, reads every part back and verifies it, and assembles the results,
summaries and ``meta.json``. A worker that dies loses its parts to another worker; a client
that is interrupted leaves the finished parts in the store, and the rerun resumes from them.

Files written to the output directory:

* ``meta.json``: the settings, the model (DH table and URDF sha256), solver parameters, the
  sweep's fingerprint, package versions and the date;
* ``targets.parquet``: one row per target (position, quaternion, generating ``q``, grid cell);
* ``results.parquet``: one tidy row per target and solver (see :data:`RESULT_COLUMNS`);
* ``summary.json`` and ``summary.md``: per-solver statistics (:mod:`arm_ik.sweep.summary`).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from arm_ik.cluster import IN_PROCESS, ClusterSpec, Executor, arm_ref, open_executor
from arm_ik.exceptions import InvalidInputError, OutputError, SweepError
from arm_ik.model import Arm
from arm_ik.solve import solver_spec
from arm_ik.solvers import BUILTIN_SOLVERS
from arm_ik.sweep import integrity
from arm_ik.sweep.config import SweepConfig, build_targets, resource_estimate, sweep_meta
from arm_ik.sweep.parts import PartOutcome, PartTask, part_fingerprint, part_path, solve_part
from arm_ik.sweep.summary import summarise, summary_markdown

TIME_COLUMNS = ("solve_time",)
"""Columns that legitimately differ between two runs of the same sweep."""
RESULT_COLUMNS = (
    "target_set", "target_index", "solver", "success", "status", "position_error",
    "orientation_error", "solve_time", "iterations", "joint_limit_violation",
    *(f"q_{i}" for i in range(7)), "distance", "x", "y", "z", "grid_i", "grid_j", "grid_k",
    "orientation_index",
)  # fmt: skip
"""Columns of ``results.parquet``; errors [m]/[rad] are Pinocchio FK's (inf without ``q``),
``solve_time`` [s], ``joint_limit_violation`` [rad] (NaN without ``q``), ``q_i`` [rad],
``distance`` from the shoulder and ``x, y, z`` [m] in the root frame."""
SWEEP_FILES = ("meta.json", "targets.parquet", "results.parquet", "summary.json", "summary.md")
"""Files a sweep writes at the top of its directory (besides ``parts/`` and ``plots/``)."""

_log = logging.getLogger("arm_ik.sweep")


def run_sweep(
    arm: Arm,
    config: SweepConfig,
    out_dir: str | Path,
    *,
    overwrite: bool = False,
    progress: Callable[[int], Iterable[int]] | None = None,
    report: Callable[[str], None] | None = None,
    cluster: ClusterSpec | Executor = IN_PROCESS,
) -> pa.Table:
    """Run (or resume) a sweep and write its files; returns the results table.

    Nothing is written before the config, the model and the size have been checked. Then the
    directory is locked, its previous content checked (a sweep with these settings is resumed),
    and every part on disk verified before it is used. The parts still missing are solved
    where ``cluster`` says, and each is verified when it is back in the store.

    Args:
        arm: the arm ``config`` names (swept in its root frame whatever its ``base``).
        config: the sweep settings.
        out_dir: output directory (created if missing).
        overwrite: discard whatever sweep ``out_dir`` holds (parts, ``meta.json``, results,
            summaries, figures) instead of refusing one with other or unknown settings.
        progress: wraps ``range(n_parts)`` to report progress (e.g. ``tqdm``; advanced once
            per part, reused or solved, in the order they finish), or ``None``.
        report: receives one line per notable event (a part recomputed and why, files
            removed by ``overwrite``, where the parts run, how many parts a resumed sweep
            reused and solved);
            default: the ``arm_ik.sweep`` logger.
        cluster: where the parts run: :data:`~arm_ik.cluster.IN_PROCESS` (default), a
            :class:`~arm_ik.cluster.ClusterSpec` (a LocalCluster or a scheduler address,
            opened before anything is written and closed at the end) or an open
            :class:`~arm_ik.cluster.Executor` (left open). On a cluster, ``out_dir`` must be on
            a file system the workers share, and only the built-in solvers run.

    Raises:
        SweepError: ``out_dir`` holds a sweep with other settings, or sweep files without a
            valid ``meta.json`` (both unless ``overwrite``), or no solver applies.
        OutputError: the directory cannot be written, or the sweep does not fit in memory or
            on disk (the estimate is in the message).
        OutputInUseError: another sweep is writing to ``out_dir``.
        ClusterError: the cluster cannot be reached, or a part kept killing its workers.
        KeyboardInterrupt: finished parts stay on disk; rerun to resume.
    """
    say = report if report is not None else _log.warning
    note = report if report is not None else _log.info
    out = Path(out_dir)
    _check_cluster(config, cluster)
    meta = sweep_meta(arm, config)
    n, memory, disk = resource_estimate(config)
    integrity.check_resources(
        f"--samples {config.samples} ({n} targets × {len(config.solvers)} solvers)",
        memory=memory, disk=disk, directory=out,
    )  # fmt: skip
    # The cluster first: an unreachable scheduler is said before anything is written, and a
    # LocalCluster's workers start while the targets are built and the parts checked.
    with open_executor(cluster, note) as executor:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise OutputError(f"cannot create output directory {out}: {err.strerror}") from None
        with integrity.OutputLock(out):
            try:
                (out / "parts").mkdir(exist_ok=True)
            except OSError as err:
                raise OutputError(f"cannot create output directory {out}: {err.strerror}") from None
            _prepare(out, meta, overwrite=overwrite, say=say)
            integrity.atomic_write_text(out / "meta.json", json.dumps(meta, indent=2) + "\n")
            run = _Run(arm.in_root(), config, out, meta["fingerprint"], say)
            return run.execute(executor, progress, note)


def _check_cluster(config: SweepConfig, cluster: ClusterSpec | Executor) -> None:
    """Only the built-in solvers run on a cluster (workers know no solver registered here)."""
    if not isinstance(cluster, (ClusterSpec, Executor)):
        raise InvalidInputError("cluster", "an arm_ik.cluster.ClusterSpec or Executor",
                                repr(cluster))  # fmt: skip
    if cluster.in_process:
        return
    fallback = config.solver_options.get("paper", {}).get("fallback")
    names = [*config.solvers, *([fallback] if isinstance(fallback, str) else [])]
    local = [name for name in names if name not in BUILTIN_SOLVERS]
    if local:
        raise SweepError(
            f"solver '{local[0]}' is registered in this process only, and Dask workers do not "
            "know it; run this sweep in this process (--workers 1)"
        )


Job = tuple[str, int, str]
"""A part: (target set, first target, solver)."""


class _Run:
    """One run of a sweep in a locked directory: parts reused, solved, verified, assembled."""

    def __init__(
        self, arm: Arm, config: SweepConfig, out: Path, sweep_fp: str, say: Callable[[str], None]
    ) -> None:
        self.arm, self.config, self.out, self.sweep_fp, self.say = arm, config, out, sweep_fp, say
        self.parts = out / "parts"
        self.sets = build_targets(arm, config)
        recorded = {v: _read_skipped(self.parts, v, sweep_fp) for v in config.solvers}
        self.skipped = {v: reason for v, reason in recorded.items() if reason is not None}
        self.done: dict[Job, pa.Table] = {}

    def _where(self, job: Job) -> tuple[Path, str, int]:
        kind, start, solver = job
        step = self.config.part_size
        stop = min(start + step, len(self.sets[kind]))
        fp = part_fingerprint(self.sweep_fp, self.sets[kind], start, stop, solver)
        return part_path(self.parts, kind, start // step, solver), fp, stop - start

    def _task(self, job: Job, arm: Any, threads: int | None) -> PartTask:
        kind, start, solver = job
        path, fp, n = self._where(job)
        ts, rows = self.sets[kind], slice(start, start + n)
        options = dict(self.config.solver_options.get(solver, {}))
        if threads is not None and "threads" in solver_spec(solver).options:
            options.setdefault("threads", threads)  # one task per worker thread
        return PartTask(
            path=str(path), fingerprint=fp, arm=arm, arm_name=self.arm.name, solver=solver,
            poses=np.array(ts.poses[rows]), columns=ts.columns(rows),
            position_tolerance=self.config.position_tolerance,
            orientation_tolerance=self.config.orientation_tolerance, options=options,
        )  # fmt: skip

    def execute(
        self,
        executor: Executor,
        progress: Callable[[int], Iterable[int]] | None,
        note: Callable[[str], None],
    ) -> pa.Table:
        config, sets, out = self.config, self.sets, self.out
        targets = pa.concat_tables([pa.table(ts.columns(full=True)) for ts in sets.values()])
        integrity.write_parquet(out / "targets.parquet", targets, self.sweep_fp)
        step = config.part_size
        starts = {kind: range(0, len(ts), step) for kind, ts in sets.items()}
        jobs = [(k, c, v) for k in sets for c in starts[k] for v in config.solvers]  # part-major
        ticks = iter(progress(len(jobs)) if progress is not None else range(len(jobs)))
        todo: list[Job] = []
        for job in jobs:
            if job[2] not in self.skipped and not self._reuse(job):
                todo.append(job)
                continue
            next(ticks, None)
        if todo:
            self._solve(todo, executor, ticks)
            integrity.remove_temporaries(self.parts)  # left by workers that died mid-write
        for _ in ticks:  # parts of solvers found not to apply
            pass
        solved = sum(1 for job in todo if job in self.done)
        if len(self.done) > solved:
            note(f"resumed: {len(self.done) - solved} parts reused from {self.parts}, "
                 f"{solved} solved")  # fmt: skip
        return self._assemble(starts)

    def _reuse(self, job: Job) -> bool:
        """Whether a valid copy of ``job`` is on disk (then it is read), saying why not."""
        path, fp, n = self._where(job)
        if not path.exists():
            return False
        check = integrity.read_parquet(path, fp, num_rows=n)
        if check.table is not None:
            self.done[job] = check.table
            return True
        self.say(f"recomputing {path.relative_to(self.out.absolute())}: {check.problem}")
        return False

    def _solve(self, todo: list[Job], executor: Executor, ticks: Iterable[int]) -> None:
        arm, threads = arm_ref(self.arm, executor), executor.task_threads
        sent: list[Job] = []
        tick = iter(ticks)

        def tasks() -> Iterable[tuple[PartTask]]:
            for job in todo:
                if job[2] not in self.skipped:  # a solver found not to apply stops here
                    sent.append(job)
                    yield (self._task(job, arm, threads),)

        for i, outcome in executor.run(solve_part, tasks(), name="sweep-part"):
            self._receive(sent[i], outcome)
            next(tick, None)

    def _receive(self, job: Job, outcome: PartOutcome) -> None:
        solver = job[2]
        if outcome.skipped is not None:
            if solver not in self.skipped:
                self.skipped[solver] = outcome.skipped
                integrity.atomic_write_text(
                    self.parts / f"skipped-{solver}.json",
                    json.dumps({"fingerprint": _skip_fingerprint(self.sweep_fp, solver),
                                "reason": outcome.skipped}) + "\n",
                )  # fmt: skip
            return
        path, fp, n = self._where(job)
        check = integrity.read_parquet(path, fp, num_rows=n)
        if check.table is None:
            raise SweepError(
                f"part {path} does not verify after its worker wrote it: {check.problem} (on a "
                "cluster, --out must be on a file system the workers share)"
            )
        self.done[job] = check.table

    def _assemble(self, starts: Mapping[str, range]) -> pa.Table:
        arm, config, sets, out, skipped = self.arm, self.config, self.sets, self.out, self.skipped
        done, sweep_fp = self.done, self.sweep_fp
        ran = [v for v in config.solvers if v not in skipped]
        if not ran:
            raise SweepError(
                f"no solver can handle model '{arm.name}': {'; '.join(skipped.values())}"
            )
        ordered = [done[k, c, v] for k in sets for v in ran for c in starts[k]]
        table = pa.concat_tables(ordered, promote_options="default")
        summary = summarise(table, arm.name) | {"skipped": skipped}
        integrity.write_parquet(out / "results.parquet", table, sweep_fp)
        integrity.atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
        integrity.atomic_write_text(out / "summary.md", summary_markdown(summary))
        return table


# --------------------------------------------------------------------------- internals


def _read_meta(path: Path) -> tuple[dict[str, Any] | None, str]:
    """``meta.json`` of a previous sweep, or ``None`` and what is wrong with it."""
    if not path.is_file():
        return None, "it has no meta.json"
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        return None, f"its meta.json is unreadable ({err})"
    keys = ("config", "model", "solvers")
    if not isinstance(old, dict) or not all(isinstance(old.get(k), dict) for k in keys):
        got = type(old).__name__ if not isinstance(old, dict) else f"keys {sorted(old)}"
        return None, f"its meta.json is not a sweep's (expected an object with {keys}, got {got})"
    return old, ""


def _prepare(
    out: Path, meta: dict[str, Any], *, overwrite: bool, say: Callable[[str], None]
) -> None:
    """Check (or, with ``overwrite``, clear) what ``out`` holds; drop temporaries."""
    parts = out / "parts"
    integrity.remove_temporaries(parts)
    integrity.remove_temporaries(out)
    present = [name for name in SWEEP_FILES if (out / name).exists()]
    n_parts = sum(1 for p in parts.iterdir() if p.is_file())
    if n_parts:
        present.append(f"parts/ ({n_parts} files)")
    if not present:
        return
    if overwrite:
        removed = _clear(out)
        say(f"--overwrite: removed {removed} files of the previous sweep in {out}")
        return
    old, problem = _read_meta(out / "meta.json")
    if old is None:
        raise SweepError(
            f"{out} holds sweep files ({', '.join(present)}) but {problem}; rerun with "
            "--overwrite to discard them, or use another --out"
        )
    differ = [
        f"{k}.{f}"
        for k in ("config", "model", "solvers")
        for f in sorted(set(meta[k]) | set(old[k]))
        if json.dumps(meta[k].get(f), sort_keys=True) != json.dumps(old[k].get(f), sort_keys=True)
    ]
    if differ:
        raise SweepError(
            f"{out} holds a sweep with other settings ({', '.join(differ)}); rerun with "
            "--overwrite to replace it, or use another --out"
        )


def _clear(out: Path) -> int:
    """Remove the files a sweep writes in ``out`` (nothing else); returns how many."""
    paths = [out / name for name in SWEEP_FILES]
    paths += [p for p in (out / "parts").iterdir()
              if p.suffix in (".parquet", ".json", ".txt")]  # fmt: skip
    if (out / "plots").is_dir():
        paths += [p for p in (out / "plots").iterdir() if p.suffix in (".png", ".svg")]
    removed = 0
    for path in paths:
        if path.is_file():
            try:
                path.unlink()
            except OSError as err:
                raise OutputError(f"cannot remove {path}: {err.strerror}") from None
            removed += 1
    return removed


def _skip_fingerprint(sweep_fp: str, solver: str) -> str:
    return integrity.fingerprint(sweep_fp, "skipped", solver)


def _read_skipped(parts: Path, solver: str, sweep_fp: str) -> str | None:
    """The recorded reason ``solver`` does not apply, if recorded by this very sweep."""
    try:
        record = json.loads((parts / f"skipped-{solver}.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("fingerprint") != _skip_fingerprint(
        sweep_fp, solver
    ):
        return None
    return str(record.get("reason", ""))
