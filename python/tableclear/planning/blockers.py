"""The largest clearable set: the sub-problem of the clearable objects and why others stay.

An object can be cleared only if one of its actions has every blocker cleared first. The
clearable set (the Rust closure, :meth:`Problem.clearable`) is the unique largest set of
objects any plan can grasp. :func:`clearable_subproblem` builds the problem over exactly
those objects (re-indexed, blockers mapped, actions whose blockers include an unclearable
object dropped; tray and drop-offs carried along, loads kept) with the maps back; :func:`left_reasons` says, per object left, what hits
it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from tableclear.planning.problem import Action, Problem


@dataclass(frozen=True)
class Subproblem:
    """A problem over the clearable objects, and how its indices map back.

    Parameters
    ----------
    problem
        Objects ``0..len(objects)-1``, the same bases and navigation.
    objects
        Original object index of each sub-problem object.
    actions
        Original action index of each sub-problem action.
    """

    problem: Problem
    objects: list[int]
    actions: list[int]


def clearable_subproblem(problem: Problem, clearable: Sequence[int]) -> Subproblem:
    """The problem restricted to ``clearable`` (which must be closed: see module doc)."""
    keep = sorted(clearable)
    new_index = {n: i for i, n in enumerate(keep)}
    acts: list[Action] = []
    origin: list[int] = []
    for ai, a in enumerate(problem.actions):
        if a.object not in new_index or any(m not in new_index for m in a.blockers):
            continue
        blockers = tuple(new_index[m] for m in a.blockers)
        acts.append(Action(new_index[a.object], a.base, a.cost, a.extra, blockers, a.load))
        origin.append(ai)
    objs = problem.extra.get("objects")
    extra = dict(problem.extra)
    if isinstance(objs, list) and len(objs) == problem.num_objects:
        extra["objects"] = [objs[n] for n in keep]
    sub = Problem(
        len(keep),
        problem.num_bases,
        problem.start_nav,
        problem.nav,
        acts,
        end_nav=problem.end_nav,
        extra=extra,
        source=problem.source,
        capacity=problem.capacity,
        dropoffs=problem.dropoffs,
    )
    return Subproblem(sub, keep, origin)


def left_reasons(problem: Problem, clearable: Sequence[int]) -> list[dict[str, object]]:
    """``{"object": n, "reason": ...}`` for every object outside ``clearable``, ascending.

    When one unclearable object blocks every action of ``n`` the reason names it ("every
    grasp of X hits Y"); otherwise it lists the unclearable objects its actions hit.
    """
    ok = set(clearable)
    out: list[dict[str, object]] = []
    for n in range(problem.num_objects):
        if n in ok:
            continue
        hits = [{m for m in a.blockers if m not in ok} for a in problem.actions if a.object == n]
        common = set.intersection(*hits) if hits else set()
        name = problem.object_name(n)
        if common:
            who = " and ".join(problem.object_name(m) for m in sorted(common))
            reason = f"every grasp of {name} hits {who}"
        else:
            union = sorted(set().union(*hits))
            who = ", ".join(problem.object_name(m) for m in union)
            reason = f"every grasp of {name} hits at least one of: {who}"
        out.append({"object": n, "reason": f"{reason} (which cannot be cleared either)"})
    return out
