"""DH table files: the TOML format of ``models/*.toml`` and its validation.

A file gives ``convention`` (``standard``/``modified``), ``length_unit`` (``m``/``cm``/``mm``),
``angle_unit`` (``rad``/``deg``) and one ``[[joints]]`` table per joint; see
``models/paper_arm.toml``. Every error names the file, the row and the field.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import tomllib
from numpy.typing import NDArray

from arm_ik.dh import Convention, DHRow, DHTable, transform_from_xyz_rpy
from arm_ik.exceptions import DHTableError, InvalidInputError

LENGTH_UNITS: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001}
ANGLE_UNITS: dict[str, float] = {"rad": 1.0, "deg": math.pi / 180.0}
_ROW_FIELDS = ("name", "a", "alpha", "d", "theta_offset", "lower", "upper")
_REQUIRED_ROW_FIELDS = ("a", "alpha", "d")

_PI_EXPR = re.compile(
    r"^\s*(?P<sign>[+-]?)\s*(?P<num>\d+(?:\.\d*)?|\.\d+)?\s*\*?\s*pi\s*"
    r"(?:/\s*(?P<den>\d+(?:\.\d*)?))?\s*$",
    re.IGNORECASE,
)
_UNIT_EXPR = re.compile(
    r"^\s*(?P<value>[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*(?P<unit>deg|rad)\s*$"
)


def parse_angle(value: Any, unit: str) -> float:
    """Parse an angle from a DH file into radians.

    Accepted: a number (in ``unit``), a multiple of pi (``"pi/2"``, ``"-Pi/2"``,
    ``"2*pi/3"``), or a number with its own unit (``"15 deg"``, ``"0.3 rad"``).

    Raises:
        ValueError: the value is none of those, or not finite.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected an angle, got {value!r}")
    if isinstance(value, (int, float)):
        out = float(value) * ANGLE_UNITS[unit]
    elif isinstance(value, str):
        if m := _PI_EXPR.match(value):
            num = float(m["num"]) if m["num"] else 1.0
            den = float(m["den"]) if m["den"] else 1.0
            if den == 0.0:
                raise ValueError(f"cannot read {value!r} as an angle: division by zero")
            out = (-1.0 if m["sign"] == "-" else 1.0) * num * math.pi / den
        elif m := _UNIT_EXPR.match(value):
            out = float(m["value"]) * ANGLE_UNITS[m["unit"]]
        else:
            raise ValueError(f"cannot read {value!r} as an angle (use 1.2, 'pi/2' or '15 deg')")
    else:
        raise ValueError(f"expected an angle, got {value!r}")
    if not math.isfinite(out):
        raise ValueError(f"must be finite, got {value!r}")
    return out


