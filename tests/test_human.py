"""The human arms of example-robot-data's human.urdf: loading, limits, FK, and their DH tables.

Every check compares arm-ik's reduced, re-rooted Pinocchio model with an independent
computation: yourdfpy's reading of the same file, Pinocchio FK of the *whole* human model, and
the DH tables ``models/human_{left,right}_arm.toml`` (``q_dh = q_urdf``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from numpy.typing import NDArray
from tolerances import AGREEMENT

from arm_ik import (
    Arm,
    ArmIKError,
    Convention,
    InvalidChainError,
    UnknownFrameError,
    load_arm,
    load_dh,
)
from arm_ik.catalog import human_urdf_path, models_dir
from arm_ik.pose import orientation_error, position_error

SIDES = ("left", "right")
N_DH_CONFIGS = 10_000
"""Random configurations for the DH-table-vs-URDF check (the issue asks for >= 10,000)."""
JOINT_SUFFIXES = ("shoulder_Z", "shoulder_X", "shoulder_Y", "elbow_Z", "elbow_Y", "wrist_Z",
                  "wrist_X")  # fmt: skip
MIRROR = np.diag([1.0, 1.0, -1.0, 1.0])
"""Reflection z -> -z: the sagittal plane of human.urdf (x forward, y up, z to the right)."""


@pytest.fixture(scope="module")
def urdf_path() -> Path:
    return human_urdf_path()


@pytest.fixture(scope="module")
def urdf_doc(urdf_path: Path) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(urdf_path), build_scene_graph=True, load_meshes=False)


@pytest.fixture(scope="module", params=SIDES)
def side(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture(scope="module")
def arm(side: str) -> Arm:
    return load_arm(f"human-{side}")


def _errors(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[float, float]:
    return float(position_error(a, b).max()), float(orientation_error(a, b).max())


def test_arm_loads(side: str, arm: Arm) -> None:
    expected = tuple(f"{side}_{s}" for s in JOINT_SUFFIXES)
    assert arm.joint_names == expected, f"{side=}"
    assert arm.model.nq == arm.model.nv == 7, f"{side=}"
    kinds = {arm.model.joints[j].shortname() for j in range(1, arm.model.njoints)}
    assert kinds <= {"JointModelRX", "JointModelRY", "JointModelRZ",
                     "JointModelRevoluteUnaligned"}, f"{side=} {kinds=}"  # fmt: skip
    assert arm.root_frame == f"{side}_clavicle", f"{side=}"
    assert arm.tip_frame == f"{side}_hand", f"{side=}"
    assert arm.dh is not None and arm.dh.n == 7, f"{side=}"


def test_joints_match_yourdfpy(side: str, arm: Arm, urdf_doc: yourdfpy.URDF) -> None:
    """Type, limits (bit for bit) and axis of each joint, as yourdfpy reads the file."""
    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, np.zeros(7))
    for j, name in enumerate(arm.joint_names, start=1):
        joint = urdf_doc.joint_map[name]
        assert joint.type == "revolute", f"{side=} {name=}"
        assert arm.lower[j - 1] == joint.limit.lower, f"{side=} {name=}"
        assert arm.upper[j - 1] == joint.limit.upper, f"{side=} {name=}"
        # Angular part of the joint's motion subspace = its axis in the joint frame.
        axis = np.asarray(data.joints[j].S).reshape(6)[3:]
        np.testing.assert_allclose(axis, joint.axis, atol=0, err_msg=f"{side=} {name=}")


def test_fk_matches_yourdfpy(
    side: str, arm: Arm, urdf_doc: yourdfpy.URDF, rng: np.random.Generator
) -> None:
    q = arm.random_q(200, rng)
    expected = np.empty((len(q), 4, 4))
    for i, qi in enumerate(q):
        urdf_doc.update_cfg(dict(zip(arm.joint_names, qi, strict=True)))
        expected[i] = urdf_doc.get_transform(f"{side}_hand", f"{side}_clavicle")
    dp, dr = _errors(expected, arm.fk(q))
    assert dp <= AGREEMENT.fk and dr <= AGREEMENT.fk, f"{side=} {dp=} {dr=}"


@pytest.mark.parametrize("others", ["neutral", "random"])
def test_reduced_equals_full_model(
    side: str, arm: Arm, urdf_path: Path, others: str, rng: np.random.Generator
) -> None:
    """The 7-joint arm = the whole human (other joints fixed) seen from the clavicle frame.

    With ``others="random"`` the trunk, clavicle and other limbs move too: the arm in its own
    root frame must not care.
    """
    full = pin.buildModelFromUrdf(str(urdf_path))
    data = full.createData()
    root, tip = full.getFrameId(f"{side}_clavicle"), full.getFrameId(f"{side}_hand")
    idx_q = [full.idx_qs[full.getJointId(n)] for n in arm.joint_names]
    q = arm.random_q(1000, rng)
    expected = np.empty((len(q), 4, 4))
    for i, qi in enumerate(q):
        if others == "neutral":
            q_full = pin.neutral(full)
        else:
            q_full = rng.uniform(full.lowerPositionLimit, full.upperPositionLimit)
        q_full[idx_q] = qi
        pin.framesForwardKinematics(full, data, q_full)
        expected[i] = (data.oMf[root].actInv(data.oMf[tip])).homogeneous
    dp, dr = _errors(expected, arm.fk(q))
    assert dp <= AGREEMENT.fk and dr <= AGREEMENT.fk, f"{side=} {others=} {dp=} {dr=}"


def test_arms_are_mirror_images(rng: np.random.Generator) -> None:
    """human.urdf's axis signs make right = mirror(left) at the *same* joint angles."""
    left, right = load_arm("human-left"), load_arm("human-right")
    np.testing.assert_array_equal(left.lower, right.lower)
    np.testing.assert_array_equal(left.upper, right.upper)
    q = left.random_q(2000, rng)
    dp, dr = _errors(MIRROR @ left.fk(q) @ MIRROR, right.fk(q))
    assert dp <= AGREEMENT.fk and dr <= AGREEMENT.fk, f"{dp=} {dr=}"


