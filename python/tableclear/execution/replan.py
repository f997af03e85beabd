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

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field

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
from tableclear.planning import Plan, Problem
from tableclear.planning.problem import Action, Dropoff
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


@dataclass(frozen=True)
class RemainingProblem:
    """The sequencing problem of the objects still to grasp, from where the robot stands.

    Attributes
    ----------
    problem
        The problem; its object ``i`` is ``objects[i]``, its base ``j`` is ``bases[j]``; each
        action's blockers are the sub-problem objects still on the table it needs gone. With
        a tray it has the cost model's capacity, the objects' loads and every drop-off (in the
        cost model's order, their rows restricted to ``bases``).
    objects
        Problem object indices of the cost model, in sub-problem order.
    bases
        Base indices of the cost model used by the remaining actions (and the robot's base).
    slots
        For each sub-problem action, (problem object index, index in its ObjectActions); the
        virtual object's action (see ``virtual``) has none and comes last.
    at_base
        Base index the robot stands at (None: the start pose, or a drop-off).
    blocked
        Objects to grasp left out because every action of theirs needs an object that stays
        on the table (directly or through a chain): object → the objects its actions need
        (problem object indices).
    virtual
        Sub-problem index of the virtual object standing for the tray's current load (None
        when the tray is empty): its one action at the robot's base costs nothing, and every
        other action lists it as a blocker, so every plan "grasps" it first and starts with
        that load on the tray.
    at_dropoff
        Drop-off index the robot stands at (None when it does not).
    """

    problem: Problem
    objects: list[int]
    bases: IntArray
    slots: list[tuple[int, int]]
    at_base: int | None
    blocked: dict[int, tuple[int, ...]] = field(default_factory=dict)
    virtual: int | None = None
    at_dropoff: int | None = None

    def decode(self, plan: Plan) -> list[tuple[int, int]]:
        """The plan as (problem object index, action slot) pairs, in order (without the
        virtual object)."""
        return [self.slots[s.action] for s in plan.sequence if s.object != self.virtual]

    def visits(self, plan: Plan) -> list[tuple[int, int]]:
        """The plan's drop-off visits as (grasps of :meth:`decode` before it, drop-off index):
        0 means "unload before the next grasp" (a visit right after the virtual object)."""
        shift = 0 if self.virtual is None else 1
        return [(v.after - shift, v.dropoff) for v in sorted(plan.dropoffs, key=lambda v: v.after)]


def remaining_problem(
    costs: CostModel,
    actions: Mapping[int, ObjectActions],
    at_base: int | None,
    gone: Collection[int] = (),
    load: int = 0,
    at_dropoff: int | None = None,
) -> RemainingProblem:
    """The problem of grasping every object in ``actions``, starting at base ``at_base``.

    Parameters
    ----------
    costs
        The cost model (base poses, the closed navigation matrix, the tray and drop-offs).
    actions
        The current actions of each remaining object (problem object index → actions);
        each needs at least one.
    at_base
        The base the robot stands at, or None for the robot's start pose (or a drop-off).
    gone
        Problem objects no longer on the table (grasped, or not there at all): as blockers
        they are dropped. Any other blocker that is not in ``actions`` stays on the table
        for good (a failed grasp, an unreachable pose), and the actions it blocks are left
        out; objects left with no action are reported in :attr:`RemainingProblem.blocked`.
    load
        Tray slots already taken. With a finite capacity and ``load > 0`` the problem gets
        a virtual object of that load (:attr:`RemainingProblem.virtual`); the solver's plans
        of it are exactly the plans that start with that load on the tray.
    at_dropoff
        The drop-off the robot stands at (``at_base`` must be None; the tray is empty there):
        the problem starts with that drop-off's ``from_nav`` row.

    Raises
    ------
    ValueError
        An object without actions (leave it out; it cannot be grasped), an object both
        in ``actions`` and in ``gone``, a load over the capacity, or a load at a drop-off.
    """
    off = set(gone)
    objects = sorted(actions)
    for n in objects:
        if len(actions[n]) == 0:
            raise ValueError(f"object {n} has no actions; leave it out of the remaining problem")
        if n in off:
            raise ValueError(f"object {n} is both to be grasped and gone; pass it in one only")
    cap = costs.capacity
    if load < 0 or (cap is not None and load > cap):
        raise ValueError(f"tray load {load} is outside 0..{cap}")
    if at_dropoff is not None and (at_base is not None or load):
        raise ValueError("at a drop-off the robot is at no base and its tray is empty")
    rows = [(n, s) for n in objects for s in range(len(actions[n]))]
    num = max([len(costs.object_rows), *(n + 1 for n in objects)])
    hits = np.zeros((len(rows), num), dtype=bool)
    for r, (n, s) in enumerate(rows):
        for m in actions[n].blockers[s]:
            if m not in off:
                hits[r, m] = True
    obj = np.asarray([n for n, _ in rows], dtype=np.int64)
    alive = settle_unreachable(obj, hits, num)
    live = sorted({int(n) for n in obj[alive]})
    blocked = {
        n: tuple(int(m) for m in np.flatnonzero(hits[obj == n].any(axis=0)))
        for n in objects
        if n not in live
    }
    sub_object = {n: i for i, n in enumerate(live)}
    kept = [rows[r] for r in np.flatnonzero(alive)]
    virtual = len(live) if cap is not None and load > 0 and at_base is not None else None
    if cap is not None and load > 0 and at_base is None:
        raise ValueError("a loaded tray needs the base the robot stands at")
    used_set = {int(actions[n].base[s]) for n, s in kept}
    if virtual is not None:
        assert at_base is not None
        used_set.add(at_base)
    used = np.array(sorted(used_set), dtype=np.int64)
    sub_of = {int(b): i for i, b in enumerate(used)}
    if at_dropoff is not None:
        start = costs.dropoffs[at_dropoff].from_nav
    else:
        start = costs.start_nav if at_base is None else costs.nav[at_base]
    tray = cap is not None
    acts: list[Action] = []
    for n, s in kept:
        a = actions[n]
        need = tuple(sorted(sub_object[m] for m in a.blockers[s] if m not in off))
        acts.append(
            Action(
                sub_object[n],
                sub_of[int(a.base[s])],
                float(a.time[s]),
                {"grasp": a.grasp[s]},
                need if virtual is None else (*need, virtual),
                int(a.load) if tray else 1,
            )
        )
    if virtual is not None:
        assert at_base is not None
        acts.append(Action(virtual, sub_of[at_base], 0.0, {"virtual": True}, (), load))
    problem = Problem(
        len(live) + (virtual is not None),
        len(used),
        np.ascontiguousarray(start[used]),
        np.ascontiguousarray(costs.nav[np.ix_(used, used)]),
        acts,
        source="remaining objects",
        capacity=cap,
        dropoffs=_sub_dropoffs(costs, used, at_base, at_dropoff),
    )
    return RemainingProblem(problem, live, used, kept, at_base, blocked, virtual, at_dropoff)


