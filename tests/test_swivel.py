"""Feasible swivel sets: the interval type, the closed-form roots, and exactness of the ends."""

from __future__ import annotations

import math

import numpy as np
import pytest
from analytic_checks import direct_masks
from tolerances import AGREEMENT, ANALYTIC

from arm_ik.analytic import all_solutions, feasible, feasible_swivel, feasible_swivels
from arm_ik.analytic.geometry import srs_geometry
from arm_ik.analytic.intervals import SwivelSet, nearest_feasible, widest_centres
from arm_ik.analytic.swivel import swivel_frames, swivel_of, trig_roots
from arm_ik.model import load_arm
from arm_ik.numeric import wrap

# Sizes of this module, in one place (tolerances: tests/tolerances.py).
GRID = 3601  # points of the brute-force cross-check grid
SOLVER = "analytic"


def test_swivel_set_basics() -> None:
    s = SwivelSet(np.array([[-math.pi, -2.0], [0.5, 1.0], [2.5, math.pi]]))
    assert s.contains(0.75) and not s.contains(0.0), f"{SOLVER=}"
    assert s.contains(math.pi) and s.contains(-math.pi + 1e-3), f"{SOLVER=} wraps at ±π"
    assert s.contains(0.75 + 2 * math.pi), f"{SOLVER=} wraps its argument"
    assert abs(s.total_length - (math.pi - 2.0 + 0.5 + math.pi - 2.5)) < AGREEMENT.rounding, (
        f"{SOLVER=}"
    )
    start, end = s.widest()  # type: ignore[misc]
    assert (
        abs(start - 2.5) < AGREEMENT.rounding
        and abs(end - (2 * math.pi - 2.0)) < AGREEMENT.rounding
    ), f"{SOLVER=}"
    centre = s.centre()
    assert (
        centre is not None and abs(wrap(centre) - wrap(0.5 * (start + end))) < AGREEMENT.rounding
    ), f"{SOLVER=}"
    empty = SwivelSet(np.zeros((0, 2)))
    assert empty.is_empty and empty.widest() is None and empty.centre() is None, f"{SOLVER=}"
    full = SwivelSet(np.array([[-math.pi, math.pi]]))
    assert full.centre() == 0.0 and abs(full.total_length - 2 * math.pi) < AGREEMENT.rounding, (
        f"{SOLVER=}"
    )
    with pytest.raises(ValueError):
        SwivelSet(np.array([[1.0, 0.5]]))
    with pytest.raises(ValueError):
        SwivelSet(np.array([[0.0, 1.0], [0.5, 2.0]]))


def test_trig_roots(rng: np.random.Generator) -> None:
    k, c, s = rng.normal(size=(3, 10_000))
    roots = trig_roots(k, c, s)
    has = ~np.isnan(roots)
    residual = np.abs(k[:, None] + c[:, None] * np.cos(roots) + s[:, None] * np.sin(roots))
    assert residual[has].max() < ANALYTIC.root, f"{SOLVER=}"
    expected = np.abs(k) <= np.hypot(c, s)
    assert (has.all(axis=1) == expected).all(), f"{SOLVER=} roots exist iff |k| <= hypot(c, s)"
    assert np.isnan(trig_roots(1.0, 0.0, 0.0)).all(), f"{SOLVER=} constant equation"


def test_vectorised_selection_matches_swivel_set() -> None:
    breaks = np.array([[-math.pi, -2.0, 0.5, 1.0, 2.5, math.pi]])
    gaps = np.array([[1, 0, 4, 0, 1]], dtype=np.uint8)
    points = np.zeros((1, 6), dtype=np.uint8)
    centre, width, feasible_ = widest_centres(breaks, gaps, points)
    s = SwivelSet.from_partition(breaks[0], gaps[0], points[0])
    assert feasible_[0]
    assert abs(centre[0] - s.centre()) < AGREEMENT.rounding, f"{SOLVER=}"  # type: ignore[operator]
    assert abs(width[0] - (math.pi - 2.0 + math.pi - 2.5)) < 1e-12, f"{SOLVER=}"
    point, _ = nearest_feasible(breaks, gaps, points, np.array([0.0]))
    assert abs(point[0] - (0.5 + 1e-7)) < AGREEMENT.rounding, f"{SOLVER=} nearest end moved inside"
    point, _ = nearest_feasible(breaks, gaps, points, np.array([0.7]))
    assert abs(point[0] - 0.7) < AGREEMENT.rounding, f"{SOLVER=} a feasible swivel is kept"


