"""The naive baseline: valid plans, the clockwise walk, and DP never worse than a baseline."""

from __future__ import annotations

import numpy as np
import pytest

from tableclear.costs.problem import CostModel, compute_costs, to_problem
from tableclear.errors import UserInputError
from tableclear.experiments.naive import EdgeFrame, naive_plan
from tableclear.experiments.paper import scene_seed
from tableclear.planning import Action, Problem, check_plan, solve
from tableclear.reachability.cache import NpzCache
from tableclear.scene.generate import random_scene
from tableclear.scene.schema import Table


def _costs(seed: int) -> tuple[CostModel, Problem]:
    scene = random_scene(scene_seed(0, seed))
    costs = compute_costs(scene, cache=NpzCache(enabled=False))
    return costs, to_problem(costs)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_naive_is_valid_and_dp_is_no_worse(seed: int) -> None:
    costs, problem = _costs(seed)
    scene = costs.scene
    naive = naive_plan(problem, costs.bases, scene.table, scene.robot.start)
    check_plan(problem, naive)
    assert naive.method == "naive" and not naive.optimal
    assert sorted(s.object for s in naive.sequence) == list(range(problem.num_objects))
    dp, heur = solve(problem, "dp"), solve(problem, "heuristic")
    assert dp.optimal
    assert dp.cost <= naive.cost + 1e-9
    assert dp.cost <= heur.cost + 1e-9


def test_naive_walks_clockwise_from_the_nearest_edge_point() -> None:
    costs, problem = _costs(0)
    scene = costs.scene
    plan = naive_plan(problem, costs.bases, scene.table, scene.robot.start)
    edge = EdgeFrame(scene.table)
    _, (u0,) = edge.nearest(np.array([scene.robot.start[:2]]))
    _, u = edge.nearest(costs.bases[[s.base for s in plan.sequence], :2])
    q = plan.stats["q"]
    walked = np.mod(u0 - u, edge.perimeter)
    # Bases just behind the start (within q/2) belong to the first stop.
    walked[walked > edge.perimeter - q / 2] -= edge.perimeter
    # One lap here: the stops' clockwise distance from the start never decreases (within
    # the ±q/2 a stop owns).
    assert plan.stats["laps"] == 1
    assert np.all(np.diff(walked) >= -q - 1e-9)
    assert walked[-1] > walked[0]


def test_edge_frame_runs_counter_clockwise_and_round_trips() -> None:
    table = Table(pose=(0.5, -0.2, 0.3), size=(1.6, 0.9, 0.75))
    edge = EdgeFrame(table)
    assert edge.perimeter == pytest.approx(5.0)
    us = np.linspace(0.0, 4.99, 37)
    pts = np.array([edge.point(u) for u in us])
    back, u = edge.nearest(pts)
    np.testing.assert_allclose(back, pts, atol=1e-9)
    np.testing.assert_allclose(u, us, atol=1e-9)
    # Counter-clockwise: the angle around the table's centre increases with u.
    ang = np.unwrap(np.arctan2(pts[:, 1] + 0.2, pts[:, 0] - 0.5))
    assert np.all(np.diff(ang) > 0)


def test_a_single_stop_per_lap_still_grasps_everything() -> None:
    # q longer than the perimeter: one stop owns every base pose, so the robot needs as
    # many laps as the chosen poses take, and still grasps every object.
    costs, problem = _costs(1)
    scene = costs.scene
    plan = naive_plan(problem, costs.bases, scene.table, scene.robot.start, q=100.0)
    check_plan(problem, plan)
    assert plan.stats["stops_per_lap"] == 1
    assert len(plan.sequence) == problem.num_objects


def test_bad_q_and_mismatched_bases_are_user_errors() -> None:
    costs, problem = _costs(0)
    scene = costs.scene
    with pytest.raises(UserInputError, match="q = 0"):
        naive_plan(problem, costs.bases, scene.table, scene.robot.start, q=0.0)
    with pytest.raises(UserInputError, match="base poses"):
        naive_plan(problem, costs.bases[:-1], scene.table, scene.robot.start)


def _with_blockers(problem: Problem, blockers: dict[int, tuple[int, ...]]) -> Problem:
    """The problem with every action of object n blocked by ``blockers[n]``."""
    acts = [
        Action(a.object, a.base, a.cost, a.extra, blockers.get(a.object, ()))
        for a in problem.actions
    ]
    return Problem(
        problem.num_objects,
        problem.num_bases,
        problem.start_nav,
        problem.nav,
        acts,
        end_nav=problem.end_nav,
        extra=problem.extra,
    )


def test_naive_respects_blockers_and_leaves_what_cannot_be_cleared() -> None:
    costs, base_problem = _costs(1)
    assert base_problem.num_objects >= 4
    # 1 must go before 0; 2 and 3 block each other (a cycle nobody can clear).
    problem = _with_blockers(base_problem, {0: (1,), 2: (3,), 3: (2,)})
    scene = costs.scene
    naive = naive_plan(problem, costs.bases, scene.table, scene.robot.start)
    check_plan(problem, naive)
    order = [s.object for s in naive.sequence]
    assert order.index(1) < order.index(0)
    assert [x["object"] for x in naive.left] == [2, 3]
    assert sorted(order) == [n for n in range(problem.num_objects) if n not in (2, 3)]
    dp = solve(problem, "dp")
    assert dp.left == naive.left and dp.cost <= naive.cost + 1e-9
