"""``bench rooms`` and the naive baseline in rooms: valid plans, the tray policy, outputs."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point

from tableclear.costs.problem import compute_costs, to_problem
from tableclear.errors import UserInputError
from tableclear.experiments import rooms
from tableclear.experiments.naive import naive_plan
from tableclear.planning import check_plan, solve
from tableclear.reachability.cache import NpzCache
from tableclear.scene.layouts import canteen_scene


@pytest.fixture(scope="module")
def canteen() -> tuple[object, object, object]:
    scene = canteen_scene(3, 3, 9, tray_slots=2)
    costs = compute_costs(scene, cache=NpzCache(enabled=False))
    return scene, costs, to_problem(costs)


def test_naive_unloads_at_the_nearest_dropoff_only_when_the_next_object_does_not_fit(
    canteen: tuple,
) -> None:
    scene, costs, problem = canteen
    plan = naive_plan(problem, costs.bases, scene.tables, scene.robot.start)
    check_plan(problem, plan)
    assert sorted(s.object for s in plan.sequence) == list(range(problem.num_objects))
    loads = [problem.actions[s.action].load for s in plan.sequence]
    visits = {v.after: v for v in plan.dropoffs}
    assert max(visits) == len(plan.sequence)  # everything delivered at the end
    load = 0
    for i, w in enumerate(loads):
        if i in visits:
            assert load + w > problem.capacity  # it only unloads when it must
            load = 0
        load += w
        assert load <= problem.capacity
    for v in plan.dropoffs:
        at = plan.sequence[v.after - 1].base
        near = min(range(len(problem.dropoffs)), key=lambda d: problem.dropoffs[d].to_nav[at])
        assert v.dropoff == near
    # DP is no worse, and its own plan passes the same validator.
    dp = solve(problem, "dp")
    check_plan(problem, dp)
    assert dp.optimal and dp.cost <= plan.cost + 1e-9


def test_naive_walks_the_nearest_table_first(canteen: tuple) -> None:
    scene, costs, problem = canteen
    plan = naive_plan(problem, costs.bases, scene.tables, scene.robot.start)

    def table_of(xy: np.ndarray) -> int:
        return int(np.argmin([t.polygon().distance(Point(*xy)) for t in scene.tables]))

    # Tables owning a base pose with an action (all clearable here: no blockers in force).
    tables = {table_of(costs.bases[a.base, :2]) for a in problem.actions if not a.blockers}
    start = Point(*scene.robot.start[:2])
    nearest = min(tables, key=lambda t: scene.tables[t].polygon().distance(start))
    assert table_of(costs.bases[plan.sequence[0].base, :2]) == nearest


def test_bench_rooms_writes_its_outputs_and_passes_its_checks(tmp_path: Path) -> None:
    report = rooms.run_rooms(2, 2, 5, capacity=2, seed=1)
    assert report.violations == []
    summary = rooms.write_outputs(report, tmp_path, n_boot=200)
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert len(rows) == 2 * len(rooms.METHODS)
    assert {r["method"] for r in rows} == set(rooms.METHODS)
    assert all(int(r["dropoff_visits"]) >= 1 for r in rows)
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data == json.loads(json.dumps(summary))
    assert data["config"]["capacity"] == 2 and data["methods"]["dp"]["optimal"] == 2
    for b in rooms.BASELINES:
        lo, hi = data["dp_saving"][b]["ci95"]
        assert lo <= data["dp_saving"][b]["saving_pct"] <= hi
    assert (tmp_path / "rooms.png").stat().st_size > 10_000


def test_bad_options_name_the_option() -> None:
    with pytest.raises(UserInputError, match="--tables"):
        rooms.check_options(1, 0, 5, 2, 0.25, 45.0, 0.25, 1)
    with pytest.raises(UserInputError, match="--capacity"):
        rooms.check_options(1, 2, 5, 0, 0.25, 45.0, 0.25, 1)


@pytest.mark.parametrize("seed", [0, 4])
def test_a_v1_scene_and_its_migration_give_the_same_plan(seed: int) -> None:
    from tableclear.pipeline import plan_scene
    from tableclear.scene.generate import random_scene

    v1 = random_scene(seed, 6, clutter="dense")
    a = plan_scene(v1, cache=NpzCache(enabled=False))
    b = plan_scene(v1.migrated(), cache=NpzCache(enabled=False))
    assert a.problem.capacity is None and not a.problem.dropoffs
    assert b.problem.capacity is None and not b.problem.dropoffs
    assert a.plan.to_json()["sequence"] == b.plan.to_json()["sequence"]
    assert a.plan.cost == b.plan.cost and not a.plan.dropoffs
