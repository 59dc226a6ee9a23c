"""DLS baseline: convergence, unreachable targets, joint limits, worker independence."""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from tolerances import DLS

import arm_ik
from arm_ik.cluster import ArmSpec
from arm_ik.dls import (
    PRESETS,
    STATUS_MAX_ITERATIONS,
    STATUS_STALLED,
    STATUS_TIME_BUDGET,
    dls_options,
)
from arm_ik.exceptions import InvalidInputError

# Sizes of this module, in one place (tolerances: tests/tolerances.py).
NEAR_SEED_RADIUS = 0.1
"""Seeds are drawn within this distance of a solution, per joint [rad]."""
NEAR_SEED_TARGETS = 1000
NEAR_SEED_MAX_ITERATIONS = 30
"""Steps allowed from a near seed (no restarts, no time budget: deterministic)."""
UNREACHABLE_DISTANCE = 5.0
"""Distance of the unreachable target from the root [m]; every arm is shorter than 1 m."""
FAILED_STATUSES = {STATUS_MAX_ITERATIONS, STATUS_STALLED, STATUS_TIME_BUDGET}

ARMS = ("paper", "human-left", "human-right")
SOLVER = "dls"


@pytest.fixture(scope="module", params=ARMS)
def arm(request: pytest.FixtureRequest) -> arm_ik.Arm:
    return arm_ik.load_arm(request.param)


def _deterministic(**options: object) -> dict[str, object]:
    """Options with no time budget, so that results do not depend on the machine's speed."""
    return {"time_budget": math.inf, **options}


def test_doc_preset_is_the_pinocchio_example_verbatim() -> None:
    doc = PRESETS["doc"]
    example = {"max_iterations": 1000, "step_size": 0.1, "damping": 1e-12, "tolerance": 1e-4}
    got = {k: getattr(doc, k) for k in example}
    assert got == example, f"{SOLVER=} {got=}"
    assert doc.joint_limits == "none" and doc.restarts == 0 and doc.seed == "neutral", (
        f"{SOLVER=} {doc=}"
    )
    assert math.isinf(doc.max_step) and math.isinf(doc.time_budget), f"{SOLVER=} {doc=}"


def test_tuned_stopping_tolerance_is_tighter_than_the_judge() -> None:
    tuned = PRESETS["tuned"]
    assert tuned.tolerance < DLS.judge, f"{SOLVER=} {tuned.tolerance=}"


@pytest.mark.parametrize("preset", ["tuned", "doc"])
def test_converges_from_a_seed_near_a_solution(arm: arm_ik.Arm, preset: str) -> None:
    rng = np.random.default_rng(5)
    q_true = arm.random_q(NEAR_SEED_TARGETS, rng)
    offset = rng.uniform(-NEAR_SEED_RADIUS, NEAR_SEED_RADIUS, size=q_true.shape)
    q0 = np.clip(q_true + offset, arm.lower, arm.upper)
    targets = arm.fk(q_true)
    # The doc preset ignores limits and stops at 1e-4: compare it on accuracy alone, at the
    # tuned stopping tolerance (the benchmark's protocol does the same).
    options = (
        {"max_iterations": NEAR_SEED_MAX_ITERATIONS, "restarts": 0}
        if preset == "tuned"
        else {"tolerance": PRESETS["tuned"].tolerance}
    )
    result = arm_ik.solve(arm, targets, "dls", preset=preset, q0=q0, **_deterministic(**options))
    accurate = (result.position_error <= DLS.judge) & (result.orientation_error <= DLS.judge)
    rate = float(np.mean(result.success if preset == "tuned" else accurate))
    assert rate >= DLS.near_seed_success, f"{SOLVER=} {arm.name=} {preset=} {rate=}"
    # The solver's own stopping test never claims a target the judge rejects as inaccurate.
    claimed = result.details["error"] < PRESETS["tuned"].tolerance
    assert accurate[claimed].all(), f"{SOLVER=} {arm.name=} {preset=}"
    assert result.iterations.shape == result.solve_time.shape == (NEAR_SEED_TARGETS,), f"{SOLVER=}"


