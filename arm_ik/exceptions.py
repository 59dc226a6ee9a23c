"""One exception tree for arm-ik, rooted at :class:`ArmIKError`.

Each subclass keeps the data that caused it and builds a message saying what is wrong and,
where it can, how to fix it. Misuse (a bad table, a bad shape, an unknown name) raises; a
target that cannot be reached is *data* (``success=False`` with a status), never an exception.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any


class ArmIKError(Exception):
    """Base class of every error raised by arm-ik.

    Every subclass pickles with its message and attributes intact, whatever its constructor
    takes, so an error raised in a worker process reaches the client as itself.
    """

    def __reduce__(self) -> tuple[Any, ...]:
        return _rebuild, (type(self), self.args, dict(self.__dict__))


def _rebuild(cls: type[ArmIKError], args: tuple[Any, ...], state: dict[str, Any]) -> ArmIKError:
    """Unpickle an error without calling its constructor (which may take other arguments)."""
    err = cls.__new__(cls)
    err.args = args
    err.__dict__.update(state)
    return err


class DHTableError(ArmIKError):
    """A DH table, or the file it was read from, is invalid.

    Attributes:
        source: file the table came from, or ``None`` for an in-memory table.
        row: 1-based row (joint) index, or ``None`` when the problem is not in a row.
        field: name of the offending field, or ``None``.
        problem: what is wrong.
    """

    def __init__(
        self,
        problem: str,
        *,
        source: str | Path | None = None,
        row: int | None = None,
        field: str | None = None,
    ) -> None:
        self.source = None if source is None else str(source)
        self.row = row
        self.field = field
        self.problem = problem
        where = []
        if self.source is not None:
            where.append(self.source)
        if row is not None:
            where.append(f"row {row}")
        if field is not None:
            where.append(f"field '{field}'")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {problem}" if prefix else problem)


class ModelLoadError(ArmIKError):
    """A model spec could not be turned into an arm (missing file, unparsable URDF, ...)."""


class UnknownFrameError(ArmIKError):
    """A frame or link name does not exist in the model.

    Attributes:
        name: the name asked for.
        available: the names that exist.
    """

    def __init__(self, name: str, available: Sequence[str], *, what: str = "frame") -> None:
        self.name = name
        self.available = list(available)
        shown = ", ".join(self.available[:60])
        more = "" if len(self.available) <= 60 else f", ... ({len(self.available)} in all)"
        super().__init__(f"unknown {what} '{name}'; available {what}s: {shown}{more}")


class InvalidChainError(ArmIKError):
    """The selected kinematic chain is not a serial chain of 7 revolute joints.

    Attributes:
        joints: ``(name, type)`` of the joints found in the chain.
    """

    def __init__(self, problem: str, joints: Sequence[tuple[str, str]]) -> None:
        self.joints = list(joints)
        listing = ", ".join(f"{n} ({t})" for n, t in self.joints) or "none"
        super().__init__(f"{problem}; joints in the chain: {listing}")


class NotSRSError(ArmIKError):
    """The arm is not a spherical-revolute-spherical chain.

    Attributes:
        joints: names of the joints whose axes fail to meet.
        distance: how far from meeting they are [m].
    """

    def __init__(self, problem: str, joints: Sequence[str], distance: float) -> None:
        self.joints = list(joints)
        self.distance = float(distance)
        super().__init__(
            f"{problem}: axes of {', '.join(self.joints)} miss a common point by "
            f"{self.distance:.3g} m (tolerance 1e-9 m)"
        )


class InvalidInputError(ArmIKError):
    """An array argument has the wrong shape or holds NaN/inf.

    Attributes:
        argument: the argument's name.
        expected: the expected shape or content.
        got: what was passed.
    """

    def __init__(self, argument: str, expected: str, got: str) -> None:
        self.argument = argument
        self.expected = expected
        self.got = got
        super().__init__(f"argument '{argument}': expected {expected}, got {got}")


class InvalidPoseError(InvalidInputError):
    """A target is not a valid rigid transform (non-orthonormal rotation, bad last row)."""


class UnknownSolverError(ArmIKError):
    """No solver is registered under the requested name.

    Attributes:
        name: the requested name.
        available: the registered names.
    """

    def __init__(self, name: str, available: Sequence[str]) -> None:
        self.name = name
        self.available = sorted(available)
        super().__init__(
            f"unknown IK method '{name}'; available methods: {', '.join(self.available)}"
        )


class UnknownModelError(ArmIKError):
    """A model spec names no built-in model and no existing file."""

    def __init__(self, spec: str, builtin: Sequence[str]) -> None:
        self.spec = spec
        self.builtin = list(builtin)
        super().__init__(
            f"unknown model '{spec}': not a built-in model ({', '.join(self.builtin)}) "
            "and not an existing .toml DH file or .urdf file"
        )


class UnsupportedArmError(ArmIKError):
    """A solver cannot handle this arm (no DH table, or a table not of the shape it assumes).

    Attributes:
        solver: the solver's registered name.
        problem: what about the arm the solver cannot handle.
    """

    def __init__(self, solver: str, problem: str) -> None:
        self.solver = solver
        self.problem = problem
        super().__init__(f"solver '{solver}' cannot handle this arm: {problem}")


class SweepError(ArmIKError):
    """A workspace sweep cannot run or resume (unwritable output, mismatched settings, ...)."""


class ClusterError(ArmIKError):
    """Tasks cannot run where asked.

    A Dask scheduler is unreachable, a local cluster cannot start, or a task kept killing the
    workers it ran on.
    """


class PopulationError(ArmIKError):
    """A population file cannot be used: unreadable, empty, a column missing, a bad value.

    Attributes:
        path: the file.
        problem: what is wrong.
        line: 1-based line of the file (the header is line 1), or ``None``.
        column: the offending column, or ``None``.
    """

    def __init__(self, path: str | Path, problem: str, *, line: int | None = None,
                 column: str | None = None) -> None:  # fmt: skip
        self.path = str(path)
        self.problem = problem
        self.line = line
        self.column = column
        where = [self.path]
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column '{column}'")
        super().__init__(f"{', '.join(where)}: {problem}")


class OutputError(ArmIKError):
    """An output store cannot be written, locked or afforded (unwritable, in use, too large)."""


class OutputInUseError(OutputError):
    """Another live process holds the lock of an output directory.

    Attributes:
        directory: the output directory.
        pid: the process holding it, when it wrote its PID (else ``None``).
    """

    def __init__(self, directory: str | Path, pid: int | None) -> None:
        self.directory = str(directory)
        self.pid = pid
        holder = f"process {pid}" if pid is not None else "another process"
        super().__init__(
            f"{self.directory} is in use by {holder} (another run writing there); wait for it "
            "to finish or use another --out"
        )
