"""Workspace sweeps: every solver over target sets, written in verified, resumable parts.

A sweep is a deterministic function of its :class:`SweepConfig`: the targets come from the
seed, are cut into parts of ``part_size``, and each (target set, part, solver) result is
written to its own Parquet file under ``parts/`` as soon as it is done. Every part carries a
fingerprint of the sweep (settings, model, solver parameters) and of its own chunk of targets
(:mod:`arm_ik.sweep.integrity`); on resume a part is used only when it reads completely and its
fingerprint matches, and is recomputed otherwise, saying why. DLS runs on iteration and restart
caps (:data:`SWEEP_DLS_OPTIONS`), not on a clock, so two runs of one config write the same
table apart from :data:`TIME_COLUMNS`, whether or not they were interrupted and resumed. One
sweep at a time writes to a directory (:class:`~arm_ik.sweep.integrity.OutputLock`).

Files written to the output directory:

* ``meta.json``: the settings, the model (DH table and URDF sha256), solver parameters, the
  sweep's fingerprint, package versions and the date;
* ``targets.parquet``: one row per target (position, quaternion, generating ``q``, grid cell);
* ``results.parquet``: one tidy row per target and solver (see :data:`RESULT_COLUMNS`);
* ``summary.json`` and ``summary.md``: per-solver statistics (:mod:`arm_ik.sweep.summary`).
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import importlib.metadata
import inspect
import json
import logging
import math
import os
import platform
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pyarrow as pa

from arm_ik.dls import PRESETS as DLS_PRESETS
from arm_ik.exceptions import (
    ArmIKError,
    InvalidInputError,
    NotSRSError,
    OutputError,
    SweepError,
    UnsupportedArmError,
)
from arm_ik.model import Arm, load_arm
from arm_ik.solve import (
    ORIENTATION_TOLERANCE,
    POSITION_TOLERANCE,
    check_solver_options,
    check_tolerance,
    solve,
    solver_spec,
)
from arm_ik.solvers import BUILTIN_SOLVERS
from arm_ik.sweep import integrity
from arm_ik.sweep.summary import summarise, summary_markdown
from arm_ik.sweep.targets import (
    TARGET_KINDS,
    TargetSet,
    grid_side,
    grid_size,
    grid_targets,
    joint_targets,
    smallest_grid,
)

DEFAULT_SOLVERS = BUILTIN_SOLVERS
"""Every built-in solver, in registry order."""
DEFAULT_SAMPLES = 10000
"""Default targets per target set (the default sweep must finish in < 2 min on 2 cores)."""
DEFAULT_ORIENTATIONS = 8
"""Default size of the grid's orientation set."""
DEFAULT_PART_SIZE = 250
"""Targets per part file: the unit of writing and of resuming."""
SWEEP_DLS_OPTIONS: Mapping[str, Any] = {"time_budget": math.inf, "restarts": 20}
"""DLS options a sweep sets unless given, when the preset stops on a wall clock: no clock, a
restart cap instead, so results do not depend on the machine's load. 20 restarts take about
as long as the tuned preset's 5 ms budget on the 2-core reference machine, with the same
success rates (``docs/sweeps.md``)."""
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
TARGET_MEMORY = 2000
"""Peak memory [bytes] per target (targets, their table, temporaries): about twice the
0.94 kB measured on the paper arm at 156,616 and 315,528 targets."""
RESULT_ROW_MEMORY = 700
"""Peak memory [bytes] per result row (target × solver): about twice the 0.32 kB measured."""
TARGET_DISK = 250
"""Disk [bytes] per target (``targets.parquet``): about twice the 0.11 kB measured."""
RESULT_ROW_DISK = 350
"""Disk [bytes] per result row (its part and its row of ``results.parquet``): about twice
the 0.17 kB measured."""

_log = logging.getLogger("arm_ik.sweep")


