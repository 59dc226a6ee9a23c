"""Population maps: the model rebuilt with each person's segment lengths, one map each, combined.

* :mod:`~arm_ik.population.segments`: :func:`with_segments`, an S-R-S arm rebuilt with other
  upper-arm, forearm and hand lengths (URDF and DH table rewritten along the segments, joints
  and limits kept), and :func:`segment_lengths`, the lengths FK measures;
* :mod:`~arm_ik.population.table`: :func:`read_population`, a CSV of segment lengths checked
  row by row (:class:`~arm_ik.exceptions.PopulationError`);
* :mod:`~arm_ik.population.maps`: :func:`build_population`, every row's exact capability map
  as one Dask job, combined into the fraction of the population reaching each voxel
  (:func:`load_population` reads it).

Example population files are in ``models/population/`` (``docs/capability.md``).
"""

from arm_ik.population.maps import (
    LEVELS,
    PopulationSummary,
    build_population,
    load_population,
    population_arms,
)
from arm_ik.population.segments import SegmentError, SegmentLengths, segment_lengths, with_segments
from arm_ik.population.table import Member, Population, read_population

__all__ = [
    "LEVELS",
    "Member",
    "Population",
    "PopulationSummary",
    "SegmentError",
    "SegmentLengths",
    "build_population",
    "load_population",
    "population_arms",
    "read_population",
    "segment_lengths",
    "with_segments",
]
