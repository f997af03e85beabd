"""Motions of the simulated robot: base drives and arm legs, as functions of time.

* The base drives a leg as the navigation model of :mod:`tableclear.costs.navigation` says:
  the straight docking drive out of the start base pose, a turn on the spot to each segment
  of the shortest path around the grown obstacles, each segment with a trapezoidal
  rest-to-rest speed profile, a turn to the final yaw, and the straight docking drive in.
  Executed with nominal limits, the leg takes exactly the modelled time.
* The arm executes each leg of a pick with Ruckig (jerk-limited, time-optimal, rest to rest).

A *speed factor* ``f`` models a controller that runs faster (f > 1) or slower than planned:
the motion is the nominal one played back time-scaled, so it takes ``T / f`` (for the
base: speed ``f v`` and acceleration ``f² a``; for the arm: Ruckig's limits scaled by f, f²
and f³, which gives the same time-scaled trajectory).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from tableclear.costs.grasp import ruckig_trajectory
from tableclear.costs.navigation import NavWorld, angle_diff, reference_path, trapezoid
from tableclear.geometry import FloatArray, wrap_angle
from tableclear.robot.model import RobotModel

EPS = 1e-9


def trapezoid_distance(t: FloatArray | float, d: float, v: float, a: float) -> FloatArray:
    """Distance covered at time ``t`` by the rest-to-rest trapezoid profile over ``d`` ≥ 0.

    The profile of :func:`tableclear.costs.navigation.trapezoid`: accelerate at ``a`` to
    ``v`` (or to the peak of a triangle when ``d`` is short), cruise, decelerate.
    """
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, None)
    if d <= 0:
        return np.zeros_like(t)
    total = float(trapezoid(d, v, a))
    if d * a >= v * v:
        ta, vp = v / a, v
    else:
        ta = float(np.sqrt(d / a))
        vp = a * ta
    t = np.minimum(t, total)
    tc = total - 2 * ta
    s_acc = 0.5 * a * np.minimum(t, ta) ** 2
    s_cruise = vp * np.clip(t - ta, 0.0, tc)
    td = np.clip(t - ta - tc, 0.0, ta)
    s_dec = vp * td - 0.5 * a * td**2
    out: FloatArray = np.minimum(s_acc + s_cruise + s_dec, d)
    return out


@dataclass(frozen=True)
class Primitive:
    """One rest-to-rest base motion: a straight drive or a turn on the spot.

    Attributes
    ----------
    kind
        ``"drive"`` (from ``start`` to ``end`` at constant yaw, forwards or backwards) or
        ``"turn"`` (at ``start``, from ``yaw0`` to ``yaw1`` the short way round).
    duration
        Time at the nominal limits, s.
    """

    kind: str
    start: tuple[float, float]
    end: tuple[float, float]
    yaw0: float
    yaw1: float
    duration: float

    def pose_at(self, t: FloatArray, v: float, a: float, w: float, alpha: float) -> FloatArray:
        """Base poses (n, 3) at times ``t`` since the primitive's start, nominal limits."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        p0, p1 = np.asarray(self.start), np.asarray(self.end)
        out = np.empty((len(t), 3))
        if self.kind == "drive":
            d = float(np.hypot(*(p1 - p0)))
            s = trapezoid_distance(t, d, v, a)
            frac = s / d if d > EPS else np.zeros_like(s)
            out[:, :2] = p0 + frac[:, None] * (p1 - p0)
            out[:, 2] = self.yaw0
        else:
            turn = float(wrap_angle(self.yaw1 - self.yaw0))
            s = trapezoid_distance(t, abs(turn), w, alpha)
            out[:, :2] = p0
            out[:, 2] = wrap_angle(self.yaw0 + np.sign(turn) * s)
        return out


