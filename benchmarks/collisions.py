"""Whole-pick collision checks against the objects on the table (target: at most 0.3 s on top
of the cost computation for every candidate action of a 10-object scene, λ = 0.25 m, φ = 45°).

Run: ``python benchmarks/collisions.py [--seed 0] [--objects 10]``. In one process: the cost
computation itself (``compute_costs``, cache disabled) as the baseline, then
:class:`tableclear.reachability.objects.PickChecker` on every candidate action of every grasp
(the candidates before the scene filters, i.e. at least the actions the problem exports),
each the median of 5 runs, and the ratio of the two. Also prints how many actions are
excluded or blocked and the configurations checked per action.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine, median_time
from tableclear import random_scene
from tableclear.costs.problem import compute_costs
from tableclear.geometry import planar_matrix
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.candidates import GridSpec, grasp_candidates
from tableclear.reachability.objects import (
    EXCLUDED_REASONS,
    ObjectObstacles,
    PickChecker,
    grasp_width,
    payload_box,
    table_box,
)
from tableclear.robot import default_robot
from tableclear.scene import default_library

TARGET_S = 0.3


def pick_arrays(scene: Any, lam: float, phi_deg: float) -> dict[str, Any]:
    """Every candidate action of the scene as the checker's arrays."""
    rob, lib = default_robot(), default_library()
    grid = GridSpec(lam, np.radians(phi_deg))
    owners, Ts, grasps = [], [], []
    for n, obj in enumerate(scene.objects):
        for g in lib[obj.class_name].grasps:
            owners.append(n)
            Ts.append(obj.T_world_object @ g.T_object_tcp)
            grasps.append((lib[obj.class_name], g.T_object_tcp))
    cands = grasp_candidates(rob, scene.table, grid, Ts, cache=None)
    cols: dict[str, list[Any]] = {
        k: [] for k in ("T", "pre", "grasp", "lift", "tray", "skip", "pT", "ph", "w")
    }
    for c, n, (cls_, T_object_tcp) in zip(cands, owners, grasps, strict=True):
        m = len(c.time)
        if m == 0:
            continue
        pose = grid.pose(c.index[:, 0], c.index[:, 1], c.index[:, 2])
        cols["T"].append(planar_matrix(pose[:, 0], pose[:, 1], pose[:, 2]) @ rob.T_base_arm)
        cols["pre"].append(c.q_pre)
        cols["grasp"].append(c.q_grasp)
        cols["lift"].append(c.q_lift)
        cols["tray"].append(c.tray)
        cols["skip"].append(np.full(m, n, dtype=np.int64))
        pT, ph = payload_box(cls_, T_object_tcp, rob.T_flange_tcp)
        cols["pT"].append(np.broadcast_to(pT, (m, 4, 4)))
        cols["ph"].append(np.broadcast_to(ph, (m, 3)))
        cols["w"].append(np.full(m, grasp_width(cls_, T_object_tcp, lib.gripper_stroke)))
    return {k: np.concatenate(v) for k, v in cols.items()}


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

    def costs() -> object:
        return compute_costs(
            scene, lam=args.lam, phi_deg=args.phi, cache=NpzCache(enabled=False)
        )

    t_costs = median_time(costs, runs=5)
    rob = default_robot()
    checker = PickChecker(rob, resolution=args.resolution)
    objects = ObjectObstacles.from_scene(scene)
    fixed = [table_box(scene.table)]
    a = pick_arrays(scene, args.lam, args.phi)

    def check() -> object:
        return checker.check(
            a["T"],
            a["pre"],
            a["grasp"],
            a["lift"],
            a["tray"],
            objects,
            a["skip"],
            a["pT"],
            a["ph"],
            a["w"],
            fixed=fixed,
        )

    t_check = median_time(check, runs=5)
    r = checker.check(
        a["T"], a["pre"], a["grasp"], a["lift"], a["tray"], objects, a["skip"],
        a["pT"], a["ph"], a["w"], fixed=fixed,
    )  # fmt: skip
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
    print(f"configurations checked: {r.configs_checked} ({r.configs_checked / max(n, 1):.1f} per action)")
    print(f"cost computation (median of 5): {t_costs:.3f} s")
    print(f"collision check  (median of 5): {t_check:.3f} s  ({1e6 * t_check / max(n, 1):.1f} µs per action)")
    print(f"ratio check / costs: {t_check / t_costs:.2f}")
    verdict = "meets" if t_check <= TARGET_S else "misses"
    print(f"target: at most {TARGET_S} s on top of the costs: {verdict} it")


if __name__ == "__main__":
    main()