@dataclasses.dataclass(frozen=True)
class SweepConfig:
    """Everything that determines a sweep's results (validated on creation).

    Attributes:
        model: model spec given to :func:`arm_ik.load_arm`.
        solvers: registered solver names, in order, each once.
        targets: target sets to run (``"joint"``, ``"grid"``), each once.
        samples: at most this many targets per set: ``joint`` has exactly ``samples``; ``grid``
            the largest full grid of at most ``samples`` targets (refused below the smallest,
            :func:`~arm_ik.sweep.targets.smallest_grid`).
        seed: seed of the ``joint`` targets (a non-negative integer).
        n_orientations: orientations per grid position.
        part_size: targets per part file (the unit of writing and resuming).
        position_tolerance: success tolerance [m].
        orientation_tolerance: success tolerance [rad].
        solver_options: keyword options per solver name, e.g. ``{"dls": {"workers": 2}}``;
            DLS (and the paper's DLS fallback) gets :data:`SWEEP_DLS_OPTIONS` under the given
            ones when its preset stops on a wall clock (the stored value is the completed one).
        root: root frame of a URDF model (``None``: its default).
        tip: tip frame of a URDF model (``None``: its default).
    """

    model: str = "paper"
    solvers: tuple[str, ...] = DEFAULT_SOLVERS
    targets: tuple[str, ...] = TARGET_KINDS
    samples: int = DEFAULT_SAMPLES
    seed: int = 0
    n_orientations: int = DEFAULT_ORIENTATIONS
    part_size: int = DEFAULT_PART_SIZE
    position_tolerance: float = POSITION_TOLERANCE
    orientation_tolerance: float = ORIENTATION_TOLERANCE
    solver_options: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    root: str | None = None
    tip: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.model, (str, os.PathLike)):
            raise InvalidInputError("model", "a model name or a .toml/.urdf path",
                                    repr(self.model))  # fmt: skip
        object.__setattr__(self, "model", os.fspath(self.model))
        for name in ("root", "tip"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value):
                raise InvalidInputError(name, "a frame name or None", repr(value))
        object.__setattr__(self, "solvers", _names("solvers", self.solvers))
        object.__setattr__(self, "targets", _names("targets", self.targets))
        for name in ("samples", "n_orientations", "part_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
                raise InvalidInputError(name, "a positive integer", repr(value))
            object.__setattr__(self, name, int(value))
        if (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, (int, np.integer))
            or (self.seed < 0)
        ):
            raise InvalidInputError("seed", "a non-negative integer", repr(self.seed))
        object.__setattr__(self, "seed", int(self.seed))
        for name in ("position_tolerance", "orientation_tolerance"):
            object.__setattr__(self, name, check_tolerance(name, getattr(self, name)))
        bad = [t for t in self.targets if t not in TARGET_KINDS]
        if bad:
            raise InvalidInputError("targets", f"some of {', '.join(TARGET_KINDS)}", repr(bad))
        if "grid" in self.targets and self.samples < smallest_grid(self.n_orientations):
            low = smallest_grid(self.n_orientations)
            raise InvalidInputError(
                "samples",
                f"at least {low} for grid targets (the smallest grid: 19 positions × "
                f"{self.n_orientations} orientations), or fewer orientations, or joint targets "
                "only",
                repr(self.samples),
            )
        object.__setattr__(self, "solver_options", self._checked_options())

    def _checked_options(self) -> dict[str, dict[str, Any]]:
        if not isinstance(self.solver_options, Mapping):
            raise InvalidInputError("solver_options", "a mapping solver name → options",
                                    type(self.solver_options).__name__)  # fmt: skip
        for name in self.solvers:
            solver_spec(name)  # unknown names fail here, before any option check
        options: dict[str, dict[str, Any]] = {}
        for name, given in self.solver_options.items():
            if name not in self.solvers:
                raise InvalidInputError("solver_options", f"options of {self.solvers}", repr(name))
            if not isinstance(given, Mapping):
                raise InvalidInputError(f"solver_options[{name!r}]", "a mapping of options",
                                        type(given).__name__)  # fmt: skip
            options[name] = dict(given)
        if "dls" in self.solvers:
            options["dls"] = _dls_caps(options.get("dls", {}))
            if not options["dls"]:
                del options["dls"]
        paper = options.get("paper", {})
        if paper.get("fallback") == "dls" and isinstance(paper.get("fallback_options"), Mapping):
            paper["fallback_options"] = _dls_caps(paper["fallback_options"])
        elif paper.get("fallback") == "dls" and paper.get("fallback_options") is None:
            paper["fallback_options"] = _dls_caps({})
        for name, given in options.items():
            check_solver_options(name, given)
        return options

    def load_arm(self) -> Arm:
        """The arm this config names: ``load_arm(model, root=root, tip=tip)``."""
        return load_arm(self.model, root=self.root, tip=self.tip)


