"""Benchmark of planning a room, from the scene file to a proven-optimal plan.

The rooms issue's speed targets, on seeded canteens (``tableclear scene random --layout
canteen``; λ = 0.25 m, φ = 45°, the robot's tray of 4 slots, one drop-off counter):

* ``3x5``: 3 tables with 5 objects each (15 objects), and ``3t5``: 3 tables, 5 objects in
  all (the target reads "3 tables × 5 objects": both readings are measured);
* ``4x16``: 16 objects over 4 tables.

"in-proc" is the same path in this process (``load_scene`` then ``plan_scene``, cold cache),
without the interpreter start and imports (about 1.4 s here).

Per canteen it times ``tableclear plan FILE`` in a fresh process (interpreter start, imports,
reading and checking the file, costs with a cold reachability cache, the exact DP, printing),
and, in this process, the DP alone on the room's problem and on the same problem without its
tray (unlimited capacity, no drop-off): the baseline the ratio is taken against. Figures are
medians of ``--runs`` runs. Usage: ``python benchmarks/rooms_plan.py [--runs N] [--seeds 3]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import machine, median_time
from tableclear.costs.problem import compute_costs, to_problem
from tableclear.pipeline import plan_scene
from tableclear.planning import Problem, solve
from tableclear.reachability.cache import NpzCache
from tableclear.scene import load_scene
from tableclear.scene.layouts import canteen_scene

CASES = {"3t5": (3, 5), "3x5": (3, 15), "4x16": (4, 16)}


def _plan_cli(path: Path, cache: Path) -> float:
    env = {**os.environ, "TABLECLEAR_CACHE_DIR": str(cache)}
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", "plan", str(path)],
        capture_output=True,
        text=True,
        env=env,
    )
    wall = time.perf_counter() - t0
    if out.returncode != 0 or "optimal (proven)" not in " ".join(out.stdout.split()):
        raise SystemExit(f"tableclear plan {path} did not prove optimality:\n{out.stdout}")
    return wall


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--seeds", type=int, default=3, help="Canteens per case (seeds 0..N-1).")
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(f"median of {args.runs} runs per canteen; ratio = DP with the tray / DP without it")
    header = f"{'case':5} {'seed':>4} {'N':>3} {'K':>4} {'plan (CLI)':>11} {'in-proc':>9} {'DP':>8} {'DP, no tray':>12} {'ratio':>6} {'visits':>6}"
    print(header)
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases:
            tables, objects = CASES[case]
            walls = []
            for seed in range(args.seeds):
                scene = canteen_scene(seed, tables, objects, tray_slots=4)
                path = Path(tmp) / f"{case}-{seed}.yaml"
                scene.save(path)
                cli = statistics.median(
                    _plan_cli(path, Path(tmp) / f"cache-{case}-{seed}-{r}")
                    for r in range(args.runs)
                )
                walls.append(cli)
                api = median_time(
                    lambda path=path: plan_scene(
                        load_scene(str(path)), cache=NpzCache(enabled=False)
                    ),
                    args.runs,
                    warmup=0,
                )
                p = to_problem(compute_costs(scene, cache=NpzCache(enabled=False)))
                bare = Problem(p.num_objects, p.num_bases, p.start_nav, p.nav, p.actions)
                plan = solve(p, "dp")
                assert plan.optimal
                dp = median_time(lambda p=p: solve(p, "dp"), args.runs, warmup=0)
                base = median_time(lambda b=bare: solve(b, "dp"), args.runs, warmup=0)
                print(
                    f"{case:5} {seed:>4} {p.num_objects:>3} {p.num_bases:>4} {cli:>10.2f}s {api:>8.2f}s "
                    f"{dp:>7.2f}s {base:>11.2f}s {dp / base:>6.1f} {len(plan.dropoffs):>6}"
                )
            print(
                f"{case}: scene file to proven-optimal plan, worst canteen {max(walls):.2f} s "
                "(CLI, fresh process)"
            )


if __name__ == "__main__":
    main()