def _number(value: Any, scale: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected a number, got {value!r}")
    out = float(value) * scale
    if not math.isfinite(out):
        raise ValueError(f"must be finite, got {value!r}")
    return out


def _read_transform(
    spec: Any, key: str, length_scale: float, angle_unit: str, source: str
) -> NDArray[np.float64]:
    if not isinstance(spec, Mapping) or set(spec) - {"xyz", "rpy"}:
        raise DHTableError(
            "must be a table with keys 'xyz' (length unit) and 'rpy' (angle unit)",
            source=source,
            field=key,
        )
    try:
        xyz = [_number(v, length_scale) for v in spec.get("xyz", [0, 0, 0])]
        rpy = [parse_angle(v, angle_unit) for v in spec.get("rpy", [0, 0, 0])]
    except (ValueError, TypeError) as err:
        raise DHTableError(str(err), source=source, field=key) from None
    if len(xyz) != 3 or len(rpy) != 3:
        raise DHTableError("'xyz' and 'rpy' need 3 values each", source=source, field=key)
    return transform_from_xyz_rpy(xyz, rpy)


def _choice(doc: Mapping[str, Any], key: str, options: Sequence[str], source: str) -> str:
    if key not in doc:
        raise DHTableError(f"missing; one of {', '.join(options)}", source=source, field=key)
    value = doc[key]
    if value not in options:
        raise DHTableError(
            f"unknown value {value!r}; expected one of {', '.join(options)}",
            source=source,
            field=key,
        )
    return str(value)


def _read_row(raw: Any, i: int, length_scale: float, angle_unit: str, source: str) -> DHRow:
    """Row ``i`` (1-based) of ``[[joints]]``, in SI units."""
    if not isinstance(raw, Mapping):
        raise DHTableError(f"must be a table of fields, got {raw!r}", source=source, row=i)
    unknown = set(raw) - set(_ROW_FIELDS)
    if unknown:
        raise DHTableError(
            f"unknown field(s) {sorted(unknown)}; allowed: {', '.join(_ROW_FIELDS)}",
            source=source,
            row=i,
            field=sorted(unknown)[0],
        )
    for key in _REQUIRED_ROW_FIELDS:
        if key not in raw:
            raise DHTableError("missing", source=source, row=i, field=key)
    name = raw.get("name", f"joint_{i}")
    if not isinstance(name, str) or not name:
        raise DHTableError(f"must be a non-empty string, got {name!r}", source=source, row=i,
                           field="name")  # fmt: skip
    values: dict[str, Any] = {"name": name}
    for key in ("a", "d"):
        try:
            values[key] = _number(raw[key], length_scale)
        except ValueError as err:
            raise DHTableError(str(err), source=source, row=i, field=key) from None
    for key, default in (("alpha", None), ("theta_offset", 0.0), ("lower", -math.pi),
                         ("upper", math.pi)):  # fmt: skip
        try:
            values[key] = parse_angle(raw[key], angle_unit) if key in raw else default
        except ValueError as err:
            raise DHTableError(str(err), source=source, row=i, field=key) from None
    try:
        return DHRow(**values)
    except DHTableError as err:
        raise DHTableError(err.problem, source=source, row=i, field=err.field) from None


def load_dh(path: str | Path, *, n_joints: int | None = 7) -> DHTable:
    """Read a DH table from a TOML file.

    The file gives ``convention`` (``standard``/``modified``), ``length_unit``
    (``m``/``cm``/``mm``), ``angle_unit`` (``rad``/``deg``), optional ``name``,
    ``citation``, ``base`` and ``tool`` (``{xyz = [...], rpy = [...]}``), and one
    ``[[joints]]`` table per joint with ``a``, ``alpha``, ``d`` and optional ``name``,
    ``theta_offset``, ``lower``, ``upper``. See ``models/paper_arm.toml``.

    Args:
        path: the file.
        n_joints: required number of rows (``None`` accepts any).

    Returns:
        The table, in SI units.

    Raises:
        DHTableError: naming the file, the row and the field that is wrong.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidInputError("path", "a .toml file path (str or os.PathLike)", repr(path))
    if n_joints is not None and (
        isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints < 1
    ):
        raise InvalidInputError("n_joints", "a positive integer or None", repr(n_joints))
    source = str(path)
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except OSError as err:
        raise DHTableError(f"cannot read file: {err.strerror}", source=source) from None
    except tomllib.TOMLDecodeError as err:
        raise DHTableError(f"not valid TOML: {err}", source=source) from None
    except UnicodeDecodeError as err:
        raise DHTableError(f"not UTF-8 text (byte {err.object[err.start]:#04x} at offset "
                           f"{err.start})", source=source) from None  # fmt: skip
    for key in ("name", "citation"):
        if key in doc and not isinstance(doc[key], str):
            raise DHTableError(f"must be a string, got {doc[key]!r}", source=source, field=key)

    convention = Convention(_choice(doc, "convention", [c.value for c in Convention], source))
    length_scale = LENGTH_UNITS[_choice(doc, "length_unit", list(LENGTH_UNITS), source)]
    angle_unit = _choice(doc, "angle_unit", list(ANGLE_UNITS), source)
    raw_rows = doc.get("joints")
    if not isinstance(raw_rows, list) or not raw_rows:
        raise DHTableError("no [[joints]] rows", source=source, field="joints")
    if n_joints is not None and len(raw_rows) != n_joints:
        raise DHTableError(
            f"expected {n_joints} [[joints]] rows, found {len(raw_rows)}",
            source=source,
            field="joints",
        )

    rows = [_read_row(raw, i, length_scale, angle_unit, source)
            for i, raw in enumerate(raw_rows, start=1)]  # fmt: skip
    base = _read_transform(doc.get("base", {}), "base", length_scale, angle_unit, source)
    tool = _read_transform(doc.get("tool", {}), "tool", length_scale, angle_unit, source)
    try:
        return DHTable(
            rows=tuple(rows),
            convention=convention,
            name=str(doc.get("name", Path(path).stem)),
            transform_base_to_world=base,
            transform_tool_to_flange=tool,
            source=source,
            citation=str(doc.get("citation", "")),
        )
    except DHTableError as err:
        raise DHTableError(err.problem, source=source, field=err.field) from None