def _sub_dropoffs(
    costs: CostModel, used: IntArray, at_base: int | None, at_dropoff: int | None
) -> list[Dropoff]:
    """The cost model's drop-offs with their rows restricted to the bases ``used``; the
    "start" is where the robot stands (no plan visits a drop-off first: kept for
    completeness, the drive there by way of the best base)."""
    out = []
    for e, d in enumerate(costs.dropoffs):
        if at_dropoff is not None:
            frm = costs.dropoffs[at_dropoff].from_nav
            st = 0.0 if e == at_dropoff else float(np.min(frm + d.to_nav, initial=np.inf))
            st = st if np.isfinite(st) else 0.0
        else:
            st = float(d.start_nav if at_base is None else d.to_nav[at_base])
        out.append(
            Dropoff(
                st,
                np.ascontiguousarray(d.to_nav[used]),
                np.ascontiguousarray(d.from_nav[used]),
                float(d.unload_time),
                {"id": d.id},
            )
        )
    return out


def sequence_cost(
    costs: CostModel,
    actions: Mapping[int, ObjectActions],
    sequence: Sequence[tuple[int, int]],
    at_base: int | None,
    gone: Collection[int] = (),
    visits: Sequence[tuple[int, int]] = (),
    load: int = 0,
    at_dropoff: int | None = None,
) -> float:
    """Navigation plus pick time of ``sequence`` ((object, slot) pairs) from ``at_base`` (or
    drop-off ``at_dropoff``), with the drop-off ``visits`` ((grasps before it, drop-off),
    the convention of :meth:`RemainingProblem.visits`): a visit replaces the drive to the
    next base by ``to_nav + unload_time + from_nav`` (the last visit, after every grasp, adds
    ``to_nav + unload_time``). Infinite when an action comes before one of its blockers is
    off the table (in ``gone``, problem objects already off it, or grasped earlier in the
    sequence), or when a grasp would overfill the tray (``load`` slots taken at the start)."""
    total = 0.0
    at = at_base
    off = set(gone)
    cap = costs.capacity
    drop = dict(visits)
    here = at_dropoff
    for i, (n, s) in enumerate(sequence):
        if any(m not in off for m in actions[n].blockers[s]):
            return float("inf")
        k = int(actions[n].base[s])
        d = drop.get(i)
        if d is not None:
            dc = costs.dropoffs[d]
            if at is not None:  # a visit right where the robot stands is no trip
                total += float(dc.to_nav[at]) + float(dc.unload_time)
                here, at, load = d, None, 0
        if here is not None:
            total += float(costs.dropoffs[here].from_nav[k])
            here = None
        else:
            total += float(costs.start_nav[k] if at is None else costs.nav[at, k])
        if cap is not None:
            load += int(actions[n].load)
            if load > cap:
                return float("inf")
        total += float(actions[n].time[s])
        at = k
        off.add(n)
    d = drop.get(len(sequence))
    if d is not None and at is not None:
        total += float(costs.dropoffs[d].to_nav[at]) + float(costs.dropoffs[d].unload_time)
    return total
