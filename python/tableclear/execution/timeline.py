"""The sampled timeline of an execution (for the animation): the base, the gripper, the
objects on the table and the tray, on a global grid of ``sample_dt``."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from tableclear.execution.records import Sample
from tableclear.geometry import FloatArray, planar_matrix
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import RobotModel

Motion = Callable[[FloatArray], FloatArray]
"""Times since a motion's start (n,) → base poses (n, 3) or joint positions (n, D)."""


class Timeline:
    """Collects :class:`Sample` records at multiples of ``dt``."""

    def __init__(self, robot: RobotModel, dt: float) -> None:
        self.robot = robot
        self.kin = kinematics_of(robot)
        self.dt = dt
        self.samples: list[Sample] = []
        self._next = 0.0

    def tcp_xy(self, pose: FloatArray, q: FloatArray) -> FloatArray:
        """(n, 2) gripper positions of base poses (n, 3) and arm configurations (n, D)."""
        T_arm_flange = self.kin.fk(np.atleast_2d(q))
        T_world_base = planar_matrix(pose[..., 0], pose[..., 1], pose[..., 2]).reshape(-1, 4, 4)
        rob = self.robot
        T_world_tcp = T_world_base @ rob.T_base_arm @ T_arm_flange @ rob.T_flange_tcp
        out: FloatArray = T_world_tcp[:, :2, 3]
        return out

    def record(
        self,
        t0: float,
        t1: float,
        poses: Motion,
        qs: Motion,
        label: str,
        carried: str | None,
        objects: Mapping[str, FloatArray],
        tray: tuple[int, int] = (0, 0),
    ) -> None:
        """Samples on the grid within [t0, t1) of a motion; ``objects`` are the true
        (x, y, z, yaw) by id (the carried one is left out), ``tray`` (slots, delivered)."""
        ts = []
        while self._next < t1 - 1e-12:
            ts.append(self._next)
            self._next += self.dt
        if not ts:
            return
        tt = np.array(ts) - t0
        base = poses(tt)
        q = qs(tt)
        tcp = self.tcp_xy(base, q)
        on_table = {
            k: (float(v[0]), float(v[1]), float(v[3])) for k, v in objects.items() if k != carried
        }
        for i, t in enumerate(ts):
            self.samples.append(
                Sample(
                    float(t),
                    (float(base[i, 0]), float(base[i, 1]), float(base[i, 2])),
                    (float(tcp[i, 0]), float(tcp[i, 1])),
                    carried,
                    on_table,
                    label,
                    *tray,
                )
            )

    def snapshot(
        self,
        t: float,
        pose: FloatArray,
        q: FloatArray,
        label: str,
        objects: Mapping[str, FloatArray],
        tray: tuple[int, int] = (0, 0),
    ) -> None:
        """One sample of the state at time ``t`` (the start and the end)."""
        tcp = self.tcp_xy(pose[None, :], q)[0]
        on_table = {k: (float(v[0]), float(v[1]), float(v[3])) for k, v in objects.items()}
        self.samples.append(
            Sample(
                t,
                (float(pose[0]), float(pose[1]), float(pose[2])),
                (float(tcp[0]), float(tcp[1])),
                None,
                on_table,
                label,
                *tray,
            )
        )
        self._next = max(self._next, t + self.dt)
