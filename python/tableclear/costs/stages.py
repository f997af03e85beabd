"""The stages of the cost computation, in the order :func:`~tableclear.costs.problem.compute_costs`
runs them: reachability (candidate base poses per grasp, each against its own table, cached),
filters (room, every table and obstacle, navigability), actions (every candidate pick),
collisions (whole pick motions: exclusions by the other tables and the obstacles below their
heights, blockers, :mod:`tableclear.costs.collisions`), reduce (the undominated actions per
object and base pose) and navigation (travel times among the bases, the start and the
drop-offs).

Between stages the candidates travel as :class:`_Rows`, parallel arrays with one row per
(object, grasp, base pose).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely

from tableclear import _core
from tableclear.costs.collisions import (
    PickMotions,
    check_motions,
    object_margins,
    pareto_reduce,
    settle_unreachable,
)
from tableclear.costs.navigation import NavWorld, navigation_costs
from tableclear.errors import UserInputError
from tableclear.geometry import FloatArray, IntArray
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.candidates import (
    GraspCandidates,
    GridSpec,
    Region,
    grasp_candidates_on_tables,
)
from tableclear.reachability.memo import PoseMemo
from tableclear.reachability.objects import (
    ObjectObstacles,
    PickChecker,
    grasp_payload,
    scene_boxes,
)
from tableclear.robot.model import RobotModel
from tableclear.scene.library import ObjectLibrary
from tableclear.scene.schema import Dropoff, Scene

NAV_CLOSURE_MAX = 1000
"""Largest K for which the navigation matrix gets its min-plus closure (O(K^3))."""


def _footprints_clear(scene: Scene, robot: RobotModel, poses: FloatArray) -> npt.NDArray[np.bool_]:
    """Footprints inside the room and clear of every table and every obstacle, whatever its
    height (the reachability stage only knew the grasp's own table)."""
    b = robot.base
    hx, hy = b.length / 2, b.width / 2
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    wx = poses[:, None, 0] + c[:, None] * local[:, 0] - s[:, None] * local[:, 1]
    wy = poses[:, None, 1] + s[:, None] * local[:, 0] + c[:, None] * local[:, 1]
    rects = shapely.polygons(np.stack([wx, wy], axis=-1))
    ok = np.ones(len(poses), dtype=bool)
    room = scene.room.bounds_polygon() if scene.room is not None else None
    if room is not None:
        ok &= shapely.covered_by(rects, room)
    others = scene.tables if len(scene.tables) > 1 else []  # one table: already done
    for o in [*(t.polygon() for t in others), *(ob.shape() for ob in scene.obstacles)]:
        ok &= ~shapely.intersects(rects, o)
    out: npt.NDArray[np.bool_] = ok
    return out


@dataclass(frozen=True)
class _Reach:
    """Output of the reachability stage: every (object, grasp) pose and its candidates."""

    owners: list[tuple[int, str]]  # (scene object row, grasp name) per grasp pose
    T_world_tcps: list[FloatArray]
    cands: list[GraspCandidates]
    table_of: IntArray  # (M,) index into scene.tables of each scene object's table


@dataclass(frozen=True)
class _Poses:
    """Output of the filter stage: the distinct candidate base poses and which survive."""

    index: IntArray  # (U, 3) grid indices
    pose: FloatArray  # (U, 3) x, y, yaw
    inverse: IntArray  # candidate row (all grasps, concatenated) -> distinct pose
    ok: npt.NDArray[np.bool_]  # (U,) footprint clear, dockable, connected to the start
    world: NavWorld


@dataclass
class _Rows:
    """Candidate actions (object, grasp, base pose) as parallel arrays, one row each."""

    obj: IntArray  # scene object row
    uid: IntArray  # distinct base pose
    src: IntArray  # grasp pose index (into _Reach.cands)
    row: IntArray  # row in that grasp's candidates
    time: FloatArray
    hits: npt.NDArray[np.bool_]  # (R, M) scene objects the pick's motion hits

    def take(self, sel: npt.NDArray[np.intp] | npt.NDArray[np.bool_]) -> _Rows:
        return _Rows(
            self.obj[sel],
            self.uid[sel],
            self.src[sel],
            self.row[sel],
            self.time[sel],
            self.hits[sel],
        )


def reachability_stage(
    scene: Scene,
    robot: RobotModel,
    library: ObjectLibrary,
    grid: GridSpec,
    cache: NpzCache,
    sweep: bool = False,
    region: Region | None = None,
    memo: PoseMemo | None = None,
) -> _Reach:
    """Candidate base poses of every (object, grasp), evaluated together per table (one batch
    IK per stage, cached per grasp), each against its object's own table block; ``sweep``:
    the branch kept per base pose is the fastest whose whole pick clears that table, the base
    and the arm itself; ``region``: only the grid poses in it are candidates (the poses
    outside are never evaluated, which is what makes a fine grid cheap around a few poses);
    ``memo``: outcomes per (grasp, base pose) shared with other grids (:class:`PoseMemo`)."""
    owners: list[tuple[int, str]] = []
    T_world_tcps: list[FloatArray] = []
    payloads = []
    on: list[int] = []
    table_of = np.array([scene.table_index(o) for o in scene.objects], dtype=np.int64)
    for n, obj in enumerate(scene.objects):
        cls = library[obj.class_name]
        T_world_object = obj.T_world_object
        for g in cls.grasps:
            owners.append((n, g.name))
            T_world_tcps.append(T_world_object @ g.T_object_tcp)
            payloads.append(grasp_payload(cls, g.T_object_tcp, robot, library.gripper_stroke))
            on.append(int(table_of[n]))
    # Per-box objects or grasps: each grasp is evaluated in its own part of the region, all in
    # one batch per table.
    parts: list[Region] | None = (
        [region.for_grasp(n, g) for n, g in owners]
        if region is not None and region.per_box is not None
        else None
    )
    cands: list[GraspCandidates] = [GraspCandidates.empty() for _ in owners]
    live = [i for i in range(len(owners)) if parts is None or parts[i].boxes]
    got = grasp_candidates_on_tables(
        robot,
        scene.tables,
        [on[i] for i in live],
        grid,
        [T_world_tcps[i] for i in live],
        cache,
        sweep=sweep,
        payloads=[payloads[i] for i in live],
        region=region if parts is None else None,
        regions=None if parts is None else [parts[i] for i in live],
        memo=memo,
    )
    for i, c in zip(live, got, strict=True):
        cands[i] = c
    return _Reach(owners, T_world_tcps, cands, table_of)


def filter_stage(
    scene: Scene, robot: RobotModel, grid: GridSpec, reach: _Reach, warnings: list[str]
) -> _Poses:
    """The scene's filters on the distinct base poses: room, every table and obstacle,
    navigability from the start. Objects left with base poses that are all cut off from the
    start are named in ``warnings``."""
    cands = reach.cands
    all_idx = np.vstack([c.index for c in cands]) if cands else np.zeros((0, 3), dtype=np.int64)
    uniq, inverse = np.unique(all_idx, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    poses = grid.pose(uniq[:, 0], uniq[:, 1], uniq[:, 2])
    ok = _footprints_clear(scene, robot, poses)
    world = NavWorld.of(scene, robot)
    if ok.any():
        dock, _, nav_ok = world.docking(poses[ok])
        start = np.asarray(scene.robot.start, dtype=np.float64)
        start_dock, _, start_ok = world.docking(start[None])
        home = start_dock[0] if start_ok[0] else world.nearest_free(start[:2])[0]
        cut_off = nav_ok & ~world.connected(dock, home)
        if cut_off.any():
            warnings.append(
                f"{int(cut_off.sum())} candidate base poses cannot be driven to from the start "
                "pose (obstacles cut them off) and were dropped"
            )
        driveable = ok.copy()
        driveable[np.flatnonzero(ok)[~nav_ok]] = False
        ok[np.flatnonzero(ok)[~nav_ok | cut_off]] = False
        sizes = [len(c.time) for c in cands]
        obj = np.repeat(np.array([o for o, _ in reach.owners], dtype=np.int64), sizes)
        lost = sorted(set(obj[driveable[inverse]].tolist()) - set(obj[ok[inverse]].tolist()))
        if lost:
            warnings.append(
                "cut off from the start pose (every base pose that reaches them is on another "
                "piece of free floor): " + ", ".join(scene.objects[n].id for n in lost)
            )
    return _Poses(uniq, poses, inverse, ok, world)


def action_stage(reach: _Reach, poses: _Poses, num_objects: int) -> _Rows:
    """Every candidate action on a surviving base pose, ordered by object, base pose and
    pick time (so the first row of an (object, base pose) run is its fastest grasp)."""
    cands = reach.cands
    sizes = np.array([len(c.time) for c in cands], dtype=np.int64)
    rows = _Rows(
        obj=np.repeat(np.array([o for o, _ in reach.owners], dtype=np.int64), sizes),
        uid=poses.inverse.astype(np.int64),
        src=np.repeat(np.arange(len(cands), dtype=np.int64), sizes),
        row=np.concatenate([np.arange(n, dtype=np.int64) for n in sizes])
        if len(cands)
        else np.zeros(0, dtype=np.int64),
        time=np.concatenate([c.time for c in cands]) if cands else np.zeros(0),
        hits=np.zeros((int(sizes.sum()), num_objects), dtype=bool),
    )
    rows = rows.take(poses.ok[rows.uid])
    return rows.take(np.lexsort((rows.time, rows.uid, rows.obj)))


def collision_stage(
    scene: Scene,
    robot: RobotModel,
    library: ObjectLibrary,
    reach: _Reach,
    poses: _Poses,
    rows: _Rows,
    margin: float,
    resolution: float,
) -> tuple[_Rows, dict[str, Any]]:
    """Candidate picks' whole motions against the other objects grown by ``margin`` and their
    position uncertainty (its blockers), and against the other tables and the obstacles below
    their heights (which exclude the pick); see :mod:`tableclear.costs.collisions`. The
    object's own table, the base and the arm itself were swept by the reachability stage
    (``sweep``, with the same closed fingers and carried object), which kept only picks that
    clear them.

    Rows come sorted by (object, base pose, pick time). Per (object, base pose) they are
    checked fastest first, in rounds of one batch each, until one is free of blockers: every
    slower row there is dominated by it (the reduce stage would drop it), so it is never
    checked. The rows returned are the checked ones that are not excluded.
    """
    checker = PickChecker(robot, resolution=resolution, robot_checks=False)
    obstacles = ObjectObstacles.from_scene(scene, library, object_margins(scene, margin))
    n = len(rows.obj)
    key = np.column_stack([rows.obj, rows.uid])
    first = np.r_[True, np.any(key[1:] != key[:-1], axis=1)] if n else np.zeros(0, dtype=bool)
    starts = np.flatnonzero(first)
    ends = np.r_[starts[1:], n].astype(np.int64)
    seen = np.zeros(n, dtype=bool)
    excluded = np.zeros(n, dtype=np.uint8)
    hits = np.zeros((n, len(obstacles)), dtype=bool)
    cursor, stop = starts.astype(np.int64), ends
    configs = 0
    # Per table, the fixed boxes its picks are checked against: the other tables and every
    # obstacle (none in a one-table scene without obstacles: its table was swept).
    fixed = [scene_boxes(scene, skip_table=t) for t in range(len(scene.tables))]
    table_of = reach.table_of
    while len(cursor):
        done = np.zeros(len(cursor), dtype=bool)
        on = table_of[rows.obj[cursor]]
        for t in np.unique(on):
            part = np.flatnonzero(on == t)
            cur = cursor[part]
            motions = PickMotions.of_rows(
                robot,
                scene,
                library,
                reach.cands,
                reach.owners,
                poses.pose[rows.uid[cur]],
                rows.obj[cur],
                rows.src[cur],
                rows.row[cur],
            )
            res = check_motions(checker, scene, library, motions, obstacles, fixed=fixed[t])
            seen[cur] = True
            excluded[cur], hits[cur] = res.excluded, res.hits
            configs += res.configs_checked
            done[part] = (res.excluded == 0) & ~res.hits.any(axis=1)
        nxt = cursor + 1
        go = ~done & (nxt < stop)
        cursor, stop = nxt[go], stop[go]
    rows.hits = hits
    info = {
        "objects": True,
        "margin": margin,
        "resolution": resolution,
        "picks_checked": int(seen.sum()),
        "configs_checked": configs,
        "excluded": int((seen & (excluded != 0)).sum()),
    }
    return rows.take(seen & (excluded == 0)), info


def reduce_stage(rows: _Rows, num_objects: int) -> _Rows:
    """At each (object, base pose), the grasps that no faster grasp there dominates: one
    with a subset of its blockers (without blockers, just the fastest grasp); then the
    actions blocked by an object that has no action left are dropped, until none is."""
    key = rows.obj * (int(rows.uid.max()) + 1 if len(rows.uid) else 1) + rows.uid
    rows = rows.take(pareto_reduce(key, rows.time, rows.hits))
    return rows.take(settle_unreachable(rows.obj, rows.hits, num_objects))


def unreachable_reason(
    reach: _Reach, n: int, surviving: int, before_collisions: _Rows, scene: Scene
) -> str:
    """Why scene object ``n`` has no action (empty when it has one)."""
    if surviving:
        return ""
    mine = before_collisions.obj == n
    if mine.any():
        hit = before_collisions.hits[mine]
        if not hit.any():
            return (
                "every motion that reaches it hits "
                + (
                    "the table"
                    if len(scene.tables) == 1 and not scene.obstacles
                    else "a table, an obstacle"
                )
                + ", the mobile base or the arm itself"
            )
        common = np.flatnonzero(hit.all(axis=0))
        names = ", ".join(
            scene.objects[m].id for m in (common if len(common) else hit.any(0).nonzero()[0])
        )
        which = "hits" if len(common) else "hits at least one of"
        return f"every grasp {which} {names}, which cannot be grasped at all"
    mine = [i for i, (o, _) in enumerate(reach.owners) if o == n]
    if sum(reach.cands[i].n_reach for i in mine) == 0:
        return (
            "too far from every table edge: no base pose with its footprint clear of the "
            "table reaches any of its grasps"
        )
    if sum(reach.cands[i].n_kinematic for i in mine) == 0:
        return "no IK branch reaches its grasp, pre-grasp and lift poses smoothly"
    if sum(len(reach.cands[i].time) for i in mine) == 0:
        return (
            "every arm configuration that reaches it collides with the table or the base "
            "(with the whole-pick sweep: or its motion hits them or the arm itself)"
        )
    return (
        "blocked by obstacles: every base pose that reaches it is outside the room, "
        "hits an obstacle or cannot be driven to"
    )


@dataclass(frozen=True)
class DropoffCosts:
    """A drop-off of the scene with its navigation rows (K base poses).

    Attributes
    ----------
    id, pose, unload_time
        As in the scene: where the base stands to unload (x, y, yaw) and the time, s.
    start_nav
        Seconds from the robot's start pose to the drop-off.
    to_nav, from_nav
        (K,) seconds from base k to the drop-off, and from the drop-off to base k.
    """

    id: str
    pose: tuple[float, float, float]
    unload_time: float
    start_nav: float
    to_nav: FloatArray
    from_nav: FloatArray


NAV_BUDGET_ENV = "TABLECLEAR_MAX_NAV_GIB"
"""Environment variable: the memory budget of the navigation matrix, GiB."""
NAV_BUDGET_GIB = 8.0
"""Default budget of the navigation matrix (its float64 entries, held about twice while it
is built), GiB."""


def nav_budget_problem(k: int) -> str | None:
    """A message when the K x K navigation matrix of ``k`` poses is over its budget, else
    None (checked before any leg is timed)."""
    env = os.environ.get(NAV_BUDGET_ENV)
    try:
        gib = float(env) if env else NAV_BUDGET_GIB
    except ValueError:
        gib = float("nan")
    if not (math.isfinite(gib) and gib > 0):
        raise UserInputError(f"{NAV_BUDGET_ENV}={env!r}: must be a number of GiB > 0")
    need = 2 * 8 * k * k
    if need <= gib * 2**30:
        return None
    k_max = int(math.sqrt(gib * 2**30 / 16))
    return (
        f"{k:,} navigable base poses need a {k:,} x {k:,} navigation matrix: about "
        f"{need / 2**30:,.1f} GiB while it is built, past the budget of {gib:g} GiB; use a "
        f"coarser --lambda or --phi (at most about {k_max:,} poses fit), or raise the budget "
        f"with {NAV_BUDGET_ENV}=<GiB> (docs/errors.md)"
    )


def navigation_stage(
    scene: Scene, world: NavWorld, bases: FloatArray, close: bool | None, warnings: list[str]
) -> tuple[FloatArray, FloatArray, bool, list[DropoffCosts]]:
    """Travel times between the base poses, from the start, and to and from every drop-off
    (reached like a base pose, docking drives included), min-plus closed over all of them
    when ``close`` (default: K <= :data:`NAV_CLOSURE_MAX`).

    Raises
    ------
    UserInputError
        When a drop-off cannot be driven to (an unchecked scene).
    """
    k, drops = len(bases), scene.dropoffs
    if not k:
        return np.zeros((0, 0)), np.zeros(0), False, _dropoff_rows(drops, np.zeros((len(drops), 0)))
    if too_big := nav_budget_problem(k + len(drops)):
        raise UserInputError(too_big)
    extra = np.array([d.pose for d in drops], dtype=np.float64).reshape(-1, 3)
    start = np.asarray(scene.robot.start, dtype=np.float64)
    if len(drops):
        dock, _, ok = world.docking(extra)
        ok &= world.connected(dock, world.start_point(start))
        if not ok.all():
            raise UserInputError(
                *(
                    f"dropoffs[{i}]: drop-off '{drops[i].id}' at {list(drops[i].pose)} cannot be "
                    "driven to from the start pose; check the scene (tableclear scene check)"
                    for i in np.flatnonzero(~ok)
                )
            )
    nc = navigation_costs(world, bases, start, extra)
    nav, start_nav = nc.matrix, nc.start
    st, to, frm = nc.extra_start, nc.extra_to, nc.extra_from
    warnings += nc.warnings
    closed = close if close is not None else k <= NAV_CLOSURE_MAX
    if closed:
        # Stopping over at another base pose can beat the direct corner path (one stop
        # fewer); closing makes nav the least time over such chains, a true quasi-metric.
        # The drop-offs join the closure: a stop-over there is a drive like any other.
        d = len(drops)
        full = np.zeros((k + d + 1, k + d + 1))
        full[:k, :k] = nav
        full[:k, k : k + d] = to.T
        full[k : k + d, :k] = frm
        full[k : k + d, k : k + d] = nc.extra_between
        full[-1, :k], full[-1, k : k + d] = start_nav, st
        full[:-1, -1] = np.inf  # never return to the start pose
        full = _core.min_plus_closure(full)
        nav, start_nav = full[:k, :k].copy(), full[-1, :k].copy()
        to, frm, st = full[:k, k : k + d].T.copy(), full[k : k + d, :k].copy(), full[-1, k : k + d]
    return nav, start_nav, bool(closed), _dropoff_rows(drops, to, frm, st)


def _dropoff_rows(
    drops: list[Dropoff],
    to: FloatArray,
    frm: FloatArray | None = None,
    start: FloatArray | None = None,
) -> list[DropoffCosts]:
    frm = to if frm is None else frm
    st = np.full(len(drops), np.inf) if start is None else start
    return [
        DropoffCosts(
            d.id, d.pose, float(d.unload_time_s), float(st[i]), to[i].copy(), frm[i].copy()
        )
        for i, d in enumerate(drops)
    ]
