"""The exact closed-form IK of any spherical–revolute–spherical (S-R-S) arm.

The modules follow the computation:

* :mod:`~arm_ik.analytic.geometry`: the per-arm constants, read from the Pinocchio model
  (:func:`srs_geometry`, cached on the arm);
* :mod:`~arm_ik.analytic.swivel`: the swivel angle φ that parameterises the redundancy, and the
  breakpoint equations ``k + C cos φ + S sin φ = 0`` of joint limits and branch boundaries;
* :mod:`~arm_ik.analytic.limits`: joint limits as the closed form checks them, and ``q`` moved
  into them;
* :mod:`~arm_ik.analytic.branches`: the 8 branches at given swivels (:func:`all_solutions`);
* :mod:`~arm_ik.analytic.intervals`: :class:`SwivelSet`, unions of closed swivel intervals;
* :mod:`~arm_ik.analytic.feasible`: the exact feasible swivel set of each target, as a
  partition of the swivel circle with the valid branches of every piece;
* :mod:`~arm_ik.analytic.solver`: the registered solver ``solve(method="analytic")``;
* :mod:`~arm_ik.analytic.kernels` and :mod:`~arm_ik.analytic.compiled`: the same, compiled
  (numba; the default ``backend``), and :class:`Solver` for one pose per call — the numpy
  modules above stay the reference the kernels are tested against;
* :mod:`~arm_ik.analytic.reach`: feasible swivels along a straight reach (a task built on it).
"""

from arm_ik.analytic.branches import N_BRANCHES, BranchSolutions, all_solutions
from arm_ik.analytic.compiled import Solver
from arm_ik.analytic.feasible import (
    SwivelPartition,
    SwivelProfile,
    feasible_swivel,
    feasible_swivels,
    swivel_partition,
    swivel_profile,
)
from arm_ik.analytic.geometry import SRSGeometry, srs_geometry
from arm_ik.analytic.intervals import SwivelSet
from arm_ik.analytic.reach import ReachTask, reach_task
from arm_ik.analytic.solver import BACKENDS, POLICIES, solve_analytic
from arm_ik.analytic.swivel import swivel_of

__all__ = [
    "BACKENDS",
    "N_BRANCHES",
    "POLICIES",
    "BranchSolutions",
    "ReachTask",
    "SRSGeometry",
    "Solver",
    "SwivelPartition",
    "SwivelProfile",
    "SwivelSet",
    "all_solutions",
    "feasible_swivel",
    "feasible_swivels",
    "reach_task",
    "solve_analytic",
    "srs_geometry",
    "swivel_of",
    "swivel_partition",
    "swivel_profile",
]
