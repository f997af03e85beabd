"""The paper's naive baseline (Sec. 5): walk clockwise around the table, grasping on the way.

    "It first selects the nearest base pose along the table's edge and then in turn selects
    base poses clockwise around the table, checking every q cm if any objects can be
    grasped."

Our reading, on the same costs as the other methods (the base poses, actions and navigation
matrix of :class:`~tableclear.costs.problem.CostModel`):

* The walk runs along the table's outline (its edge, in the floor plane), clockwise seen from
  above, starting at the point of the edge nearest to the robot's start position. Stops are
  every ``q`` metres of arc length along it: ``ceil(perimeter / q)`` stops per lap.
* Every base pose of the cost model belongs to the stop nearest (along the edge) to the
  point of the edge closest to the base's centre, so each stop owns the base poses within
  ``±q/2`` of it along the edge.
* At a stop, the robot looks at its base poses from which at least one object not yet
  grasped can be grasped by an action whose blockers are all gone. If there are none it
  drives on; otherwise it takes the one facing the table most squarely (heading closest to
  the direction from the base's centre to the edge), ties broken by the distance to the stop
  point and then by the base index, and grasps from there every object not yet grasped that
  it reaches with such an action, each with its cheapest one, in ascending object index,
  again while those grasps unblock more.
* Laps are repeated until every clearable object is grasped (objects whose blockers can
  never all be cleared are left, as by ``solve()``, and listed in ``plan.left``). While a
  clearable object remains, one of them has an allowed action at some base pose, and every
  base pose belongs to some stop, so each lap grasps at least one object and this ends; in
  practice one lap is enough unless a stop's chosen pose leaves an object that only another
  pose of the same stop reaches, or blockers are cleared behind the robot.
* Rooms (several tables, a tray of limited capacity, drop-offs): each base pose belongs to
  its nearest table; the robot walks one lap of the nearest table that still has something
  to grasp, then of the nearest table not yet walked in this tour, and so on. When the next
  object no longer fits on the tray it first drives to the nearest drop-off, and after the
  last grasp it delivers everything to the nearest one (see :func:`naive_plan`).
* Stops that grasp nothing cost nothing: the plan's cost is that of its grasp sequence, with
  the navigation matrix's time between consecutive grasping base poses (the cost every
  method is scored by). The robot's real drive past empty stops would be at least as long.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tableclear.errors import UserInputError
from tableclear.geometry import BoolArray, FloatArray, IntArray, wrap_angle
from tableclear.planning.blockers import left_reasons
from tableclear.planning.plan import DropoffVisit, Plan, Step
from tableclear.planning.problem import Problem
from tableclear.scene.schema import Table

DEFAULT_STEP = 0.25
"""The paper's q: distance (m) between stops along the table's edge."""


@dataclass(frozen=True)
class EdgeFrame:
    """Arc-length coordinates on a rectangular table's outline.

    ``u`` runs counter-clockwise from the corner at (-L/2, -W/2) in the table frame, so
    clockwise arc length from ``u0`` to ``u`` is ``(u0 - u) mod perimeter``.
    """

    table: Table

    @property
    def perimeter(self) -> float:
        """Length of the outline, m."""
        length, width, _ = self.table.size
        return 2.0 * (length + width)

    def nearest(self, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Nearest outline points (M, 2), world frame, and their ``u`` (M,), of points (M, 2)."""
        length, width, _ = self.table.size
        hx, hy = length / 2, width / 2
        tx, ty, tyaw = self.table.pose
        c, s = math.cos(tyaw), math.sin(tyaw)
        dx, dy = xy[:, 0] - tx, xy[:, 1] - ty
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        # Outside the rectangle the nearest boundary point is the clamped point; inside (not
        # expected for base poses) it is the projection onto the nearest side.
        px, py = np.clip(lx, -hx, hx), np.clip(ly, -hy, hy)
        inside = (np.abs(lx) < hx) & (np.abs(ly) < hy)
        gaps = np.stack([hy + ly, hx - lx, hy - ly, hx + lx], axis=1)  # bottom, right, top, left
        side_in = np.argmin(gaps, axis=1)
        px = np.where(inside & (side_in == 1), hx, np.where(inside & (side_in == 3), -hx, px))
        py = np.where(inside & (side_in == 0), -hy, np.where(inside & (side_in == 2), hy, py))
        # u along bottom (y = -hy, x increasing), right, top (x decreasing), left.
        eps = 1e-12
        u = np.where(
            np.abs(py + hy) <= eps,
            px + hx,
            np.where(
                np.abs(px - hx) <= eps,
                2 * hx + (py + hy),
                np.where(
                    np.abs(py - hy) <= eps,
                    2 * hx + 2 * hy + (hx - px),
                    4 * hx + 2 * hy + (hy - py),
                ),
            ),
        )
        u = np.mod(u, self.perimeter)
        wx, wy = tx + c * px - s * py, ty + s * px + c * py
        return np.column_stack([wx, wy]), u

    def point(self, u: float) -> FloatArray:
        """World point (2,) of the outline at ``u``."""
        length, width, _ = self.table.size
        hx, hy = length / 2, width / 2
        u = u % self.perimeter
        if u < 2 * hx:
            px, py = -hx + u, -hy
        elif u < 2 * hx + 2 * hy:
            px, py = hx, -hy + (u - 2 * hx)
        elif u < 4 * hx + 2 * hy:
            px, py = hx - (u - 2 * hx - 2 * hy), hy
        else:
            px, py = -hx, hy - (u - 4 * hx - 2 * hy)
        tx, ty, tyaw = self.table.pose
        c, s = math.cos(tyaw), math.sin(tyaw)
        return np.array([tx + c * px - s * py, ty + s * px + c * py])

    def distance(self, xy: FloatArray) -> FloatArray:
        """Distance (M,) from points (M, 2) to the outline, m (0 on it)."""
        foot, _ = self.nearest(xy)
        out: FloatArray = np.hypot(*(np.asarray(xy)[:, :2] - foot).T)
        return out


