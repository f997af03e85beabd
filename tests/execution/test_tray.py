"""Execution in a room with a tray: drop-off trips, the tray's load, replans from a loaded
tray (against an exhaustive enumeration), and the animation of a room."""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tableclear.costs.problem import CostModel
from tableclear.execution import (
    ExecutionParams,
    ExecutionResult,
    actions_from_costs,
    execute,
    remaining_problem,
    sequence_cost,
)
from tableclear.execution.replan import ObjectActions
from tableclear.pipeline import ScenePlan, plan_scene
from tableclear.planning import solve, validate_plan
from tableclear.planning.plan import DropoffVisit
from tableclear.scene.layouts import canteen_scene
from tableclear.scene.library import default_library
from tableclear.scene.schema import Scene

CAPACITY = 3


@pytest.fixture(scope="module")
def canteen() -> tuple[Scene, ScenePlan]:
    """A 3-table canteen with 9 objects and a 3-slot tray, planned with the exact DP."""
    scene = canteen_scene(0, 3, 9, tray_slots=CAPACITY)
    sp = plan_scene(scene)
    assert sp.costs.capacity == CAPACITY and sp.costs.dropoffs
    assert len(sp.visits) >= 2, "the plan needs trips between grasps to test them"
    return scene, sp


@pytest.fixture(scope="module")
def nominal(canteen: tuple[Scene, ScenePlan]) -> ExecutionResult:
    """The canteen executed at exactly the modelled speeds, every grasp holding."""
    scene, sp = canteen
    return execute(sp, scene, ExecutionParams(seed=0, grasp_failure_prob=0, speed_sigma=0))


def _tray_events(res: ExecutionResult, truth: Scene) -> list[tuple[float, int]]:
    """The tray's load after each grasp and trip, replayed from the attempts and trips with
    the true classes' slots (independent of the executor's own count)."""
    lib = default_library()
    true_class = {o.id: o.class_name for o in truth.objects}
    step_of = {s.object_id: s for s in res.steps}
    events: list[tuple[float, int, int]] = []  # (time, order, change)
    for a in res.attempts:
        if a.success:
            st = step_of[a.object_id]
            assert st.true_id is not None
            events.append((a.start + a.executed, 0, lib[true_class[st.true_id]].tray_slots))
    for v in res.dropoffs:
        events.append((v.end, 1, -v.slots))
    events.sort()
    load, out = 0, []
    for t, _, change in events:
        load += change
        out.append((t, load))
    return out


def _check_tray(res: ExecutionResult, truth: Scene, capacity: int) -> None:
    """Never over the capacity, every trip empties what is there, and the tray ends empty
    with every grasped object delivered once."""
    loads = _tray_events(res, truth)
    assert all(0 <= load <= capacity for _, load in loads)
    assert loads and loads[-1][1] == 0
    delivered = [o for v in res.dropoffs for o in v.objects]
    assert sorted(delivered) == sorted(res.grasped)
    assert all(s.tray <= capacity for s in res.timeline)
    assert res.timeline[-1].tray == 0 and res.timeline[-1].delivered == len(res.grasped)
    assert res.dropoffs[-1].why == "final"


def _check_accounting(res: ExecutionResult) -> None:
    """Executed time = drives + attempts + looks + trips (drive and unloading); each motion
    within the speed deviations of its model."""
    rel = res.params.max_relative_deviation
    looks = sum(s.look_time for s in res.steps)
    total = (
        sum(d.executed for d in res.drives)
        + sum(a.executed for a in res.attempts)
        + looks
        + sum(v.executed + v.unload for v in res.dropoffs)
    )
    assert res.total_time == pytest.approx(total, abs=1e-6)
    for v in res.dropoffs:
        assert abs(v.executed - v.planned) <= rel * v.planned + 1e-6
    assert abs(res.total_time - res.modelled_time) <= rel * res.modelled_time + 1e-6
    js = res.to_json()
    assert js["capacity"] == res.capacity
    assert [v["slots"] for v in js["dropoffs"]] == [v.slots for v in res.dropoffs]
    assert js["modelled_time"] == pytest.approx(res.modelled_time)


