"""``method="auto"`` (the default) and ``method="meta"``: the choice, honest proofs, valid plans."""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from typing import Any

import pytest

from tableclear import _core
from tableclear.errors import UserInputError
from tableclear.planning import Action, Problem, auto_choice, check_plan, solve
from tableclear.planning.synthetic import table_problem

from .conftest import random_problem
from .test_capacity import tray_problem

# The module, not the function that `tableclear.planning.solve` names.
solve_module = importlib.import_module("tableclear.planning.solve")

Meta = Callable[..., dict[str, Any]]


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


def fake_meta(inner: Callable[[Any], dict[str, Any]], calls: list[dict[str, Any]]) -> Meta:
    """A stand-in for ``_core.solve_meta`` that returns ``inner``'s plan as unproven, so
    that a test can decide whether the metaheuristic's plan is optimal or poor."""

    def meta(
        problem: Any,
        time_limit: float | None = None,
        seed: int = 0,
        threads: int = 0,
        generations: int | None = None,
        progress: Callable[[float, float, float], None] | None = None,
        cyclic: bool = False,
    ) -> dict[str, Any]:
        calls.append({"time_limit": time_limit, "seed": seed, "generations": generations})
        res = dict(inner(problem))
        res["optimal"] = False
        res["lower_bound"] = _core.solve_heuristic(problem)["lower_bound"]
        res["stats"] = {"generations": 0, "seed": seed, "threads": threads, "best_found_s": 0.0}
        if progress is not None:
            progress(0.0, res["cost"], res["lower_bound"])
        return res

    return meta


