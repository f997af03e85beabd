"""Histogram of pick times over 20 random scenes (λ = 0.25 m, φ = 45°) for ``docs/costs.md``.

Usage: ``python benchmarks/grasp_histogram.py [OUT.png]`` (default ``docs/grasp_times.png``).
Also prints the leg breakdown of the median and the fastest pick.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tableclear.costs.grasp import GraspTimer
    from tableclear.costs.problem import compute_costs
    from tableclear.robot import default_robot
    from tableclear.scene import random_scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", type=Path, default=Path("docs/grasp_times.png"))
    out = ap.parse_args().out
    times, best = [], []
    for seed in range(20):
        c = compute_costs(random_scene(seed))
        times.append(c.action_time)
        best += [o.min_time for o in c.objects if o.reachable]
    t = np.concatenate(times)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(8, 3.2), dpi=100, sharex=True)
    ax.hist(t, bins=40, color="#4a6fa5")
    ax.set_title(f"every action (n = {len(t)})", fontsize=10)
    ax2.hist(best, bins=20, color="#e0a030")
    ax2.set_title(f"cheapest action per object (n = {len(best)})", fontsize=10)
    for a in (ax, ax2):
        a.set_xlabel("pick time (s)")
    ax.set_ylabel("count")
    fig.suptitle(
        "UR5e pick home → pre-grasp → grasp → lift → tray → home; 20 random scenes, λ = 0.25 m, φ = 45°",
        fontsize=9,
    )
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    print(f"wrote {out}: {out.stat().st_size / 1024:.0f} KiB")
    q = np.percentile(t, [0, 5, 50, 95, 100])
    print(
        f"all actions (n = {len(t)}): "
        + "min {:.2f}, p5 {:.2f}, median {:.2f}, p95 {:.2f}, max {:.2f} s".format(*q)
    )
    print(
        f"best per object (n = {len(best)}): median {np.median(best):.2f} s, "
        f"min {np.min(best):.2f} s, max {np.max(best):.2f} s"
    )
    c = compute_costs(random_scene(0))
    timer = GraspTimer.of(default_robot())
    # Re-derive the chosen branch's legs for the fastest and the median action of scene 0.
    from tableclear.reachability.candidates import GridSpec, grasp_candidates
    from tableclear.scene import default_library

    lib = default_library()
    scene = random_scene(0)
    Ts = [
        o.T_world_object @ g.T_object_tcp for o in scene.objects for g in lib[o.class_name].grasps
    ]
    cands = grasp_candidates(default_robot(), scene.table, GridSpec(0.25, np.radians(45)), Ts)
    allc = [(cc, r) for cc in cands for r in range(len(cc.time))]
    allc.sort(key=lambda x: x[0].time[x[1]])
    for label, (cc, r) in (("fastest", allc[0]), ("median", allc[len(allc) // 2])):
        parts = timer.breakdown(cc.q_pre[r], cc.q_grasp[r], cc.q_lift[r], int(cc.tray[r]))
        print(
            f"{label} pick of scene 0 ({cc.time[r]:.2f} s): "
            + ", ".join(f"{k} {v:.2f}" for k, v in parts.items())
        )
    del c


if __name__ == "__main__":
    main()