# --------------------------------------------------------------------------- DH tables


@pytest.mark.parametrize("within_limits", [True, False])
def test_dh_table_reproduces_urdf(
    side: str, arm: Arm, within_limits: bool, rng: np.random.Generator
) -> None:
    """``DHTable.fk(q)`` equals Pinocchio FK of the URDF arm at ``q_dh = q_urdf``.

    Outside the limits too (angles in [-2π, 2π]): the mapping is an identity, not a fit.
    """
    table = load_dh(models_dir() / f"human_{side}_arm.toml")
    assert table.convention is Convention.STANDARD, f"{side=}"
    assert tuple(table.joint_names) == arm.joint_names, f"{side=}"
    np.testing.assert_array_equal(table.lower, arm.lower, err_msg=f"{side=}")
    np.testing.assert_array_equal(table.upper, arm.upper, err_msg=f"{side=}")
    if within_limits:
        q = arm.random_q(N_DH_CONFIGS, rng)
    else:
        q = rng.uniform(-2 * np.pi, 2 * np.pi, (N_DH_CONFIGS, 7))
    dp, dr = _errors(arm.fk(q), table.fk(q))
    assert dp <= AGREEMENT.fk and dr <= AGREEMENT.fk, f"{side=} {within_limits=} {dp=} {dr=}"


def test_dh_table_as_arm(side: str, arm: Arm, rng: np.random.Generator) -> None:
    """The DH file loaded as an arm (DH -> generated URDF -> Pinocchio) is the same arm."""
    from_dh = load_arm(models_dir() / f"human_{side}_arm.toml")
    assert from_dh.dh is not None and from_dh.joint_names == arm.joint_names, f"{side=}"
    np.testing.assert_array_equal(from_dh.lower, arm.lower, err_msg=f"{side=}")
    q = arm.random_q(1000, rng)
    dp, dr = _errors(arm.fk(q), from_dh.fk(q))
    assert dp <= AGREEMENT.fk and dr <= AGREEMENT.fk, f"{side=} {dp=} {dr=}"


# --------------------------------------------------------------------------- URDF path spec


def test_urdf_path_with_root_and_tip(
    side: str, arm: Arm, urdf_path: Path, rng: np.random.Generator
) -> None:
    by_path = load_arm(urdf_path, root=f"{side}_clavicle", tip=f"{side}_hand")
    assert by_path.joint_names == arm.joint_names, f"{side=}"
    np.testing.assert_array_equal(by_path.lower, arm.lower, err_msg=f"{side=}")
    np.testing.assert_array_equal(by_path.upper, arm.upper, err_msg=f"{side=}")
    q = arm.random_q(200, rng)
    assert np.array_equal(by_path.fk(q), arm.fk(q)), f"{side=}"


@pytest.mark.parametrize("which", ["root", "tip"])
def test_unknown_frame_lists_frames(urdf_path: Path, which: str) -> None:
    names = {"root": "left_clavicle", "tip": "left_hand", which: "left_shoulder_blade"}
    with pytest.raises(UnknownFrameError, match="left_shoulder_blade") as info:
        load_arm(urdf_path, root=names["root"], tip=names["tip"])
    err = info.value
    assert err.name == "left_shoulder_blade", f"{which=}"
    assert {"left_clavicle", "left_hand", "middle_thorax"} <= set(err.available), f"{which=}"
    assert "middle_pelvis" in str(err), f"{which=}: the message should list the frames"


@pytest.mark.parametrize(
    ("root", "n_joints", "first"),
    [("middle_thorax", 8, "left_clavicle_joint_X"), ("left_upperarm", 4, "left_elbow_Z")],
)
def test_chain_not_seven_joints(urdf_path: Path, root: str, n_joints: int, first: str) -> None:
    with pytest.raises(InvalidChainError, match=f"{n_joints} joints") as info:
        load_arm(urdf_path, root=root, tip="left_hand")
    joints = [name for name, _ in info.value.joints]
    assert len(joints) == n_joints and joints[0] == first, f"{root=} {joints=}"


def test_root_not_an_ancestor(urdf_path: Path) -> None:
    with pytest.raises(ArmIKError, match="not an ancestor"):
        load_arm(urdf_path, root="right_clavicle", tip="left_hand")


@pytest.mark.parametrize("side", ["left", "right"])
def test_builtin_human_arm_carries_its_dh_table(side: str) -> None:
    arm = load_arm(f"human-{side}")
    assert arm.dh is not None and arm.dh.name.startswith("human")
    q = np.random.default_rng(5).uniform(arm.lower, arm.upper, (1000, 7))
    assert np.abs(arm.dh.fk(q) - arm.fk(q)).max() < AGREEMENT.fk
