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
* Stops that grasp nothing cost nothing: the plan's cost is that of its grasp sequence, with
  the navigation matrix's time between consecutive grasping base poses (the cost every
  method is scored by). The robot's real drive past empty stops would be at least as long.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from tableclear.errors import UserInputError
from tableclear.geometry import FloatArray, wrap_angle
from tableclear.planning.blockers import left_reasons
from tableclear.planning.plan import Plan, Step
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


def naive_plan(
    problem: Problem,
    bases: FloatArray,
    table: Table,
    start: tuple[float, float, float],
    q: float = DEFAULT_STEP,
) -> Plan:
    """The naive baseline's plan: stops every ``q`` m clockwise around the table.

    Parameters
    ----------
    problem
        The sequencing problem (its costs are the ones every method is scored by).
    bases
        (K, 3) world poses (x, y, yaw) of the problem's base poses.
    table
        The table the robot walks around.
    start
        The robot's start pose (x, y, yaw).
    q
        Distance between stops along the table's edge, m.

    Returns
    -------
    Plan
        Method ``"naive"``, grasping every clearable object once (the rest in
        ``left``); not optimal, lower bound 0.

    Raises
    ------
    UserInputError
        When ``q`` is not a positive length or ``bases`` does not match the problem.
    """
    if not (math.isfinite(q) and q > 0):
        raise UserInputError(f"naive baseline: q = {q!r} must be a positive distance in m")
    bases = np.asarray(bases, dtype=np.float64).reshape(-1, 3)
    if len(bases) != problem.num_bases:
        raise UserInputError(
            f"naive baseline: {len(bases)} base poses given, the problem has {problem.num_bases}"
        )
    t0 = time.perf_counter()
    edge = EdgeFrame(table)
    n_stops = max(1, math.ceil(edge.perimeter / q - 1e-9))
    _, (u0,) = edge.nearest(np.array([start[:2]], dtype=np.float64))
    foot, u = edge.nearest(bases[:, :2]) if len(bases) else (np.zeros((0, 2)), np.zeros(0))
    clockwise = np.mod(u0 - u, edge.perimeter)
    # The stop owning each base: nearest along the walk; past the last stop it wraps to 0.
    stop_of = np.rint(clockwise / q).astype(np.int64) % n_stops
    facing = np.arctan2(foot[:, 1] - bases[:, 1], foot[:, 0] - bases[:, 0])
    misalign = np.round(np.abs(wrap_angle(bases[:, 2] - facing)), 9)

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

    clearable = problem.clearable()
    left = set(clearable)
    steps: list[Step] = []
    at: int | None = None
    stops_visited = 0
    laps = 0
    while left:
        laps += 1
        grasped_this_lap = False
        for k in range(n_stops):
            if not left:
                break
            stops_visited += 1
            mine = [
                b
                for b in np.flatnonzero(stop_of == k).tolist()
                if any(o in left and allowed(b, o) is not None for o in at_base.get(b, {}))
            ]
            if not mine:
                continue
            p = edge.point(u0 - k * q)
            b = min(
                mine,
                key=lambda b: (
                    misalign[b],
                    round(float(np.hypot(*(bases[b, :2] - p))), 9),
                    b,
                ),
            )
            grew = True
            while grew:
                grew = False
                for o in sorted(o for o in at_base[b] if o in left):
                    ai = allowed(b, o)
                    if ai is None:
                        continue
                    nav = float(problem.start_nav[b] if at is None else problem.nav[at, b])
                    steps.append(Step(o, b, nav, problem.actions[ai].cost, ai))
                    at = b
                    left.discard(o)
                    grasped.add(o)
                    grew = True
            grasped_this_lap = True
        if left and not grasped_this_lap:  # pragma: no cover - see the module docstring
            raise AssertionError("naive baseline made no progress in a lap")
    cost = sum(s.nav + s.grasp for s in steps)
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
        stats={"q": q, "stops_per_lap": n_stops, "stops_visited": stops_visited, "laps": laps},
        left=left_reasons(problem, clearable) if len(clearable) < problem.num_objects else [],
    )
