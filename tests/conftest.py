from __future__ import annotations

import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

import arm_ik


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20100506)


@pytest.fixture(scope="session")
def paper_arm() -> arm_ik.Arm:
    return arm_ik.load_arm("paper")
