"""The paper's case study, measured (docs/case_study.md; numbers from scripts/paper_case_study.py).

Table 1 in metres (a3 = 0.20 m, a4 = 0.25 m); target [29.71, 13.45, 23.09] cm with the
orientation "(π, π/2, π/4)". Every measured value below is checked against Pinocchio FK.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import arm_ik
from arm_ik.dh import Convention
from arm_ik.model import arm_from_dh
from arm_ik.paper import CASE_STUDY, STATUS_STRUCTURE, modified_reading, paper_ik, wrist_angles
from arm_ik.pose import orientation_error, position_error

SOLVER = "paper"
PRINTED = 1e-4
"""The paper prints 4 decimals: agreement of a recomputed value with a printed one."""
MEASURED = 1e-4
"""Agreement with the values measured by scripts/paper_case_study.py (printed to 4 decimals)."""
CM = 100.0


@pytest.fixture(scope="module")
def arms() -> dict[str, arm_ik.Arm]:
    arm = arm_ik.load_arm("paper")
    assert arm.dh is not None
    modified = modified_reading(arm.dh)
    assert modified.convention is Convention.MODIFIED
    return {"standard": arm, "modified": arm_from_dh(modified)}


def test_orientation_is_urdf_rpy_roll_pi_pitch_half_pi_yaw_quarter_pi() -> None:
    """G's rotation is Rz(π/4) Ry(π/2) Rx(π): URDF roll π, pitch π/2, yaw π/4."""
    rotation = CASE_STUDY.target()[:3, :3]
    assert np.abs(rotation - np.array(CASE_STUDY.rotation_g)).max() < PRINTED


def test_printed_link_lengths_and_lt() -> None:
    lt = float(np.linalg.norm(CASE_STUDY.position_cm))
    assert abs(lt - 39.9592) < MEASURED
    # printed L_t = 39.95 cm is lt truncated, not rounded (39.96)
    assert math.floor(lt * 100) / 100 == CASE_STUDY.lt_cm


def test_a_printed_algorithm_output(arms: dict[str, arm_ik.Arm]) -> None:
    expected_q = [0.6607, -1.8017, 2.2418, 0.9622, 0.5634, 0.2581, -0.6624]
    result = paper_ik(arms["standard"], CASE_STUDY.target())
    assert np.abs(result.q - expected_q).max() < MEASURED, f"{SOLVER=}: {result.q}"
    assert result.status == STATUS_STRUCTURE and not result.success, f"{SOLVER=}"
    assert abs(result.position_error * CM - 21.6104) < MEASURED, f"{SOLVER=}"
    assert abs(result.orientation_error - 2.9017) < MEASURED, f"{SOLVER=}"
    # Step four's own error is Pinocchio's position error: the wrist is the tool.
    assert abs(result.steps.structure_error[0] - result.position_error) < 1e-12, f"{SOLVER=}"
    modified = paper_ik(arms["modified"], CASE_STUDY.target())
    assert modified.status == STATUS_STRUCTURE, f"{SOLVER=}"
    assert abs(modified.position_error * CM - 44.2725) < MEASURED, f"{SOLVER=}"


@pytest.mark.parametrize(
    ("reading", "distance_cm", "angle_rad"),
    [("standard", 13.6347, 3.1004), ("modified", 18.8831, 2.7970)],
)
def test_b_fk_of_published_angles(
    arms: dict[str, arm_ik.Arm], reading: str, distance_cm: float, angle_rad: float
) -> None:
    arm = arms[reading]
    reached = arm.fk(np.array(CASE_STUDY.theta))
    assert arm.dh is not None
    assert np.abs(arm.dh.fk(np.array(CASE_STUDY.theta)) - reached).max() < 1e-12  # DH = Pinocchio
    distance = float(position_error(CASE_STUDY.target(), reached)) * CM
    assert abs(distance - distance_cm) < MEASURED, f"{reading=}: {distance=}"
    angle = float(orientation_error(CASE_STUDY.target(), reached))
    assert abs(angle - angle_rad) < MEASURED, f"{reading=}: {angle=}"
    claimed = float(np.linalg.norm(CASE_STUDY.fk_error_cm))
    assert distance > 1000 * claimed, f"{reading=}: the paper claims {claimed} cm"


def test_c_theta4_from_eq7() -> None:
    la, lb = 20.0, 25.0
    lt = float(np.linalg.norm(CASE_STUDY.position_cm))
    theta4 = math.pi - math.acos((la**2 + lb**2 - lt**2) / (2 * la * lb))
    assert abs(theta4 - 0.9622) < MEASURED
    assert abs(theta4 - CASE_STUDY.theta[3]) > 0.6  # printed 1.5728


def test_c_eq7_theta4_places_the_wrist_at_lt(
    arms: dict[str, arm_ik.Arm], rng: np.random.Generator
) -> None:
    """With eq. (7)'s θ4 the standard chain's wrist is at L_t for any shoulder angles;
    with the printed 1.5728 it is at 31.98 cm."""
    arm = arms["standard"]
    lt = float(np.linalg.norm(CASE_STUDY.position_cm))
    for theta4, expected in ((0.96217767, lt), (CASE_STUDY.theta[3], 31.9843)):
        q = arm.random_q(20, rng)
        q[:, 3] = theta4
        reach = np.linalg.norm(arm.fk(q)[:, :3, 3], axis=1) * CM
        assert np.abs(reach - expected).max() < MEASURED, f"{theta4=}"


def test_d_printed_rw_does_not_follow(arms: dict[str, arm_ik.Arm]) -> None:
    printed = np.array(CASE_STUDY.rw)
    rotation_g = np.array(CASE_STUDY.rotation_g)
    assert abs(np.abs(printed.T @ printed - np.eye(3)).max() - 0.5769) < MEASURED
    assert abs(np.linalg.det(printed) - 0.6552) < MEASURED
    for reading, gap in (("standard", 1.3960), ("modified", 0.9940)):
        dh = arms[reading].dh
        assert dh is not None
        frame4 = dh.fk(np.array(CASE_STUDY.theta), all_frames=True)[3]
        from_printed = frame4[:3, :3].T @ rotation_g  # eq. (11)
        assert abs(np.abs(from_printed - printed).max() - gap) < MEASURED, f"{reading=}"


def test_d_printed_wrist_formulas_on_printed_rw() -> None:
    q5, q6, q7 = (float(v[0]) for v in wrist_angles(np.array(CASE_STUDY.rw)[None]))
    assert abs(q5 - CASE_STUDY.theta[4]) < PRINTED
    # published q6 = 0.904 and q7 = 0.4146 are the formulas' q7 and q6, signs dropped
    assert abs(q6 + CASE_STUDY.theta[6]) < PRINTED and abs(q7 + CASE_STUDY.theta[5]) < PRINTED
