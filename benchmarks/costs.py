"""Benchmark of the whole cost computation (reachability, filters, pick times, navigation).

Scene: the paper's default 5-object scene, ``random_scene(0)``. Every configuration runs in
its own subprocess so that its peak RSS (``resource.getrusage``) is its own.

* warm: median of 5 runs with the reachability cache filled by a first run;
* cold: median of 3 runs, each with a fresh, empty cache directory;
* baseline: a naive pure-Python pipeline measured in the same process on a small subset
  (one IK call per candidate and pose, Ruckig for every leg of every branch, a Python
  Dijkstra per base pair) and extrapolated linearly to the full candidate and pair counts.
  It is an extrapolation, labelled as such; the paper's 18 s is quoted for reference only.
* option A: the paper's IRM placed per object (no base shared between objects), emulated by
  keeping every object's bases distinct; its K and navigation time are measured.

Usage: ``python benchmarks/costs.py [--quick]``.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

TARGETS = {(0.25, 45.0): 0.2, (0.1, 22.5): 2.0, (0.05, 22.5): 10.0}
GROWTH = [
    (0.3, 45.0),
    (0.25, 45.0),
    (0.2, 45.0),
    (0.15, 45.0),
    (0.1, 45.0),
    (0.075, 45.0),
    (0.05, 45.0),
]
PAPER_SECONDS = 18.0  # Sec. 5, λ = 0.25 m, φ = 45°: reference only, not a measurement


def _peak_rss_gib() -> float:
    # ru_maxrss survives exec on Linux, so a child's figure is at least its launcher's RSS at
    # fork time; the launcher therefore stays lean (everything heavy runs in children).
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB on Linux


def run_one(lam: float, phi: float, warm_runs: int, cold_runs: int) -> dict[str, object]:
    """Measure one configuration in this process (called in a subprocess)."""
    from tableclear.costs.problem import compute_costs
    from tableclear.reachability.cache import NpzCache
    from tableclear.scene import random_scene

    scene = random_scene(0)
    cold = []
    for _ in range(cold_runs):
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            compute_costs(scene, lam=lam, phi_deg=phi, cache=NpzCache(Path(d)))
            cold.append(time.perf_counter() - t)
    with tempfile.TemporaryDirectory() as d:
        cache = NpzCache(Path(d))
        compute_costs(scene, lam=lam, phi_deg=phi, cache=cache)
        warm, stages = [], []
        for _ in range(warm_runs):
            t = time.perf_counter()
            c = compute_costs(scene, lam=lam, phi_deg=phi, cache=cache)
            warm.append(time.perf_counter() - t)
            stages.append(c.seconds)
    return {
        "lam": lam,
        "phi": phi,
        "K": len(c.bases),
        "actions": len(c.action_time),
        "reachable": sum(o.reachable for o in c.objects),
        "warm_median_s": statistics.median(warm),
        "warm_runs_s": warm,
        "cold_median_s": statistics.median(cold) if cold else None,
        "stages_median_s": {k: statistics.median(s[k] for s in stages) for k in stages[0]},
        "nav_closed": c.nav_closed,
        "peak_rss_gib": _peak_rss_gib(),
    }


def _run(*args: str) -> dict[str, Any]:
    out = subprocess.run(
        [sys.executable, __file__, *args], capture_output=True, text=True, check=True
    )
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


def _child(lam: float, phi: float, warm: int, cold: int) -> dict[str, Any]:
    return _run("--one", str(lam), str(phi), str(warm), str(cold))


def naive_baseline(
    lam: float, phi: float, n_cand: int = 150, n_pairs: int = 60
) -> dict[str, float]:
    """Per-candidate pure-Python costs on a subset, extrapolated to the full problem."""
    from tableclear.costs.grasp import GraspTimer, nearest_equivalent, ruckig_leg_time
    from tableclear.costs.navigation import NavWorld, reference_path
    from tableclear.costs.problem import compute_costs
    from tableclear.geometry import invert, planar_matrix
    from tableclear.reachability.cache import NpzCache
    from tableclear.reachability.candidates import CandidateEvaluator, GridSpec
    from tableclear.robot import ArmKinematics, default_robot
    from tableclear.scene import default_library, random_scene

    rob, lib, scene = default_robot(), default_library(), random_scene(0)
    grid = GridSpec(lam, np.radians(phi))
    ev = CandidateEvaluator(rob, scene.table, grid)
    kin, timer = ArmKinematics.of(rob), GraspTimer.of(rob)
    Ts = [
        o.T_world_object @ g.T_object_tcp for o in scene.objects for g in lib[o.class_name].grasps
    ]
    cands = [(T, idx) for T in Ts for idx in ev.prefilter(T)]
    total_cands = len(cands)
    rng = np.random.default_rng(0)
    pick = rng.choice(total_cands, size=min(n_cand, total_cands), replace=False)
    lo, hi = np.asarray(rob.arm.lower), np.asarray(rob.arm.upper)
    T_pre = np.eye(4)
    T_pre[2, 3] = -rob.gripper.pregrasp_offset
    t0 = time.perf_counter()
    for c in pick:
        T, idx = cands[c]
        x, y, yaw = grid.pose(idx[None, 0], idx[None, 1], idx[None, 2])[0]
        T_arm_world = invert(planar_matrix(x, y, yaw) @ rob.T_base_arm)
        sg = kin.ik(T_arm_world @ T @ ev.T_tcp_flange)
        sp = kin.ik(T_arm_world @ T @ T_pre @ ev.T_tcp_flange)
        for b in range(8):
            if sg.valid[0, b] and sp.valid[0, b]:
                qp = nearest_equivalent(sp.q[0, b], timer.home, lo, hi)
                qg = nearest_equivalent(sg.q[0, b], qp, lo, hi)
                for q0, q1 in (
                    (timer.home, qp),
                    (qp, qg),
                    (qg, timer.tray_q[0]),
                    (timer.tray_q[0], timer.home),
                ):
                    ruckig_leg_time(rob, q0, q1)
    per_cand = (time.perf_counter() - t0) / len(pick)
    costs = compute_costs(scene, lam=lam, phi_deg=phi, cache=NpzCache(enabled=False))
    world = NavWorld.of(scene, rob)
    pts, _, _ = world.docking(costs.bases)
    free = np.column_stack([pts, costs.bases[:, 2]])
    pairs = rng.integers(0, len(free), size=(n_pairs, 2))
    t0 = time.perf_counter()
    for i, j in pairs:
        reference_path(world, free[i], free[j])
    per_pair = (time.perf_counter() - t0) / n_pairs
    k = len(costs.bases)
    return {
        "candidates": total_cands,
        "K": k,
        "per_candidate_s": per_cand,
        "per_pair_s": per_pair,
        "extrapolated_s": per_cand * total_cands + per_pair * k * k,
    }


def option_a(lam: float, phi: float) -> dict[str, float]:
    """The per-object IRM placement: bases not shared between objects; K and nav time."""
    from tableclear.costs.navigation import NavWorld, navigation_costs
    from tableclear.costs.problem import compute_costs
    from tableclear.robot import default_robot
    from tableclear.scene import random_scene

    scene = random_scene(0)
    costs = compute_costs(scene, lam=lam, phi_deg=phi)
    per_obj = [
        np.unique(costs.action_base[costs.action_object == n])
        for n in range(len(costs.object_rows))
    ]
    # A map placed at each object's own pose lands its bases off any shared grid: keep each
    # object's bases distinct (a 1 µm offset per object defeats point sharing).
    bases = np.vstack([costs.bases[b] + [1e-6 * n, 0.0, 0.0] for n, b in enumerate(per_obj)])
    world = NavWorld.of(scene, default_robot())
    t = time.perf_counter()
    navigation_costs(world, bases, np.asarray(scene.robot.start))
    t_nav_a = time.perf_counter() - t
    t = time.perf_counter()
    navigation_costs(world, costs.bases, np.asarray(scene.robot.start))
    t_nav_b = time.perf_counter() - t
    return {
        "K_world_grid": len(costs.bases),
        "K_per_object_irm": len(bases),
        "nav_s_world_grid": t_nav_b,
        "nav_s_per_object_irm": t_nav_a,
    }


def triangle_sample(lam: float, phi: float, n: int = 200_000) -> dict[str, float]:
    """How far an unclosed nav matrix is from the triangle inequality, on random triples."""
    from tableclear.costs.problem import compute_costs
    from tableclear.scene import random_scene

    m = compute_costs(random_scene(0), lam=lam, phi_deg=phi, close_nav=False).nav
    rng = np.random.default_rng(0)
    i, j, k = rng.integers(0, len(m), size=(3, n))
    excess = m[i, k] - (m[i, j] + m[j, k])
    bad = excess > 1e-9
    return {
        "triples": n,
        "violated_fraction": float(bad.mean()),
        "max_violation_s": float(excess.max()),
        "median_violation_s": float(np.median(excess[bad])) if bad.any() else 0.0,
    }


def triangle_full(lam: float, phi: float) -> dict[str, float]:
    """Every K^3 triple of the unclosed matrix, and what the min-plus closure changes."""
    from tableclear.costs.problem import compute_costs
    from tableclear.scene import random_scene

    raw = compute_costs(random_scene(0), lam=lam, phi_deg=phi, close_nav=False).nav
    closed = compute_costs(random_scene(0), lam=lam, phi_deg=phi, close_nav=True).nav
    k = len(raw)
    violated, worst = 0, 0.0
    for j in range(k):  # one intermediate pose at a time keeps memory at K^2
        excess = raw - (raw[:, j, None] + raw[None, j, :])
        violated += int((excess > 1e-9).sum())
        worst = max(worst, float(excess.max()))
    drop = raw - closed
    return {
        "K": k,
        "violated_fraction": violated / k**3,
        "max_violation_s": worst,
        "dropped_fraction": float((drop > 1e-9).mean()),
        "max_drop_s": float(drop.max()),
    }


def docking(lam: float, phi: float) -> dict[str, float]:
    """How many of the scene's candidate base poses need a docking drive, and how long."""
    from tableclear.costs.navigation import NavWorld
    from tableclear.costs.problem import compute_costs
    from tableclear.scene import random_scene

    scene = random_scene(0)
    c = compute_costs(scene, lam=lam, phi_deg=phi)
    _, length, navigable = NavWorld.of(scene, c.robot).docking(c.bases)
    docked = length[length > 0]
    return {
        "K": len(c.bases),
        "navigable_fraction": float(navigable.mean()),
        "docking_fraction": float((length > 0).mean()),
        "median_drive_m": float(np.median(docked)) if len(docked) else 0.0,
        "longest_drive_m": float(docked.max()) if len(docked) else 0.0,
    }


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1].startswith("--") and sys.argv[1] != "--quick":
        cmd, args = sys.argv[1], sys.argv[2:]
        res: dict[str, object]
        if cmd == "--one":
            res = run_one(float(args[0]), float(args[1]), int(args[2]), int(args[3]))
        elif cmd == "--baseline":
            res = dict(naive_baseline(float(args[0]), float(args[1])))
        elif cmd == "--option-a":
            res = dict(option_a(float(args[0]), float(args[1])))
        elif cmd == "--triangle":
            res = dict(triangle_sample(float(args[0]), float(args[1])))
        elif cmd == "--triangle-full":
            res = dict(triangle_full(float(args[0]), float(args[1])))
        elif cmd == "--docking":
            res = dict(docking(float(args[0]), float(args[1])))
        else:
            import tableclear

            res = {"numpy": np.__version__, "tableclear": tableclear.__version__}
        print(json.dumps(res))
        return
    quick = "--quick" in sys.argv
    ver = _run("--versions")
    print(
        "machine:",
        platform.platform(),
        f"| cpus {os.cpu_count()}",
        f"| python {platform.python_version()}",
        f"| numpy {ver['numpy']} | tableclear {ver['tableclear']}",
    )
    print(f"launcher RSS (a floor under every child's peak RSS figure): {_peak_rss_gib():.3f} GiB")
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    print("scene: random_scene(0), 5 objects, table 1.6 x 0.9 x 0.75 m\n")
    cold_n = 1 if quick else 3
    print(
        f"== targets (warm cache: median of 5; cold: {'one run' if quick else 'median of 3'}, "
        "fresh cache each) =="
    )
    results = {}
    for (lam, phi), target in TARGETS.items():
        r = _child(lam, phi, 5, cold_n)
        results[(lam, phi)] = r
        ok = "OK" if r["warm_median_s"] <= target and r["peak_rss_gib"] <= 4.0 else "MISSED"
        st = ", ".join(f"{k} {v:.3f}" for k, v in r["stages_median_s"].items() if k != "total")
        print(
            f"λ={lam:<5g} φ={phi:<5g} K={r['K']:<6} actions={r['actions']:<6} warm {r['warm_median_s']:.3f} s "
            f"(target ≤ {target:g} s) {ok} | cold {r['cold_median_s']:.3f} s | peak RSS {r['peak_rss_gib']:.2f} GiB"
        )
        print(f"    warm stages (s): {st}; nav min-plus closed: {r['nav_closed']}")
    print("\n== baseline, measured in this process on a subset and extrapolated (λ=0.25, φ=45°) ==")
    b = _run("--baseline", "0.25", "45")
    r = results[(0.25, 45.0)]
    print(
        f"naive Python: {b['per_candidate_s'] * 1e3:.2f} ms per candidate x {b['candidates']} candidates + "
        f"{b['per_pair_s'] * 1e3:.2f} ms per nav pair x {b['K']}^2 pairs = {b['extrapolated_s']:.1f} s (extrapolated)"
    )
    print(
        f"speed-up warm {b['extrapolated_s'] / r['warm_median_s']:.0f}x, cold {b['extrapolated_s'] / r['cold_median_s']:.0f}x"
        f" vs the naive baseline; paper (Isaac Sim, not measured here) ~{PAPER_SECONDS:g} s"
        f" -> {PAPER_SECONDS / r['warm_median_s']:.0f}x warm"
    )
    print("\n== option A (IRM per object) vs option B (world grid, shared bases) ==")
    for lam, phi in ((0.25, 45.0), (0.1, 22.5)):
        a = _run("--option-a", str(lam), str(phi))
        print(
            f"λ={lam:g} φ={phi:g}: K world grid {a['K_world_grid']}, per-object IRM {a['K_per_object_irm']}; "
            f"nav {a['nav_s_world_grid']:.3f} s vs {a['nav_s_per_object_irm']:.3f} s"
        )
    print(
        "\n== triangle inequality of the unclosed matrix (λ=0.1, φ=22.5°, K above the closure limit) =="
    )
    tri = _run("--triangle", "0.1", "22.5")
    print(
        f"{tri['triples']} random triples: {tri['violated_fraction'] * 100:.3f}% violate it, by at most "
        f"{tri['max_violation_s']:.2f} s (median violation {tri['median_violation_s']:.2f} s)"
    )
    full = _run("--triangle-full", "0.25", "45")
    print(
        f"every triple at λ=0.25, φ=45° (K={full['K']}): {full['violated_fraction']:.1e} of the "
        f"K^3 triples violate it, by at most {full['max_violation_s']:.2f} s; the min-plus "
        f"closure lowers {full['dropped_fraction'] * 100:.2f}% of the entries, by at most "
        f"{full['max_drop_s']:.2f} s"
    )
    print("\n== docking (λ=0.1, φ=22.5°) ==")
    d = _run("--docking", "0.1", "22.5")
    print(
        f"K={d['K']}: {d['navigable_fraction'] * 100:.0f}% navigable, "
        f"{d['docking_fraction'] * 100:.0f}% need a docking drive (median "
        f"{d['median_drive_m']:.2f} m, longest {d['longest_drive_m']:.2f} m)"
    )
    if quick:
        return
    print(
        "\n== growth as λ shrinks (φ = 45°, the paper's Fig. 7 left; warm: median of 5, "
        "cold: one run) =="
    )
    print(
        f"{'λ (m)':>7} {'K':>7} {'warm (s)':>9} {'cold (s)':>9} {'RSS (GiB)':>10} {'reachable':>10}"
    )
    for lam, phi in GROWTH:
        r = _child(lam, phi, 5, 1)
        print(
            f"{lam:>7g} {r['K']:>7} {r['warm_median_s']:>9.3f} {r['cold_median_s']:>9.3f} "
            f"{r['peak_rss_gib']:>10.2f} {r['reachable']:>8}/5"
        )


if __name__ == "__main__":
    main()
