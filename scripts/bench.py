"""Speed of the exact solver beside its peers, measured side by side in one run, as ratios.

The goals of issue 13, each printed with its figure and its goal:

* (a) ``solve(method="analytic")`` one pose per call ÷ roboticstoolbox ``ik_LM`` per call
  (goal <= 1/5), and the per-frame ``arm_ik.analytic.Solver`` object per call (goal <= 10 µs);
  TRAC-IK (pytracik) per call beside them;
* (b) batched ``solve(method="analytic")`` per pose on one thread (goal <= 2 µs, i.e. >= 500,000
  poses/s) and the speed-up of two threads (goal >= 1.6);
* (c) ``all_solutions`` (8 branches at a given swivel) per pose ÷ one Pinocchio
  ``framesForwardKinematics`` call from Python (goal <= 1);
* (d) ``swivel_partition`` (the exact feasible swivels, as arrays) per random pose, most out of
  reach (goal <= 2 µs), and ``feasible_swivels`` (a ``SwivelSet`` object per pose);
* (e) ``solve(method="dls")`` one pose per call: the share of the call outside the solver's
  own iterations — the time the DLS loop reports for the target (``solve_time``), so the
  wrapping inside ``solve_dls`` (options, seeds, task runner) counts as outside — and, beside
  it, the share outside the registered solver function alone (goal <= 10 %);
* cold start: in a fresh process, ``import arm_ik`` + ``load_arm`` + the first solve with a warm
  numba cache (goal <= 1 s), and with an empty one (the compile time).

The peers are the optional ``[bench]`` extra (``pip install -e ".[bench]"``); without them the
benchmark prints the rest. Per-call figures are the median over the targets, best of
``--repeat`` runs; batch figures the best of ``--repeat`` runs (the machine is shared).

Usage::

    .venv/bin/python scripts/bench.py                      # everything, paper and human-left
    .venv/bin/python scripts/bench.py --goals a b --arms human-left
"""

from __future__ import annotations

import argparse
import copy
import os
import subprocess
import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import arm_ik
from arm_ik.analytic import Solver, all_solutions, feasible_swivels, swivel_of, swivel_partition

ARMS = ("paper", "human-left")
GOALS = ("a", "b", "c", "d", "e", "cold")
N_CALLS = 2000
"""Targets solved one per call (the issue's protocol: the same 2,000 targets for every solver)."""
N_BATCH = 50_000
N_DLS = 300
FK_CALLS = 100_000
SEED = 0
RTB_TOL = 1e-12
PEER_TIMEOUT = 0.005
"""TRAC-IK's time budget per call [s] (its default) and tolerance 1e-5."""


def _best(fn: Callable[[], Any], repeat: int) -> float:
    """Smallest wall time [s] of ``repeat`` calls of ``fn``."""
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return float(best)


def _per_call(fn: Callable[[int], Any], n: int, repeat: int) -> float:
    """Median time [s] of ``fn(i)`` over ``i < n``, best of ``repeat`` runs."""
    best = np.inf
    for _ in range(repeat):
        times = np.empty(n)
        for i in range(n):
            start = time.perf_counter()
            fn(i)
            times[i] = time.perf_counter() - start
        best = min(best, float(np.median(times)))
    return best


