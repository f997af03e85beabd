"""The viewer draws a URDF arm: the Panda example's scene and plan, its arm posed by the
chain's link frames (the flange node at the chain's FK of the pose it is set to)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser")
pytest.importorskip("yourdfpy")

from tableclear import load_library, load_robot
from tableclear.robot import kinematics_of
from tableclear.viewer import Viewer, load_target
from tableclear.viewer._robot import arm_parts

DATA = Path(__file__).resolve().parents[2] / "examples" / "data"


def test_the_panda_example_shows_its_plan_and_moves_its_arm() -> None:
    robot = load_robot(DATA / "panda_holonomic.yaml")
    library = load_library(DATA / "panda_tableware.yaml")
    kin = kinematics_of(robot)
    parts = arm_parts(robot)
    assert {p[0] for p in parts} == set(range(kin.dof + 1))  # one part per link frame
    v = Viewer(load_target(DATA / "panda_scene.yaml", robot=robot, library=library), port=0)
    try:
        api = v.server.scene
        assert len(v.plan.steps) == 4
        for k in range(1, len(v.plan.steps) + 1):
            assert api.get_handle_by_name(f"/plan/base/{k}") is not None
        q = kin.home + 0.1
        base = (0.5, -0.2, 0.3)
        v.robot.set(q, base)
        # The flange's node sits at the chain's FK of q, in the arm's base frame.
        assert len(v.robot.links) == kin.dof + 1
        want = kin.fk(q)
        np.testing.assert_allclose(np.asarray(v.robot.links[-1].position), want[:3, 3], atol=1e-6)
    finally:
        v.stop()
