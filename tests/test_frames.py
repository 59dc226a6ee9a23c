"""Frames a whole-body user needs: --root/--tip at the CLI, and a base placement that puts FK
and targets in the source model's world, checked against FK of the full human.urdf."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from arm_ik import Arm, load_arm, solve
from arm_ik.catalog import human_urdf_path
from arm_ik.cli import main
from arm_ik.cluster import ArmSpec
from arm_ik.exceptions import InvalidInputError
from arm_ik.pose import orientation_error, position_error

FK_AGREEMENT = 1e-12
"""Arm FK with its base vs FK of the full model [m, rad]: round-off of a few products."""
JUDGE = 1e-5
"""The success rule's tolerances [m, rad]."""
CLAVICLE_OFFSET = 0.399
"""y of both clavicles in middle_pelvis at zero trunk and clavicle angles [m], as printed by
Pinocchio (docs/human_arm.md); the test reads it from Pinocchio and only compares."""
CAPS = {"time_budget": math.inf, "restarts": 50}
"""DLS stopped by caps, not the clock: the same answer on a loaded machine."""
SIDES = {"human-left": ("left_clavicle", "left_hand"),
         "human-right": ("right_clavicle", "right_hand")}  # fmt: skip


@pytest.fixture(scope="module")
def full() -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromUrdf(str(human_urdf_path()))
    return model, model.createData()


def _full_fk(full: tuple[pin.Model, pin.Data], arm: Arm, q: np.ndarray, frame: str) -> np.ndarray:
    """FK of ``frame`` in the whole human (every other joint at neutral), with the arm at q."""
    model, data = full
    out = np.empty((q.shape[0], 4, 4))
    for k, qk in enumerate(q):
        q_full = pin.neutral(model)
        for name, value in zip(arm.joint_names, qk, strict=True):
            q_full[model.joints[model.getJointId(name)].idx_q] = value
        pin.framesForwardKinematics(model, data, q_full)
        out[k] = data.oMf[model.getFrameId(frame)].homogeneous
    return out


@pytest.mark.parametrize("model", list(SIDES))
def test_world_arm_fk_is_full_model_fk(
    model: str, full: tuple[pin.Model, pin.Data], rng: np.random.Generator
) -> None:
    clavicle, hand = SIDES[model]
    arm = load_arm(model, frame="world")
    root_arm = load_arm(model)
    assert arm.world_frame == "middle_pelvis" and root_arm.world_frame == clavicle
    np.testing.assert_array_equal(root_arm.base, np.eye(4))
    neutral = _full_fk(full, arm, np.zeros((1, 7)), clavicle)[0]
    np.testing.assert_allclose(arm.base, neutral, atol=FK_AGREEMENT)
    np.testing.assert_allclose(arm.base[:3, 3], [0.0, CLAVICLE_OFFSET, 0.0], atol=1e-12)
    q = arm.random_q(50, rng)
    expected = _full_fk(full, arm, q, hand)
    got = arm.fk(q)
    assert position_error(expected, got).max() < FK_AGREEMENT, f"{model=}"
    assert orientation_error(expected, got).max() < FK_AGREEMENT, f"{model=}"
    np.testing.assert_allclose(arm.to_root(got), root_arm.fk(q), atol=FK_AGREEMENT)
    assert arm.in_root().world_frame == clavicle and arm.in_root().in_root() is arm.in_root()


@pytest.mark.parametrize("method", ["dls", "analytic"])
def test_solve_takes_world_targets(
    method: str, full: tuple[pin.Model, pin.Data], rng: np.random.Generator
) -> None:
    arm = load_arm("human-left", frame="world")
    q_true = arm.random_q(30, rng)
    targets = _full_fk(full, arm, q_true, "left_hand")  # straight from the whole body
    options = CAPS if method == "dls" else {}
    result = solve(arm, targets, method, **options)
    assert result.success.all(), f"{method=}: {set(result.status)}"
    reached = _full_fk(full, arm, np.asarray(result.q), "left_hand")
    assert position_error(targets, reached).max() <= JUDGE, f"{method=}"
    assert orientation_error(targets, reached).max() <= JUDGE, f"{method=}"
    root = solve(load_arm("human-left"), arm.to_root(targets), method, **options)
    np.testing.assert_array_equal(root.success, result.success)