def fk_call_time(arm: arm_ik.Arm, repeat: int) -> float:
    """Time [s] of one ``pin.framesForwardKinematics`` call from Python (best of ``repeat``)."""
    model, data = arm.model, arm.data
    qs = arm.random_q(1000, np.random.default_rng(SEED))

    def loop() -> None:
        for _ in range(FK_CALLS // len(qs)):
            for q in qs:
                pin.framesForwardKinematics(model, data, q)

    return _best(loop, repeat) / (FK_CALLS // len(qs) * len(qs))


def reachable(arm: arm_ik.Arm, n: int, seed: int = SEED) -> tuple[np.ndarray, np.ndarray]:
    """``(q, targets)``: FK of random configurations within the limits."""
    q = arm.random_q(n, np.random.default_rng(seed))
    return q, arm.fk(q)


def random_poses(arm: arm_ik.Arm, n: int) -> np.ndarray:
    """Random poses, most out of reach: reachable ones with the position scaled by U(0, 1.6)."""
    rng = np.random.default_rng(SEED + 1)
    targets = arm.fk(arm.random_q(n, rng))
    targets[:, :3, 3] *= rng.uniform(0.0, 1.6, size=(n, 1))
    return targets


# --------------------------------------------------------------------------- peers
def _chain_urdf(arm: arm_ik.Arm) -> tuple[str, str]:
    """The arm's URDF without meshes (the peers' parsers fetch none) and the child link of its
    first joint (roboticstoolbox's chains start at a link and include the joint into it)."""
    root = ET.fromstring(arm.urdf)
    for link in root.iter("link"):
        for child in [c for c in link if c.tag in ("visual", "collision")]:
            link.remove(child)
    first = next(j.find("child") for j in root.iter("joint")
                 if j.attrib["name"] == arm.joint_names[0])  # fmt: skip
    assert first is not None
    return ET.tostring(root, encoding="unicode"), first.attrib["link"]


def roboticstoolbox_ik(arm: arm_ik.Arm) -> Callable[[np.ndarray], tuple[np.ndarray, bool]] | None:
    """``ik(pose) -> (q, ok)`` by roboticstoolbox's compiled ``ETS.ik_LM`` (seeded at the middle
    of the limits; residual ``tol`` 1e-12, i.e. errors ~1e-6, so that its answers pass the
    same rule: its default 1e-6 stops at ~1e-3), or ``None`` when it is not installed."""
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    text, first = _chain_urdf(arm)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "arm.urdf"
        path.write_text(text)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = rtb.Robot.URDF(str(path))
    ets = rtb.ETS([copy.deepcopy(e) for e in robot.ets(start=first, end=arm.tip_frame)])
    for i, e in enumerate(e for e in ets if e.isjoint):  # the chain's own joints, from 0
        e.jindex = i
    ets = rtb.ETS(list(ets))
    q0 = arm.q_mid

    def ik(pose: np.ndarray) -> tuple[np.ndarray, bool]:
        sol = ets.ik_LM(pose, q0=q0, tol=RTB_TOL)
        return np.asarray(sol.q), bool(sol.success)

    return ik


def trac_ik(arm: arm_ik.Arm) -> Callable[[np.ndarray], tuple[np.ndarray, bool]] | None:
    """``ik(pose) -> (q, ok)`` by TRAC-IK (pytracik, Speed mode, seeded at the middle of the
    limits), or ``None`` when it is not installed."""
    try:
        import pytracik
    except ImportError:
        return None
    from scipy.spatial.transform import Rotation

    text, _ = _chain_urdf(arm)
    solver = pytracik.TRAC_IK(arm.root_frame, arm.tip_frame, text, PEER_TIMEOUT, 1e-5,
                              pytracik.SolveType.Speed)  # fmt: skip
    q0 = arm.q_mid

    def ik(pose: np.ndarray) -> tuple[np.ndarray, bool]:
        qx, qy, qz, qw = Rotation.from_matrix(pose[:3, :3]).as_quat()
        x, y, z = pose[:3, 3]
        out = np.asarray(pytracik.ik(solver, q0, x, y, z, qx, qy, qz, qw))
        return out[1:], bool(out[0] >= 0)

    return ik


# --------------------------------------------------------------------------- the goals
def _line(label: str, value: str, goal: str = "") -> None:
    print(f"  {label:<58} {value:>14}   {goal}")


def goal_a(arm: arm_ik.Arm, targets: np.ndarray, repeat: int) -> None:
    n = len(targets)
    res = arm_ik.solve(arm, targets, "analytic")
    one = _per_call(lambda i: arm_ik.solve(arm, targets[i], "analytic"), n, repeat)
    ik = Solver(arm)
    ik(targets[0])
    per_frame = _per_call(lambda i: ik(targets[i]), n, repeat)
    _line('solve(method="analytic"), one pose per call', f"{one * 1e6:.1f} µs",
          f"success {100 * res.success_rate:.2f} %")  # fmt: skip
    _line("analytic.Solver(arm)(pose), per call", f"{per_frame * 1e6:.2f} µs", "goal <= 10 µs")
    peers = {"roboticstoolbox ik_LM": roboticstoolbox_ik(arm), "TRAC-IK (pytracik)": trac_ik(arm)}
    root = arm.in_root()
    for name, peer in peers.items():
        if peer is None:
            _line(name, "not installed", '(pip install -e ".[bench]")')
            continue
        t = _per_call(lambda i, p=peer: p(targets[i]), n, repeat)  # type: ignore[misc]
        q = np.array([peer(targets[i])[0] for i in range(n)])
        ok = _judged(root, targets, q)
        _line(f"{name}, per call", f"{t * 1e6:.1f} µs",
              f"success {100 * ok:.2f} % (the same rule)")  # fmt: skip
        if name.startswith("roboticstoolbox"):
            _line("(a) solve(analytic) per call ÷ ik_LM per call", f"{one / t:.3f}",
                  "goal <= 0.2")  # fmt: skip


def _judged(arm: arm_ik.Arm, targets: np.ndarray, q: np.ndarray) -> float:
    """Share of ``q`` that passes arm-ik's common success rule (1e-5 m, 1e-4 rad)."""
    from arm_ik.solve import judge

    q = np.where(np.isfinite(q), q, np.nan)
    return float(np.mean(judge(arm, targets, q)[0]))


def goal_b(arm: arm_ik.Arm, n: int, repeat: int) -> None:
    _, targets = reachable(arm, n, SEED + 2)
    arm_ik.solve(arm, targets[:10], "analytic")
    times = {}
    for threads in (1, 2):
        times[threads] = _best(lambda t=threads: arm_ik.solve(arm, targets, "analytic",  # type: ignore[misc]
                                                              threads=t), repeat) / n  # fmt: skip
        _line(f'solve(method="analytic"), {n} poses, {threads} thread(s)',
              f"{times[threads] * 1e6:.2f} µs/pose", f"{1 / times[threads]:,.0f} poses/s"
              + ("   goal <= 2 µs" if threads == 1 else ""))  # fmt: skip
    raw = arm_ik.solve(arm, targets, "analytic", threads=1)
    solver = float(raw.details["wall_time"]) / n
    _line("  of which the solver (the rest: the Pinocchio-FK judge)", f"{solver * 1e6:.2f} µs/pose")
    _line("(b) speed-up of 2 threads", f"{times[1] / times[2]:.2f}", "goal >= 1.6")


def goal_c(arm: arm_ik.Arm, n: int, fk: float, repeat: int) -> None:
    q, targets = reachable(arm, n, SEED + 3)
    phi = swivel_of(arm, q)
    all_solutions(arm, targets[:10], phi[:10])
    t = _best(lambda: all_solutions(arm, targets, phi), repeat) / n
    _line(f"all_solutions, {n} poses, 8 branches each", f"{t * 1e6:.3f} µs/pose")
    _line("(c) all_solutions per pose ÷ FK call", f"{t / fk:.2f}", "goal <= 1")


def goal_d(arm: arm_ik.Arm, n: int, repeat: int) -> None:
    targets = random_poses(arm, n)
    swivel_partition(arm, targets[:10])
    t = _best(lambda: swivel_partition(arm, targets, threads=1), repeat) / n
    part = swivel_partition(arm, targets, threads=1)
    m = min(n, 20_000)
    t_sets = _best(lambda: feasible_swivels(arm, targets[:m]), repeat) / m
    _line(f"(d) swivel_partition, {n} random poses, 1 thread", f"{t * 1e6:.2f} µs/pose",
          f"goal <= 2 µs; {100 * part.feasible.mean():.1f} % feasible")  # fmt: skip
    _line(f"    feasible_swivels (a SwivelSet per pose), {m} poses", f"{t_sets * 1e6:.2f} µs/pose")


def goal_e(arm: arm_ik.Arm, targets: np.ndarray, repeat: int) -> None:
    n = min(len(targets), N_DLS)
    outside, around, calls = [], [], []
    for _ in range(repeat):
        for i in range(n):
            start = time.perf_counter()
            res = arm_ik.solve(arm, targets[i], "dls")
            total = time.perf_counter() - start
            calls.append(total)
            outside.append(total - float(res.solve_time[0]))
            around.append(total - float(res.details["wall_time"]))
    call, out, wrap = (float(np.median(v)) for v in (calls, outside, around))
    _line('solve(method="dls"), one pose per call', f"{call * 1e6:.1f} µs")
    _line("(e) share of the call outside the DLS iterations", f"{100 * out / call:.1f} %",
          f"goal <= 10 % ({out * 1e6:.1f} µs)")  # fmt: skip
    _line("    share outside the solver function (solve() alone)", f"{100 * wrap / call:.1f} %",
          f"({wrap * 1e6:.1f} µs)")  # fmt: skip


_COLD = """
import time
start = time.perf_counter()
import arm_ik
arm = arm_ik.load_arm({name!r})
res = arm_ik.solve(arm, arm.fk(arm.q_mid), "analytic")
assert res.success[0]
print(time.perf_counter() - start)
"""


def goal_cold(name: str) -> None:
    """A fresh process: first solve with an empty numba cache, then with the warm one."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        times = []
        for _ in range(3):
            done = subprocess.run([sys.executable, "-c", _COLD.format(name=name)], env=env,
                                  capture_output=True, text=True, check=True)  # fmt: skip
            times.append(float(done.stdout.split()[-1]))
    _line("fresh process, empty numba cache: import + load + first solve", f"{times[0]:.1f} s",
          "(the kernels compile once)")  # fmt: skip
    _line("fresh process, warm numba cache: import + load + first solve",
          f"{min(times[1:]):.2f} s", "goal <= 1 s")  # fmt: skip


def bench_arm(name: str, goals: set[str], args: argparse.Namespace) -> None:
    arm = arm_ik.load_arm(name)
    fk = fk_call_time(arm, args.repeat)
    print(f"\n## {name}  (one framesForwardKinematics call from Python: {fk * 1e6:.3f} µs)")
    _, targets = reachable(arm, args.calls)
    if "a" in goals:
        goal_a(arm, targets, args.repeat)
    if "b" in goals:
        goal_b(arm, args.batch, args.repeat)
    if "c" in goals:
        goal_c(arm, args.batch, fk, args.repeat)
    if "d" in goals:
        goal_d(arm, args.batch, args.repeat)
    if "e" in goals:
        goal_e(arm, targets, args.repeat)
    if "cold" in goals:
        goal_cold(name)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--goals", nargs="+", choices=GOALS, default=list(GOALS))
    parser.add_argument("--arms", nargs="+", default=list(ARMS))
    parser.add_argument("--calls", type=int, default=N_CALLS, help="targets solved one per call")
    parser.add_argument("--batch", type=int, default=N_BATCH, help="targets of a batch")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    print(f"arm-ik {arm_ik.__version__}, numpy {np.__version__}, pinocchio {pin.__version__}, "
          f"{os.cpu_count()} cores; per call: median over the targets; best of {args.repeat} "
          "runs")  # fmt: skip
    for name in args.arms:
        bench_arm(name, set(args.goals), args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