def test_unreachable_target_is_data_not_an_exception(arm: arm_ik.Arm) -> None:
    target = np.eye(4)
    target[:3, 3] = [UNREACHABLE_DISTANCE, 0.0, 0.0]
    seed = arm.q_mid
    result = arm_ik.solve(arm, target, "dls", q0=seed, **_deterministic(restarts=3))
    assert not result.success[0], f"{SOLVER=} {arm.name=}"
    assert result.status[0] in FAILED_STATUSES, f"{SOLVER=} {arm.name=} {result.status=}"
    assert np.isfinite(result.q).all() and arm.within_limits(result.q).all(), (
        f"{SOLVER=} {arm.name=}"
    )
    # The closest pose found: no worse than the seed, and the arm reaches out towards it.
    seed_distance = np.linalg.norm(arm.fk(seed)[:3, 3] - target[:3, 3])
    assert result.position_error[0] < seed_distance, (
        f"{SOLVER=} {arm.name=} {result.position_error=}"
    )
    assert result.details["attempts"][0] == 4, (
        f"{SOLVER=} {arm.name=} {result.details['attempts']=}"
    )


def test_time_budget_ends_an_unreachable_search() -> None:
    arm = arm_ik.load_arm("human-left")
    target = np.eye(4)
    target[:3, 3] = [UNREACHABLE_DISTANCE, 0.0, 0.0]
    # 10 ms: a few restarts fit even on a busy machine, and all 501 attempts take ~90 ms.
    result = arm_ik.solve(arm, target, "dls", time_budget=10e-3)
    assert result.status[0] == STATUS_TIME_BUDGET, f"{SOLVER=} {result.status=}"
    assert result.details["attempts"][0] > 1, f"{SOLVER=} {result.details['attempts']=}"


