"""The chain of trust: DH product, Pinocchio FK of the generated URDF and yourdfpy FK agree."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tolerances import AGREEMENT

from arm_ik import Arm, Convention, DHRow, DHTable, arm_from_dh, load_dh
from arm_ik.catalog import models_dir
from arm_ik.dh import transform_from_xyz_rpy
from arm_ik.pose import orientation_error, position_error
from arm_ik.urdf import BASE_LINK, TOOL_LINK

N_PINOCCHIO = 10_000
N_YOURDFPY = 500


def _check_pinocchio(arm: Arm, table: DHTable, rng: np.random.Generator) -> None:
    q = rng.uniform(-math.pi, math.pi, (N_PINOCCHIO, 7))
    dh, pin_fk = table.fk(q), arm.fk(q)
    assert position_error(dh, pin_fk).max() <= AGREEMENT.fk
    assert orientation_error(dh, pin_fk).max() <= AGREEMENT.fk


def _check_yourdfpy(arm: Arm, table: DHTable, tmp: Path, rng: np.random.Generator) -> None:
    path = tmp / "arm.urdf"
    path.write_text(arm.urdf)
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    assert list(robot.actuated_joint_names) == table.joint_names
    q = rng.uniform(-math.pi, math.pi, (N_YOURDFPY, 7))
    reached = np.empty((N_YOURDFPY, 4, 4))
    for i, qi in enumerate(q):
        robot.update_cfg(qi)
        reached[i] = robot.get_transform(TOOL_LINK, BASE_LINK)
    dh = table.fk(q)
    assert position_error(dh, reached).max() <= AGREEMENT.fk
    assert orientation_error(dh, reached).max() <= AGREEMENT.fk


def test_paper_arm_three_way(paper_arm: Arm, tmp_path: Path, rng: np.random.Generator) -> None:
    assert paper_arm.dh is not None
    _check_pinocchio(paper_arm, paper_arm.dh, rng)
    _check_yourdfpy(paper_arm, paper_arm.dh, tmp_path, rng)


_length = st.floats(-0.5, 0.5, allow_nan=False).filter(lambda x: abs(x) > 1e-3)
_angle = st.floats(-math.pi, math.pi, allow_nan=False)


@st.composite
def dh_tables(draw: st.DrawFn, convention: Convention) -> DHTable:
    rows = tuple(
        # Odd rows get a negative twist so every table exercises α < 0.
        DHRow(
            a=draw(_length),
            alpha=-abs(draw(_angle)) if i % 2 else draw(_angle),
            d=draw(_length),
            theta_offset=draw(_angle),
            name=f"j{i}",
        )
        for i in range(1, 8)
    )
    base = transform_from_xyz_rpy([draw(_length) for _ in range(3)],
                                  [draw(_angle) for _ in range(3)])  # fmt: skip
    tool = transform_from_xyz_rpy([draw(_length) for _ in range(3)],
                                  [draw(_angle) for _ in range(3)])  # fmt: skip
    return DHTable(rows, convention, transform_base_to_world=base, transform_tool_to_flange=tool)


@pytest.mark.slow
@pytest.mark.parametrize("convention", list(Convention))
@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_random_tables_three_way(
    convention: Convention, data: st.DataObject, tmp_path: Path
) -> None:
    table = data.draw(dh_tables(convention))
    arm = arm_from_dh(table)
    rng = np.random.default_rng(7)
    _check_pinocchio(arm, table, rng)
    _check_yourdfpy(arm, table, tmp_path, rng)


def test_committed_urdf_is_not_stale() -> None:
    table = load_dh(models_dir() / "paper_arm.toml")
    committed = (models_dir() / "paper_arm.urdf").read_text()
    from arm_ik.urdf import urdf_from_dh

    assert committed == urdf_from_dh(table), (
        "models/paper_arm.urdf is stale: run "
        "`arm-ik urdf models/paper_arm.toml -o models/paper_arm.urdf`"
    )
