"""Coarse-to-fine planning (``tableclear plan --refine``): plan on a coarse grid, then
resample finer grids only around the base poses of the best plan so far and solve again.

1. The coarse plan: :func:`~tableclear.pipeline.plan_scene` on the coarse grid (λ = 0.25 m,
   φ = 45° by default).
2. A ladder of finer levels (:data:`DEFAULT_VIA`), each solved on the costs of its grid inside
   boxes around the poses of the best plan so far (and of the previous level's plan when that
   one differs; :class:`~tableclear.reachability.grid.Region`, the ``region`` option of
   :func:`~tableclear.costs.problem.compute_costs`):

   * λ = 0.1 m, φ = 45° within ±0.2 m and ±90°: one wide look, for regroupings the coarse
     grid cannot express;
   * λ = 0.05 m, φ = 11.25°, then λ = 0.025 m, φ = 5.625°, each within the cell of the
     previous level's poses (± half its steps, and at least one step of its own).
3. The fine stage: λ = 0.0125 m, φ = 2.8125° (:data:`DEFAULT_FINE`) within the cell of the
   last level's poses, each box only for the objects the best plan grasps there
   (``fixed_fine``); solved by the same solver.

Every level also holds every earlier plan's own poses that lie on its grid. The fine steps
must divide the coarse ones (and every level's), so every earlier plan's poses are fine grid
poses in the fine region: the refined problem holds those plans' own actions (same grasps,
same pick times, navigation closed over more poses, so no slower), and with an exact solver
the refined plan never costs more than the coarse one, unless it grasps an object more (one
the coarse grid cannot reach but the fine region can). Should a solver with a time limit
return a worse plan anyway, the coarse plan is kept (:attr:`RefinedPlan.kept_coarse`).

The ladder was tuned on ``bench paper``'s 25 scenes against the full λ = 0.05 m grid
(``benchmarks/refine.py``, figures in ``docs/costs.md``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tableclear.costs.collisions import DEFAULT_MARGIN
from tableclear.costs.problem import compute_costs, to_problem
from tableclear.errors import UserInputError
from tableclear.pipeline import ScenePlan
from tableclear.planning import Plan, solve
from tableclear.planning.solve import DEFAULT_METHOD, Progress
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.candidates import Region, grid_problems
from tableclear.reachability.memo import PoseMemo
from tableclear.robot.model import RobotModel
from tableclear.scene.library import ObjectLibrary
from tableclear.scene.schema import Scene

DEFAULT_COARSE: tuple[float, float] = (0.25, 45.0)
"""Coarse grid: λ (m), φ (degrees)."""
DEFAULT_FINE: tuple[float, float] = (0.0125, 2.8125)
"""Fine grid: λ (m), φ (degrees)."""


@dataclass(frozen=True)
class Level:
    """A grid between coarse and fine: λ (m), φ (degrees), and the half-widths of the boxes
    around the previous plans' poses that it is sampled in (m, degrees). None: the cell of
    the previous stage's grid, half its step (and at least one step of this level)."""

    lam: float
    phi_deg: float
    half_xy: float | None = None
    half_yaw_deg: float | None = None
    fixed: bool = False
    """Each box only for the objects the best plan grasps from its centre (their grasps
    may change, the objects may not), instead of for every object in reach."""
    near: bool = False
    """Each box only for the grasps its centre's stage kept there: an object with actions at
    the centre is evaluated in the box with those actions' grasps alone (the fastest clear
    grasp and any faster blocked one); the others with all of theirs. A small box moves the
    pick times little, so a grasp dominated at its centre is rarely undominated in it."""

    def halves(self, prev: tuple[float, float]) -> tuple[float, float]:
        """The half-widths (m, degrees) after a stage on the grid ``prev`` (λ m, φ degrees)."""
        hx = max(prev[0] / 2, self.lam) if self.half_xy is None else self.half_xy
        hy = max(prev[1] / 2, self.phi_deg) if self.half_yaw_deg is None else self.half_yaw_deg
        return hx, hy


def polish_level(fine: tuple[float, float]) -> Level:
    """The pose polish for a fine grid: half its steps, within one fine step of each pose."""
    return Level(fine[0] / 2, fine[1] / 2, fine[0], fine[1])


