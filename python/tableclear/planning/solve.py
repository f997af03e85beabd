"""``solve(problem, method=...)``: run a sequencer from the Rust core and build a Plan.

``method="auto"`` (the default) picks the solver; see :func:`auto_choice` and the section
"Choosing a method" of ``docs/solver.md``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from tableclear.errors import UserInputError
from tableclear.planning.blockers import clearable_subproblem, left_reasons
from tableclear.planning.plan import DropoffVisit, Plan, Step
from tableclear.planning.problem import Problem

Method = Literal["auto", "dp", "meta", "heuristic", "local", "brute"]
METHODS: tuple[str, ...] = ("auto", "dp", "meta", "heuristic", "local", "brute")
DEFAULT_METHOD = "auto"
DEFAULT_MEMORY_BUDGET = 8 << 30

Progress = Callable[[float, float, float], None]
"""``progress(elapsed_s, best_cost, lower_bound)``, called by the metaheuristic."""

# -- method="auto"; docs/solver.md, "Choosing a method" ------------------------------------
# The DP's speed, in bytes of its memory estimate per second: 140-205 MiB/s measured on the
# 2-core development machine (table_problem, 12-21 objects, 60-200 bases); taken low, so
# that "expected to finish" errs towards giving the time to the metaheuristic.
AUTO_DP_BYTES_PER_S = 100 << 20
# Plus its passes over the K x K navigation matrix (the bounds, the local search, the
# relaxations), which the memory estimate does not count: it shares the problem's matrix.
# `benchmarks/fine_grid.py` measured the DP alone at 0.15-0.95 s for matrices of
# 0.41-1.6 GB (K = 7,169-14,144, 5 objects): 0.88-2.6 GB/s. Taken at about the slowest,
# not below: a DP expected too slow loses the time limit to the metaheuristic, while one
# that overruns still returns its incumbent with a proven bound.
AUTO_DP_NAV_BYTES_PER_S = 1 << 30
# Without a time limit, or when the DP is expected to take at most this fraction of it, the
# DP runs alone: a metaheuristic cutoff hardly speeds it up (its bounds, not its incumbent,
# limit the pruning), so a metaheuristic run first would only add time.
AUTO_DP_ALONE_FRACTION = 0.25
# Otherwise the metaheuristic first runs for min(AUTO_SLICE_S, AUTO_SLICE_FRACTION * limit):
# its plan is the DP's cutoff, and what is returned should the DP not finish.
AUTO_SLICE_S = 1.0
AUTO_SLICE_FRACTION = 0.2


@dataclass(frozen=True)
class AutoChoice:
    """What ``method="auto"`` runs on a problem, and why.

    Parameters
    ----------
    method
        ``"dp"`` (the exact DP, after a short metaheuristic run when ``slice_s`` is set)
        or ``"meta"`` (the metaheuristic alone).
    reason
        One sentence for people.
    dp_bytes
        The DP's memory estimate (None above its object limit).
    dp_expected_s
        Expected DP time from ``dp_bytes`` (None above its object limit).
    slice_s
        Seconds of the metaheuristic run that gives the DP its cutoff (None: no such run).
    """

    method: str
    reason: str
    dp_bytes: int | None = None
    dp_expected_s: float | None = None
    slice_s: float | None = None


def _size(nbytes: float) -> str:
    if nbytes >= 1 << 30:
        return f"{nbytes / (1 << 30):.2f} GiB"
    if nbytes >= 1 << 20:
        return f"{nbytes / (1 << 20):.1f} MiB"
    return f"{nbytes / (1 << 10):.1f} KiB"


def _seconds(s: float) -> str:
    return f"{s:.2g} s" if s >= 0.01 else "under 0.01 s"


def dp_expected_seconds(native: Any, nbytes: int) -> float:
    """The exact DP's expected time on the 2-core development machine: its tables
    (``nbytes``, its memory estimate) and its reads of the navigation matrix."""
    bases = int(native.num_bases)
    return nbytes / AUTO_DP_BYTES_PER_S + 8.0 * bases * bases / AUTO_DP_NAV_BYTES_PER_S


def _auto_choice(
    native: Any, num_objects: int, time_limit: float | None, memory_budget: int
) -> AutoChoice:
    from tableclear import _core

    if num_objects > _core.DP_MAX_OBJECTS:
        return AutoChoice(
            "meta",
            f"{num_objects} objects, above the exact DP's limit of {_core.DP_MAX_OBJECTS}",
        )
    nbytes = int(_core.dp_memory_estimate(native))
    expected = dp_expected_seconds(native, nbytes)
    if nbytes > memory_budget:
        return AutoChoice(
            "meta",
            f"the exact DP would need {_size(nbytes)}, above the memory budget of "
            f"{_size(memory_budget)}",
            nbytes,
            expected,
        )
    fits = f"the exact DP fits in {_size(nbytes)}, expected to take {_seconds(expected)}"
    if time_limit is None or expected <= AUTO_DP_ALONE_FRACTION * time_limit:
        return AutoChoice("dp", fits, nbytes, expected)
    slice_s = min(AUTO_SLICE_S, AUTO_SLICE_FRACTION * time_limit)
    if expected > time_limit - slice_s:
        return AutoChoice(
            "meta",
            f"the exact DP is expected to take {_seconds(expected)}, more than the "
            f"{_seconds(max(0.0, time_limit - slice_s))} it would have of the time limit",
            nbytes,
            expected,
        )
    return AutoChoice(
        "dp",
        f"{fits}, after {_seconds(slice_s)} of the metaheuristic in case it does not finish",
        nbytes,
        expected,
        slice_s,
    )


def auto_choice(
    problem: Problem,
    time_limit: float | None = None,
    memory_budget: int = DEFAULT_MEMORY_BUDGET,
) -> AutoChoice:
    """What ``solve(problem, "auto", time_limit, memory_budget)`` runs, without running it.

    The exact DP when it fits the DP's object limit (``_core.DP_MAX_OBJECTS``) and the
    memory budget and is expected to finish within the time limit (its memory estimate
    at :data:`AUTO_DP_BYTES_PER_S`); the metaheuristic otherwise. Objects that blockers
    make impossible to clear do not count.
    """
    clearable = problem.clearable()
    if len(clearable) < problem.num_objects:
        problem = clearable_subproblem(problem, clearable).problem
    return _auto_choice(problem.native(), problem.num_objects, time_limit, memory_budget)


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
    method: str = DEFAULT_METHOD,
    time_limit: float | None = None,
    memory_budget: int = DEFAULT_MEMORY_BUDGET,
    cutoff: float | None = None,
    *,
    seed: int = 0,
    threads: int = 0,
    progress: Progress | None = None,
) -> Plan:
    """Choose one action per object and an order, minimising navigation plus grasp time.

    Parameters
    ----------
    problem
        The problem.
    method
        ``"auto"`` (default: the exact DP where it fits and is expected to finish, else
        the metaheuristic; see :func:`auto_choice`), ``"dp"`` (exact, proves optimality),
        ``"meta"`` (the metaheuristic, for problems beyond the DP), ``"heuristic"`` (the
        paper's greedy baseline), ``"local"`` (baseline plus local search) or
        ``"brute"`` (exhaustive, tiny instances only).
    time_limit
        Seconds for ``"auto"``, ``"dp"`` and ``"meta"``; when reached, the best plan so
        far is returned with ``optimal=False`` and a proven lower bound. Without it,
        ``"dp"`` runs to the end and ``"meta"`` until it stops improving.
    memory_budget
        Bytes the DP may allocate; it refuses larger instances before starting (and
        ``"auto"`` then chooses the metaheuristic).
    cutoff
        ``"dp"`` and ``"auto"``: the DP searches only for plans strictly cheaper than this.
    seed, threads
        ``"meta"`` and ``"auto"``: the metaheuristic's random seed (>= 0) and worker
        threads (0 = all cores).
    progress
        ``"meta"`` and ``"auto"``: called as ``progress(elapsed_s, best_cost,
        lower_bound)`` while the metaheuristic runs (at most about 10 times a second).

    Returns
    -------
    Plan
        The plan; ``optimal`` is true only when proven. ``method`` is the solver that
        produced it (``"auto"`` returns a ``"dp"`` or ``"meta"`` plan, with
        ``stats["auto"]`` = the route taken, ``stats["auto_reason"]`` why, and
        ``stats["auto_runs"]`` each solver's result). When blockers make some objects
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
    if time_limit == 0 and method in ("auto", "meta"):
        raise UserInputError(
            f"time limit 0 leaves method {method!r} no time: give more than 0 seconds "
            "(method 'dp' returns its incumbent at once)"
        )
    if memory_budget <= 0:
        raise UserInputError(f"memory budget {memory_budget!r} must be positive")
    for name, value in (("seed", seed), ("threads", threads)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise UserInputError(f"{name} {value!r} must be an integer >= 0")
    opts = _Options(time_limit, memory_budget, cutoff, seed, threads, progress)
    clearable = problem.clearable()
    if len(clearable) < problem.num_objects:
        return _solve_clearable(problem, clearable, method, opts)
    return _solve_all(problem, method, opts)


@dataclass(frozen=True)
class _Options:
    time_limit: float | None
    memory_budget: int
    cutoff: float | None
    seed: int
    threads: int
    progress: Progress | None


def _solve_clearable(problem: Problem, clearable: list[int], method: str, opts: _Options) -> Plan:
    """Plan the clearable objects only, in the original indices, and say why others stay."""
    sub = clearable_subproblem(problem, clearable)
    plan = _solve_all(sub.problem, method, opts)
    plan.sequence = [
        Step(sub.objects[s.object], s.base, s.nav, s.grasp, sub.actions[s.action])
        for s in plan.sequence
    ]
    plan.left = left_reasons(problem, clearable)
    return plan


def _run(
    native: Any,
    method: str,
    opts: _Options,
    time_limit: float | None = None,
    cutoff: float | None = None,
) -> dict[str, Any]:
    """One solver of the Rust core on ``native``; ``time_limit``/``cutoff`` override."""
    from tableclear import _core

    if method == "dp":
        return _core.solve_dp(
            native, time_limit=time_limit, memory_budget=opts.memory_budget, cutoff=cutoff
        )
    if method == "meta":
        return _core.solve_meta(
            native,
            time_limit=time_limit,
            seed=opts.seed,
            threads=opts.threads,
            progress=opts.progress,
        )
    if method == "heuristic":
        return _core.solve_heuristic(native)
    if method == "local":
        return _core.solve_local(native)
    return _core.solve_brute(native)


def _solve_all(problem: Problem, method: str, opts: _Options) -> Plan:
    native = problem.native()
    t0 = time.perf_counter()
    try:
        if method == "auto":
            return _solve_auto(problem, native, opts, t0)
        res = _run(native, method, opts, opts.time_limit, opts.cutoff)
    except ValueError as exc:
        raise UserInputError(f"{problem.source}: {exc}") from exc
    return _plan(problem, method, res, time.perf_counter() - t0)


def _summary(method: str, res: dict[str, Any], seconds: float, **extra: Any) -> dict[str, Any]:
    return {
        "method": method,
        "cost": float(res["cost"]),
        "lower_bound": float(res["lower_bound"]),
        "optimal": bool(res["optimal"]),
        "time_s": seconds,
        **extra,
    }


def _solve_auto(problem: Problem, native: Any, opts: _Options, t0: float) -> Plan:
    """``method="auto"``: see :func:`auto_choice` and ``docs/solver.md``."""
    choice = _auto_choice(native, problem.num_objects, opts.time_limit, opts.memory_budget)
    auto = {"auto": choice.method, "auto_reason": choice.reason}
    if choice.method == "meta" or choice.slice_s is None:
        res = _run(native, choice.method, opts, opts.time_limit, opts.cutoff)
        plan = _plan(problem, choice.method, res, time.perf_counter() - t0)
        plan.stats = {**plan.stats, **auto}
        return plan

    # A short metaheuristic run gives the DP an incumbent to cut off at.
    meta = _run(native, "meta", opts, choice.slice_s)
    t_meta = time.perf_counter() - t0
    cut = float(meta["cost"]) if opts.cutoff is None else min(opts.cutoff, float(meta["cost"]))
    left = None if opts.time_limit is None else max(0.0, opts.time_limit - t_meta)
    dp = _run(native, "dp", opts, left, cut)
    elapsed = time.perf_counter() - t0
    finished = not dp["stats"].get("timed_out", False)
    runs = [
        _summary("meta", meta, t_meta),
        _summary("dp", dp, elapsed - t_meta, cutoff=cut, timed_out=not finished),
    ]
    # The DP's plan wins only if strictly cheaper; on a tie the metaheuristic's stays.
    winner, res = ("dp", dp) if float(dp["cost"]) < float(meta["cost"]) else ("meta", meta)
    plan = _plan(problem, winner, res, elapsed)
    # Every plan cheaper than the cutoff survives the DP's pruning, and its bound covers
    # the rest; so its bound holds for min(optimum, cut) and cut >= the optimum unless the
    # caller's cutoff was lower. A finished DP proves min(optimum, cut) exactly.
    if finished:
        bound = plan.cost if plan.cost <= cut else float(dp["lower_bound"])
    else:
        bound = max(float(dp["lower_bound"]), float(meta["lower_bound"]))
    plan.lower_bound = min(plan.cost, bound)
    plan.optimal = plan.lower_bound >= plan.cost
    if progress := opts.progress:
        progress(elapsed, plan.cost, plan.lower_bound)
    plan.stats = {**plan.stats, **auto, "auto_runs": runs}
    return plan
