"""Blockers: every solver against a plain-Python oracle, the validator, format and errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tableclear.errors import UserInputError
from tableclear.planning import Action, Plan, Problem, Step, solve, validate_plan
from tableclear.planning.blockers import left_reasons

from .conftest import random_problem


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


def blocked_problem(
    seed: int, n: int, k: int, density: float, max_actions: int = 3, integer: bool = True
) -> Problem:
    """A random problem whose actions get 0-2 random blockers each with probability
    ``density``; some actions are duplicated at their base with other blockers and cost."""
    base = random_problem(seed, n, k, max_actions=max_actions, integer=integer)
    rng = np.random.default_rng(seed ^ 0x5EED)
    acts: list[Action] = []
    for a in base.actions:
        for copy in range(1 + int(rng.random() < 0.25)):
            cost = a.cost if copy == 0 else float(rng.integers(0, 6))
            blockers: list[int] = []
            if n > 1 and rng.random() < density:
                for m in rng.choice(n, size=int(rng.integers(1, 3))).tolist():
                    if m != a.object and m not in blockers:
                        blockers.append(m)
            acts.append(Action(a.object, a.base, cost, blockers=tuple(blockers)))
    objects = [{"id": f"thing-{i}"} for i in range(n)] if seed % 2 else None
    return Problem(
        n,
        k,
        base.start_nav,
        base.nav,
        acts,
        end_nav=base.end_nav,
        extra={"objects": objects} if objects else None,
    )


def oracle(p: Problem) -> tuple[int, float]:
    """(most objects any plan clears, cheapest cost of clearing that many), by enumerating
    every order of objects and every action choice that respects the blockers."""
    start = [float(x) for x in p.start_nav]
    nav = [[float(x) for x in row] for row in p.nav]
    end = None if p.end_nav is None else [float(x) for x in p.end_nav]
    by_obj: list[list[Action]] = [[] for _ in range(p.num_objects)]
    for a in p.actions:
        by_obj[a.object].append(a)
    best = (0, 0.0 if end is None else math.inf)

    def go(done: frozenset[int], at: int | None, cost: float) -> None:
        nonlocal best
        moved = False
        for o in range(p.num_objects):
            if o in done:
                continue
            for a in by_obj[o]:
                if all(m in done for m in a.blockers):
                    moved = True
                    step = (start[a.base] if at is None else nav[at][a.base]) + a.cost
                    go(done | {o}, a.base, cost + step)
        if not moved:
            total = cost + (end[at] if end is not None and at is not None else 0.0)
            if at is None:
                total = 0.0
            if (len(done), -total) > (best[0], -best[1]):
                best = (len(done), total)

    go(frozenset(), None, 0.0)
    return best


blocked = st.builds(
    blocked_problem,
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 6),
    k=st.integers(1, 5),
    density=st.sampled_from([0.0, 0.3, 0.6, 0.9]),
    max_actions=st.integers(1, 2),
    integer=st.booleans(),
)


@settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(blocked)
def test_dp_and_brute_equal_the_python_oracle_and_every_plan_validates(p: Problem) -> None:
    count, cost = oracle(p)
    for method in ("dp", "brute", "heuristic", "local"):
        plan = solve(p, method)
        assert validate_plan(p, plan) == [], method
        assert len(plan.sequence) == count, method
        left = [x["object"] for x in plan.left]
        assert sorted(left + [s.object for s in plan.sequence]) == list(range(p.num_objects))
        if method in ("dp", "brute"):
            assert plan.optimal and close(plan.cost, cost), (method, plan.cost, cost)
        else:
            assert plan.cost >= cost - 1e-9 and plan.lower_bound <= cost + 1e-9


def test_the_random_instances_have_cycles_and_binding_blockers() -> None:
    # Guards the property test above against testing nothing: among these seeds some
    # instances leave objects and some pay for their blockers.
    left = binding = 0
    for seed in range(300):
        p = blocked_problem(seed, 1 + seed % 6, 1 + seed % 5, 0.6, max_actions=2)
        count, cost = oracle(p)
        free = Problem(
            p.num_objects,
            p.num_bases,
            p.start_nav,
            p.nav,
            [Action(a.object, a.base, a.cost) for a in p.actions],
            end_nav=p.end_nav,
        )
        left += count < p.num_objects
        binding += count == p.num_objects and cost > oracle(free)[1] + 1e-9
    assert left > 20 and binding > 20, (left, binding)


def two_cycle() -> Problem:
    # 0 and 1 block each other; 2 is free; 3 needs 0 (every grasp) ; 4 needs 0 or 1.
    acts = [
        Action(0, 0, 1.0, blockers=(1,)),
        Action(1, 1, 1.0, blockers=(0,)),
        Action(2, 0, 2.0),
        Action(3, 1, 1.0, blockers=(0, 2)),
        Action(3, 0, 1.0, blockers=(0,)),
        Action(4, 0, 1.0, blockers=(0,)),
        Action(4, 1, 1.0, blockers=(1, 2)),
    ]
    ids = ["cracker-box-1", "mustard-bottle-1", "bowl-0", "mug-1"]
    return Problem(
        5,
        2,
        [1.0, 2.0],
        [[0.0, 3.0], [4.0, 0.0]],
        acts,
        extra={"objects": [{"id": i} for i in ids]},
    )


def test_unclearable_objects_are_left_with_reasons() -> None:
    p = two_cycle()
    assert p.clearable() == [2]
    plan = solve(p, "dp")
    assert [(s.object, s.action) for s in plan.sequence] == [(2, 2)]
    assert plan.cost == 1.0 + 2.0 and plan.optimal
    reasons = {x["object"]: x["reason"] for x in plan.left}
    assert reasons[0].startswith("every grasp of cracker-box-1 hits mustard-bottle-1")
    assert reasons[3].startswith("every grasp of mug-1 hits cracker-box-1")
    # Object 4 has no id: the fallback name, and two different blockers.
    assert reasons[4].startswith(
        "every grasp of object 4 hits at least one of: cracker-box-1, mustard-bottle-1"
    )
    assert "cannot be cleared either" in reasons[4]
    assert validate_plan(p, plan) == []
    back = Plan.from_json(json.loads(json.dumps(plan.to_json())))
    assert back.left == plan.left


def test_left_is_written_only_when_non_empty() -> None:
    p = random_problem(3, 4, 3)
    data = solve(p, "dp").to_json()
    assert "left" not in data
    assert Plan.from_json(data).left == []


def test_validator_catches_a_step_before_its_blocker() -> None:
    p = two_cycle()
    # Object 3 through action 4 (blocked by object 0) right after object 2: 0 is not gone.
    steps = [Step(2, 0, 1.0, 2.0, 2), Step(3, 0, 0.0, 1.0, 4)]
    plan = Plan("hand", 4.0, False, 0.0, steps)
    errors = validate_plan(p, plan)
    assert (
        "step 1: action 4 grasps object 3 (mug-1) before its blocker object 0 "
        "(cracker-box-1) is gone"
    ) in errors


def test_validator_rejects_left_objects_that_could_be_cleared() -> None:
    p = two_cycle()
    good = solve(p, "dp")
    assert validate_plan(p, good) == []
    # Claiming that the free object 2 cannot be cleared.
    bad = Plan("hand", 0.0, False, 0.0, [], left=[*good.left, {"object": 2, "reason": "x"}])
    errors = validate_plan(p, bad)
    assert any(
        "object 2 (bowl-0) is listed as left but could have been cleared" in e for e in errors
    )
    # Leaving an unclearable object unlisted.
    unlisted = Plan(good.method, good.cost, False, 0.0, good.sequence, left=good.left[1:])
    assert "object 0 is never grasped" in validate_plan(p, unlisted)


def test_every_method_reports_the_same_left_objects() -> None:
    p = two_cycle()
    expect = left_reasons(p, [2])
    assert [x["object"] for x in expect] == [0, 1, 3, 4]
    for method in ("dp", "heuristic", "local", "brute"):
        assert solve(p, method).left == expect, method


@pytest.mark.parametrize(
    ("blockers", "message"),
    [
        ([7], "actions[0].blockers[0] = 7 (object 0) is out of range 0..4 (num_objects = 5)"),
        ([0], "actions[0].blockers[0] = 0 (object 0): an object cannot block its own grasp"),
        ([1, 1], "actions[0].blockers[1] = 1 (object 0) is listed twice"),
        (["1"], "actions[0].blockers[0] = '1' (object 0) is not an integer"),
        ([True], "actions[0].blockers[0] = True (object 0) is not an integer"),
        (3, "actions[0].blockers = 3 (object 0) must be a list of object indices 0..4"),
    ],
)
def test_bad_blockers_are_named(blockers: object, message: str) -> None:
    data = two_cycle().to_json()
    data["actions"][0]["blockers"] = blockers
    with pytest.raises(UserInputError, match="blockers") as exc:
        Problem.from_json(data, source="p.json")
    assert any(message in m for m in exc.value.args), exc.value.args


def test_format_round_trip_keeps_blockers_and_extras(tmp_path: Path) -> None:
    p = two_cycle()
    data = p.to_json()
    data["actions"][0]["q"] = [0.1] * 6
    data["actions"][2]["q_lift"] = [0.2] * 6
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    q = Problem.load(path)
    assert [a.blockers for a in q.actions] == [a.blockers for a in p.actions]
    assert q.actions[0].extra == {"q": [0.1] * 6}
    out = q.to_json()
    assert out["actions"][0] == {
        "object": 0,
        "base": 0,
        "cost": 1.0,
        "blockers": [1],
        "q": [0.1] * 6,
    }
    # No blockers: the field is not written, as in files from before blockers existed.
    assert "blockers" not in out["actions"][2]
    old = random_problem(5, 3, 3)
    assert all(set(a) == {"object", "base", "cost"} for a in old.to_json()["actions"])
