"""Coarse-to-fine planning (``--refine``) against the coarse and the full fine grid.

Run ``python benchmarks/refine.py`` (``--scenes``, ``--objects``, ``--seed``, ``--fine-phi``,
``--half-xy``, ``--half-yaw``, ``--near``, ``--fixed``). On the scenes of ``bench paper`` (25 scenes of 5 objects,
seed 0 by default), in the same run and with the reachability cache off for all three (cold
costs, as ``bench paper`` and ``bench ablation``), each scene is planned (costs + DP):

* coarse: λ = 0.25 m, φ = 45°;
* full fine: λ = 0.05 m, φ = 45° (the ablation's fine row: its φ);
* refine: the coarse plan, the default ladder of levels (``--direct``: none), then the fine
  grid (default ``tableclear.refine.DEFAULT_FINE``) around the best plan's base poses
  (``--polish``: then the pose polish, ``tableclear.refine.polish_level``).

Coarse and refine run ``--repeats`` times per scene (alternating; the per-scene median
counts), the full fine plan once. Reported: mean costs, the mean saving of full fine and of refine over coarse, their ratio
(target >= 90 %), median plan times and the time ratio refine / coarse (target <= 3).
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace
from typing import Any

from _machine import machine
from tableclear.costs.problem import compute_costs
from tableclear.experiments.paper import scene_seed
from tableclear.pipeline import plan_scene
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.grid import Region
from tableclear.refine import (
    DEFAULT_FINE,
    DEFAULT_VIA,
    Level,
    polish_level,
    refine_plan,
    usable_via,
)
from tableclear.scene.generate import random_scene

COARSE = (0.25, 45.0)
FULL_FINE = (0.05, 45.0)


def one_pose_stage(fine: tuple[float, float], runs: int = 9) -> float:
    """Median wall time (s) of the costs on a one-pose region of the fine grid, on the
    first scene: what every refine stage costs before its poses."""
    scene = random_scene(scene_seed(0, 0), 5)
    cold = NpzCache(enabled=False)
    c = plan_scene(scene, "dp", lam=COARSE[0], phi_deg=COARSE[1], cache=cold)
    region = Region.around([c.steps[0].base], 0.0, 0.0)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        compute_costs(scene, lam=fine[0], phi_deg=fine[1], region=region, cache=cold)
        times.append(time.perf_counter() - t0)
    return float(statistics.median(times))


def _stages(text: str | None, ap: argparse.ArgumentParser) -> set[str] | None:
    """The stages a ``--near``/``--fixed`` list names (None: the defaults)."""
    if text is None:
        return None
    names = {t.strip() for t in text.split(",") if t.strip()} - {"none"}
    if bad := names - {"1", "2", "3", "fine"}:
        ap.error(f"unknown stages {sorted(bad)}: use 1, 2, 3, fine or none")
    return names


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=25)
    ap.add_argument("--objects", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fine-lambda", type=float, default=None, help="default: refine's default")
    ap.add_argument("--fine-phi", type=float, default=None, help="default: refine's default")
    ap.add_argument("--half-xy", type=float, default=None, help="default: the last level's cell")
    ap.add_argument("--half-yaw", type=float, default=None, help="default: the last level's cell")
    ap.add_argument("--repeats", type=int, default=3, help="coarse and refine runs per scene")
    ap.add_argument("-v", "--verbose", action="store_true", help="one line per scene")
    ap.add_argument("--direct", action="store_true", help="no intermediate level")
    ap.add_argument(
        "--l1-half-xy", type=float, default=None, help="the first level's box, m (default ±0.2)"
    )
    ap.add_argument(
        "--l1-half-yaw", type=float, default=None, help="the first level's box, deg (default ±90)"
    )
    ap.add_argument(
        "--near",
        default=None,
        help="the stages whose boxes take their centre's grasps only (Level.near): a comma "
        "list of 1, 2, 3 and fine, or none (default: the ladder's, 2,3,fine)",
    )
    ap.add_argument(
        "--fixed",
        default=None,
        help="the stages whose boxes hold only the objects grasped there (Level.fixed): as "
        "--near (default: fine)",
    )
    ap.add_argument("--polish", action="store_true", help="with the pose polish (polish_level)")
    args = ap.parse_args()
    fine = (
        args.fine_lambda if args.fine_lambda is not None else DEFAULT_FINE[0],
        args.fine_phi if args.fine_phi is not None else DEFAULT_FINE[1],
    )
    ladder = list(DEFAULT_VIA)
    if args.l1_half_xy is not None or args.l1_half_yaw is not None:
        l1 = ladder[0]
        ladder[0] = Level(
            l1.lam,
            l1.phi_deg,
            l1.half_xy if args.l1_half_xy is None else args.l1_half_xy,
            l1.half_yaw_deg if args.l1_half_yaw is None else args.l1_half_yaw,
        )
    near, fixed = _stages(args.near, ap), _stages(args.fixed, ap)
    ladder = [
        replace(
            v,
            near=v.near if near is None else str(j + 1) in near,
            fixed=v.fixed if fixed is None else str(j + 1) in fixed,
        )
        for j, v in enumerate(ladder)
    ]
    near_fine = True if near is None else "fine" in near
    fixed_fine = True if fixed is None else "fine" in fixed
    via = [] if args.direct else usable_via(ladder, fine, COARSE)
    polish = polish_level(fine) if args.polish else None
    steps, grid = [], COARSE
    for v in (*via, Level(*fine, args.half_xy, args.half_yaw, fixed_fine, near_fine)):
        hx, hy = v.halves(grid)
        kept = [w for w, on in (("objects fixed", v.fixed), ("centre's grasps", v.near)) if on]
        note = f" ({', '.join(kept)})" if kept else ""
        steps.append(f"λ = {v.lam:g} m φ = {v.phi_deg:g}° within ±{hx:g} m, ±{hy:g}°{note}")
        grid = (v.lam, v.phi_deg)
    if polish is not None:
        steps.append(
            f"polish λ = {polish.lam:g} m φ = {polish.phi_deg:g}° within ±{polish.half_xy:g} m, "
            f"±{polish.half_yaw_deg:g}° (objects fixed)"
        )
    print(machine())
    print(
        f"{args.scenes} scenes x {args.objects} objects (seed {args.seed}), reachability cache "
        f"off (cold) for all; coarse λ = {COARSE[0]} m φ = {COARSE[1]:g}°, full fine "
        f"λ = {FULL_FINE[0]} m φ = {FULL_FINE[1]:g}°; refine: "
        + ", then ".join(steps)
        + "; solver: DP"
    )
    cold = NpzCache(enabled=False)
    rows: list[dict[str, Any]] = []
    for i in range(args.scenes):
        scene = random_scene(scene_seed(args.seed, i), args.objects)
        t1 = time.perf_counter()
        f = plan_scene(scene, "dp", lam=FULL_FINE[0], phi_deg=FULL_FINE[1], cache=cold)
        t2 = time.perf_counter()
        # Coarse and refine alternate, ``--repeats`` times each: per scene, the median wall
        # and CPU time of each (the full fine plan, 20x slower, runs once).
        times: dict[str, list[float]] = {"tc": [], "pc": [], "tr": [], "pr": []}
        for _ in range(args.repeats):
            p0, t0 = time.process_time(), time.perf_counter()
            c = plan_scene(scene, "dp", lam=COARSE[0], phi_deg=COARSE[1], cache=cold)
            times["tc"].append(time.perf_counter() - t0)
            times["pc"].append(time.process_time() - p0)
            p0, t0 = time.process_time(), time.perf_counter()
            r = refine_plan(
                scene,
                COARSE,
                fine,
                half_xy=args.half_xy,
                half_yaw_deg=args.half_yaw,
                via=via,
                polish=polish,
                fixed_fine=fixed_fine,
                near_fine=near_fine,
                method="dp",
                cache=cold,
            )
            times["tr"].append(time.perf_counter() - t0)
            times["pr"].append(time.process_time() - p0)
        assert r.plan.optimal and f.plan.optimal and c.plan.optimal
        row = {
            "coarse": c.plan.cost,
            "fine": f.plan.cost,
            "refine": r.plan.cost,
            "n": (len(c.plan.sequence), len(f.plan.sequence), len(r.plan.sequence)),
            "t_coarse": statistics.median(times["tc"]),
            "t_fine": t2 - t1,
            "t_refine": statistics.median(times["tr"]),
            "cpu_coarse": statistics.median(times["pc"]),
            "cpu_refine": statistics.median(times["pr"]),
            "levels": [v.plan.cost for v in r.via],
            "stage_s": [
                *(v.costs.seconds["total"] for v in r.via),
                r.costs.seconds["total"],
            ],
            "coarse_costs_s": c.costs.seconds["total"],
            "k": (len(c.costs.bases), len(f.costs.bases), len(r.costs.bases)),
        }
        rows.append(row)
        if args.verbose:
            print(
                f"scene {i:2d}: cost {row['coarse']:7.2f} / {row['fine']:7.2f} / "
                f"{row['refine']:7.2f} s, grasped {row['n']}, time {row['t_coarse']:.2f} / "
                f"{row['t_fine']:.2f} / {row['t_refine']:.2f} s, K {row['k']}",
                flush=True,
            )

    def mean(key: str) -> float:
        return statistics.fmean(r[key] for r in rows)

    def median(key: str) -> float:
        return float(statistics.median(r[key] for r in rows))

    same = sum(1 for r in rows if len(set(r["n"])) == 1)
    save_fine = mean("coarse") - mean("fine")
    save_refine = mean("coarse") - mean("refine")
    ratio = save_refine / save_fine if save_fine > 0 else float("nan")
    t_ratio = median("t_refine") / median("t_coarse")
    t_ratio_mean = mean("t_refine") / mean("t_coarse")
    print(
        f"mean cost: coarse {mean('coarse'):.3f} s, full fine {mean('fine'):.3f} s, "
        f"refine {mean('refine'):.3f} s ({same}/{len(rows)} scenes grasp as many objects in all "
        "three)"
    )
    print(
        f"mean saving over coarse: full fine {save_fine:.3f} s "
        f"({100 * save_fine / mean('coarse'):.2f} %), refine {save_refine:.3f} s "
        f"({100 * save_refine / mean('coarse'):.2f} %): refine gets {100 * ratio:.1f} % of it "
        f"(target >= 90 %); refine cheaper than full fine on "
        f"{sum(1 for r in rows if r['refine'] < r['fine'] - 1e-9)} scenes"
    )
    print(
        f"plan time (costs + DP; per scene the median of {args.repeats} runs), median over "
        f"the scenes: coarse {median('t_coarse'):.3f} s, full fine "
        f"{median('t_fine'):.3f} s, refine {median('t_refine'):.3f} s: refine / coarse = "
        f"{t_ratio:.2f} (target <= 3; ratio of means {t_ratio_mean:.2f}); K median "
        f"{statistics.median(r['k'][0] for r in rows):.0f} / "
        f"{statistics.median(r['k'][1] for r in rows):.0f} / "
        f"{statistics.median(r['k'][2] for r in rows):.0f}"
    )
    cpu_ratio = median("cpu_refine") / median("cpu_coarse")
    print(
        f"CPU time (all threads), median: coarse {median('cpu_coarse'):.3f} s, refine "
        f"{median('cpu_refine'):.3f} s: refine / coarse = {cpu_ratio:.2f} (less sensitive to "
        "other jobs on the machine than the wall time)"
    )
    for j in range(min(len(r["levels"]) for r in rows)):
        level = statistics.fmean(r["levels"][j] for r in rows)
        print(
            f"saving after level {j + 1} of the ladder: "
            f"{100 * (mean('coarse') - level) / save_fine:.1f} % of the full fine saving"
        )
    stages = [statistics.median(r["stage_s"][j] for r in rows) for j in range(len(via) + 1)]
    print(
        f"costs per stage (last repeat), median: coarse {median('coarse_costs_s'):.3f} s; "
        + ", ".join(f"level {j + 1} {t:.3f} s" for j, t in enumerate(stages[:-1]))
        + f", fine {stages[-1]:.3f} s; a one-pose stage (the fixed cost): "
        f"{1000 * one_pose_stage(fine):.1f} ms"
    )
    met = ratio >= 0.9 and t_ratio <= 3
    print("target met" if met else "target NOT met")


if __name__ == "__main__":
    main()
