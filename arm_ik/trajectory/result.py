"""The result of :func:`arm_ik.track`: one exact configuration per frame, and where it jumps."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_ik.analytic import SwivelPartition
from arm_ik.numeric import freeze_arrays

STATUS_RECONFIGURE = "reconfigure"
"""The frame is solved, but reaching it from the previous frame takes a step larger than the
continuity threshold: no continuous solution was found (a feasible piece closes and the arm must
change branch or piece). The step is the smallest the search found."""


@dataclass(frozen=True)
class TrackResult:
    """A joint path following a hand path; every array has a leading T (frames) axis.

    Attributes:
        q: joint angles [rad], shape (T, 7): each solved frame is the closed form of
            :func:`arm_ik.analytic.all_solutions` at ``swivel`` and ``branch`` (exact to
            round-off); an unreachable frame holds the analytic solver's closest configuration.
        success: the common success rule (:func:`arm_ik.solve.judge`: Pinocchio FK within the
            tolerances, joints within limits), shape (T,).
        status: ``"ok"``, ``"reconfigure"`` (solved, reached by a jump) or why the frame is
            unreachable (``"too_far"``, ``"too_close"``, ``"no_feasible_swivel"``, ...), (T,).
        swivel: swivel angle [rad] in ``[−π, π]`` (NaN where unreachable), shape (T,).
        branch: branch index ``4·e + 2·s + w`` (−1 where unreachable), shape (T,).
        position_error: Pinocchio-FK position error [m], shape (T,).
        orientation_error: Pinocchio-FK orientation error [rad], shape (T,).
        joint_step: ``max_j |q[t + 1, j] − q[t, j]|`` [rad] (L∞, angles not wrapped),
            shape (T − 1,).
        threshold: the step [rad] above which a frame is a reconfiguration.
        objective: the objective's name; cost: the minimised total (per step its squared norm
            plus ``s⁴/STEEP_STEP²`` of its L∞ norm ``s``, plus the weighted squared residuals)
            [rad²].
        partition: the exact feasible swivel sets of every frame.
        solve_time: wall time of the whole call [s].
    """

    q: NDArray[np.float64]
    success: NDArray[np.bool_]
    status: NDArray[np.str_]
    swivel: NDArray[np.float64]
    branch: NDArray[np.int64]
    position_error: NDArray[np.float64]
    orientation_error: NDArray[np.float64]
    joint_step: NDArray[np.float64]
    threshold: float
    objective: str
    cost: float
    partition: SwivelPartition
    solve_time: float

    def __post_init__(self) -> None:
        freeze_arrays(self)

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def reconfigurations(self) -> NDArray[np.int64]:
        """Frames reached by a jump (status ``"reconfigure"``), sorted."""
        return np.flatnonzero(self.status == STATUS_RECONFIGURE)

    @property
    def success_rate(self) -> float:
        """Fraction of frames solved."""
        return float(np.mean(self.success))

    @property
    def max_step(self) -> float:
        """Largest joint step [rad] between consecutive frames (0 for one frame)."""
        return float(self.joint_step.max(initial=0.0))
