"""Costs of rooms (tableclear-scene/2): reachability per table, chairs that block the base but
not the arm above them, navigation among chairs, drop-off rows and the problem export."""

from __future__ import annotations

import copy
import heapq
import itertools
from typing import Any

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon

from rooms import mug, room_scene
from tableclear.costs.collisions import check_motions, plan_motions
from tableclear.costs.navigation import (
    NavWorld,
    angle_diff,
    navigation_costs,
    reference_path,
    trapezoid,
)
from tableclear.costs.problem import CostModel, compute_costs, problem_dict, to_problem
from tableclear.errors import UserInputError
from tableclear.geometry import planar_matrix
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.collision import CapsuleModel, dh_frames
from tableclear.reachability.objects import ObjectObstacles, PickChecker, obstacle_box
from tableclear.robot import default_robot
from tableclear.scene import Obstacle, Scene, default_library, parse_scene, random_scene
from tableclear.scene.schema import SCENE_FORMAT_V2

pytestmark = pytest.mark.usefixtures("private_cache")
ROBOT = default_robot()


def _costs(data: dict[str, Any], **kw: Any) -> CostModel:
    return compute_costs(parse_scene(data), cache=NpzCache(enabled=False), **kw)


def _actions(c: CostModel, object_id: str) -> set[tuple[tuple[float, ...], str, float]]:
    """(base pose, grasp, pick time) of every action of an object."""
    n = [c.scene.objects[r].id for r in c.object_rows].index(object_id)
    return {
        (
            tuple(np.round(c.bases[c.action_base[a]], 9)),
            c.action_grasp[a],
            round(float(c.action_time[a]), 9),
        )
        for a in np.flatnonzero(c.action_object == n)
    }


# -- reachability around every table --------------------------------------------------------------


def test_each_object_is_reached_from_its_own_table_as_if_it_were_alone() -> None:
    """Two tables 1.8 m apart, far beyond the arm's reach of each other: each object's actions
    are exactly those of a scene with its table alone (its own table block decides its
    reachability), and no base pose overlaps either table."""
    data = room_scene()
    data["obstacles"], data["dropoffs"] = [], []
    both = _costs(data)
    assert not both.unreachable
    for table, oid in (("t1", "mug-1"), ("t2", "mug-2")):
        alone = copy.deepcopy(data)
        alone["tables"] = [t for t in data["tables"] if t["id"] == table]
        alone["objects"] = [o for o in data["objects"] if o["id"] == oid]
        one = _costs(alone)
        assert _actions(both, oid) and _actions(both, oid) == _actions(one, oid)
    tables = [t.polygon() for t in both.scene.tables]
    for b in both.bases:
        foot = ROBOT.base.footprint_polygon(*b)
        assert not any(foot.intersects(t) for t in tables)
    # Each object's bases stand at its own table (within the arm's reach), far from the other.
    for n, row in enumerate(both.object_rows):
        own = both.scene.table_of(both.scene.objects[row]).polygon()
        other = next(t for t in tables if not t.equals(own))
        for b in both.bases[both.action_base[both.action_object == n]]:
            assert Point(b[:2]).distance(own) < 1.0 < Point(b[:2]).distance(other)


def test_a_v1_scene_and_its_migration_give_the_same_costs() -> None:
    v1 = random_scene(5)
    a = compute_costs(v1, cache=NpzCache(enabled=False))
    b = compute_costs(v1.migrated(), cache=NpzCache(enabled=False))
    pa, pb = problem_dict(a), problem_dict(b)
    assert pa == pb
    assert "capacity" not in pa and "dropoffs" not in pa  # the tray stays unlimited
    assert all("load" not in act for act in pa["actions"])  # even the bowl's 2 slots


# -- a chair blocks the base, not the arm above it ------------------------------------------------


