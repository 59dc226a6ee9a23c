"""Where chunked jobs run: in this process, on a LocalCluster of this machine, or on Dask.

* :mod:`~arm_ik.cluster.executor`: :class:`ClusterSpec` (``workers``, ``scheduler``, the
  ``ARM_IK_SCHEDULER`` variable) and :class:`Executor`, which runs picklable tasks there and
  yields their results as they finish, with Dask's retries of tasks whose worker died;
* :mod:`~arm_ik.cluster.arm`: :class:`ArmSpec`, what a worker rebuilds an arm from, and the
  per-worker cache of rebuilt arms.

Sweeps (:mod:`arm_ik.sweep`) and the DLS batch runner (:mod:`arm_ik.batch`) run on it. Dask
is imported only when a cluster is opened.
"""

from arm_ik.cluster.arm import ArmRef, ArmSpec, arm_ref, resolve_arm, worker_arm
from arm_ik.cluster.executor import (
    IN_PROCESS,
    SCHEDULER_ENV,
    ClusterSpec,
    Executor,
    open_executor,
)

__all__ = [
    "IN_PROCESS",
    "SCHEDULER_ENV",
    "ArmRef",
    "ArmSpec",
    "ClusterSpec",
    "Executor",
    "arm_ref",
    "open_executor",
    "resolve_arm",
    "worker_arm",
]