def test_the_first_solve_of_a_process_gets_its_whole_time_budget() -> None:
    # SciPy's LAPACK and numpy.random are imported on the first DLS solve of a process; that
    # took ~0.3 s of the first target's budget, so it ended in its first attempt.
    code = (
        "import numpy as np, arm_ik\n"
        "arm = arm_ik.load_arm('human-left')\n"
        f"target = np.eye(4); target[0, 3] = {UNREACHABLE_DISTANCE}\n"
        "res = arm_ik.solve(arm, target, 'dls', time_budget=10e-3)\n"
        "print(res.status[0], res.details['attempts'][0])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()  # fmt: skip
    assert out[0] == STATUS_TIME_BUDGET and int(out[1]) > 1, out


@pytest.mark.parametrize("mode", ["clip", "freeze"])
def test_clipping_never_leaves_the_limits(arm: arm_ik.Arm, mode: str) -> None:
    rng = np.random.default_rng(11)
    n = 200
    targets = arm.fk(arm.random_q(n, rng))
    targets[: n // 4, :3, 3] *= 4.0  # a quarter pushed out of reach
    # Seeds outside the limits too (zero is below the paper arm's 15° elbow limit).
    q0 = rng.uniform(arm.lower - 1.0, arm.upper + 1.0, size=(n, arm.nq))
    q0[0] = 0.0
    result = arm_ik.solve(arm, targets, "dls", q0=q0,
                          **_deterministic(joint_limits=mode, restarts=2))  # fmt: skip
    inside = ((result.q >= arm.lower) & (result.q <= arm.upper)).all(axis=1)
    assert inside.all(), f"{SOLVER=} {arm.name=} {mode=} {np.flatnonzero(~inside)=}"
    # Clipping keeps the solver useful (a guard against clipping to a fixed point).
    assert result.success[n // 4 :].mean() > 0.5, (
        f"{SOLVER=} {arm.name=} {mode=} {result.success_rate=}"
    )


def test_results_do_not_depend_on_the_worker_count() -> None:
    arm = arm_ik.load_arm("human-right")
    rng = np.random.default_rng(3)
    targets = arm.fk(arm.random_q(160, rng))
    targets[:10, :3, 3] *= 3.0
    options = _deterministic(q0=np.zeros(arm.nq), rng_seed=7, restarts=5)
    one = arm_ik.solve(arm, targets, "dls", workers=1, **options)
    two = arm_ik.solve(arm, targets, "dls", workers=2, progress=True, **options)
    for name in ("q", "status", "iterations", "success"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), f"{SOLVER=} {name=}"
    assert np.array_equal(one.details["attempts"], two.details["attempts"]), f"{SOLVER=}"


def test_arm_spec_rebuilds_the_same_model(arm: arm_ik.Arm) -> None:
    rebuilt = ArmSpec.of(arm).build()
    q = arm.random_q(5, np.random.default_rng(2))
    assert np.array_equal(rebuilt.fk(q), arm.fk(q)), f"{SOLVER=} {arm.name=}"
    assert rebuilt.tip_frame_id == arm.tip_frame_id, f"{SOLVER=} {arm.name=}"


def test_restart_seed_changes_only_the_restarts(paper_arm: arm_ik.Arm) -> None:
    rng = np.random.default_rng(8)
    targets = paper_arm.fk(paper_arm.random_q(50, rng))
    kw = _deterministic(restarts=0)
    a = arm_ik.solve(paper_arm, targets, "dls", rng_seed=1, **kw)
    b = arm_ik.solve(paper_arm, targets, "dls", rng_seed=2, **kw)
    assert np.array_equal(a.q, b.q), f"{SOLVER=}: without restarts the RNG must not be used"


@pytest.mark.parametrize(
    "options",
    [{"joint_limits": "wrap"}, {"damping": -1.0}, {"max_iterations": 2.5},
     {"preset": "fast"}, {"q0": np.zeros(6)}, {"q0": np.zeros((3, 7))}, {"workers": 0}],
)  # fmt: skip
def test_misuse_raises(paper_arm: arm_ik.Arm, options: dict[str, object]) -> None:
    target = paper_arm.fk(paper_arm.q_mid)[None].repeat(2, axis=0)
    with pytest.raises(InvalidInputError):
        arm_ik.solve(paper_arm, target, "dls", **options)


def test_misspelt_option_raises_invalid_input(paper_arm: arm_ik.Arm) -> None:
    with pytest.raises(InvalidInputError, match="dampin") as info:
        arm_ik.solve(paper_arm, paper_arm.fk(paper_arm.q_mid), SOLVER, dampin=1e-3)
    assert "damping" in str(info.value), f"{SOLVER=}: {info.value}"


def test_dls_options_keeps_the_preset_for_none() -> None:
    assert dls_options("doc", damping=None) == PRESETS["doc"], f"{SOLVER=}"
    assert dls_options("tuned", damping=1e-3).damping == 1e-3, f"{SOLVER=}"


def _load_bench() -> object:
    path = Path(__file__).resolve().parent.parent / "scripts" / "bench_dls.py"
    spec = importlib.util.spec_from_file_location("bench_dls", path)
    assert spec is not None and spec.loader is not None, f"{SOLVER=}"
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while being built
    spec.loader.exec_module(module)
    return module


def test_bench_smoke_writes_its_section(tmp_path: Path) -> None:
    bench = _load_bench()
    rows = bench.run(["paper"], 8, progress=False, variants=bench.VARIANTS[2:])  # type: ignore[attr-defined]
    assert len(rows) == 4 and {r["seed"] for r in rows} == {"mid", "zero"}, f"{SOLVER=} {rows=}"
    doc = tmp_path / "benchmarks.md"
    doc.write_text("# Benchmarks\n\n## Other\n\nkept\n")
    bench.write_section(rows, "note", doc)  # type: ignore[attr-defined]
    bench.write_section(rows, "note again", doc)  # type: ignore[attr-defined]
    text = doc.read_text()
    assert text.count(bench.HEADING) == 1 and "kept" in text and "note again" in text, f"{SOLVER=}"  # type: ignore[attr-defined]
    assert "| paper | tuned |" in text, f"{SOLVER=}"