@dataclass(frozen=True)
class BaseDrive:
    """A whole drive between two base poses as a chain of primitives.

    Attributes
    ----------
    primitives
        The motions in order.
    duration
        Time at the nominal limits, s: the modelled navigation time.
    path
        Polyline (x, y) of the base's centre.
    """

    robot: RobotModel
    primitives: tuple[Primitive, ...]

    @property
    def duration(self) -> float:
        """Time at the nominal limits, s."""
        return float(sum(p.duration for p in self.primitives))

    @property
    def path(self) -> list[tuple[float, float]]:
        """Polyline of the base's centre (consecutive duplicates removed)."""
        pts: list[tuple[float, float]] = []
        for p in self.primitives:
            for q in (p.start, p.end):
                if not pts or np.hypot(q[0] - pts[-1][0], q[1] - pts[-1][1]) > EPS:
                    pts.append(q)
        return pts

    def then(self, other: BaseDrive) -> BaseDrive:
        """This drive followed by ``other``."""
        return BaseDrive(self.robot, self.primitives + other.primitives)

    def poses(self, t: FloatArray, factor: float = 1.0) -> FloatArray:
        """Base poses (n, 3) at times ``t`` (s since the drive's start) with a speed factor."""
        v, a, w, al = self.robot.base.limits
        lim, rot = (v, a), (w, al)
        tau = np.atleast_1d(np.asarray(t, dtype=np.float64)) * factor  # nominal time
        out = np.empty((len(tau), 3))
        start = 0.0
        for i, p in enumerate(self.primitives):
            last = i == len(self.primitives) - 1
            sel = (tau >= start) & ((tau < start + p.duration) | last)
            if sel.any():
                out[sel] = p.pose_at(tau[sel] - start, *lim, *rot)
            start += p.duration
        if not self.primitives:
            out[:] = np.nan
        return out


def _turn(p: tuple[float, float], yaw0: float, yaw1: float, w: float, alpha: float) -> Primitive:
    return Primitive("turn", p, p, yaw0, yaw1, float(trapezoid(angle_diff(yaw0, yaw1), w, alpha)))


def base_drive(world: NavWorld, pose_a: FloatArray, pose_b: FloatArray) -> BaseDrive:
    """The direct drive between two base poses, as the navigation model times it.

    Docking drives out of ``pose_a`` and into ``pose_b`` when they are too close to the table
    to turn, and the least-time path between the docking points (:func:`reference_path`).
    A pose equal to ``pose_a`` gives an empty drive.
    """
    rob = world.robot
    b = rob.base
    v, a, w, al = b.limits
    pa, pb = np.asarray(pose_a, dtype=np.float64), np.asarray(pose_b, dtype=np.float64)
    if np.allclose(pa, pb, atol=1e-9):
        return BaseDrive(rob, ())
    dock, dist, _ = world.docking(np.vstack([pa, pb]))
    da = (float(dock[0][0]), float(dock[0][1]))
    db = (float(dock[1][0]), float(dock[1][1]))
    xa, xb = (float(pa[0]), float(pa[1])), (float(pb[0]), float(pb[1]))
    prims: list[Primitive] = []
    if dist[0] > 0:
        prims.append(
            Primitive("drive", xa, da, float(pa[2]), float(pa[2]), float(trapezoid(dist[0], v, a)))
        )
    _, line = reference_path(world, np.array([*da, pa[2]]), np.array([*db, pb[2]]))
    if not line:
        raise ValueError(f"no path from {pa.tolist()} to {pb.tolist()}")
    yaw = float(pa[2])
    for p, q in itertools.pairwise(line):
        d = float(np.hypot(q[0] - p[0], q[1] - p[1]))
        if d <= EPS:
            continue
        heading = float(np.arctan2(q[1] - p[1], q[0] - p[0]))
        prims.append(_turn(p, yaw, heading, w, al))
        prims.append(Primitive("drive", p, q, heading, heading, float(trapezoid(d, v, a))))
        yaw = heading
    prims.append(_turn(db, yaw, float(pb[2]), w, al))
    if dist[1] > 0:
        prims.append(
            Primitive("drive", db, xb, float(pb[2]), float(pb[2]), float(trapezoid(dist[1], v, a)))
        )
    # Zero-length turns carry no information; drop them.
    return BaseDrive(rob, tuple(p for p in prims if p.duration > 0))