def test_canteen_execution_follows_the_plans_visits(
    canteen: tuple[Scene, ScenePlan], nominal: ExecutionResult
) -> None:
    scene, sp = canteen
    res = nominal
    assert sorted(res.grasped) == sorted(o.id for o in scene.objects)
    assert not res.replans
    _check_tray(res, scene, CAPACITY)
    _check_accounting(res)
    # The visits the plan says, with the objects grasped since the previous one.
    ids = [s.object_id for s in sp.steps]
    want, done = [], 0
    for v in sp.visits:
        want.append((v.dropoff_id, v.load, tuple(ids[done : v.after])))
        done = v.after
    assert [(v.dropoff_id, v.slots, v.objects) for v in res.dropoffs] == want
    assert [v.why for v in res.dropoffs] == ["planned"] * (len(want) - 1) + ["final"]
    # The planned drive of each trip is the drop-off's to_nav row at the base it left; the
    # drive on is its from_nav row.
    c = sp.costs
    for v in res.dropoffs:
        assert v.origin is not None
        assert v.planned == pytest.approx(c.dropoffs[v.dropoff].to_nav[v.origin])
    back = [d for d in res.drives if d.from_dropoff is not None]
    assert len(back) == len(res.dropoffs) - 1
    for d in back:
        k = next(i for i, x in enumerate(c.dropoffs) if x.id == d.from_dropoff)
        assert d.planned == pytest.approx(c.dropoffs[k].from_nav[d.target])
    # At the modelled speeds, nothing going wrong: the plan's cost plus the wrist looks, but
    # for the picks' times at the wrist camera's poses (millimetres from the planned ones).
    looks = sum(s.look_time for s in res.steps)
    refined = sum(s.expected_pick - s.planned_pick for s in res.steps)
    assert res.total_time == pytest.approx(res.modelled_time, abs=1e-6)
    assert res.total_time == pytest.approx(sp.plan.cost + looks + refined, abs=1e-6)
    assert abs(refined) < 0.05
    log = [m for _, m in res.log if m.startswith("drop-off")]
    assert len(log) == len(res.dropoffs) and "unloaded" in log[0]


def test_canteen_execution_with_failures_and_speed_deviations(
    canteen: tuple[Scene, ScenePlan],
) -> None:
    scene, sp = canteen
    res = execute(sp, scene, ExecutionParams(seed=3, grasp_failure_prob=0.3))
    assert any(not a.success for a in res.attempts)
    assert set(res.grasped) | {s.object_id for s in res.steps if s.outcome != "grasped"} == {
        o.id for o in scene.objects
    }
    _check_tray(res, scene, CAPACITY)
    _check_accounting(res)
    for r in res.replans:
        assert validate_plan(r.sub.problem, r.plan, rel_tol=1e-6) == []


def test_a_plan_that_would_overfill_the_tray_is_replanned(
    canteen: tuple[Scene, ScenePlan],
) -> None:
    """The plan in force without its trips between grasps (only the final one) overfills the
    tray: its cost is infinite at the first look, and the replan plans the trips."""
    scene, sp = canteen
    n = len(sp.plan.sequence)
    last = sp.plan.dropoffs[-1]
    plan = replace(sp.plan, dropoffs=[DropoffVisit(n, last.dropoff, last.nav, last.unload)])
    bad = ScenePlan(sp.scene, sp.costs, sp.problem, plan)
    res = execute(bad, scene, ExecutionParams(seed=0, grasp_failure_prob=0, speed_sigma=0))
    assert sorted(res.grasped) == sorted(o.id for o in scene.objects)
    assert res.replans[0].reason == "invalid" and res.replans[0].before == float("inf")
    assert len(res.dropoffs) > 1
    assert not any(v.why == "tray full" for v in res.dropoffs)
    _check_tray(res, scene, CAPACITY)
    _check_accounting(res)


