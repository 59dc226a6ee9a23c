"""The compiled kernels equal the numpy reference: partitions, statuses, solutions, branches."""

from __future__ import annotations

import math
import os
import pwd
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from analytic_checks import srs_tables
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from tolerances import ANALYTIC

import arm_ik
from arm_ik.analytic import (
    Solver,
    all_solutions,
    branches,
    compiled,
    euler,
    feasible,
    intervals,
    kernels,
    limits,
    solver,
    swivel,
    swivel_of,
    swivel_partition,
)
from arm_ik.analytic.geometry import srs_geometry
from arm_ik.dh import DHTable
from arm_ik.exceptions import NotSRSError
from arm_ik.model import Arm, arm_from_dh, load_arm
from arm_ik.numeric import TWO_PI

ARMS = ("paper", "human-left", "human-right")
N_TARGETS = 100_000
"""Targets per arm compared (the issue: 10^5 per arm), half of them out of reach."""
SAME = 1e-12
"""Kernel vs numpy, for joint angles [rad], swivels [rad] and breakpoints [rad]."""
ROOT_CONDITIONING = 1e-6
"""Random S-R-S tables: breakpoints and swivels [rad] (measured ≤ 4.4e-7 over 200 tables)."""
SLIVER = 1e-9
"""Random tables: a gap narrower than this [rad] may be decided either way by rounding."""
ELBOW_LEVER = 1e-3
"""Random tables compared: the elbow moves the reach by at least this fraction of it."""
BORDERLINE = 1e-6
"""Random tables: where the two differ, both claims are valid within this [rad]."""
ROUNDING = 1e-15
"""Rounding [rad] that a near-singular joint divides by its κ (measured: 1.9e-11 rad apart
at 4.8e-6 rad from the wrist's singularity, 1 target of 81,235 per human arm)."""


