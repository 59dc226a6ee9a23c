"""Every bad input: one line and exit 2 at the CLI, an ArmIKError subclass naming the argument
in the API, and nothing left behind."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import arm_ik
from arm_ik import (
    ArmIKError,
    Convention,
    DHRow,
    DHTable,
    DHTableError,
    InvalidInputError,
    ModelLoadError,
    arm_from_dh,
    load_arm,
    load_dh,
    solve,
)
from arm_ik.catalog import human_urdf_path, models_dir
from arm_ik.cli import main
from arm_ik.dls import DLSOptions
from arm_ik.sweep import SweepConfig
from arm_ik.sweep.integrity import LOCK_NAME
from arm_ik.urdf import urdf_from_dh

PAPER_TOML = models_dir() / "paper_arm.toml"
PAPER_URDF = models_dir() / "paper_arm.urdf"
SWEEP = ["sweep", "--solvers", "analytic", "--samples", "40", "--orientations", "2",
         "--no-plots", "--no-progress", "--workers", "1"]  # fmt: skip
LIMITS = 'lower="-3.141592653589793" upper="3.141592653589793"'
AXIS = '<axis xyz="0.0 0.0 1.0"/>'


def _paper_toml(**replace: str) -> str:
    text = PAPER_TOML.read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def _paper_urdf(old: str, new: str) -> str:
    text = PAPER_URDF.read_text()
    assert old in text, old
    return text.replace(old, new, 1)


def _files(tmp_path: Path) -> dict[str, str | bytes]:
    """Input files of the CLI cases, written into ``tmp_path / "in"``."""
    urdf = PAPER_URDF.read_text()
    return {
        "pi0.toml": _paper_toml(**{'alpha = "Pi/2"': 'alpha = "pi/0"'}),
        "ints.toml": 'convention = "standard"\nlength_unit = "m"\nangle_unit = "rad"\n'
        "joints = [1, 2, 3, 4, 5, 6, 7]\n",
        "badname.toml": _paper_toml(**{'name = "shoulder_3"': 'name = "shoulder\\ufffe3"'}),
        "latin1.urdf": urdf.replace('name="paper_arm"', 'name="bras_\xe9"').encode("latin-1"),
        "nolimits.urdf": _paper_urdf(f'<limit effort="100.0" velocity="10.0" {LIMITS}/>', ""),
        "inflimit.urdf": _paper_urdf(LIMITS, 'lower="-inf" upper="3.141592653589793"'),
    }


CLI_CASES: list[tuple[str, list[str], list[str]]] = [
    ("seed -1", [*SWEEP, "--seed", "-1"], ["seed", "non-negative", "-1"]),
    ("huge samples", [*SWEEP, "--samples", "10000000000000"],
     ["--samples 10000000000000", "too large", "of memory", "available", "of disk"]),
    ("grid below the smallest", [*SWEEP, "--samples", "1"], ["samples", "at least 38"]),
    ("solver twice", [*SWEEP, "--solvers", "analytic,analytic"], ["analytic more than once"]),
    ("alpha pi/0", [*SWEEP, "--model", "{in}/pi0.toml"],
     ["pi0.toml", "row 1", "field 'alpha'", "division by zero"]),
    ("joints = [1, ...]", [*SWEEP, "--model", "{in}/ints.toml"], ["ints.toml", "row 1", "table"]),
    ("name lxml cannot write", [*SWEEP, "--model", "{in}/badname.toml"],
     ["badname.toml", "row 3", "field 'name'", "XML"]),
    ("non-UTF-8 URDF", [*SWEEP, "--model", "{in}/latin1.urdf"],
     ["latin1.urdf", "not UTF-8", "0xe9"]),
    ("urdfdom's messages", [*SWEEP, "--model", "{in}/nolimits.urdf"],
     ["nolimits.urdf", "urdfdom", "does not specify limits"]),
    ("inf limit", ["fk", "{in}/inflimit.urdf", "--q", *"0000000"],
     ["inflimit.urdf", "urdfdom", "not a valid float"]),
    ("root on a built-in", [*SWEEP, "--model", "human-left", "--root", "middle_thorax"],
     ["fixed chain", "--model PATH"]),
    ("unknown root", [*SWEEP, "--model", "{human}", "--root", "torso", "--tip", "left_hand"],
     ["unknown frame 'torso'", "left_clavicle"]),
    ("no tip in a whole body", ["fk", "{human}", "--q", *"0000000"], ["leaf body frames", "--tip"]),
    ("urdf --check without -o", ["urdf", str(PAPER_TOML), "--check"], ["--check", "-o OUTPUT"]),
    ("bad --frame", ["fk", "paper", "--frame", "base", "--q", *"0000000"], ["--frame"]),
]  # fmt: skip


@pytest.mark.parametrize(("case", "argv", "words"), CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_cli_bad_input_is_one_line_exit_2_nothing_written(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], case: str, argv: list[str],
    words: list[str],
) -> None:  # fmt: skip
    inputs = tmp_path / "in"
    inputs.mkdir()
    for name, content in _files(tmp_path).items():
        path = inputs / name
        path.write_bytes(content) if isinstance(content, bytes) else path.write_text(content)
    args = [a.format(**{"in": inputs, "human": human_urdf_path()}) for a in argv]
    out = tmp_path / "out"
    if args[0] == "sweep":
        args += ["--out", str(out)]
    try:
        code = main(args)
    except SystemExit as exit_:  # argparse's own errors (a bad choice) exit 2 as well
        code = int(exit_.code or 0)
    captured = capfd.readouterr()  # file descriptors: urdfdom's C++ output would show here
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == 2, f"{case=}: exit {code}, {captured.err!r}"
    assert len(lines) == 1 or (lines and lines[0].startswith("usage:")), f"{case=}: {lines}"
    assert "Traceback" not in captured.err and not captured.out.strip(), f"{case=}"
    for word in words:
        assert word in lines[-1], f"{case=}: {word!r} not in {lines[-1]!r}"
    assert not out.exists(), f"{case=}: left {sorted(p.name for p in out.rglob('*'))}"


def test_meta_json_list_is_refused_and_nothing_changes(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    assert main([*SWEEP, "--out", str(out)]) == 0
    (out / "meta.json").write_text("[]")
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    capfd.readouterr()
    assert main([*SWEEP, "--out", str(out)]) == 2
    err = capfd.readouterr().err.strip()
    assert "\n" not in err and "not a sweep's" in err and "--overwrite" in err
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before
    assert not (out / LOCK_NAME).exists()


def test_urdf_check_with_output_still_works(tmp_path: Path) -> None:
    assert main(["urdf", str(PAPER_TOML), "-o", str(PAPER_URDF), "--check"]) == 0


# --------------------------------------------------------------------------- URDF and names


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        (LIMITS, 'lower="3.141592653589793" upper="-3.141592653589793"',
         ["joint 'shoulder_1'", "lower limit 3.14159 rad is above upper limit -3.14159"]),
        (AXIS, '<axis xyz="0 0 0"/>', ["joint 'shoulder_1'", "not a unit vector"]),
    ],
)  # fmt: skip
def test_bad_joint_is_refused_at_load(tmp_path: Path, old: str, new: str, words: list[str]) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text(_paper_urdf(old, new))
    with pytest.raises(ModelLoadError) as info:
        load_arm(path)
    for word in [str(path), *words]:
        assert word in str(info.value), f"{word!r} not in {info.value}"


def test_infinite_limits_are_refused_naming_the_joint(paper_arm: arm_ik.Arm) -> None:
    upper = np.array(paper_arm.upper)
    upper[2] = np.inf
    with pytest.raises(ModelLoadError, match=r"joint 'shoulder_3': limits must be finite"):
        dataclasses.replace(paper_arm, upper=upper)


def test_huge_limits_still_load(tmp_path: Path) -> None:
    """±1e300 is finite: loading is not the place to judge it."""
    path = tmp_path / "huge.urdf"
    path.write_text(_paper_urdf(LIMITS, 'lower="-1e300" upper="1e300"'))
    arm = load_arm(path)
    assert arm.lower[0] == -1e300 and arm.upper[0] == 1e300


def _table(joint_name: str = "j", robot: str = "arm") -> DHTable:
    rows = tuple(DHRow(0.1, 0.3, 0.05, name=f"{joint_name}{i}") for i in range(7))
    return DHTable(rows, Convention.STANDARD, name=robot)


def test_quoted_names_are_escaped_and_load_in_pinocchio(rng: np.random.Generator) -> None:
    table = _table("sh\"o<u>&'lder ", robot='my "arm" & <co>')
    text = urdf_from_dh(table)
    assert "&quot;" in text and "&lt;" in text and "&amp;" in text
    model = pin.buildModelFromXML(text)
    assert model.names[1] == "sh\"o<u>&'lder 0" and model.name == 'my "arm" & <co>'
    arm = arm_from_dh(table)
    assert arm.joint_names == tuple(r.name for r in table.rows)
    q = rng.uniform(-1, 1, (20, 7))
    assert np.abs(arm.fk(q) - table.fk(q)).max() < 1e-12


@pytest.mark.parametrize(
    ("name", "row", "words"),
    [("a\x00b", 2, ["XML"]), ("a\x0bb", 2, ["XML"]), ("\ufffe", 2, ["XML"]),
     ("\ud800", 2, ["XML"]), ("  ", 2, ["empty"]), ("tool", 2, ["reserved"]),
     ("link_3", 2, ["reserved"]), ("tool_joint", 2, ["reserved"])],
)  # fmt: skip
def test_names_lxml_cannot_write_or_that_clash_name_the_row(
    name: str, row: int, words: list[str]
) -> None:
    rows = [DHRow(0.1, 0.3, 0.05, name=f"j{i}") for i in range(7)]
    rows[row - 1] = dataclasses.replace(rows[row - 1], name=name)
    table = DHTable(tuple(rows), Convention.STANDARD)
    with pytest.raises(DHTableError) as info:
        urdf_from_dh(table)
    assert info.value.row == row and info.value.field == "name"
    for word in words:
        assert word in str(info.value)
    with pytest.raises(DHTableError, match=r"name 'bad\\x01' cannot be written in XML"):
        urdf_from_dh(_table(robot="bad\x01"))


# --------------------------------------------------------------------------- the API, case by case

POSE = load_arm("paper").fk(np.full(7, 0.3))
URDF = models_dir() / "paper_arm.urdf"


def _solve(method: str = "analytic", **kw: Any) -> Callable[[], object]:
    return lambda: solve(load_arm("paper"), POSE, method, **kw)


API_CASES: list[tuple[str, Callable[[], object], str]] = [
    ("load_arm(None)", lambda: load_arm(None), "spec"),  # type: ignore[arg-type]
    ("load_arm(5)", lambda: load_arm(5), "spec"),  # type: ignore[arg-type]
    ("root=5", lambda: load_arm(URDF, root=5), "root"),  # type: ignore[arg-type]
    ("tip=b'tool'", lambda: load_arm(URDF, tip=b"tool"), "tip"),  # type: ignore[arg-type]
    ("frame='base'", lambda: load_arm("paper", frame="base"), "frame"),
    ("solve('paper', T)", lambda: solve("paper", POSE), "arm"),  # type: ignore[arg-type]
    ("string tolerance", _solve(position_tolerance="1e-5"), "position_tolerance"),
    ("None tolerance", _solve(orientation_tolerance=None), "orientation_tolerance"),
    ("bool tolerance", _solve(position_tolerance=True), "position_tolerance"),
    ("NaN tolerance", _solve(position_tolerance=math.nan), "position_tolerance"),
    ("string targets", lambda: solve(load_arm("paper"), "eye"), "targets"),
    ("ragged targets", lambda: solve(load_arm("paper"), [[1, 0], [0]]), "targets"),
    ("complex targets", lambda: solve(load_arm("paper"), POSE + 0j), "targets"),
    ("complex targets, imaginary part", lambda: solve(load_arm("paper"), POSE + 1e-3j), "targets"),
    ("boolean targets", lambda: solve(load_arm("paper"), np.eye(4, dtype=bool)), "targets"),
    ("fallback_options a list", _solve("paper", fallback="dls", fallback_options=[1]),
     "fallback_options"),
    ("fallback_options unknown key", _solve("paper", fallback="dls",
                                            fallback_options={"dampin": 1}), "dampin"),
    ("fallback_options bad value", _solve("paper", fallback="dls",
                                          fallback_options={"step_size": math.inf}), "step_size"),
    ("fallback_options without fallback", _solve("paper", fallback_options={"restarts": 1}),
     "fallback_options"),
    ("inverted elbow_range", _solve("paper", elbow_range=(2.0, 1.0)), "elbow_range"),
    ("elbow_range of three", _solve("paper", elbow_range=(0.1, 1.0, 2.0)), "elbow_range"),
    ("negative structure_tolerance", _solve("paper", structure_tolerance=-1e-5),
     "structure_tolerance"),
    ("NaN structure_tolerance", _solve("paper", structure_tolerance=math.nan),
     "structure_tolerance"),
    ("DLS step_size=inf", _solve("dls", step_size=math.inf), "step_size"),
    ("DLS damping=inf", _solve("dls", damping=math.inf), "damping"),
    ("DLS tolerance=nan", _solve("dls", tolerance=math.nan), "tolerance"),
    ("DLS max_step=-inf", _solve("dls", max_step=-math.inf), "max_step"),
    ("DLS time_budget=True", _solve("dls", time_budget=True), "time_budget"),
    ("DLS workers=True", _solve("dls", workers=True), "workers"),
    ("DLS complex q0", _solve("dls", q0=np.zeros(7) + 1j), "q0"),
    ("DLS progress='yes'", _solve("dls", progress="yes"), "progress"),
    ("fk of complex q", lambda: load_arm("paper").fk(np.zeros(7) + 1j), "q"),
    ("fk of text", lambda: load_arm("paper").fk("0000000"), "q"),
    ("random_q with an int rng", lambda: load_arm("paper").random_q(3, 5), "rng"),  # type: ignore[arg-type]
    ("arm_from_dh(None)", lambda: arm_from_dh(None), "table"),  # type: ignore[arg-type]
    ("load_dh(0) (would read stdin)", lambda: load_dh(0), "path"),  # type: ignore[arg-type]
    ("load_dh n_joints='7'", lambda: load_dh(PAPER_TOML, n_joints="7"), "n_joints"),  # type: ignore[arg-type]
    ("SweepConfig seed=-1", lambda: SweepConfig(seed=-1), "seed"),
    ("SweepConfig solvers='dls'", lambda: SweepConfig(solvers="dls"), "solvers"),  # type: ignore[arg-type]
    ("SweepConfig targets='joint'", lambda: SweepConfig(targets="joint"), "targets"),  # type: ignore[arg-type]
    ("SweepConfig DLS step_size=inf",
     lambda: SweepConfig(solvers=("dls",), solver_options={"dls": {"step_size": math.inf}}),
     "step_size"),
    ("SweepConfig options not a mapping", lambda: SweepConfig(solver_options=[]), "solver_options"),  # type: ignore[arg-type]
]  # fmt: skip


@pytest.mark.parametrize(("case", "call", "argument"), API_CASES, ids=[c[0] for c in API_CASES])
def test_api_misuse_names_the_argument(
    case: str, call: Callable[[], object], argument: str
) -> None:
    with pytest.raises(ArmIKError) as info:
        call()
    assert argument in str(info.value), f"{case=}: {info.value}"
    if isinstance(info.value, InvalidInputError):
        assert info.value.argument == argument or argument in info.value.argument, f"{case=}"


def test_bad_toml_values_name_file_row_and_field(tmp_path: Path) -> None:
    cases = {
        'name = "shoulder_2"': ("name = 2", 2, "name"),
        'alpha = "pi/2"': ('alpha = "pi/0"', 2, "alpha"),
        'upper = "180 deg"': ('upper = "1e400 deg"', 1, "upper"),
    }
    for old, (new, row, field) in cases.items():
        path = tmp_path / "t.toml"
        path.write_text(_paper_toml(**{old: new}))
        with pytest.raises(DHTableError) as info:
            load_dh(path)
        assert (info.value.source, info.value.row, info.value.field) == (str(path), row, field)
    path.write_bytes(b'name = "\xff"\n')
    with pytest.raises(DHTableError, match=r"t\.toml: not UTF-8"):
        load_dh(path)


# --------------------------------------------------------------------------- fuzz over types

WEIRD: list[Any] = [None, "x", b"x", 1j, True, -1, 0, 2.5, math.nan, math.inf, -math.inf,
                    [1, [2]], {"a": 1}, object(), np.zeros(3), np.full((4, 4), 1j), (),
                    ""]  # fmt: skip
"""Values of the wrong type or range for almost every argument."""


def _fuzz_targets() -> dict[str, Callable[[Any], object]]:
    arm = load_arm("paper")
    calls: dict[str, Callable[[Any], object]] = {
        "load_arm(spec)": lambda v: load_arm(v),
        "load_arm(root)": lambda v: load_arm(URDF, root=v),
        "load_arm(tip)": lambda v: load_arm(URDF, tip=v),
        "load_arm(frame)": lambda v: load_arm("paper", frame=v),
        "solve(arm)": lambda v: solve(v, POSE),
        "solve(targets)": lambda v: solve(arm, v),
        "solve(method)": lambda v: solve(arm, POSE, v),
        "solve(position_tolerance)": lambda v: solve(arm, POSE, position_tolerance=v),
        "solve(orientation_tolerance)": lambda v: solve(arm, POSE, orientation_tolerance=v),
        "Arm.fk(q)": lambda v: arm.fk(v),
        "Arm.within_limits(tolerance)": lambda v: arm.within_limits(np.zeros(7), v),
        "Arm.random_q(n)": lambda v: arm.random_q(v, np.random.default_rng(0)),
        "Arm.random_q(rng)": lambda v: arm.random_q(2, v),
        "arm_from_dh(table)": lambda v: arm_from_dh(v),
        "arm_from_dh(name)": lambda v: arm_from_dh(arm.dh, name=v),  # type: ignore[arg-type]
        "load_dh(path)": lambda v: load_dh(v),
        "load_dh(n_joints)": lambda v: load_dh(PAPER_TOML, n_joints=v),
        "DHRow(a)": lambda v: DHRow(v, 0.0, 0.0),
        "DHRow(name)": lambda v: DHRow(0.1, 0.0, 0.0, name=v),
        "DHTable(rows)": lambda v: DHTable(v, Convention.STANDARD),
        "DHTable(name)": lambda v: DHTable(arm.dh.rows, Convention.STANDARD, name=v),  # type: ignore[union-attr]
        "DHTable(transform_base_to_world)": lambda v: DHTable(
            arm.dh.rows, Convention.STANDARD, transform_base_to_world=v),  # type: ignore[union-attr]
    }  # fmt: skip
    for field in dataclasses.fields(SweepConfig):
        calls[f"SweepConfig({field.name})"] = lambda v, f=field.name: SweepConfig(
            **({"solvers": ("paper", "dls")} | {f: v})
        )
    for field in dataclasses.fields(DLSOptions):
        calls[f"DLSOptions({field.name})"] = lambda v, f=field.name: DLSOptions(**{f: v})
        calls[f"solve(dls, {field.name})"] = lambda v, f=field.name: solve(arm, POSE, "dls",
                                                                          **{f: v})  # fmt: skip
    for option in ("preset", "q0", "workers", "progress"):
        calls[f"solve(dls, {option})"] = lambda v, o=option: solve(arm, POSE, "dls", **{o: v})
    for option in ("structure_tolerance", "elbow_range", "fallback", "fallback_options"):
        calls[f"solve(paper, {option})"] = lambda v, o=option: solve(arm, POSE, "paper", **{o: v})
    return calls


def test_fuzz_public_functions_raise_only_arm_ik_errors() -> None:
    """Every public entry, every argument, every weird value: it works or raises ArmIKError."""
    raw: list[str] = []
    calls = _fuzz_targets()
    for where, call in calls.items():
        for value in WEIRD:
            try:
                call(value)
            except ArmIKError:
                pass
            except Exception as err:  # what this test hunts for
                raw.append(f"{where} with {value!r:.30}: {type(err).__name__}: {err!s:.80}")
    assert not raw, f"{len(raw)} raw errors:\n" + "\n".join(raw)
    assert len(calls) > 60


def test_accepted_values_are_not_silently_wrong() -> None:
    """Values the fuzz lets through are ones that mean something."""
    arm = load_arm("paper")
    assert solve(arm, POSE, "dls", time_budget=math.inf, restarts=0).success.all()
    assert solve(arm, POSE, "paper", structure_tolerance=math.inf).q.shape == (1, 7)
    assert arm.random_q(0, np.random.default_rng(0)).shape == (0, 7)
    assert arm.within_limits(np.full(7, 1e6), math.inf)
