"""Tray capacity and drop-offs: every solver against a plain-Python oracle, the validator,
the formats and their errors."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tableclear.errors import UserInputError
from tableclear.planning import (
    METHODS,
    Action,
    DropoffVisit,
    Plan,
    Problem,
    Step,
    recompute_cost,
    solve,
    validate_plan,
)

from .conftest import random_problem


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


# -- the oracle ------------------------------------------------------------------------


def oracle(p: Problem) -> float:
    """The optimum by depth-first enumeration of every order, every action per object and
    every placement of drop-off visits (none or any drop-off in each gap; with drop-offs a
    final visit to any of them), over the objects some plan can clear; skips actions
    taken before their blockers and tray loads above the capacity. Prunes a branch only
    when its cost so far (all terms are non-negative) already reaches the best found.
    Written from the format's definition, sharing nothing with the solvers."""
    start = [float(x) for x in p.start_nav]
    nav = [[float(x) for x in row] for row in p.nav]
    drops = [
        ([float(x) for x in d.to_nav], float(d.unload_time), [float(x) for x in d.from_nav])
        for d in p.dropoffs
    ]
    cap = p.capacity if p.capacity is not None else math.inf
    # The clearable objects, by a fixed point of our own.
    can: set[int] = set()
    grew = True
    while grew:
        grew = False
        for a in p.actions:
            if a.object not in can and all(m in can for m in a.blockers):
                can.add(a.object)
                grew = True
    target = len(can)
    best = math.inf

    def close_out(cost: float, at: int) -> float:
        if drops:
            return min(cost + to[at] + unload for to, unload, _ in drops)
        end = 0.0 if p.end_nav is None else float(p.end_nav[at])
        return cost + end

    def go(done: frozenset[int], at: int | None, load: float, cost: float) -> None:
        nonlocal best
        if cost >= best:
            return
        if len(done) == target:
            best = min(best, close_out(cost, at) if at is not None else cost)
            return
        for a in p.actions:
            if a.object in done or a.object not in can:
                continue
            if any(m not in done for m in a.blockers):
                continue
            if at is None:
                legs = [(start[a.base], False)]
            else:
                legs = [(nav[at][a.base], False)]
                legs += [(to[at] + unload + back[a.base], True) for to, unload, back in drops]
            for leg, unloads in legs:
                new_load = (0 if unloads else load) + a.load
                if new_load > cap:
                    continue
                go(done | {a.object}, a.base, new_load, cost + leg + a.cost)

    go(frozenset(), None, 0, 0.0)
    return best


def tray_problem(
    seed: int,
    n: int,
    k: int,
    capacity: int | None,
    num_dropoffs: int,
    max_load: int = 2,
    blockers: float = 0.0,
    max_actions: int = 2,
) -> Problem:
    """A random problem with a tray: loads 1..max_load (at most the capacity), optional
    random blockers with probability ``blockers`` per action, drop-offs at random times."""
    base = random_problem(seed, n, k, max_actions=max_actions, with_end=num_dropoffs == 0)
    rng = np.random.default_rng(seed ^ 0x7A7)
    top = min(max_load, capacity or max_load)
    acts = []
    for a in base.actions:
        bl: list[int] = []
        if n > 1 and rng.random() < blockers:
            for m in rng.choice(n, size=int(rng.integers(1, 3))).tolist():
                if m != a.object and m not in bl:
                    bl.append(int(m))
        acts.append(replace(a, load=int(rng.integers(1, top + 1)), blockers=tuple(bl)))
    dropoffs = [
        {
            "start_nav": float(rng.integers(0, 6)),
            "to_nav": rng.integers(0, 8, k).astype(float) + 0.5,
            "from_nav": rng.integers(0, 8, k).astype(float) + 0.5,
            "unload_time": float(rng.integers(0, 3)),
            "id": f"bin{d}",
        }
        for d in range(num_dropoffs)
    ]
    return Problem(
        n,
        k,
        base.start_nav,
        base.nav,
        acts,
        end_nav=base.end_nav,
        capacity=capacity,
        dropoffs=dropoffs,
    )


