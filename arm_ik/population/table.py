"""A population file: one arm per row, its segment lengths [m], a name, a weight.

The file is CSV with a header. Columns (others are ignored):

* ``name`` (required): the arm's name, unique in the file;
* ``upper_arm_m``, ``forearm_m`` (required): shoulder centre → elbow, elbow → wrist centre
  [m] (the S-R-S lengths of :mod:`arm_ik.population.segments`);
* ``hand_m`` (optional, may be empty): wrist centre → tool [m]; empty keeps the model's tip;
* ``source`` (optional): where the row's numbers come from;
* ``weight`` (optional, may be empty): the row's weight in the population map, > 0
  (default 1: rows count equally).

Lines starting with ``#`` are comments. Every problem raises
:class:`~arm_ik.exceptions.PopulationError` naming the file, the line and the column.
"""

from __future__ import annotations

import csv
import hashlib
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arm_ik.exceptions import PopulationError

REQUIRED = ("name", "upper_arm_m", "forearm_m")
"""Columns every population file has."""
OPTIONAL = ("hand_m", "source", "weight")
"""Columns a population file may have."""
_SLUG = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class Member:
    """One row of a population file.

    Attributes:
        name: the arm's name.
        upper_arm: shoulder centre → elbow axis [m], > 0.
        forearm: elbow axis → wrist centre [m], > 0.
        hand: wrist centre → tool [m], > 0, or ``None`` (the model's tip is kept).
        source: where the numbers come from ("" if not given).
        weight: weight in the population map, > 0.
        line: the row's line in the file.
    """

    name: str
    upper_arm: float
    forearm: float
    hand: float | None = None
    source: str = ""
    weight: float = 1.0
    line: int = 0

    @property
    def slug(self) -> str:
        """The name made safe for a directory name."""
        return _SLUG.sub("_", self.name).strip("._") or "arm"

    def as_dict(self) -> dict[str, Any]:
        """The row as JSON values (part of its map's identity; the line is not)."""
        return {"name": self.name, "upper_arm_m": self.upper_arm, "forearm_m": self.forearm,
                "hand_m": self.hand, "source": self.source, "weight": self.weight}  # fmt: skip


@dataclass(frozen=True)
class Population:
    """The rows of a population file, in file order.

    Attributes:
        members: the rows (at least one).
        path: the file they were read from.
        sha256: SHA-256 of the file's bytes.
    """

    members: tuple[Member, ...]
    path: str
    sha256: str

    def __len__(self) -> int:
        return len(self.members)

    def __iter__(self) -> Iterator[Member]:
        return iter(self.members)

    @property
    def weights(self) -> list[float]:
        """The rows' weights normalised to sum 1."""
        total = math.fsum(m.weight for m in self.members)
        return [m.weight / total for m in self.members]

    def directory(self, index: int) -> str:
        """Directory name of row ``index``'s map, e.g. ``03-ansur2_male_p50``."""
        width = max(2, len(str(len(self.members) - 1)))
        return f"{index:0{width}d}-{self.members[index].slug}"


def read_population(path: str | Path) -> Population:
    """Read and check a population file (see the module's docstring).

    Raises:
        PopulationError: the file cannot be read, is empty, lacks a required column, or has
            a row with a missing, non-numeric, non-finite or non-positive length or weight, an
            empty or repeated name.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as err:
        raise PopulationError(p, f"cannot read the population file: {err.strerror}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise PopulationError(p, "not UTF-8 text") from None
    lines = [(i, line) for i, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]  # fmt: skip
    if not lines:
        raise PopulationError(p, "the file is empty (expected a header "
                              f"{','.join(REQUIRED)} and one row per arm)")  # fmt: skip
    reader = csv.reader([line for _, line in lines])
    header = [h.strip() for h in next(reader)]
    head_line = lines[0][0]
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise PopulationError(p, f"missing column(s) {', '.join(missing)} (the header has "
                              f"{', '.join(header) or 'nothing'}; required: {', '.join(REQUIRED)}; "
                              f"optional: {', '.join(OPTIONAL)})", line=head_line)  # fmt: skip
    twice = sorted({h for h in header if header.count(h) > 1})
    if twice:
        raise PopulationError(p, f"column(s) {', '.join(twice)} given twice", line=head_line)
    members: list[Member] = []
    seen: dict[str, int] = {}
    for (line_no, _), cells in zip(lines[1:], reader, strict=True):
        row = {h: (cells[k].strip() if k < len(cells) else "") for k, h in enumerate(header)}
        if len(cells) > len(header):
            raise PopulationError(p, f"{len(cells)} cells for {len(header)} columns",
                                  line=line_no)  # fmt: skip
        name = row["name"]
        if not name:
            raise PopulationError(p, "empty name", line=line_no, column="name")
        if name in seen:
            raise PopulationError(p, f"name {name!r} already on line {seen[name]}",
                                  line=line_no, column="name")  # fmt: skip
        seen[name] = line_no
        hand = _number(p, row, "hand_m", line_no, optional=True)
        weight = _number(p, row, "weight", line_no, optional=True)
        members.append(Member(
            name=name, upper_arm=float(_number(p, row, "upper_arm_m", line_no) or 0),
            forearm=float(_number(p, row, "forearm_m", line_no) or 0), hand=hand,
            source=row.get("source", ""), weight=1.0 if weight is None else weight,
            line=line_no,
        ))  # fmt: skip
    if not members:
        raise PopulationError(p, "no rows after the header (one row per arm expected)",
                              line=head_line)  # fmt: skip
    return Population(members=tuple(members), path=str(p), sha256=hashlib.sha256(raw).hexdigest())


def _number(path: Path, row: dict[str, str], column: str, line: int, *,
            optional: bool = False) -> float | None:  # fmt: skip
    text = row.get(column, "")
    if not text:
        if optional:
            return None
        raise PopulationError(path, "missing value (a length > 0 in metres)", line=line,
                              column=column)  # fmt: skip
    try:
        value = float(text)
    except ValueError:
        raise PopulationError(path, f"not a number: {text!r}", line=line, column=column) from None
    if not math.isfinite(value) or value <= 0:
        what = "a weight > 0" if column == "weight" else "a length > 0 in metres"
        raise PopulationError(path, f"{text!r} is not {what}", line=line, column=column)
    return value
