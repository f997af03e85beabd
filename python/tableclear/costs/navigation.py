"""Navigation cost: travel time of the differential-drive base between base poses.

Model (``docs/costs.md``):

* The table and every obstacle (as its convex hull) are grown by the footprint's
  circumscribed radius R; the room is shrunk by R. Where the base's centre is outside the
  grown obstacles and inside the shrunk room, the base may turn on the spot.
* Between two such points the base rotates to the first segment's heading, drives each
  segment with a trapezoidal speed profile (rest to rest), turns on the spot at each vertex,
  and rotates to the final yaw. Vertices are the grown obstacles' corners (a visibility
  graph); the time is minimised exactly over all such paths (in Rust, ``src/navigation.rs``).
* A base pose next to the table usually has its centre inside the grown table (its footprint
  is clear, but it could not turn there). It is reached by *docking*: the base drives straight
  along its own heading, forwards or backwards, between the pose and the nearest point of
  that line where it can turn; the swept footprint of that drive must be clear of the table,
  the obstacles and the walls. Poses with no such docking drive are not navigable.

So nav(b, b') = dock(b) + travel(d(b), d(b')) + dock(b'), nav(b, b) = 0, and nav may be
asymmetric (turning around takes time).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import MultiPoint, Polygon
from shapely.geometry.polygon import orient

from tableclear import _core
from tableclear.geometry import BoolArray, FloatArray
from tableclear.robot.model import RobotModel
from tableclear.scene.schema import Scene

MAX_DOCK = 3.0
"""Longest straight docking drive considered, m."""
EPS = 1e-9


def trapezoid(d: FloatArray | float, v: float, a: float) -> FloatArray:
    """Rest-to-rest time over distance ``|d|`` with speed ``v`` and acceleration ``a`` limits."""
    d = np.abs(np.asarray(d, dtype=np.float64))
    out: FloatArray = np.where(d * a >= v * v, d / v + v / a, 2.0 * np.sqrt(d / a))
    return out


def angle_diff(a: FloatArray | float, b: FloatArray | float) -> FloatArray:
    """Smallest absolute difference of angles, in [0, pi]."""
    d = np.mod(np.asarray(b, dtype=np.float64) - a, 2 * np.pi)
    out: FloatArray = np.where(d > np.pi, 2 * np.pi - d, d)
    return out


@dataclass(frozen=True)
class NavWorld:
    """The free plane of the base's centre for one scene and robot.

    Attributes
    ----------
    pieces
        Convex grown obstacles (tables first, in the scene's order), counter-clockwise.
    obstacles
        The real obstacles the footprint must not touch (tables, obstacles of any height).
    room, free_room
        The room bounds and the bounds shrunk by the circumradius (None when unbounded).
    nodes
        (V, 2) visibility-graph nodes: free corners of the pieces and reflex room corners.
    """

    robot: RobotModel
    radius: float
    pieces: tuple[Polygon, ...]
    obstacles: tuple[Polygon, ...]
    room: Polygon | None
    free_room: Polygon | None
    nodes: FloatArray

    @classmethod
    def of(cls, scene: Scene, robot: RobotModel) -> NavWorld:
        """The free plane of ``scene`` for ``robot``'s base."""
        r = robot.base.circumradius
        # Every table and every obstacle, whatever its height: all of them block the base.
        obstacles = (
            *(t.polygon() for t in scene.tables),
            *(o.shape() for o in scene.obstacles),
        )
        pieces = []
        for p in obstacles:
            hull = MultiPoint(list(p.exterior.coords)).convex_hull
            grown = hull.buffer(r, join_style="mitre", mitre_limit=10.0)
            pieces.append(orient(grown, 1.0))
        room = scene.room.bounds_polygon() if scene.room is not None else None
        free_room = None
        if room is not None:
            shrunk = room.buffer(-r, join_style="mitre", mitre_limit=10.0)
            free_room = shrunk if isinstance(shrunk, Polygon) and not shrunk.is_empty else None
            if free_room is None:
                free_room = Polygon()
        cand = [np.asarray(p.exterior.coords)[:-1] for p in pieces]
        if free_room is not None and not free_room.is_empty:
            ring = np.asarray(orient(free_room, 1.0).exterior.coords)[:-1]
            prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
            e1, e2 = ring - prev, nxt - ring
            turn = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
            cand.append(ring[turn < 0])  # reflex corners of a counter-clockwise ring
        pts = np.vstack(cand) if cand else np.zeros((0, 2))
        world = cls(robot, r, tuple(pieces), obstacles, room, free_room, np.zeros((0, 2)))
        keep = world.point_free(pts)
        return cls(robot, r, tuple(pieces), obstacles, room, free_room, pts[keep])

    @cached_property
    def _free_tests(self) -> tuple[tuple[Polygon, ...], Polygon | None]:
        # Boundary points are free: the pieces shrunk by a hair, the free room grown by one
        # (built once per world: point_free runs several times per cost computation).
        shrunk = tuple(p.buffer(-1e-7, join_style="mitre") for p in self.pieces)
        grown = self.free_room.buffer(1e-7) if self.free_room is not None else None
        for g in (*shrunk, grown):
            if g is not None:
                shapely.prepare(g)
        return shrunk, grown

    def point_free(self, pts: FloatArray) -> BoolArray:
        """Whether points (N, 2) are outside every piece's interior and inside the free room."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        ok = np.ones(len(pts), dtype=bool)
        shrunk, grown = self._free_tests
        for p in shrunk:
            ok &= ~shapely.contains_xy(p, pts[:, 0], pts[:, 1])
        if grown is not None:
            ok &= shapely.intersects_xy(grown, pts[:, 0], pts[:, 1])
        return ok

    def nearest_free(self, p: FloatArray) -> tuple[FloatArray, float]:
        """The free point nearest to ``p`` (where the base can turn) and its distance."""
        from shapely.ops import nearest_points, unary_union

        pt = shapely.Point(float(p[0]), float(p[1]))
        blocked = unary_union(list(self.pieces))
        # Without room bounds, a disc around everything stands in for the room.
        room = (
            self.free_room
            if self.free_room is not None
            else pt.buffer(50.0).union(blocked.buffer(1.0))
        )
        target = nearest_points(room.difference(blocked), pt)[0]
        q = np.array([target.x, target.y])
        return q, float(np.hypot(*(q - np.asarray(p[:2], dtype=np.float64))))

    def start_point(self, start: FloatArray) -> FloatArray:
        """Where the base leaves the start pose (3,) from: its docking point, or the nearest
        point where it can turn when it is boxed in (see :func:`navigation_costs`)."""
        pts, _, ok = self.docking(np.asarray(start, dtype=np.float64).reshape(1, 3))
        return pts[0] if ok[0] else self.nearest_free(np.asarray(start, dtype=np.float64))[0]

    def connected(self, pts: FloatArray, start: FloatArray) -> BoolArray:
        """Whether free points (N, 2) lie on the same piece of free floor as ``start`` (2,).

        Obstacles can cut the floor into pieces (walls along a table); there is no drive
        between pieces, so their travel time would be infinite.
        """
        from shapely.ops import unary_union

        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        blocked = unary_union(list(self.pieces))
        if self.free_room is not None:
            room = self.free_room
        else:  # unbounded: a box around everything stands in for the room
            everything = shapely.MultiPoint(np.vstack([pts, np.asarray(start)[None, :2]]))
            room = shapely.box(*everything.union(blocked).bounds).buffer(1.0)
        free = room.difference(blocked)
        parts = list(getattr(free, "geoms", [free]))
        if not parts:
            return np.zeros(len(pts), dtype=bool)
        here = shapely.Point(float(start[0]), float(start[1]))
        home = min(parts, key=here.distance)
        out: BoolArray = shapely.intersects_xy(home.buffer(1e-6), pts[:, 0], pts[:, 1])
        return out

    @cached_property
    def _halfplane_list(self) -> list[tuple[FloatArray, FloatArray]]:
        out = []
        for p in self.pieces:
            v = np.asarray(p.exterior.coords)[:-1]
            e = np.roll(v, -1, axis=0) - v
            n = np.column_stack([e[:, 1], -e[:, 0]])
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            out.append((n, np.einsum("ij,ij->i", n, v)))
        return out

    def _halfplanes(self) -> list[tuple[FloatArray, FloatArray]]:
        return self._halfplane_list

    def docking(self, bases: FloatArray) -> tuple[FloatArray, FloatArray, BoolArray]:
        """Docking points (K, 2), straight docking distances (K,) and navigability (K,).

        For each base pose, the shortest straight drive along its heading (either way) to a
        point where the base can turn, whose swept footprint is clear.
        """
        bases = np.asarray(bases, dtype=np.float64).reshape(-1, 3)
        k = len(bases)
        p0 = bases[:, :2]
        u = np.column_stack([np.cos(bases[:, 2]), np.sin(bases[:, 2])])
        best_s = np.full(k, np.inf)
        best_p = p0.copy()
        free0 = self.point_free(p0)
        best_s[free0] = 0.0
        hp = self._halfplanes()
        todo = np.flatnonzero(~free0)
        for sign in (-1.0, 1.0):
            if not len(todo):
                break
            d = sign * u[todo]
            s = np.zeros(len(todo))
            # March out of the pieces: jump to the exit of every piece containing the point.
            for _ in range(len(hp) + 1):
                pt = p0[todo] + s[:, None] * d
                moved = np.zeros(len(todo), dtype=bool)
                for n, c in hp:
                    inside = np.all(pt @ n.T < c - 1e-9, axis=1)
                    if not inside.any():
                        continue
                    nd = d @ n.T
                    with np.errstate(divide="ignore", invalid="ignore"):
                        t = np.where(nd > 1e-12, (c - pt @ n.T) / nd, np.inf)
                    exit_t = t.min(axis=1)
                    s = np.where(inside, s + exit_t + 1e-6, s)
                    moved |= inside
                if not moved.any():
                    break
            pt = p0[todo] + s[:, None] * d
            ok = (s <= MAX_DOCK) & self.point_free(pt)
            ok[ok] &= self._sweep_clear(bases[todo][ok], sign * s[ok])
            better = ok & (s < best_s[todo])
            best_s[todo[better]] = s[better]
            best_p[todo[better]] = pt[better]
        nav_ok = np.isfinite(best_s)
        return best_p, np.where(nav_ok, best_s, 0.0), nav_ok

    def _sweep_clear(self, bases: FloatArray, travel: FloatArray) -> BoolArray:
        """Whether the footprint swept along its heading by ``travel`` (signed) is clear."""
        b = self.robot.base
        hx, hy = b.length / 2, b.width / 2
        lo = np.minimum(-hx, -hx + travel)
        hi = np.maximum(hx, hx + travel)
        c, s = np.cos(bases[:, 2]), np.sin(bases[:, 2])
        local = np.stack(
            [
                np.column_stack([lo, -np.full_like(lo, hy)]),
                np.column_stack([hi, -np.full_like(lo, hy)]),
                np.column_stack([hi, np.full_like(lo, hy)]),
                np.column_stack([lo, np.full_like(lo, hy)]),
            ],
            axis=1,
        )
        wx = bases[:, None, 0] + c[:, None] * local[..., 0] - s[:, None] * local[..., 1]
        wy = bases[:, None, 1] + s[:, None] * local[..., 0] + c[:, None] * local[..., 1]
        rects = shapely.polygons(np.stack([wx, wy], axis=-1))
        ok = np.ones(len(bases), dtype=bool)
        for o in self.obstacles:
            ok &= ~shapely.intersects(rects, o)
        if self.room is not None:
            ok &= shapely.covered_by(rects, self.room)
        out: BoolArray = ok
        return out

    def segment_free(self, p: FloatArray, q: FloatArray) -> bool:
        """Shapely check of one segment against the grown obstacles and the free room."""
        line = shapely.LineString([tuple(p), tuple(q)]) if np.any(p != q) else shapely.Point(p)
        for piece in self.pieces:
            if line.intersects(piece.buffer(-1e-6, join_style="mitre")):
                return False
        return self.free_room is None or bool(self.free_room.buffer(1e-6).covers(line))

    def _kernel_args(self) -> tuple[FloatArray, npt.NDArray[np.int64], FloatArray]:
        verts = [np.asarray(p.exterior.coords)[:-1] for p in self.pieces]
        starts = np.cumsum([0] + [len(v) for v in verts]).astype(np.int64)
        pieces = np.vstack(verts) if verts else np.zeros((0, 2))
        if self.free_room is not None and not self.free_room.is_empty:
            ring = np.asarray(self.free_room.exterior.coords)
            walls = np.column_stack([ring[:-1], ring[1:]])
        else:
            walls = np.zeros((0, 4))
        return pieces, starts, walls

    def limits(self) -> FloatArray:
        """[v, a, w, alpha] of the base."""
        return np.array(self.robot.base.limits)

    def travel_rows(
        self, pts: FloatArray, yaw: FloatArray, dock: FloatArray, rows: npt.NDArray[np.int64]
    ) -> FloatArray:
        """Rows of the travel-time matrix between docking points (Rust kernel)."""
        pieces, starts, walls = self._kernel_args()
        return _core.nav_rows(
            np.ascontiguousarray(pieces, dtype=np.float64),
            starts,
            np.ascontiguousarray(walls, dtype=np.float64),
            np.ascontiguousarray(self.nodes, dtype=np.float64),
            np.ascontiguousarray(pts, dtype=np.float64),
            np.ascontiguousarray(yaw, dtype=np.float64),
            np.ascontiguousarray(dock, dtype=np.float64),
            self.limits(),
            np.ascontiguousarray(rows, dtype=np.int64),
            holonomic=self.robot.base.drive == "holonomic",
        )


@dataclass(frozen=True)
class NavCosts:
    """The navigation matrix and the times from the start pose.

    Attributes
    ----------
    matrix
        (K, K) seconds, ``matrix[i, j]`` from base i to base j.
    start
        (K,) seconds from the robot's start pose.
    dock_point, dock_length
        (K, 2) docking points and (K,) straight docking drives, m.
    warnings
        Approximations made (a boxed-in start pose).
    extra_start, extra_to, extra_from
        For D extra poses (the drop-offs), (D,) seconds from the start, (D, K) from base k
        to pose d (``extra_to[d, k]``) and (D, K) from pose d to base k.
    """

    matrix: FloatArray
    start: FloatArray
    dock_point: FloatArray
    dock_length: FloatArray
    warnings: list[str]
    extra_start: FloatArray = field(default_factory=lambda: np.zeros(0))
    extra_to: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    extra_from: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    extra_between: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))


def navigation_costs(
    world: NavWorld, bases: FloatArray, start: FloatArray, extra: FloatArray | None = None
) -> NavCosts:
    """Travel times between navigable base poses (K, 3) and from ``start`` (3,); and
    between the bases, the start and ``extra`` poses (D, 3, the drop-offs), reached the same
    way (docking drives included).

    Raises
    ------
    ValueError
        When a base, an extra or the start pose is not navigable (filter bases with
        :meth:`NavWorld.docking` first).
    """
    bases = np.asarray(bases, dtype=np.float64).reshape(-1, 3)
    more = np.zeros((0, 3)) if extra is None else np.asarray(extra, dtype=np.float64).reshape(-1, 3)
    poses = np.vstack([bases, more, start])
    pts, s, ok = world.docking(poses)
    if not ok[: len(bases)].all():
        raise ValueError("navigation_costs: some base poses are not navigable")
    if not ok[len(bases) : -1].all():
        raise ValueError("navigation_costs: some extra poses (drop-offs) are not navigable")
    warnings = []
    if not ok[-1]:
        # A start pose too close to a wall or the table to turn, with no straight way out.
        # Rather than fail, leave it for the nearest point where the base can turn, timed as
        # a straight drive; a real base would need a multi-point manoeuvre, so say so.
        pts[-1], s[-1] = world.nearest_free(poses[-1, :2])
        warnings.append(
            f"the start pose ({', '.join(f'{x:.3f}' for x in start)}) is boxed in: the base "
            "can neither turn there nor drive straight out along its heading; its first leg "
            f"is timed as a {s[-1]:.2f} m straight drive to the nearest point where it can turn "
            "(an approximation)"
        )
    b = world.robot.base
    dock = trapezoid(s, b.max_linear_speed, b.max_linear_acceleration)
    dock = np.where(s > 0, dock, 0.0)
    k, n = len(bases), len(poses) - 1
    # The (K + D) x (K + D) block, then the start's row separately (no copy of a large matrix).
    m = world.travel_rows(pts[:n], poses[:n, 2], dock[:n], np.arange(n, dtype=np.int64))
    row = world.travel_rows(pts, poses[:, 2], dock, np.array([n], dtype=np.int64))
    to, frm, st = m[:k, k:n].T.copy(), m[k:n, :k].copy(), row[0, k:n].copy()
    # An extra pose that is a base pose (or the start) is already there: no docking out and
    # back in (the kernel's zero diagonal, which only knows equal indices).
    for d in range(n - k):
        same = np.all(np.abs(bases - more[d]) < 1e-9, axis=1)
        to[d, same], frm[d, same] = 0.0, 0.0
        if np.all(np.abs(more[d] - np.asarray(start, dtype=np.float64)) < 1e-9):
            st[d] = 0.0
    out_m = m[:k, :k] if n == k else m[:k, :k].copy()
    between = m[k:n, k:n].copy()
    return NavCosts(out_m, row[0, :k].copy(), pts[:k], s[:k], warnings, st, to, frm, between)


def reference_path(
    world: NavWorld, a: FloatArray, b: FloatArray
) -> tuple[float, list[tuple[float, float]]]:
    """Least travel time and its polyline between two free points with yaws (pure Python).

    An independent Dijkstra over (node, previous node) states; the tests compare it with the
    Rust kernel and check its path with shapely. ``a`` and ``b`` are (x, y, yaw) with free
    centres (no docking).
    """
    v, acc, w, al = world.robot.base.limits
    pa, pb = np.asarray(a[:2], float), np.asarray(b[:2], float)
    if np.hypot(*(pb - pa)) < EPS:
        return float(trapezoid(angle_diff(a[2], b[2]), w, al)), [
            (float(pa[0]), float(pa[1])),
            (float(pb[0]), float(pb[1])),
        ]
    pts = [pa, *world.nodes, pb]
    goal = len(pts) - 1

    def heading(i: int, j: int) -> float:
        d = pts[j] - pts[i]
        return float(np.arctan2(d[1], d[0]))

    def dist(i: int, j: int) -> float:
        return float(np.hypot(*(pts[j] - pts[i])))

    # State: (node, heading on arrival); the start has heading yaw_a.
    heap: list[tuple[float, int, float, tuple[int, ...]]] = [(0.0, 0, float(a[2]), (0,))]
    done: set[tuple[int, int]] = set()
    while heap:
        t, i, h, path = heapq.heappop(heap)
        if i == goal:
            return t, [(float(pts[k][0]), float(pts[k][1])) for k in path]
        key = (i, path[-2] if len(path) > 1 else -1)
        if key in done:
            continue
        done.add(key)
        for j in range(1, len(pts)):
            if j == i or not world.segment_free(pts[i], pts[j]):
                continue
            d = dist(i, j)
            hj = heading(i, j) if d > EPS else h
            c = t + float(trapezoid(angle_diff(h, hj), w, al)) + float(trapezoid(d, v, acc))
            if j == goal:
                c += float(trapezoid(angle_diff(hj, b[2]), w, al))
            heapq.heappush(heap, (c, j, hj, (*path, j)))
    return float("inf"), []