def check_against_oracle(p: Problem) -> None:
    plan = solve(p, method="dp")
    assert plan.optimal
    want = oracle(p)
    assert close(plan.cost, want), (plan.cost, want, p.to_json())
    assert validate_plan(p, plan) == []


# -- the DP against the oracle ---------------------------------------------------------

instance = st.tuples(
    st.integers(0, 2**31 - 1),
    st.integers(1, 6),
    st.integers(1, 3),
    st.sampled_from([1, 2, 3, None]),
    st.integers(1, 2),
)


@settings(max_examples=1500, deadline=None, derandomize=True)
@given(instance)
def test_dp_equals_oracle_with_capacity_and_dropoffs(x: tuple[int, int, int, Any, int]) -> None:
    seed, n, k, cap, d = x
    check_against_oracle(tray_problem(seed, n, k, cap, d))


@settings(max_examples=800, deadline=None, derandomize=True)
@given(instance, st.sampled_from([0.3, 0.6]))
def test_dp_equals_oracle_with_blockers_too(
    x: tuple[int, int, int, Any, int], density: float
) -> None:
    seed, n, k, cap, d = x
    check_against_oracle(tray_problem(seed, n, k, cap, d, blockers=density))


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.sampled_from([1, 2, 3]), st.integers(0, 1))
def test_dp_equals_oracle_on_six_objects(seed: int, cap: int, blocked: int) -> None:
    # One action per object and one drop-off keep the enumeration small.
    p = tray_problem(seed, 6, 3, cap, 1, max_actions=1, blockers=0.3 * blocked)
    check_against_oracle(p)


# -- every method, the validator -------------------------------------------------------


@pytest.mark.parametrize("seed", range(40))
def test_every_method_gives_a_valid_plan(seed: int) -> None:
    p = tray_problem(seed, 1 + seed % 5, 1 + seed % 4, [1, 2, 3, None][seed % 4], 1 + seed % 2)
    exact = solve(p, method="dp").cost
    for method in METHODS:
        plan = solve(p, method=method)
        assert validate_plan(p, plan) == [], method
        assert plan.cost >= exact - 1e-9
        assert plan.lower_bound <= exact + 1e-9
        assert plan.dropoffs and plan.dropoffs[-1].after == p.num_objects
        visits = [(v.after, v.dropoff) for v in plan.dropoffs]
        assert close(recompute_cost(p, [s.action for s in plan.sequence], visits), plan.cost)
        # The binding agrees on the cost of the explicit visits.
        seq = [s.action for s in plan.sequence]
        assert close(p.native().evaluate_with(seq, visits), plan.cost)


def test_a_drop_off_passed_anyway_is_worth_a_stop() -> None:
    # Two bases far apart; a bin half-way costs nothing extra to pass by. Capacity 2 with
    # two objects: no need to unload mid-plan, yet stopping there is free, and the final
    # visit is required.
    p = Problem(
        2,
        2,
        [0.0, 10.0],
        [[0.0, 10.0], [10.0, 0.0]],
        [Action(0, 0, 1.0), Action(1, 1, 1.0)],
        capacity=2,
        dropoffs=[{"start_nav": 5, "to_nav": [5, 5], "from_nav": [5, 5], "unload_time": 0}],
    )
    plan = solve(p, method="dp")
    assert plan.cost == 0 + 1 + 10 + 1 + 5
    assert [(v.after, v.dropoff) for v in plan.dropoffs] in ([(2, 0)], [(1, 0), (2, 0)])
    assert validate_plan(p, plan) == []


