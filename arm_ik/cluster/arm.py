"""What crosses to a worker instead of an :class:`~arm_ik.model.Arm`: its spec, rebuilt once.

Pinocchio objects do not pickle; an :class:`ArmSpec` (the URDF text, root, tip, DH table and
base) does, and rebuilds the same model. A worker process keeps the arms it rebuilt
(:func:`worker_arm`, the :data:`WORKER_ARMS` most recent), so a job's tasks pay for the
rebuild, and for the solvers' per-arm caches, once per worker. In this process no spec is
needed: :func:`arm_ref` hands the arm itself to in-process tasks.
"""

from __future__ import annotations

import dataclasses
import hashlib
import pickle
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
from numpy.typing import NDArray

from arm_ik.dh import DHTable
from arm_ik.model import Arm, arm_from_urdf_text

if TYPE_CHECKING:
    from arm_ik.cluster.executor import Executor

WORKER_ARMS = 32
"""Arms a worker process keeps rebuilt (the least recently used one is dropped first)."""


@dataclass(frozen=True)
class ArmSpec:
    """What a worker process needs to rebuild an :class:`~arm_ik.model.Arm`.

    Attributes:
        urdf: URDF text of the full model.
        name: the arm's name.
        source: where the arm came from.
        root: root frame in the full URDF (``"universe"`` for the model's world).
        tip: tip frame.
        dh: the DH table, if the arm was built from one.
        base: the arm's ``transform_root_to_world``, shape (4, 4).
        world_frame: the name of that world frame.
    """

    urdf: str
    name: str
    source: str
    root: str
    tip: str
    dh: DHTable | None
    base: NDArray[np.float64] | None = None
    world_frame: str | None = None

    @classmethod
    def of(cls, arm: Arm) -> ArmSpec:
        """The spec of ``arm``."""
        return cls(arm.urdf, arm.name, arm.source, arm.root_frame, arm.tip_frame, arm.dh,
                   arm.base, arm.world_frame)  # fmt: skip

    def build(self) -> Arm:
        """Rebuild the arm (same URDF, root, tip and base, hence the same Pinocchio model)."""
        arm = arm_from_urdf_text(self.urdf, name=self.name, source=self.source,
                                 root=self.root, tip=self.tip, dh=self.dh)  # fmt: skip
        return dataclasses.replace(arm, base=self.base, world_frame=self.world_frame)

    def digest(self) -> str:
        """SHA-256 of the pickled spec: equal digests, equal arms (the worker cache's key)."""
        return hashlib.sha256(pickle.dumps(self, protocol=pickle.HIGHEST_PROTOCOL)).hexdigest()


ArmRef: TypeAlias = "Arm | ArmSpec"
"""An arm as a task receives it: the arm itself in this process, its spec on a worker."""

_ARMS: OrderedDict[str, Arm] = OrderedDict()


def worker_arm(spec: ArmSpec) -> Arm:
    """The arm of ``spec``, rebuilt on the first call in this process and kept after."""
    key = spec.digest()
    arm = _ARMS.get(key)
    if arm is None:
        arm = spec.build()
        _ARMS[key] = arm
        while len(_ARMS) > WORKER_ARMS:
            _ARMS.popitem(last=False)
    else:
        _ARMS.move_to_end(key)
    return arm


def arm_ref(arm: Arm, executor: Executor) -> ArmRef:
    """What tasks run by ``executor`` are given for ``arm``: ``arm`` itself, or its spec."""
    return arm if executor.in_process else ArmSpec.of(arm)


def resolve_arm(ref: ArmRef) -> Arm:
    """The arm a task was given (see :func:`arm_ref`)."""
    return ref if isinstance(ref, Arm) else worker_arm(ref)
