"""The tray during an execution: its load, the drop-off trips the plan in force schedules,
and the drives to and from the drop-offs.

A plan with a tray (``tableclear-scene/2``) interleaves drop-off visits with the grasps
(:attr:`tableclear.planning.Plan.dropoffs`). The executor follows them: :class:`Tray` keeps
the slots taken, the objects on it, and the schedule of the plan in force keyed by object
("after grasping object n, go to drop-off d"), so that a grasp that fails and is retried
keeps its visit; a replan replaces the schedule (:meth:`Tray.follow`, from
:meth:`~tableclear.execution.remaining.RemainingProblem.visits`). :class:`NavGraph` is the
closed navigation matrix with the drop-offs as extra nodes, so that a drive to or from a
drop-off, and a drive between bases whose closed time is a chain through a drop-off, is
recovered like any other (:func:`~tableclear.execution.motion.planned_drive`).

Without a tray (a ``/1`` scene: unlimited capacity, no drop-offs) nothing here changes a
thing: the graph is the base poses' matrix and the schedule stays empty.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from tableclear.costs.navigation import NavWorld
from tableclear.costs.problem import CostModel
from tableclear.execution.motion import BaseDrive, planned_drive
from tableclear.execution.remaining import sequence_cost
from tableclear.execution.replan import ObjectActions
from tableclear.geometry import FloatArray


@dataclass(frozen=True)
class NavGraph:
    """Base poses and drop-offs as nodes of one closed navigation matrix.

    Nodes ``0..K-1`` are the cost model's base poses, node ``K + d`` is drop-off ``d``.
    ``nav[K + d, :K]`` is its ``from_nav`` row, ``nav[:K, K + d]`` its ``to_nav`` column;
    between two drop-offs the cost model keeps no time, so no drive chains through two in a
    row (infinite, 0 on the diagonal).
    """

    poses: FloatArray
    nav: FloatArray
    start: FloatArray
    num_bases: int

    @classmethod
    def of(cls, costs: CostModel) -> NavGraph:
        """The graph of a cost model (just its base poses without drop-offs)."""
        k, drops = len(costs.bases), costs.dropoffs
        if not drops:
            return cls(costs.bases, costs.nav, costs.start_nav, k)
        d = len(drops)
        nav = np.full((k + d, k + d), np.inf)
        nav[:k, :k] = costs.nav
        for i, dc in enumerate(drops):
            nav[:k, k + i] = dc.to_nav
            nav[k + i, :k] = dc.from_nav
            nav[k + i, k + i] = 0.0
        start = np.concatenate([costs.start_nav, [dc.start_nav for dc in drops]])
        poses = np.vstack([costs.bases, np.array([dc.pose for dc in drops], dtype=np.float64)])
        return cls(poses, nav, start, k)

    def node(self, base: int | None, dropoff: int | None) -> int | None:
        """The node of a base or a drop-off (None: the start pose)."""
        return base if dropoff is None else self.num_bases + dropoff

    def time(self, origin: int | None, target: int) -> float:
        """Planned time from node ``origin`` (None: the start pose) to node ``target``, s."""
        return float(self.start[target] if origin is None else self.nav[origin, target])

    def drive(
        self, world: NavWorld, origin: int | None, pose: FloatArray, target: int
    ) -> tuple[BaseDrive, list[int]]:
        """The drive of the planned time and the nodes it passes (``planned_drive``)."""
        return planned_drive(world, self.poses, self.nav, self.start, origin, pose, target)


@dataclass
class Tray:
    """The tray's state and the drop-off schedule of the plan in force.

    Attributes
    ----------
    capacity
        Slots (None: unlimited).
    load
        Slots taken.
    on_tray
        World-model ids of the objects on it.
    delivered
        Objects unloaded at drop-offs so far.
    after
        Problem object → the drop-off visited right after grasping it.
    first
        Drop-off to visit before the next grasp (or, with nothing left, the final one).
    """

    capacity: int | None
    unload_times: list[float]
    load: int = 0
    on_tray: list[str] = field(default_factory=list)
    delivered: int = 0
    after: dict[int, int] = field(default_factory=dict)
    first: int | None = None

    @classmethod
    def of(cls, costs: CostModel) -> Tray:
        """An empty tray of the cost model's capacity, with its drop-offs' unload times."""
        return cls(costs.capacity, [float(d.unload_time) for d in costs.dropoffs])

    def fits(self, load: int) -> bool:
        """Whether an object of ``load`` slots fits on the tray now."""
        return self.capacity is None or self.load + load <= self.capacity

    def holds(self, load: int) -> bool:
        """Whether an object of ``load`` slots fits on the empty tray."""
        return self.capacity is None or load <= self.capacity

    def follow(
        self, sequence: Sequence[tuple[int, int]], visits: Sequence[tuple[int, int]]
    ) -> None:
        """Take the schedule of a plan: its grasps (object, slot) and its visits as (grasps
        before it, drop-off), as :meth:`RemainingProblem.visits` gives them."""
        self.after.clear()
        self.first = None
        for i, d in visits:
            if i == 0:
                self.first = d
            else:
                self.after[sequence[i - 1][0]] = d

    def put(self, n: int, load: int, object_id: str) -> None:
        """Object ``n`` (``load`` slots) is on the tray; its visit, if any, is next."""
        self.load += load
        self.on_tray.append(object_id)
        d = self.after.pop(n, None)
        if d is not None:
            self.first = d

    def unload(self) -> tuple[int, list[str]]:
        """Empty the tray: (slots, object ids) unloaded."""
        out = (self.load, self.on_tray)
        self.delivered += len(self.on_tray)
        self.load, self.on_tray, self.first = 0, [], None
        return out

    def rest_cost(
        self,
        costs: CostModel,
        actions: Mapping[int, ObjectActions],
        head: tuple[int, int],
        rest: Sequence[tuple[int, int]],
        gone: set[int],
    ) -> float:
        """Cost of the plan in force from the pick of ``head`` (object, slot) at the base the
        robot stands at: that pick, then ``rest`` with the scheduled visits; infinite when
        the object does not fit on the tray now or a later grasp overfills it."""
        n, s = head
        a = actions[n]
        if not self.fits(a.load):
            return float("inf")
        visits = [(0, self.after[n])] if n in self.after else []
        visits += [(i + 1, self.after[m]) for i, (m, _) in enumerate(rest) if m in self.after]
        k = int(a.base[s])
        return float(a.time[s]) + sequence_cost(
            costs, actions, rest, k, gone | {n}, visits, self.load + a.load
        )

    def nearest(self, graph: NavGraph, origin: int | None, base: int | None) -> int:
        """The drop-off of the quickest trip from node ``origin``: drive there, unload and
        (when ``base`` is given) drive on to that base."""
        k = graph.num_bases
        cost = [
            graph.time(origin, k + d) + u + (0.0 if base is None else graph.time(k + d, base))
            for d, u in enumerate(self.unload_times)
        ]
        return int(np.argmin(cost))