class _Tray:
    """The tray of the naive walk: it unloads at the nearest drop-off when the next object
    no longer fits, and once more at the end (every object delivered)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.capacity = problem.capacity
        self.load = 0
        self.visits: list[DropoffVisit] = []

    def nearest(self, at: int) -> int:
        """The drop-off nearest to base ``at`` (smallest drive there; ties: lowest index)."""
        drops = self.problem.dropoffs
        return min(range(len(drops)), key=lambda d: (float(drops[d].to_nav[at]), d))

    def unload(self, at: int, grasped: int) -> int:
        d = self.nearest(at)
        drop = self.problem.dropoffs[d]
        self.visits.append(
            DropoffVisit(grasped, d, float(drop.to_nav[at]), float(drop.unload_time))
        )
        self.load = 0
        return d

    def before_grasp(self, at: int | None, load: int, grasped: int) -> int | None:
        """Make room for an object of ``load`` slots; the drop-off visited first, if any."""
        if self.capacity is None or at is None or self.load + load <= self.capacity:
            self.load += load
            return None
        if not self.problem.dropoffs:
            raise UserInputError(
                f"naive baseline: the tray holds {self.capacity} slots and the problem has "
                "no drop-off to empty it; add a drop-off or a larger tray"
            )
        d = self.unload(at, grasped)
        self.load = load
        return d


def _nearest_table(tables: list[Table], xy: FloatArray) -> IntArray:
    """Index of the table whose outline is nearest to each point (M, 2); ties: lowest."""
    dist = np.stack([EdgeFrame(t).distance(xy) for t in tables], axis=1)
    return np.argmin(dist, axis=1) if len(xy) else np.zeros(0, dtype=np.int64)


def naive_plan(
    problem: Problem,
    bases: FloatArray,
    tables: Table | Sequence[Table],
    start: tuple[float, float, float],
    q: float = DEFAULT_STEP,
) -> Plan:
    """The naive baseline's plan: stops every ``q`` m clockwise around each table in turn.

    With several tables, every base pose belongs to its nearest table. The robot goes to
    the nearest table that still has something to grasp, walks one lap of it, then on to
    the nearest table not yet walked in this tour, and repeats tours until every clearable
    object is grasped. A table's walk starts at the point of its edge nearest to where the
    robot was when it first came to that table. With a tray of limited capacity, the robot
    drives to the nearest drop-off when the next object no longer fits, and once more
    after the last grasp. With one table and an unlimited tray this is exactly the paper's
    walk (see the module documentation).

    Parameters
    ----------
    problem
        The sequencing problem (its costs are the ones every method is scored by).
    bases
        (K, 3) world poses (x, y, yaw) of the problem's base poses.
    tables
        The table (or tables) the robot walks around.
    start
        The robot's start pose (x, y, yaw).
    q
        Distance between stops along a table's edge, m.

    Returns
    -------
    Plan
        Method ``"naive"``, grasping every clearable object once (the rest in
        ``left``); not optimal, lower bound 0.

    Raises
    ------
    UserInputError
        When ``q`` is not a positive length, ``bases`` does not match the problem, no
        table is given, or the tray overflows with no drop-off.
    """
    if not (math.isfinite(q) and q > 0):
        raise UserInputError(f"naive baseline: q = {q!r} must be a positive distance in m")
    table_list = [tables] if isinstance(tables, Table) else list(tables)
    if not table_list:
        raise UserInputError("naive baseline: no table given")
    bases = np.asarray(bases, dtype=np.float64).reshape(-1, 3)
    if len(bases) != problem.num_bases:
        raise UserInputError(
            f"naive baseline: {len(bases)} base poses given, the problem has {problem.num_bases}"
        )
    t0 = time.perf_counter()
    owner = _nearest_table(table_list, bases[:, :2])
    walks: dict[int, _Walk] = {}

    # Actions per (base, object), cheapest first (ties: lowest index); the first whose
    # blockers are gone is the one taken.
    at_base: dict[int, dict[int, list[int]]] = {}
    for i, a in enumerate(problem.actions):
        at_base.setdefault(a.base, {}).setdefault(a.object, []).append(i)
    for here in at_base.values():
        for acts in here.values():
            acts.sort(key=lambda i: (problem.actions[i].cost, i))

    grasped: set[int] = set()

    def allowed(b: int, o: int) -> int | None:
        for i in at_base.get(b, {}).get(o, []):
            if all(m in grasped for m in problem.actions[i].blockers):
                return i
        return None

    def useful(b: int) -> bool:
        return any(o in left and allowed(b, o) is not None for o in at_base.get(b, {}))

    clearable = problem.clearable()
    left = set(clearable)
    tray = _Tray(problem)
    steps: list[Step] = []
    at: int | None = None
    stops_visited = 0
    laps = 0
    while left:
        laps += 1
        grasped_this_lap = False
        walked: set[int] = set()
        while left:
            pos = np.asarray(start[:2] if at is None else bases[at, :2], dtype=np.float64)
            todo = [
                t
                for t in range(len(table_list))
                if t not in walked and any(useful(int(b)) for b in np.flatnonzero(owner == t))
            ]
            if not todo:
                break
            dist = [float(EdgeFrame(table_list[t]).distance(pos[None])[0]) for t in todo]
            t = todo[int(np.argmin(dist))]
            walked.add(t)
            walk = walks.setdefault(t, _Walk.of(table_list[t], pos, bases, owner == t, q))
            for k in range(walk.n_stops):
                if not left:
                    break
                stops_visited += 1
                mine = [b for b in walk.bases_of(k) if useful(b)]
                if not mine:
                    continue
                b = walk.choose(k, mine, bases)
                grew = True
                while grew:
                    grew = False
                    for o in sorted(o for o in at_base[b] if o in left):
                        ai = allowed(b, o)
                        if ai is None:
                            continue
                        act = problem.actions[ai]
                        d = tray.before_grasp(at, act.load, len(steps))
                        if d is not None:
                            nav = float(problem.dropoffs[d].from_nav[b])
                        else:
                            nav = float(problem.start_nav[b] if at is None else problem.nav[at, b])
                        steps.append(Step(o, b, nav, act.cost, ai))
                        at = b
                        left.discard(o)
                        grasped.add(o)
                        grew = True
                grasped_this_lap = True
        if left and not grasped_this_lap:  # pragma: no cover - see the module docstring
            raise AssertionError("naive baseline made no progress in a lap")
    if problem.dropoffs and at is not None:
        tray.unload(at, len(steps))
    cost = sum(s.nav + s.grasp for s in steps) + sum(v.nav + v.unload for v in tray.visits)
    end = None
    if problem.end_nav is not None and at is not None:
        end = float(problem.end_nav[at])
        cost += end
    return Plan(
        method="naive",
        cost=cost,
        optimal=False,
        lower_bound=0.0,
        sequence=steps,
        end_nav=end,
        solve_time_s=time.perf_counter() - t0,
        stats={
            "q": q,
            "stops_per_lap": sum(w.n_stops for w in walks.values()),
            "stops_visited": stops_visited,
            "laps": laps,
        },
        left=left_reasons(problem, clearable) if len(clearable) < problem.num_objects else [],
        dropoffs=tray.visits,
    )


@dataclass(frozen=True)
class _Walk:
    """The stops of one table's clockwise lap and the base poses each owns."""

    edge: EdgeFrame
    u0: float
    q: float
    n_stops: int
    stop_of: IntArray
    """Per base pose, its stop on this table (-1 for the other tables' poses)."""
    misalign: FloatArray

    @classmethod
    def of(
        cls, table: Table, here: FloatArray, bases: FloatArray, mine: BoolArray, q: float
    ) -> _Walk:
        edge = EdgeFrame(table)
        n_stops = max(1, math.ceil(edge.perimeter / q - 1e-9))
        _, (u0,) = edge.nearest(here[None, :2])
        foot, u = edge.nearest(bases[:, :2]) if len(bases) else (np.zeros((0, 2)), np.zeros(0))
        clockwise = np.mod(u0 - u, edge.perimeter)
        # The stop owning each base: nearest along the walk; past the last stop it wraps to 0.
        stop_of = np.rint(clockwise / q).astype(np.int64) % n_stops
        stop_of[~mine] = -1
        facing = np.arctan2(foot[:, 1] - bases[:, 1], foot[:, 0] - bases[:, 0])
        misalign = np.round(np.abs(wrap_angle(bases[:, 2] - facing)), 9).astype(np.float64)
        return cls(edge, float(u0), q, n_stops, stop_of, misalign)

    def bases_of(self, k: int) -> list[int]:
        """Base poses owned by stop ``k``, ascending."""
        out: list[int] = np.flatnonzero(self.stop_of == k).tolist()
        return out

    def choose(self, k: int, candidates: list[int], bases: FloatArray) -> int:
        """The pose facing the table most squarely; ties: nearest to the stop, lowest index."""
        p = self.edge.point(self.u0 - k * self.q)
        return min(
            candidates,
            key=lambda b: (
                self.misalign[b],
                round(float(np.hypot(*(bases[b, :2] - p))), 9),
                b,
            ),
        )