def _dls_caps(given: Mapping[str, Any]) -> dict[str, Any]:
    """DLS options with :data:`SWEEP_DLS_OPTIONS` under them when their preset has a clock."""
    dls = {k: v for k, v in given.items() if v is not None}
    preset = dls.get("preset", "tuned")
    clock = isinstance(preset, str) and preset in DLS_PRESETS and (
        math.isfinite(DLS_PRESETS[preset].time_budget)
    )  # fmt: skip
    return {**SWEEP_DLS_OPTIONS, **dls} if clock and "time_budget" not in dls else dict(given)


def _names(argument: str, value: Any) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, (tuple, list)):
        raise InvalidInputError(argument, "a tuple of names", repr(value))
    names = tuple(value)
    if not names:
        raise InvalidInputError(argument, "at least one name", "none")
    if not all(isinstance(n, str) and n for n in names):
        raise InvalidInputError(argument, "non-empty strings", repr(names))
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InvalidInputError(argument, "each name once", f"{', '.join(twice)} more than once")
    return names


def target_counts(config: SweepConfig) -> dict[str, int]:
    """Number of targets of each set of ``config``, without building them."""
    return {kind: config.samples if kind == "joint" else grid_size(config.samples,
                                                                   config.n_orientations)
            for kind in config.targets}  # fmt: skip


def resource_estimate(config: SweepConfig) -> tuple[int, float, float]:
    """Size of a sweep before it runs: ``(targets, peak memory [bytes], disk [bytes])``.

    From :data:`TARGET_MEMORY`, :data:`RESULT_ROW_MEMORY`, :data:`TARGET_DISK` and
    :data:`RESULT_ROW_DISK`, each about twice what was measured.
    """
    n = sum(target_counts(config).values())
    rows = n * len(config.solvers)
    return n, n * TARGET_MEMORY + rows * RESULT_ROW_MEMORY, n * TARGET_DISK + rows * RESULT_ROW_DISK


def build_targets(arm: Arm, config: SweepConfig) -> dict[str, TargetSet]:
    """The target sets of a sweep in the arm's root frame, regenerated identically."""
    root = arm.in_root()
    sets: dict[str, TargetSet] = {}
    for kind, n in target_counts(config).items():
        if kind == "joint":
            sets[kind] = joint_targets(root, n, np.random.default_rng(config.seed))
        else:
            side = grid_side(config.samples, config.n_orientations)
            sets[kind] = grid_targets(root, side, config.n_orientations)
    return sets


