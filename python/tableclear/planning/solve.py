"""``solve(problem, method=...)``: run a sequencer from the Rust core and build a Plan."""

from __future__ import annotations

import math
import time
from typing import Any, Literal

from tableclear.errors import UserInputError
from tableclear.planning.blockers import clearable_subproblem, left_reasons
from tableclear.planning.plan import DropoffVisit, Plan, Step
from tableclear.planning.problem import Problem

Method = Literal["dp", "heuristic", "local", "brute"]
METHODS: tuple[str, ...] = ("dp", "heuristic", "local", "brute")
DEFAULT_MEMORY_BUDGET = 8 << 30


def _plan(problem: Problem, method: str, res: dict[str, Any], elapsed: float) -> Plan:
    steps: list[Step] = []
    visit_after = {int(after): int(d) for after, d in res.get("unloads", [])}
    visits: list[DropoffVisit] = []
    at: int | None = None
    for i, ai in enumerate(res["sequence"]):
        a = problem.actions[ai]
        if at is None:
            nav = float(problem.start_nav[a.base])
        elif i in visit_after:
            d = problem.dropoffs[visit_after[i]]
            visits.append(
                DropoffVisit(i, visit_after[i], float(d.to_nav[at]), float(d.unload_time))
            )
            nav = float(d.from_nav[a.base])
        else:
            nav = float(problem.nav[at, a.base])
        steps.append(Step(a.object, a.base, nav, a.cost, ai))
        at = a.base
    n = len(steps)
    if n in visit_after and at is not None:
        d = problem.dropoffs[visit_after[n]]
        visits.append(DropoffVisit(n, visit_after[n], float(d.to_nav[at]), float(d.unload_time)))
    end = None
    if problem.end_nav is not None and at is not None:
        end = float(problem.end_nav[at])
    return Plan(
        method=method,
        cost=float(res["cost"]),
        optimal=bool(res["optimal"]),
        lower_bound=float(res["lower_bound"]),
        sequence=steps,
        end_nav=end,
        solve_time_s=elapsed,
        stats=dict(res["stats"]),
        dropoffs=visits,
    )


def solve(
    problem: Problem,
    method: str = "dp",
    time_limit: float | None = None,
    memory_budget: int = DEFAULT_MEMORY_BUDGET,
    cutoff: float | None = None,
) -> Plan:
    """Choose one action per object and an order, minimising navigation plus grasp time.

    Parameters
    ----------
    problem
        The problem.
    method
        ``"dp"`` (exact, proves optimality), ``"heuristic"`` (the paper's greedy
        baseline), ``"local"`` (baseline plus local search) or ``"brute"`` (exhaustive,
        tiny instances only).
    time_limit
        Seconds for ``"dp"``; when reached, the incumbent is returned with
        ``optimal=False`` and a proven lower bound.
    memory_budget
        Bytes the DP may allocate; it refuses larger instances before starting.
    cutoff
        ``"dp"`` only: search only for plans strictly cheaper than this.

    Returns
    -------
    Plan
        The plan; ``optimal`` is true only when proven. When blockers make some objects
        impossible to clear (a cycle, or a chain ending in one), the plan clears the
        largest clearable set (its cost, bound and optimality are over that set) and
        lists the rest in ``plan.left`` with a reason each. With a tray, ``plan.dropoffs``
        holds the drop-off visits (placed optimally by ``"dp"``).

    Raises
    ------
    UserInputError
        Unknown method, bad limits, an instance beyond the solver's memory budget, or a
        capacity that the objects cannot fit without a drop-off ("infeasible").
    """
    if method not in METHODS:
        raise UserInputError(f"method {method!r} is unknown; choose one of {', '.join(METHODS)}")
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit >= 0):
        raise UserInputError(f"time limit {time_limit!r} must be a number of seconds >= 0")
    if memory_budget <= 0:
        raise UserInputError(f"memory budget {memory_budget!r} must be positive")
    clearable = problem.clearable()
    if len(clearable) < problem.num_objects:
        return _solve_clearable(problem, clearable, method, time_limit, memory_budget, cutoff)
    return _solve_all(problem, method, time_limit, memory_budget, cutoff)


def _solve_clearable(
    problem: Problem,
    clearable: list[int],
    method: str,
    time_limit: float | None,
    memory_budget: int,
    cutoff: float | None,
) -> Plan:
    """Plan the clearable objects only, in the original indices, and say why others stay."""
    sub = clearable_subproblem(problem, clearable)
    plan = _solve_all(sub.problem, method, time_limit, memory_budget, cutoff)
    plan.sequence = [
        Step(sub.objects[s.object], s.base, s.nav, s.grasp, sub.actions[s.action])
        for s in plan.sequence
    ]
    plan.left = left_reasons(problem, clearable)
    return plan


def _solve_all(
    problem: Problem,
    method: str,
    time_limit: float | None,
    memory_budget: int,
    cutoff: float | None,
) -> Plan:
    from tableclear import _core

    native = problem.native()
    t0 = time.perf_counter()
    try:
        if method == "dp":
            res = _core.solve_dp(
                native, time_limit=time_limit, memory_budget=memory_budget, cutoff=cutoff
            )
        elif method == "heuristic":
            res = _core.solve_heuristic(native)
        elif method == "local":
            res = _core.solve_local(native)
        else:
            res = _core.solve_brute(native)
    except ValueError as exc:
        raise UserInputError(f"{problem.source}: {exc}") from exc
    return _plan(problem, method, res, time.perf_counter() - t0)