def test_paper_entries_take_world_targets(rng: np.random.Generator) -> None:
    from arm_ik.paper import paper_ik

    world, root = load_arm("human-left", frame="world"), load_arm("human-left")
    q = world.random_q(20, rng)
    a, b = solve(world, world.fk(q), "paper"), solve(root, root.fk(q), "paper")
    np.testing.assert_array_equal(a.status, b.status)
    np.testing.assert_allclose(a.q, b.q, atol=1e-9)
    one, two = paper_ik(world, world.fk(q[0])), paper_ik(root, root.fk(q[0]))
    assert one.status == two.status
    np.testing.assert_allclose(one.steps.structure_error, two.steps.structure_error, atol=1e-9)


def test_to_root_identity_is_a_fast_path(paper_arm: Arm) -> None:
    poses = paper_arm.fk(np.zeros((3, 7)))
    assert paper_arm.to_root(poses) is poses and paper_arm.in_root() is paper_arm
    world = load_arm("paper", frame="world")
    np.testing.assert_array_equal(world.base, np.eye(4))
    assert world.world_frame == "base_link"  # the DH base transform is inside the chain


def test_base_travels_to_worker_processes(rng: np.random.Generator) -> None:
    arm = load_arm("human-right", frame="world")
    rebuilt = ArmSpec.of(arm).build()
    np.testing.assert_array_equal(rebuilt.base, arm.base)
    assert rebuilt.world_frame == arm.world_frame
    q = arm.random_q(5, rng)
    np.testing.assert_array_equal(rebuilt.fk(q), arm.fk(q))


def test_bad_base_is_refused(paper_arm: Arm) -> None:
    skew = np.eye(4)
    skew[0, 1] = 0.5
    for bad, words in ((skew, "orthonormal"), (np.eye(3), "(4, 4)"), ("I", "real")):
        with pytest.raises(InvalidInputError, match="base") as info:
            dataclasses.replace(paper_arm, base=bad)
        assert words in str(info.value)


# --------------------------------------------------------------------------- the CLI


def test_fk_root_tip_and_frame(capsys: pytest.CaptureFixture[str]) -> None:
    q = ["0.3", "0.2", "-0.1", "1.0", "0.2", "0.1", "0.3"]
    path = str(human_urdf_path())
    assert main(["fk", path, "--root", "left_clavicle", "--tip", "left_hand", "--q", *q]) == 0
    from_urdf = capsys.readouterr().out
    assert main(["fk", "human-left", "--q", *q]) == 0
    builtin = capsys.readouterr().out
    assert (
        "in 'left_clavicle'" in from_urdf
        and from_urdf.split("\n", 3)[3] == builtin.split("\n", 3)[3]
    )
    assert main(["fk", "human-left", "--frame", "world", "--q", *q]) == 0
    world = capsys.readouterr().out
    assert "in 'middle_pelvis'" in world
    pose = load_arm("human-left", frame="world").fk(np.array(q, dtype=float))
    printed = np.array(re.findall(r"-?\d+\.\d*(?:e[-+]\d+)?", world.split("\n", 3)[3]), float)
    np.testing.assert_allclose(printed.reshape(4, 4), pose, atol=1e-6)


def test_sweep_of_a_whole_body_urdf_with_root_and_tip(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s"
    args = ["sweep", "--model", str(human_urdf_path()), "--root", "left_clavicle", "--tip",
            "left_hand", "--solvers", "analytic", "--targets", "joint", "--samples", "40",
            "--no-plots", "--no-progress", "--workers", "1", "--out", str(out)]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err
    assert "| analytic | 40 | 100.0 % |" in capsys.readouterr().out
    meta = json.loads((out / "meta.json").read_text())
    assert (meta["config"]["root"], meta["config"]["tip"]) == ("left_clavicle", "left_hand")
    assert meta["model"]["root_frame"] == "left_clavicle"
    right = [a.replace("left_", "right_") for a in args]
    assert main(right) == 2  # the same --out, another chain
    assert "other settings (config.root, config.tip" in capsys.readouterr().err