def sweep_meta(arm: Arm, config: SweepConfig) -> dict[str, Any]:
    """The content of ``meta.json``.

    Its ``"config"``, ``"model"`` and ``"solvers"`` entries determine the results: they must
    match for a sweep to resume, and their :func:`~arm_ik.sweep.integrity.fingerprint` is
    ``"fingerprint"`` (the sweep fingerprint every part's own fingerprint starts from).
    """
    dh = None
    if arm.dh is not None:
        dh = {
            "convention": arm.dh.convention.value,
            "rows": [dataclasses.asdict(r) for r in arm.dh.rows],
            "transform_base_to_world": arm.dh.transform_base_to_world.tolist(),
            "transform_tool_to_flange": arm.dh.transform_tool_to_flange.tolist(),
            "source": arm.dh.source,
        }
    versions = {"python": platform.python_version(), "pinocchio": pin.__version__}
    for dist in ("arm-ik", "numpy", "pyarrow", "matplotlib", "tqdm"):
        try:
            versions[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:  # pragma: no cover
            versions[dist] = None
    model = dict(
        name=arm.name, source=arm.source, root_frame=arm.root_frame, tip_frame=arm.tip_frame,
        joint_names=list(arm.joint_names), lower_rad=arm.lower.tolist(),
        upper_rad=arm.upper.tolist(), urdf_sha256=hashlib.sha256(arm.urdf.encode()).hexdigest(),
        dh_table=dh,
    )  # fmt: skip
    # A JSON round trip, so that what is fingerprinted is exactly what meta.json holds.
    determining = json.loads(json.dumps({
        "config": {k: _jsonable(v) for k, v in dataclasses.asdict(config).items()},
        "model": model,
        "solvers": {name: _solver_params(name, config.solver_options.get(name, {}))
                    for name in config.solvers},
    }))  # fmt: skip
    return {
        **determining,
        "fingerprint": integrity.fingerprint(determining),
        "versions": versions,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def part_fingerprint(
    sweep_fingerprint: str, ts: TargetSet, start: int, stop: int, solver: str
) -> str:
    """Fingerprint of one part: the sweep's, the part's identity and its targets' bytes."""
    return integrity.fingerprint(
        sweep_fingerprint, "part", ts.kind, start, stop, solver,
        np.asarray(ts.poses[start:stop]), np.arange(start, stop, dtype=np.int64),
    )  # fmt: skip


def run_sweep(
    arm: Arm,
    config: SweepConfig,
    out_dir: str | Path,
    *,
    overwrite: bool = False,
    progress: Callable[[int], Iterable[int]] | None = None,
    report: Callable[[str], None] | None = None,
) -> pa.Table:
    """Run (or resume) a sweep and write its files; returns the results table.

    Nothing is written before the config, the model and the size have been checked. Then the
    directory is locked, its previous content checked (a sweep with these settings is resumed),
    and every part on disk verified before it is used.

    Args:
        arm: the arm ``config`` names (swept in its root frame whatever its ``base``).
        config: the sweep settings.
        out_dir: output directory (created if missing).
        overwrite: discard whatever sweep ``out_dir`` holds (parts, ``meta.json``, results,
            summaries, figures) instead of refusing one with other or unknown settings.
        progress: wraps ``range(n_jobs)`` to report progress (e.g. ``tqdm``), or ``None``.
        report: receives one line per notable event (a part recomputed and why, files
            removed by ``overwrite``); default: the ``arm_ik.sweep`` logger (warning).

    Raises:
        SweepError: ``out_dir`` holds a sweep with other settings, or sweep files without a
            valid ``meta.json`` (both unless ``overwrite``), or no solver applies.
        OutputError: the directory cannot be written, or the sweep does not fit in memory or
            on disk (the estimate is in the message).
        OutputInUseError: another sweep is writing to ``out_dir``.
        KeyboardInterrupt: finished parts stay on disk; rerun to resume.
    """
    say = report if report is not None else _log.warning
    out = Path(out_dir)
    meta = sweep_meta(arm, config)
    n, memory, disk = resource_estimate(config)
    integrity.check_resources(
        f"--samples {config.samples} ({n} targets × {len(config.solvers)} solvers)",
        memory=memory, disk=disk, directory=out,
    )  # fmt: skip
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
        return _run_locked(arm.in_root(), config, out, meta["fingerprint"], progress, say)


def _run_locked(
    arm: Arm, config: SweepConfig, out: Path, sweep_fp: str,
    progress: Callable[[int], Iterable[int]] | None, say: Callable[[str], None],
) -> pa.Table:  # fmt: skip
    parts = out / "parts"
    sets = build_targets(arm, config)
    targets = pa.concat_tables([pa.table(ts.columns(full=True)) for ts in sets.values()])
    integrity.write_parquet(out / "targets.parquet", targets, sweep_fp)
    step = config.part_size
    starts = {kind: range(0, len(ts), step) for kind, ts in sets.items()}
    jobs = [(k, c, v) for k in sets for c in starts[k] for v in config.solvers]  # part-major
    counter = progress(len(jobs)) if progress is not None else range(len(jobs))
    skipped = {v: reason for v in config.solvers
               if (reason := _read_skipped(parts, v, sweep_fp)) is not None}  # fmt: skip
    done: dict[tuple[str, int, str], pa.Table] = {}
    for i in counter:
        kind, start, solver = jobs[i]
        if solver in skipped:
            continue
        stop = min(start + step, len(sets[kind]))
        path = parts / f"{kind}-{start // step:05d}-{solver}.parquet"
        fp = part_fingerprint(sweep_fp, sets[kind], start, stop, solver)
        if path.exists():
            check = integrity.read_parquet(path, fp, num_rows=stop - start)
            if check.table is not None:
                done[kind, start, solver] = check.table
                continue
            say(f"recomputing {path.relative_to(out)}: {check.problem}")
        try:
            part = _solve_part(arm, config, sets[kind], start, solver)
        except (UnsupportedArmError, NotSRSError) as err:  # the solver does not apply
            skipped[solver] = str(err)
            integrity.atomic_write_text(
                parts / f"skipped-{solver}.json",
                json.dumps({"fingerprint": _skip_fingerprint(sweep_fp, solver),
                            "reason": str(err)}) + "\n",
            )  # fmt: skip
            continue
        integrity.write_parquet(path, part, fp)
        done[kind, start, solver] = part
    ran = [v for v in config.solvers if v not in skipped]
    if not ran:
        raise SweepError(f"no solver can handle model '{arm.name}': {'; '.join(skipped.values())}")
    ordered = [done[k, c, v] for k in sets for v in ran for c in starts[k]]
    table = pa.concat_tables(ordered, promote_options="default")
    summary = summarise(table, arm.name) | {"skipped": skipped}
    integrity.write_parquet(out / "results.parquet", table, sweep_fp)
    integrity.atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    integrity.atomic_write_text(out / "summary.md", summary_markdown(summary))
    return table


# --------------------------------------------------------------------------- internals


def _jsonable(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: _jsonable(v) for k, v in dataclasses.asdict(value).items()}
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value if isinstance(value, (int, float, str, bool, type(None))) else repr(value)


def _solver_params(name: str, options: Mapping[str, Any]) -> dict[str, Any]:
    """Description, keyword defaults and options passed of a solver, for ``meta.json``.

    A solver tuned by presets (a ``preset`` keyword and a module-level ``PRESETS`` dict) also
    gets the values of its preset.
    """
    spec = solver_spec(name)
    keywords = {k: v for k, v in spec.options.items() if v is not inspect.Parameter.empty}
    params: dict[str, Any] = {
        "description": spec.description,
        "defaults": {k: _jsonable(v) for k, v in keywords.items()},
        "options": {k: _jsonable(v) for k, v in options.items()},
    }
    presets = getattr(inspect.getmodule(spec.function), "PRESETS", None)
    preset = options.get("preset", keywords.get("preset"))
    if isinstance(presets, Mapping) and preset in presets:
        params["preset_values"] = _jsonable(presets[preset])
    return params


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


def _solve_part(arm: Arm, config: SweepConfig, ts: TargetSet, start: int, solver: str) -> pa.Table:
    stop = min(start + config.part_size, len(ts))
    try:
        res = solve(
            arm,
            ts.poses[start:stop],
            solver,
            position_tolerance=config.position_tolerance,
            orientation_tolerance=config.orientation_tolerance,
            **config.solver_options.get(solver, {}),
        )
    except (UnsupportedArmError, NotSRSError):
        raise
    except ArmIKError as err:
        raise SweepError(
            f"solver '{solver}' failed on model '{arm.name}': {err} (leave it out with --solvers)"
        ) from None
    q = np.asarray(res.q)
    violation = np.maximum(np.maximum(arm.lower - q, q - arm.upper), 0.0).max(axis=1)
    n = stop - start
    cols: dict[str, Any] = {
        "solver": [solver] * n,
        "success": res.success,
        "status": res.status.tolist(),
        "position_error": res.position_error,
        "orientation_error": res.orientation_error,
        "solve_time": res.solve_time,
        "iterations": res.iterations,
        "joint_limit_violation": violation,
    }
    cols.update({f"q_{i}": q[:, i] for i in range(7)})
    cols.update(ts.columns(slice(start, stop)))
    return pa.table(cols)
