"""Named accuracy tolerances of the whole test suite, in one place (qpsolvers' table).

One frozen table per solver (``ANALYTIC``, ``DLS``, ``PAPER``) and two cross-cutting ones:
``AGREEMENT`` (two independent computations of the same quantity) and ``PRINTED`` (values
printed in the paper, a textbook or a script's report, to a given number of decimals). Units
are in each field's docstring. Sample sizes and seeds stay in the test files that use them:
they are not tolerances.

Tests import the tables and name the field, e.g. ``ANALYTIC.position`` or ``AGREEMENT.fk``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from arm_ik.solve import POSITION_TOLERANCE


@dataclass(frozen=True)
class _Table:
    """Base of the tables: every bound is a finite float >= 0, checked on creation."""

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (isinstance(value, float) and math.isfinite(value) and value >= 0.0):
                raise ValueError(
                    f"{type(self).__name__}.{field.name} = {value!r}: need a float >= 0"
                )


@dataclass(frozen=True)
class AnalyticTolerances(_Table):
    """The exact closed-form solver (``arm_ik.analytic``) and its swivel sets."""

    position: float = 1e-10
    """Every returned branch vs its target, by Pinocchio FK [m]."""
    orientation: float = 1e-10
    """Every returned branch vs its target, by Pinocchio FK [rad]."""
    edge: float = 2e-8
    """Joints exactly on a limit [m] and [rad]: a breakpoint there is exact only to ~1e-9 rad
    near a singular joint, and q is moved into the limits (analytic.limits.POINT_TOLERANCE);
    measured up to 8.5e-9 rad on 10,000 on-limit targets per human arm."""
    tight: float = 1e-13
    """Near-singular stress tests [m] and [rad] (measured ~1e-15; catches lost digits)."""
    same_q: float = 1e-8
    """Completeness: one branch equals the generating q (mod 2π) [rad]."""
    contains: float = 1e-9
    """Slack of ``SwivelSet.contains`` in completeness checks [rad]."""
    root: float = 1e-12
    """Residual of ``k + c cos φ + s sin φ`` at a returned root (dimensionless)."""
    swivel_end: float = 1e-7
    """Probe distance either side of a swivel-interval end [rad] (accuracy goal 1e-6)."""
    swivel_margin: float = 1e-6
    """Swivel samples closer than this to an interval end are not judged [rad] (the ends are
    roots)."""
    swivel: float = 1e-9
    """The returned swivel vs the centre of its feasible set; solutions at φ vs at φ + 4π
    [rad]."""
    success: float = 1.0
    """Success rate on joint targets (reachable by construction): every one."""
    baseline_p99: float = 1e-12
    """99th percentile of the position error on joint targets in the committed regression
    baselines (tests/baselines) [m]."""


@dataclass(frozen=True)
class DLSTolerances(_Table):
    """The damped-least-squares baseline (``arm_ik.dls``)."""

    judge: float = POSITION_TOLERANCE
    """The common judge's tolerance [m] and [rad] (``POSITION_TOLERANCE``)."""
    near_seed_success: float = 0.99
    """Least fraction of near-seeded targets that must be solved."""
    joint_target_success: float = 0.95
    """Least success rate on joint targets of the paper arm (``arm-ik sweep``)."""
    fallback_success: float = 0.75
    """Least success rate on the targets the paper's Step four hands to DLS on the human arms
    (measured 0.97 and 1.00 at N = 200; DLS has a wall-clock budget, so the bar leaves room for
    a loaded machine)."""


@dataclass(frozen=True)
class PaperTolerances(_Table):
    """The printed algorithm (``arm_ik.paper``) and the case study it runs."""

    exact: float = 1e-12
    """Agreement of two evaluations of the same closed form or kinematics [m] or [rad]; also of
    the case-study report with the same quantity recomputed in the test."""
    elbow: float = 1e-9
    """Eq. (7) elbow angle vs the generating q4 [rad]: arccos near 0 or π loses digits
    (5.96e-12 rad measured near the straight human arm at N = 100,000)."""
    structure_floor: float = 1e-4
    """Step-four errors stay above this [m], far above its 1e-5 m tolerance, on the paper and
    the human arms (smallest of 100,000 on the human arms: 6.53e-03 m)."""
    workspace_rate: float = 0.015
    """Status rates vs those measured by scripts/paper_workspace.py: about 4 standard errors
    of a fraction near 0.5 at the tests' N = 20,000."""


@dataclass(frozen=True)
class AgreementTolerances(_Table):
    """Two independent computations of one quantity (cross-cutting)."""

    fk: float = 1e-12
    """DH product vs Pinocchio vs yourdfpy FK; joint targets vs FK of their q_source [m] and
    [rad]."""
    geometry: float = 1e-12
    """Lengths, axis intersections and paths read from a model or built along a line [m]."""
    exact: float = 1e-12
    """Two evaluations of one expression (e.g. sympy vs NumPy) [m] or [rad]."""
    rounding: float = 1e-15
    """Exact arithmetic up to a few ulps of values of order 1 [m] or [rad]."""
    summary: float = 1e-12
    """summary.json numbers vs the same statistics recomputed from results.parquet
    (relative)."""


@dataclass(frozen=True)
class PrintedTolerances(_Table):
    """Agreement with a value printed to a fixed number of decimals (cross-cutting)."""

    textbook: float = 1e-4
    """Published poses printed to 4 decimals: rounding of value and of -0.15005 [m]."""
    paper: float = 1e-4
    """The paper prints 4 decimals: a recomputed value vs the printed one."""
    measured: float = 1e-4
    """Values measured by scripts/paper_case_study.py (printed to 4 decimals)."""
    errata: float = 1e-3
    """Effect sizes measured once and written in docs/errata.md (fixed seeds)."""


ANALYTIC = AnalyticTolerances()
DLS = DLSTolerances()
PAPER = PaperTolerances()
AGREEMENT = AgreementTolerances()
PRINTED = PrintedTolerances()