def _one_table(obstacles: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "format": SCENE_FORMAT_V2,
        "tables": [{"id": "t1", "pose": [0.0, 0.0, 0.0], "size": [1.2, 0.8, 0.75]}],
        "obstacles": obstacles,
        "objects": [mug("mug-1", 0.45, 0.0)],
        "robot": {"start": [0.0, 1.6, 0.0]},
        "room": {"bounds": [[-2.5, -2.5], [2.5, -2.5], [2.5, 2.5], [-2.5, 2.5]]},
    }


def _arm_point_over_the_floor(c: CostModel) -> tuple[int, np.ndarray, float]:
    """An action and a point of its arm's capsule axes at the grasp that is over the floor
    (6 cm clear of the table and the base's footprint), as low as possible but above the
    table top; with the capsule's radius. Forward kinematics of the DH model, not the core."""
    caps = CapsuleModel.of(ROBOT)
    assert caps is not None
    table = c.scene.tables[0].polygon()
    best: tuple[float, int, np.ndarray, float] | None = None
    for a in range(len(c.action_time)):
        b = c.bases[c.action_base[a]]
        foot = ROBOT.base.footprint_polygon(*b)
        T = planar_matrix(*b) @ ROBOT.T_base_arm
        f = dh_frames(ROBOT.arm.dh.array(), c.action_q[a][None])[0]
        for i in range(len(caps.names)):
            pa, pb = f[caps.frame[i]] @ np.r_[caps.a[i], 1], f[caps.frame[i]] @ np.r_[caps.b[i], 1]
            for s in np.linspace(0.0, 1.0, 11):
                p = (T @ (pa + s * (pb - pa)))[:3]
                pt = Point(p[0], p[1])
                over_floor = min(foot.distance(pt), table.distance(pt)) > 0.06
                high = p[2] - caps.radius[i] > 0.45
                if over_floor and high and (best is None or p[2] < best[0]):
                    best = (float(p[2]), a, p, float(caps.radius[i]))
    assert best is not None, "no arm point over the floor: the test scene needs changing"
    return best[1], best[2], best[3]


def test_a_chair_blocks_the_base_but_not_the_arm_above_it() -> None:
    free = _costs(_one_table([]))
    a, p, radius = _arm_point_over_the_floor(free)
    square = [
        [p[0] - 0.04, p[1] - 0.04],
        [p[0] + 0.04, p[1] - 0.04],
        [p[0] + 0.04, p[1] + 0.04],
        [p[0] - 0.04, p[1] + 0.04],
    ]
    chair = Polygon(square)
    low = p[2] - radius - 0.15  # its seat well below the arm there
    base, grasp = tuple(np.round(free.bases[free.action_base[a]], 9)), free.action_grasp[a]
    over = [b for b in free.bases if ROBOT.base.footprint_polygon(*b).intersects(chair)]
    assert over, "some base pose stands where the chair goes (else the test proves nothing)"

    for height, arm_passes in ((low, True), (None, False)):
        c = _costs(
            _one_table(
                [{"id": "chair", "polygon": square, **({"height": height} if height else {})}]
            )
        )
        # The base never stands over the chair, whatever its height.
        assert not any(ROBOT.base.footprint_polygon(*b).intersects(chair) for b in c.bases)
        kept = {
            (tuple(np.round(c.bases[c.action_base[i]], 9)), c.action_grasp[i])
            for i in range(len(c.action_time))
        }
        assert ((base, grasp) in kept) is arm_passes, height

    # The same verdicts from the checker directly, for that pick's whole motion.
    checker = PickChecker(ROBOT, robot_checks=False)
    motions = plan_motions(free, [a])
    alone = ObjectObstacles.from_scene(free.scene)  # just the mug, which the pick skips
    for height, code in ((low, 0), (None, 1)):
        box = obstacle_box(Obstacle(id="chair", polygon=[tuple(v) for v in square], height=height))
        res = check_motions(checker, free.scene, default_library(), motions, alone, fixed=[box])
        assert int(res.excluded[0]) == code


