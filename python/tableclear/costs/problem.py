"""The whole cost computation for a scene, and its export as a ``tableclear-problem/1`` dict.

:func:`compute_costs` runs reachability (cached per grasp), the scene's filters, the pick
times and the navigation matrix, and returns a :class:`CostModel`. :func:`problem_dict`
turns it into the plain data of the problem format (``docs/costs.md``); the planner's
``Problem`` class reads that data.

Objects that no base pose can reach are kept in :attr:`CostModel.objects` with a reason and
listed under ``"unreachable"`` in the export; they are not counted in ``num_objects`` (the
sequencer needs at least one action per object).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely

from tableclear import _core
from tableclear._core import __version__
from tableclear._io import atomic_write
from tableclear.costs.navigation import NavWorld, navigation_costs
from tableclear.geometry import FloatArray, IntArray, pose_to_list
from tableclear.planning.problem import PROBLEM_FORMAT, Action, Problem
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.candidates import GraspCandidates, GridSpec, grasp_candidates
from tableclear.robot.model import RobotModel, default_robot
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import Scene

NAV_CLOSURE_MAX = 1000
"""Largest K for which the navigation matrix gets its min-plus closure (O(K^3))."""


@dataclass(frozen=True)
class ObjectReport:
    """Reachability of one scene object.

    Attributes
    ----------
    reachable
        Whether at least one action exists.
    reason
        Why not, for unreachable objects (empty otherwise).
    num_bases
        Number of candidate base poses (actions) for the object.
    min_time, median_time
        Pick times over its actions, s (NaN when unreachable).
    """

    id: str
    class_name: str
    reachable: bool
    reason: str
    num_bases: int
    min_time: float
    median_time: float


@dataclass
class CostModel:
    """Everything the sequencer needs, with the geometry to check it.

    Attributes
    ----------
    grid
        The base grid (λ, φ).
    objects
        One report per scene object, in scene order.
    object_rows
        Scene indices of the reachable objects; problem object n is ``object_rows[n]``.
    bases
        (K, 3) base poses (x, y, yaw).
    action_object, action_base
        (A,) problem object index and base index of every action.
    action_grasp
        (A,) grasp names.
    action_q
        (A, 6) joint configuration at the grasp (UR joint zeros, rad).
    action_time
        (A,) pick time, s.
    action_manipulability
        (A,) Yoshikawa manipulability at the grasp.
    action_T_world_tcp
        (A, 4, 4) grasp (TCP) poses in the world.
    nav, start_nav
        (K, K) and (K,) travel times, s.
    nav_closed
        Whether ``nav`` was min-plus closed (so that it obeys the triangle inequality).
    seconds
        Wall time of each stage, s.
    warnings
        Approximations the computation had to make (reported by the CLI and the export).
    """

    grid: GridSpec
    robot: RobotModel
    scene: Scene
    objects: list[ObjectReport]
    object_rows: list[int]
    bases: FloatArray
    action_object: IntArray
    action_base: IntArray
    action_grasp: list[str]
    action_q: FloatArray
    action_time: FloatArray
    action_manipulability: FloatArray
    action_T_world_tcp: FloatArray
    nav: FloatArray
    start_nav: FloatArray
    nav_closed: bool
    seconds: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    @property
    def unreachable(self) -> list[ObjectReport]:
        """Reports of the objects with no action."""
        return [o for o in self.objects if not o.reachable]


def _footprints_clear(scene: Scene, robot: RobotModel, poses: FloatArray) -> npt.NDArray[np.bool_]:
    """Footprints inside the room and clear of the room's obstacles (the table is done)."""
    b = robot.base
    hx, hy = b.length / 2, b.width / 2
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    wx = poses[:, None, 0] + c[:, None] * local[:, 0] - s[:, None] * local[:, 1]
    wy = poses[:, None, 1] + s[:, None] * local[:, 0] + c[:, None] * local[:, 1]
    rects = shapely.polygons(np.stack([wx, wy], axis=-1))
    ok = np.ones(len(poses), dtype=bool)
    if scene.room is not None:
        room = scene.room.bounds_polygon()
        if room is not None:
            ok &= shapely.covered_by(rects, room)
        for o in scene.room.obstacle_polygons():
            ok &= ~shapely.intersects(rects, o)
    out: npt.NDArray[np.bool_] = ok
    return out


