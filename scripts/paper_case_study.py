"""The paper's case study, measured: every number in docs/case_study.md is printed here.

Usage: ``.venv/bin/python scripts/paper_case_study.py``
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

import arm_ik
from arm_ik.model import arm_from_dh
from arm_ik.paper import CASE_STUDY, modified_reading, paper_ik, wrist_angles
from arm_ik.pose import orientation_error, position_error

CM = 100.0  # [cm per m]


def _axis(axis: str, angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    out = np.eye(3)
    out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c
    return out


def euler_matches(tolerance: float = 1e-4) -> list[str]:
    """Every composition ``R_a(φ1) R_b(φ2) R_c(φ3)`` (some order of the printed angles) that
    gives the printed rotation of G, written as a product of elementary rotations."""
    printed = np.array(CASE_STUDY.rotation_g)
    out = []
    for axes in itertools.product("xyz", repeat=3):
        if axes[0] == axes[1] or axes[1] == axes[2]:
            continue
        for angles in sorted(set(itertools.permutations(CASE_STUDY.rpy))):
            rot = _axis(axes[0], angles[0]) @ _axis(axes[1], angles[1]) @ _axis(axes[2], angles[2])
            if np.abs(rot - printed).max() < tolerance:
                names = [f"R{a}({v / math.pi:.3g}π)" for a, v in zip(axes, angles, strict=True)]
                out.append(" ".join(names))
    return out


def main() -> int:
    np.set_printoptions(precision=4, suppress=True)
    arm = arm_ik.load_arm("paper")
    assert arm.dh is not None
    arms = {"standard": arm, "modified": arm_from_dh(modified_reading(arm.dh))}
    target = CASE_STUDY.target()
    printed_rot = np.array(CASE_STUDY.rotation_g)

    print("== orientation '(π, π/2, π/4)'")
    for match in euler_matches():
        print(f"  reproduces printed G: {match}")
    print(f"  URDF rpy=(π, π/2, π/4): max |R - printed| = "
          f"{np.abs(target[:3, :3] - printed_rot).max():.2e}")  # fmt: skip

    print("== a. printed algorithm on the case study")
    for name, a in arms.items():
        r = paper_ik(a, target)
        s = r.steps
        print(f"  [{name}] q = {r.q}")
        print(
            f"  [{name}] status {r.status}, success {r.success}; Pinocchio FK error: position "
            f"{r.position_error * CM:.4f} cm, orientation {r.orientation_error:.4f} rad"
        )
        print(
            f"  [{name}] L_t = {s.lt[0] * CM:.4f} cm, Step-four error "
            f"{s.structure_error[0] * CM:.4f} cm, wrist at {s.wrist_position[0] * CM} cm"
        )
        print(f"  [{name}] R_w (eq. 11) =\n{s.rw[0]}")

    print("== b. FK of the published angles", CASE_STUDY.theta)
    for name, a in arms.items():
        reached = a.fk(np.array(CASE_STUDY.theta))
        print(
            f"  [{name}] position {reached[:3, 3] * CM} cm; distance from target "
            f"{position_error(target, reached) * CM:.4f} cm; orientation error "
            f"{orientation_error(target, reached):.4f} rad"
        )
        print(f"  [{name}] rotation\n{reached[:3, :3]}")
        print(f"  [{name}] |wrist| = {np.linalg.norm(reached[:3, 3]) * CM:.4f} cm")

    print("== c. θ4 from eq. (7)")
    la, lb = 20.0, 25.0
    lt = float(np.linalg.norm(CASE_STUDY.position_cm))
    cosine = (la**2 + lb**2 - lt**2) / (2 * la * lb)
    print(
        f"  L_t = {lt:.4f} cm (printed {CASE_STUDY.lt_cm}); argument {cosine:.6f}; "
        f"cos⁻¹ = {math.acos(cosine):.4f}; π − cos⁻¹ = {math.pi - math.acos(cosine):.4f} rad "
        f"(printed {CASE_STUDY.theta[3]})"
    )
    distance = math.sqrt(la**2 + lb**2 + 2 * la * lb * math.cos(CASE_STUDY.theta[3]))
    print(f"  |wrist| with printed θ4 (standard reading) = {distance:.4f} cm")

    print("== d. printed R_w")
    rw = np.array(CASE_STUDY.rw)
    print(
        f"  |R_wᵀR_w − I| max = {np.abs(rw.T @ rw - np.eye(3)).max():.4f}, "
        f"det = {np.linalg.det(rw):.4f}"
    )
    for name, a in arms.items():
        dh = a.dh
        assert dh is not None
        frames = dh.fk(np.array(CASE_STUDY.theta), all_frames=True)
        from_printed = frames[3][:3, :3].T @ printed_rot
        print(f"  [{name}] R4ᵀR3ᵀR2ᵀR1ᵀR_g at published θ1..θ4 =\n{from_printed}")
        print(f"  [{name}] max |that − printed R_w| = {np.abs(from_printed - rw).max():.4f}")
    q5, q6, q7 = (float(v[0]) for v in wrist_angles(rw[None]))
    print(
        f"  printed q5, q6, q7 formulas on printed R_w: {q5:.4f}, {q6:.4f}, {q7:.4f} "
        f"(published {CASE_STUDY.theta[4]}, {CASE_STUDY.theta[5]}, {CASE_STUDY.theta[6]})"
    )

    print("== e. printed shoulder equations at the published angles")
    c1, s1 = math.cos(CASE_STUDY.theta[0]), math.sin(CASE_STUDY.theta[0])
    c2, s2 = math.cos(CASE_STUDY.theta[1]), math.sin(CASE_STUDY.theta[1])
    c3, s3 = math.cos(CASE_STUDY.theta[2]), math.sin(CASE_STUDY.theta[2])
    printed = [(-c1 * s2 * c3 - c1 * s3) * lb - c1 * s2 * la,
               -c2 * c3 * lb - c2 * la,
               (-s1 * s2 * c3 + s1 * s3) * lb - s1 * s2 * la]  # fmt: skip
    print(f"  printed equations give {np.array(printed)} cm (target {CASE_STUDY.position_cm})")
    tx, _, tz = CASE_STUDY.position_cm
    print(
        f"  printed q1 formula: atan(t_gz/t_gx) = {math.atan(tz / tx):.4f} "
        f"(published θ1 {CASE_STUDY.theta[0]})"
    )
    arg = math.tan(math.atan(tz / tx)) * (la * tz - la * tx) / (lb * tx - lb * tz)
    print(
        f"  printed q3 formula: acos({arg:.4f}) = {math.acos(arg):.4f} "
        f"(published θ3 {CASE_STUDY.theta[2]})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