def _targets(arm: Arm, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    targets = arm.fk(arm.random_q(n, rng))
    targets[n // 2 :, :3, 3] *= rng.uniform(0.0, 1.6, size=(n - n // 2, 1))
    return targets


def test_the_two_use_the_same_constants() -> None:
    pairs = {
        "LIMIT_TOL": arm_ik.model.LIMIT_TOLERANCE, "POINT_TOL": limits.POINT_TOLERANCE,
        "EXIST_TOL": euler.EXIST_TOLERANCE, "REACH_TOL": swivel.REACH_TOLERANCE,
        "STRAIGHT_TOL": swivel.STRAIGHT_TOLERANCE, "TANGENT_TOL": swivel.TANGENT_TOLERANCE,
        "SPLIT_BUDGET": limits.SPLIT_BUDGET, "POINT_NEAR": feasible.POINT_NEAR,
        "NUDGE": intervals.NUDGE, "NEAR_REACH": solver.NEAR_REACH, "MOVES": solver.MOVES,
    }  # fmt: skip
    for name, value in pairs.items():
        assert getattr(kernels, name) == value, f"kernels.{name} differs from the numpy modules"


def _singular_margin(arm: Arm, q: np.ndarray) -> np.ndarray:
    """``|sin(t2 − g)|`` of the nearer-singular spherical joint: near 0, ``t1`` and ``t3`` are
    exact only to ``eps / κ`` (in both implementations), shape (N,)."""
    geom = srs_geometry(arm)
    margins = [np.abs(np.sin(q[:, ax.joints[1]] - ax.g)) for ax in (geom.shoulder, geom.wrist)]
    return np.maximum(np.minimum(*margins), 1e-300)


def _score(arm: Arm, target: np.ndarray, phi: float, branch: int) -> float:
    """:func:`~arm_ik.analytic.branches.violation` of ``branch`` at swivel ``phi`` [rad]."""
    geom = srs_geometry(arm)
    found = feasible.search(geom, swivel.swivel_frames(geom, target[None], within_limits=True))
    ang = branches.angles(geom, found.frames, np.array([[phi]]))
    sub = list(solver._full_index(found)[0]).index(branch)
    return float(branches.violation(geom, ang)[0, 0, sub])


def _compare_solve(
    arm: Arm, targets: np.ndarray, seeds: np.ndarray | None, what: str, exact: bool = True
) -> None:
    """Statuses equal; solutions equal to :data:`SAME` (``exact``), else (random tables) the
    kernel's is a solution as good: on a run of the same width (a tie broken by rounding) or
    scoring the same closest configuration, to :data:`ROOT_CONDITIONING`."""
    options = {} if seeds is None else {"policy": "seed", "seed": seeds}
    ref = solver.solve_analytic(arm, targets, backend="numpy", **options)
    fast = solver.solve_analytic(arm, targets, backend="compiled", threads=1, **options)
    assert (ref.status == fast.status).all(), f"{arm.name=} {what}: statuses differ"
    inside = (fast.q >= arm.lower) & (fast.q <= arm.upper)
    assert inside.all() and np.isfinite(fast.q).all(), f"{arm.name=} {what}"
    ok = ref.status == "ok"
    same = SAME if exact else ROOT_CONDITIONING
    dq = np.abs(ref.q - fast.q).max(axis=1)
    bound = same + ROUNDING / _singular_margin(arm, fast.q)  # t1, t3 carry rounding / κ
    swivels = (ref.details["swivel"], fast.details["swivel"])
    if exact:
        assert (dq <= bound)[ok].all(), f"{arm.name=} {what}: q differs by {dq[ok].max():.3g}"
        assert (ref.details["branch"] == fast.details["branch"])[ok].all(), f"{arm.name=} {what}"
        dphi = np.abs(swivels[0] - swivels[1])[ok].max(initial=0.0)
        assert dphi < same, f"{arm.name=} {what}: swivel differs by {dphi:.3g} rad"
    else:
        success = arm_ik.solve(arm, targets[ok], "analytic").success
        assert success.all(), f"{arm.name=} {what}: the kernel's solution fails the rule"
        part = swivel_partition(arm, targets, backend="compiled", threads=1)
        for i in np.flatnonzero(ok & (dq > bound))[:200]:
            width = [_run_width(part.breaks[i], part.gaps[i], phi[i]) for phi in swivels]
            assert abs(width[0] - width[1]) < same, f"{arm.name=} {what}: target {i} {width=}"
    # Failures: the closest configuration; equal scores (a tie, e.g. a straight elbow's two
    # branches) may be broken either way by rounding, so the kernel's choice must score the same.
    for i in np.flatnonzero(~ok & (dq > same))[:200]:
        scores = [_score(arm, targets[i], res.details["swivel"][i], res.details["branch"][i])
                  for res in (ref, fast)]  # fmt: skip
        assert abs(scores[0] - scores[1]) < same, f"{arm.name=} {what}: target {i} {scores=}"


def _valid_bits(arm: Arm, target: np.ndarray, phi: float, tolerance: float) -> int:
    """The branches (bit ``4·elbow + 2·s + w``) within ``tolerance`` [rad] of valid at swivel
    ``phi``, by their total limit violation (measured around the circle)."""
    geom = srs_geometry(arm)
    found = feasible.search(geom, swivel.swivel_frames(geom, target[None], within_limits=True))
    ang = branches.angles(geom, found.frames, np.array([[phi]]))
    valid = (branches.violation(geom, ang) <= tolerance)[0, 0] & ang.exists[0, 0].repeat(4)
    full = solver._full_index(found)[0]
    return int(sum(1 << int(b) for b, v in zip(full, valid, strict=True) if v))


def _run_width(breaks: np.ndarray, gaps: np.ndarray, phi: float) -> float:
    """Length [rad] of the run of valid gaps holding ``phi`` (as the widest centre joins them)."""
    k_real = int(np.count_nonzero(~np.isnan(breaks)))
    br, gp = breaks[:k_real], gaps[: k_real - 1]
    width = np.diff(br)
    joined = ((gp != 0) & (width > 0)) | (width == 0)
    k = int(np.clip(np.searchsorted(br, phi, side="right") - 1, 0, k_real - 2))
    if not joined[k]:
        return 0.0
    total, n = width[k], len(width)
    for step in (1, -1):
        j = (k + step) % n
        while joined[j] and j != k:
            total += width[j]
            j = (j + step) % n
    return float(min(total, TWO_PI))


def _compare_sets(arm: Arm, targets: np.ndarray, what: str) -> None:
    """Random tables, which bring roots of sqrt conditioning (a double root; a limit at a
    joint's singular angle), computed to ~1e-7 rad only: wide gaps agree exactly, breakpoints
    to :data:`ROOT_CONDITIONING`; an isolated point or a gap narrower than :data:`SLIVER` on
    which the two differ is decided by rounding, so every branch either side claims there
    must be valid within :data:`BORDERLINE` of its limits (the built-in arms agree exactly)."""
    ref = swivel_partition(arm, targets, backend="numpy")
    fast = swivel_partition(arm, targets, backend="compiled", threads=1)
    assert ref.breaks.shape == fast.breaks.shape, f"{arm.name=} {what}: breakpoint counts"
    assert np.array_equal(np.isnan(ref.breaks), np.isnan(fast.breaks)), f"{arm.name=} {what}"
    gap = np.nanmax(np.abs(ref.breaks - fast.breaks))
    assert gap < ROOT_CONDITIONING, f"{arm.name=} {what}: breakpoints differ by {gap:.3g} rad"
    wide = np.nan_to_num(np.minimum(ref.width, fast.width)) > SLIVER
    assert np.array_equal(ref.gaps[wide], fast.gaps[wide]), f"{arm.name=} {what}: gap masks"
    differ = (ref.points != fast.points) | np.pad(~wide & (ref.gaps != fast.gaps), ((0, 0), (0, 1)))
    for i, k in zip(*np.nonzero(differ), strict=True):
        claimed = int(ref.points[i, k] | fast.points[i, k])
        if k < ref.gaps.shape[1]:
            claimed |= int(ref.gaps[i, k] | fast.gaps[i, k]) if not wide[i, k] else 0
        valid = _valid_bits(arm, targets[i], float(fast.breaks[i, k]), BORDERLINE) | (
            _valid_bits(arm, targets[i], float(ref.breaks[i, k]), BORDERLINE))  # fmt: skip
        assert claimed & ~valid == 0, f"{arm.name=} {what}: target {i} point {k} claims branches"


def _compare_partition(arm: Arm, targets: np.ndarray, what: str) -> None:
    ref = swivel_partition(arm, targets, backend="numpy")
    fast = swivel_partition(arm, targets, backend="compiled", threads=1)
    assert ref.breaks.shape == fast.breaks.shape, f"{arm.name=} {what}"
    assert np.array_equal(np.isnan(ref.breaks), np.isnan(fast.breaks)), f"{arm.name=} {what}"
    gap = np.nanmax(np.abs(ref.breaks - fast.breaks))
    assert gap < SAME, f"{arm.name=} {what}: breakpoints differ by {gap:.3g} rad"
    assert np.array_equal(ref.gaps, fast.gaps), f"{arm.name=} {what}: gap masks differ"
    assert np.array_equal(ref.points, fast.points), f"{arm.name=} {what}: point masks differ"


@pytest.mark.slow
@pytest.mark.parametrize("name", ARMS)
def test_kernels_equal_the_reference_on_many_targets(name: str) -> None:
    arm = load_arm(name)
    targets = _targets(arm, N_TARGETS, seed=13)
    _compare_partition(arm, targets, "partition")
    _compare_solve(arm, targets, None, "centre")
    seeds = arm.random_q(20_000, np.random.default_rng(14))
    _compare_solve(arm, targets[:20_000], seeds, "seed")


@pytest.mark.parametrize("name", ARMS)
def test_all_solutions_kernel_equals_reference(name: str, rng: np.random.Generator) -> None:
    arm = load_arm(name)
    q = arm.random_q(2000, rng)
    targets = _targets(arm, 2000, seed=15)
    phi = np.stack([swivel_of(arm, q), rng.uniform(-math.pi, math.pi, 2000)], axis=1)
    ref = all_solutions(arm, targets, phi, backend="numpy")
    fast = all_solutions(arm, targets, phi, backend="compiled")
    assert np.array_equal(ref.exists, fast.exists) and np.array_equal(ref.valid, fast.valid)
    gap = np.abs(ref.q - fast.q)[ref.exists].max()
    assert gap < SAME, f"{name=}: branches differ by {gap:.3g} rad"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(table=srs_tables(), seed=st.integers(0, 2**32 - 1))
def test_kernels_equal_the_reference_on_random_srs_tables(table: DHTable, seed: int) -> None:
    arm = arm_from_dh(table)
    try:
        geom = srs_geometry(arm)
    except NotSRSError:
        assume(False)
        return
    # The elbow angle is conditioned as 1 / (how much it moves the reach): with a 10 µm upper
    # arm, or one along the elbow axis (the strategy draws both), the reach shell is 1e-12 m
    # thick and the two differ by 3e-4 rad in it; compare arms whose elbow moves the reach.
    assume(geom.reach_max - geom.reach_min >= ELBOW_LEVER * geom.reach_max)
    targets = _targets(arm, 300, seed)
    _compare_sets(arm, targets, "random table partition")
    _compare_solve(arm, targets, None, "random table", exact=False)


def test_results_do_not_depend_on_the_thread_count() -> None:
    arm = load_arm("human-left")
    targets = _targets(arm, 3 * compiled.TASK_TARGETS + 17, seed=16)
    one = solver.solve_analytic(arm, targets, threads=1)
    two = solver.solve_analytic(arm, targets, threads=2)
    for key in ("q", "status"):
        assert np.array_equal(getattr(one, key), getattr(two, key)), key
    assert np.array_equal(one.details["swivel"], two.details["swivel"])
    p1 = swivel_partition(arm, targets, threads=1)
    p2 = swivel_partition(arm, targets, threads=2)
    assert np.array_equal(p1.gaps, p2.gaps) and np.array_equal(p1.points, p2.points)


def test_solver_object_gives_solve_s_answer() -> None:
    arm = load_arm("human-left", frame="world")
    q = arm.random_q(300, np.random.default_rng(17))
    targets = arm.fk(q)
    ik = Solver(arm)
    res = arm_ik.solve(arm, targets, "analytic")
    for i in range(len(targets)):
        got, ok = ik(targets[i])
        assert ok and np.abs(got - res.q[i]).max() < SAME, f"target {i}"
    near, ok = ik(targets[0], seed=q[0])
    assert ok and np.abs(near - q[0]).max() < ANALYTIC.same_q
    many, oks = ik.solve_many(targets)
    assert oks.all() and np.abs(many - res.q).max() < SAME
    with pytest.raises(arm_ik.InvalidInputError, match="pose"):
        ik(np.eye(3))
    with pytest.raises(arm_ik.InvalidInputError, match="seed"):
        ik(targets[0], seed=np.zeros(6))
    for value in (np.nan, np.inf):
        bad = targets[0].copy()
        bad[2, 1] = value
        with pytest.raises(arm_ik.InvalidInputError, match=r"pose.*NaN or inf"):
            ik(bad)
        seed = q[0].copy()
        seed[5] = value
        with pytest.raises(arm_ik.InvalidInputError, match=r"seed.*NaN or inf"):
            ik(targets[0], seed=seed)
        assert ik(targets[0])[1]  # the Solver still works after a refusal
    rooted = load_arm("human-left")  # no base: the kernel itself refuses the pose
    bad = rooted.fk(q[0])
    bad[0, 3] = np.nan
    with pytest.raises(arm_ik.InvalidInputError, match=r"pose.*NaN or inf"):
        Solver(rooted)(bad)


def test_backend_and_threads_are_checked(paper_arm: Arm) -> None:
    pose = paper_arm.fk(paper_arm.q_mid)
    with pytest.raises(arm_ik.InvalidInputError, match="backend"):
        arm_ik.solve(paper_arm, pose, "analytic", backend="cuda")
    with pytest.raises(arm_ik.InvalidInputError, match="threads"):
        arm_ik.solve(paper_arm, pose, "analytic", threads=0)
    with pytest.raises(arm_ik.InvalidInputError, match="backend"):
        swivel_partition(paper_arm, pose, backend="fortran")


_PROBE = """
import sys, warnings
sys.path.insert(0, {root!r})
import arm_ik
assert arm_ik.__file__.startswith({root!r}), arm_ik.__file__
assert "numba" not in sys.modules, "import arm_ik loaded numba"
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    from arm_ik.analytic import kernels
print("warned" if caught else "quiet", kernels.wrap_pi(4.0))
"""


def _read_only_install(base: Path, home_writable: bool) -> tuple[Path, Path, list[str]]:
    """A copy of the package no one but root may write, a home, and the command prefix that
    runs as a user who cannot write the copy (``nobody`` under root)."""
    base.chmod(0o755)
    install, home = base / "site", base / "home"
    shutil.copytree(Path(arm_ik.__file__).parent, install / "arm_ik",
                    ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
    home.mkdir()
    if os.geteuid() != 0:
        for path in [install, *install.rglob("*")] + ([] if home_writable else [home]):
            path.chmod(path.stat().st_mode & ~0o222)
        return install, home, []
    user = pwd.getpwnam("nobody")
    if home_writable:
        os.chown(home, user.pw_uid, user.pw_gid)
    return install, home, ["setpriv", f"--reuid={user.pw_uid}", f"--regid={user.pw_gid}",
                           "--clear-groups"]  # fmt: skip


def _probe(install: Path, home: Path, prefix: list[str]) -> str:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"), NUMBA_DEBUG_CACHE="1")
    command = [*prefix, sys.executable, "-c", _PROBE.format(root=str(install))]
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=home, timeout=300)
    assert done.returncode == 0, done.stderr
    assert abs(float(done.stdout.split()[-1]) - (4.0 - 2 * math.pi)) < 1e-15
    return done.stdout


@pytest.mark.parametrize("home_writable", [True, False], ids=["user-cache", "no-cache"])
def test_a_read_only_install_still_compiles(home_writable: bool) -> None:
    """Kernels in a directory the user cannot write cache in the user's cache directory, or,
    with nowhere writable, compile in each process (with a warning) instead of failing."""
    with tempfile.TemporaryDirectory(dir="/tmp") as tmp:
        install, home, prefix = _read_only_install(Path(tmp), home_writable)
        first, second = _probe(install, home, prefix), _probe(install, home, prefix)
        assert not list(install.rglob("*.nbi")), "wrote into the read-only install"
        cached = list((home / ".cache").rglob("kernels.wrap_pi-*.nbi"))
        if home_writable:
            assert cached, "no cache in the user's directory"
            assert "data saved" in first and "data loaded" in second, (first, second)
        said = {out.splitlines()[-1].split()[0] for out in (first, second)}
        assert said == ({"quiet"} if home_writable else {"warned"}), (first, second)
        if not home_writable:
            assert not cached


def test_partitions_wider_than_the_first_width_are_rerun(monkeypatch: pytest.MonkeyPatch) -> None:
    arm = load_arm("human-left")
    targets = _targets(arm, 3000, seed=18)
    full = swivel_partition(arm, targets, threads=1)
    monkeypatch.setattr(compiled, "PARTITION_WIDTH", 6)
    narrow = swivel_partition(arm, targets, threads=1)
    assert (np.count_nonzero(~np.isnan(full.breaks), axis=1) > 6).mean() > 0.3  # rerun: many
    for key in ("breaks", "gaps", "points"):
        assert np.array_equal(getattr(full, key), getattr(narrow, key), equal_nan=True), key