def compute_costs(
    scene: Scene,
    robot: RobotModel | None = None,
    library: ObjectLibrary | None = None,
    lam: float = 0.25,
    phi_deg: float = 45.0,
    cache: NpzCache | None = None,
    close_nav: bool | None = None,
) -> CostModel:
    """Reachability, filters, pick times and navigation times of a scene.

    Parameters
    ----------
    scene
        A checked scene.
    robot, library
        Defaults: the shipped UR5e + MiR100 and YCB library.
    lam, phi_deg
        Grid steps: translation (m) and yaw (degrees).
    cache
        Reachability cache; None uses the default directory (pass
        ``NpzCache(enabled=False)`` for cold runs).
    close_nav
        Min-plus close the navigation matrix; default: when K <= :data:`NAV_CLOSURE_MAX`.
    """
    rob = robot or default_robot()
    lib = library or default_library()
    grid = GridSpec(lam, np.radians(phi_deg))
    cache = cache if cache is not None else NpzCache()
    seconds: dict[str, float] = {}
    t0 = time.perf_counter()

    # Every (object, grasp) pose, evaluated together (one batch IK per stage).
    owners: list[tuple[int, str]] = []
    T_world_tcps: list[FloatArray] = []
    for n, obj in enumerate(scene.objects):
        for g in lib[obj.class_name].grasps:
            owners.append((n, g.name))
            T_world_tcps.append(obj.T_world_object @ g.T_object_tcp)
    cands = grasp_candidates(rob, scene.table, grid, T_world_tcps, cache)
    t1 = time.perf_counter()
    seconds["reachability"] = t1 - t0

    # Scene filters on the distinct base poses: room, obstacles, navigability.
    all_idx = np.vstack([c.index for c in cands]) if cands else np.zeros((0, 3), dtype=np.int64)
    uniq, inverse = np.unique(all_idx, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    poses = grid.pose(uniq[:, 0], uniq[:, 1], uniq[:, 2])
    ok = _footprints_clear(scene, rob, poses)
    world = NavWorld.of(scene, rob)
    warnings: list[str] = []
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
        ok[np.flatnonzero(ok)[~nav_ok | cut_off]] = False
    t2 = time.perf_counter()
    seconds["filters"] = t2 - t1

    # Per object: the cheapest grasp at each surviving base pose (other grasps at the same
    # base are dominated: same navigation, higher cost).
    reports: list[ObjectReport] = []
    rows: list[int] = []
    per_object: list[tuple[IntArray, IntArray, IntArray]] = []  # (uniq id, cand idx, row)
    offsets = np.cumsum([0] + [len(c.time) for c in cands])
    for n, obj in enumerate(scene.objects):
        mine = [i for i, (o, _) in enumerate(owners) if o == n]
        n_reach = sum(cands[i].n_reach for i in mine)
        n_kin = sum(cands[i].n_kinematic for i in mine)
        n_free = sum(len(cands[i].time) for i in mine)
        uid = np.concatenate([inverse[offsets[i] : offsets[i + 1]] for i in mine])
        src = np.concatenate([np.full(len(cands[i].time), i) for i in mine]).astype(np.int64)
        row = np.concatenate([np.arange(len(cands[i].time)) for i in mine]).astype(np.int64)
        t = np.concatenate([cands[i].time for i in mine])
        keep = ok[uid] if len(uid) else np.zeros(0, dtype=bool)
        uid, src, row, t = uid[keep], src[keep], row[keep], t[keep]
        order = np.lexsort((t, uid))
        uid, src, row, t = uid[order], src[order], row[order], t[order]
        first = np.r_[True, uid[1:] != uid[:-1]] if len(uid) else np.zeros(0, dtype=bool)
        uid, src, row, t = uid[first], src[first], row[first], t[first]
        if len(uid):
            reason = ""
        elif n_reach == 0:
            reason = (
                "too far from every table edge: no base pose with its footprint clear of the "
                "table reaches any of its grasps"
            )
        elif n_kin == 0:
            reason = "no IK branch reaches its grasp, pre-grasp and lift poses smoothly"
        elif n_free == 0:
            reason = "every arm configuration that reaches it collides with the table or the base"
        else:
            reason = (
                "blocked by obstacles: every base pose that reaches it is outside the room, "
                "hits an obstacle or cannot be driven to"
            )
        reports.append(
            ObjectReport(
                obj.id,
                obj.class_name,
                bool(len(uid)),
                reason,
                len(uid),
                float(t.min()) if len(t) else float("nan"),
                float(np.median(t)) if len(t) else float("nan"),
            )
        )
        if len(uid):
            rows.append(n)
            per_object.append((uid, src, row))

    used = (
        np.unique(np.concatenate([u for u, _, _ in per_object]))
        if per_object
        else np.zeros(0, dtype=np.int64)
    )
    base_of = np.full(len(uniq), -1, dtype=np.int64)
    base_of[used] = np.arange(len(used))
    bases = poses[used]
    a_obj, a_base, a_grasp, a_q, a_t, a_m, a_T = [], [], [], [], [], [], []
    for n, (uid, src, row) in enumerate(per_object):
        for u, i, r in zip(uid, src, row, strict=True):
            c: GraspCandidates = cands[i]
            a_obj.append(n)
            a_base.append(int(base_of[u]))
            a_grasp.append(owners[i][1])
            a_q.append(c.q_grasp[r])
            a_t.append(float(c.time[r]))
            a_m.append(float(c.manipulability[r]))
            a_T.append(T_world_tcps[i])
    t3 = time.perf_counter()
    seconds["actions"] = t3 - t2

    if len(bases):
        nc = navigation_costs(world, bases, np.asarray(scene.robot.start, dtype=np.float64))
        nav, start_nav = nc.matrix, nc.start
        warnings += nc.warnings
    else:
        nav, start_nav = np.zeros((0, 0)), np.zeros(0)
    closed = close_nav if close_nav is not None else len(bases) <= NAV_CLOSURE_MAX
    if closed and len(bases):
        # Stopping over at another base pose can beat the direct corner path (one stop
        # fewer); closing makes nav the least time over such chains, a true quasi-metric.
        full = np.zeros((len(bases) + 1, len(bases) + 1))
        full[:-1, :-1] = nav
        full[-1, :-1] = start_nav
        full[:-1, -1] = np.inf  # never return to the start pose
        full = _core.min_plus_closure(full)
        nav, start_nav = full[:-1, :-1].copy(), full[-1, :-1].copy()
    seconds["navigation"] = time.perf_counter() - t3
    seconds["total"] = time.perf_counter() - t0

    return CostModel(
        grid=grid,
        robot=rob,
        scene=scene,
        objects=reports,
        object_rows=rows,
        bases=bases,
        action_object=np.asarray(a_obj, dtype=np.int64),
        action_base=np.asarray(a_base, dtype=np.int64),
        action_grasp=a_grasp,
        action_q=np.asarray(a_q, dtype=np.float64).reshape(-1, 6),
        action_time=np.asarray(a_t, dtype=np.float64),
        action_manipulability=np.asarray(a_m, dtype=np.float64),
        action_T_world_tcp=np.asarray(a_T, dtype=np.float64).reshape(-1, 4, 4),
        nav=nav,
        start_nav=start_nav,
        nav_closed=bool(closed and len(bases)),
        seconds=seconds,
        warnings=warnings,
    )


def _geometry_fields(costs: CostModel) -> dict[str, Any]:
    """The problem's top-level geometry: bases, objects, the robot's frames, grid, warnings."""
    rob, scene = costs.robot, costs.scene
    arm = rob.arm
    objects = [
        {
            "index": n,
            "id": scene.objects[row].id,
            "class": scene.objects[row].class_name,
            "pose": pose_to_list(scene.objects[row].T_world_object),
        }
        for n, row in enumerate(costs.object_rows)
    ]
    return {
        "bases": [[float(x) for x in b] for b in costs.bases],
        "objects": objects,
        "unreachable": [
            {"id": o.id, "class": o.class_name, "reason": o.reason} for o in costs.unreachable
        ],
        "robot": {
            "name": rob.name,
            "mount": pose_to_list(rob.T_base_arm),
            "tcp": pose_to_list(rob.T_flange_tcp),
            "dh": arm.dh.model_dump(),
            "lower": list(arm.lower),
            "upper": list(arm.upper),
        },
        "start": [float(x) for x in scene.robot.start],
        "grid": {"lambda": costs.grid.lam, "phi_deg": float(np.degrees(costs.grid.phi))},
        "nav_closed": costs.nav_closed,
        "warnings": list(costs.warnings),
        "generator": f"tableclear {__version__}",
    }


def problem_dict(costs: CostModel, include_nav: bool = True) -> dict[str, Any]:
    """The cost model as plain ``tableclear-problem/1`` data, with its geometry fields.

    ``robot.mount`` is the arm's DH base frame (frame 0) in the mobile base frame, and
    ``robot.tcp`` the TCP in the DH flange frame (frame 6), each [x, y, z, qx, qy, qz, qw];
    every action's ``q`` uses UR's joint zeros, so ``T_world_base(x, y, yaw) · mount ·
    FK(q) · tcp`` is its ``grasp_pose``. ``include_nav=False`` leaves ``nav`` as None (for
    streaming a large matrix, see :func:`write_problem`).
    """
    actions = [
        {
            "object": int(costs.action_object[a]),
            "base": int(costs.action_base[a]),
            "cost": float(costs.action_time[a]),
            "grasp": costs.action_grasp[a],
            "q": [float(x) for x in costs.action_q[a]],
            "grasp_pose": pose_to_list(costs.action_T_world_tcp[a]),
            "manipulability": float(costs.action_manipulability[a]),
        }
        for a in range(len(costs.action_time))
    ]
    return {
        "format": PROBLEM_FORMAT,
        "num_objects": len(costs.object_rows),
        "num_bases": len(costs.bases),
        "start_nav": [float(x) for x in costs.start_nav],
        "nav": [[float(x) for x in r] for r in costs.nav] if include_nav else None,
        "actions": actions,
        "end_nav": None,
        **_geometry_fields(costs),
    }


def write_problem(costs: CostModel, path: str | Path) -> Path:
    """Write the problem JSON atomically, streaming the navigation matrix row by row.

    A K×K matrix as nested Python lists holds a float object and a list slot per entry
    (tens of bytes, against numpy's 8); streaming keeps that overhead at one row.
    """
    marker = "__nav_rows__"
    head = problem_dict(costs, include_nav=False)
    head["nav"] = marker
    text = json.dumps(head, separators=(",", ":"))
    before, after = text.split(json.dumps(marker), 1)

    def write(f: Any) -> None:
        f.write(before)
        f.write("[")
        for i, row in enumerate(costs.nav):
            if i:
                f.write(",")
            f.write(json.dumps([float(x) for x in row], separators=(",", ":")))
        f.write("]")
        f.write(after)
        f.write("\n")

    return atomic_write(path, write)


def to_problem(costs: CostModel) -> Problem:
    """The cost model as a validated :class:`~tableclear.planning.Problem`, geometry kept."""
    # Only the grasp name rides along per action: the joint solutions and grasp poses stay
    # in the cost model's arrays, so nothing is converted to lists just to be dropped.
    actions = [
        Action(
            int(costs.action_object[a]),
            int(costs.action_base[a]),
            float(costs.action_time[a]),
            {"grasp": costs.action_grasp[a]},
        )
        for a in range(len(costs.action_time))
    ]
    return Problem(
        len(costs.object_rows),
        len(costs.bases),
        costs.start_nav,
        costs.nav,
        actions,
        extra=_geometry_fields(costs),
        source=f"costs of the scene (λ = {costs.grid.lam:g} m)",
    )
