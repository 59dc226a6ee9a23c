"""arm-ik: Pinocchio-validated inverse kinematics of the 7-DOF human arm.

The chain of trust runs one way: a DH table (:mod:`arm_ik.dh`, files in :mod:`arm_ik.dh_file`)
generates a URDF (:mod:`arm_ik.urdf`), Pinocchio loads it (:mod:`arm_ik.model`), and its forward
kinematics judges every solver :func:`solve` runs (:mod:`arm_ik.solve`). The solvers are listed
in :mod:`arm_ik.solvers`: the paper's algorithm as printed (:mod:`arm_ik.paper`), the exact
closed form (:mod:`arm_ik.analytic`) and Pinocchio DLS (:mod:`arm_ik.dls`). Sweeps
(:mod:`arm_ik.sweep`) run them over the workspace, part by part, here or on Dask
(:mod:`arm_ik.cluster`), :mod:`arm_ik.plots` draws the results and
:mod:`arm_ik.cli` is the ``arm-ik`` command. Heavy libraries (matplotlib, pyarrow, yourdfpy,
SciPy, tqdm, numba, Dask) are imported where they are used, so ``import arm_ik`` stays light.
"""

from arm_ik.dh import Convention, DHRow, DHTable
from arm_ik.dh_file import load_dh
from arm_ik.exceptions import (
    ArmIKError,
    ClusterError,
    DHTableError,
    InvalidChainError,
    InvalidInputError,
    InvalidPoseError,
    ModelLoadError,
    NotSRSError,
    OutputError,
    OutputInUseError,
    PopulationError,
    SweepError,
    UnknownFrameError,
    UnknownModelError,
    UnknownSolverError,
    UnsupportedArmError,
)
from arm_ik.model import Arm, arm_from_dh, load_arm
from arm_ik.solve import IKResult, RawSolution, solve, solver_options
from arm_ik.solvers import SOLVERS, register_solver
from arm_ik.trajectory import TrackResult, track
from arm_ik.urdf import urdf_from_dh

__version__ = "0.1.0"

__all__ = [
    "SOLVERS",
    "Arm",
    "ArmIKError",
    "ClusterError",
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
    "OutputError",
    "OutputInUseError",
    "PopulationError",
    "RawSolution",
    "SweepError",
    "TrackResult",
    "UnknownFrameError",
    "UnknownModelError",
    "UnknownSolverError",
    "UnsupportedArmError",
    "arm_from_dh",
    "load_arm",
    "load_dh",
    "register_solver",
    "solve",
    "solver_options",
    "track",
    "urdf_from_dh",
]