def test_obstacle_box_contains_the_polygon_and_spans_its_height() -> None:
    poly = [(0.0, 0.0), (0.6, 0.2), (0.5, 0.7), (-0.1, 0.4)]
    for height, top in ((0.45, 0.45), (None, 3.0)):
        T, half = obstacle_box(Obstacle(id="o", polygon=poly, height=height))
        local = (np.c_[np.array(poly), np.zeros(4), np.ones(4)] @ np.linalg.inv(T).T)[:, :2]
        assert np.all(np.abs(local) <= half[:2] + 1e-9)  # every vertex inside the box
        assert T[2, 3] + half[2] == pytest.approx(top) and T[2, 3] - half[2] == pytest.approx(-1.0)
        assert 4 * half[0] * half[1] == pytest.approx(Polygon(poly).minimum_rotated_rectangle.area)


# -- navigation among chairs ----------------------------------------------------------------------


def _chair_row_scene() -> Scene:
    """A row of chairs across the room at x = 0 from the bottom wall to y = 0.7 (gaps far
    narrower than the base), a table in a corner: the way round is over the top."""
    chairs = [
        {
            "id": f"chair-{i}",
            "polygon": [[-0.22, y], [0.22, y], [0.22, y + 0.44], [-0.22, y + 0.44]],
            "height": 0.9,
        }
        for i, y in enumerate(np.arange(-2.5, 0.6, 0.46).round(4).tolist())
    ]
    return parse_scene(
        {
            "format": SCENE_FORMAT_V2,
            "tables": [{"id": "t1", "pose": [-2.5, 1.9, 0.0], "size": [1.0, 0.6, 0.75]}],
            "obstacles": chairs,
            "objects": [],
            "robot": {"start": [-1.5, -1.0, 0.0]},
            "room": {"bounds": [[-3.2, -2.5], [3.2, -2.5], [3.2, 2.5], [-3.2, 2.5]]},
        }
    )


def _shortest_length(
    world: NavWorld, scene: Scene, p: np.ndarray, q: np.ndarray
) -> tuple[float, list[np.ndarray]]:
    """Euclidean shortest path among the tables and chairs grown by the circumradius (shapely
    and a Dijkstra of its own: nodes are the grown shapes' corners)."""
    r = ROBOT.base.circumradius
    grown = [
        shapely.MultiPoint(list(s.exterior.coords)).convex_hull.buffer(
            r, join_style="mitre", mitre_limit=10.0
        )
        for s in [*(t.polygon() for t in scene.tables), *(o.shape() for o in scene.obstacles)]
    ]
    assert scene.room is not None and scene.room.bounds is not None
    free_room = Polygon(scene.room.bounds).buffer(-r, join_style="mitre")
    blocked = shapely.union_all([g.buffer(-1e-7, join_style="mitre") for g in grown])
    nodes = [p, q] + [np.asarray(c) for g in grown for c in list(g.exterior.coords)[:-1]]
    nodes = [
        n
        for n in nodes
        if free_room.buffer(1e-7).covers(Point(n)) and not blocked.contains(Point(n))
    ]

    def ok(a: np.ndarray, b: np.ndarray) -> bool:
        seg = LineString([tuple(a), tuple(b)])
        return not seg.intersects(blocked) and free_room.buffer(1e-6).covers(seg)

    dist = {0: 0.0}
    prev: dict[int, int] = {}
    heap = [(0.0, 0)]
    while heap:
        d, i = heapq.heappop(heap)
        if i == 1:
            break
        if d > dist.get(i, np.inf):
            continue
        for j in range(len(nodes)):
            if j != i and ok(nodes[i], nodes[j]):
                nd = d + float(np.hypot(*(nodes[j] - nodes[i])))
                if nd < dist.get(j, np.inf):
                    dist[j], prev[j] = nd, i
                    heapq.heappush(heap, (nd, j))
    path, k = [nodes[1]], 1
    while k != 0:
        k = prev[k]
        path.append(nodes[k])
    return dist[1], path[::-1]


