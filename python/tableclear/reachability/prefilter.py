"""The first stage of the reachability evaluation (:class:`GridPrefilter`): the grid poses
near a grasp, within the arm's exact reach bound, with the base's footprint clear of the
table; the poses it drops can reach nothing (``tests/reachability/test_reachability.py``
checks that against the IK on every pose)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from tableclear.geometry import FloatArray, IntArray, invert
from tableclear.reachability.grid import GridSpec, Region
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import RobotModel
from tableclear.scene.schema import Table

PREFILTER_BLOCK = 1 << 20
"""Largest number of (grasp, region pose) pairs the region prefilter tests at once (a few
tens of MB of temporaries)."""


def _rects_overlap(
    centres: FloatArray,
    yaws: FloatArray,
    half: FloatArray,
    c2: FloatArray,
    yaw2: float,
    half2: FloatArray,
) -> npt.NDArray[np.bool_]:
    """Separating-axis test of rectangles (M) against one rectangle; touching counts."""
    u1 = np.stack([np.cos(yaws), np.sin(yaws)], axis=-1)
    v1 = np.stack([-np.sin(yaws), np.cos(yaws)], axis=-1)
    u2 = np.array([np.cos(yaw2), np.sin(yaw2)])
    v2 = np.array([-np.sin(yaw2), np.cos(yaw2)])
    d = c2 - centres
    sep = np.zeros(len(centres), dtype=bool)
    for axis in (u1, v1, np.broadcast_to(u2, u1.shape), np.broadcast_to(v2, u1.shape)):
        r1 = half[0] * np.abs(np.sum(u1 * axis, -1)) + half[1] * np.abs(np.sum(v1 * axis, -1))
        r2 = half2[0] * np.abs(axis @ u2) + half2[1] * np.abs(axis @ v2)
        sep |= np.abs(np.sum(d * axis, -1)) > r1 + r2
    return ~sep


class GridPrefilter:
    """The grid poses (indices) worth evaluating for a grasp pose, for one robot, table and
    grid, optionally only those in a region."""

    def __init__(
        self, robot: RobotModel, table: Table, grid: GridSpec, region: Region | None = None
    ) -> None:
        self.robot = robot
        self.table = table
        self.grid = grid
        self.region_idx = None if region is None else region.indices(grid)
        self._region_hit: npt.NDArray[np.bool_] | None = None
        self._region_p01: FloatArray | None = None
        self.T_tcp_flange = invert(robot.T_flange_tcp)
        # Any IK solution has the flange point ``reach_c`` (a UR arm's wrist centre) within
        # ``wrist_reach`` of the arm-base point ``reach_p`` (the shoulder): an exact bound, so
        # the prefilter drops no reachable pose (Kinematics.reach_bound).
        self.reach_p, self.reach_c, self.wrist_reach = kinematics_of(robot).reach_bound()
        self.p01_base = robot.T_base_arm @ np.r_[self.reach_p, 1.0]
        self.mount_offset = float(np.hypot(self.p01_base[0], self.p01_base[1]))

    def poses(
        self, T_world_tcp: FloatArray, allowed: npt.NDArray[np.bool_] | None = None
    ) -> IntArray:
        """Grid indices (M, 3) within the exact reach bound of a grasp, footprint off the table;
        ``allowed`` (one per region pose) restricts the region's poses further."""
        if self.region_idx is not None:
            return self.region_poses([T_world_tcp], [allowed])[0]
        g = self.grid
        (p05,) = self._wrist_points([T_world_tcp])
        r = self.wrist_reach + self.mount_offset
        ix = np.arange(np.floor((p05[0] - r) / g.lam), np.ceil((p05[0] + r) / g.lam) + 1)
        iy = np.arange(np.floor((p05[1] - r) / g.lam), np.ceil((p05[1] + r) / g.lam) + 1)
        mx, my = np.meshgrid(ix, iy, indexing="ij")
        near = np.hypot(mx * g.lam - p05[0], my * g.lam - p05[1]) <= r
        gx, gy = mx[near], my[near]
        k = np.arange(g.n_yaw)
        idx = np.column_stack(
            [np.repeat(gx, g.n_yaw), np.repeat(gy, g.n_yaw), np.tile(k, len(gx))]
        ).astype(np.int64)
        pose = g.pose(idx[:, 0], idx[:, 1], idx[:, 2])
        keep = np.linalg.norm(self._shoulders(pose) - p05, axis=1) <= self.wrist_reach + 1e-9
        out: IntArray = idx[keep & ~self._footprint_hit(pose)]
        return out

    def region_poses(
        self, T_world_tcps: Sequence[FloatArray], allowed: Sequence[npt.NDArray[np.bool_] | None]
    ) -> list[IntArray]:
        """:meth:`poses` of several grasp poses at once, on the region (the same indices, in
        the same order): the region's shoulder points and footprints are the same for every
        grasp, so only the distances are per grasp."""
        assert self.region_idx is not None
        ri, g = self.region_idx, self.grid
        if not len(T_world_tcps):
            return []
        if self._region_p01 is None:
            self._region_p01 = self._shoulders(g.pose(ri[:, 0], ri[:, 1], ri[:, 2]))
        p05 = self._wrist_points(T_world_tcps)
        r = self.wrist_reach + self.mount_offset
        xy = ri[:, :2] * g.lam
        free = ~self._region_footprint_hit()
        out: list[IntArray] = []
        step = max(1, PREFILTER_BLOCK // max(1, len(ri)))  # grasps per block of (G, R) tests
        for a in range(0, len(p05), step):
            p = p05[a : a + step]
            near = np.hypot(xy[None, :, 0] - p[:, None, 0], xy[None, :, 1] - p[:, None, 1]) <= r
            near &= np.linalg.norm(self._region_p01[None] - p[:, None], axis=-1) <= (
                self.wrist_reach + 1e-9
            )
            near &= free[None]
            for k, m in enumerate(allowed[a : a + step]):
                if m is not None:
                    near[k] &= m
            out.extend(ri[m] for m in near)
        return out

    def _wrist_points(self, T_world_tcps: Sequence[FloatArray]) -> FloatArray:
        """(G, 3) the flange point ``reach_c`` (a UR arm's wrist centre) of each grasp pose."""
        T = np.stack(T_world_tcps) @ self.T_tcp_flange
        out: FloatArray = T[:, :3, :3] @ self.reach_c + T[:, :3, 3]
        return out

    def _shoulders(self, pose: FloatArray) -> FloatArray:
        """(M, 3) the arm-base point ``reach_p`` (a UR arm's shoulder) at each base pose."""
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        b = self.p01_base
        return np.column_stack(
            [
                pose[:, 0] + c * b[0] - s * b[1],
                pose[:, 1] + s * b[0] + c * b[1],
                np.full(len(pose), b[2]),
            ]
        )

    def _footprint_hit(self, pose: FloatArray) -> npt.NDArray[np.bool_]:
        """Whether the base footprint at each pose (M, 3) overlaps the table."""
        b, t = self.robot.base, self.table
        return _rects_overlap(
            pose[:, :2],
            pose[:, 2],
            np.array([b.length / 2, b.width / 2]),
            np.array(t.pose[:2]),
            t.pose[2],
            np.array([t.size[0] / 2, t.size[1] / 2]),
        )

    def _region_footprint_hit(self) -> npt.NDArray[np.bool_]:
        """:meth:`_footprint_hit` of every region pose, computed once: it depends on the
        pose and the table only, not on the grasp."""
        if self._region_hit is None:
            assert self.region_idx is not None
            ri = self.region_idx
            self._region_hit = self._footprint_hit(self.grid.pose(ri[:, 0], ri[:, 1], ri[:, 2]))
        return self._region_hit
