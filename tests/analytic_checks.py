"""Independent checks of the feasible-swivel search, shared by the analytic tests."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from hypothesis import strategies as st

from arm_ik.analytic import branches, feasible, limits
from arm_ik.analytic.feasible import Search
from arm_ik.analytic.geometry import SRSGeometry
from arm_ik.dh import Convention, DHRow, DHTable, transform_from_xyz_rpy
from arm_ik.model import LIMIT_TOLERANCE


def direct_masks(geom: SRSGeometry, found: Search) -> tuple[Any, Any, Any]:
    """All 8 branches evaluated at every merged breakpoint and gap midpoint, as bit masks.

    Returns:
        ``(points (N, K), gaps (N, K − 1), exists_any (N,))`` to compare with the search.
    """
    br = found.partition.breaks
    phi = feasible.samples(br)
    k = br.shape[1]
    sub = np.arange(8 if found.elbow.shape[1] == 2 else 4)
    full = 4 * found.elbow[:, sub // 4] + sub % 4
    out = []
    for tolerance, cols in ((limits.POINT_TOLERANCE, slice(None, k)),
                            (LIMIT_TOLERANCE, slice(k, None))):  # fmt: skip
        x = phi[:, cols]
        ang = branches.angles(geom, found.frames, np.where(np.isnan(x), 0.0, x), tolerance)
        valid = branches.validity(geom, ang, tolerance) & ~np.isnan(x)[..., None]
        out.append((valid.astype(np.int64) << full[:, None, :]).sum(axis=-1).astype(np.uint8))
        exists = (ang.exists.any(axis=-1) & ~np.isnan(x)).any(axis=-1)
        out.append(exists)
    direct_points = out[0]
    gaps = np.where(np.nan_to_num(np.diff(br, axis=1), nan=0.0) > 0, out[2], 0).astype(np.uint8)
    # Points take the closure of the (non-empty) gaps either side; where both are empty, the
    # point's own branches count only where two breakpoints meet (an isolated point).
    live = np.where(np.nan_to_num(np.diff(br, axis=1), nan=0.0) > 0, gaps, 0)
    closure = np.zeros(br.shape, dtype=np.uint8)
    closure[:, 1:] |= live
    closure[:, :-1] |= live
    candidate = (closure == 0) & feasible.clustered(br) & ~np.isnan(br)
    points = closure | np.where(candidate, direct_points, 0).astype(np.uint8)
    return points, gaps, out[1] & candidate.any(axis=1) | out[3]


LENGTH = st.floats(-0.4, 0.4)
TWIST = st.floats(0.3, math.pi - 0.3).flatmap(lambda a: st.sampled_from([a, -a]))


ANGLE = st.floats(-math.pi, math.pi)


@st.composite
def srs_tables(draw: st.DrawFn) -> DHTable:
    """Random S-R-S DH tables of both conventions, with offsets, tilted axes and limits."""
    convention = draw(st.sampled_from(list(Convention)))
    # Fields forced to zero so that axes 1-3 and 5-7 meet (row index, field).
    zero = ({(0, "a"), (1, "a"), (1, "d"), (4, "a"), (5, "a"), (5, "d")}
            if convention is Convention.STANDARD
            else {(1, "a"), (2, "a"), (1, "d"), (5, "a"), (6, "a"), (5, "d")})  # fmt: skip
    # Rows whose twist is between two axes of one spherical joint (never parallel).
    twisted = (0, 1, 4, 5) if convention is Convention.STANDARD else (1, 2, 5, 6)
    rows = []
    for i in range(7):
        values = {f: 0.0 if (i, f) in zero else draw(LENGTH) for f in ("a", "d")}
        alpha = draw(TWIST) if i in twisted else draw(ANGLE)
        lo = draw(st.floats(-math.pi, 0.0))
        hi = draw(st.floats(0.5, math.pi))
        rows.append(DHRow(values["a"], alpha, values["d"], draw(ANGLE), f"j{i + 1}", lo, hi))
    base = transform_from_xyz_rpy(draw(st.lists(LENGTH, min_size=3, max_size=3)),
                                  draw(st.lists(ANGLE, min_size=3, max_size=3)))  # fmt: skip
    tool = transform_from_xyz_rpy(draw(st.lists(LENGTH, min_size=3, max_size=3)),
                                  draw(st.lists(ANGLE, min_size=3, max_size=3)))  # fmt: skip
    return DHTable(tuple(rows), convention, name="random_srs",
                   transform_base_to_world=base, transform_tool_to_flange=tool)  # fmt: skip
