"""Reachability: exactness of exported actions, unreachable objects, cache, prefilter, collisions."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from capsule_reference import clear_numpy, segments_hit_box
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from tableclear.costs.problem import compute_costs, problem_dict
from tableclear.geometry import invert, planar_matrix
from tableclear.reachability import NpzCache
from tableclear.reachability.candidates import (
    CandidateEvaluator,
    GridSpec,
    Region,
    grasp_candidates,
)
from tableclear.reachability.collision import dh_frames
from tableclear.robot import ArmKinematics, default_robot
from tableclear.scene import (
    RobotStart,
    Room,
    Scene,
    SceneObject,
    Table,
    default_library,
    random_scene,
)
from ur5e_oracle import oracle_fk

# Each test computes reachability afresh rather than reading an earlier test's cache.
pytestmark = pytest.mark.usefixtures("private_cache")


def _pose(v: list[float]) -> np.ndarray:
    x, y, z, w = v[3:]
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = v[:3]
    return t


def _check_exact(problem: dict[str, Any]) -> None:
    mount, tcp = _pose(problem["robot"]["mount"]), _pose(problem["robot"]["tcp"])
    lower, upper = problem["robot"]["lower"], problem["robot"]["upper"]
    assert problem["actions"], "no actions to check"
    for act in problem["actions"]:
        x, y, yaw = problem["bases"][act["base"]]
        T_world_base = np.array(
            [
                [np.cos(yaw), -np.sin(yaw), 0, x],
                [np.sin(yaw), np.cos(yaw), 0, y],
                [0, 0, 1, 0],
                [0, 0, 0, 1],
            ]
        )
        got = T_world_base @ mount @ oracle_fk(act["q"]) @ tcp
        want = _pose(act["grasp_pose"])
        assert np.linalg.norm(got[:3, 3] - want[:3, 3]) < 1e-3
        assert np.abs(got[:3, :3] - want[:3, :3]).max() < 1e-3
        assert all(lo <= q <= hi for q, lo, hi in zip(act["q"], lower, upper, strict=True))


def test_every_exported_action_is_kinematically_exact() -> None:
    problem = json.loads(json.dumps(problem_dict(compute_costs(random_scene(0)))))
    _check_exact(problem)


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 4))
def test_exactness_on_random_scenes(seed: int, n: int) -> None:
    _check_exact(
        json.loads(json.dumps(problem_dict(compute_costs(random_scene(seed, n), lam=0.3))))
    )


def test_candidate_footprints_are_clear_of_the_table_and_inside_the_room() -> None:
    scene = random_scene(3)
    costs = compute_costs(scene, lam=0.2)
    rob = default_robot()
    table = scene.table.polygon()
    assert scene.room is not None
    room = scene.room.bounds_polygon()
    assert room is not None
    for x, y, yaw in costs.bases:
        fp = rob.base.footprint_polygon(x, y, yaw)
        assert not fp.intersects(table)
        assert room.covers(fp)


def _scene_with(
    objects: list[tuple[str, str, float, float]],
    table: tuple[float, float, float] = (3.0, 2.0, 0.75),
    obstacles: tuple[list[tuple[float, float]], ...] | list[list[tuple[float, float]]] = (),
) -> Scene:
    lib = default_library()
    objs = []
    for oid, cls, x, y in objects:
        objs.append(
            SceneObject.model_validate(
                {"id": oid, "class": cls, "position": (x, y, table[2]), "orientation": (0, 0, 0, 1)}
            )
        )
        assert cls in lib
    hx, hy = table[0] / 2 + 2, table[1] / 2 + 2
    return Scene.from_v1(
        Table(pose=(0.0, 0.0, 0.0), size=table),
        objs,
        RobotStart(start=(hx - 0.8, hy - 0.8, 0.0)),
        Room(bounds=[(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)], obstacles=list(obstacles)),
    )


def test_object_in_the_middle_of_a_large_table_is_reported_not_dropped() -> None:
    scene = _scene_with([("far", "025_mug", 0.0, 0.0), ("near", "025_mug", 1.3, 0.0)])
    costs = compute_costs(scene)
    by_id = {o.id: o for o in costs.objects}
    assert not by_id["far"].reachable and "too far" in by_id["far"].reason
    assert by_id["near"].reachable
    p = problem_dict(costs)
    assert p["num_objects"] == 1
    assert p["objects"][0]["id"] == "near"
    assert p["unreachable"] == [{"id": "far", "class": "025_mug", "reason": by_id["far"].reason}]


def test_object_boxed_in_by_obstacles_is_reported_as_blocked() -> None:
    # A small table, its only object at the +x end, walls of boxes around that end.
    walls = [
        [(0.75, -1.6), (3.0, -1.6), (3.0, -0.5), (0.75, -0.5)],
        [(0.75, 0.5), (3.0, 0.5), (3.0, 1.6), (0.75, 1.6)],
        [(0.85, -0.5), (3.0, -0.5), (3.0, 0.5), (0.85, 0.5)],
        [(-3.0, -1.6), (0.7, -1.6), (0.7, -0.5), (-3.0, -0.5)],
        [(-3.0, 0.5), (0.7, 0.5), (0.7, 1.6), (-3.0, 1.6)],
        [(-3.0, -0.5), (-0.85, -0.5), (-0.85, 0.5), (-3.0, 0.5)],
    ]
    scene = _scene_with([("boxed", "025_mug", 0.6, 0.0)], table=(1.6, 0.9, 0.75), obstacles=walls)
    scene = scene.model_copy(update={"robot": RobotStart(start=(0.0, 2.0, 0.0))})
    costs = compute_costs(scene)
    (rep,) = costs.objects
    assert not rep.reachable
    assert "blocked by obstacles" in rep.reason
    assert problem_dict(costs)["num_objects"] == 0


def test_cache_hit_returns_identical_data(tmp_path: Path) -> None:
    scene = random_scene(1)
    lib = default_library()
    rob = default_robot()
    grid = GridSpec(0.2, np.radians(45))
    Ts = [
        o.T_world_object @ g.T_object_tcp for o in scene.objects for g in lib[o.class_name].grasps
    ]
    cache = NpzCache(tmp_path / "c")
    cold = grasp_candidates(rob, scene.table, grid, Ts, cache)
    assert cache.hits == 0 and cache.misses == len(Ts)
    warm = grasp_candidates(rob, scene.table, grid, Ts, cache)
    assert cache.hits == len(Ts)
    for a, b in zip(cold, warm, strict=True):
        for k, v in a.to_arrays().items():
            np.testing.assert_array_equal(v, b.to_arrays()[k])
    # A different λ is a different key: a miss, not a stale hit.
    grasp_candidates(rob, scene.table, GridSpec(0.25, np.radians(45)), Ts[:1], cache)
    assert cache.misses == len(Ts) + 1


def test_per_grasp_regions_in_one_batch_equal_each_region_alone(tmp_path: Path) -> None:
    """``regions=`` (one region per grasp, one evaluator over their union) gives each grasp
    exactly its candidates with its own region evaluated alone, swept, and caches them
    under that region's key."""
    scene = random_scene(1)
    lib, rob = default_library(), default_robot()
    grid = GridSpec(0.05, np.radians(11.25))
    Ts = [
        o.T_world_object @ g.T_object_tcp for o in scene.objects for g in lib[o.class_name].grasps
    ][:6]
    bases = compute_costs(scene, robot=rob, library=lib).bases  # poses that reach objects
    regions = [Region.around(bases[k % 3 :: 3][:4], 0.1, 0.4) for k in range(len(Ts))]
    cache = NpzCache(tmp_path / "c")
    batch = grasp_candidates(rob, scene.table, grid, Ts, cache, sweep=True, regions=regions)
    assert cache.misses == len(Ts)
    assert sum(len(c.index) for c in batch) > 0
    for T, r, got in zip(Ts, regions, batch, strict=True):
        (alone,) = grasp_candidates(rob, scene.table, grid, [T], None, sweep=True, region=r)
        for k, v in alone.to_arrays().items():
            np.testing.assert_array_equal(v, got.to_arrays()[k])
        (hit,) = grasp_candidates(rob, scene.table, grid, [T], cache, sweep=True, region=r)
        np.testing.assert_array_equal(hit.index, got.index)
    assert cache.hits == len(Ts)


