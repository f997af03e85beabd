"""The mobile manipulator in 3-D: the MiR100-class base as a box, the UR5e as cylinders
sized from its DH lengths, the 2F-85 gripper as a body and two fingers, and the collision
capsules of ``robot.yaml`` (toggled). No meshes: primitives only.

Node tree: ``/robot`` (the base pose in the world) → ``/robot/arm`` (``T_base_arm``) →
``/robot/arm/link{i}`` (DH frame ``i`` = 0..6, set from the joint angles).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import viser

from tableclear.geometry import FloatArray, planar_matrix
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import RobotModel, UrdfArmSpec
from tableclear.robot.urdf import SerialChain
from tableclear.viewer._frames import cylinder, viser_pose

SHOULDER_OFFSET = 0.138
"""Upper-arm tube offset along the joint-2 axis (UR5e ``shoulder_offset``), m; the DH table
folds it away, as it does the next one."""
ELBOW_OFFSET = 0.007
"""Forearm tube offset along the joint-3 axis (UR5e ``elbow_offset``), m."""
LINK_GREY = (200, 200, 205)
JOINT_BLUE = (70, 110, 160)
CAPSULE_ORANGE = (255, 140, 0)


def arm_parts(
    robot: RobotModel,
) -> list[tuple[int, FloatArray, FloatArray, float, tuple[int, int, int]]]:
    """The arm's visual cylinders: (link frame, end a, end b, radius, colour). A UR arm's
    follow its DH lengths (d1, a2, a3, d4, d5, d6) and the two tube offsets; a URDF arm's
    join each link frame's origin to the next joint's (:func:`chain_parts`)."""
    if isinstance(robot.arm, UrdfArmSpec):
        return chain_parts(robot.arm.chain)
    dh = robot.arm.dh
    so, eo = SHOULDER_OFFSET, ELBOW_OFFSET
    v = np.array
    return [
        (0, v([0.0, 0.0, 0.0]), v([0.0, 0.0, dh.d1]), 0.075, JOINT_BLUE),
        (1, v([0.0, 0.0, -0.06]), v([0.0, 0.0, so + 0.01]), 0.062, JOINT_BLUE),
        (2, v([-dh.a2, 0.0, so]), v([0.0, 0.0, so]), 0.054, LINK_GREY),
        (2, v([0.0, 0.0, eo - 0.02]), v([0.0, 0.0, so + 0.01]), 0.058, JOINT_BLUE),
        (3, v([-dh.a3, 0.0, eo]), v([0.0, 0.0, eo]), 0.042, LINK_GREY),
        (3, v([0.0, 0.0, -0.04]), v([0.0, 0.0, dh.d4]), 0.045, JOINT_BLUE),
        (4, v([0.0, 0.0, -0.04]), v([0.0, 0.0, dh.d5]), 0.045, JOINT_BLUE),
        (5, v([0.0, 0.0, -0.04]), v([0.0, 0.0, 0.05]), 0.045, JOINT_BLUE),
        (6, v([0.0, 0.0, -0.02]), v([0.0, 0.0, 0.0]), 0.04, (60, 60, 60)),
    ]


def chain_parts(
    chain: SerialChain,
) -> list[tuple[int, FloatArray, FloatArray, float, tuple[int, int, int]]]:
    """A URDF chain's visual cylinders: in link frame ``i`` from its origin to the next
    joint's (``origins[i]``'s offset, fixed in that frame), and the flange stub."""
    z: FloatArray = np.zeros(3)
    out: list[tuple[int, FloatArray, FloatArray, float, tuple[int, int, int]]] = [
        (i, z, chain.origins[i, :3, 3].copy(), 0.05, LINK_GREY if i % 2 else JOINT_BLUE)
        for i in range(chain.dof)
    ]
    back: FloatArray = np.asarray(np.linalg.inv(chain.tip)[:3, 3], dtype=np.float64)
    out.append((chain.dof, back, z, 0.04, (60, 60, 60)))
    return out


class RobotView:
    """The robot's nodes, and :meth:`set` to move them.

    Parameters
    ----------
    scene_api
        Where to draw.
    robot
        The robot model (arm, mount, footprint, gripper, capsules).
    """

    def __init__(self, scene_api: viser.SceneApi, robot: RobotModel) -> None:
        self.robot = robot
        self._kin = kinematics_of(robot)
        s = scene_api
        self.root = s.add_frame("/robot", show_axes=False)
        L, W = robot.base.length, robot.base.width
        hb = robot.collision.base_height if robot.collision is not None else 0.35
        s.add_box("/robot/base", (90, 90, 95), (L, W, hb), position=(0.0, 0.0, hb / 2))
        mount = robot.T_base_arm[:3, 3]
        v, f = cylinder(np.array([mount[0], mount[1], hb]), mount, 0.08)
        s.add_mesh_simple("/robot/pedestal", v, f, color=(120, 120, 125))
        tray = robot.tray.place.matrix[:3, 3]
        s.add_box(
            "/robot/tray", (150, 110, 60), (0.3, 0.4, 0.02), position=(tray[0], tray[1], hb + 0.01)
        )
        wxyz, pos = viser_pose(robot.T_base_arm)
        s.add_frame("/robot/arm", show_axes=False, wxyz=wxyz, position=pos)
        d = self._kin.dof
        self.links = [s.add_frame(f"/robot/arm/link{i}", show_axes=False) for i in range(d + 1)]
        for k, (i, a, b, r, colour) in enumerate(arm_parts(robot)):
            v, f = cylinder(a, b, r)
            s.add_mesh_simple(f"/robot/arm/link{i}/part{k}", v, f, color=colour)
        self._gripper(s)
        self.capsules: list[Any] = []
        if robot.collision is not None:
            for c in robot.collision.capsules:
                base = f"/robot/arm/link{c.frame}/capsule-{c.name}"
                a, b = np.asarray(c.a), np.asarray(c.b)
                v, f = cylinder(a, b, c.radius)
                self.capsules.append(
                    s.add_mesh_simple(
                        f"{base}/body", v, f, color=CAPSULE_ORANGE, opacity=0.35, visible=False
                    )
                )
                for end, p in (("a", a), ("b", b)):
                    self.capsules.append(
                        s.add_icosphere(
                            f"{base}/{end}",
                            c.radius,
                            CAPSULE_ORANGE,
                            opacity=0.35,
                            subdivisions=2,
                            position=np.asarray(p, dtype=np.float64),
                            visible=False,
                        )
                    )
        self.set(self._kin.home, (0.0, 0.0, 0.0))

    def _gripper(self, s: viser.SceneApi) -> None:
        tcp = self.robot.T_flange_tcp
        flange = f"/robot/arm/link{self._kin.dof}"
        z_tcp = float(tcp[2, 3])
        v, f = cylinder(np.zeros(3), np.array([0.0, 0.0, z_tcp - 0.06]), 0.037)
        s.add_mesh_simple(f"{flange}/gripper-body", v, f, color=(40, 40, 40))
        wxyz, _ = viser_pose(tcp)
        for side, y in (("left", 0.0425), ("right", -0.0425)):
            p = tcp @ np.array([0.0, y, -0.02, 1.0])
            s.add_box(
                f"{flange}/finger-{side}",
                (30, 30, 30),
                (0.02, 0.01, 0.06),
                wxyz=wxyz,
                position=(float(p[0]), float(p[1]), float(p[2])),
            )

    def set(self, q: Any, base: tuple[float, float, float]) -> None:
        """Put the base at (x, y, yaw) in the world and the arm at joints ``q`` (rad)."""
        wxyz, pos = viser_pose(planar_matrix(*base))
        self.root.wxyz, self.root.position = wxyz, pos
        frames = self._kin.frames(np.asarray(q, dtype=np.float64).reshape(1, self._kin.dof))[0]
        for handle, T in zip(self.links, frames, strict=True):
            handle.wxyz, handle.position = viser_pose(T)

    def show_capsules(self, on: bool) -> None:
        """Show or hide the collision capsules."""
        for h in self.capsules:
            h.visible = on