def test_validator_catches_tray_defects() -> None:
    p = tray_problem(3, 4, 2, 2, 2)
    plan = solve(p, method="dp")
    assert validate_plan(p, plan) == []
    seq = plan.sequence

    def errs(**kw: Any) -> str:
        return " | ".join(validate_plan(p, replace(plan, **kw)))

    assert "no final drop-off" in errs(dropoffs=plan.dropoffs[:-1])
    assert "does not exist" in errs(
        dropoffs=[*plan.dropoffs[:-1], replace(plan.dropoffs[-1], dropoff=7)]
    )
    assert "empty tray" in errs(dropoffs=[DropoffVisit(0, 0, 1.0, 1.0), *plan.dropoffs])
    dup = plan.dropoffs[-1]
    assert "no grasp in between" in errs(dropoffs=[*plan.dropoffs, dup])
    # No visit at all: the tray overflows (4 objects, capacity 2).
    e = errs(dropoffs=[])
    assert "above the capacity 2" in e and "no final drop-off" in e
    wrong = replace(plan.dropoffs[-1], nav=plan.dropoffs[-1].nav + 1)
    assert "final drop-off visit: nav" in errs(dropoffs=[*plan.dropoffs[:-1], wrong])
    assert "cost" in errs(cost=plan.cost + 1)
    assert seq  # the grasps are untouched by the visits


def test_capacity_without_dropoffs_fits_or_is_infeasible() -> None:
    base = random_problem(5, 4, 3)
    acts = [replace(a, load=2) for a in base.actions]
    fits = Problem(4, 3, base.start_nav, base.nav, acts, base.end_nav, capacity=8)
    plain = Problem(4, 3, base.start_nav, base.nav, base.actions, base.end_nav)
    assert solve(fits).cost == solve(plain).cost
    tight = Problem(4, 3, base.start_nav, base.nav, acts, base.end_nav, capacity=7)
    for method in METHODS:
        with pytest.raises(UserInputError) as e:
            solve(tight, method=method)
        msg = str(e.value)
        assert "infeasible" in msg and "capacity is 7" in msg and "8" in msg, msg
        assert "no drop-off" in msg


def test_old_files_give_identical_plans(tmp_path: Path) -> None:
    for seed in range(20):
        p = random_problem(seed, 1 + seed % 6, 1 + seed % 5)
        doc = p.to_json()
        assert "capacity" not in doc and "dropoffs" not in doc
        assert all("load" not in a for a in doc["actions"])
        # The same problem with a tray that changes nothing plans the same.
        q = Problem.from_json({**doc, "capacity": 100})
        for method in ("dp", "heuristic", "local"):
            a, b = solve(p, method=method), solve(q, method=method)
            assert a.to_json()["sequence"] == b.to_json()["sequence"]
            assert a.cost == b.cost and b.dropoffs == []
        path = tmp_path / "plan.json"
        solve(p).save(path)
        again = Plan.load(path)
        assert again.dropoffs == [] and again.sequence == solve(p).sequence


# -- formats ---------------------------------------------------------------------------


def test_problem_and_plan_round_trip(tmp_path: Path) -> None:
    p = tray_problem(11, 5, 3, 2, 2)
    doc = p.to_json()
    assert doc["capacity"] == 2 and len(doc["dropoffs"]) == 2
    assert doc["dropoffs"][1]["id"] == "bin1"
    path = tmp_path / "problem.json"
    p.save(path)
    q = Problem.load(path)
    assert q.to_json() == doc
    plan = solve(q)
    out = plan.to_json()
    kinds = [s.get("kind", "grasp") for s in out["sequence"]]
    assert kinds.count("dropoff") == len(plan.dropoffs) and kinds[-1] == "dropoff"
    assert kinds[0] == "grasp"
    # The grasp after a visit starts from the drop-off.
    for i, s in enumerate(out["sequence"][:-1]):
        if s.get("kind") == "dropoff":
            nxt = out["sequence"][i + 1]
            d = q.dropoffs[s["dropoff"]]
            assert nxt["nav"] == float(d.from_nav[nxt["base"]])
    path = tmp_path / "plan.json"
    plan.save(path)
    back = Plan.load(path)
    assert back.sequence == plan.sequence and back.dropoffs == plan.dropoffs
    assert validate_plan(q, back) == []
    # "kind": "grasp" is accepted on reading.
    tagged = json.loads(json.dumps(out))
    for s in tagged["sequence"]:
        s.setdefault("kind", "grasp")
    assert Plan.from_json(tagged).sequence == plan.sequence
    steps = list(plan.steps())
    assert isinstance(steps[-1], DropoffVisit) and isinstance(steps[0], Step)