def test_navigation_around_a_chair_row_against_an_independent_shortest_path() -> None:
    scene = _chair_row_scene()
    world = NavWorld.of(scene, ROBOT)
    p, q = np.array([-1.5, -1.0, 0.0]), np.array([1.5, -1.0, np.pi])
    assert world.point_free(np.array([p[:2], q[:2]])).all()
    t = float(navigation_costs(world, q[None], p).start[0])
    v, acc, w, al = ROBOT.base.limits
    straight = float(trapezoid(np.hypot(*(q[:2] - p[:2])), v, acc))
    length, path = _shortest_length(world, scene, p[:2], q[:2])
    # The row forces a detour over its top end: the path is far longer than the straight line.
    assert length > np.hypot(*(q[:2] - p[:2])) + 1.0
    assert max(pt[1] for pt in path) > 0.7
    # Lower bound: no drive of that length is quicker than one straight rest-to-rest leg.
    assert t >= float(trapezoid(length, v, acc)) - 1e-9
    # Upper bound: the shortest path itself, driven leg by leg with turns on the spot.
    legs = [path[i + 1] - path[i] for i in range(len(path) - 1)]
    heads = [float(np.arctan2(d[1], d[0])) for d in legs]
    along = sum(float(trapezoid(np.hypot(*d), v, acc)) for d in legs)
    turns = float(trapezoid(angle_diff(p[2], heads[0]), w, al)) + float(
        trapezoid(angle_diff(heads[-1], q[2]), w, al)
    )
    turns += sum(float(trapezoid(angle_diff(a, b), w, al)) for a, b in itertools.pairwise(heads))
    assert t <= along + turns + 1e-6
    assert t > straight + 2.0
    # And the kernel equals the pure-Python reference Dijkstra over (node, heading) states.
    assert t == pytest.approx(reference_path(world, p, q)[0], rel=1e-9, abs=1e-9)


# -- drop-offs ------------------------------------------------------------------------------------


@pytest.mark.parametrize("close", [True, False])
def test_a_dropoff_at_a_base_pose_gets_that_base_pose_rows(close: bool) -> None:
    data = room_scene()
    data["dropoffs"] = []
    first = _costs(data, close_nav=close)
    j = int(np.argmax(first.start_nav))  # any base; the farthest from the start
    data["dropoffs"] = [
        {"id": "at-base", "pose": [float(x) for x in first.bases[j]], "unload_time_s": 4.0}
    ]
    c = _costs(data, close_nav=close)
    assert np.array_equal(c.bases, first.bases)
    np.testing.assert_allclose(c.nav, first.nav, rtol=0, atol=1e-9)
    (d,) = c.dropoffs
    np.testing.assert_allclose(d.to_nav, c.nav[:, j], rtol=0, atol=1e-9)
    np.testing.assert_allclose(d.from_nav, c.nav[j, :], rtol=0, atol=1e-9)
    assert d.start_nav == pytest.approx(c.start_nav[j], abs=1e-9)
    assert d.unload_time == 4.0 and d.id == "at-base"


def test_dropoff_rows_use_the_base_pose_model() -> None:
    """A drop-off at a free pose: its rows are docking drives plus the kernel's travel, the
    same model as base to base, and obey the triangle inequality with the closed matrix."""
    c = _costs(room_scene())
    (d,) = c.dropoffs
    world = NavWorld.of(c.scene, ROBOT)
    pose = np.array(d.pose)
    raw = navigation_costs(world, c.bases, np.asarray(c.scene.robot.start), pose[None])
    assert d.start_nav <= raw.extra_start[0] + 1e-9
    assert np.all(d.to_nav <= raw.extra_to[0] + 1e-9) and np.all(
        d.from_nav <= raw.extra_from[0] + 1e-9
    )
    # The hatch is free floor: no docking, so leaving it for base k is the reference drive
    # from it to base k's docking point, plus base k's docking drive.
    dock, s, _ = world.docking(c.bases)
    b = ROBOT.base
    for k in range(0, len(c.bases), 7):
        ref, _ = reference_path(world, pose, np.r_[dock[k], c.bases[k, 2]])
        drive = (
            float(trapezoid(s[k], b.max_linear_speed, b.max_linear_acceleration))
            if s[k] > 0
            else 0.0
        )
        assert raw.extra_from[0, k] == pytest.approx(ref + drive, rel=1e-9, abs=1e-9)
    # Closed: no detour through a base pose beats a drop-off row.
    assert np.all(d.to_nav[:, None] <= c.nav + d.to_nav[None, :] + 1e-9)
    assert np.all(d.from_nav[None, :] <= d.from_nav[:, None] + c.nav + 1e-9)
    assert np.all(d.start_nav <= c.start_nav + d.to_nav + 1e-9)