POLISH = polish_level(DEFAULT_FINE)
"""The pose polish of :func:`refine_plan` for the default fine grid (``polish=POLISH``):
6.25 mm and 1.40625° steps within ±12.5 mm and ±2.8125° of each fine base pose, its objects
fixed."""
DEFAULT_VIA: tuple[Level, ...] = (
    Level(0.1, 45.0, 0.2, 90.0),
    Level(0.05, 11.25, near=True),
    Level(0.025, 5.625, near=True),
)
"""The default ladder between coarse and fine (see the module docstring)."""
_TOL = 1e-9


def _divides(fine: float, coarse: float) -> bool:
    r = coarse / fine
    return abs(r - round(r)) <= 1e-6 and round(r) >= 1


def refine_problems(
    coarse: tuple[float, float], fine: tuple[float, float], prefix: tuple[str, str] = ("", "")
) -> list[str]:
    """What is wrong with a coarse and a fine grid ``(λ m, φ degrees)``: each must be a valid
    grid, the fine one finer (no step larger, one smaller) and dividing the coarse one, so
    that every coarse grid pose is a fine one. ``prefix`` names the options in messages
    (e.g. ``("--lambda", "--fine-lambda")``); empty when both are valid."""
    names = [
        prefix[0] or "coarse lambda",
        prefix[0].replace("lambda", "phi") if prefix[0] else "coarse phi",
        prefix[1] or "fine lambda",
        prefix[1].replace("lambda", "phi") if prefix[1] else "fine phi",
    ]
    out = []
    for (lam, phi), (nl, np_) in ((coarse, names[:2]), (fine, names[2:])):
        for which, msg in grid_problems(lam, math.radians(phi)):
            out.append(f"{nl if which == 'lambda' else np_}: {msg}")
    if out:
        return out
    (cl, cp), (fl, fp) = coarse, fine
    if fl > cl + _TOL or fp > cp + _TOL or (abs(fl - cl) <= _TOL and abs(fp - cp) <= _TOL):
        out.append(
            f"{names[2]}/{names[3]}: the fine grid must be finer than the coarse one "
            f"({cl:g} m, {cp:g}°), got {fl:g} m, {fp:g}°"
        )
    for c, f, n, unit in ((cl, fl, names[2], "m"), (cp, fp, names[3], "°")):
        if not _divides(f, c):
            out.append(
                f"{n}: must divide the coarse step {c:g}{unit} into whole steps (so that the "
                f"coarse plan's poses are on the fine grid), got {f:g}{unit}"
            )
    return out


def better_or_equal(fine: Plan, coarse: Plan) -> bool:
    """Whether the fine plan is at least as good: it grasps more objects (the fine region can
    reach one the coarse grid does not), or as many for no more time (within 1e-9)."""
    nf, nc = len(fine.sequence), len(coarse.sequence)
    return nf > nc or (nf == nc and fine.cost <= coarse.cost * (1 + _TOL) + _TOL)


def on_grid(poses: Any, lam: float, phi_deg: float) -> bool:
    """Whether every pose (x, y, yaw rad) is a pose of the grid (λ m, φ degrees)."""
    for x, y, yaw in poses:
        for v, step in ((x, lam), (y, lam), (yaw, math.radians(phi_deg))):
            if abs(v / step - round(v / step)) > 1e-6:
                return False
    return True


def plan_boxes(
    sp: ScenePlan, half_xy: float, half_yaw_deg: float, fixed: bool = False, near: bool = False
) -> Region:
    """Boxes (half-widths m, degrees) around the distinct base poses of a plan's grasps:
    ``fixed``, each only for the scene objects the plan grasps from its centre
    (:attr:`Level.fixed`); ``near``, each only for the grasps of the plan's stage's actions
    at its centre, for the objects that have one there (:attr:`Level.near`)."""
    c, seq = sp.costs, sp.plan.sequence
    bases = list(dict.fromkeys(s.base for s in seq))
    hx, hy = float(half_xy), math.radians(half_yaw_deg)
    boxes = tuple(
        (float(c.bases[b][0]), float(c.bases[b][1]), float(c.bases[b][2]), hx, hy) for b in bases
    )
    objects = (
        tuple(tuple(sorted({c.object_rows[s.object] for s in seq if s.base == b})) for b in bases)
        if fixed
        else tuple(() for _ in bases)
    )
    if not near:
        return Region(boxes, objects if fixed else None)
    rows = np.asarray(c.object_rows, dtype=np.int64)[c.action_object]
    grasps = tuple(
        tuple(
            sorted({(int(rows[a]), c.action_grasp[a]) for a in np.flatnonzero(c.action_base == b)})
        )
        for b in bases
    )
    return Region(boxes, objects, grasps)


