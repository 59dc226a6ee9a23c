"""Population maps (arm_ik.population): rebuilt arms, population files, the combined map, CLI.

Rebuilt arms are checked by FK (Pinocchio) and by their own exact solver; the population map
is recomputed here from the per-arm maps it was made of. Maps are small (0.2 m × 8).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import arm_ik
from arm_ik import load_arm
from arm_ik.capability import CapabilityMapError, MapSpec, load
from arm_ik.capability.run import interleave
from arm_ik.catalog import models_dir
from arm_ik.cli import main
from arm_ik.exceptions import InvalidInputError, PopulationError
from arm_ik.population import (
    build_population,
    load_population,
    read_population,
    segment_lengths,
    with_segments,
)

SPEC = MapSpec(model="human-left", resolution=0.2, orientations=8, chunk_voxels=3)
ROWS = ("name,upper_arm_m,forearm_m,hand_m,source,weight\n"
        "short,0.25,0.24,,test,1\n"
        "long,0.33,0.30,0.07,test,3\n"
        "mid,0.29,0.27,,test,\n")  # fmt: skip
LENGTH_TOLERANCE = 1e-12  # [m]
ROUND_TRIP_TOLERANCE = 1e-10  # [m], [rad]


@pytest.fixture(scope="module")
def population_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("population")
    csv = root / "pop.csv"
    csv.write_text(ROWS)
    build_population(load_arm("human-left"), read_population(csv), SPEC, root / "out",
                     progress=False)  # fmt: skip
    return root


# --------------------------------------------------------------------------- rebuilt arms


@pytest.mark.parametrize("model", ["human-left", "human-right", "paper"])
@pytest.mark.parametrize("hand", [None, 0.085])
def test_rebuilt_arm_measures_the_requested_lengths(
    model: str, hand: float | None, rng: np.random.Generator
) -> None:
    arm = load_arm(model)
    before = segment_lengths(arm)
    rebuilt = with_segments(arm, 0.3123, 0.2417, hand)
    got = segment_lengths(rebuilt)
    assert abs(got.upper_arm - 0.3123) <= LENGTH_TOLERANCE, f"{model=} {got=}"
    assert abs(got.forearm - 0.2417) <= LENGTH_TOLERANCE, f"{model=} {got=}"
    want_hand = before.hand if hand is None else hand
    assert abs(got.hand - want_hand) <= LENGTH_TOLERANCE, f"{model=} {got=}"
    assert np.array_equal(rebuilt.lower, arm.lower) and np.array_equal(rebuilt.upper, arm.upper)
    assert rebuilt.joint_names == arm.joint_names, f"{model=}"
    _, axes_before = arm.joint_axes()
    _, axes_after = rebuilt.joint_axes()
    assert np.allclose(axes_before, axes_after, atol=1e-15, rtol=0), f"{model=}: axes kept"
    assert np.allclose(arm.shoulder_centre, rebuilt.shoulder_centre, atol=1e-15, rtol=0)
    # the rebuilt arm's exact solver passes its own FK round trip
    q = rebuilt.random_q(200, rng)
    res = arm_ik.solve(rebuilt, rebuilt.fk(q), "analytic")
    assert res.success.all(), f"{model=}: {res.success.mean()=}"
    assert res.position_error.max() <= ROUND_TRIP_TOLERANCE, f"{model=}"
    assert res.orientation_error.max() <= ROUND_TRIP_TOLERANCE, f"{model=}"
    if rebuilt.dh is not None:  # its DH table follows its URDF (checked on creation too)
        assert np.abs(rebuilt.dh.fk(q) - rebuilt.fk(q)).max() <= LENGTH_TOLERANCE, f"{model=}"


def test_rebuilding_with_the_same_lengths_changes_no_pose(rng: np.random.Generator) -> None:
    arm = load_arm("human-left")
    same = with_segments(arm, 0.276, 0.287)
    q = arm.random_q(50, rng)
    assert np.abs(same.fk(q) - arm.fk(q)).max() <= 1e-15


@pytest.mark.parametrize("bad", [0.0, -0.1, math.nan, math.inf, True, "0.3"])
def test_bad_lengths_are_refused(bad: object) -> None:
    with pytest.raises(InvalidInputError, match="upper_arm"):
        with_segments(load_arm("human-left"), bad, 0.28)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="hand"):
        with_segments(load_arm("human-left"), 0.3, 0.28, bad)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- population files


def test_the_shipped_population_files_read() -> None:
    published = read_population(models_dir() / "population" / "published_percentiles.csv")
    assert len(published) == 14
    assert {m.source for m in published} == {"ANSUR2-TR15-007", "NASA-RP1024-T4-secondary",
                                             "deLeva1996-T4-secondary"}  # fmt: skip
    assert [m.hand for m in published if m.hand is not None] == [0.0780, 0.0862]
    scaled = read_population(models_dir() / "population" / "human_urdf_scaled_20.csv")
    assert len(scaled) == 20 and math.isclose(sum(scaled.weights), 1.0)
    ups = sorted({m.upper_arm for m in scaled})
    assert len(ups) == 5 and math.isclose(ups[0], 0.9 * 0.276)
    assert math.isclose(ups[-1], 1.1 * 0.276)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", ["empty"]),
        ("# only a comment\n", ["empty"]),
        ("name,upper_arm_m,forearm_m\n", ["no rows"]),
        ("name,upper_arm_m\na,0.3\n", ["missing column", "forearm_m", "line 1"]),
        ("name,forearm_m,upper\na,0.3,0.3\n", ["missing column", "upper_arm_m"]),
        ("name,upper_arm_m,forearm_m\na,0.3,nan\n", ["line 2", "column 'forearm_m'", "nan"]),
        ("name,upper_arm_m,forearm_m\na,0.3,0.3\nb,-0.2,0.3\n",
         ["line 3", "column 'upper_arm_m'", "> 0"]),
        ("name,upper_arm_m,forearm_m\na,0,0.3\n", ["line 2", "upper_arm_m", "> 0"]),
        ("name,upper_arm_m,forearm_m\na,,0.3\n", ["line 2", "upper_arm_m", "missing value"]),
        ("name,upper_arm_m,forearm_m\na,x,0.3\n", ["line 2", "not a number"]),
        ("name,upper_arm_m,forearm_m,hand_m\na,0.3,0.3,-1\n", ["hand_m", "> 0"]),
        ("name,upper_arm_m,forearm_m,weight\na,0.3,0.3,0\n", ["weight", "a weight > 0"]),
        ("name,upper_arm_m,forearm_m\na,0.3,0.3\na,0.3,0.2\n", ["line 3", "already on line 2"]),
        ("name,upper_arm_m,forearm_m\n,0.3,0.3\n", ["line 2", "empty name"]),
    ],
)  # fmt: skip
def test_bad_population_files_name_the_file_line_and_column(
    tmp_path: Path, text: str, words: list[str]
) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(PopulationError) as info:
        read_population(path)
    message = str(info.value)
    assert message.startswith(str(path)), message
    for word in words:
        assert word in message, f"{word=} missing from {message!r}"


def test_a_missing_population_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(PopulationError, match="cannot read"):
        read_population(tmp_path / "none.csv")


# --------------------------------------------------------------------------- the population map


def test_population_map_is_the_weighted_share_of_the_arm_maps(population_dir: Path) -> None:
    out = population_dir / "out"
    ds = load_population(out)
    weights = np.array([1.0, 3.0, 1.0]) / 5.0  # the empty weight counts 1
    assert np.allclose(ds["weight"].values, weights) and list(ds["arm_name"].values) == [
        "short", "long", "mid"]  # fmt: skip
    n = ds.sizes["x"] // 2
    fraction = np.zeros(ds["population_fraction"].shape)
    mean = np.zeros_like(fraction)
    for k, d in enumerate(sorted((out / "arms").iterdir())):
        arm_map = load(d)
        ri = np.asarray(arm_map["reachability_index"].values)
        o = n - arm_map.sizes["x"] // 2
        block = (slice(o, o + arm_map.sizes["x"]),) * 3
        assert np.array_equal(ds["reachability_index"].values[k][block], ri)
        fraction[block] += weights[k] * (ri > 0)
        mean[block] += weights[k] * ri
        assert json.loads((d / "capmap.json").read_text())["identity"]["extra"][
            "population_member"]["name"] == ds["arm_name"].values[k]  # fmt: skip
    assert np.allclose(ds["population_fraction"].values, fraction, atol=1e-6)
    assert np.allclose(ds["reachability_index_mean"].values, mean, atol=1e-6)
    frac = ds["population_fraction"].values
    assert (frac > 0).any() and (frac == 1).any() and ((frac > 0) & (frac < 1)).any()
    summary = json.loads((out / "population_summary.json").read_text())
    assert summary["arms"] == 3 and summary["voxels_at_level"]["0.95"] > 0
    assert summary["voxels_at_level"]["0.05"] >= summary["voxels_at_level"]["0.5"]
    long_grid = load(out / "arms" / "01-long").sizes["x"]
    assert ds.sizes["x"] == long_grid, "the common grid is the longest arm's"


def test_a_changed_row_is_refused_not_mixed(population_dir: Path, tmp_path: Path) -> None:
    import shutil

    out = tmp_path / "out"
    shutil.copytree(population_dir / "out", out)
    changed = tmp_path / "changed.csv"
    changed.write_text(ROWS.replace("short,0.25,", "short,0.26,"))
    arm = load_arm("human-left")
    with pytest.raises(CapabilityMapError, match=r"00-short holds a capability map with other"):
        build_population(arm, read_population(changed), SPEC, out, progress=False)
    summary = build_population(arm, read_population(changed), SPEC, out, overwrite=True,
                               progress=False)  # fmt: skip
    assert summary.chunks_computed == summary.chunks == 81, "--overwrite replaces every map"
    assert load_population(out)["upper_arm_m"].values[0] == 0.26


def test_interleaving_runs_arms_round_robin() -> None:
    assert interleave([[0, 1, 2], [5], [7, 8]]) == [(0, 0), (1, 5), (2, 7), (0, 1), (2, 8),
                                                     (0, 2)]  # fmt: skip


def test_cli_population_writes_map_plots_and_refuses_bad_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    csv = tmp_path / "pop.csv"
    csv.write_text(ROWS)
    out = tmp_path / "cli"
    args = ["capmap", "--model", "human-left", "--population", str(csv), "--resolution", "0.2",
            "--orientations", "8", "--chunk-voxels", "3", "--workers", "1", "--out", str(out),
            "--no-progress"]  # fmt: skip
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("population map human-left × 3 arms, 0.2 m × 8 super-fibonacci")
    assert "reachable by ≥ 5 %" in printed and "population_levels.png" in printed
    for stem in ("population_levels", "population_index"):
        for ext in ("png", "svg"):
            assert (out / "plots" / f"{stem}.{ext}").stat().st_size > 5000, f"{stem}.{ext}"
    assert (out / "population_input.csv").read_text() == ROWS
    bad = tmp_path / "bad.csv"
    bad.write_text("name,upper_arm_m\na,0.3\n")
    assert main([*args[:4], str(bad), *args[5:]]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "forearm_m" in err, err
