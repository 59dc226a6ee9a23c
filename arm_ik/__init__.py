"""arm-ik: Pinocchio-validated inverse kinematics of the 7-DOF human arm.

The chain of trust runs one way: a DH table (:mod:`arm_ik.dh`) generates a URDF
(:mod:`arm_ik.urdf`), Pinocchio loads it (:mod:`arm_ik.model`) and its forward kinematics
judges every solver registered with :func:`arm_ik.solve`: the paper's algorithm as printed
(:mod:`arm_ik.paper`), the exact closed form (:mod:`arm_ik.analytic`) and Pinocchio DLS
(:mod:`arm_ik.dls`). Sweeps (:mod:`arm_ik.sweep`) run them over the workspace; figures live in
:mod:`arm_ik.plots`, which is not imported here so that ``import arm_ik`` needs no matplotlib.
"""

from arm_ik.analytic import BranchSolutions, all_solutions, feasible_swivel, swivel_of
from arm_ik.case_study import CASE_STUDY, case_study_report
from arm_ik.dh import Convention, DHRow, DHTable
from arm_ik.dh_file import load_dh
from arm_ik.dls import DLSOptions, solve_dls
from arm_ik.exceptions import (
    ArmIKError,
    DHTableError,
    InvalidChainError,
    InvalidInputError,
    InvalidPoseError,
    ModelLoadError,
    NotSRSError,
    SweepError,
    UnknownFrameError,
    UnknownModelError,
    UnknownSolverError,
    UnsupportedArmError,
)
from arm_ik.model import BUILTIN_MODELS, Arm, arm_from_dh, load_arm
from arm_ik.paper import paper_ik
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
from arm_ik.srs import SRSGeometry, srs_geometry
from arm_ik.sweep import SweepConfig, run_sweep
from arm_ik.swivel import SwivelSet
from arm_ik.urdf import urdf_from_dh

__version__ = "0.1.0"

__all__ = [
    "BUILTIN_MODELS",
    "CASE_STUDY",
    "ORIENTATION_TOLERANCE",
    "POSITION_TOLERANCE",
    "SOLVERS",
    "Arm",
    "ArmIKError",
    "BranchSolutions",
    "Convention",
    "DHRow",
    "DHTable",
    "DHTableError",
    "DLSOptions",
    "IKResult",
    "InvalidChainError",
    "InvalidInputError",
    "InvalidPoseError",
    "ModelLoadError",
    "NotSRSError",
    "RawSolution",
    "SRSGeometry",
    "SweepConfig",
    "SweepError",
    "SwivelSet",
    "UnknownFrameError",
    "UnknownModelError",
    "UnknownSolverError",
    "UnsupportedArmError",
    "all_solutions",
    "arm_from_dh",
    "case_study_report",
    "feasible_swivel",
    "load_arm",
    "load_dh",
    "orientation_error",
    "paper_ik",
    "position_error",
    "register_solver",
    "run_sweep",
    "solve",
    "solve_dls",
    "srs_geometry",
    "swivel_of",
    "urdf_from_dh",
]
