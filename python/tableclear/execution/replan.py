"""Replanning during execution: an object's actions from a new pose, and the remaining problem.

When the wrist camera refines an object's pose, :func:`refine_actions` recomputes that
object's actions with the cost pipeline's own reachability and pick-time model
(:func:`tableclear.reachability.candidates.grasp_candidates`), on the plan's base poses, and,
when the costs were geometry-aware, with its collision and reduce stages
(:mod:`tableclear.costs.collisions`): each pick's whole motion against the table, the base
and the arm (exclusions) and against the other objects as the world model believes them
(blockers), then the Pareto grasps per base pose. :func:`remaining_problem` then builds the
sequencing problem of the objects still on the table, starting from the base pose the robot
stands at: its ``start_nav`` is that base's row of the navigation matrix, so the DP plans
"from here". Blockers already off the table (grasped, or false anchors) are dropped from the
actions; an action blocked by an object that stays (a failed grasp, an unreachable object)
can never be taken and is dropped, and so, in turn, are the actions that need an object left
with none (:func:`~tableclear.costs.collisions.settle_unreachable`).

The base poses stay those of the original cost model: a refined pose's candidates on grid
poses that no object used before have no navigation times yet and are left out (counted in
:attr:`ObjectActions.dropped`). Refinements move objects by millimetres to centimetres, so
these are rare edge-of-reach poses.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np

from tableclear.costs.collisions import (
    DEFAULT_MARGIN,
    DEFAULT_RESOLUTION,
    PickMotions,
    check_motions,
    pareto_reduce,
    settle_unreachable,
)
from tableclear.costs.problem import CostModel
from tableclear.geometry import FloatArray, IntArray, matrix_to_quat
from tableclear.reachability.candidates import GraspCandidates, grasp_candidates
from tableclear.reachability.objects import ObjectObstacles, PickChecker, grasp_payload
from tableclear.robot.kinematics import kinematics_of
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import Scene, SceneObject


@dataclass(frozen=True)
class ObjectActions:
    """The actions of one object: a base pose each, with the best grasp there.

    Attributes
    ----------
    object
        Problem object index (``CostModel.object_rows`` position).
    class_name
        The class the actions were computed for.
    base
        (A,) base indices into ``CostModel.bases``.
    grasp
        (A,) grasp names.
    time
        (A,) pick times, s.
    q_pre, q_grasp, q_lift
        (A, D) joint configurations of the pick, or None when only the plan's costs are known
        (actions taken from a :class:`CostModel`, which keeps only the grasp configuration).
    tray
        (A,) tray release branch of each pick, or None (as above).
    dropped
        Candidate base poses outside the cost model's base set, left out.
    blockers
        Per action, the problem objects that must be off the table before it (empty tuples
        for geometry-blind costs; ``()`` means none for every action).
    load
        Tray slots the object takes (its class's ``tray_slots``).

    Actions are sorted by base and, at one base, by time; a base may have several actions
    (the Pareto grasps: a slower one needs fewer objects gone).
    """

    object: int
    class_name: str
    base: IntArray
    grasp: list[str]
    time: FloatArray
    q_pre: FloatArray | None = None
    q_grasp: FloatArray | None = None
    q_lift: FloatArray | None = None
    tray: IntArray | None = None
    dropped: int = 0
    blockers: tuple[tuple[int, ...], ...] = ()
    load: int = 1

    def __post_init__(self) -> None:
        if not self.blockers:
            object.__setattr__(self, "blockers", tuple(() for _ in range(len(self.base))))
        elif len(self.blockers) != len(self.base):
            raise ValueError(
                f"ObjectActions of object {self.object}: {len(self.blockers)} blocker tuples "
                f"for {len(self.base)} actions; give one per action (or none at all)"
            )
        if any(self.object in b for b in self.blockers):
            raise ValueError(f"ObjectActions of object {self.object}: an action blocks itself")

    def __len__(self) -> int:
        return len(self.base)

    @property
    def executable(self) -> bool:
        """Whether the arm's configurations are known (so the picks can be executed)."""
        return self.q_pre is not None

    def at_base(self, k: int, gone: Collection[int] | None = None) -> int | None:
        """Index of the fastest action at base ``k`` whose blockers are all in ``gone``
        (problem objects off the table; None: ignore blockers), or None when there is none."""
        for i in np.flatnonzero(self.base == k):
            if gone is None or all(m in gone for m in self.blockers[i]):
                return int(i)
        return None


def actions_from_costs(costs: CostModel, n: int) -> ObjectActions:
    """The actions of problem object ``n`` as the cost model has them (not executable),
    with their blockers (``CostModel.action_blockers``) and load (``CostModel.action_load``)."""
    sel = np.flatnonzero(costs.action_object == n)
    obj = costs.scene.objects[costs.object_rows[n]]
    blockers = tuple(costs.action_blockers[a] for a in sel) if costs.action_blockers else ()
    load = int(costs.action_load[sel[0]]) if len(costs.action_load) and len(sel) else 1
    return ObjectActions(
        n,
        obj.class_name,
        costs.action_base[sel].copy(),
        [costs.action_grasp[a] for a in sel],
        costs.action_time[sel].copy(),
        q_grasp=costs.action_q[sel].copy(),
        blockers=blockers,
        load=load,
    )


def geometry_aware(costs: CostModel) -> bool:
    """Whether the cost model checked the picks against the objects (blockers)."""
    return bool(costs.collisions.get("objects")) and costs.robot.collision is not None


def checker_of(costs: CostModel) -> PickChecker:
    """A :class:`PickChecker` with the cost model's resolution."""
    return PickChecker(
        costs.robot, resolution=float(costs.collisions.get("resolution", DEFAULT_RESOLUTION))
    )


def _base_lookup(costs: CostModel) -> dict[tuple[int, int, int], int]:
    g = costs.grid
    ix = np.rint(costs.bases[:, 0] / g.lam).astype(np.int64)
    iy = np.rint(costs.bases[:, 1] / g.lam).astype(np.int64)
    ik = np.mod(np.rint(costs.bases[:, 2] / g.phi).astype(np.int64), g.n_yaw)
    return {(int(a), int(b), int(c)): k for k, (a, b, c) in enumerate(zip(ix, iy, ik, strict=True))}


def refine_actions(
    costs: CostModel,
    n: int,
    class_name: str,
    T_world_object: FloatArray,
    library: ObjectLibrary | None = None,
    world: Scene | None = None,
    checker: PickChecker | None = None,
) -> ObjectActions:
    """The actions of problem object ``n`` at a new pose, on the cost model's base poses.

    Runs the reachability stage (IK, smooth approach, capsule checks, pick times) for every
    grasp of ``class_name`` at ``T_world_object`` (no cache: refined poses are one-off) on
    the cost model's base poses (they have already passed the room, obstacle and docking
    filters). For geometry-blind costs it keeps the fastest grasp at each base. For
    geometry-aware ones it runs the cost pipeline's collision stage
    (:func:`~tableclear.costs.collisions.check_motions`, the cost model's margin and
    resolution) against ``world`` with object ``n`` at its new pose, drops the excluded
    picks, keeps the Pareto grasps per base
    (:func:`~tableclear.costs.collisions.pareto_reduce`) and drops the picks blocked by
    objects that are not problem objects (which can never be grasped;
    :func:`~tableclear.costs.collisions.settle_unreachable`).

    Parameters
    ----------
    costs
        The cost model of the plan being executed.
    n
        Problem object index.
    class_name
        The object's class (the wrist camera's, which may correct the world model's).
    T_world_object
        The refined object pose in the world frame.
    library
        Object library; the shipped one by default.
    world
        The objects on the table as the world model believes them (ids as in the cost
        model's scene; object ``n`` itself is replaced by the refined pose and class);
        default: the cost model's scene.
    checker
        The collision checker to reuse (default: one of the cost model's resolution).

    Returns
    -------
    ObjectActions
        Executable actions (possibly none, when the new pose is out of reach), with their
        blockers as problem object indices.
    """
    lib = library or default_library()
    grasps = lib[class_name].grasps
    T_world_tcps = [T_world_object @ g.T_object_tcp for g in grasps]
    cls = lib[class_name]
    believed = costs.scene.objects[costs.object_rows[n]]
    cands = grasp_candidates(
        costs.robot,
        costs.scene.table_of(believed),
        costs.grid,
        T_world_tcps,
        cache=None,
        sweep=bool(costs.collisions.get("objects")),
        payloads=[
            grasp_payload(cls, g.T_object_tcp, costs.robot, lib.gripper_stroke) for g in grasps
        ],
    )
    lookup = _base_lookup(costs)
    g = costs.grid
    found: list[tuple[int, float, int, int]] = []  # (base, time, grasp, row)
    dropped: set[tuple[int, int, int]] = set()
    for gi, c in enumerate(cands):
        for r, (i, j, k) in enumerate(c.index):
            key = (int(i), int(j), int(k) % g.n_yaw)
            b = lookup.get(key)
            if b is None:
                dropped.add(key)
                continue
            found.append((b, float(c.time[r]), gi, r))
    found.sort(key=lambda x: (x[0], x[1]))
    blockers: list[tuple[int, ...]]
    if geometry_aware(costs):
        found, blockers = _collision_filter(costs, n, class_name, T_world_object, lib, world,
                                            checker, cands, found)  # fmt: skip
    else:
        first = [i for i, x in enumerate(found) if i == 0 or found[i - 1][0] != x[0]]
        found = [found[i] for i in first]
        blockers = [() for _ in found]
    bases = [b for b, _, _, _ in found]
    rows = [(t, gi, r) for _, t, gi, r in found]

    def stack(attr: str) -> FloatArray:
        if not rows:
            return np.zeros((0, kinematics_of(costs.robot).dof))
        return np.array([getattr(cands[gi], attr)[r] for _, gi, r in rows], dtype=np.float64)

    return ObjectActions(
        n,
        class_name,
        np.asarray(bases, dtype=np.int64),
        [grasps[gi].name for _, gi, _ in rows],
        np.array([t for t, _, _ in rows], dtype=np.float64),
        q_pre=stack("q_pre"),
        q_grasp=stack("q_grasp"),
        q_lift=stack("q_lift"),
        tray=np.array([int(cands[gi].tray[r]) for _, gi, r in rows], dtype=np.int64),
        dropped=len(dropped),
        blockers=tuple(blockers),
        load=int(cls.tray_slots),
    )


def refined_world(
    world: Scene, obj: SceneObject, class_name: str, T_world_object: FloatArray
) -> Scene:
    """``world`` without its object of ``obj``'s id, and with ``obj`` at ``T_world_object`` as
    ``class_name`` appended; the others unchanged, not re-checked (objects may touch)."""
    T = np.asarray(T_world_object, dtype=np.float64)
    me = obj.model_copy(
        update={
            "class_name": class_name,
            "position": tuple(float(x) for x in T[:3, 3]),
            "orientation": tuple(float(x) for x in matrix_to_quat(T[:3, :3])),
        }
    )
    others = [o for o in world.objects if o.id != obj.id]
    return world.model_copy(update={"objects": [*others, me]})


def _collision_filter(
    costs: CostModel,
    n: int,
    class_name: str,
    T_world_object: FloatArray,
    lib: ObjectLibrary,
    world: Scene | None,
    checker: PickChecker | None,
    cands: list[GraspCandidates],
    found: list[tuple[int, float, int, int]],
) -> tuple[list[tuple[int, float, int, int]], list[tuple[int, ...]]]:
    """The collision and reduce stages of the cost pipeline on one object's refined rows
    (sorted by base, then time): survivors and their blockers (problem object indices)."""
    if not found:
        return [], []
    believed = costs.scene.objects[costs.object_rows[n]]
    scene = refined_world(world or costs.scene, believed, class_name, T_world_object)
    me = len(scene.objects) - 1
    problem_of = {costs.scene.objects[row].id: i for i, row in enumerate(costs.object_rows)}
    arr = np.asarray(found, dtype=np.float64)
    base, src, row = (arr[:, c].astype(np.int64) for c in (0, 2, 3))
    obj = np.full(len(found), me, dtype=np.int64)
    grasps = lib[class_name].grasps
    motions = PickMotions.of_rows(
        costs.robot, scene, lib, cands, [(me, gr.name) for gr in grasps], costs.bases[base],
        obj, src, row,
    )  # fmt: skip
    margin = float(costs.collisions.get("margin", DEFAULT_MARGIN))
    res = check_motions(
        checker or checker_of(costs),
        scene,
        lib,
        motions,
        ObjectObstacles.from_scene(scene, lib, margin),
    )
    ok = np.flatnonzero(res.excluded == 0)
    hits = res.hits[ok]
    keep = ok[pareto_reduce(base[ok], arr[ok, 1], hits)]
    graspable = np.array([o.id in problem_of for o in scene.objects])
    alive = keep[settle_unreachable(obj[keep], res.hits[keep], len(scene.objects), graspable)]
    blockers = [
        tuple(sorted(problem_of[scene.objects[m].id] for m in np.flatnonzero(res.hits[i])))
        for i in alive
    ]
    return [found[i] for i in alive], blockers


_MOVED = ("RemainingProblem", "remaining_problem", "sequence_cost")


def __getattr__(name: str) -> object:
    """The names that moved to :mod:`tableclear.execution.remaining`, still importable from
    here (lazily: that module imports this one)."""
    if name in _MOVED:
        from tableclear.execution import remaining

        return getattr(remaining, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
