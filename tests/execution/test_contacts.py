"""Contacts of executed plans with the true scene, against an independent dense-sampling
check: the UR5e frames rebuilt from the oracle's DH table, the capsules and the carried box
tested against the true objects with python-fcl (Pan, Chitta and Manocha, ICRA 2012) at
many configurations along every executed leg.

A geometry-aware plan executed exactly touches nothing; a geometry-blind plan of a dense
table touches objects, and the executor reports exactly the objects the dense check finds
(no miss of a penetration deeper than the checker's bound; no report of an object the
capsules do not come within the checker's conservative corner bound of).
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np
import pytest

from tableclear import random_scene
from tableclear.costs.problem import compute_costs, to_problem
from tableclear.execution import ExecutionParams, ExecutionResult, execute
from tableclear.pipeline import ScenePlan
from tableclear.planning import solve, validate_plan
from tableclear.reachability.objects import PickChecker, grasp_width, payload_box, shape_centre
from tableclear.scene import default_library
from tableclear.scene.schema import Scene
from ur5e_oracle import ALPHA, A, D

EXACT = ExecutionParams(
    speed_sigma=0.0, wrist_position_sigma=0.0, wrist_yaw_sigma_deg=0.0, grasp_failure_prob=0.0
)
SAMPLES = 120  # configurations per leg
DEPTH = 1e-3  # penetration the executor must never miss, beyond its resolution bound, m
LIB = default_library()


def _plan(scene: Scene, geometry: bool) -> ScenePlan:
    costs = compute_costs(scene, object_collisions=geometry)
    problem = to_problem(costs)
    return ScenePlan(scene, costs, problem, solve(problem))


@pytest.fixture(scope="module")
def blind() -> tuple[ScenePlan, ExecutionResult]:
    scene = random_scene(0, 12, clutter="dense")
    sp = _plan(scene, geometry=False)
    return sp, execute(sp, scene, EXACT)


# -- the independent check ---------------------------------------------------------------------
def oracle_frames(q: np.ndarray) -> np.ndarray:
    """(7, 4, 4) DH frames 0..6, the textbook product per link."""
    out = [np.eye(4)]
    for qi, a, d, al in zip(q, A, D, ALPHA, strict=True):
        c, s, ca, sa = np.cos(qi), np.sin(qi), np.cos(al), np.sin(al)
        link = np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s],
                         [0, sa, ca, d], [0, 0, 0, 1]])  # fmt: skip
        out.append(out[-1] @ link)
    return np.stack(out)


def _capsule(pa: np.ndarray, pb: np.ndarray, r: float) -> fcl.CollisionObject:
    v = pb - pa
    n = float(np.linalg.norm(v))
    z = np.array([0.0, 0.0, 1.0])
    u = v / n if n > 1e-12 else z
    axis, c = np.cross(z, u), float(z @ u)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        rot = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = axis / s
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        rot = np.eye(3) + s * kx + (1 - c) * kx @ kx
    return fcl.CollisionObject(
        fcl.Capsule(max(r, 1e-6), max(n, 1e-9)), fcl.Transform(rot, (pa + pb) / 2)
    )


def _shape(T: np.ndarray, kind: int, size: np.ndarray) -> fcl.CollisionObject:
    geom = fcl.Box(*(2 * size)) if kind == 0 else fcl.Cylinder(size[0], 2 * size[2])
    return fcl.CollisionObject(geom, fcl.Transform(T[:3, :3], T[:3, 3]))


def _distance(o1: fcl.CollisionObject, o2: fcl.CollisionObject) -> float:
    """Signed-ish distance: negative when the shapes overlap."""
    if fcl.collide(o1, o2, fcl.CollisionRequest(), fcl.CollisionResult()):
        return -1.0
    return float(fcl.distance(o1, o2, fcl.DistanceRequest(), fcl.DistanceResult()))


@dataclass
class Dense:
    """What dense sampling found for one object on one step."""

    distance: float = np.inf  # least capsule (or carried box) distance; <= 0: touching
    deep: bool = False  # penetrated by more than SHRINK at a sample


SHRINK = 0.005 + DEPTH  # the checker's resolution / 2 plus DEPTH


def dense_contacts(sp: ScenePlan, res: ExecutionResult) -> list[dict[str, Dense]]:
    """Per grasped step (in order), per true object still on the table (but the one picked):
    how close the robot comes at SAMPLES configurations of each leg, the legs rebuilt from
    the cost model's actions (not the executor's)."""
    c = sp.costs
    rob = c.robot
    checker = PickChecker(rob)  # only for the capsule model, home, tray and closed fingers
    packed = checker.caps.packed()
    truth = {o.id: o for o in sp.scene.objects}
    on_table = set(truth)
    out: list[dict[str, Dense]] = []
    for st in res.steps:
        if st.outcome != "grasped":
            continue
        n = next(
            i for i, row in enumerate(c.object_rows) if c.scene.objects[row].id == st.object_id
        )
        sel = [a for a in np.flatnonzero(c.action_object == n)
               if c.action_base[a] == st.base and c.action_grasp[a] == st.grasp]  # fmt: skip
        a = int(sel[0])
        cls = LIB[st.class_name]
        g = next(g for g in cls.grasps if g.name == st.grasp)
        x, y, yaw = c.bases[st.base]
        T_world_base = np.array([[np.cos(yaw), -np.sin(yaw), 0, x], [np.sin(yaw), np.cos(yaw), 0, y],
                                 [0, 0, 1, 0], [0, 0, 0, 1.0]])  # fmt: skip
        T_arm_world = np.linalg.inv(T_world_base @ rob.T_base_arm)
        on_table.discard(st.object_id)
        objs = {}
        for oid in on_table:
            o = truth[oid]
            kind, T_oc, size = shape_centre(LIB[o.class_name])
            objs[oid] = (T_arm_world @ o.T_world_object @ T_oc, kind, size)
        fobj = {k: _shape(T, kind, s) for k, (T, kind, s) in objs.items()}
        home = checker.home
        way = [home, c.action_q_pre[a], c.action_q[a], c.action_q_lift[a],
               checker.tray_q[c.action_tray[a]], home]  # fmt: skip
        closed = checker.closed_capsules(grasp_width(cls, g.T_object_tcp, LIB.gripper_stroke))[0]
        pT, ph = payload_box(cls, g.T_object_tcp, rob.T_flange_tcp)
        found = {oid: Dense() for oid in objs}
        for leg, mode in enumerate(["open", "open", "closed", "carrying", "open"]):
            rows = packed if mode == "open" else closed
            fr = rows[:, 0].astype(int)
            for s in np.linspace(0.0, 1.0, SAMPLES):
                f = oracle_frames(way[leg] + s * (way[leg + 1] - way[leg]))
                pa = np.einsum("cij,cj->ci", f[fr], np.c_[rows[:, 1:4], np.ones(len(rows))])[:, :3]
                pb = np.einsum("cij,cj->ci", f[fr], np.c_[rows[:, 4:7], np.ones(len(rows))])[:, :3]
                for oid, (T, _, size) in objs.items():
                    rec = found[oid]
                    reach = np.linalg.norm(size) + 0.2
                    for k in range(len(rows)):
                        d = pb[k] - pa[k]
                        u = np.clip((T[:3, 3] - pa[k]) @ d / max(d @ d, 1e-18), 0, 1)
                        if np.linalg.norm(pa[k] + u * d - T[:3, 3]) > reach:
                            continue
                        dist = _distance(_capsule(pa[k], pb[k], rows[k, 7]), fobj[oid])
                        rec.distance = min(rec.distance, dist)
                        if dist < 0 and not rec.deep:
                            shrunk = _capsule(pa[k], pb[k], rows[k, 7] - SHRINK)
                            rec.deep = _distance(shrunk, fobj[oid]) < 0
                    if mode == "carrying":
                        dist = _distance(_shape(f[6] @ pT, 0, ph), fobj[oid])
                        rec.distance = min(rec.distance, dist)
                        if dist < 0 and not rec.deep:
                            shrunk = _shape(f[6] @ pT, 0, np.maximum(ph - SHRINK, 1e-6))
                            rec.deep = _distance(shrunk, fobj[oid]) < 0
        out.append(found)
    return out


def _reported(res: ExecutionResult) -> list[set[str]]:
    truth_ids = {s.true_id for s in res.steps} | set(res.missed)
    return [
        {ct.touched for ct in s.contacts if ct.touched in truth_ids}
        for s in res.steps
        if s.outcome == "grasped"
    ]


def test_geometry_aware_plans_executed_exactly_touch_nothing() -> None:
    scene = random_scene(1, 12, clutter="dense")
    sp = _plan(scene, geometry=True)
    assert any(sp.costs.action_blockers), "no blockers: the scene is not dense"
    res = execute(sp, scene, EXACT)
    assert len(res.grasped) == len(sp.plan.sequence) >= 10
    assert res.contacts == [], res.contacts
    # The dense check agrees: the robot never touches a true object.
    assert all(d.distance > 0 for step in dense_contacts(sp, res) for d in step.values())


def test_geometry_blind_plan_contacts_are_those_of_dense_sampling(
    blind: tuple[ScenePlan, ExecutionResult],
) -> None:
    sp, res = blind
    assert not sp.costs.collisions["objects"]
    reported = _reported(res)
    dense = dense_contacts(sp, res)
    touching = [{k for k, d in step.items() if d.distance <= 0} for step in dense]
    deep = [{k for k, d in step.items() if d.deep} for step in dense]
    # The grown box's corner bound, (sqrt(3) - 1) times the largest capsule radius, plus
    # resolution / 2: how far from the shapes the checker may report a contact.
    r_max = float(PickChecker(sp.costs.robot).caps.radius.max())
    bound = (np.sqrt(3) - 1) * r_max + 0.005
    assert sum(len(h) for h in deep) >= 3, "too few contacts: nothing was tested"
    for i, (t, r, step) in enumerate(zip(touching, reported, dense, strict=True)):
        # No miss: every object the robot touches at a sample is reported, for this step.
        assert t <= r, (i, t - r)
        # No invention: a reported object comes within the bound of the robot.
        assert all(step[k].distance < bound for k in r), (i, {k: step[k].distance for k in r})
    # Contacts are in the step records, the attempts, the result and its JSON.
    js = res.to_json()
    assert js["num_contacts"] == len(res.contacts) == sum(len(s.contacts) for s in res.steps)
    assert {c["touched"] for c in js["contacts"]} >= set().union(*reported)
    assert any("contact with" in msg for _, msg in res.log)


@pytest.mark.parametrize("seed", [1, 2])
def test_replans_never_take_an_action_before_its_blockers_are_gone(seed: int) -> None:
    """Noisy wrist camera, failing grasps and a bumped object on a dense table: every replan
    is a valid plan of its sub-problem (blockers first; ``validate_plan``)."""
    scene = random_scene(seed, 12, clutter="dense")
    sp = _plan(scene, geometry=True)
    moved = [
        o.model_copy(
            update={"position": (o.position[0] + 0.02, o.position[1] - 0.015, o.position[2])}
        )
        if i == 3
        else o
        for i, o in enumerate(scene.objects)
    ]
    truth = scene.model_copy(update={"objects": moved})
    params = ExecutionParams(seed=seed, grasp_failure_prob=0.3, wrist_position_sigma=0.004)
    res = execute(sp, truth, params)
    assert res.replans, res.log
    blocked_replans = 0
    for r in res.replans:
        assert validate_plan(r.sub.problem, r.plan) == [], r.reason
        blocked_replans += any(a.blockers for a in r.sub.problem.actions)
    assert blocked_replans, "no replanned problem had blockers: nothing was tested"
    outcomes = {s.outcome for s in res.steps}
    assert outcomes <= {"grasped", "failed", "not found", "unreachable", "blocked", "left"}
