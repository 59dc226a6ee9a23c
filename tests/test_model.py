"""load_arm: built-ins, DH files, URDF files with root/tip, and the errors for bad specs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from tolerances import AGREEMENT

from arm_ik import (
    Arm,
    ArmIKError,
    Convention,
    DHRow,
    DHTable,
    InvalidChainError,
    InvalidInputError,
    UnknownFrameError,
    UnknownModelError,
    load_arm,
)
from arm_ik.catalog import models_dir
from arm_ik.pose import orientation_error, position_error
from arm_ik.urdf import urdf_from_dh


def test_paper_arm_basics(paper_arm: Arm) -> None:
    assert paper_arm.joint_names == ("shoulder_1", "shoulder_2", "shoulder_3", "elbow",
                                     "wrist_1", "wrist_2", "wrist_3")  # fmt: skip
    assert paper_arm.tip_frame == "tool"
    assert math.degrees(paper_arm.lower[3]) == pytest.approx(15)
    assert math.degrees(paper_arm.upper[3]) == pytest.approx(160)
    assert paper_arm.fk(np.zeros(7)).shape == (4, 4)
    assert paper_arm.fk(np.zeros((3, 7))).shape == (3, 4, 4)


def test_urdf_file_spec_equals_builtin(paper_arm: Arm, rng: np.random.Generator) -> None:
    from_file = load_arm(models_dir() / "paper_arm.urdf", tip="tool")
    q = rng.uniform(-3, 3, (500, 7))
    a, b = paper_arm.fk(q), from_file.fk(q)
    assert position_error(a, b).max() <= AGREEMENT.fk
    assert orientation_error(a, b).max() <= AGREEMENT.fk
    np.testing.assert_array_equal(from_file.lower, paper_arm.lower)
    # default tip: the unique leaf body frame is the tool link
    assert load_arm(models_dir() / "paper_arm.urdf").tip_frame == "tool"


def test_dh_file_spec(paper_arm: Arm) -> None:
    arm = load_arm(models_dir() / "paper_arm.toml")
    assert arm.dh is not None and arm.dh.convention is Convention.STANDARD
    assert np.abs(arm.fk(np.ones(7)) - paper_arm.fk(np.ones(7))).max() == 0


def test_root_is_honoured(paper_arm: Arm, rng: np.random.Generator) -> None:
    """With root = link_1 the chain has 6 joints: refused, listing them."""
    with pytest.raises(InvalidChainError, match="6 joints") as info:
        load_arm(models_dir() / "paper_arm.urdf", root="link_1", tip="tool")
    assert next(n for n, _ in info.value.joints) == "shoulder_2"


def test_unknown_frames_list_what_exists() -> None:
    with pytest.raises(UnknownFrameError, match=r"available frames: .*tool") as info:
        load_arm(models_dir() / "paper_arm.urdf", tip="hand")
    assert "link_3" in info.value.available
    with pytest.raises(UnknownFrameError, match="unknown frame 'torso'"):
        load_arm(models_dir() / "paper_arm.urdf", root="torso")


def test_not_seven_revolute(tmp_path: Path) -> None:
    six = DHTable(tuple(DHRow(0.1, 0.3, 0.0, name=f"j{i}") for i in range(6)), Convention.STANDARD)
    path = tmp_path / "six.urdf"
    path.write_text(urdf_from_dh(six))
    with pytest.raises(InvalidChainError, match="6 joints, not 7"):
        load_arm(path)
    prismatic = urdf_from_dh(
        DHTable(tuple(DHRow(0.1, 0.3, 0.0, name=f"j{i}") for i in range(7)), Convention.STANDARD)
    ).replace('name="j3" type="revolute"', 'name="j3" type="prismatic"')
    path.write_text(prismatic)
    with pytest.raises(InvalidChainError, match=r"\['j3'\] are not bounded revolute"):
        load_arm(path)


def test_unknown_model(tmp_path: Path) -> None:
    with pytest.raises(UnknownModelError, match="human-left"):
        load_arm("robot-of-theseus")
    (tmp_path / "arm.stl").write_text("solid")
    with pytest.raises(UnknownModelError):
        load_arm(tmp_path / "arm.stl")


def test_bad_q_shapes(paper_arm: Arm) -> None:
    with pytest.raises(InvalidInputError, match=r"shape \(7,\) or \(N, 7\)"):
        paper_arm.fk(np.zeros(6))
    with pytest.raises(InvalidInputError, match="finite"):
        paper_arm.fk(np.full(7, np.nan))


def test_joint_axes_paper(paper_arm: Arm) -> None:
    points, directions = paper_arm.joint_axes()
    np.testing.assert_allclose(points[:3], 0, atol=AGREEMENT.rounding)
    np.testing.assert_allclose(np.linalg.norm(points[3]), 0.20, atol=AGREEMENT.rounding)
    np.testing.assert_allclose(np.linalg.norm(points[4] - points[3]), 0.25, atol=AGREEMENT.rounding)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1, atol=AGREEMENT.rounding)


def test_builtin_refuses_root_and_tip() -> None:
    with pytest.raises(ArmIKError, match="fixed chain"):
        load_arm("human-left", root="middle_thorax")
    with pytest.raises(ArmIKError, match="fixed chain"):
        load_arm("paper", tip="tool")


def test_reroot_leaves_universe_at_identity() -> None:
    arm = load_arm("human-left")
    np.testing.assert_array_equal(arm.model.frames[0].placement.homogeneous, np.eye(4))
    root = arm.model.frames[arm.model.getFrameId("left_clavicle")].placement
    np.testing.assert_allclose(root.homogeneous, np.eye(4), atol=AGREEMENT.rounding)
