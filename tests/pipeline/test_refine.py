"""Coarse-to-fine planning (``refine_plan``): valid, never costlier than the coarse plan, and
equal to the optimum of the plain pipeline's fine problem restricted to the same region."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tableclear import check_plan, compute_costs, random_scene
from tableclear.costs.collisions import settle_unreachable
from tableclear.costs.navigation import NavWorld
from tableclear.costs.stages import navigation_stage
from tableclear.errors import UserInputError
from tableclear.experiments.paper import scene_seed
from tableclear.planning import Action, Problem, solve
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.candidates import GridSpec, Region
from tableclear.refine import (
    DEFAULT_FINE,
    DEFAULT_VIA,
    POLISH,
    Level,
    on_grid,
    plan_boxes,
    polish_level,
    polish_region,
    refine_plan,
    refine_problems,
    usable_via,
)
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import RobotStart, Room, Scene, SceneObject, Table

# A "fine" grid light enough for the oracles (the whole grid's problem, about 1000 base poses,
# is min-plus closed like the refined problem, so that closure cannot favour either).
LIGHT = (0.125, 22.5)
TOL = 1e-6


def _no_worse(fine: float, n_fine: int, coarse: float, n_coarse: int) -> bool:
    return n_fine > n_coarse or (n_fine == n_coarse and fine <= coarse + TOL)


def test_region_boxes_hold_their_grid_poses() -> None:
    grid = GridSpec(0.05, math.radians(11.25))
    region = Region.around([(0.5, -0.25, math.radians(45))], 0.1, math.radians(22.5))
    idx = region.indices(grid)
    assert len(idx) == 5 * 5 * 5  # x, y: -0.1 .. 0.1 by 0.05; yaw: 22.5° .. 67.5° by 11.25°
    assert region.contains(grid.pose(idx[:, 0], idx[:, 1], idx[:, 2])).all()
    # A zero-width box is its centre alone; yaw wraps around.
    point = Region.around([(0.25, 0.75, -math.pi / 4)], 0.0, 0.0)
    (only,) = point.indices(grid)
    np.testing.assert_allclose(grid.pose(*only[:, None]), [[0.25, 0.75, 7 * math.pi / 4]])
    assert len((region | point).indices(grid)) == len(idx) + 1
    with pytest.raises(UserInputError):
        Region.around([(0, 0, 0)], -0.1, 0.0)


def test_grid_checks() -> None:
    assert refine_problems((0.25, 45), (0.05, 11.25)) == []
    assert refine_problems((0.25, 45), LIGHT) == []
    for fine in ((0.5, 11.25), (0.25, 45), (0.07, 11.25), (0.05, 30), (0, 11.25), (0.05, -1)):
        assert refine_problems((0.25, 45), fine), fine
    # The default intermediate level (0.1 m) does not fit a 0.125 m fine grid: skipped.
    assert usable_via([Level(0.1, 22.5, 0.3, 45)], LIGHT, (0.25, 45)) == []
    assert usable_via([Level(0.1, 22.5, 0.3, 45)], (0.05, 11.25), (0.25, 45))
    with pytest.raises(UserInputError):
        refine_plan(random_scene(0, 2), fine=(0.07, 11.25))


@pytest.mark.parametrize("index", [0, 1, 2])
def test_refined_plan_validates_and_is_never_costlier(index: int) -> None:
    """Default grids (0.25 m, 45° -> the ladder -> DEFAULT_FINE) on bench paper scenes."""
    scene = random_scene(scene_seed(0, index), 5)
    rp = refine_plan(scene, method="dp")
    assert rp.coarse is not None and not rp.kept_coarse
    check_plan(rp.problem, rp.plan)
    assert rp.plan.optimal
    assert rp.costs.grid == GridSpec(DEFAULT_FINE[0], math.radians(DEFAULT_FINE[1]))
    assert [(v.costs.grid.lam, v.costs.grid.phi) for v in rp.via] == [
        (v.lam, math.radians(v.phi_deg)) for v in DEFAULT_VIA
    ]
    coarse = rp.coarse.plan
    assert _no_worse(rp.plan.cost, len(rp.plan.sequence), coarse.cost, len(coarse.sequence))
    earlier = [rp.coarse]
    for v in rp.via:
        assert _no_worse(rp.plan.cost, len(rp.plan.sequence), v.plan.cost, len(v.plan.sequence))
        # A level holds every earlier plan's poses that are poses of its grid: no worse than
        # those plans.
        g = v.costs.grid
        for e in earlier:
            if on_grid([s.base for s in e.steps], g.lam, math.degrees(g.phi)):
                n, ne = len(v.plan.sequence), len(e.plan.sequence)
                assert _no_worse(v.plan.cost, n, e.plan.cost, ne)
        earlier.append(v)
    # The coarse plan's poses are fine grid poses, and base poses of the refined problem.
    used = [s.base for s in rp.coarse.steps]
    assert on_grid(used, *DEFAULT_FINE)
    for b in used:
        assert np.min(np.abs(rp.costs.bases - np.array(b)).max(axis=1)) < 1e-9
    assert rp.seconds["total"] >= rp.seconds["coarse"] + rp.seconds["fine"] - 1e-9
    data = rp.to_json()["refine"]
    assert data["coarse_cost"] == coarse.cost and data["cost"] == rp.plan.cost


def _region_oracle(scene: object, region: Region, fine: tuple[float, float]) -> Problem:
    """The plain pipeline's fine problem (no region) with the base poses outside ``region``
    dropped after the reduce stage, settled again, and navigation recomputed on the rest."""
    full = compute_costs(scene, lam=fine[0], phi_deg=fine[1])  # type: ignore[arg-type]
    # Each action's pose must lie in a box that holds its object (boxes may hold only some).
    rows = np.asarray(full.object_rows)[full.action_object]
    keep = np.array(
        [
            region.for_object(int(r)).contains(full.bases[b][None])[0]
            for r, b in zip(rows, full.action_base, strict=True)
        ],
        dtype=bool,
    )
    n = len(full.object_rows)
    hits = np.zeros((len(full.action_time), n), dtype=bool)
    for a, bl in enumerate(full.action_blockers):
        hits[a, list(bl)] = True
    alive = np.flatnonzero(keep)
    alive = alive[settle_unreachable(full.action_object[alive], hits[alive], n)]
    objects = np.unique(full.action_object[alive])
    used = np.unique(full.action_base[alive])
    obj_of = {int(o): i for i, o in enumerate(objects)}
    base_of = {int(b): i for i, b in enumerate(used)}
    world = NavWorld.of(full.scene, full.robot)
    nav, start_nav, _, _ = navigation_stage(full.scene, world, full.bases[used], None, [])
    actions = [
        Action(
            obj_of[int(full.action_object[a])],
            base_of[int(full.action_base[a])],
            float(full.action_time[a]),
            blockers=tuple(obj_of[b] for b in full.action_blockers[a]),
        )
        for a in alive
    ]
    return Problem(
        len(objects), len(used), start_nav, nav, actions, extra={"bases": full.bases[used]}
    )


@pytest.mark.parametrize("seed", [1, 4])
def test_refined_plan_is_the_regions_optimum_and_never_beats_the_full_fine_grid(
    seed: int,
) -> None:
    scene = random_scene(seed, 3)
    rp = refine_plan(scene, fine=LIGHT, method="dp")
    assert rp.region is not None and not rp.via  # the 0.1 m level does not fit: skipped
    check_plan(rp.problem, rp.plan)
    oracle = _region_oracle(scene, rp.region, LIGHT)
    # Same base poses, same optimum.
    mine = rp.costs.bases[np.lexsort(rp.costs.bases.T[::-1])]
    theirs = np.asarray(oracle.extra["bases"])
    theirs = theirs[np.lexsort(theirs.T[::-1])]
    np.testing.assert_allclose(mine, theirs, atol=1e-12)
    best = solve(oracle, method="dp")
    assert best.optimal and rp.plan.optimal
    assert len(best.sequence) == len(rp.plan.sequence)
    assert rp.plan.cost == pytest.approx(best.cost, abs=TOL)
    # The whole fine grid can only do better (with its navigation closed too).
    full = compute_costs(scene, lam=LIGHT[0], phi_deg=LIGHT[1], close_nav=True)
    assert full.nav_closed and rp.costs.nav_closed
    from tableclear.costs.problem import to_problem

    whole = solve(to_problem(full), method="dp")
    assert len(whole.sequence) >= len(rp.plan.sequence)
    if len(whole.sequence) == len(rp.plan.sequence):
        assert whole.cost <= rp.plan.cost + TOL
    coarse = rp.coarse
    assert coarse is not None
    n, nc = len(rp.plan.sequence), len(coarse.plan.sequence)
    assert _no_worse(rp.plan.cost, n, coarse.plan.cost, nc)


def test_region_objects_restrict_each_box() -> None:
    a = Region.around([(0.0, 0.0, 0.0)], 0.1, 0.0)
    b = Region(((1.0, 0.0, 0.0, 0.1, 0.0),), ((2,),))
    both = a | b
    assert both.object_sets == [(), (2,)]
    assert both.for_object(2).boxes == both.boxes
    assert both.for_object(0).boxes == a.boxes
    with pytest.raises(ValueError, match="one entry per box"):
        Region(a.boxes, ())


def test_polish_moves_poses_with_their_objects_and_is_never_worse() -> None:
    scene = random_scene(scene_seed(0, 4), 5)
    rp = refine_plan(scene, method="dp", polish=POLISH)
    assert rp.fine_plan is not None and rp.coarse is not None
    check_plan(rp.problem, rp.plan)
    fine = rp.fine_plan.plan
    assert _no_worse(rp.plan.cost, len(rp.plan.sequence), fine.cost, len(fine.sequence))
    assert _no_worse(
        rp.plan.cost, len(rp.plan.sequence), rp.coarse_cost, len(rp.coarse.plan.sequence)
    )
    # Every action of the polished problem is at a pose of an earlier plan, or in a box of
    # the fine plan's pose that grasps that object.
    region = polish_region(rp.fine_plan, POLISH)
    earlier = plan_boxes(rp.fine_plan, 0, 0) | plan_boxes(rp.coarse, 0, 0)
    for v in rp.via:
        earlier = earlier | plan_boxes(v, 0, 0)
    costs = rp.costs
    for a in range(len(costs.action_time)):
        pose = costs.bases[costs.action_base[a]][None]
        row = costs.object_rows[costs.action_object[a]]
        assert earlier.contains(pose)[0] or region.for_object(row).contains(pose)[0]
    with pytest.raises(UserInputError):
        refine_plan(scene, polish=Level(0.03, 2.8125, 0.02, 2.8125))


def test_levels_take_the_previous_cell_unless_told() -> None:
    assert Level(0.05, 11.25).halves((0.1, 45.0)) == (0.05, 22.5)
    assert Level(0.05, 11.25).halves((0.06, 12.0)) == (0.05, 11.25)  # at least one step
    assert Level(0.05, 11.25, 0.2, 90.0).halves((0.1, 45.0)) == (0.2, 90.0)
    assert polish_level((0.05, 11.25)) == Level(0.025, 5.625, 0.05, 11.25)
    for fine in ((0.05, 11.25), DEFAULT_FINE, (0.125, 22.5)):
        p = polish_level(fine)
        assert not refine_problems(fine, (p.lam, p.phi_deg))
    with pytest.raises(UserInputError, match="half_xy"):
        refine_plan(random_scene(0, 2), via=[Level(0.05, 11.25, -1.0)])


def test_region_grasps_restrict_a_box_as_a_library_without_the_other_grasps() -> None:
    """A box limited to some grasps of some objects (``Region.grasps``, the ladder's ``near``
    levels) gives the costs of the same box, unrestricted, for a library whose classes lack
    the other grasps (each restricted object its own class)."""
    scene = random_scene(scene_seed(0, 1), 5)
    cold = NpzCache(enabled=False)
    coarse = compute_costs(scene, lam=0.25, phi_deg=45, cache=cold)
    rows = np.asarray(coarse.object_rows)[coarse.action_object]
    # The base pose with actions of the most objects, and the grasps of its actions.
    b = max(range(len(coarse.bases)), key=lambda k: len(set(rows[coarse.action_base == k])))
    allowed = tuple(
        sorted(
            {
                (int(rows[a]), coarse.action_grasp[a])
                for a in np.flatnonzero(coarse.action_base == b)
            }
        )
    )
    assert len({n for n, _ in allowed}) >= 2
    box = (*(float(v) for v in coarse.bases[b]), 0.05, math.radians(22.5))
    got = compute_costs(
        scene, lam=0.05, phi_deg=11.25, region=Region((box,), ((),), (allowed,)), cache=cold
    )
    lib = default_library()
    classes = dict(lib.classes)
    objects = list(scene.objects)
    for n in sorted({n for n, _ in allowed}):
        cls = lib[objects[n].class_name]
        mine = {g for m, g in allowed if m == n}
        name = f"{cls.name}-only-{n}"
        classes[name] = replace(
            cls, name=name, grasps=tuple(g for g in cls.grasps if g.name in mine)
        )
        objects[n] = objects[n].model_copy(update={"class_name": name})
    fewer = ObjectLibrary(classes, lib.gripper_stroke)
    want = compute_costs(
        scene.model_copy(update={"objects": objects}),
        library=fewer,
        lam=0.05,
        phi_deg=11.25,
        region=Region((box,)),
        cache=cold,
    )
    np.testing.assert_allclose(got.bases, want.bases, atol=1e-12)
    assert got.action_grasp == want.action_grasp
    np.testing.assert_array_equal(got.action_object, want.action_object)
    np.testing.assert_array_equal(got.action_base, want.action_base)
    np.testing.assert_allclose(got.action_time, want.action_time, atol=1e-12)
    assert got.action_blockers == want.action_blockers
    # The restriction bites: without it the box has actions with the other grasps.
    free = compute_costs(scene, lam=0.05, phi_deg=11.25, region=Region((box,)), cache=cold)
    free_rows = np.asarray(free.object_rows)[free.action_object]
    listed = {n for n, _ in allowed}
    assert any(
        int(n) in listed and (int(n), g) not in allowed
        for n, g in zip(free_rows, free.action_grasp, strict=True)
    )


def test_region_grasps_per_box_and_their_union() -> None:
    a = Region(((0.0, 0.0, 0.0, 0.1, 0.0),), ((),), (((1, "top"), (2, "side")),))
    b = Region.around([(1.0, 0.0, 0.0)], 0.0, 0.0)
    both = a | b
    assert both.per_box == "grasps" and both.grasp_sets == [((1, "top"), (2, "side")), ()]
    assert both.for_grasp(1, "top").boxes == both.boxes
    assert both.for_grasp(1, "side").boxes == b.boxes  # object 1 limited to "top" in box a
    assert both.for_grasp(0, "side").boxes == both.boxes  # object 0 not listed: every grasp
    assert both.for_object(1).boxes == both.boxes
    with pytest.raises(ValueError, match="one entry per box"):
        Region(a.boxes, None, ())
    with pytest.raises(ValueError, match="per-box grasps"):
        both.key()


def test_near_levels_keep_the_earlier_plans_and_only_their_centres_grasps() -> None:
    """With the default ladder (levels 2, 3 and the fine stage ``near``), every action of the
    fine problem is at an earlier plan's pose, or has a grasp that the last level kept at the
    centre of a box holding it."""
    scene = random_scene(scene_seed(0, 2), 5)
    rp = refine_plan(scene, method="dp", cache=NpzCache(enabled=False))
    assert rp.region is not None and rp.region.per_box == "grasps"
    check_plan(rp.problem, rp.plan)
    c = rp.costs
    rows = np.asarray(c.object_rows)[c.action_object]
    for a in range(len(c.action_time)):
        pose = c.bases[c.action_base[a]][None]
        assert rp.region.for_grasp(int(rows[a]), c.action_grasp[a]).contains(pose)[0]


def test_nothing_reachable_returns_the_coarse_stage() -> None:
    """A mug in the middle of a 3 m x 2 m table: nothing to plan, no finer stage is run."""
    mug = SceneObject.model_validate(
        {"id": "far", "class": "025_mug", "position": (0, 0, 0.75), "orientation": (0, 0, 0, 1)}
    )
    scene = Scene.from_v1(
        Table(pose=(0.0, 0.0, 0.0), size=(3.0, 2.0, 0.75)),
        [mug],
        RobotStart(start=(1.7, 1.2, 0.0)),
        Room(bounds=[(-3.5, -3.0), (3.5, -3.0), (3.5, 3.0), (-3.5, 3.0)]),
    )
    rp = refine_plan(scene, method="dp", cache=NpzCache(enabled=False))
    assert rp.coarse is not None and rp.plan is rp.coarse.plan and not rp.plan.sequence
    assert rp.via == [] and rp.region is None and not rp.costs.objects[0].reachable
    assert rp.seconds["fine"] == rp.seconds["via"] == 0.0
    assert rp.seconds["total"] == rp.seconds["coarse"]
    assert rp.to_json()["refine"]["region_boxes"] == 0