def good_doc() -> dict[str, Any]:
    return tray_problem(2, 3, 4, 2, 2).to_json()


@pytest.mark.parametrize(
    ("edit", "expect"),
    [
        (lambda d: d.update(capacity=0), "capacity = 0 must be an integer >= 1"),
        (lambda d: d.update(capacity=True), "capacity = True"),
        (lambda d: d.update(capacity=2.5), "capacity = 2.5"),
        (lambda d: d["actions"][1].update(load=1.5), "actions[1].load = 1.5"),
        (lambda d: d["actions"][0].update(load=False), "actions[0].load = False"),
        (lambda d: d["actions"][2].update(load=3), "actions[2].load = 3 (object"),
        (lambda d: d["dropoffs"][1]["to_nav"].__setitem__(3, -2), "dropoffs[1].to_nav[3] = -2"),
        (lambda d: d["dropoffs"][0]["from_nav"].pop(), "dropoffs[0].from_nav has 3 entries"),
        (lambda d: d["dropoffs"][0].update(unload_time=None), "dropoffs[0].unload_time = None"),
        (lambda d: d["dropoffs"][1].update(start_nav=True), "dropoffs[1].start_nav = True"),
        (lambda d: d["dropoffs"][1].pop("to_nav"), "dropoffs[1] lacks to_nav"),
        (lambda d: d.update(dropoffs={"a": 1}), "dropoffs must be a list"),
        (lambda d: d.update(end_nav=[1, 1, 1, 1]), "end_nav is given, but with drop-offs"),
    ],
)
def test_bad_tray_fields_name_source_field_and_value(edit: Any, expect: str) -> None:
    doc = good_doc()
    edit(doc)
    with pytest.raises(UserInputError) as e:
        Problem.from_json(doc, source="problem.json")
    assert f"problem.json: {expect}" in str(e.value), str(e.value)


def test_plan_reader_rejects_bad_visits() -> None:
    out = solve(tray_problem(4, 3, 2, 1, 1)).to_json()
    out["sequence"][1] = {"kind": "dropoff", "dropoff": "x", "nav": 1, "unload": 1}
    with pytest.raises(UserInputError, match=r"sequence\[1\] has missing or invalid dropoff"):
        Plan.from_json(out)
    out["sequence"][1] = {"kind": "teleport"}
    with pytest.raises(UserInputError, match="must be 'grasp' or 'dropoff'"):
        Plan.from_json(out)


def test_blockers_and_capacity_compose_with_unclearable_objects() -> None:
    # 0 and 1 block each other (unclearable); 2 and 3 fit two at a time.
    p = Problem(
        4,
        1,
        [1.0],
        [[0.0]],
        [
            Action(0, 0, 1.0, blockers=(1,)),
            Action(1, 0, 1.0, blockers=(0,)),
            Action(2, 0, 1.0, load=2),
            Action(3, 0, 1.0, blockers=(2,), load=2),
        ],
        capacity=2,
        dropoffs=[{"start_nav": 1, "to_nav": [3], "from_nav": [3], "unload_time": 1}],
    )
    plan = solve(p)
    assert [s.object for s in plan.sequence] == [2, 3]
    assert [(v.after, v.dropoff) for v in plan.dropoffs] == [(1, 0), (2, 0)]
    assert plan.cost == 1 + 1 + (3 + 1 + 3) + 1 + (3 + 1)
    assert {x["object"] for x in plan.left} == {0, 1}
    assert validate_plan(p, plan) == []