def usable_via(
    via: Sequence[Level], fine: tuple[float, float], coarse: tuple[float, float]
) -> list[Level]:
    """The intermediate levels that fit between ``coarse`` and ``fine``: coarser than the fine
    grid and divided by it (their plans' poses are fine grid poses), not coarser than the
    coarse grid; the others are skipped."""
    out = []
    for v in via:
        if grid_problems(v.lam, math.radians(v.phi_deg)):
            continue
        if not (_divides(fine[0], v.lam) and _divides(fine[1], v.phi_deg)):
            continue
        if (v.lam, v.phi_deg) == fine or v.lam > coarse[0] + _TOL or v.phi_deg > coarse[1] + _TOL:
            continue
        out.append(v)
    return out


@dataclass
class RefinedPlan(ScenePlan):
    """The refined plan (its costs, problem and plan are the fine stage's) with the coarse
    stage it started from.

    Attributes
    ----------
    coarse
        The coarse stage's plan.
    via
        The plans of the intermediate levels, in order (empty without).
    region
        The region the fine grid was sampled in.
    fine
        The fine grid (λ m, φ degrees).
    seconds
        Wall time, s: ``coarse_costs``, ``coarse_solve``, ``coarse`` (their sum),
        ``via_costs``, ``via_solve``, ``via`` (every intermediate level), ``fine_costs``,
        ``fine_solve``, ``fine`` and ``total``.
    fine_plan
        With ``polish``: the fine stage's plan before the polish (``seconds["polish"]`` its
        time); the returned costs, problem and plan are the polish stage's when it was no
        worse, else the fine stage's.
    kept_coarse
        The fine stage's plan was worse than the coarse one (a solver stopped by a time
        limit; see :func:`better_or_equal`): ``costs``, ``problem`` and ``plan`` are the
        coarse stage's.
    """

    coarse: ScenePlan | None = None
    via: list[ScenePlan] = field(default_factory=list)
    region: Region | None = None
    fine: tuple[float, float] = DEFAULT_FINE
    seconds: dict[str, float] = field(default_factory=dict)
    kept_coarse: bool = False
    fine_plan: ScenePlan | None = None

    @property
    def coarse_cost(self) -> float:
        """Execution cost of the coarse plan, s."""
        assert self.coarse is not None
        return self.coarse.plan.cost

    @property
    def saving(self) -> float:
        """Coarse cost minus refined cost, s."""
        return self.coarse_cost - self.plan.cost

    @property
    def saving_pct(self) -> float:
        """The saving in % of the coarse cost."""
        return 100.0 * self.saving / self.coarse_cost if self.coarse_cost > 0 else 0.0

    def to_json(self) -> dict[str, Any]:
        """:meth:`ScenePlan.to_json` with a ``refine`` block: grids, costs, times."""
        data = super().to_json()
        assert self.coarse is not None

        def grid(sp: ScenePlan) -> dict[str, float]:
            g = sp.costs.grid
            return {"lambda": g.lam, "phi_deg": math.degrees(g.phi), "cost": sp.plan.cost}

        data["refine"] = {
            "coarse": grid(self.coarse),
            "via": [grid(v) for v in self.via],
            "fine": {"lambda": self.fine[0], "phi_deg": self.fine[1], "cost": self.plan.cost},
            "coarse_cost": self.coarse_cost,
            "cost": self.plan.cost,
            "saving": self.saving,
            "kept_coarse": self.kept_coarse,
            "fine_cost": self.fine_plan.plan.cost if self.fine_plan else self.plan.cost,
            "region_boxes": len(self.region.boxes) if self.region else 0,
            "seconds": dict(self.seconds),
        }
        return data


