"""What a sweep is: :class:`SweepConfig`, its targets, its size, and its ``meta.json``.

A sweep is a deterministic function of its :class:`SweepConfig` (validated on creation): the
targets are regenerated from it (:func:`build_targets`), its size is known before anything runs
(:func:`resource_estimate`), and :func:`sweep_meta` records everything that determines the
results — settings, model, solver parameters — with their fingerprint, which every part's own
fingerprint starts from (:mod:`arm_ik.sweep.integrity`). Running it is :mod:`arm_ik.sweep.run`.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import importlib.metadata
import inspect
import json
import math
import os
import platform
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from arm_ik.dls import PRESETS as DLS_PRESETS
from arm_ik.exceptions import InvalidInputError
from arm_ik.model import Arm, load_arm
from arm_ik.solve import (
    ORIENTATION_TOLERANCE,
    POSITION_TOLERANCE,
    check_solver_options,
    check_tolerance,
    solver_spec,
)
from arm_ik.solvers import BUILTIN_SOLVERS
from arm_ik.sweep import integrity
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
PARALLEL_OPTIONS = ("workers", "cluster")
"""Solver options a sweep refuses: its parts are its unit of parallelism (``cluster=``)."""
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
        solver_options: keyword options per solver name, e.g. ``{"dls": {"restarts": 50}}``;
            DLS (and the paper's DLS fallback) gets :data:`SWEEP_DLS_OPTIONS` under the given
            ones when its preset stops on a wall clock (the stored value is the completed one).
            A solver's own parallelism (:data:`PARALLEL_OPTIONS`) is refused: where the parts
            run is :func:`run_sweep`'s ``cluster``, which does not change the results and so
            is not part of the config.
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
        _refuse_parallel_options(options)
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


def _refuse_parallel_options(options: Mapping[str, Mapping[str, Any]]) -> None:
    for name, given in options.items():
        nested = given.get("fallback_options")
        where = [(f"{name}.{k}", k) for k in given if k in PARALLEL_OPTIONS]
        if isinstance(nested, Mapping):
            where += [(f"{name}.fallback_options.{k}", k) for k in nested if k in PARALLEL_OPTIONS]
        if where:
            raise InvalidInputError(
                f"solver_options ({where[0][0]})",
                "no solver parallelism in a sweep: its parts already run in parallel (arm-ik "
                "sweep --workers N / --scheduler ADDRESS, run_sweep(cluster=...))",
                repr(where[0][1]),
            )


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