@pytest.fixture
def slice_first(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make auto run the metaheuristic slice before the DP on small problems too (under a
    time limit)."""
    monkeypatch.setattr(solve_module, "AUTO_DP_ALONE_FRACTION", -1.0)


SMALL = [random_problem(seed, n, k) for seed, (n, k) in enumerate([(1, 1), (3, 4), (5, 6), (6, 3)])]
TABLES = [table_problem(seed, 9, 40) for seed in range(3)]


@pytest.mark.parametrize("p", SMALL, ids=lambda p: f"random-{p.num_objects}x{p.num_bases}")
def test_auto_is_the_default_and_optimal_on_small_problems(p: Problem) -> None:
    brute = solve(p, "brute")
    plan = solve(p)
    check_plan(p, plan)
    assert plan.optimal and close(plan.cost, brute.cost) and plan.lower_bound == plan.cost
    assert plan.method == "dp" and plan.stats["auto"] == "dp"
    assert "fits" in plan.stats["auto_reason"]


@pytest.mark.usefixtures("slice_first")
@pytest.mark.parametrize("p", SMALL + TABLES, ids=lambda p: f"{p.num_objects}x{p.num_bases}")
def test_meta_slice_then_dp_is_optimal(p: Problem) -> None:
    exact = solve(p, "dp")
    plan = solve(p, "auto", time_limit=60.0, seed=3)
    check_plan(p, plan)
    assert plan.optimal and close(plan.cost, exact.cost) and plan.lower_bound == plan.cost
    assert plan.method in ("dp", "meta") and plan.stats["auto"] == "dp"
    meta, dp = plan.stats["auto_runs"]
    assert (meta["method"], dp["method"]) == ("meta", "dp")
    assert dp["cutoff"] == meta["cost"] and not dp["timed_out"]
    # The meta's plan is kept unless the DP found a strictly cheaper one.
    assert plan.method == ("dp" if dp["cost"] < meta["cost"] else "meta")


@pytest.mark.usefixtures("slice_first")
@pytest.mark.parametrize("seed", range(6))
def test_meta_slice_then_dp_with_a_tray_and_blockers(seed: int) -> None:
    p = tray_problem(seed, 5, 4, [2, 3, None][seed % 3], 1 + seed % 2, blockers=0.3)
    exact = solve(p, "dp")
    plan = solve(p, time_limit=60.0)
    check_plan(p, plan)
    assert plan.optimal == exact.optimal and close(plan.cost, exact.cost)
    assert plan.left == exact.left and plan.stats["auto"] == "dp"
    assert plan.dropoffs and plan.dropoffs[-1].after == len(plan.sequence)


@pytest.mark.usefixtures("slice_first")
def test_dp_proves_an_optimal_meta_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    p = table_problem(4, 10, 60)
    calls: list[dict[str, Any]] = []
    optimum = fake_meta(lambda native: _core.solve_dp(native), calls)
    monkeypatch.setattr(_core, "solve_meta", optimum, raising=False)
    seen: list[tuple[float, float, float]] = []
    plan = solve(p, time_limit=60.0, progress=lambda *a: seen.append(a))
    exact = solve(p, "dp")
    assert plan.method == "meta" and plan.optimal and plan.cost == exact.cost
    assert [s.action for s in plan.sequence] == [s.action for s in exact.sequence]
    # The DP searched below the meta's cost and found nothing, which is the proof.
    dp = plan.stats["auto_runs"][1]
    assert dp["cost"] >= plan.cost and not dp["timed_out"]
    assert calls[0]["time_limit"] == solve_module.AUTO_SLICE_S
    # The last progress report is the proven result.
    assert seen[-1][1:] == (plan.cost, plan.cost)
    check_plan(p, plan)


@pytest.mark.usefixtures("slice_first")
def test_dp_replaces_a_poor_meta_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    p = table_problem(5, 10, 60)
    poor = fake_meta(_core.solve_heuristic, [])
    monkeypatch.setattr(_core, "solve_meta", poor, raising=False)
    heuristic, exact = solve(p, "heuristic"), solve(p, "dp")
    assert exact.cost < heuristic.cost
    plan = solve(p, time_limit=60.0)
    assert plan.method == "dp" and plan.optimal and close(plan.cost, exact.cost)
    assert plan.stats["auto_runs"][0]["cost"] == heuristic.cost
    check_plan(p, plan)


@pytest.mark.usefixtures("slice_first")
def test_timed_out_dp_gives_an_honest_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    # The DP is expected to be instant, so auto runs it, but it gets no time.
    monkeypatch.setattr(solve_module, "AUTO_DP_BYTES_PER_S", 1 << 60)
    monkeypatch.setattr(solve_module, "AUTO_DP_NAV_BYTES_PER_S", 1 << 60)
    p = table_problem(4, 13, 200)
    exact = solve(p, "dp")
    plan = solve(p, time_limit=1e-4)
    check_plan(p, plan)
    assert plan.stats["auto"] == "dp"
    assert plan.lower_bound <= exact.cost + 1e-9 <= plan.cost + 2e-9
    if plan.stats["auto_runs"][1]["timed_out"]:
        assert plan.optimal == (plan.lower_bound >= plan.cost)
    else:
        assert plan.optimal


def test_auto_chooses_meta_beyond_the_dps_object_limit() -> None:
    p = table_problem(0, 35, 120)
    choice = auto_choice(p)
    assert choice.method == "meta" and "35 objects" in choice.reason
    assert str(_core.DP_MAX_OBJECTS) in choice.reason
    plan = solve(p, time_limit=2.0, seed=1)
    check_plan(p, plan)
    assert plan.method == "meta" and plan.stats["auto"] == "meta"
    assert "auto_runs" not in plan.stats
    assert plan.lower_bound <= plan.cost + 1e-9
    assert plan.optimal == (plan.lower_bound >= plan.cost)


def test_auto_chooses_meta_over_the_memory_budget() -> None:
    p = table_problem(5, 14, 100)
    need = _core.dp_memory_estimate(p.native())
    assert auto_choice(p, memory_budget=need).method == "dp"
    choice = auto_choice(p, memory_budget=need - 1)
    assert choice.method == "meta" and "memory budget" in choice.reason
    plan = solve(p, memory_budget=need - 1)
    check_plan(p, plan)
    assert plan.method == "meta"


def test_auto_chooses_meta_when_the_dp_would_not_finish_in_time() -> None:
    p = table_problem(1, 20, 150)  # about 1.1 GiB of DP tables
    native = p.native()
    expected = solve_module.dp_expected_seconds(native, _core.dp_memory_estimate(native))
    assert expected > 2 * solve_module.AUTO_SLICE_S
    choice = auto_choice(p, time_limit=expected / 2)
    assert choice.method == "meta" and "expected to take" in choice.reason
    # Enough time, but not four times enough: the metaheuristic first, then the DP.
    tight = auto_choice(p, time_limit=2 * expected)
    assert tight.method == "dp" and tight.slice_s == solve_module.AUTO_SLICE_S
    assert "in case it does not finish" in tight.reason
    # Plenty of time, or no limit: the DP alone.
    for limit in (4 * expected, None):
        alone = auto_choice(p, time_limit=limit)
        assert alone.method == "dp" and alone.slice_s is None
        assert alone.dp_expected_s == expected and alone.dp_bytes is not None


@pytest.mark.usefixtures("slice_first")
def test_auto_plans_only_the_clearable_objects() -> None:
    p = table_problem(2, 8, 40)
    acts = [
        Action(a.object, a.base, a.cost, blockers=(1 - a.object,)) if a.object < 2 else a
        for a in p.actions
    ]
    q = Problem(p.num_objects, p.num_bases, p.start_nav, p.nav, acts, end_nav=p.end_nav)
    dp, plan = solve(q, "dp"), solve(q)
    assert plan.left == dp.left and [x["object"] for x in plan.left] == [0, 1]
    assert plan.optimal and close(plan.cost, dp.cost)
    check_plan(q, plan)


def test_meta_method_passes_its_options() -> None:
    p = table_problem(3, 12, 60)
    seen: list[tuple[float, float, float]] = []
    plan = solve(p, "meta", seed=7, threads=1, progress=lambda *a: seen.append(a))
    check_plan(p, plan)
    assert plan.method == "meta" and plan.stats["seed"] == 7 and plan.stats["threads"] == 1
    assert plan.lower_bound <= solve(p, "dp").cost + 1e-9 <= plan.cost + 2e-9
    assert seen and all(lb <= best + 1e-9 for _, best, lb in seen)
    # Without a time limit, a seed and a thread count fix the search.
    again = solve(p, "meta", seed=7, threads=1)
    assert [s.action for s in again.sequence] == [s.action for s in plan.sequence]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"seed": -1}, "seed -1 must be an integer >= 0"),
        ({"threads": -2}, "threads -2 must be an integer >= 0"),
        ({"seed": 1.5}, "seed 1.5"),
        ({"method": "fast"}, "method 'fast' is unknown; choose one of auto, dp, meta"),
        ({"time_limit": math.nan}, "time limit"),
        ({"time_limit": 0.0}, "time limit 0 leaves method 'auto' no time"),
        ({"time_limit": 0.0, "method": "meta"}, "time limit 0 leaves method 'meta' no time"),
    ],
)
def test_bad_options_are_user_errors(options: dict[str, Any], message: str) -> None:
    with pytest.raises(UserInputError, match=message):
        solve(random_problem(1, 3, 3), **options)


def test_a_fine_grids_matrix_counts_towards_the_expected_time() -> None:
    # Three objects over 3,000 bases: tiny tables, but a 72 MB matrix that the DP reads
    # several times (bounds, local search, relaxations).
    p = table_problem(2, 3, 3000)
    native = p.native()
    tables = _core.dp_memory_estimate(native) / solve_module.AUTO_DP_BYTES_PER_S
    choice = auto_choice(p, time_limit=0.1)
    assert choice.dp_expected_s is not None and tables < 0.01 < choice.dp_expected_s
    # Not a quarter of the limit: the metaheuristic's slice first, then the DP.
    assert choice.method == "dp" and choice.slice_s is not None
