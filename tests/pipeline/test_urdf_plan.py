"""End to end with a URDF arm: a Franka Panda (7 joints, from its URDF) on a holonomic base
plans a table of side plates and cups from a custom library (examples/06), the plan
validates, and no planned motion puts the arm through an object still on the table, by an
independent oracle: yourdfpy's own forward kinematics and FCL's capsule tests on densely
sampled legs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tableclear import load_library, load_robot, load_scene, plan_scene
from tableclear.geometry import planar_matrix
from tableclear.planning import check_plan
from tableclear.reachability.objects import ObjectObstacles, PickChecker
from tableclear.reachability.obstacles import grasp_width
from tableclear.robot import ChainKinematics, kinematics_of

fcl = pytest.importorskip("fcl")
yourdfpy = pytest.importorskip("yourdfpy")

DATA = Path(__file__).resolve().parents[2] / "examples" / "data"
BOX, CYLINDER = 0, 1


@pytest.fixture(scope="module")
def planned() -> tuple:
    robot = load_robot(DATA / "panda_holonomic.yaml")
    library = load_library(DATA / "panda_tableware.yaml")
    scene = load_scene(str(DATA / "panda_scene.yaml"), library=library, robot=robot)
    return robot, library, scene, plan_scene(scene, robot=robot, library=library)


def test_the_panda_plans_every_plate_and_cup_and_the_plan_validates(planned: tuple) -> None:
    robot, _, scene, sp = planned
    assert isinstance(kinematics_of(robot), ChainKinematics)
    check_plan(sp.problem, sp.plan)
    assert sp.plan.optimal
    assert sorted(s.object_id for s in sp.steps) == sorted(o.id for o in scene.objects)
    assert sp.costs.action_q.shape[1] == 7
    assert sp.costs.collisions["objects"] is True
    assert sp.costs.collisions["picks_checked"] > 0
    for s in sp.steps:
        assert s.pick > 0 and s.nav >= 0


def _fcl_capsule(pa: np.ndarray, pb: np.ndarray, r: float) -> object:
    d = pb - pa
    n = float(np.linalg.norm(d))
    z = d / n if n > 1e-12 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return fcl.CollisionObject(fcl.Capsule(r, n), fcl.Transform(R, (pa + pb) / 2))


def _fcl_object(T: np.ndarray, kind: int, size: np.ndarray) -> object:
    shape = fcl.Box(*(2 * size)) if kind == BOX else fcl.Cylinder(size[0], 2 * size[2])
    return fcl.CollisionObject(shape, fcl.Transform(T[:3, :3], T[:3, 3]))


def test_no_planned_motion_enters_an_object_still_on_the_table(planned: tuple) -> None:
    robot, library, scene, sp = planned
    urdf = yourdfpy.URDF.load(robot.arm.urdf, build_scene_graph=True, load_meshes=False)
    chain = robot.arm.chain
    links = ["panda_link0", *[f"panda_link{i}" for i in range(1, 7)], "panda_link8"]

    def frames(q: np.ndarray) -> list[np.ndarray]:
        urdf.update_cfg(dict(zip(chain.joint_names, q, strict=True)))
        return [urdf.get_transform(name, "panda_link0") for name in links]

    checker = PickChecker(robot)
    caps = checker.caps.packed()
    objs = ObjectObstacles.from_scene(scene, library)
    ids = [o.id for o in scene.objects]
    on_table = set(range(len(ids)))
    tol = checker.resolution / 2 + 1e-3  # the kernel's stated worst case, plus slack
    checked = 0
    for step in sp.steps:
        me, k = ids.index(step.object_id), step.action
        T_world_arm = planar_matrix(*step.base) @ robot.T_base_arm
        T_arm_world = np.linalg.inv(T_world_arm)
        qs = [sp.costs.action_q_pre[k], sp.costs.action_q[k], sp.costs.action_q_lift[k]]
        qt = checker.tray_q[sp.costs.action_tray[k]]
        way = [checker.home, *qs, qt, checker.home]
        others = sorted(on_table - {me})
        fobjs = [
            _fcl_object(T_arm_world @ objs.T_world_centre[j], int(objs.kind[j]), objs.size[j])
            for j in others
        ]
        obj = scene.objects[me]
        T_object_tcp = np.linalg.inv(obj.T_world_object) @ sp.costs.action_T_world_tcp[k]
        width = grasp_width(library[obj.class_name], T_object_tcp, library.gripper_stroke)
        closed = checker.closed_capsules(width)[0]
        for leg, mode in enumerate(["open", "open", "closed", "closed", "open"]):
            rows = caps if mode == "open" else closed
            for s in np.linspace(0.0, 1.0, 40):
                f = frames(way[leg] + s * (way[leg + 1] - way[leg]))
                for c in range(len(rows)):
                    fr = int(rows[c, 0])
                    pa = (f[fr] @ np.r_[rows[c, 1:4], 1.0])[:3]
                    pb = (f[fr] @ np.r_[rows[c, 4:7], 1.0])[:3]
                    cap = _fcl_capsule(pa, pb, max(rows[c, 7] - tol, 1e-4))
                    for j, o in zip(others, fobjs, strict=True):
                        req, res = fcl.CollisionRequest(), fcl.CollisionResult()
                        assert not fcl.collide(cap, o, req, res), (step.object_id, leg, ids[j])
                        checked += 1
        on_table.discard(me)
    assert checked > 1000
