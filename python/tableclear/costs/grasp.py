"""Grasp cost: the execution time of one pick, as jerk-limited rest-to-rest joint legs.

A pick is home → pre-grasp → grasp (the straight approach) → close → lift → tray → open →
home. Every leg is a time-optimal, jerk-limited, rest-to-rest joint move with the arm's
velocity, acceleration and jerk limits, i.e. what Ruckig (Berscheid and Kröger, RSS 2021)
computes. For rest-to-rest moves Ruckig's synchronised duration is the largest of the joints'
single-axis minimum times (any joint can be slowed to any longer duration), and each of those
has a closed form, the classic seven-phase S-curve. We evaluate that closed form vectorised
over every candidate and IK branch, and check it against Ruckig itself in the tests
(:func:`ruckig_leg_time`); one Ruckig call from Python per leg would dominate fine grids
(the naive baseline of ``benchmarks/costs.py`` makes those calls).

The approach pre-grasp → grasp is one joint move: with phase synchronisation the joints move
along a straight line in joint space, and the reachability stage rejects branches whose TCP
strays from the straight Cartesian approach by more than a tolerance (see
:mod:`tableclear.reachability.candidates`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from tableclear.errors import UserInputError
from tableclear.geometry import FloatArray, invert
from tableclear.robot._derived import derived
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import RobotModel


def scurve_time(
    dist: FloatArray, v: FloatArray | float, a: FloatArray | float, j: FloatArray | float
) -> FloatArray:
    """Minimum time of a rest-to-rest single-axis move of length ``|dist|``.

    Limits ``v`` (velocity), ``a`` (acceleration) and ``j`` (jerk) broadcast against ``dist``.
    The profile reaches the velocity limit, else the acceleration limit, else neither (a pure
    jerk profile of four equal phases).
    """
    d = np.abs(np.asarray(dist, dtype=np.float64))
    v = np.asarray(v, dtype=np.float64)
    a = np.asarray(a, dtype=np.float64)
    j = np.asarray(j, dtype=np.float64)
    # Time and distance to reach v from rest and stop again.
    t_v = np.where(v * j >= a * a, v / a + a / j, 2.0 * np.sqrt(v / j))
    cruise = d >= v * t_v
    t_cruise = d / v + t_v
    # Peak velocity below v with the acceleration limit reached: vp^2/a + vp a/j = d.
    aj = a / j
    vp = 0.5 * a * (-aj + np.sqrt(aj * aj + 4.0 * d / a))
    t_acc = 2.0 * (vp / a + aj)
    t_jerk = 4.0 * np.cbrt(d / (2.0 * j))
    t_short = np.where(d >= 2.0 * a**3 / (j * j), t_acc, t_jerk)
    out: FloatArray = np.where(cruise, t_cruise, t_short)
    return out


def nearest_equivalent(
    q: FloatArray, q_ref: FloatArray, lower: FloatArray, upper: FloatArray
) -> FloatArray:
    """Per joint, the angle ``q + 2 pi m`` within [lower, upper] closest to ``q_ref``.

    UR joints turn ±360°, so one IK branch has several joint representations; the motion time
    depends on which one the arm moves to. ``q`` is assumed within the limits already.
    """
    q = np.asarray(q, dtype=np.float64)
    best = q.copy()
    best_err = np.abs(q - q_ref)
    for m in (-2, -1, 1, 2):
        cand = q + 2.0 * np.pi * m
        ok = (cand >= lower) & (cand <= upper)
        err = np.where(ok, np.abs(cand - q_ref), np.inf)
        better = err < best_err
        best = np.where(better, cand, best)
        best_err = np.where(better, err, best_err)
    return best


@dataclass(frozen=True)
class GraspTimer:
    """Times picks for one robot: the object-independent parts are computed once.

    Attributes
    ----------
    home
        (D,) home configuration (D joints: 6 for a UR arm).
    tray_q
        (T, D) IK branches of the tray release pose (representations nearest home).
    tray_home_time
        (T,) time of the leg tray → home for each tray branch, s.
    v, a, j
        (D,) joint speed, acceleration and jerk limits.
    lower, upper
        (D,) joint position limits, rad.
    """

    robot: RobotModel
    home: FloatArray
    tray_q: FloatArray
    tray_home_time: FloatArray
    v: FloatArray
    a: FloatArray
    j: FloatArray
    lower: FloatArray
    upper: FloatArray

    @classmethod
    def of(cls, robot: RobotModel) -> GraspTimer:
        """The timer of ``robot``, with its tray branches solved (built once per model; its
        arrays are read-only)."""
        return derived(robot, "grasp-timer", lambda: cls._build(robot))

    @classmethod
    def _build(cls, robot: RobotModel) -> GraspTimer:
        kin = kinematics_of(robot)
        lower, upper = kin.lower.copy(), kin.upper.copy()
        home = kin.home.copy()
        T_base_tcp = robot.tray.place.matrix
        T_arm_flange = invert(robot.T_base_arm) @ T_base_tcp @ invert(robot.T_flange_tcp)
        sols = kin.ik(T_arm_flange)
        tray = sols.q[0][sols.valid[0]]
        if tray.shape[0] == 0:
            raise UserInputError(
                f"robot {robot.name}: the tray release pose is out of the arm's reach; "
                "fix tray.place in the robot file"
            )
        tray = nearest_equivalent(tray, home, lower, upper)
        v, a, j = (x.copy() for x in (kin.velocity, kin.acceleration, kin.jerk))
        t_home = scurve_time(home - tray, v, a, j).max(axis=-1)
        arrays = [home, tray, t_home, v, a, j, lower, upper]
        for x in arrays:
            x.setflags(write=False)
        return cls(robot, *arrays)

    def leg(self, q0: FloatArray, q1: FloatArray) -> FloatArray:
        """Duration of rest-to-rest joint moves q0 → q1 (..., D) → (...), s."""
        d = np.abs(np.asarray(q1) - np.asarray(q0))
        # The single-axis time grows with the distance, so among joints sharing the same
        # limits only the longest move matters: one S-curve per group instead of per joint.
        out: FloatArray | None = None
        for cols, (v, a, j) in self._groups:
            t = scurve_time(d[..., cols].max(axis=-1), v, a, j)
            out = t if out is None else np.maximum(out, t)
        assert out is not None
        return out

    @functools.cached_property
    def _groups(self) -> list[tuple[list[int], tuple[float, float, float]]]:
        # Joints with equal limits, found once per timer (leg() runs per batch of moves).
        groups: dict[tuple[float, float, float], list[int]] = {}
        for i in range(len(self.v)):
            groups.setdefault((float(self.v[i]), float(self.a[i]), float(self.j[i])), []).append(i)
        return [(cols, lim) for lim, cols in groups.items()]

    def chain(
        self, q_pre: FloatArray, q_grasp: FloatArray, q_lift: FloatArray
    ) -> tuple[FloatArray, np.ndarray[tuple[int, ...], np.dtype[np.int64]]]:
        """Pick times (...) and the best tray branch for configurations already unwrapped.

        ``q_pre``, ``q_grasp`` and ``q_lift`` (..., D) must be the representations the arm
        moves through (see :func:`nearest_equivalent`).
        """
        g = self.robot.gripper
        t = self.leg(self.home, q_pre) + self.leg(q_pre, q_grasp) + self.leg(q_grasp, q_lift)
        # lift → tray_k → home, minimised over the tray's IK branches.
        to_tray = self.leg(q_lift[..., None, :], self.tray_q) + self.tray_home_time
        k = np.argmin(to_tray, axis=-1)
        best = np.take_along_axis(to_tray, k[..., None], axis=-1)[..., 0]
        return t + best + g.close_time + g.open_time, k

    def breakdown(
        self, q_pre: FloatArray, q_grasp: FloatArray, q_lift: FloatArray, tray: int
    ) -> dict[str, float]:
        """Every leg's duration for one pick, s (for reports and tests)."""
        g = self.robot.gripper
        qt = self.tray_q[tray]
        return {
            "home_to_pregrasp": float(self.leg(self.home, q_pre)),
            "approach": float(self.leg(q_pre, q_grasp)),
            "close": g.close_time,
            "lift": float(self.leg(q_grasp, q_lift)),
            "to_tray": float(self.leg(q_lift, qt)),
            "open": g.open_time,
            "to_home": float(self.tray_home_time[tray]),
        }


