"""Table 1 must be read in the standard DH convention (docs/dh_convention.md)."""

from __future__ import annotations

import dataclasses

import numpy as np
from tolerances import AGREEMENT

from arm_ik import Convention, arm_from_dh, load_dh
from arm_ik.catalog import models_dir
from arm_ik.paper.dh_reading import reading_report


def test_standard_reading_gives_the_papers_arm() -> None:
    table = load_dh(models_dir() / "paper_arm.toml")
    report = reading_report(arm_from_dh(table), np.random.default_rng(3), n=100)
    assert report["shoulder axes 1-3 miss one point by [m]"] < AGREEMENT.geometry
    assert report["wrist axes 5-7 miss one point by [m]"] < AGREEMENT.geometry
    for key, value in (("shoulder-elbow", 0.20), ("elbow-wrist", 0.25)):
        assert abs(report[f"{key} distance min [m]"] - value) < AGREEMENT.geometry, key
        assert abs(report[f"{key} distance max [m]"] - value) < AGREEMENT.geometry, key
    assert report["tool position moved by joints 5-7 [m]"] < AGREEMENT.geometry


def test_modified_reading_has_no_spherical_shoulder() -> None:
    table = dataclasses.replace(load_dh(models_dir() / "paper_arm.toml"),
                                convention=Convention.MODIFIED)  # fmt: skip
    report = reading_report(arm_from_dh(table), np.random.default_rng(3), n=100)
    assert report["shoulder axes 1-3 miss one point by [m]"] > 0.1
    assert report["elbow-wrist distance max [m]"] - report["elbow-wrist distance min [m]"] > 0.1
