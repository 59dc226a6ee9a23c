"""Target sets for workspace sweeps: reachable-by-construction and Cartesian-grid targets.

Two kinds of target set are built, both deterministic functions of the arm and a seed:

* ``joint``: the Pinocchio FK of configurations drawn uniformly within the joint limits, so
  every target is reachable and its generating ``q`` is known.
* ``grid``: positions on a Cartesian grid centred on the shoulder, each combined with every
  orientation of a fixed set spread evenly over SO(3). The grid extends past the arm's reach
  (and covers the hole the elbow limits leave around the shoulder), so it includes targets
  that no solver can reach. The default layout keeps the three planes through the shoulder
  (sagittal, frontal, transverse), which is what the reachability maps show.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from arm_ik.analytic.geometry import srs_geometry
from arm_ik.exceptions import InvalidInputError, NotSRSError
from arm_ik.model import Arm

TARGET_KINDS = ("joint", "grid")
"""Names of the target sets."""
GRID_LAYOUTS = ("slices", "volume")
"""``slices``: the three grid planes through the shoulder; ``volume``: the full 3D grid."""
GRID_MARGIN = 1.15
"""Half-width of the grid as a multiple of the arm's reach (so the grid overshoots it)."""
REACH_SAMPLES = 4096
"""Configurations sampled (with a fixed seed) to estimate the reach [m] of a non-S-R-S arm."""
_REACH_SEED = 20100506
# Constants of the super-Fibonacci spiral (Alexa, CVPR 2022): √2 and a root of ψ⁴ = ψ + 4.
_PHI = math.sqrt(2.0)
_PSI = 1.533751168755204288118041


@dataclass(frozen=True)
class TargetSet:
    """N target poses with where they came from.

    Attributes:
        kind: ``"joint"`` or ``"grid"``.
        poses: ``transform_target_to_root``, shape (N, 4, 4).
        q_source: generating joint angles [rad], shape (N, 7) (NaN for grid targets).
        grid_index: integer grid coordinates of the position, shape (N, 3) (-1 for joint targets);
            the shoulder is at ``(0, 0, 0)``.
        orientation_index: index into the orientation set, shape (N,) (-1 for joint targets).
        shoulder: shoulder centre [m] in the root frame, shape (3,).
        spacing: grid spacing [m] (NaN for joint targets).
    """

    kind: str
    poses: NDArray[np.float64]
    q_source: NDArray[np.float64]
    grid_index: NDArray[np.int64]
    orientation_index: NDArray[np.int64]
    shoulder: NDArray[np.float64]
    spacing: float = math.nan

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or self.kind not in TARGET_KINDS:
            raise InvalidInputError("kind", f"one of {TARGET_KINDS}", repr(self.kind))
        n = self.poses.shape[0]
        for name, shape in (
            ("q_source", (n, 7)),
            ("grid_index", (n, 3)),
            ("orientation_index", (n,)),
            ("shoulder", (3,)),
        ):
            arr = getattr(self, name)
            if arr.shape != shape:
                raise InvalidInputError(name, f"shape {shape}", f"shape {arr.shape}")
        for name in ("poses", "q_source", "grid_index", "orientation_index", "shoulder"):
            getattr(self, name).setflags(write=False)

    def __len__(self) -> int:
        return int(self.poses.shape[0])

    def columns(self, rows: slice = slice(None), *, full: bool = False) -> dict[str, Any]:
        """Tidy columns describing targets ``rows``: set, index, position, grid cell.

        Args:
            rows: which targets.
            full: also the orientation (``quat_x, quat_y, quat_z, quat_w``), the generating
                ``q_source_i`` [rad] and ``grid_spacing`` [m].

        Returns:
            Column name → array (or list) of length ``len(rows)``.
        """
        index = np.array(np.arange(len(self))[rows])
        pos = np.array(self.poses[rows, :3, 3])
        cells = np.array(self.grid_index[rows])
        # Fresh arrays of len(rows): a view would keep all N targets alive in every part.
        cols: dict[str, Any] = {
            "target_set": [self.kind] * index.size, "target_index": index,
            "distance": np.linalg.norm(pos - self.shoulder, axis=1),
            "x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2],
            "grid_i": cells[:, 0], "grid_j": cells[:, 1], "grid_k": cells[:, 2],
            "orientation_index": np.array(self.orientation_index[rows]),
        }  # fmt: skip
        if full:
            quat = np.array([pin.Quaternion(r).coeffs() for r in self.poses[rows, :3, :3]])
            cols.update({f"quat_{c}": quat[:, i] for i, c in enumerate("xyzw")})
            cols.update({f"q_source_{i}": self.q_source[rows, i] for i in range(7)})
            cols["grid_spacing"] = np.full(index.size, self.spacing)
        return cols

    @property
    def distance(self) -> NDArray[np.float64]:
        """Distance [m] of each target position from the shoulder centre, shape (N,)."""
        return np.asarray(np.linalg.norm(self.poses[:, :3, 3] - self.shoulder, axis=1))


def arm_reach(arm: Arm) -> float:
    """Largest distance [m] from the shoulder centre to the tip.

    Exact for an S-R-S arm (the largest shoulder–wrist distance within the elbow limits plus the
    wrist-centre offset of the tip); otherwise the largest over fixed random configurations.
    """
    try:
        geom = srs_geometry(arm)
    except NotSRSError:
        q = arm.random_q(REACH_SAMPLES, np.random.default_rng(_REACH_SEED))
        tips = arm.fk(q)[:, :3, 3]
        return float(np.linalg.norm(tips - arm.shoulder_centre, axis=1).max())
    return geom.reach_max + float(np.linalg.norm(geom.wrist_centre_in_tip))