def test_replans_from_a_loaded_tray(canteen: tuple[Scene, ScenePlan]) -> None:
    """Objects given up after one failed attempt: the replans start with what is on the
    tray (the virtual object's load is the tray's, replayed from the records), and their
    plans are valid plans of the remaining problem."""
    scene, sp = canteen
    params = ExecutionParams(seed=1, grasp_failure_prob=0.35, max_attempts=1)
    res = execute(sp, scene, params)
    loads = _tray_events(res, scene)
    loaded = 0
    for r in res.replans:
        assert validate_plan(r.sub.problem, r.plan, rel_tol=1e-6) == []
        tray = [load for t, load in loads if t <= r.time + 1e-9]
        now = tray[-1] if tray else 0
        if r.sub.virtual is None:
            assert now == 0 or r.at_base is None
            continue
        loaded += 1
        (virtual,) = [a for a in r.sub.problem.actions if a.object == r.sub.virtual]
        assert virtual.load == now > 0 and virtual.cost == 0
        assert r.plan.sequence[0].object == r.sub.virtual
    assert loaded, "no replan with a loaded tray: the test would test nothing"
    _check_tray(res, scene, CAPACITY)
    _check_accounting(res)


# -- the remaining problem from a loaded tray, against an exhaustive enumeration ---------------


def _enumerate(
    costs: CostModel,
    actions: Mapping[int, ObjectActions],
    at: int,
    load: int,
    gone: set[int],
) -> float:
    """Least cost over every order, action and set of trips (a drop-off before any grasp
    or none; the final one after the last), from base ``at`` with ``load`` slots taken:
    written out directly from the problem's definition."""
    cap = costs.capacity
    assert cap is not None
    objs = sorted(actions)
    drops = costs.dropoffs
    best = np.inf
    for order in itertools.permutations(objs):
        for slots in itertools.product(*(range(len(actions[n])) for n in order)):
            if any(
                any(m not in gone and m not in order[:i] for m in actions[n].blockers[s])
                for i, (n, s) in enumerate(zip(order, slots, strict=True))
            ):
                continue
            for trips in itertools.product(range(len(drops) + 1), repeat=len(order)):
                # trips[i]: 0 none, d + 1 drop-off d, before grasp i.
                total, here, tray = 0.0, at, load
                for n, s, t in zip(order, slots, trips, strict=True):
                    k = int(actions[n].base[s])
                    if t:
                        d = drops[t - 1]
                        total += d.to_nav[here] + d.unload_time + d.from_nav[k]
                        tray = 0
                    else:
                        total += costs.nav[here, k]
                    tray += actions[n].load
                    if tray > cap:
                        break
                    total += actions[n].time[s]
                    here = k
                else:
                    final = min(d.to_nav[here] + d.unload_time for d in drops)
                    best = min(best, total + final)
    return float(best)


def _small_case(sp: ScenePlan, objects: Sequence[int], per_object: int) -> dict[int, ObjectActions]:
    """The given objects' fastest actions (at most ``per_object`` each), with loads."""
    out = {}
    for n in objects:
        a = actions_from_costs(sp.costs, n)
        keep = np.argsort(a.time, kind="stable")[:per_object]
        out[n] = ObjectActions(
            n,
            a.class_name,
            a.base[keep],
            [a.grasp[i] for i in keep],
            a.time[keep],
            blockers=tuple(a.blockers[i] for i in keep),
            load=a.load,
        )
    return out


