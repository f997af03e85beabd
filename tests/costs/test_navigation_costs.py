"""Navigation: collision-free paths, zero diagonal, triangle inequality, kernel vs reference."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point

from tableclear.costs.navigation import NavWorld, navigation_costs, reference_path
from tableclear.costs.problem import compute_costs
from tableclear.errors import UserInputError
from tableclear.robot import default_robot
from tableclear.scene import Obstacle, Scene, random_scene

# Each test computes reachability afresh rather than reading an earlier test's cache.
pytestmark = pytest.mark.usefixtures("private_cache")


def _scene_with_obstacle(seed: int) -> Scene:
    scene = random_scene(seed)
    box = [(1.3, -0.4), (1.8, -0.4), (1.8, 0.3), (1.3, 0.3)]
    return scene.model_copy(update={"obstacles": [Obstacle(id="obstacle-1", polygon=box)]})


def _free_poses(world: NavWorld, rng: np.random.Generator, n: int) -> np.ndarray:
    out: list[np.ndarray] = []
    while len(out) < n:
        p = np.array([rng.uniform(-2.6, 2.6), rng.uniform(-2.1, 2.1), rng.uniform(-np.pi, np.pi)])
        if world.point_free(p[:2])[0]:
            out.append(p)
    return np.array(out)


@pytest.mark.parametrize("with_obstacle", [False, True])
def test_kernel_equals_reference_and_paths_avoid_grown_obstacles(with_obstacle: bool) -> None:
    scene = _scene_with_obstacle(0) if with_obstacle else random_scene(0)
    world = NavWorld.of(scene, default_robot())
    poses = _free_poses(world, np.random.default_rng(1), 24)
    nc = navigation_costs(world, poses, poses[0])
    assert (nc.dock_length == 0).all()
    grown = [p.buffer(-1e-6, join_style="mitre") for p in world.pieces]
    detours = 0
    for i in range(len(poses)):
        for j in range(len(poses)):
            t, path = reference_path(world, poses[i], poses[j])
            assert t == pytest.approx(nc.matrix[i, j], abs=1e-9)
            detours += len(path) > 2
            for a, b in itertools.pairwise(path):
                seg = LineString([a, b]) if a != b else Point(a)
                assert not any(seg.intersects(g) for g in grown), (i, j, path)
    assert detours > 0, "no path went around an obstacle: the test would prove little"


def test_kernel_equals_reference_with_several_yaws_per_point() -> None:
    # A grid's poses share points (one per yaw); the kernel shares each point's geometry
    # across its yaws, which random poses never exercise.
    scene = _scene_with_obstacle(0)
    world = NavWorld.of(scene, default_robot())
    points = _free_poses(world, np.random.default_rng(2), 8)
    yaws = (-2.5, 0.0, 1.9)
    poses = np.array([[x, y, yaw] for x, y, _ in points for yaw in yaws])
    nc = navigation_costs(world, poses, poses[0])
    for i in range(len(poses)):
        for j in range(len(poses)):
            t, _ = reference_path(world, poses[i], poses[j])
            assert t == pytest.approx(nc.matrix[i, j], abs=1e-9), (i, j)


def test_docking_drives_are_clear_and_end_where_the_base_can_turn() -> None:
    scene = random_scene(0)
    rob = default_robot()
    world = NavWorld.of(scene, rob)
    costs = compute_costs(scene)
    pts, s, ok = world.docking(costs.bases)
    assert ok.all() and (s > 0).any()
    table = scene.table.polygon()
    for (x, y, yaw), p, d in zip(costs.bases, pts, s, strict=True):
        assert world.point_free(p)[0]
        # The swept footprint: the footprints at both ends and their convex hull.
        sweep = (
            rob.base.footprint_polygon(x, y, yaw)
            .union(rob.base.footprint_polygon(p[0], p[1], yaw))
            .convex_hull
        )
        assert not sweep.intersects(table)
        assert np.hypot(p[0] - x, p[1] - y) == pytest.approx(d, abs=1e-9)


def test_matrix_has_zero_diagonal_and_obeys_the_triangle_inequality() -> None:
    costs = compute_costs(random_scene(0))
    m = costs.nav
    assert costs.nav_closed
    assert np.isfinite(m).all() and (m >= 0).all()
    assert (np.diag(m) == 0).all()
    assert (m[~np.eye(len(m), dtype=bool)] > 0).all()
    viol = m[:, None, :] - (m[:, :, None] + m[None, :, :])
    assert viol.max() <= 1e-9
    s = costs.start_nav
    assert (s[None, :] <= s[:, None] + m + 1e-9).all()
    assert not np.allclose(m, m.T), "turning around takes time: expected asymmetry"


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 1000))
def test_closure_only_lowers_entries(seed: int) -> None:
    scene = random_scene(seed, 3)
    raw = compute_costs(scene, lam=0.3, close_nav=False)
    closed = compute_costs(scene, lam=0.3, close_nav=True)
    assert (closed.nav <= raw.nav + 1e-12).all()
    assert (closed.start_nav <= raw.start_nav + 1e-12).all()
    assert np.array_equal(raw.bases, closed.bases)
    # Against a plain Floyd-Warshall of the raw matrix with the start as an extra row.
    k = len(raw.bases)
    full = np.zeros((k + 1, k + 1))
    full[:k, :k], full[k, :k], full[:k, k] = raw.nav, raw.start_nav, np.inf
    for m in range(k + 1):
        full = np.minimum(full, full[:, m, None] + full[None, m, :])
    np.testing.assert_allclose(closed.nav, full[:k, :k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(closed.start_nav, full[k, :k], rtol=0, atol=1e-9)


def test_nav_time_lower_bound_by_straight_line_distance() -> None:
    costs = compute_costs(random_scene(5))
    b = costs.bases
    d = np.hypot(b[:, None, 0] - b[None, :, 0], b[:, None, 1] - b[None, :, 1])
    v = default_robot().base.max_linear_speed
    assert (costs.nav >= d / v - 1e-9).all()


def test_boxed_in_start_pose_is_a_warning_not_a_crash() -> None:
    from tableclear.costs.problem import problem_dict
    from tableclear.scene import RobotStart

    scene = random_scene(0)
    assert scene.room is not None and scene.room.bounds is not None
    hx, hy = max(x for x, _ in scene.room.bounds), max(y for _, y in scene.room.bounds)
    # Facing along a wall, 1 cm from it: no room to turn, and driving straight never helps.
    start = (-hx + 0.46, hy - 0.30, 0.0)
    boxed = scene.model_copy(update={"robot": RobotStart(start=start)})
    costs = compute_costs(boxed)
    assert costs.warnings and "boxed in" in costs.warnings[0]
    assert np.isfinite(costs.start_nav).all() and (costs.start_nav > 0).all()
    assert problem_dict(costs)["warnings"] == costs.warnings


def _reference_holonomic(world: NavWorld, a: np.ndarray, b: np.ndarray) -> float:
    """Independent holonomic leg time: Dijkstra over the corners (no heading states), each
    segment from rest to rest, the rotation overlapping the whole leg."""
    import heapq

    v, acc, w, al = world.robot.base.limits

    def trap(d: float, vmax: float, amax: float) -> float:
        d = abs(d)
        return d / vmax + vmax / amax if d * amax >= vmax * vmax else 2 * np.sqrt(d / amax)

    turn = abs((b[2] - a[2] + np.pi) % (2 * np.pi) - np.pi)
    pts = [np.asarray(a[:2], float), *map(np.asarray, world.nodes), np.asarray(b[:2], float)]
    goal = len(pts) - 1
    best = {0: 0.0}
    heap = [(0.0, 0)]
    while heap:
        t, i = heapq.heappop(heap)
        if i == goal:
            break
        if t > best.get(i, np.inf):
            continue
        for j in range(1, len(pts)):
            if j != i and world.segment_free(pts[i], pts[j]):
                c = t + trap(float(np.hypot(*(pts[j] - pts[i]))), v, acc)
                if c < best.get(j, np.inf):
                    best[j] = c
                    heapq.heappush(heap, (c, j))
    return max(best[goal], trap(turn, w, al))


@pytest.mark.parametrize("with_obstacle", [False, True])
def test_holonomic_kernel_equals_an_independent_dijkstra(with_obstacle: bool) -> None:
    scene = _scene_with_obstacle(0) if with_obstacle else random_scene(0)
    rob = default_robot()
    holo = rob.model_copy(update={"base": rob.base.model_copy(update={"drive": "holonomic"})})
    world = NavWorld.of(scene, holo)
    poses = _free_poses(world, np.random.default_rng(2), 20)
    nc = navigation_costs(world, poses, poses[0])
    diff = navigation_costs(NavWorld.of(scene, rob), poses, poses[0])
    for i in range(len(poses)):
        for j in range(len(poses)):
            ref = 0.0 if i == j else _reference_holonomic(world, poses[i], poses[j])
            assert nc.matrix[i, j] == pytest.approx(ref, abs=1e-9), (i, j)
    # Never slower than turning on the spot and driving along the heading.
    assert (nc.matrix <= diff.matrix + 1e-9).all()
    assert (nc.matrix < diff.matrix - 1e-6).mean() > 0.5


def test_robot_file_chooses_the_drive(tmp_path: Path) -> None:
    from importlib import resources

    from tableclear.robot.model import load_robot

    src = resources.files("tableclear").joinpath("data/robot.yaml").read_text()
    f = tmp_path / "holo.yaml"
    f.write_text(src.replace("  model: MiR100\n", "  model: MiR100\n  drive: holonomic\n"))
    assert load_robot(f).base.drive == "holonomic"
    f.write_text(src.replace("  model: MiR100\n", "  model: MiR100\n  drive: tank\n"))
    with pytest.raises(UserInputError, match="drive"):
        load_robot(f)


def test_plan_on_a_holonomic_base_validates_and_is_no_slower() -> None:
    from tableclear.pipeline import plan_scene
    from tableclear.planning import check_plan

    scene = random_scene(3)
    rob = default_robot()
    holo = rob.model_copy(update={"base": rob.base.model_copy(update={"drive": "holonomic"})})
    sp_h = plan_scene(scene, robot=holo, method="dp")
    sp_d = plan_scene(scene, robot=rob, method="dp")
    check_plan(sp_h.problem, sp_h.plan)
    assert sp_h.plan.optimal and sp_d.plan.optimal
    # The same actions exist for both; every leg is no slower holonomically.
    assert sp_h.plan.cost <= sp_d.plan.cost + 1e-9


def test_an_oversized_navigation_matrix_is_refused_before_any_leg(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from tableclear.costs.stages import NAV_BUDGET_ENV, nav_budget_problem

    assert nav_budget_problem(10_000) is None  # 1.5 GiB: within the default 8 GiB
    msg = nav_budget_problem(40_000)
    assert msg is not None and "40,000 x 40,000" in msg and "TABLECLEAR_MAX_NAV_GIB" in msg
    monkeypatch.setenv(NAV_BUDGET_ENV, "1e-6")
    with pytest.raises(UserInputError, match="navigation matrix"):
        compute_costs(random_scene(0))
    monkeypatch.setenv(NAV_BUDGET_ENV, "nan")
    with pytest.raises(UserInputError, match=NAV_BUDGET_ENV):
        compute_costs(random_scene(0))
