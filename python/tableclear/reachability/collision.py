"""A capsule model of the arm and gripper, checked against boxes (the table, the mobile base).

Each capsule is a segment in one DH frame plus a radius (``robot.yaml``, ``collision``). A
capsule hits an axis-aligned box when its segment meets the box grown by the radius on every
side; that grown box contains the exact Minkowski sum (box + ball), so the test is
conservative by at most ``(sqrt(3) - 1) r`` at the box's corners and exact on its faces.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tableclear import _core
from tableclear.geometry import BoolArray, FloatArray
from tableclear.robot.kinematics import ArmKinematics, ChainKinematics, Kinematics
from tableclear.robot.model import RobotModel

_ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])


def dh_frames(dh: FloatArray, q: FloatArray) -> FloatArray:
    """Poses ``T_arm_i`` of every DH frame i = 0..6 for joints ``q`` (N, 6): (N, 7, 4, 4).

    A numpy version of the UR standard-DH chain (``T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``)
    that keeps the intermediate frames, which the Rust FK does not return.
    """
    d1, a2, a3, d4, d5, d6 = (float(v) for v in dh)
    d = np.array([d1, 0.0, 0.0, d4, d5, d6])
    a = np.array([0.0, a2, a3, 0.0, 0.0, 0.0])
    q = np.asarray(q, dtype=np.float64).reshape(-1, 6)
    n = q.shape[0]
    ct, st = np.cos(q), np.sin(q)
    ca, sa = np.round(np.cos(_ALPHA)), np.round(np.sin(_ALPHA))
    links = np.zeros((n, 6, 4, 4))
    links[..., 0, 0] = ct
    links[..., 0, 1] = -st * ca
    links[..., 0, 2] = st * sa
    links[..., 0, 3] = a * ct
    links[..., 1, 0] = st
    links[..., 1, 1] = ct * ca
    links[..., 1, 2] = -ct * sa
    links[..., 1, 3] = a * st
    links[..., 2, 1] = sa
    links[..., 2, 2] = ca
    links[..., 2, 3] = d
    links[..., 3, 3] = 1.0
    out = np.empty((n, 7, 4, 4))
    out[:, 0] = np.eye(4)
    for i in range(6):
        out[:, i + 1] = out[:, i] @ links[:, i]
    return out


@dataclass(frozen=True)
class CapsuleModel:
    """The robot's capsules as arrays, for vectorised checks.

    Attributes
    ----------
    names
        Capsule names, in file order.
    frame
        (C,) DH frame index of each capsule.
    a, b
        (C, 3) segment end points in their frames, m.
    radius
        (C,) radii, m.
    base_checked
        (C,) True for capsules checked against the mobile base's body.
    base_height
        Height of the base's body box, m.
    """

    names: tuple[str, ...]
    frame: np.ndarray[tuple[int], np.dtype[np.int64]]
    a: FloatArray
    b: FloatArray
    radius: FloatArray
    base_checked: BoolArray
    base_height: float

    @classmethod
    def of(cls, robot: RobotModel) -> CapsuleModel | None:
        """The model of ``robot``, or None when its file has no ``collision`` section."""
        c = robot.collision
        if c is None:
            return None
        return cls(
            names=tuple(k.name for k in c.capsules),
            frame=np.array([k.frame for k in c.capsules], dtype=np.int64),
            a=np.array([k.a for k in c.capsules], dtype=np.float64),
            b=np.array([k.b for k in c.capsules], dtype=np.float64),
            radius=np.array([k.radius for k in c.capsules], dtype=np.float64),
            base_checked=np.array([k.name not in c.base_exempt for k in c.capsules]),
            base_height=c.base_height,
        )

    def packed(self) -> FloatArray:
        """(C, 8) rows [frame, ax, ay, az, bx, by, bz, radius] for the Rust core."""
        out: FloatArray = np.column_stack(
            [self.frame.astype(np.float64), self.a, self.b, self.radius]
        )
        return out

    def clear(
        self,
        kin: Kinematics | FloatArray,
        samples: FloatArray,
        T_table_arm: FloatArray,
        T_base_arm: FloatArray,
        table_box: tuple[FloatArray, FloatArray],
        base_box: tuple[FloatArray, FloatArray],
    ) -> BoolArray:
        """Whether every configuration of each row clears both boxes (Rust, rayon).

        Parameters
        ----------
        kin
            The arm's kinematics (or a UR arm's six DH lengths).
        samples
            (M, S, D) configurations, S per row (a motion's samples).
        T_table_arm
            (M, 4, 4) pose of the arm base in the table box's frame, per row.
        T_base_arm
            (4, 4) pose of the arm base in the mobile base's (box) frame.
        table_box, base_box
            (lo, hi) corners of each box in its frame.
        """
        f = np.ascontiguousarray
        rest: tuple[Any, ...] = (
            f(samples, dtype=np.float64),
            f(T_table_arm, dtype=np.float64),
            f(T_base_arm, dtype=np.float64),
            f(self.packed()),
            f(self.base_checked),
            f(table_box[0], dtype=np.float64),
            f(table_box[1], dtype=np.float64),
            f(base_box[0], dtype=np.float64),
            f(base_box[1], dtype=np.float64),
        )
        out: BoolArray
        if isinstance(kin, ChainKinematics):
            out = _core.capsules_clear_chain(*kin.arrays, *rest)
        else:
            dh = kin.dh if isinstance(kin, ArmKinematics) else kin
            out = _core.capsules_clear(f(dh, dtype=np.float64), *rest)
        return out
