"""The collision stage of the costs: whole pick motions against the other objects.

Every candidate action (object, grasp, base pose) is checked as the five straight joint legs
of its pick (:class:`tableclear.reachability.objects.PickChecker`): against the table, the
mobile base's body and the arm itself, which exclude the action, and against every other
object on the table, grown by a margin, which become the action's *blockers*: the objects
that must be gone before it can be taken.

After the check, :func:`pareto_reduce` keeps, per (object, base pose), the grasps that no
faster grasp at the same pose dominates (one with no more blockers), and
:func:`settle_unreachable` drops the actions blocked by objects that cannot be grasped at all
(they stay on the table for good), until nothing changes.

The same checker counts the contacts of a finished plan (:func:`plan_contacts`), for
geometry-blind plans and for the executor.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from tableclear.geometry import BoolArray, FloatArray, IntArray, invert, planar_matrix
from tableclear.reachability.candidates import GraspCandidates
from tableclear.reachability.objects import (
    DEFAULT_MARGIN,
    ObjectObstacles,
    PickChecker,
    grasp_width,
    payload_box,
    scene_boxes,
)
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import RobotModel
from tableclear.scene.library import ObjectLibrary
from tableclear.scene.schema import Scene

if TYPE_CHECKING:
    from tableclear.costs.problem import CostModel

UNCERTAINTY_SIGMAS = 3.0
"""Objects are grown by this many standard deviations of their estimated position
(``SceneObject.position_sigma``, written by the world model) on top of the margin: along the
least certain direction, 3 sigma leave a true position outside in 0.13 % of cases."""

DEFAULT_RESOLUTION = 0.01
"""Default motion resolution of the checks, m: no point of the robot moves more than this
between two configurations at which a contact is decided (the issue's 1 cm)."""

__all__ = [
    "DEFAULT_MARGIN",
    "DEFAULT_RESOLUTION",
    "UNCERTAINTY_SIGMAS",
    "CollisionResult",
    "PickMotions",
    "PlanContacts",
    "check_motions",
    "object_margins",
    "pareto_reduce",
    "plan_contacts",
    "plan_motions",
    "settle_unreachable",
]


@dataclass(frozen=True)
class PickMotions:
    """The motions of A picks as the checker takes them.

    Attributes
    ----------
    obj
        (A,) scene index of the grasped object.
    T_world_arm
        (A, 4, 4) arm base frame in the world.
    q_pre, q_grasp, q_lift
        (A, D) joint configurations along the pick.
    tray
        (A,) tray release branch.
    T_object_tcp
        (A, 4, 4) the grasp in the object frame.
    """

    obj: IntArray
    T_world_arm: FloatArray
    q_pre: FloatArray
    q_grasp: FloatArray
    q_lift: FloatArray
    tray: IntArray
    T_object_tcp: FloatArray

    @classmethod
    def of_rows(
        cls,
        robot: RobotModel,
        scene: Scene,
        library: ObjectLibrary,
        cands: list[GraspCandidates],
        grasp_of: list[tuple[int, str]],
        base_pose: FloatArray,
        obj: IntArray,
        src: IntArray,
        row: IntArray,
    ) -> PickMotions:
        """The motions of candidate rows: grasp pose ``src`` (owned by ``grasp_of[src]`` =
        (scene object, grasp name)), candidate ``row`` of it, at ``base_pose`` (A, 3)."""
        n = len(obj)
        q = np.zeros((3, n, kinematics_of(robot).dof))
        tray = np.zeros(n, dtype=np.int64)
        for i in np.unique(src):
            sel = np.flatnonzero(src == i)
            c, r = cands[i], row[sel]
            q[0, sel], q[1, sel], q[2, sel] = c.q_pre[r], c.q_grasp[r], c.q_lift[r]
            tray[sel] = c.tray[r]
        T_object_tcp = np.zeros((n, 4, 4))
        for i in np.unique(src):
            n_obj, name = grasp_of[i]
            g = next(g for g in library[scene.objects[n_obj].class_name].grasps if g.name == name)
            T_object_tcp[src == i] = g.T_object_tcp
        T_world_base = planar_matrix(base_pose[:, 0], base_pose[:, 1], base_pose[:, 2])
        return cls(
            obj=np.asarray(obj, dtype=np.int64),
            T_world_arm=T_world_base @ robot.T_base_arm,
            q_pre=q[0],
            q_grasp=q[1],
            q_lift=q[2],
            tray=tray,
            T_object_tcp=T_object_tcp,
        )


def plan_motions(costs: CostModel, actions: list[int]) -> PickMotions:
    """The motions of a plan's actions (indices into the cost model's actions), in order."""
    a = np.asarray(actions, dtype=np.int64)
    scene = costs.scene
    obj = np.asarray([costs.object_rows[int(n)] for n in costs.action_object[a]], dtype=np.int64)
    base = costs.bases[costs.action_base[a]].reshape(-1, 3)
    T_world_base = planar_matrix(base[:, 0], base[:, 1], base[:, 2])
    T_world_object = np.asarray(
        [scene.objects[int(n)].T_world_object for n in obj], dtype=np.float64
    ).reshape(-1, 4, 4)
    return PickMotions(
        obj=obj,
        T_world_arm=T_world_base @ costs.robot.T_base_arm,
        q_pre=costs.action_q_pre[a].reshape(len(a), -1),
        q_grasp=costs.action_q[a].reshape(len(a), -1),
        q_lift=costs.action_q_lift[a].reshape(len(a), -1),
        tray=costs.action_tray[a],
        T_object_tcp=invert(T_world_object) @ costs.action_T_world_tcp[a].reshape(-1, 4, 4),
    )


@dataclass(frozen=True)
class CollisionResult:
    """What the checker found for A picks against M objects.

    Attributes
    ----------
    excluded
        (A,) 0 when the motion is free of the table, the base and the arm itself; else the
        code of what it hits (:data:`tableclear.reachability.objects.EXCLUDED_REASONS`).
    hits
        (A, M) objects the motion hits (the action's blockers).
    configs_checked
        Configurations whose geometry the checker computed.
    """

    excluded: npt.NDArray[np.uint8]
    hits: BoolArray
    configs_checked: int


def check_motions(
    checker: PickChecker,
    scene: Scene,
    library: ObjectLibrary,
    motions: PickMotions,
    obstacles: ObjectObstacles,
    full: bool = False,
    fixed: Sequence[tuple[FloatArray, FloatArray]] | None = None,
) -> CollisionResult:
    """Check every pick against ``obstacles`` (scene order; each pick's own object is
    skipped), against the ``fixed`` boxes, and, when the checker has its robot checks, the
    base and the arm itself. ``fixed`` defaults to every table and obstacle of the scene
    (:func:`~tableclear.reachability.objects.scene_boxes`) with the robot checks, none
    without. ``full``: report the objects hit even by motions that are excluded."""
    n = len(motions.obj)
    if n == 0:
        return CollisionResult(np.zeros(0, np.uint8), np.zeros((0, len(obstacles)), bool), 0)
    T_flange = np.zeros((n, 4, 4))
    half = np.zeros((n, 3))
    width = np.zeros(n)
    for n_obj in np.unique(motions.obj):
        cls = library[scene.objects[int(n_obj)].class_name]
        rows = np.flatnonzero(motions.obj == n_obj)
        # The payload depends on the grasp only: once per distinct grasp of the object.
        grasps, which = np.unique(
            motions.T_object_tcp[rows].reshape(len(rows), 16), axis=0, return_inverse=True
        )
        for g, T_object_tcp in enumerate(grasps.reshape(-1, 4, 4)):
            mine = rows[which.ravel() == g]
            T_flange[mine], half[mine] = payload_box(cls, T_object_tcp, checker.robot.T_flange_tcp)
            width[mine] = grasp_width(cls, T_object_tcp, library.gripper_stroke)
    res = checker.check(
        motions.T_world_arm,
        motions.q_pre,
        motions.q_grasp,
        motions.q_lift,
        motions.tray,
        obstacles,
        motions.obj,
        T_flange,
        half,
        width,
        fixed=fixed if fixed is not None else scene_boxes(scene) if checker.robot_checks else [],
        full=full,
    )
    return CollisionResult(res.excluded, res.hits, res.configs_checked)


def object_margins(scene: Scene, margin: float) -> FloatArray:
    """(M,) growth of every scene object for the checks: ``margin`` plus
    :data:`UNCERTAINTY_SIGMAS` times its position uncertainty, when the scene has one."""
    sigma = np.array([o.position_sigma or 0.0 for o in scene.objects], dtype=np.float64)
    out: FloatArray = margin + UNCERTAINTY_SIGMAS * sigma
    return out


def pareto_reduce(key: IntArray, time: FloatArray, hits: BoolArray) -> IntArray:
    """Rows to keep, for rows sorted by ``key`` and then ``time``: within a key, a row is
    dominated, and dropped, when an earlier kept row (no slower) has a subset of its
    blockers; such a row is never worth taking."""
    keep: list[int] = []
    start = 0
    n = len(key)
    while start < n:
        end = start + 1
        while end < n and key[end] == key[start]:
            end += 1
        kept: list[int] = []
        for i in range(start, end):
            if not any(not (hits[j] & ~hits[i]).any() for j in kept):
                kept.append(i)
        keep += kept
        start = end
    return np.asarray(keep, dtype=np.int64)


def settle_unreachable(
    obj: IntArray, hits: BoolArray, num_objects: int, graspable: BoolArray | None = None
) -> BoolArray:
    """Rows that survive dropping every action blocked by an object with no action left,
    repeated until nothing changes (such an object stays on the table for good).

    ``graspable`` (``num_objects``,) marks objects known to have actions outside these rows
    (when only some objects' rows are given, as on replanning one object); default none."""
    alive = np.ones(len(obj), dtype=bool)
    known = np.zeros(num_objects, dtype=bool) if graspable is None else np.asarray(graspable)
    if known.shape != (num_objects,):
        raise ValueError(
            f"graspable has shape {known.shape}; expected ({num_objects},), one per object"
        )
    while True:
        has = known.copy()
        has[obj[alive]] = True
        doomed = alive & hits[:, ~has].any(axis=1)
        if not doomed.any():
            return alive
        alive &= ~doomed


@dataclass(frozen=True)
class PlanContacts:
    """What the picks of a plan touch, executed in order.

    Attributes
    ----------
    objects
        Per pick, the scene indices of the objects still on the table that it touches.
    excluded
        Per pick, 0, or the code of the table, base or self-collision its motion also hits.
    """

    objects: list[list[int]]
    excluded: list[int]


def plan_contacts(
    checker: PickChecker,
    scene: Scene,
    library: ObjectLibrary,
    motions: PickMotions,
    margin: float = 0.0,
) -> PlanContacts:
    """For picks executed in order, the objects each one touches among those still on the
    table, and whether it also hits the table, the base or itself; ``margin`` 0 counts true
    contacts of the shapes."""
    obstacles = ObjectObstacles.from_scene(scene, library, margin)
    res = check_motions(checker, scene, library, motions, obstacles, full=True)
    gone: set[int] = set()
    out: list[list[int]] = []
    for i, n in enumerate(motions.obj):
        out.append([int(m) for m in np.flatnonzero(res.hits[i]) if int(m) not in gone])
        gone.add(int(n))
    return PlanContacts(out, [int(x) for x in res.excluded])
