"""How often the paper's printed algorithm works across the workspace of the paper arm.

Targets are the Pinocchio FK of joint angles drawn uniformly within the joint limits (so every
target is reachable and its generating angles are known). Each is solved with
``arm_ik.solve(arm, T, method="paper")`` and judged by the common success rule. The script
prints the success rate, the statuses, and the rates by generating joint angle.

Usage: ``.venv/bin/python scripts/paper_workspace.py [--n 100000] [--seed 2010]``
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

import arm_ik

DEFAULT_N = 100_000
DEFAULT_SEED = 2010
N_BINS = 6
A4_OVER_A3 = 1.25  # Table 1: a4 / a3 = 25 cm / 20 cm


@dataclass(frozen=True)
class WorkspaceRun:
    """One sweep of the printed algorithm over reachable targets."""

    q_generating: NDArray[np.float64]
    result_targets: NDArray[np.float64]
    result: arm_ik.IKResult
    seconds: float


def run(n: int = DEFAULT_N, seed: int = DEFAULT_SEED, fallback: str | None = None) -> WorkspaceRun:
    """Draw ``n`` reachable targets with ``seed`` and solve them with the printed algorithm
    (``fallback``: the solver Step four hands its failures to, e.g. ``"dls"``)."""
    arm = arm_ik.load_arm("paper")
    rng = np.random.default_rng(seed)
    q = arm.random_q(n, rng)
    targets = arm.fk(q)
    start = time.perf_counter()
    result = arm_ik.solve(arm, targets, method="paper", fallback=fallback)
    return WorkspaceRun(q, targets, result, time.perf_counter() - start)


def status_counts(result: arm_ik.IKResult) -> dict[str, int]:
    """Count of each final status (after the common success rule)."""
    return dict(Counter(result.status.tolist()).most_common())


def paper_status_counts(result: arm_ik.IKResult) -> dict[str, int]:
    """Count of each status the printed algorithm reported about itself."""
    return dict(Counter(result.details["paper_status"].tolist()).most_common())


def rate_by_angle(
    ws: WorkspaceRun, joint: int, bins: int = N_BINS
) -> list[tuple[float, float, int, float]]:
    """Success rate in equal bins of one generating joint angle: ``(lo, hi, count, rate)``."""
    arm = arm_ik.load_arm("paper")
    edges = np.linspace(arm.lower[joint], arm.upper[joint], bins + 1)
    which = np.clip(np.digitize(ws.q_generating[:, joint], edges) - 1, 0, bins - 1)
    out = []
    for b in range(bins):
        mask = which == b
        rate = float(ws.result.success[mask].mean()) if mask.any() else float("nan")
        out.append((float(edges[b]), float(edges[b + 1]), int(mask.sum()), rate))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=DEFAULT_N, help="number of targets")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help="rng seed")
    parser.add_argument("--fallback", default=None, help="solver for Step-four failures (dls)")
    args = parser.parse_args(argv)
    ws = run(args.n, args.seed, args.fallback)
    res = ws.result
    n = len(res)
    print(
        f"targets: {n} reachable (FK of uniform q within limits, seed {args.seed}); "
        f"fallback: {args.fallback}"
    )
    print(f"solve time: {ws.seconds:.2f} s in all, {ws.seconds / n * 1e6:.1f} us per target")
    print(f"success rate (common rule): {res.success_rate:.6f} ({int(res.success.sum())} of {n})")
    print("final statuses:")
    for status, count in status_counts(res).items():
        print(f"  {status:24s} {count:7d}  {count / n:.4f}")
    print("printed algorithm's own statuses:")
    for status, count in paper_status_counts(res).items():
        print(f"  {status:24s} {count:7d}  {count / n:.4f}")
    defined = res.details["paper_status"] == "structure_check_failed"
    structure = res.details["structure_error"][defined]
    print(f"Step-four error |A1..A4 e - t_g| [m] where steps 1-3 are defined ({defined.sum()}): "
          f"min {structure.min():.2e}, 5% {np.quantile(structure, 0.05):.4f}, "
          f"median {np.median(structure):.4f}, 95% {np.quantile(structure, 0.95):.4f}")  # fmt: skip
    passed = res.details["paper_status"] == "ok"
    if passed.any():
        print(f"passing the printed algorithm's own checks: {int(passed.sum())}; their "
              f"Pinocchio errors: position median {np.median(res.position_error[passed]):.3g} m, "
              f"orientation median {np.median(res.orientation_error[passed]):.3g} rad")  # fmt: skip
    t = ws.result_targets[:, :3, 3]
    ratio_rule = np.abs(t[:, 2] / t[:, 0]) > A4_OVER_A3
    undefined = res.details["paper_status"] == "q3_undefined"
    print(f"q3_undefined exactly where |t_gz/t_gx| > a4/a3 = {A4_OVER_A3}: "
          f"{bool(np.all(undefined == ratio_rule))} ({int(ratio_rule.sum())} targets)")  # fmt: skip
    theta4 = np.pi - np.arccos(res.details["elbow_cosine"])
    print("eq. (7) theta4 vs generating q4: max |diff| "
          f"{np.abs(theta4 - ws.q_generating[:, 3]).max():.3g} rad")  # fmt: skip
    worst = max(rate for joint in range(7) for *_, rate in rate_by_angle(ws, joint))
    print(f"largest success rate in any of {N_BINS} bins of any generating q_i: {worst:.6f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
