"""The executor: consistent times, eye-in-hand replanning, grasp failures, false anchors."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tableclear import random_scene
from tableclear.costs.problem import compute_costs
from tableclear.execution import ExecutionParams, ExecutionResult, execute, refine_actions
from tableclear.execution.replan import actions_from_costs
from tableclear.geometry import planar_matrix, quat_to_matrix, yaw_of_matrix
from tableclear.pipeline import ScenePlan, plan_scene
from tableclear.planning import Problem, validate_plan
from tableclear.planning.problem import Action
from tableclear.scene.schema import Scene, SceneObject

from .test_replan import brute_force

EXACT = ExecutionParams(
    speed_sigma=0.0, wrist_position_sigma=0.0, wrist_yaw_sigma_deg=0.0, grasp_failure_prob=0.0
)


def _with(scene: Scene, objects: list[SceneObject]) -> Scene:
    return scene.model_copy(update={"objects": objects})


def _check_times(res: ExecutionResult) -> None:
    """Every executed motion within the speed deviations of its modelled time; sums add up."""
    rel = res.params.max_relative_deviation
    for d in res.drives:
        assert d.executed == pytest.approx(d.planned / d.factor, abs=1e-6)
        assert abs(d.executed - d.planned) <= rel * d.planned + 1e-6
    g = res.params
    for a in res.attempts:
        assert abs(a.executed - a.expected) <= rel * a.expected + 1e-6
    looks = sum(s.look_time for s in res.steps)
    total = sum(d.executed for d in res.drives) + sum(a.executed for a in res.attempts) + looks
    assert res.total_time == pytest.approx(total, abs=1e-6)
    assert abs(res.total_time - res.modelled_time) <= rel * res.modelled_time + 1e-6
    assert all(a.expected > 0 for a in res.attempts) and g.look_time >= 0


def test_exact_execution_takes_the_planned_time(planned: ScenePlan) -> None:
    res = execute(planned, planned.scene, EXACT)
    assert not res.replans
    assert res.grasped == [s.object_id for s in planned.steps]
    looks = sum(s.look_time for s in res.steps)
    assert looks == pytest.approx(EXACT.look_time * len(planned.steps))
    assert res.total_time == pytest.approx(planned.plan.cost + looks, abs=1e-6)
    for s, p in zip(res.steps, planned.steps, strict=True):
        assert s.executed_pick == pytest.approx(p.pick, abs=1e-6)
        assert s.executed_nav == pytest.approx(p.nav, abs=1e-6)
    _check_times(res)
    # The object rides to the tray: it leaves the table at the close and never comes back.
    present = [{o.id for o in planned.scene.objects}]
    for smp in res.timeline:
        present.append(set(smp.on_table) | ({smp.carried} if smp.carried else set()))
    assert all(b <= a for a, b in itertools.pairwise(present))
    assert not res.timeline[-1].on_table


def test_noisy_execution_grasps_every_object_once(planned: ScenePlan) -> None:
    params = ExecutionParams(seed=4, grasp_failure_prob=0.3, max_attempts=5)
    res = execute(planned, planned.scene, params)
    assert sorted(res.grasped) == sorted(o.id for o in planned.scene.objects)
    assert len(set(res.grasped)) == len(res.grasped)
    assert {a.success for a in res.attempts} == {True, False}
    assert sum(a.success for a in res.attempts) == len(res.grasped)
    assert any(s.attempts > 1 and s.outcome == "grasped" for s in res.steps)  # retried
    assert res.total_time != pytest.approx(res.modelled_time, abs=1e-3)  # deviations happen
    _check_times(res)
    again = execute(planned, planned.scene, params)
    assert again.total_time == res.total_time and again.log == res.log


def _invalidating_shift(sp: ScenePlan) -> tuple[int, Scene, SceneObject] | None:
    """Truth with the first object moved (< the wrist gate) so its planned base fails."""
    c = sp.costs
    first = sp.plan.sequence[0]
    o = c.scene.objects[c.object_rows[first.object]]
    yaw = yaw_of_matrix(quat_to_matrix(o.orientation))
    for d in (0.03, 0.05, 0.07, 0.09):
        for ang in np.linspace(0.0, 2 * np.pi, 8, endpoint=False):
            x, y = o.position[0] + d * np.cos(ang), o.position[1] + d * np.sin(ang)
            T = planar_matrix(x, y, yaw)
            T[2, 3] = o.position[2]
            new = refine_actions(c, first.object, o.class_name, T)
            if len(new) and new.at_base(first.base) is None:
                moved = o.model_copy(update={"position": (float(x), float(y), o.position[2])})
                objs = [moved if p.id == o.id else p for p in c.scene.objects]
                return first.object, _with(c.scene, objs), moved
    return None


@pytest.fixture(scope="module")
def shifted() -> tuple[ScenePlan, tuple[int, Scene, SceneObject]]:
    """The first scene (by seed) whose first planned action a shift within the wrist gate
    invalidates. Which scene that is depends on the last bits of numpy's trigonometry,
    which differ between CPUs (AVX-512 and AVX2 builds of its loops), so several are tried."""
    for seed in range(10):
        sp = plan_scene(random_scene(seed))
        found = _invalidating_shift(sp)
        if found is not None:
            return sp, found
    raise AssertionError("no shift within the wrist gate invalidates a first action")


def test_perturbed_pose_invalidating_the_next_action_triggers_an_optimal_replan(
    shifted: tuple[ScenePlan, tuple[int, Scene, SceneObject]],
) -> None:
    planned, (n, truth, moved) = shifted
    res = execute(planned, truth, EXACT)
    assert res.replans, res.log
    r = res.replans[0]
    assert r.reason == "invalid" and r.object_id == moved.id
    assert r.at_base == planned.plan.sequence[0].base
    assert r.before == float("inf") and r.optimal

    # From scratch, independently: the moved object's costs from a one-object scene through
    # compute_costs, the others' from the original cost model, nav from the current base.
    c = planned.costs
    single = compute_costs(_with(planned.scene, [moved]), robot=c.robot)
    index = {tuple(np.round(b, 9)): k for k, b in enumerate(c.bases)}
    acts: list[Action] = []
    bases: list[int] = []

    def sub_base(k: int) -> int:
        if k not in bases:
            bases.append(k)
        return bases.index(k)

    others = [m for m in range(len(c.object_rows)) if m != n]
    for i, m in enumerate([n, *others]):
        if m == n:
            for b, t in zip(single.action_base, single.action_time, strict=True):
                k = index.get(tuple(np.round(single.bases[b], 9)))
                if k is not None:  # base poses the plan has no navigation times for are out
                    acts.append(Action(i, sub_base(k), float(t)))
        else:
            for a in np.flatnonzero(c.action_object == m):
                acts.append(Action(i, sub_base(int(c.action_base[a])), float(c.action_time[a])))
    ks = np.array(bases)
    problem = Problem(
        len(c.object_rows), len(ks), c.nav[r.at_base, ks], c.nav[np.ix_(ks, ks)], acts
    )
    assert r.after == pytest.approx(brute_force(problem), abs=1e-6)

    # And the robot goes on to clear the table.
    assert sorted(res.grasped) == sorted(o.id for o in planned.scene.objects)
    _check_times(res)


def test_small_changes_keep_the_plan(planned: ScenePlan) -> None:
    res = execute(planned, planned.scene, ExecutionParams(seed=1, grasp_failure_prob=0.0))
    # The wrist camera's millimetres change pick times a little; a replan only when cheaper,
    # or when the planned pick at this base now grazes the table or a neighbour.
    for r in res.replans:
        assert r.reason in ("cheaper", "invalid"), r.reason
        if r.reason == "invalid":
            c = planned.costs
            n = next(
                m for m, row in enumerate(c.object_rows) if c.scene.objects[row].id == r.object_id
            )
            gone = {m for m in range(len(planned.costs.object_rows)) if m not in r.actions}
            assert r.at_base is not None and r.actions[n].at_base(r.at_base, gone) is None
    assert res.grasped and len(res.grasped) == len(planned.steps)
    assert not res.contacts


def test_grasps_that_always_fail_leave_the_objects_and_replan_the_rest(
    planned: ScenePlan,
) -> None:
    res = execute(
        planned, planned.scene, ExecutionParams(seed=2, grasp_failure_prob=1.0, max_attempts=2)
    )
    assert res.grasped == []
    assert all(s.outcome == "failed" and s.attempts == 2 for s in res.steps)
    assert len(res.attempts) == 2 * len(planned.steps)
    # Every give-up but the last replans the objects still on the table, from where it is
    # (the others: the wrist camera's refined pose made the planned pick impossible).
    failed = [r for r in res.replans if r.reason == "grasp failed"]
    assert len(failed) == len(planned.steps) - 1
    assert {r.reason for r in res.replans} <= {"grasp failed", "invalid", "cheaper"}
    for r in res.replans:
        assert r.optimal and r.after == pytest.approx(brute_force(r.sub.problem), abs=1e-6)
        assert validate_plan(r.sub.problem, r.plan) == []
    assert len(res.timeline[-1].on_table) == len(planned.scene.objects)
    _check_times(res)


def test_a_false_anchor_is_dropped_and_a_missed_object_reported(planned: ScenePlan) -> None:
    truth = _with(planned.scene, planned.scene.objects[1:])
    res = execute(planned, truth, EXACT)
    lost = planned.scene.objects[0].id
    outcome = {s.object_id: s.outcome for s in res.steps}
    assert outcome.pop(lost) == "not found"
    assert set(outcome.values()) == {"grasped"}
    assert any(r.reason == "not found" for r in res.replans) or res.steps[-1].object_id == lost
    extra = random_scene(3).objects[0].model_copy(update={"id": "stranger"})
    res2 = execute(planned, _with(planned.scene, [*planned.scene.objects, extra]), EXACT)
    assert res2.missed == ["stranger"]


def test_actions_from_costs_are_not_executable(planned: ScenePlan) -> None:
    a = actions_from_costs(planned.costs, 0)
    assert not a.executable and a.q_grasp is not None