@pytest.mark.parametrize("load", [0, 1, 2, 3])
def test_remaining_problem_from_a_loaded_tray_is_exact(
    canteen: tuple[Scene, ScenePlan], load: int
) -> None:
    _, sp = canteen
    c = sp.costs
    seq = [s.object for s in sp.plan.sequence]
    objects = seq[2:6]
    actions = _small_case(sp, objects, 2)
    gone = set(seq) - set(objects)
    at = int(sp.plan.sequence[1].base)
    sub = remaining_problem(c, actions, at, gone, load)
    assert (sub.virtual is not None) == (load > 0)
    assert sub.problem.capacity == CAPACITY
    assert len(sub.problem.dropoffs) == len(c.dropoffs)
    for d, full in zip(sub.problem.dropoffs, c.dropoffs, strict=True):
        np.testing.assert_array_equal(d.to_nav, full.to_nav[sub.bases])
        np.testing.assert_array_equal(d.from_nav, full.from_nav[sub.bases])
    want = _enumerate(c, actions, at, load, gone)
    dp = solve(sub.problem, method="dp")
    brute = solve(sub.problem, method="brute")
    assert dp.optimal
    assert dp.cost == pytest.approx(want, abs=1e-9)
    assert brute.cost == pytest.approx(want, abs=1e-9)
    assert validate_plan(sub.problem, dp, rel_tol=1e-9) == []
    # Decoded without the virtual object, the plan costs the same from the loaded tray and
    # never overfills it.
    order, visits = sub.decode(dp), sub.visits(dp)
    assert sorted(n for n, _ in order) == sorted(objects)
    cost = sequence_cost(c, actions, order, at, gone, visits, load)
    assert cost == pytest.approx(dp.cost, abs=1e-9)
    tray, drop = load, dict(visits)
    for i, (n, _) in enumerate(order):
        if i in drop:
            tray = 0
        tray += actions[n].load
        assert tray <= CAPACITY
    assert visits and visits[-1][0] == len(order)
    if load == CAPACITY:
        assert visits[0][0] == 0  # a full tray: unload first


def test_sequence_cost_counts_the_trips_and_the_capacity(
    canteen: tuple[Scene, ScenePlan],
) -> None:
    """The cost of the whole original plan from the start, its visits included, is the
    plan's; without its trips between grasps it overfills the tray (infinite)."""
    _, sp = canteen
    c = sp.costs
    actions = {n: actions_from_costs(c, n) for n in range(len(c.object_rows))}
    slot = {}
    for n in actions:
        sel = np.flatnonzero(c.action_object == n)
        slot.update({int(g): s for s, g in enumerate(sel)})
    order = [(st.object, slot[st.action]) for st in sp.plan.sequence]
    visits = [(v.after, v.dropoff) for v in sp.plan.dropoffs]
    assert sequence_cost(c, actions, order, None, (), visits) == pytest.approx(sp.plan.cost)
    assert sequence_cost(c, actions, order, None, (), visits[-1:]) == float("inf")


def test_the_animation_of_a_room(
    canteen: tuple[Scene, ScenePlan], nominal: ExecutionResult, tmp_path: Path
) -> None:
    from PIL import Image

    from tableclear.execution.animate import render_gif

    scene, sp = canteen
    path = render_gif(nominal, sp, scene, tmp_path / "room.gif", frames=16, dpi=40)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames >= 12
        im.seek(im.n_frames - 1)
    # The tray fills and empties along the timeline.
    loads = [s.tray for s in nominal.timeline]
    assert max(loads) == CAPACITY and loads[-1] == 0
    assert any(a > b for a, b in itertools.pairwise(loads))


def test_remaining_problem_from_a_drop_off(canteen: tuple[Scene, ScenePlan]) -> None:
    """Standing at a drop-off (empty tray): the problem starts with its from_nav row, and the
    plan's decoded cost from there is the solvers'."""
    _, sp = canteen
    c = sp.costs
    seq = [s.object for s in sp.plan.sequence]
    objects = seq[3:7]
    actions = _small_case(sp, objects, 2)
    gone = set(seq) - set(objects)
    sub = remaining_problem(c, actions, None, gone, 0, at_dropoff=0)
    assert sub.virtual is None and sub.at_dropoff == 0
    np.testing.assert_array_equal(sub.problem.start_nav, c.dropoffs[0].from_nav[sub.bases])
    dp = solve(sub.problem, method="dp")
    assert dp.cost == pytest.approx(solve(sub.problem, method="brute").cost, abs=1e-9)
    cost = sequence_cost(c, actions, sub.decode(dp), None, gone, sub.visits(dp), 0, 0)
    assert cost == pytest.approx(dp.cost, abs=1e-9)
    with pytest.raises(ValueError, match="tray is empty"):
        remaining_problem(c, actions, None, gone, 1, at_dropoff=0)
    with pytest.raises(ValueError, match="outside"):
        remaining_problem(c, actions, 0, gone, CAPACITY + 1)
