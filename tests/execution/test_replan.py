"""Refined actions reuse the cost pipeline; the remaining problem plans from the current base."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tableclear.costs.problem import compute_costs
from tableclear.execution import (
    actions_from_costs,
    refine_actions,
    remaining_problem,
    sequence_cost,
)
from tableclear.execution.replan import ObjectActions
from tableclear.pipeline import ScenePlan
from tableclear.planning import solve
from tableclear.planning.problem import Problem


def brute_force(problem: Problem) -> float:
    """Least cost over every order, with a layered shortest path over the actions per order
    (only actions whose blockers come earlier in the order; orders with none are out).

    Independent of the Rust solvers: plain numpy, exhaustive over the orders.
    """
    by_obj: dict[int, list[tuple[int, float, set[int]]]] = {}
    for a in problem.actions:
        by_obj.setdefault(a.object, []).append((a.base, a.cost, set(a.blockers)))
    best = np.inf
    for order in itertools.permutations(range(problem.num_objects)):
        cost = np.zeros(1)
        prev: np.ndarray | None = None
        for i, o in enumerate(order):
            nxt = [(b, t) for b, t, need in by_obj[o] if need <= set(order[:i])]
            if not nxt:
                break
            bases = np.array([b for b, _ in nxt])
            times = np.array([t for _, t in nxt])
            nav = (
                problem.start_nav[bases][None] if prev is None else problem.nav[np.ix_(prev, bases)]
            )
            cost = (cost[:, None] + nav).min(axis=0) + times
            prev = bases
        else:
            best = min(best, float(cost.min()))
    return best


def test_refined_actions_at_the_planned_pose_are_the_cost_models(planned: ScenePlan) -> None:
    """Same actions, grasps, configurations and blockers (Pareto grasps per base included);
    candidates at base poses the cost model dropped (every pick there excluded or blocked
    by an unreachable object) are counted as dropped."""
    c = planned.costs
    assert any(c.action_blockers), "no blockers in the scene: the test would test nothing"
    for n, row in enumerate(c.object_rows):
        o = c.scene.objects[row]
        new = refine_actions(c, n, o.class_name, o.T_world_object)
        old = actions_from_costs(c, n)
        order = np.lexsort((old.time, old.base))
        np.testing.assert_array_equal(new.base, old.base[order])
        np.testing.assert_allclose(new.time, old.time[order], atol=1e-9)
        assert new.grasp == [old.grasp[i] for i in order]
        assert new.q_grasp is not None and old.q_grasp is not None
        np.testing.assert_allclose(new.q_grasp, old.q_grasp[order], atol=1e-9)
        assert list(new.blockers) == [old.blockers[i] for i in order]
        assert new.executable and not old.executable


def test_refined_actions_of_geometry_blind_costs_keep_the_fastest_grasp_per_base(
    planned: ScenePlan,
) -> None:
    c = compute_costs(planned.scene, robot=planned.costs.robot, object_collisions=False)
    for n, row in enumerate(c.object_rows):
        o = c.scene.objects[row]
        new = refine_actions(c, n, o.class_name, o.T_world_object)
        old = actions_from_costs(c, n)
        order = np.argsort(old.base)
        np.testing.assert_array_equal(new.base, old.base[order])
        np.testing.assert_allclose(new.time, old.time[order], atol=1e-9)
        assert new.dropped == 0 and not any(new.blockers) and not any(old.blockers)


def test_remaining_problem_from_the_start_is_the_original_problem(planned: ScenePlan) -> None:
    c = planned.costs
    acts = {n: actions_from_costs(c, n) for n in range(len(c.object_rows))}
    sub = remaining_problem(c, acts, None)
    plan = solve(sub.problem, method="dp")
    assert plan.cost == pytest.approx(planned.plan.cost, abs=1e-9)
    seq = sub.decode(plan)
    assert sequence_cost(c, acts, seq, None) == pytest.approx(plan.cost, abs=1e-9)


def test_remaining_problem_from_a_base_is_solved_optimally(planned: ScenePlan) -> None:
    c = planned.costs
    first = planned.plan.sequence[0]
    rest = {n: actions_from_costs(c, n) for n in range(len(c.object_rows)) if n != first.object}
    sub = remaining_problem(c, rest, first.base, gone={first.object})
    assert sub.problem.num_objects == len(c.object_rows) - 1
    np.testing.assert_allclose(sub.problem.start_nav, c.nav[first.base, sub.bases])
    plan = solve(sub.problem, method="dp")
    assert plan.optimal
    assert plan.cost == pytest.approx(brute_force(sub.problem), abs=1e-9)
    # The rest of the original plan is feasible for it, so the DP is no worse than it.
    tail = planned.plan.sequence[1:]
    slot = {int(a): i for n in rest for i, a in enumerate(np.flatnonzero(c.action_object == n))}
    tail_seq = [(s.object, slot[s.action]) for s in tail]
    tail_cost = sequence_cost(c, rest, tail_seq, first.base, gone={first.object})
    # Without the first object gone, an action it blocks cannot be taken.
    blocked_by_first = any(first.object in rest[n].blockers[i] for n, i in tail_seq)
    assert np.isinf(sequence_cost(c, rest, tail_seq, first.base)) == blocked_by_first
    assert tail_cost == pytest.approx(planned.plan.cost - first.nav - first.grasp, abs=1e-9)
    assert plan.cost <= tail_cost + 1e-9


def test_objects_without_actions_are_refused(planned: ScenePlan) -> None:
    c = planned.costs
    empty = ObjectActions(0, "x", np.zeros(0, dtype=np.int64), [], np.zeros(0))
    with pytest.raises(ValueError, match="no actions"):
        remaining_problem(c, {0: empty}, None)
