"""Comparisons of sweep results shared by the integrity and the cluster tests."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from arm_ik.sweep.run import TIME_COLUMNS


def same_rows(a: pa.Table, b: pa.Table) -> None:
    """Two results tables are equal row for row, timings aside (NaN equals NaN)."""
    assert a.column_names == b.column_names
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        if name in TIME_COLUMNS:
            continue
        x, y = (t.column(name).to_numpy(zero_copy_only=False) for t in (a, b))
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f"column {name=} differs"
