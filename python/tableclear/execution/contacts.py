"""Contacts of the executed arm with the true scene.

The executor's arm legs are Ruckig trajectories with phase synchronisation: each follows the
straight joint line from its start to its end configuration, exactly the motion
:meth:`tableclear.reachability.objects.PickChecker.check_segments` sweeps. The planner
checked its picks against the objects *as the world model believed them*, grown by a margin;
:class:`ContactChecker` checks the legs the robot really executed against the *true* objects
(the ground truth with slips applied) at margin 0 by default, so that a reported contact is a
contact of the shapes (up to the checker's conservative bounds, see
:mod:`tableclear.reachability.objects`).

Per pick attempt the legs are (:data:`PICK_LEGS`, :data:`FAILED_LEGS`): home → pre-grasp and
pre-grasp → grasp with the gripper open, grasp → lift closed, lift → tray carrying the object
(a successful grasp) and tray → home open; a failed grasp goes lift → home open instead. As in
the planner's model the object being picked is not checked on its own attempt (the gripper
is meant to reach around it). The check runs in ``full`` mode: a leg that also hits the table
(a fixed obstacle), the mobile base or the arm itself reports the first such hit, and its
object contacts are still all found.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tableclear.costs.collisions import DEFAULT_RESOLUTION
from tableclear.execution.motion import ArmLeg
from tableclear.geometry import FloatArray, planar_matrix
from tableclear.reachability.objects import (
    EXCLUDED_REASONS,
    ObjectObstacles,
    PickChecker,
    grasp_width,
    payload_box,
    table_box,
)
from tableclear.robot.model import RobotModel
from tableclear.scene.library import ObjectLibrary
from tableclear.scene.schema import Table

MODES = {0: "open", 1: "closed", 2: "carrying"}
"""Gripper state of each leg mode of :meth:`PickChecker.check_segments`."""
PICK_LEGS = (
    ("home → pre-grasp", 0),
    ("pre-grasp → grasp", 0),
    ("grasp → lift", 1),
    ("lift → tray", 2),
    ("tray → home", 0),
)
"""The legs of a successful pick and their modes."""
FAILED_LEGS = (
    ("home → pre-grasp", 0),
    ("pre-grasp → grasp", 0),
    ("grasp → lift", 1),
    ("lift → home", 0),
)
"""The legs of a failed attempt (the gripper closed on nothing) and their modes."""
TABLE = "table"
"""What :attr:`Contact.touched` says for the table."""


@dataclass(frozen=True)
class ExecutedLeg:
    """One straight joint leg as executed: name, start and end configuration, mode, start time."""

    name: str
    q0: FloatArray
    q1: FloatArray
    mode: int
    start: float


def pick_legs(legs: Sequence[ArmLeg | float], success: bool, start: float) -> list[ExecutedLeg]:
    """The arm legs of one attempt (the executor's list of Ruckig legs and gripper waits)
    with their names, modes and start times (the attempt starting at ``start``)."""
    spec = PICK_LEGS if success else FAILED_LEGS
    moves = [x for x in legs if not isinstance(x, float)]
    if len(moves) != len(spec):
        raise ValueError(
            f"a {'successful' if success else 'failed'} attempt has {len(spec)} arm legs, "
            f"got {len(moves)}"
        )
    out: list[ExecutedLeg] = []
    t = start
    it = iter(spec)
    for x in legs:
        if isinstance(x, float):
            t += x
            continue
        name, mode = next(it)
        out.append(ExecutedLeg(name, np.asarray(x.q0), np.asarray(x.q1), mode, t))
        t += x.duration
    return out


class ContactChecker:
    """Checks executed legs against true objects, the table, the base and the arm itself.

    Parameters
    ----------
    robot
        The robot (with a collision model).
    table
        The true table, or every table of the room (each a solid block down to the floor,
        :func:`table_box`; a contact with any is reported as the table).
    library
        Object classes of the true objects.
    resolution
        The checker's motion resolution, m.
    margin
        Growth of every true object, m; 0 reports contacts of the shapes.
    """

    def __init__(
        self,
        robot: RobotModel,
        table: Table | Sequence[Table],
        library: ObjectLibrary,
        resolution: float = DEFAULT_RESOLUTION,
        margin: float = 0.0,
    ) -> None:
        if not (np.isfinite(margin) and margin >= 0):
            raise ValueError(f"contact margin must be a finite length >= 0 in m, got {margin!r}")
        self.checker = PickChecker(robot, resolution=resolution)
        self.robot = robot
        self.tables = [table_box(t) for t in ([table] if isinstance(table, Table) else table)]
        self.library = library
        self.margin = float(margin)

    def check(
        self,
        base_pose: FloatArray,
        legs: Sequence[ExecutedLeg],
        objects: Sequence[tuple[str, str, FloatArray]],
        grasp: tuple[str, FloatArray] | None,
    ) -> list[tuple[int, str]]:
        """What each leg touched: ``(leg index, touched)`` pairs in leg order, each once (the
        table, base or arm first, then the objects in the order given).

        Parameters
        ----------
        base_pose
            (x, y, yaw) of the mobile base during the legs.
        legs
            The executed legs.
        objects
            The true objects to check, ``(true id, class, T_world_object)`` (leave out the
            object being picked).
        grasp
            ``(class, T_object_tcp)`` of the object in the gripper on closed and carrying
            legs (finger width and payload box); None when no leg needs it.
        """
        if not legs:
            return []
        lib = self.library
        obstacles = ObjectObstacles.of([(T, lib[c]) for _, c, T in objects], self.margin)
        ids = [i for i, _, _ in objects]
        width = 0.0
        payload = None
        if grasp is not None:
            cls = lib[grasp[0]]
            width = grasp_width(cls, grasp[1], lib.gripper_stroke)
            payload = payload_box(cls, grasp[1], self.robot.T_flange_tcp)
        x, y, yaw = (float(v) for v in base_pose)
        T_world_arm = planar_matrix(x, y, yaw) @ self.robot.T_base_arm
        segs = np.stack([np.stack([np.asarray(g.q0), np.asarray(g.q1)]) for g in legs])
        modes = [g.mode for g in legs]
        found = self.checker.check_segments(
            T_world_arm, segs, modes, obstacles, width, payload, fixed=self.tables, full=True
        )
        hits, robot = found.hits, found.excluded
        out: list[tuple[int, str]] = []
        for i in range(len(legs)):
            if robot[i]:
                out.append((i, TABLE if int(robot[i]) == 1 else EXCLUDED_REASONS[int(robot[i])]))
            out += [(i, ids[m]) for m in np.flatnonzero(hits[i])]
        return out