@dataclass(frozen=True)
class ArmLeg:
    """One rest-to-rest joint move computed by Ruckig.

    Attributes
    ----------
    q0, q1
        Start and goal configurations (D,), rad.
    duration
        Executed duration (with the speed factor), s.
    """

    q0: tuple[float, ...]
    q1: tuple[float, ...]
    duration: float
    factor: float
    _trajectory: object

    def positions(self, t: FloatArray) -> FloatArray:
        """Joint positions (n, D) at times ``t`` since the leg's start (clamped to it)."""
        tt = np.clip(np.atleast_1d(np.asarray(t, dtype=np.float64)), 0.0, self.duration)
        traj = self._trajectory
        if traj is None:
            return np.tile(np.asarray(self.q1), (len(tt), 1))
        out = np.empty((len(tt), len(self.q1)))
        for i, ti in enumerate(tt):
            pos, _, _ = traj.at_time(float(ti))  # type: ignore[attr-defined]
            out[i] = pos
        return out


def arm_leg(robot: RobotModel, q0: FloatArray, q1: FloatArray, factor: float = 1.0) -> ArmLeg:
    """The Ruckig trajectory q0 → q1 (rest to rest) with limits scaled by ``factor``.

    Velocity, acceleration and jerk limits scaled by f, f² and f³ give the nominal
    trajectory played ``f`` times faster, so its duration is the nominal one over f.
    """
    q0a, q1a = np.asarray(q0, dtype=np.float64), np.asarray(q1, dtype=np.float64)
    key0, key1 = tuple(float(x) for x in q0a), tuple(float(x) for x in q1a)
    # Ruckig reports a zero-length move as an error on some versions; it takes no time.
    if np.abs(q1a - q0a).max() < 1e-12:
        return ArmLeg(key0, key1, 0.0, factor, None)
    traj = ruckig_trajectory(robot, q0a, q1a, factor)
    return ArmLeg(key0, key1, float(traj.duration), factor, traj)


def planned_drive(
    world: NavWorld,
    bases: FloatArray,
    nav: FloatArray,
    start_nav: FloatArray,
    origin: int | None,
    start_pose: FloatArray,
    target: int,
    tol: float = 1e-6,
) -> tuple[BaseDrive, list[int]]:
    """The drive whose nominal time is the planned ``nav`` entry, and the bases it passes.

    The cost model min-plus closes the navigation matrix: where stopping over at another base
    pose beats the direct path, the planned time is that of the chain. Such a chain is
    recovered from the closed matrix (a base ``k`` with ``nav[i, k] + nav[k, j] = nav[i, j]``)
    and driven leg by leg.

    Parameters
    ----------
    world
        The scene's free plane.
    bases, nav, start_nav
        (K, 3) base poses and the (closed) times between them and from the start pose.
    origin
        Base index the robot is at, or None at ``start_pose``.
    target
        Base index to reach.

    Returns
    -------
    tuple
        The drive and the base indices passed on the way (empty for a direct drive).
    """

    def row(i: int | None) -> FloatArray:
        return start_nav if i is None else nav[i]

    def pose(i: int | None) -> FloatArray:
        return np.asarray(start_pose, dtype=np.float64) if i is None else bases[i]

    def solve(i: int | None, j: int, depth: int) -> tuple[BaseDrive, list[int]]:
        direct = base_drive(world, pose(i), bases[j])
        want = float(row(i)[j])
        if direct.duration <= want + tol or depth > len(bases):
            return direct, []
        r = row(i)
        via = r + nav[:, j]
        via[j] = np.inf
        if i is not None:
            via[i] = np.inf
        k = int(np.argmin(via))
        if not via[k] <= want + tol:
            return direct, []  # not a chain: keep the direct drive (reported as a deviation)
        d1, v1 = solve(i, k, depth + 1)
        d2, v2 = solve(k, j, depth + 1)
        return d1.then(d2), [*v1, k, *v2]

    return solve(origin, target, 0)