def ruckig_trajectory(
    robot: RobotModel, q0: FloatArray, q1: FloatArray, factor: float = 1.0
) -> Any:
    """Ruckig's time-optimal rest-to-rest trajectory q0 → q1 (a ``ruckig.Trajectory``).

    The arm's velocity, acceleration and jerk limits are scaled by ``factor``, ``factor²``
    and ``factor³``: the nominal trajectory played ``factor`` times faster.

    Phase synchronisation keeps the joints on the straight line q0 → q1 in joint space, the
    path that the collision checks sweep; for rest-to-rest moves it takes exactly as long as
    Ruckig's default time synchronisation, which lets the joints stray from that line (by up
    to 0.25 rad on random UR5e moves).
    """
    from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory

    kin = kinematics_of(robot)
    d = kin.dof
    otg = Ruckig(d)
    inp = InputParameter(d)
    inp.current_position = [float(x) for x in q0]
    inp.target_position = [float(x) for x in q1]
    inp.current_velocity = [0.0] * d
    inp.current_acceleration = [0.0] * d
    inp.target_velocity = [0.0] * d
    inp.target_acceleration = [0.0] * d
    inp.max_velocity = [float(x) * factor for x in kin.velocity]
    inp.max_acceleration = [float(x) * factor**2 for x in kin.acceleration]
    inp.max_jerk = [float(x) * factor**3 for x in kin.jerk]
    inp.synchronization = Synchronization.Phase
    traj = Trajectory(d)
    res = otg.calculate(inp, traj)
    if res not in (Result.Working, Result.Finished):
        raise RuntimeError(
            f"ruckig failed on {inp.current_position} -> {inp.target_position}: {res}"
        )
    return traj


def ruckig_leg_time(robot: RobotModel, q0: FloatArray, q1: FloatArray) -> float:
    """Duration of the rest-to-rest move q0 → q1 computed by Ruckig itself, s (reference)."""
    return float(ruckig_trajectory(robot, q0, q1).duration)
