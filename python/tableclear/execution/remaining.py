"""What is left to plan after a grasp: the sequencing problem of the objects still on the
table, from where the robot stands (:func:`remaining_problem`), and the cost of a sequence
in it (:func:`sequence_cost`). Split from :mod:`tableclear.execution.replan`, which
recomputes one object's actions when the wrist camera refines its pose."""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from tableclear.costs.collisions import settle_unreachable
from tableclear.costs.problem import CostModel
from tableclear.execution.replan import ObjectActions
from tableclear.geometry import IntArray
from tableclear.planning import Plan, Problem
from tableclear.planning.problem import Action, Dropoff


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
