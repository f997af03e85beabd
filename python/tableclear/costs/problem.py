"""The whole cost computation for a scene (its export as a ``tableclear-problem/1`` problem
is in :mod:`tableclear.costs.export`, importable from here).

:func:`compute_costs` runs reachability (cached per grasp), the scene's filters, the pick
times and the navigation matrix, and returns a :class:`CostModel`. :func:`problem_dict`
turns it into the plain data of the problem format (``docs/costs.md``); the planner's
``Problem`` class reads that data.

Objects that no base pose can reach are kept in :attr:`CostModel.objects` with a reason and
listed under ``"unreachable"`` in the export; they are not counted in ``num_objects`` (the
sequencer needs at least one action per object).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tableclear.costs.collisions import DEFAULT_MARGIN, DEFAULT_RESOLUTION

# The exporters live in export.py; importable from here as before.
from tableclear.costs.export import npz_columns as npz_columns
from tableclear.costs.export import problem_dict as problem_dict
from tableclear.costs.export import to_problem as to_problem
from tableclear.costs.export import write_problem as write_problem
from tableclear.costs.stages import (
    DropoffCosts,
    action_stage,
    collision_stage,
    filter_stage,
    navigation_stage,
    reachability_stage,
    reduce_stage,
    unreachable_reason,
)
from tableclear.errors import UserInputError
from tableclear.geometry import FloatArray, IntArray
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.candidates import GridSpec, Region, grid_budget_problem
from tableclear.reachability.memo import PoseMemo
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import RobotModel, default_robot
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import Scene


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
    action_q_pre, action_q_lift
        (A, 6) joint configurations at the pre-grasp and the lift pose.
    action_tray
        (A,) tray release branch of the pick (:attr:`GraspTimer.tray_q`).
    action_blockers
        Per action, the problem objects its motion hits: they must be grasped first.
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
    collisions
        How the picks were checked against the objects: ``objects`` (whether they were),
        ``margin`` (m), ``resolution`` (m), ``configs_checked``, ``excluded`` (actions
        dropped for hitting the table, the base or the arm itself).
    seconds
        Wall time of each stage, s.
    warnings
        Approximations the computation had to make (reported by the CLI and the export).
    capacity
        Slots on the robot's tray (None: unlimited; every ``tableclear-scene/1`` scene):
        the scene's ``robot.tray_slots``, else the robot file's ``tray.slots``.
    action_load
        (A,) tray slots the action's object takes (its class's ``tray_slots``).
    dropoffs
        The scene's drop-offs with their navigation rows (same model and closure as ``nav``).
    region
        The region the candidate base poses were restricted to (None: the whole grid).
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
    action_q_pre: FloatArray = field(default_factory=lambda: np.zeros((0, 6)))
    action_q_lift: FloatArray = field(default_factory=lambda: np.zeros((0, 6)))
    action_tray: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    action_blockers: list[tuple[int, ...]] = field(default_factory=list)
    collisions: dict[str, Any] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    capacity: int | None = None
    action_load: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    dropoffs: list[DropoffCosts] = field(default_factory=list)
    region: Region | None = None
    library: ObjectLibrary | None = None
    """The object library the costs were computed with (None: the shipped YCB library)."""

    @property
    def unreachable(self) -> list[ObjectReport]:
        """Reports of the objects with no action."""
        return [o for o in self.objects if not o.reachable]


def compute_costs(
    scene: Scene,
    robot: RobotModel | None = None,
    library: ObjectLibrary | None = None,
    lam: float = 0.25,
    phi_deg: float = 45.0,
    cache: NpzCache | None = None,
    close_nav: bool | None = None,
    object_collisions: bool = True,
    margin: float = DEFAULT_MARGIN,
    resolution: float = DEFAULT_RESOLUTION,
    region: Region | None = None,
    memo: PoseMemo | None = None,
) -> CostModel:
    """Reachability, filters, pick times, collisions and navigation times of a scene.

    The stages, in order: :func:`reachability_stage` (candidate base poses per grasp),
    :func:`filter_stage` (room, obstacles, navigability), :func:`action_stage` (every
    candidate action), :func:`collision_stage` (whole pick motions against the table, the
    base, the arm and the other objects: exclusions and blockers), :func:`reduce_stage` (the
    undominated actions per object and base pose) and :func:`navigation_stage` (travel
    times).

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
        Min-plus close the navigation matrix; default: when K <= :data:`tableclear.costs.stages.NAV_CLOSURE_MAX`.
    object_collisions
        Check the picks against the other objects (blockers) and along their whole motion;
        False gives the geometry-blind costs of the paper (table and base at the waypoints
        only).
    margin
        Clearance (m) by which every object is grown for the checks.
    resolution
        Largest motion (m) of any point of the robot between two configurations at which a
        contact is decided (see :mod:`tableclear.reachability.objects`).
    region
        Restrict the candidate base poses to the grid poses in this
        :class:`~tableclear.reachability.grid.Region` (boxes around given poses; None:
        the whole grid). The reachability stage evaluates only those, and every later stage
        sees only them, so the result equals the whole grid's costs with the base poses
        outside dropped before the reduce stage (and the navigation closure taken over the
        region's poses). The coarse-to-fine planner (:mod:`tableclear.refine`) uses it.
    memo
        A :class:`~tableclear.reachability.memo.PoseMemo` shared with cost computations on
        other grids of the same scene: the (grasp, base pose) outcomes it holds are not
        evaluated again (the same costs either way; the coarse-to-fine planner's levels).
    """
    if not (np.isfinite(margin) and margin >= 0):
        raise UserInputError(f"margin must be a finite length >= 0 in m, got {margin!r}")
    if not (np.isfinite(resolution) and resolution > 0):
        raise UserInputError(f"resolution must be a positive length in m, got {resolution!r}")
    rob = robot or default_robot()
    lib = library or default_library()
    lib.check_classes(scene)
    grid = GridSpec(lam, np.radians(phi_deg))
    if too_big := grid_budget_problem(rob, grid.lam, grid.phi, len(scene.objects), region):
        raise UserInputError(too_big)
    cache = cache if cache is not None else NpzCache()
    seconds: dict[str, float] = {}
    warnings: list[str] = []
    clock = [time.perf_counter()]

    def lap(name: str) -> None:
        clock.append(time.perf_counter())
        seconds[name] = clock[-1] - clock[-2]

    aware = object_collisions and rob.collision is not None
    reach = reachability_stage(scene, rob, lib, grid, cache, sweep=aware, region=region, memo=memo)
    lap("reachability")
    poses = filter_stage(scene, rob, grid, reach, warnings)
    lap("filters")
    m = len(scene.objects)
    rows = action_stage(reach, poses, m)
    lap("actions")
    before = rows
    collisions: dict[str, Any] = {"objects": False}
    if aware:
        rows, collisions = collision_stage(scene, rob, lib, reach, poses, rows, margin, resolution)
    lap("collisions")
    rows = reduce_stage(rows, m)

    # Objects with no action stay in the reports with their reason; the others become the
    # problem's objects 0..N-1, in scene order, and the used base poses its bases.
    counts = np.bincount(rows.obj, minlength=m)
    reports: list[ObjectReport] = []
    for n, obj in enumerate(scene.objects):
        t = rows.time[rows.obj == n]
        reports.append(
            ObjectReport(
                obj.id,
                obj.class_name,
                bool(counts[n]),
                unreachable_reason(reach, n, int(counts[n]), before, scene),
                int(counts[n]),
                float(t.min()) if len(t) else float("nan"),
                float(np.median(t)) if len(t) else float("nan"),
            )
        )
    object_rows = [n for n in range(len(scene.objects)) if counts[n]]
    problem_object = np.full(len(scene.objects), -1, dtype=np.int64)
    problem_object[object_rows] = np.arange(len(object_rows))
    used, base_of = np.unique(rows.uid, return_inverse=True)
    bases = poses.pose[used]
    cands = reach.cands
    pairs = list(zip(rows.src, rows.row, strict=True))
    a_q = [cands[i].q_grasp[r] for i, r in pairs]
    a_pre = [cands[i].q_pre[r] for i, r in pairs]
    a_lift = [cands[i].q_lift[r] for i, r in pairs]
    a_tray = [int(cands[i].tray[r]) for i, r in pairs]
    blockers = [tuple(int(problem_object[b]) for b in np.flatnonzero(h)) for h in rows.hits]
    a_m = [float(cands[i].manipulability[r]) for i, r in pairs]

    nav, start_nav, closed, drops = navigation_stage(scene, poses.world, bases, close_nav, warnings)
    lap("navigation")
    seconds["total"] = clock[-1] - clock[0]
    dof = kinematics_of(rob).dof

    return CostModel(
        grid=grid,
        robot=rob,
        scene=scene,
        objects=reports,
        object_rows=object_rows,
        bases=bases,
        action_object=problem_object[rows.obj],
        action_base=base_of.ravel().astype(np.int64),
        action_grasp=[reach.owners[i][1] for i in rows.src],
        action_q=np.asarray(a_q, dtype=np.float64).reshape(-1, dof),
        action_time=rows.time.astype(np.float64),
        action_manipulability=np.asarray(a_m, dtype=np.float64),
        action_T_world_tcp=np.asarray(
            [reach.T_world_tcps[i] for i in rows.src], dtype=np.float64
        ).reshape(-1, 4, 4),
        nav=nav,
        start_nav=start_nav,
        nav_closed=closed,
        action_q_pre=np.asarray(a_pre, dtype=np.float64).reshape(-1, dof),
        action_q_lift=np.asarray(a_lift, dtype=np.float64).reshape(-1, dof),
        action_tray=np.asarray(a_tray, dtype=np.int64),
        action_blockers=blockers,
        collisions=collisions,
        seconds=seconds,
        warnings=warnings,
        library=library,
        capacity=scene.tray_capacity(rob.tray.slots),
        action_load=np.array(
            [lib[scene.objects[n].class_name].tray_slots for n in rows.obj], dtype=np.int64
        ),
        dropoffs=drops,
        region=region,
    )
