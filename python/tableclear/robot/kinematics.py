"""Batch forward and inverse kinematics of the arm, computed by the Rust core.

One interface, :class:`Kinematics`, serves both kinds of arm a robot file can name:

- :class:`ArmKinematics`, a UR-family arm from its DH lengths: the analytic batch IK returns
  every branch in 8 fixed slots (slot ``k`` is the same branch for every target);
- :class:`ChainKinematics`, any serial chain of 6 or 7 joints from a URDF: the numerical IK
  returns up to 8 distinct solutions per target, in no fixed branch order, and
  :meth:`Kinematics.ik_near` tracks one solution to nearby poses.

:func:`kinematics_of` gives a robot model's kinematics (built once per model).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from tableclear import _core
from tableclear.errors import UserInputError
from tableclear.geometry import BoolArray, FloatArray
from tableclear.robot._derived import derived
from tableclear.robot.model import ArmSpec, RobotModel, UrdfArmSpec
from tableclear.robot.urdf import SerialChain


@dataclass(frozen=True)
class IkSolutions:
    """IK solutions for a batch of targets.

    Attributes
    ----------
    q
        (N, S, D) joint values (rad, or m for prismatic joints). For a UR arm S = 8 and slot
        ``k`` is branch ``k`` (bit 2 shoulder, bit 1 wrist, bit 0 elbow); for a URDF arm the
        slots hold distinct solutions in the order found. Invalid slots hold zeros (UR) or
        NaN (URDF).
    valid
        (N, S) True where the slot holds a solution within the joint limits that passed the
        FK check.
    """

    q: FloatArray
    valid: BoolArray

    def count(self) -> np.ndarray[tuple[int], np.dtype[np.int64]]:
        """Number of solutions per target."""
        counts: np.ndarray[tuple[int], np.dtype[np.int64]] = self.valid.sum(axis=1).astype(np.int64)
        return counts


class Kinematics(ABC):
    """What the planner needs of an arm: limits, FK, IK, link frames and a reach bound.

    Poses are of the flange (frame ``dof``) in the arm's base frame (frame 0). Link frame
    ``i`` (1 <= i < dof) is the body moved by joint ``i``, which turns about an axis through
    that frame's origin (a UR arm's DH frames; a URDF arm's child links).
    """

    dof: int
    slots: int
    consistent_slots: bool
    """True when slot ``k`` is one branch for every target (then pre-grasp, grasp and lift
    solutions of one slot belong together)."""
    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    home: FloatArray
    prismatic: BoolArray

    @classmethod
    def of(cls, robot: RobotModel) -> Kinematics:
        """The kinematics of a robot model's arm (:func:`kinematics_of`)."""
        return kinematics_of(robot)

    def _check_q(self, q: FloatArray) -> tuple[FloatArray, bool]:
        qa = np.asarray(q, dtype=np.float64)
        single = qa.ndim == 1
        q2 = np.ascontiguousarray(qa.reshape(-1, self.dof))
        if not np.isfinite(q2).all():
            raise UserInputError("fk: joint values must be finite")
        return q2, single

    @abstractmethod
    def fk(self, q: FloatArray) -> FloatArray:
        """Flange poses ``T_arm_flange``: (N, 4, 4) for joints (N, D), or (4, 4) for (D,)."""

    @abstractmethod
    def ik(self, T_arm_flange: FloatArray) -> IkSolutions:
        """IK solutions within the joint limits for flange poses (N, 4, 4) or (4, 4)."""

    @abstractmethod
    def ik_near(self, T_arm_flange: FloatArray, seeds: FloatArray) -> tuple[FloatArray, BoolArray]:
        """One solution per pose (N, 4, 4) near its seed (N, D): (q (N, D), found (N,))."""

    @abstractmethod
    def frames(self, q: FloatArray) -> FloatArray:
        """Link frames 0..D in the arm base frame for joints (N, D): (N, D + 1, 4, 4)."""

    @abstractmethod
    def joint_axes(self, frames: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Each joint's axis for link frames (N, D + 1, 4, 4): a point on it and its unit
        direction, both (N, D, 3) in the arm base frame."""

    @abstractmethod
    def reach_bound(self) -> tuple[FloatArray, FloatArray, float]:
        """``(p, c, r)``: every flange pose ``T`` the arm reaches has the point ``c`` of the
        flange frame within ``r`` (m) of the point ``p`` of the arm base frame,
        ``|T c - p| <= r``. An exact bound: a prefilter by it drops no reachable pose."""

    def reach(self) -> float:
        """The radius of :meth:`reach_bound`, m (shoulder to wrist)."""
        return self.reach_bound()[2]

    def manipulability(self, q: FloatArray, T_flange_tcp: FloatArray) -> FloatArray:
        """Yoshikawa's ``sqrt(det(J J^T))`` of the geometric Jacobian at the TCP (N,); for six
        joints ``|det J|``."""
        frames = self.frames(q)
        if len(frames) == 0:
            return np.zeros(0)
        p_tcp = (frames[:, -1] @ T_flange_tcp)[:, :3, 3]
        origin, z = self.joint_axes(frames)
        jac = np.zeros((len(frames), 6, self.dof))
        rev = ~self.prismatic
        jac[:, :3, rev] = np.swapaxes(np.cross(z, p_tcp[:, None, :] - origin), 1, 2)[:, :, rev]
        jac[:, 3:, rev] = np.swapaxes(z, 1, 2)[:, :, rev]
        jac[:, :3, self.prismatic] = np.swapaxes(z, 1, 2)[:, :, self.prismatic]
        if self.dof == 6:
            det: FloatArray = np.abs(np.linalg.det(jac))
            return det
        gram = jac @ np.swapaxes(jac, 1, 2)
        out: FloatArray = np.sqrt(np.clip(np.linalg.det(gram), 0.0, None))
        return out


class ArmKinematics(Kinematics):
    """Kinematics of a UR-family arm in its DH base frame (frame 0) to its flange (frame 6).

    Parameters
    ----------
    arm
        The arm's DH lengths and joint limits.
    tol
        Residual accepted when every IK solution is re-checked with FK (m, and rad-sized
        rotation-matrix entries).
    """

    slots = 8
    consistent_slots = True

    def __init__(self, arm: ArmSpec, tol: float = 1e-9) -> None:
        self.arm = arm
        self.tol = tol
        self.dof = 6
        self._dh = arm.dh.array()
        self.lower = np.asarray(arm.lower, dtype=np.float64)
        self.upper = np.asarray(arm.upper, dtype=np.float64)
        self.velocity = np.asarray(arm.max_velocity, dtype=np.float64)
        self.acceleration = np.asarray(arm.max_acceleration, dtype=np.float64)
        self.jerk = np.asarray(arm.max_jerk, dtype=np.float64)
        self.home = np.asarray(arm.home, dtype=np.float64)
        self.prismatic = np.zeros(6, dtype=bool)

    @property
    def dh(self) -> FloatArray:
        """[d1, a2, a3, d4, d5, d6] as the native core takes them."""
        return self._dh

    def fk(self, q: FloatArray) -> FloatArray:
        """Flange poses ``T_arm_flange``: (N, 4, 4) for joints (N, 6), or (4, 4) for (6,)."""
        q2, single = self._check_q(q)
        out = _core.ur_fk(self._dh, q2)
        return out[0] if single else out

    def ik(self, T_arm_flange: FloatArray, out: IkSolutions | None = None) -> IkSolutions:
        """Every IK solution within the joint limits for flange poses (N, 4, 4) or (4, 4).

        Parameters
        ----------
        T_arm_flange
            Flange poses in the arm's DH base frame.
        out
            Optional result of an earlier call with as many targets, whose arrays are
            overwritten and returned: repeated batch calls then allocate nothing.
        """
        t = np.ascontiguousarray(np.asarray(T_arm_flange, dtype=np.float64).reshape(-1, 4, 4))
        if out is None:
            q, valid = _core.ur_ik(self._dh, t, self.lower, self.upper, self.tol)
            return IkSolutions(q, valid)
        if out.q.shape != (len(t), 8, 6) or out.valid.shape != (len(t), 8):
            raise UserInputError(
                f"ik(out=...): out holds {out.q.shape[0]} targets, the call has {len(t)}"
            )
        _core.ur_ik_into(self._dh, t, self.lower, self.upper, out.q, out.valid, self.tol)
        return out

    def ik_near(self, T_arm_flange: FloatArray, seeds: FloatArray) -> tuple[FloatArray, BoolArray]:
        """The branch nearest each seed (largest joint difference, angles unwrapped)."""
        sol = self.ik(T_arm_flange)
        s = np.asarray(seeds, dtype=np.float64).reshape(-1, 1, 6)
        diff = np.abs((sol.q - s + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)
        diff = np.where(sol.valid, diff, np.inf)
        k = np.argmin(diff, axis=1)
        rows = np.arange(len(k))
        return sol.q[rows, k], sol.valid[rows, k]

    def frames(self, q: FloatArray) -> FloatArray:
        """DH frames 0..6 for joints (N, 6): (N, 7, 4, 4)."""
        from tableclear.reachability.collision import dh_frames

        return dh_frames(self._dh, q)

    def joint_axes(self, frames: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Joint ``i`` turns about the z axis of DH frame ``i - 1``."""
        return frames[:, :6, :3, 3], frames[:, :6, :3, 2]

    def reach_bound(self) -> tuple[FloatArray, FloatArray, float]:
        """The wrist centre (frame 5 origin, ``d6`` behind the flange) lies within
        ``hypot(|a2| + |a3|, d4) + d5`` of the shoulder point (frame 1 origin): the planar 2R
        chain plus the d4 offset reach frame 4, and frame 5 is d5 further."""
        dh = self.arm.dh
        r = float(np.hypot(abs(dh.a2) + abs(dh.a3), dh.d4) + dh.d5)
        return np.array([0.0, 0.0, dh.d1]), np.array([0.0, 0.0, -dh.d6]), r

    def reach(self) -> float:
        """Largest distance from the shoulder axis to the wrist centre, m (a2 + a3 lengths)."""
        return abs(self.arm.dh.a2) + abs(self.arm.dh.a3)


class ChainKinematics(Kinematics):
    """Kinematics of a URDF arm (:class:`~tableclear.robot.urdf.SerialChain`): FK and the
    numerical IK of the Rust core, ``base_link`` to ``tip_link``.

    Parameters
    ----------
    arm
        The robot file's URDF arm (limits, home and the acceleration and jerk limits).
    tol
        Accepted position (m) and rotation (rad) error of every IK solution.
    """

    slots = 8
    consistent_slots = False

    def __init__(self, arm: UrdfArmSpec, tol: float = 1e-6) -> None:
        self.arm = arm
        self.chain: SerialChain = arm.chain
        c = self.chain
        self.tol = tol
        self.dof = c.dof
        self.lower, self.upper = c.lower, c.upper
        v = c.velocity if arm.max_velocity is None else np.minimum(c.velocity, arm.max_velocity)
        self.velocity = np.asarray(v, dtype=np.float64)
        self.acceleration = np.asarray(arm.max_acceleration, dtype=np.float64)
        self.jerk = np.asarray(arm.max_jerk, dtype=np.float64)
        self.home = np.asarray(arm.home, dtype=np.float64)
        self.prismatic = c.prismatic

    @property
    def arrays(self) -> tuple[FloatArray, FloatArray, BoolArray, FloatArray]:
        """``(origins, axes, prismatic, tip)`` as the Rust kernels take a chain."""
        c = self.chain
        return c.origins, c.axes, c.prismatic, c.tip

    def fk(self, q: FloatArray) -> FloatArray:
        """Flange (``tip_link``) poses: (N, 4, 4) for joints (N, D), or (4, 4) for (D,)."""
        q2, single = self._check_q(q)
        out = self.chain.fk(q2)
        return out[0] if single else out

    def ik(self, T_arm_flange: FloatArray) -> IkSolutions:
        """Up to 8 distinct solutions per pose (see :meth:`SerialChain.ik`)."""
        t = np.asarray(T_arm_flange, dtype=np.float64).reshape(-1, 4, 4)
        sol = self.chain.ik(t, self.slots, tol=self.tol)
        return IkSolutions(sol.q, sol.valid)

    def ik_near(self, T_arm_flange: FloatArray, seeds: FloatArray) -> tuple[FloatArray, BoolArray]:
        """Levenberg-Marquardt from each seed alone (``_core.numeric_ik_near``)."""
        c = self.chain
        t = np.ascontiguousarray(np.asarray(T_arm_flange, dtype=np.float64).reshape(-1, 4, 4))
        s = np.ascontiguousarray(np.asarray(seeds, dtype=np.float64).reshape(-1, self.dof))
        q, ok = _core.numeric_ik_near(
            c.origins, c.axes, c.prismatic, c.tip, c.lower, c.upper, t, s, tol=self.tol
        )
        return q, ok

    def frames(self, q: FloatArray) -> FloatArray:
        """Link frames (see :meth:`SerialChain.frames`): (N, D + 1, 4, 4)."""
        return self.chain.frames(q)

    def joint_axes(self, frames: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Joint ``i``'s axis passes through its child frame's origin, along its URDF axis
        (a rotation about it leaves it in place)."""
        child = self.chain.joint_frames_before_tip(frames)
        z = np.einsum("ndij,dj->ndi", child[:, :, :3, :3], self.chain.axes)
        return child[:, :, :3, 3], z

    def reach_bound(self) -> tuple[FloatArray, FloatArray, float]:
        """The last joint's origin lies within the summed link offsets (plus the prismatic
        strokes) of the first joint's origin: ``|o_D - o_1| <= sum_{m >= 1} |t_m|``."""
        c = self.chain
        r = float(np.linalg.norm(c.origins[1:, :3, 3], axis=1).sum())
        stroke = np.maximum(np.abs(c.lower), np.abs(c.upper))
        r += float(stroke[c.prismatic].sum())
        p = c.origins[0, :3, 3].copy()
        c_flange = (np.linalg.inv(c.tip) @ np.array([0.0, 0.0, 0.0, 1.0]))[:3]
        return p, c_flange, r


def _build(robot: RobotModel) -> Kinematics:
    arm = robot.arm
    return ChainKinematics(arm) if isinstance(arm, UrdfArmSpec) else ArmKinematics(arm)


def kinematics_of(robot: RobotModel) -> Kinematics:
    """The kinematics of ``robot``'s arm, built once per model."""
    return derived(robot, "kinematics", lambda: _build(robot))