def test_a_cut_off_dropoff_is_a_clear_error() -> None:
    data = room_scene()
    data["room"]["bounds"] = [[-2.0, -2.2], [6.0, -2.2], [6.0, 2.2], [-2.0, 2.2]]
    data["obstacles"].append(
        {"id": "wall", "polygon": [[4.2, -2.2], [4.3, -2.2], [4.3, 2.2], [4.2, 2.2]]}
    )
    data["dropoffs"][0]["pose"] = [5.2, 0.0, 0.0]
    with pytest.raises(
        UserInputError,
        match=r"dropoffs\[0\]: drop-off 'hatch' at \[5.2, 0.0, 0.0\] cannot be driven to",
    ):
        _costs(data)


def test_objects_cut_off_from_the_start_are_named() -> None:
    data = room_scene()
    # A wall from side to side between the tables: t2 and its mug are on the far side.
    data["obstacles"] = [
        {"id": "wall", "polygon": [[1.45, -2.2], [1.55, -2.2], [1.55, 2.2], [1.45, 2.2]]}
    ]
    data["robot"]["start"] = [0.0, 1.6, 0.0]
    data["dropoffs"][0]["pose"] = [0.5, -1.3, 0.0]
    c = _costs(data)
    assert any(
        w.startswith("cut off from the start pose") and "mug-2" in w and "mug-1" not in w
        for w in c.warnings
    )
    assert [o.id for o in c.unreachable] == ["mug-2"]


# -- the export -----------------------------------------------------------------------------------


def test_problem_export_has_the_tray_fields_of_a_room() -> None:
    data = room_scene()
    data["objects"].append(
        {
            "id": "bowl-1",
            "class": "024_bowl",
            "position": [-0.3, -0.1, 0.75],
            "orientation": [0.0, 0.0, 0.0, 1.0],
        }
    )
    c = _costs(data)
    assert c.capacity == 3
    assert len(c.action_load) == len(c.action_time)
    p = problem_dict(c)
    assert p["capacity"] == 3
    names = [o["id"] for o in p["objects"]]
    for act in p["actions"]:
        assert act.get("load", 1) == (2 if names[act["object"]] == "bowl-1" else 1)
        assert ("load" in act) is (names[act["object"]] == "bowl-1")
    (d,) = p["dropoffs"]
    assert set(d) == {"id", "pose", "start_nav", "to_nav", "from_nav", "unload_time"}
    assert d["id"] == "hatch" and d["pose"] == [1.5, -1.3, 0.0] and d["unload_time"] == 6.0
    assert len(d["to_nav"]) == len(d["from_nav"]) == p["num_bases"]
    assert all(np.isfinite(d["to_nav"])) and d["start_nav"] > 0
    # The in-process problem carries the same fields.
    prob = to_problem(c)
    assert prob.capacity == 3
    assert [d.to_json() for d in prob.dropoffs] == p["dropoffs"]
    assert prob.to_json()["actions"] == [
        {k: v for k, v in a.items() if k in ("object", "base", "cost", "grasp", "blockers", "load")}
        for a in p["actions"]
    ]


def test_an_unlimited_room_tray_has_no_capacity_field() -> None:
    data = room_scene()
    data["robot"]["tray_slots"] = "unlimited"
    p = problem_dict(_costs(data))
    assert "capacity" not in p and "dropoffs" in p