def test_prefilter_drops_no_reachable_grid_pose() -> None:
    scene = random_scene(2)
    rob = default_robot()
    lib = default_library()
    grid = GridSpec(0.1, np.radians(45))
    ev = CandidateEvaluator(rob, scene.table, grid)
    kin = ArmKinematics.of(rob)
    obj = scene.objects[0]
    T_world_tcp = obj.T_world_object @ lib[obj.class_name].grasps[0].T_object_tcp
    kept = {tuple(r) for r in ev.prefilter(T_world_tcp)}
    # Brute force: every grid pose within 2.5 m, IK of the grasp, footprint off the table.
    r = np.arange(-25, 26)
    ix, iy, ik = np.meshgrid(
        r + round(obj.position[0] / 0.1),
        r + round(obj.position[1] / 0.1),
        np.arange(8),
        indexing="ij",
    )
    idx = np.column_stack([ix.ravel(), iy.ravel(), ik.ravel()])
    pose = grid.pose(idx[:, 0], idx[:, 1], idx[:, 2])
    T_arm_world = invert(planar_matrix(pose[:, 0], pose[:, 1], pose[:, 2]) @ rob.T_base_arm)
    sol = kin.ik(T_arm_world @ T_world_tcp @ invert(rob.T_flange_tcp))
    table = scene.table.polygon()
    has_ik = np.asarray(sol.valid.any(axis=1), dtype=bool)
    reach = [
        tuple(idx[n])
        for n in np.flatnonzero(has_ik)
        if not rob.base.footprint_polygon(*pose[n]).intersects(table)
    ]
    assert reach, "the brute force found nothing: the test would prove nothing"
    assert set(reach) <= kept


