"""Benchmark of the exact DP with a tray (capacity, drop-offs) against the same instance
without one.

Run ``python benchmarks/capacity.py`` (``--objects``, ``--bases``, ``--repeats``). The
baseline is the instance without capacity and drop-offs, timed in the same process; each
variant adds two drop-offs (each 2 s from one base) and a capacity. Times are wall-clock
medians over ``--repeats`` runs after one warm-up; ratios are against the baseline.
"""

from __future__ import annotations

import argparse
from typing import Any

from _machine import machine, median_time
from tableclear import _core
from tableclear.planning import Problem, solve
from tableclear.planning.synthetic import table_problem


def with_tray(p: Problem, capacity: int | None, dropoff_bases: list[int]) -> Problem:
    dropoffs: list[dict[str, Any]] = [
        {
            "start_nav": float(p.start_nav[b]) + 2.0,
            "to_nav": p.nav[:, b] + 2.0,
            "from_nav": p.nav[b, :] + 2.0,
            "unload_time": 3.0,
        }
        for b in dropoff_bases
    ]
    return Problem(
        p.num_objects,
        p.num_bases,
        p.start_nav,
        p.nav,
        p.actions,
        capacity=capacity,
        dropoffs=dropoffs,
        source=p.source,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--objects", type=int, default=12)
    ap.add_argument("--bases", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    base = table_problem(2, args.objects, args.bases, with_end=False)
    drops = [0, args.bases // 2]
    variants = [
        ("no tray (baseline)", base),
        ("2 drop-offs, unlimited", with_tray(base, None, drops)),
        ("2 drop-offs, capacity 4", with_tray(base, 4, drops)),
        ("2 drop-offs, capacity 3", with_tray(base, 3, drops)),
        ("2 drop-offs, capacity 2", with_tray(base, 2, drops)),
    ]
    print(
        f"N = {args.objects}, K = {args.bases}, exact DP, median of {args.repeats} runs (1 warm-up)"
    )
    print(f"{'variant':28s} {'time s':>9s} {'ratio':>7s} {'cost':>9s} {'visits':>6s} {'MiB':>8s}")
    t0 = 0.0
    for name, p in variants:
        t = median_time(lambda p=p: solve(p, method="dp"), runs=args.repeats)
        plan = solve(p, method="dp")
        assert plan.optimal
        t0 = t0 or t
        mib = _core.dp_memory_estimate(p.native()) / 2**20
        print(
            f"{name:28s} {t:9.3f} {t / t0:7.2f} {plan.cost:9.2f} {len(plan.dropoffs):6d} {mib:8.1f}"
        )


if __name__ == "__main__":
    main()
