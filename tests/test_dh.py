"""DH tables: file format, units, validation errors and textbook FK values."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from tolerances import AGREEMENT, PRINTED

from arm_ik import Convention, DHRow, DHTable, DHTableError, load_dh
from arm_ik.catalog import models_dir
from arm_ik.dh_file import parse_angle

PAPER_TOML = models_dir() / "paper_arm.toml"


def test_paper_table_is_table_1_as_printed() -> None:
    table = load_dh(PAPER_TOML)
    assert table.convention is Convention.STANDARD
    assert [r.a for r in table.rows] == pytest.approx([0, 0, 0.20, 0.25, 0, 0, 0], abs=0)
    assert [r.d for r in table.rows] == [0.0] * 7
    alphas = np.array([r.alpha for r in table.rows]) / (math.pi / 2)
    assert alphas.tolist() == [1, 1, -1, 1, -1, 1, -1]
    elbow = table.rows[3]
    assert math.degrees(elbow.lower) == pytest.approx(15)
    assert math.degrees(elbow.upper) == pytest.approx(160)


@pytest.mark.parametrize(
    ("text", "unit", "expected"),
    [
        ("pi/2", "rad", math.pi / 2),
        ("-Pi/2", "rad", -math.pi / 2),
        ("2*pi/3", "rad", 2 * math.pi / 3),
        ("pi", "deg", math.pi),
        ("15 deg", "rad", math.radians(15)),
        ("0.3rad", "deg", 0.3),
        (90, "deg", math.pi / 2),
        (1.25, "rad", 1.25),
    ],
)
def test_parse_angle(text: object, unit: str, expected: float) -> None:
    assert parse_angle(text, unit) == pytest.approx(expected, abs=AGREEMENT.rounding)


@pytest.mark.parametrize("bad", ["pie", "15 grad", True, [1], "nan deg"])
def test_parse_angle_refuses(bad: object) -> None:
    with pytest.raises(ValueError):
        parse_angle(bad, "rad")


def _variant(tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    text = PAPER_TOML.read_text()
    assert old in text, old
    out = tmp_path / "variant.toml"
    out.write_text(text.replace(old, new, count))
    return out


def test_length_units_agree(tmp_path: Path, rng: np.random.Generator) -> None:
    cm = load_dh(PAPER_TOML)
    text = PAPER_TOML.read_text().replace('length_unit = "cm"', 'length_unit = "mm"')
    text = text.replace("a = 20", "a = 200").replace("a = 25", "a = 250")
    (tmp_path / "mm.toml").write_text(text)
    mm = load_dh(tmp_path / "mm.toml")
    q = rng.uniform(-3, 3, (100, 7))
    assert np.abs(cm.fk(q) - mm.fk(q)).max() < AGREEMENT.fk


@pytest.mark.parametrize(
    ("old", "new", "row", "field"),
    [
        ("a = 20\n", "", 3, "a"),  # missing column
        ("a = 25", "a = nan", 4, "a"),
        ("d = 0\na = 25", "d = inf\na = 25", 4, "d"),
        ('alpha = "-pi/2"', 'alpha = "-pie/2"', 3, "alpha"),
        ('lower = "15 deg"', 'lower = "170 deg"', 4, "lower"),  # lower above upper
        ('alpha = "Pi/2"', "alpha = nan", 1, "alpha"),
        ("a = 25", "a = 25\nlength = 3", 4, "length"),  # unknown column
    ],
)
def test_bad_rows_name_file_row_and_field(
    tmp_path: Path, old: str, new: str, row: int, field: str
) -> None:
    path = _variant(tmp_path, old, new)
    with pytest.raises(DHTableError) as info:
        load_dh(path)
    err = info.value
    assert (err.row, err.field) == (row, field), str(err)
    assert str(path) in str(err) and f"row {row}" in str(err) and field in str(err)


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('convention = "standard"', 'convention = "sideways"', "convention"),
        ('convention = "standard"\n', "", "convention"),
        ('length_unit = "cm"', 'length_unit = "inch"', "length_unit"),
        ('angle_unit = "rad"', 'angle_unit = "grad"', "angle_unit"),
    ],
)
def test_bad_header_fields(tmp_path: Path, old: str, new: str, field: str) -> None:
    path = _variant(tmp_path, old, new)
    with pytest.raises(DHTableError, match=field) as info:
        load_dh(path)
    assert info.value.field == field and str(path) in str(info.value)


def test_wrong_row_count(tmp_path: Path) -> None:
    text = PAPER_TOML.read_text()
    cut = text.rindex("[[joints]]")
    (tmp_path / "six.toml").write_text(text[:cut])
    with pytest.raises(DHTableError, match=r"expected 7 .* found 6"):
        load_dh(tmp_path / "six.toml")
    assert load_dh(tmp_path / "six.toml", n_joints=None).n == 6


def test_missing_and_invalid_files(tmp_path: Path) -> None:
    with pytest.raises(DHTableError, match="cannot read"):
        load_dh(tmp_path / "absent.toml")
    (tmp_path / "broken.toml").write_text("convention = [\n")
    with pytest.raises(DHTableError, match="not valid TOML"):
        load_dh(tmp_path / "broken.toml")


def test_row_validation_in_memory() -> None:
    with pytest.raises(DHTableError, match="finite"):
        DHRow(a=math.nan, alpha=0, d=0)
    with pytest.raises(DHTableError, match="above upper"):
        DHRow(a=0, alpha=0, d=0, lower=1, upper=0)


def test_fk_batch_equals_single(rng: np.random.Generator) -> None:
    table = load_dh(PAPER_TOML)
    q = rng.uniform(-3, 3, (50, 7))
    batch = table.fk(q)
    assert batch.shape == (50, 4, 4)
    assert np.abs(batch[7] - table.fk(q[7])).max() == 0
    frames = table.fk(q, all_frames=True)
    assert frames.shape == (50, 8, 4, 4)
    assert np.abs(frames[:, -1] - batch).max() == 0


# --- Textbook values ------------------------------------------------------------------------
# Standard DH: the Puma 560 of Corke's Robotics Toolbox (mdl_puma560 / models.DH.Puma560),
# whose documentation prints fkine(qz) and fkine(qn).
_PUMA_STANDARD = DHTable(
    rows=(
        DHRow(0, math.pi / 2, 0, name="j1"),
        DHRow(0.4318, 0, 0, name="j2"),
        DHRow(0.0203, -math.pi / 2, 0.15005, name="j3"),
        DHRow(0, math.pi / 2, 0.4318, name="j4"),
        DHRow(0, -math.pi / 2, 0, name="j5"),
        DHRow(0, 0, 0, name="j6"),
    ),
    convention=Convention.STANDARD,
)


@pytest.mark.parametrize(
    ("q", "expected"),
    [
        ([0, 0, 0, 0, 0, 0], [[1, 0, 0, 0.4521], [0, 1, 0, -0.1500], [0, 0, 1, 0.4318]]),
        (
            [0, math.pi / 4, math.pi, 0, math.pi / 4, 0],
            [[0, 0, 1, 0.5963], [0, 1, 0, -0.1501], [-1, 0, 0, -0.01435]],
        ),
    ],
)
def test_standard_textbook_puma560(q: list[float], expected: list[list[float]]) -> None:
    pose = _PUMA_STANDARD.fk(q)
    assert np.abs(pose[:3] - np.array(expected)).max() <= PRINTED.textbook


# Modified DH: Craig, "Introduction to Robotics", the Puma 560 table (Fig. 3.21) and its
# printed closed-form 0T6 (eqs. 3.13-3.14): position and approach vector.
_A2, _A3, _D3, _D4 = 0.4318, 0.0203, 0.15005, 0.4318
_PUMA_MODIFIED = DHTable(
    rows=(
        DHRow(0, 0, 0, name="j1"),
        DHRow(0, -math.pi / 2, 0, name="j2"),
        DHRow(_A2, 0, _D3, name="j3"),
        DHRow(_A3, -math.pi / 2, _D4, name="j4"),
        DHRow(0, math.pi / 2, 0, name="j5"),
        DHRow(0, -math.pi / 2, 0, name="j6"),
    ),
    convention=Convention.MODIFIED,
)


def test_modified_textbook_puma560_closed_form(rng: np.random.Generator) -> None:
    q = rng.uniform(-math.pi, math.pi, (200, 6))
    c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    c23, s23 = np.cos(q[:, 1] + q[:, 2]), np.sin(q[:, 1] + q[:, 2])
    c4, s4 = np.cos(q[:, 3]), np.sin(q[:, 3])
    c5, s5 = np.cos(q[:, 4]), np.sin(q[:, 4])
    reach = _A2 * c2 + _A3 * c23 - _D4 * s23
    position = np.stack(
        [c1 * reach - _D3 * s1, s1 * reach + _D3 * c1, -_A3 * s23 - _A2 * s2 - _D4 * c23], axis=1
    )
    approach = np.stack(
        [
            -c1 * (c23 * c4 * s5 + s23 * c5) - s1 * s4 * s5,
            -s1 * (c23 * c4 * s5 + s23 * c5) + c1 * s4 * s5,
            s23 * c4 * s5 - c23 * c5,
        ],
        axis=1,
    )
    pose = _PUMA_MODIFIED.fk(q)
    assert np.abs(pose[:, :3, 3] - position).max() < AGREEMENT.fk
    assert np.abs(pose[:, :3, 2] - approach).max() < AGREEMENT.fk
