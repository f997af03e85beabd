"""Replanning during execution: an object's actions from a new pose, and the remaining problem.

When the wrist camera refines an object's pose, :func:`refine_actions` recomputes that
object's actions with the cost pipeline's own reachability and pick-time model
(:func:`tableclear.reachability.candidates.grasp_candidates`), on the plan's base poses.
:func:`remaining_problem` then builds the sequencing problem of the objects still on the
table, starting from the base pose the robot stands at: its ``start_nav`` is that base's row
of the navigation matrix, so the DP plans "from here".

The base poses stay those of the original cost model: a refined pose's candidates on grid
poses that no object used before have no navigation times yet and are left out (counted in
:attr:`ObjectActions.dropped`). Refinements move objects by millimetres to centimetres, so
these are rare edge-of-reach poses.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from tableclear.costs.problem import CostModel
from tableclear.geometry import FloatArray, IntArray
from tableclear.planning import Plan, Problem
from tableclear.planning.problem import Action
from tableclear.reachability.candidates import grasp_candidates
from tableclear.scene.library import ObjectLibrary, default_library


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
        (A, 6) joint configurations of the pick, or None when only the plan's costs are known
        (actions taken from a :class:`CostModel`, which keeps only the grasp configuration).
    tray
        (A,) tray release branch of each pick, or None (as above).
    dropped
        Candidate base poses outside the cost model's base set, left out.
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

    def __len__(self) -> int:
        return len(self.base)

    @property
    def executable(self) -> bool:
        """Whether the arm's configurations are known (so the picks can be executed)."""
        return self.q_pre is not None

    def at_base(self, k: int) -> int | None:
        """Index of the action at base ``k``, or None when the object has none there."""
        hit = np.flatnonzero(self.base == k)
        return int(hit[0]) if len(hit) else None


def actions_from_costs(costs: CostModel, n: int) -> ObjectActions:
    """The actions of problem object ``n`` as the cost model has them (not executable)."""
    sel = np.flatnonzero(costs.action_object == n)
    obj = costs.scene.objects[costs.object_rows[n]]
    return ObjectActions(
        n,
        obj.class_name,
        costs.action_base[sel].copy(),
        [costs.action_grasp[a] for a in sel],
        costs.action_time[sel].copy(),
        q_grasp=costs.action_q[sel].copy(),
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
) -> ObjectActions:
    """The actions of problem object ``n`` at a new pose, on the cost model's base poses.

    Runs the reachability stage (IK, smooth approach, capsule checks, pick times) for every
    grasp of ``class_name`` at ``T_world_object`` (no cache: refined poses are one-off) and
    keeps, at each of the cost model's base poses, the fastest grasp. Those base poses have
    already passed the room, obstacle and docking filters.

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

    Returns
    -------
    ObjectActions
        Executable actions (possibly none, when the new pose is out of reach).
    """
    lib = library or default_library()
    grasps = lib[class_name].grasps
    T_world_tcps = [T_world_object @ g.T_object_tcp for g in grasps]
    cands = grasp_candidates(costs.robot, costs.scene.table, costs.grid, T_world_tcps, cache=None)
    lookup = _base_lookup(costs)
    g = costs.grid
    best: dict[int, tuple[float, int, int]] = {}  # base -> (time, grasp, row)
    dropped: set[tuple[int, int, int]] = set()
    for gi, c in enumerate(cands):
        for r, (i, j, k) in enumerate(c.index):
            key = (int(i), int(j), int(k) % g.n_yaw)
            b = lookup.get(key)
            if b is None:
                dropped.add(key)
                continue
            t = float(c.time[r])
            if b not in best or t < best[b][0]:
                best[b] = (t, gi, r)
    bases = sorted(best)
    rows = [best[b] for b in bases]

    def stack(attr: str) -> FloatArray:
        if not rows:
            return np.zeros((0, 6))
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
    )


@dataclass(frozen=True)
class RemainingProblem:
    """The sequencing problem of the objects still to grasp, from the robot's base pose.

    Attributes
    ----------
    problem
        The problem; its object ``i`` is ``objects[i]``, its base ``j`` is ``bases[j]``.
    objects
        Problem object indices of the cost model, in sub-problem order.
    bases
        Base indices of the cost model used by the remaining actions.
    slots
        For each sub-problem action, (problem object index, index in its ObjectActions).
    at_base
        Base index the robot stands at (None: the start pose).
    """

    problem: Problem
    objects: list[int]
    bases: IntArray
    slots: list[tuple[int, int]]
    at_base: int | None

    def decode(self, plan: Plan) -> list[tuple[int, int]]:
        """The plan as (problem object index, action slot) pairs, in order."""
        return [self.slots[s.action] for s in plan.sequence]


def remaining_problem(
    costs: CostModel, actions: Mapping[int, ObjectActions], at_base: int | None
) -> RemainingProblem:
    """The problem of grasping every object in ``actions``, starting at base ``at_base``.

    Parameters
    ----------
    costs
        The cost model (base poses and the closed navigation matrix).
    actions
        The current actions of each remaining object (problem object index → actions);
        each needs at least one.
    at_base
        The base the robot stands at, or None for the robot's start pose.

    Raises
    ------
    ValueError
        An object without actions (leave it out; it cannot be grasped).
    """
    objects = sorted(actions)
    for n in objects:
        if len(actions[n]) == 0:
            raise ValueError(f"object {n} has no actions; leave it out of the remaining problem")
    used = (
        np.unique(np.concatenate([actions[n].base for n in objects]))
        if objects
        else np.zeros(0, dtype=np.int64)
    )
    sub_of = {int(b): i for i, b in enumerate(used)}
    start = costs.start_nav if at_base is None else costs.nav[at_base]
    acts: list[Action] = []
    slots: list[tuple[int, int]] = []
    for i, n in enumerate(objects):
        a = actions[n]
        for s in range(len(a)):
            acts.append(Action(i, sub_of[int(a.base[s])], float(a.time[s]), {"grasp": a.grasp[s]}))
            slots.append((n, s))
    problem = Problem(
        len(objects),
        len(used),
        np.ascontiguousarray(start[used]),
        np.ascontiguousarray(costs.nav[np.ix_(used, used)]),
        acts,
        source="remaining objects",
    )
    return RemainingProblem(problem, objects, used.astype(np.int64), slots, at_base)


def sequence_cost(
    costs: CostModel,
    actions: Mapping[int, ObjectActions],
    sequence: Sequence[tuple[int, int]],
    at_base: int | None,
) -> float:
    """Navigation plus pick time of ``sequence`` ((object, slot) pairs) from ``at_base``."""
    total = 0.0
    at = at_base
    for n, s in sequence:
        k = int(actions[n].base[s])
        total += float(costs.start_nav[k] if at is None else costs.nav[at, k])
        total += float(actions[n].time[s])
        at = k
    return total