def so3_orientations(n: int) -> NDArray[np.float64]:
    """``n`` rotations spread evenly over SO(3) (super-Fibonacci spiral), shape (n, 3, 3)."""
    if n < 1:
        raise InvalidInputError("n_orientations", "a positive integer", repr(n))
    s = np.arange(n) + 0.5
    r, big_r = np.sqrt(s / n), np.sqrt(1.0 - s / n)
    alpha, beta = 2.0 * np.pi * s / _PHI, 2.0 * np.pi * s / _PSI
    quat = np.stack(
        [r * np.sin(alpha), r * np.cos(alpha), big_r * np.sin(beta), big_r * np.cos(beta)], axis=1
    )
    return np.stack([pin.Quaternion(*qi[[3, 0, 1, 2]]).toRotationMatrix() for qi in quat])


def joint_targets(arm: Arm, n: int, rng: np.random.Generator) -> TargetSet:
    """``n`` reachable targets: the Pinocchio FK of uniform configurations within the limits."""
    _check_count("samples", n)
    q = arm.random_q(n, rng)
    return TargetSet(
        kind="joint",
        poses=arm.fk(q),
        q_source=q,
        grid_index=np.full((n, 3), -1, dtype=np.int64),
        orientation_index=np.full(n, -1, dtype=np.int64),
        shoulder=arm.shoulder_centre,
    )


def grid_side(n_targets: int, n_orientations: int, layout: str = "slices") -> int:
    """Largest odd number of points per grid axis whose targets number at most ``n_targets``.

    Raises:
        InvalidInputError: ``n_targets`` is below the smallest grid (3 points per axis,
            :func:`smallest_grid`).
    """
    _check_count("samples", n_targets)
    _check_count("n_orientations", n_orientations)
    if not isinstance(layout, str) or layout not in GRID_LAYOUTS:
        raise InvalidInputError("layout", f"one of {GRID_LAYOUTS}", repr(layout))
    low = smallest_grid(n_orientations, layout)
    if n_targets < low:
        raise InvalidInputError("samples", f"at least {low} (the smallest grid: "
                                f"{low // n_orientations} positions × {n_orientations} "
                                "orientations)", repr(n_targets))  # fmt: skip
    positions = n_targets // n_orientations
    # First guess from the closed form, then corrected by one step either way.
    side = int(positions ** (1 / 3)) if layout == "volume" else int(math.sqrt(positions / 3))
    side = max(3, side - side % 2 + 1)
    while side > 3 and _n_positions(side, layout) > positions:
        side -= 2
    while _n_positions(side + 2, layout) <= positions:
        side += 2
    return side


def grid_size(n_targets: int, n_orientations: int, layout: str = "slices") -> int:
    """Number of targets of the grid :func:`grid_side` picks for ``n_targets``."""
    return _n_positions(grid_side(n_targets, n_orientations, layout), layout) * n_orientations


def smallest_grid(n_orientations: int, layout: str = "slices") -> int:
    """Targets of the smallest grid (3 points per axis): 19 positions × orientations."""
    return _n_positions(3, layout) * n_orientations


def grid_targets(arm: Arm, side: int, n_orientations: int, *, layout: str = "slices") -> TargetSet:
    """Cartesian-grid positions around the shoulder × evenly spread orientations.

    Args:
        arm: the arm.
        side: points per grid axis (odd, >= 3); the grid spans ``± GRID_MARGIN × reach``.
        n_orientations: size of the orientation set (:func:`so3_orientations`).
        layout: ``"slices"`` (the three planes through the shoulder) or ``"volume"``.

    Returns:
        ``side``-dependent number of positions × ``n_orientations`` targets, position-major.
    """
    if not isinstance(layout, str) or layout not in GRID_LAYOUTS:
        raise InvalidInputError("layout", f"one of {GRID_LAYOUTS}", repr(layout))
    if side < 3 or side % 2 == 0:
        raise InvalidInputError("side", "an odd integer >= 3", repr(side))
    _check_count("n_orientations", n_orientations)
    shoulder = arm.shoulder_centre
    half = side // 2
    spacing = GRID_MARGIN * arm_reach(arm) / half
    axis = np.arange(-half, half + 1)
    cells = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    if layout == "slices":
        cells = cells[(cells == 0).any(axis=1)]
    rotations = so3_orientations(n_orientations)
    n_pos, n_rot = cells.shape[0], rotations.shape[0]
    poses = np.tile(np.eye(4), (n_pos * n_rot, 1, 1))
    poses[:, :3, :3] = np.tile(rotations, (n_pos, 1, 1))
    poses[:, :3, 3] = np.repeat(shoulder + spacing * cells, n_rot, axis=0)
    n = n_pos * n_rot
    return TargetSet(
        kind="grid",
        poses=poses,
        q_source=np.full((n, 7), np.nan),
        grid_index=np.repeat(cells, n_rot, axis=0).astype(np.int64),
        orientation_index=np.tile(np.arange(n_rot), n_pos).astype(np.int64),
        shoulder=shoulder,
        spacing=float(spacing),
    )


def _n_positions(side: int, layout: str) -> int:
    return side**3 if layout == "volume" else 3 * side**2 - 3 * side + 1


def _check_count(name: str, n: int) -> None:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
        raise InvalidInputError(name, "a positive integer", repr(n))