def test_numpy_dh_frames_match_the_rustoracle_fk() -> None:
    rob = default_robot()
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (50, 6))
    frames = dh_frames(rob.arm.dh.array(), q)
    np.testing.assert_allclose(frames[:, 6], ArmKinematics.of(rob).fk(q), atol=1e-12)
    np.testing.assert_allclose(frames[:, 6], np.stack([oracle_fk(list(v)) for v in q]), atol=1e-12)


def test_capsule_box_test_hits_and_misses() -> None:
    lo, hi = np.zeros(3), np.ones(3)
    seg = np.array
    r = np.array([0.1])
    cases = [
        (seg([-1.0, 0.5, 0.5]), seg([2.0, 0.5, 0.5]), True),  # straight through
        (seg([-1.0, 0.5, 1.05]), seg([2.0, 0.5, 1.05]), True),  # above, within the radius
        (seg([-1.0, 0.5, 1.2]), seg([2.0, 0.5, 1.2]), False),  # above, clear
        (seg([0.5, 0.5, 0.5]), seg([0.5, 0.5, 0.5]), True),  # a point inside
        (seg([2.0, 2.0, 2.0]), seg([3.0, 3.0, 3.0]), False),
    ]
    for a, b, want in cases:
        assert bool(segments_hit_box(a[None, None], b[None, None], r, lo, hi)[0, 0]) is want


def test_arm_table_collision_rejects_poses_with_the_arm_through_the_table() -> None:
    """With the table raised to the TCP's height every grasp from above is in collision."""
    rob = default_robot()
    scene = random_scene(0)
    lib = default_library()
    obj = next(o for o in scene.objects if o.class_name == "025_mug")
    T = obj.T_world_object @ lib[obj.class_name].grasps[0].T_object_tcp
    grid = GridSpec(0.1, np.radians(45))
    normal = grasp_candidates(rob, scene.table, grid, [T])[0]
    high = scene.table.model_copy(update={"size": (1.6, 0.9, float(T[2, 3]) + 0.05)})
    raised = grasp_candidates(rob, high, grid, [T])[0]
    assert len(normal.time) > 0
    assert raised.n_kinematic > 0 and len(raised.time) == 0


def test_room_polygon_shapes_filter() -> None:
    """Bases only where the room is: a room cut to the table's +y side keeps no -y base."""
    scene = random_scene(4)
    room = Polygon([(-3, 0.2), (3, 0.2), (3, 3), (-3, 3)]).union(scene.table.polygon())
    coords = [(float(c[0]), float(c[1])) for c in room.exterior.coords[:-1]]
    assert scene.room is not None
    s2 = scene.model_copy(
        update={"room": Room(bounds=coords), "robot": RobotStart(start=(0.0, 2.0, 0.0))}
    )
    costs = compute_costs(s2, lam=0.2)
    assert len(costs.bases) and (costs.bases[:, 1] > 0).all()


def test_rust_capsule_check_equals_the_numpy_reference() -> None:
    from tableclear.reachability.collision import CapsuleModel

    rob = default_robot()
    caps = CapsuleModel.of(rob)
    assert caps is not None
    rng = np.random.default_rng(7)
    samples = rng.uniform(-np.pi, np.pi, (400, 3, 6))
    # The arm base 0.05-0.6 m from a table block's edge at various heights: both outcomes.
    T_table_arm = np.tile(np.eye(4), (400, 1, 1))
    T_table_arm[:, 0, 3] = 0.8 + rng.uniform(0.05, 0.6, 400)
    T_table_arm[:, 2, 3] = rng.uniform(0.3, 0.9, 400)
    table_box = (np.array([-0.8, -0.45, -1.0]), np.array([0.8, 0.45, 0.75]))
    base_box = (np.array([-0.445, -0.29, -1.0]), np.array([0.445, 0.29, 0.352]))
    dh = rob.arm.dh.array()
    fast = caps.clear(dh, samples, T_table_arm, rob.T_base_arm, table_box, base_box)
    ref = clear_numpy(caps, dh, samples, T_table_arm, rob.T_base_arm, table_box, base_box)
    assert 0 < fast.sum() < len(fast), "need both clear and colliding rows"
    np.testing.assert_array_equal(fast, ref)
