"""Benchmark of the exact DP with a tray on seeded canteens (4 tables, 16 objects, one
drop-off), against the same problems without a tray, timed in the same process.

Run ``python benchmarks/rooms_dp.py`` (``--seeds``, ``--capacities``, ``--repeats``,
``--tables``, ``--objects``). For each seed the canteen of
``canteen_scene(seed, tables, objects)`` goes through ``compute_costs`` / ``to_problem``
once; then the DP is timed on

* the problem without a tray (no capacity, no drop-off): the baseline of the ratios;
* the drop-off with an unlimited tray;
* the drop-off with each capacity of ``--capacities`` (the scene's own tray is 4 slots).

Times are wall-clock medians of ``--repeats`` runs (no warm-up: every run allocates its
tables afresh). Every tray plan is checked to be optimal and to validate; the columns
are the median, the ratio to the baseline, the cost, the drop-off visits and the DP's
states / relaxed / pruned / dominated counts of the last run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Any

from _machine import machine
from tableclear.costs.problem import compute_costs, to_problem
from tableclear.planning import Plan, Problem, solve
from tableclear.planning.validate import validate_plan
from tableclear.scene.layouts import canteen_scene


def variant(p: Problem, capacity: int | None, dropoffs: bool) -> Problem:
    """``p`` with another capacity, with or without its drop-offs."""
    return Problem(
        p.num_objects,
        p.num_bases,
        p.start_nav,
        p.nav,
        p.actions,
        extra=p.extra,
        capacity=capacity,
        dropoffs=p.dropoffs if dropoffs else [],
        source=p.source,
    )


def timed(p: Problem, repeats: int) -> tuple[float, Plan]:
    """Median wall time of ``repeats`` exact solves, and the last plan."""
    times: list[float] = []
    plan: Plan | None = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        plan = solve(p, method="dp")
        times.append(time.perf_counter() - t0)
    assert plan is not None
    return statistics.median(times), plan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, nargs="+", default=[3, 4, 5])
    ap.add_argument("--capacities", type=int, nargs="+", default=[3, 4, 6])
    ap.add_argument("--tables", type=int, default=4)
    ap.add_argument("--objects", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {machine()}, load average {os.getloadavg()[0]:.2f} at start")
    print(
        f"canteens of {args.tables} tables x {args.objects} objects, one drop-off; exact DP, "
        f"median of {args.repeats} runs"
    )
    head = f"{'seed':>4s} {'K':>4s} {'variant':18s} {'time s':>8s} {'ratio':>6s} {'cost':>9s}"
    print(
        head + f" {'visits':>6s} {'states':>10s} {'relaxed':>10s} {'pruned':>9s} {'dominated':>10s}"
    )
    for seed in args.seeds:
        p = to_problem(compute_costs(canteen_scene(seed, args.tables, args.objects)))
        rows: list[tuple[str, Problem]] = [
            ("no tray (baseline)", variant(p, None, False)),
            ("unlimited", variant(p, None, True)),
        ]
        rows += [(f"capacity {c}", variant(p, c, True)) for c in args.capacities]
        base = 0.0
        for name, q in rows:
            t, plan = timed(q, args.repeats)
            if q.dropoffs or q.capacity is not None:
                assert plan.optimal, (seed, name)
                errors = validate_plan(q, plan)
                assert not errors, (seed, name, errors)
            base = base or t
            st: dict[str, Any] = plan.stats
            print(
                f"{seed:4d} {p.num_bases:4d} {name:18s} {t:8.3f} {t / base:6.2f} "
                f"{plan.cost:9.3f} {len(plan.dropoffs):6d} {st['states']:10d} "
                f"{st['expanded']:10d} {st['pruned']:9d} {st['dominated']:10d}"
            )
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
