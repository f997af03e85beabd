"""Batch forward and inverse kinematics of the arm, computed by the Rust core."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tableclear import _core
from tableclear.errors import UserInputError
from tableclear.geometry import BoolArray, FloatArray
from tableclear.robot.model import ArmSpec, RobotModel


@dataclass(frozen=True)
class IkSolutions:
    """Every IK branch for a batch of targets.

    Attributes
    ----------
    q
        (N, 8, 6) joint angles, rad; slot ``k`` is branch ``k`` (bit 2 shoulder, bit 1 wrist,
        bit 0 elbow). Invalid slots hold zeros.
    valid
        (N, 8) True where the branch exists within the joint limits and passed the FK check.
    """

    q: FloatArray
    valid: BoolArray

    def count(self) -> np.ndarray[tuple[int], np.dtype[np.int64]]:
        """Number of solutions per target."""
        counts: np.ndarray[tuple[int], np.dtype[np.int64]] = self.valid.sum(axis=1).astype(np.int64)
        return counts


class ArmKinematics:
    """Kinematics of a UR-family arm in its DH base frame (frame 0) to its flange (frame 6).

    Parameters
    ----------
    arm
        The arm's DH lengths and joint limits.
    tol
        Residual accepted when every IK solution is re-checked with FK (m, and rad-sized
        rotation-matrix entries).
    """

    def __init__(self, arm: ArmSpec, tol: float = 1e-9) -> None:
        self.arm = arm
        self.tol = tol
        self._dh = arm.dh.array()
        self._lower = np.asarray(arm.lower, dtype=np.float64)
        self._upper = np.asarray(arm.upper, dtype=np.float64)

    @classmethod
    def of(cls, robot: RobotModel, tol: float = 1e-9) -> ArmKinematics:
        """Kinematics of a robot model's arm."""
        return cls(robot.arm, tol)

    def fk(self, q: FloatArray) -> FloatArray:
        """Flange poses ``T_arm_flange``: (N, 4, 4) for joints (N, 6), or (4, 4) for (6,)."""
        qa = np.asarray(q, dtype=np.float64)
        single = qa.ndim == 1
        q2 = np.ascontiguousarray(qa.reshape(-1, 6))
        if not np.isfinite(q2).all():
            raise UserInputError("fk: joint angles must be finite")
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
            q, valid = _core.ur_ik(self._dh, t, self._lower, self._upper, self.tol)
            return IkSolutions(q, valid)
        if out.q.shape != (len(t), 8, 6) or out.valid.shape != (len(t), 8):
            raise UserInputError(
                f"ik(out=...): out holds {out.q.shape[0]} targets, the call has {len(t)}"
            )
        _core.ur_ik_into(self._dh, t, self._lower, self._upper, out.q, out.valid, self.tol)
        return out

    def reach(self) -> float:
        """Largest distance from the shoulder axis to the wrist centre, m (a2 + a3 lengths)."""
        return abs(self.arm.dh.a2) + abs(self.arm.dh.a3)