def refine_plan(
    scene: Scene,
    coarse: tuple[float, float] = DEFAULT_COARSE,
    fine: tuple[float, float] = DEFAULT_FINE,
    half_xy: float | None = None,
    half_yaw_deg: float | None = None,
    via: Sequence[Level] = DEFAULT_VIA,
    polish: Level | None = None,
    fixed_fine: bool = True,
    near_fine: bool = True,
    method: str = DEFAULT_METHOD,
    robot: RobotModel | None = None,
    library: ObjectLibrary | None = None,
    time_limit: float | None = None,
    cache: NpzCache | None = None,
    object_collisions: bool = True,
    margin: float = DEFAULT_MARGIN,
    seed: int = 0,
    threads: int = 0,
    progress: Progress | None = None,
) -> RefinedPlan:
    """Plan on the ``coarse`` grid, then on finer grids around the best plan's poses.

    Parameters
    ----------
    scene
        A checked scene.
    coarse, fine
        The grids, (λ m, φ degrees); the fine steps must divide the coarse ones.
    half_xy, half_yaw_deg
        Half-widths of the fine box around each base pose of the best plan so far (and of
        the last level's, when that differs): m in x and in y, degrees in yaw. None: the
        cell of the last level's grid (:meth:`Level.halves`).
    via
        Intermediate levels, each sampled around the best plan's poses (and the previous
        level's plan's, when that differs); those that do not fit between ``coarse`` and
        ``fine`` are skipped (:func:`usable_via`); ``()``: straight from coarse to fine.
    polish
        A last, local stage (the optional pose polish; :data:`POLISH` is a good choice): a
        grid finer than the fine one (its steps must divide the fine steps), sampled within
        the level's half-widths of each base pose of the fine plan (:func:`polish_level`
        makes one for any fine grid), and there only for the
        objects that plan grasps from that pose (their grasps may change, the objects may
        not); every earlier plan's poses stay. Kept when no worse. None: no polish.
    fixed_fine
        The fine stage's boxes hold only the objects the best plan grasps from their centres
        (:attr:`Level.fixed`; the default: the levels before it already chose which
        objects go together, so it tests fewer picks for the same saving); False: every
        object in reach.
    near_fine
        The fine stage's boxes hold, for each object with actions at their centres in the
        last level, only those actions' grasps (:attr:`Level.near`; the default); False:
        every grasp.
    method, robot, library, time_limit, cache, object_collisions, margin, seed, threads, progress
        As in :func:`~tableclear.pipeline.plan_scene`, for every stage (``time_limit``: for
        each solve).

    Returns
    -------
    RefinedPlan
        The fine stage's plan (validating against its ``problem``), with the coarse and
        intermediate plans and the times of every stage. The fine region also holds the
        coarse plan's and every intermediate plan's own poses (zero-width boxes: fine grid
        poses), so with an exact solver the refined plan costs no more than any of them
        (unless it grasps more objects).

    Raises
    ------
    UserInputError
        For invalid grids or half-widths.
    """
    if problems := refine_problems(coarse, fine):
        raise UserInputError(*problems)
    for v in (*via, Level(*fine, half_xy, half_yaw_deg)):
        if v.half_xy is not None and not (math.isfinite(v.half_xy) and v.half_xy >= 0):
            raise UserInputError(f"half_xy must be a length >= 0 in m, got {v.half_xy!r}")
        if v.half_yaw_deg is not None and not (
            math.isfinite(v.half_yaw_deg) and v.half_yaw_deg >= 0
        ):
            raise UserInputError(f"half_yaw_deg must be an angle >= 0, got {v.half_yaw_deg!r}")
    if polish is not None and (
        problems := refine_problems(fine, (polish.lam, polish.phi_deg), ("fine", "polish"))
    ):
        raise UserInputError(*problems)
    opts: dict[str, Any] = {
        "method": method,
        "time_limit": time_limit,
        "seed": seed,
        "threads": threads,
        "progress": progress,
    }
    cost_opts: dict[str, Any] = {
        "library": library,
        "cache": cache,
        "object_collisions": object_collisions,
        "margin": margin,
    }
    # One memo for every stage: a (grasp, base pose) outcome found on one grid is not
    # evaluated again on the next (the earlier plans' poses, the boxes' centres).
    memo = PoseMemo()

    def stage(
        lam: float, phi_deg: float, region: Region | None, rob: RobotModel | None
    ) -> ScenePlan:
        costs = compute_costs(
            scene, robot=rob, lam=lam, phi_deg=phi_deg, region=region, memo=memo, **cost_opts
        )
        problem = to_problem(costs)
        return ScenePlan(scene, costs, problem, solve(problem, **opts))

    t0 = time.perf_counter()
    sp = stage(coarse[0], coarse[1], None, robot)
    t1 = time.perf_counter()
    seconds = {
        "coarse_costs": sp.costs.seconds.get("total", 0.0),
        "coarse_solve": t1 - t0 - sp.costs.seconds.get("total", 0.0),
        "coarse": t1 - t0,
    }
    rob = sp.costs.robot

    if not sp.steps:  # nothing to plan: the coarse stage is the answer
        later = ("via_costs", "via_solve", "via", "fine_costs", "fine_solve", "fine")
        seconds.update(dict.fromkeys(later, 0.0), total=t1 - t0)
        return RefinedPlan(sp.scene, sp.costs, sp.problem, sp.plan, sp, [], None, fine, seconds)
    # Each level samples boxes around the best plan so far (and the last level's plan when
    # that differs), plus every earlier plan's own poses that are poses of its grid.
    plans, best, last = [sp], sp, sp

    def region_for(level: Level, prev_grid: tuple[float, float]) -> Region:
        hx, hy = level.halves(prev_grid)
        region = plan_boxes(best, hx, hy, level.fixed, level.near)
        if last is not best and not level.fixed:
            region = region | plan_boxes(last, hx, hy, near=level.near)
        return region | earlier_poses(plans, level.lam, level.phi_deg)

    def advance(new: ScenePlan) -> None:
        nonlocal best, last
        plans.append(new)
        last = new
        if not better_or_equal(best.plan, new.plan):
            best = new

    vias: list[ScenePlan] = []
    grid = coarse
    for v in usable_via(via, fine, coarse):
        vias.append(stage(v.lam, v.phi_deg, region_for(v, grid), rob))
        advance(vias[-1])
        grid = (v.lam, v.phi_deg)
    t2 = time.perf_counter()
    via_costs = sum(v.costs.seconds.get("total", 0.0) for v in vias)
    region = region_for(Level(fine[0], fine[1], half_xy, half_yaw_deg, fixed_fine, near_fine), grid)
    t_costs = time.perf_counter()
    out = stage(fine[0], fine[1], region, rob)
    t3 = time.perf_counter()
    fine_costs = out.costs.seconds.get("total", 0.0)
    seconds.update(
        via_costs=via_costs,
        via_solve=t2 - t1 - via_costs,
        via=t2 - t1,
        fine_costs=fine_costs,
        fine_solve=t3 - t_costs - fine_costs,
        fine=t3 - t2,
        total=t3 - t0,
    )
    if not better_or_equal(out.plan, sp.plan):
        return RefinedPlan(
            sp.scene, sp.costs, sp.problem, sp.plan, sp, vias, region, fine, seconds, True
        )
    fine_plan: ScenePlan | None = None
    if polish is not None:
        # Each base pose of the fine plan moves within the polish box with the objects
        # grasped from it; every earlier plan's poses stay (for every object).
        fine_plan = out
        plans.append(out)
        region = polish_region(out, polish) | earlier_poses(plans, polish.lam, polish.phi_deg)
        moved = stage(polish.lam, polish.phi_deg, region, rob)
        if better_or_equal(moved.plan, out.plan):
            out = moved
        seconds["polish"] = time.perf_counter() - t3
        seconds["total"] = time.perf_counter() - t0
    return RefinedPlan(
        scene,
        out.costs,
        out.problem,
        out.plan,
        sp,
        vias,
        region,
        fine,
        seconds,
        fine_plan=fine_plan,
    )


def earlier_poses(plans: Sequence[ScenePlan], lam: float, phi_deg: float) -> Region:
    """Zero-width boxes at the base poses of ``plans`` that are poses of the grid
    (λ m, φ degrees), for every object."""
    poses = [s.base for sp in plans for s in sp.steps]
    return Region.around([p for p in dict.fromkeys(poses) if on_grid([p], lam, phi_deg)], 0.0, 0.0)


def polish_region(sp: ScenePlan, polish: Level) -> Region:
    """Boxes (``polish`` half-widths) around a plan's base poses, each for the scene objects
    the plan grasps from that pose only (with ``polish.near``, also :attr:`Level.near`)."""
    hx, hy = polish.halves((polish.lam, polish.phi_deg))
    return plan_boxes(sp, hx, hy, fixed=True, near=polish.near)
