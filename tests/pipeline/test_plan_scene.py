"""Scene -> costs -> plan: the plan is valid, optimal among methods, and exact geometrically."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tableclear import check_plan, plan_scene, random_scene
from tableclear.geometry import planar_matrix
from ur5e_oracle import oracle_fk


@pytest.mark.parametrize("seed", [0, 3])
def test_dp_is_no_worse_than_the_baselines(seed: int) -> None:
    scene = random_scene(seed)
    dp = plan_scene(scene, method="dp")
    check_plan(dp.problem, dp.plan)
    assert dp.plan.optimal
    for method in ("heuristic", "local"):
        other = plan_scene(scene, method=method)
        check_plan(other.problem, other.plan)
        assert dp.plan.cost <= other.plan.cost + 1e-9


def test_steps_name_objects_once_and_reach_their_grasps() -> None:
    sp = plan_scene(random_scene(5))
    ids = [s.object_id for s in sp.steps]
    assert sorted(ids + sp.unreachable) == sorted(o.id for o in sp.scene.objects)
    robot = sp.costs.robot
    for s in sp.steps:
        # Independent forward model (tests/ur5e_oracle.py), not the Rust core.
        t = planar_matrix(*s.base) @ robot.T_base_arm @ oracle_fk(s.q)
        t = t @ robot.T_flange_tcp
        np.testing.assert_allclose(t, sp.costs.action_T_world_tcp[s.action], atol=1e-6)
    assert len(sp.paths()) >= 1


def test_cli_plan_writes_json_and_plot(tmp_path: Path) -> None:
    scene = tmp_path / "s.yaml"
    random_scene(2).save(scene)
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            "from tableclear.cli import main; main()",
            "plan",
            str(scene),
            "--plot",
            str(tmp_path / "p.png"),
            "-o",
            str(tmp_path / "plan.json"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["format"] == "tableclear-plan/1" and data["optimal"] is True
    assert len(data["steps"]) == len(data["sequence"])


def test_bases_cut_off_from_the_start_are_dropped_not_fatal() -> None:
    # Walls along both long sides of the table leave the robot, parked at the table's end,
    # a corridor around the table's short ends only: the long-side base poses exist (their
    # footprints are clear) but cannot be driven to, so their travel times are infinite.
    from tableclear.scene import parse_scene

    data = random_scene(0).to_dict()
    data["room"]["obstacles"] = [
        [[-2.5, 0.6], [2.5, 0.6], [2.5, 0.9], [-2.5, 0.9]],
        [[-2.5, -0.9], [2.5, -0.9], [2.5, -0.6], [-2.5, -0.6]],
    ]
    data["robot"]["start"] = [-2.0, 0.0, 0.0]
    scene = parse_scene(data, "walled")
    sp = plan_scene(scene)
    assert np.isfinite(sp.costs.nav).all() and np.isfinite(sp.costs.start_nav).all()
    assert any("cannot be driven to" in w for w in sp.costs.warnings)
    check_plan(sp.problem, sp.plan)
    assert len(sp.steps) + len(sp.unreachable) == len(scene.objects)
    for rep in sp.costs.objects:
        assert rep.reachable == (rep.id not in sp.unreachable)
        if not rep.reachable:
            # The walls leave it no base pose, only poses whose motion collides, or only
            # grasps blocked by an object that itself cannot be grasped.
            assert rep.reason.startswith(
                ("blocked by obstacles", "every motion that reaches", "every grasp hits")
            )


def test_objects_blocking_each_other_are_left_with_their_reasons() -> None:
    # Two mugs 2 cm apart: every grasp of each sweeps through the other.
    scene = random_scene(0, 8, clutter="dense")
    sp = plan_scene(scene)
    check_plan(sp.problem, sp.plan)
    left = dict(sp.left)
    assert set(left) == {"mug-1", "mug-2"}
    assert "hits mug-2" in left["mug-1"] and "hits mug-1" in left["mug-2"]
    assert len(sp.steps) + len(left) + len(sp.unreachable) == len(scene.objects)
    assert {x["object_id"] for x in sp.to_json()["left_ids"]} == set(left)


def test_each_step_comes_after_the_objects_its_motion_would_hit() -> None:
    sp = plan_scene(random_scene(0, 8, clutter="dense"))
    done: set[str] = set()
    for s in sp.steps:
        assert set(s.after) <= done, (s.object_id, s.after)
        done.add(s.object_id)
    assert any(s.after for s in sp.steps), "no step had blockers: nothing was tested"
    steps = sp.to_json()["steps"]
    assert [tuple(x.get("after", [])) for x in steps] == [s.after for s in sp.steps]
