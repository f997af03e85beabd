"""Rigid-body geometry in REP-103 conventions: metres, radians, quaternions as (x, y, z, w).

Poses are 4x4 homogeneous matrices named after their frames: ``T_a_b`` maps coordinates in
frame ``b`` to frame ``a`` (the pose of ``b`` in ``a``). Planar base poses are (x, y, yaw)
with yaw counter-clockwise about the world z axis.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


def quat_to_matrix(q: Sequence[float] | FloatArray) -> FloatArray:
    """Rotation matrix (..., 3, 3) of unit quaternions (..., 4) in (x, y, z, w) order."""
    q = np.asarray(q, dtype=np.float64)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r = np.empty((*q.shape[:-1], 3, 3))
    r[..., 0, 0] = 1 - 2 * (y * y + z * z)
    r[..., 0, 1] = 2 * (x * y - z * w)
    r[..., 0, 2] = 2 * (x * z + y * w)
    r[..., 1, 0] = 2 * (x * y + z * w)
    r[..., 1, 1] = 1 - 2 * (x * x + z * z)
    r[..., 1, 2] = 2 * (y * z - x * w)
    r[..., 2, 0] = 2 * (x * z - y * w)
    r[..., 2, 1] = 2 * (y * z + x * w)
    r[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def matrix_to_quat(r: FloatArray) -> FloatArray:
    """Unit quaternions (..., 4) in (x, y, z, w) order, w >= 0, of rotation matrices (..., 3, 3).

    Uses Shepperd's branch on the largest diagonal term, so it is stable for every rotation.
    """
    r = np.asarray(r, dtype=np.float64)
    flat = r.reshape(-1, 3, 3)
    out = np.empty((flat.shape[0], 4))
    for i, m in enumerate(flat):
        tr = m[0, 0] + m[1, 1] + m[2, 2]
        if tr > 0:
            s = 2.0 * np.sqrt(tr + 1.0)
            q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
        elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
            s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
            q = [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
        elif m[1, 1] > m[2, 2]:
            s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
            q = [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
        else:
            s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
            q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
        qa = np.asarray(q)
        out[i] = -qa if qa[3] < 0 else qa
    return out.reshape((*r.shape[:-2], 4))


def quat_from_yaw(yaw: float) -> FloatArray:
    """Quaternion (x, y, z, w) of a rotation by ``yaw`` about z."""
    return np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def yaw_of_matrix(r: FloatArray) -> float:
    """Heading of a rotation's x axis projected on the world xy plane."""
    return float(np.arctan2(r[1, 0], r[0, 0]))


def pose_matrix(
    position: Sequence[float] | FloatArray, quat: Sequence[float] | FloatArray
) -> FloatArray:
    """4x4 pose from a position (x, y, z) and a quaternion (x, y, z, w)."""
    t = np.eye(4)
    t[:3, :3] = quat_to_matrix(quat)
    t[:3, 3] = np.asarray(position, dtype=np.float64)
    return t


def pose_to_list(t: FloatArray) -> list[float]:
    """A pose as [x, y, z, qx, qy, qz, qw], the 7-vector used in tableclear's files."""
    return [*map(float, t[:3, 3]), *map(float, matrix_to_quat(t[:3, :3]))]


def planar_matrix(
    x: float | FloatArray, y: float | FloatArray, yaw: float | FloatArray
) -> FloatArray:
    """4x4 pose(s) ``T_world_base`` of planar base poses (x, y, yaw) on the floor (z = 0)."""
    x, y, yaw = np.broadcast_arrays(
        np.asarray(x, float), np.asarray(y, float), np.asarray(yaw, float)
    )
    t = np.zeros((*x.shape, 4, 4))
    c, s = np.cos(yaw), np.sin(yaw)
    t[..., 0, 0] = c
    t[..., 0, 1] = -s
    t[..., 1, 0] = s
    t[..., 1, 1] = c
    t[..., 2, 2] = 1.0
    t[..., 3, 3] = 1.0
    t[..., 0, 3] = x
    t[..., 1, 3] = y
    return t


def invert(t: FloatArray) -> FloatArray:
    """Inverse of rigid transform(s) (..., 4, 4)."""
    out = np.zeros_like(t)
    rt = np.swapaxes(t[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rt, t[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def wrap_angle(a: float | FloatArray) -> FloatArray:
    """Angle(s) wrapped into [-pi, pi)."""
    return np.asarray((np.asarray(a) + np.pi) % (2 * np.pi) - np.pi, dtype=np.float64)
