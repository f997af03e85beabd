"""Fine grids end to end: ``tableclear plan`` at λ = 0.05 m, φ = 22.5°, and the DP alone.

Run ``python benchmarks/fine_grid.py`` (``--scenes``, ``--repeats``, ``--lambda``,
``--phi``). The scenes are ``tableclear scene random --seed 31`` (the issue's) and the
first ``--scenes`` scenes of ``bench paper`` (5 objects each).

* **plan**: the whole ``tableclear plan SCENE --lambda L --phi P --json`` command as a
  subprocess, median wall time and peak RSS (the child's ``VmHWM``) of ``--repeats`` runs, after one
  untimed run that fills the reachability cache (as a user's second run); the plan must
  be proven optimal and it is re-checked by ``check_plan`` here.
* **DP alone**: ``_core.solve_dp`` on the scene's problem, median of ``--repeats``; the
  baseline in the same process is the dense relaxation (``sparse=False``: every subset
  relaxes whole rows). The DP with dominated bases forced on (``base_dominance=True``)
  shows how many it removes and what finding them costs. ``auto expected`` is the time
  ``method="auto"`` expects of the DP (``planning.auto_choice``), to compare.
  ``Problem.native()`` is timed with its zero-copy hand-over of the K x K matrix against a
  copy of it (a writeable matrix is copied).
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from _machine import machine
from tableclear import _core
from tableclear.costs.problem import compute_costs, to_problem
from tableclear.experiments.paper import scene_seed
from tableclear.planning import Plan, Problem, auto_choice, check_plan
from tableclear.scene.generate import random_scene
from tableclear.scene.schema import Scene

# The child reports its own peak RSS (VmHWM, reset by exec): the rusage of a forked child
# also counts the pages it shared with this (large) process before it exec'd.
_CHILD = (
    "import atexit, sys\n"
    "def hwm():\n"
    "    with open('/proc/self/status') as f:\n"
    "        kb = next(int(x.split()[1]) for x in f if x.startswith('VmHWM'))\n"
    "    sys.stderr.write(f'\\nVmHWM_KB {kb}\\n')\n"
    "atexit.register(hwm)\n"
    "from tableclear.cli import main\n"
    "main()\n"
)


def run_plan(scene: Path, lam: float, phi: float) -> tuple[float, float, dict[str, object]]:
    """Wall seconds, peak RSS (GiB) and the JSON plan of one ``tableclear plan`` run."""
    cmd = [sys.executable, "-c", _CHILD, "plan", str(scene)]
    cmd += ["--lambda", str(lam), "--phi", str(phi), "--json"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"plan failed ({proc.returncode}): {proc.stderr}")
    kb = int(proc.stderr.rsplit("VmHWM_KB", 1)[1].split()[0])
    return wall, kb / 2**20, json.loads(proc.stdout)


def median(xs: list[float]) -> float:
    return statistics.median(xs)


def timed(fn: object, repeats: int) -> float:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()  # type: ignore[operator]
        out.append(time.perf_counter() - t0)
    return median(out)


def alternated(
    a: Callable[[], object], b: Callable[[], object], repeats: int
) -> tuple[float, float]:
    """Median times of ``a`` and ``b`` run in turn (so that load drifts hit both alike)."""
    ta, tb = [], []
    for _ in range(repeats):
        for fn, out in ((a, ta), (b, tb)):
            t0 = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t0)
    return median(ta), median(tb)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=3, help="bench paper scenes besides seed 31")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--lambda", dest="lam", type=float, default=0.05)
    ap.add_argument("--phi", type=float, default=22.5)
    args = ap.parse_args()
    print(machine())
    print(f"λ = {args.lam} m, φ = {args.phi}°, medians of {args.repeats} runs\n")
    scenes = [("random --seed 31", random_scene(31, 5))]
    scenes += [(f"bench paper #{i}", random_scene(scene_seed(0, i), 5)) for i in range(args.scenes)]
    with tempfile.TemporaryDirectory() as tmp:
        for name, scene in scenes:
            path = Path(tmp) / "scene.yaml"
            scene.save(path)
            print(bench_scene(name, scene, path, args.lam, args.phi, args.repeats), flush=True)


def to_core(p: Problem) -> None:
    p._native = None
    p.native()


def bench_scene(name: str, scene: Scene, path: Path, lam: float, phi: float, repeats: int) -> str:
    """One scene's line: the plan command, then the DP and the hand-over in process."""
    run_plan(path, lam, phi)  # fills the reachability cache
    walls, rss = [], []
    for _ in range(repeats):
        w, r, plan_json = run_plan(path, lam, phi)
        walls.append(w)
        rss.append(r)
    problem = to_problem(compute_costs(scene, lam=lam, phi_deg=phi))
    plan = Plan.from_json(plan_json)
    check_plan(problem, plan)
    assert plan.optimal, f"{name}: the plan is not proven optimal"
    native = problem.native()
    dp_sparse, dp_dense = alternated(
        partial(_core.solve_dp, native), partial(_core.solve_dp, native, sparse=False), repeats
    )
    # Dominated bases forced on: how many there are, and what finding them costs here.
    forced = partial(_core.solve_dp, native, base_dominance=True)
    dominated = forced()["stats"]["dominated_bases"]
    dp_forced = timed(forced, repeats)
    copied_problem = copy.copy(problem)
    copied_problem.nav = np.array(problem.nav)  # writeable: the core copies it
    expected = auto_choice(problem).dp_expected_s or 0.0
    held = timed(partial(to_core, problem), repeats)
    copied = timed(partial(to_core, copied_problem), repeats)
    return (
        f"{name:18s} K = {problem.num_bases:6d}: plan {median(walls):5.2f} s wall, "
        f"{max(rss):4.2f} GiB peak RSS (max of runs), cost {plan.cost:.3f} proven "
        f"optimal | DP {dp_sparse:5.3f} s (auto expected {expected:5.3f} s), "
        f"dense {dp_dense:5.3f} s "
        f"({dp_dense / dp_sparse:4.2f}x), with dominated bases removed {dp_forced:5.3f} s "
        f"({dominated} of {problem.num_bases}) | problem to the core: held "
        f"{held:5.3f} s, copied {copied:5.3f} s"
    )


if __name__ == "__main__":
    main()
