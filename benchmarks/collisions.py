"""Whole-pick collision checks against the objects on the table (target: at most 0.3 s on top
of the cost computation for every candidate action of a 10-object scene, λ = 0.25 m, φ = 45°).

Run: ``python benchmarks/collisions.py [--seed 0] [--objects 10]``. In one process, each the
median of 5 runs with the reachability cache disabled: the geometry-blind cost computation
(``compute_costs(..., object_collisions=False)``, the baseline), the geometry-aware one (the
default, with the collision stage and blockers) and their difference; then
:class:`tableclear.reachability.objects.PickChecker` alone on every candidate action of every
grasp (the candidates before the scene filters). Also prints how many actions are excluded or
blocked and the configurations checked per action.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine, median_time
from tableclear import random_scene
from tableclear.costs.problem import compute_costs
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.objects import (
    EXCLUDED_REASONS,
    ObjectObstacles,
    PickChecker,
    candidate_actions,
    table_box,
)
from tableclear.robot import default_robot

TARGET_S = 0.3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--objects", type=int, default=10)
    ap.add_argument("--lam", type=float, default=0.25)
    ap.add_argument("--phi", type=float, default=45.0)
    ap.add_argument("--resolution", type=float, default=0.01)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(f"load average before: {os.getloadavg()[0]:.2f} (other work on the cores slows it)")
    scene = random_scene(seed=args.seed, num_objects=args.objects)
    print(
        f"scene: random_scene(seed={args.seed}, num_objects={args.objects}), "
        f"λ = {args.lam} m, φ = {args.phi}°, resolution {args.resolution} m"
    )

    def costs(aware: bool) -> object:
        return compute_costs(
            scene,
            lam=args.lam,
            phi_deg=args.phi,
            cache=NpzCache(enabled=False),
            object_collisions=aware,
            resolution=args.resolution,
        )

    t_costs = median_time(lambda: costs(False), runs=5)
    t_aware = median_time(lambda: costs(True), runs=5)
    rob = default_robot()
    checker = PickChecker(rob, resolution=args.resolution)
    objects = ObjectObstacles.from_scene(scene)
    fixed = [table_box(scene.table)]
    actions = candidate_actions(scene, args.lam, args.phi)

    def check() -> object:
        return checker.check_actions(actions, objects, fixed=fixed)

    t_check = median_time(check, runs=5)
    r = checker.check_actions(actions, objects, fixed=fixed)
    n = len(r.excluded)
    print(f"actions checked: {n} (every candidate of every grasp, before the scene filters)")
    for code, why in EXCLUDED_REASONS.items():
        print(f"  {why}: {int((r.excluded == code).sum())}")
    free = r.excluded == 0
    blocked = r.hits[free].any(axis=1)
    print(
        f"  free actions blocked by at least one object: {int(blocked.sum())}; "
        f"mean blockers per blocked action: {r.hits[free][blocked].sum(1).mean() if blocked.any() else 0:.2f}"
    )
    print(
        f"configurations checked: {r.configs_checked} ({r.configs_checked / max(n, 1):.1f} per action)"
    )
    print(f"costs, geometry-blind (median of 5): {t_costs:.3f} s")
    print(f"costs, geometry-aware (median of 5): {t_aware:.3f} s")
    extra = t_aware - t_costs
    print(
        f"blockers on top of the blind costs: {extra:.3f} s (ratio aware / blind {t_aware / t_costs:.2f})"
    )
    print(
        f"collision check  (median of 5): {t_check:.3f} s  ({1e6 * t_check / max(n, 1):.1f} µs per action)"
    )
    print(f"ratio check / costs: {t_check / t_costs:.2f}")
    verdict = "meets" if extra <= TARGET_S else "misses"
    print(f"target: at most {TARGET_S} s on top of the costs: {verdict} it")


if __name__ == "__main__":
    main()