def test_isolated_points_are_kept_and_picked() -> None:
    """A breakpoint valid for some branch with both neighbouring gaps infeasible is a point."""
    breaks = np.array([[-math.pi, -1.0, 0.25, 2.0, math.pi]])
    gaps = np.zeros((1, 4), dtype=np.uint8)
    points = np.array([[0, 0, 8, 0, 0]], dtype=np.uint8)  # branch 3 valid at 0.25 only
    s = SwivelSet.from_partition(breaks[0], gaps[0], points[0])
    assert s.intervals.tolist() == [[0.25, 0.25]] and not s.is_empty and s.total_length == 0
    assert s.contains(0.25) and not s.contains(0.25 + 1e-6)
    assert s.centre() == 0.25
    centre, width, feasible_ = widest_centres(breaks, gaps, points)
    assert feasible_[0] and centre[0] == 0.25 and width[0] == 0
    point, feasible_ = nearest_feasible(breaks, gaps, points, np.array([3.0]))
    assert feasible_[0] and point[0] == 0.25
    # A tiny interval is kept whole.
    tiny = SwivelSet.from_partition(
        breaks[0] * 0 + np.array([-math.pi, 0.1, 0.1 + 1e-14, 1, math.pi]),
        np.array([0, 2, 0, 0], dtype=np.uint8),
        np.zeros(5, np.uint8),
    )
    assert len(tiny) == 1 and 0 < tiny.total_length < 2e-14


@pytest.mark.parametrize("name", ["human-left", "human-right"])
def test_feasible_set_matches_dense_grid_and_ends_are_exact(
    name: str, rng: np.random.Generator
) -> None:
    """Brute force on a grid agrees, and each interval end is a limit crossing to < 1e-7 rad."""
    arm = load_arm(name)
    q = arm.random_q(40, rng)
    targets = arm.fk(q)
    grid = np.linspace(-math.pi, math.pi, GRID)
    for target, s in zip(targets, feasible_swivels(arm, targets), strict=True):
        sol = all_solutions(arm, np.repeat(target[None], GRID, axis=0), grid)
        on_grid = sol.valid.any(axis=1)
        exact = np.asarray(s.contains(grid, tolerance=0.0))
        assert (on_grid == exact).all(), (
            f"{SOLVER=} {name=} grid disagrees at {grid[on_grid != exact]}"
        )
        ends = [e for e in s.intervals.ravel() if abs(abs(e) - math.pi) > 1e-12]
        if not ends:
            continue
        probes = np.array(
            [[e - ANALYTIC.swivel_end, e + ANALYTIC.swivel_end] for e in ends]
        ).ravel()
        sol = all_solutions(arm, np.repeat(target[None], probes.size, axis=0), probes)
        feasible = sol.valid.any(axis=1).reshape(-1, 2)
        assert (feasible[:, 0] != feasible[:, 1]).all(), f"{SOLVER=} {name=} inexact end"


def test_sampling_would_miss_narrow_intervals(rng: np.random.Generator) -> None:
    """Some human-arm targets have feasible sets narrower than a 1° grid step."""
    arm = load_arm("human-left")
    targets = arm.fk(arm.random_q(2000, rng))
    lengths = np.array([s.total_length for s in feasible_swivels(arm, targets)])
    assert (lengths < math.radians(1)).any() and (lengths > 0).all(), f"{SOLVER=}"


def test_feasible_swivel_single(rng: np.random.Generator) -> None:
    arm = load_arm("human-left")
    q = arm.random_q(1, rng)[0]
    s = feasible_swivel(arm, arm.fk(q))
    assert s.contains(swivel_of(arm, q)), f"{SOLVER=}"
    assert np.all(np.diff(s.intervals.ravel()) >= 0), f"{SOLVER=} sorted, disjoint"


@pytest.mark.parametrize("name", ["paper", "human-left", "human-right"])
@pytest.mark.parametrize("pack_above", [0.0, 2.0])
def test_per_joint_search_matches_all_branches_at_every_gap(
    name: str, pack_above: float, rng: np.random.Generator, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The search evaluates each spherical joint only between its own breakpoints (packed or
    padded); its gap flags must equal evaluating all 8 branches at every merged gap."""
    arm = load_arm(name)
    geom = srs_geometry(arm)
    targets = arm.fk(arm.random_q(600, rng))
    targets[300:, :3, 3] *= rng.uniform(0.3, 1.3, size=(300, 1))  # some unreachable
    monkeypatch.setattr(feasible, "PACK_ABOVE", pack_above)
    found = feasible.search(geom, swivel_frames(geom, targets, within_limits=True))
    points, gaps, exists_any = direct_masks(geom, found)
    part = found.partition
    real = ~np.isnan(part.breaks)
    wide = part.width > 0  # zero-width gaps belong to no interval
    assert (part.gaps == gaps)[wide].all(), f"{SOLVER=} {name=} {pack_above=} gap masks"
    assert (part.points == points)[real].all(), f"{SOLVER=} {name=} {pack_above=} point masks"
    assert (found.exists_any == exists_any).all(), f"{SOLVER=} {name=} existence differs"
    bits = np.unpackbits(gaps[wide][:, None], axis=1)
    assert bits.any() and not bits.all(), f"{SOLVER=} {name=} the test must see both kinds"
