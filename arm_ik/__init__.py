"""arm-ik: Pinocchio-validated inverse kinematics of the 7-DOF human arm.

The chain of trust runs one way: a DH table (:mod:`arm_ik.dh`) generates a URDF
(:mod:`arm_ik.urdf`), Pinocchio loads it (:mod:`arm_ik.model`) and its forward kinematics
judges every solver registered with :func:`arm_ik.solve`.
"""

from arm_ik import analytic, dls, paper  # noqa: F401  (importing registers the solvers)
from arm_ik.dh import Convention, DHRow, DHTable, load_dh
from arm_ik.exceptions import (
    ArmIKError,
    DHTableError,
    InvalidChainError,
    InvalidInputError,
    InvalidPoseError,
    ModelLoadError,
    NotSRSError,
    UnknownFrameError,
    UnknownModelError,
    UnknownSolverError,
)
from arm_ik.model import BUILTIN_MODELS, Arm, arm_from_dh, load_arm
from arm_ik.pose import orientation_error, position_error
from arm_ik.solve import (
    ORIENTATION_TOLERANCE,
    POSITION_TOLERANCE,
    SOLVERS,
    IKResult,
    RawSolution,
    register_solver,
    solve,
)
from arm_ik.urdf import urdf_from_dh

__version__ = "0.1.0"

__all__ = [
    "BUILTIN_MODELS",
    "ORIENTATION_TOLERANCE",
    "POSITION_TOLERANCE",
    "SOLVERS",
    "Arm",
    "ArmIKError",
    "Convention",
    "DHRow",
    "DHTable",
    "DHTableError",
    "IKResult",
    "InvalidChainError",
    "InvalidInputError",
    "InvalidPoseError",
    "ModelLoadError",
    "NotSRSError",
    "RawSolution",
    "UnknownFrameError",
    "UnknownModelError",
    "UnknownSolverError",
    "arm_from_dh",
    "load_arm",
    "load_dh",
    "orientation_error",
    "position_error",
    "register_solver",
    "solve",
    "urdf_from_dh",
]
