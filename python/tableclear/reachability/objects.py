"""Whole pick motions of the capsule arm checked against the objects still on the table.

A pick is five straight joint-space legs (see :mod:`tableclear.costs.grasp`): home → pre-grasp
→ grasp with the gripper open, grasp → lift with it closed, lift → tray closed and carrying the
object, tray → home open. :class:`PickChecker` checks every leg as a whole motion (not at
samples) with the Rust core (``_core.CollisionRobot``, ``src/collision/``): bisection with a
displacement bound, deciding each (body, obstacle) pair exactly once no point of the body moves
more than ``resolution`` between two checked configurations. The table and the mobile base's
body exclude an action, and so does a self-collision; an object that is hit is reported as a
*blocker* of the action (it must be removed first).

Usage::

    checker = PickChecker(robot)                       # once per robot
    objects = ObjectObstacles.from_scene(scene)        # bottom-face frames -> centre frames
    result = checker.check_actions(candidate_actions(scene), objects, scene_boxes(scene))
    result.excluded, result.hits                       # (A,) codes, (A, M) blockers

Approximations, all conservative except the last (worst cases):

* capsule vs box: the box grown by radius + margin, over-reporting by up to
  ``(sqrt(3) - 1) (r + margin)`` at corners; capsule vs cylinder: up to
  ``(sqrt(2) - 1) (r + margin)`` at the rims; exact on faces and the mantle;
* the carried object is its bounding box (a cylinder's square box over-reports by up to
  ``(sqrt(2) - 1) R`` across its corners); against a cylinder obstacle the payload is tested
  against the cylinder's bounding box (same bound); margins grow boxes as boxes, not rounded;
* between two checked configurations a body may dip into a margin-grown obstacle by at most
  ``resolution / 2`` (the motion check's only non-conservative step): with margins of at least
  ``resolution / 2`` the exact shapes are never touched.

Not modelled: the carried object against the arm itself, the grasped object on the legs
before the grasp (it is skipped on every leg), and the fingers' true closing motion (the
closed capsules are placed at the grasp width for the whole leg).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np
import numpy.typing as npt

from tableclear import _core
from tableclear.costs.grasp import GraspTimer
from tableclear.geometry import FloatArray, IntArray, invert, planar_matrix
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.collision import CapsuleModel

# The obstacle and payload helpers live in their own module; re-exported here.
from tableclear.reachability.obstacles import (
    BOX,
    CYLINDER,
    DEFAULT_MARGIN,
    ObjectObstacles,
    grasp_payload,
    grasp_width,
    obstacle_box,
    payload_box,
    scene_boxes,
    shape_centre,
    table_box,
)
from tableclear.robot._derived import derived
from tableclear.robot.kinematics import ChainKinematics, kinematics_of
from tableclear.robot.model import RobotModel
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import Scene

__all__ = [
    "BOX",
    "CYLINDER",
    "DEFAULT_MARGIN",
    "EXCLUDED_REASONS",
    "ObjectObstacles",
    "PickActions",
    "PickChecker",
    "PickCollisions",
    "candidate_actions",
    "grasp_payload",
    "grasp_width",
    "obstacle_box",
    "payload_box",
    "scene_boxes",
    "self_collision_pairs",
    "shape_centre",
    "table_box",
]

EXCLUDED_REASONS = {0: "free", 1: "fixed obstacle", 2: "mobile base", 3: "self-collision"}
"""Meaning of the ``excluded`` codes."""


ACM_PADDING = 0.01
"""Pairs within this distance (m) of contact at home are not checked for self-collision."""


def self_collision_pairs(
    caps: CapsuleModel, frames: FloatArray, padding: float = ACM_PADDING
) -> IntArray:
    """(P, 2) capsule index pairs checked for self-collision.

    ``frames`` (D + 1, 4, 4) are the arm's link frames at home
    (:meth:`~tableclear.robot.kinematics.Kinematics.frames`).

    The usual automatic allowed-collision rule: every pair except capsules in the same or
    adjacent link frames (neighbouring links always touch at their joint) and pairs that touch
    at the home configuration, with ``padding`` (they are in contact by construction). For
    the shipped UR5e model the padding drops exactly three pairs, each never in collision
    for any joint angles, as the DH structure shows (``tests/reachability``, which also
    samples it): pan housing / upper arm (the upper arm's axis runs 0.138 m off the pan axis,
    radii 0.075 + 0.06: 3 mm clearance always), wrist 1 / wrist 3 (every point pair differs by
    ``d5`` along ``z4``, orthogonal to both: at least 0.0997 m vs radii 0.09), wrist 2 /
    gripper body (at least ``d6`` = 0.0996 m vs radii 0.095). Checking them would only cost
    time: they sit within a few mm of contact along every motion.
    """
    f = np.asarray(frames, dtype=np.float64)
    a = np.einsum("cij,cj->ci", f[caps.frame], np.c_[caps.a, np.ones(len(caps.a))])[:, :3]
    b = np.einsum("cij,cj->ci", f[caps.frame], np.c_[caps.b, np.ones(len(caps.b))])[:, :3]
    out = []
    for i, j in combinations(range(len(caps.names)), 2):
        if abs(int(caps.frame[i]) - int(caps.frame[j])) <= 1:
            continue
        if _seg_dist(a[i], b[i], a[j], b[j]) <= caps.radius[i] + caps.radius[j] + padding:
            continue
        out.append((i, j))
    return np.asarray(out, dtype=np.int64).reshape(-1, 2)


def _seg_dist(p1: FloatArray, q1: FloatArray, p2: FloatArray, q2: FloatArray) -> float:
    # Distance of two segments by minimising over a fine grid of the first one's parameter
    # (the closest point on the second is exact): for the home-contact rule only.
    s = np.linspace(0.0, 1.0, 201)[:, None]
    x = p1 + s * (q1 - p1)
    d = q2 - p2
    dd = float(d @ d)
    t = np.clip(((x - p2) @ d) / dd, 0.0, 1.0)[:, None] if dd > 0 else np.zeros((len(s), 1))
    return float(np.linalg.norm(x - (p2 + t * d), axis=1).min())


@dataclass(frozen=True)
class PickActions:
    """A batch of picks as the checker's arrays (A actions).

    Attributes
    ----------
    T_world_arm
        (A, 4, 4) pose of the arm's DH base frame in the world.
    q_pre, q_grasp, q_lift
        (A, D) configurations the arm moves through.
    tray
        (A,) tray release branch.
    skip
        (A,) index of the grasped object among the obstacles, or -1.
    payload_T_flange, payload_half
        (A, 4, 4), (A, 3) the carried box in the flange frame (:func:`payload_box`).
    grasp_width
        (A,) finger opening on the object, m (:func:`grasp_width`).
    """

    T_world_arm: FloatArray
    q_pre: FloatArray
    q_grasp: FloatArray
    q_lift: FloatArray
    tray: IntArray
    skip: IntArray
    payload_T_flange: FloatArray
    payload_half: FloatArray
    grasp_width: FloatArray

    def __len__(self) -> int:
        return len(self.skip)


def candidate_actions(
    scene: Scene,
    lam: float = 0.25,
    phi_deg: float = 45.0,
    robot: RobotModel | None = None,
    library: ObjectLibrary | None = None,
    cache: NpzCache | None = None,
) -> PickActions:
    """Every candidate pick of every object's grasps (the reachability candidates, before the
    scene filters), with object indices in scene order."""
    from tableclear.reachability.candidates import GridSpec, grasp_candidates_on_tables
    from tableclear.robot import default_robot

    rob = robot or default_robot()
    lib = library or default_library()
    grid = GridSpec(lam, np.radians(phi_deg))
    owners, Ts, grasps, on = [], [], [], []
    for n, obj in enumerate(scene.objects):
        t = scene.table_index(obj)
        for g in lib[obj.class_name].grasps:
            owners.append(n)
            Ts.append(obj.T_world_object @ g.T_object_tcp)
            grasps.append((lib[obj.class_name], g.T_object_tcp))
            on.append(t)
    cands = grasp_candidates_on_tables(rob, scene.tables, on, grid, Ts, cache=cache)
    cols: dict[str, list[npt.NDArray[np.generic]]] = {
        k: [] for k in ("T", "pre", "grasp", "lift", "tray", "skip", "pT", "ph", "w")
    }
    for c, n, (cls_, T_object_tcp) in zip(cands, owners, grasps, strict=True):
        m = len(c.time)
        pose = grid.pose(c.index[:, 0], c.index[:, 1], c.index[:, 2])
        cols["T"].append(planar_matrix(pose[:, 0], pose[:, 1], pose[:, 2]) @ rob.T_base_arm)
        cols["pre"].append(c.q_pre)
        cols["grasp"].append(c.q_grasp)
        cols["lift"].append(c.q_lift)
        cols["tray"].append(c.tray)
        cols["skip"].append(np.full(m, n, dtype=np.int64))
        pT, ph = payload_box(cls_, T_object_tcp, rob.T_flange_tcp)
        cols["pT"].append(np.broadcast_to(pT, (m, 4, 4)))
        cols["ph"].append(np.broadcast_to(ph, (m, 3)))
        cols["w"].append(np.full(m, grasp_width(cls_, T_object_tcp, lib.gripper_stroke)))
    cat = {k: np.concatenate(v) if v else np.zeros(0) for k, v in cols.items()}
    dof = kinematics_of(rob).dof
    return PickActions(
        T_world_arm=cat["T"].reshape(-1, 4, 4).astype(np.float64),
        q_pre=cat["pre"].reshape(-1, dof).astype(np.float64),
        q_grasp=cat["grasp"].reshape(-1, dof).astype(np.float64),
        q_lift=cat["lift"].reshape(-1, dof).astype(np.float64),
        tray=cat["tray"].astype(np.int64),
        skip=cat["skip"].astype(np.int64),
        payload_T_flange=cat["pT"].reshape(-1, 4, 4).astype(np.float64),
        payload_half=cat["ph"].reshape(-1, 3).astype(np.float64),
        grasp_width=cat["w"].astype(np.float64),
    )


@dataclass(frozen=True)
class PickCollisions:
    """Result of :meth:`PickChecker.check`.

    Attributes
    ----------
    excluded
        (A,) uint8 code: 0 free, 1 fixed obstacle (table), 2 mobile base, 3 self-collision
        (:data:`EXCLUDED_REASONS`). The check of an action stops at its first exclusion.
    hits
        (A, M) whether object m blocks action a (all False for excluded actions).
    configs_checked
        Configurations whose geometry was computed, over all actions.
    """

    excluded: npt.NDArray[np.uint8]
    hits: npt.NDArray[np.bool_]
    configs_checked: int


class PickChecker:
    """Checks whole pick motions of one robot against fixed obstacles and objects.

    Parameters
    ----------
    robot
        The robot; its file must have a ``collision`` section.
    resolution
        Largest displacement (m) of any point of a body between two configurations at which a
        (body, obstacle) pair is decided exactly (see the module comment).
    robot_checks
        Also check the arm against itself and the mobile base (default). False checks only
        the objects and the fixed boxes given, for picks already known to clear the robot.
    """

    def __init__(
        self, robot: RobotModel, resolution: float = 0.01, robot_checks: bool = True
    ) -> None:
        caps = CapsuleModel.of(robot)
        if caps is None:
            raise ValueError(f"robot {robot.name} has no collision model")
        self.robot = robot
        self.caps = caps
        self.resolution = float(resolution)
        timer = GraspTimer.of(robot)
        self.home: FloatArray = timer.home
        self.tray_q: FloatArray = timer.tray_q
        self.kin = kinematics_of(robot)
        self.T_flange_tcp: FloatArray = robot.T_flange_tcp
        self.fingers = np.array([n.startswith("finger-") for n in caps.names])
        # Without robot checks, only the objects (and the fixed boxes given) are checked: for
        # picks whose arm, base and table clearance is already known (the reachability sweep).
        self.robot_checks = robot_checks
        self.self_pairs = (
            derived(
                robot,
                "self-collision-pairs",
                lambda: self_collision_pairs(caps, self.kin.frames(self.home[None])[0]),
            )
            if robot_checks
            else np.zeros((0, 2), dtype=np.int64)
        )
        b = robot.base
        lo = np.array([-b.length / 2, -b.width / 2, -1.0])
        hi = np.array([b.length / 2, b.width / 2, caps.base_height])
        T_base_box = np.eye(4)
        T_base_box[:3, 3] = (lo + hi) / 2
        self.T_arm_basebox: FloatArray = invert(robot.T_base_arm) @ T_base_box
        self.base_half: FloatArray = (hi - lo) / 2
        f = np.ascontiguousarray
        kin = self.kin
        make = (
            functools.partial(_core.CollisionRobot.from_chain, *kin.arrays)
            if isinstance(kin, ChainKinematics)
            else functools.partial(_core.CollisionRobot, f(kin.dh))  # type: ignore[attr-defined]
        )
        self.core = make(
            f(caps.packed()),
            f(caps.base_checked & robot_checks),
            f(self.self_pairs),
            f(self.T_arm_basebox),
            f(self.base_half),
        )

    def closed_capsules(self, width: float | FloatArray) -> FloatArray:
        """(A, C, 8) capsule rows with the fingers closed to ``width`` (m, (A,) or scalar).

        Each finger capsule's points are moved along the TCP's y axis so that its centre line
        is ``width / 2 + radius`` from the TCP's xz plane, on its own side; never wider than
        open.
        """
        w = np.atleast_1d(np.asarray(width, dtype=np.float64))
        packed = self.caps.packed()
        out = np.broadcast_to(packed, (len(w), *packed.shape)).copy()
        T = self.T_flange_tcp
        o, y = T[:3, 3], T[:3, 1]
        for c in np.flatnonzero(self.fingers):
            r = packed[c, 7]
            for cols in (slice(1, 4), slice(4, 7)):
                p = packed[c, cols]
                off = float((p - o) @ y)
                want = np.minimum(abs(off), w / 2 + r) * np.sign(off)
                out[:, c, cols] = p + (want - off)[:, None] * y
        return out

    @staticmethod
    def _obstacle_args(
        fixed: Sequence[tuple[FloatArray, FloatArray]],
        margin: float,
        objects: ObjectObstacles,
    ) -> tuple[
        FloatArray,
        FloatArray,
        FloatArray,
        FloatArray,
        npt.NDArray[np.uint8],
        FloatArray,
        FloatArray,
    ]:
        """The seven obstacle arrays both core calls take: fixed boxes (poses, half
        extents, margins), then the objects (poses, kinds, sizes, margins)."""
        n = len(fixed)
        f = np.ascontiguousarray
        return (
            f(np.asarray([t for t, _ in fixed], dtype=np.float64).reshape(n, 4, 4)),
            f(np.asarray([h for _, h in fixed], dtype=np.float64).reshape(n, 3)),
            np.full(n, float(margin)),
            f(objects.T_world_centre),
            f(objects.kind),
            f(objects.size),
            f(objects.margin),
        )

    def check(
        self,
        T_world_arm: FloatArray,
        q_pre: FloatArray,
        q_grasp: FloatArray,
        q_lift: FloatArray,
        tray: IntArray,
        objects: ObjectObstacles,
        skip: IntArray,
        payload_T_flange: FloatArray,
        payload_half: FloatArray,
        grasp_width: float | FloatArray,
        fixed: Sequence[tuple[FloatArray, FloatArray]] = (),
        fixed_margin: float = 0.0,
        full: bool = False,
    ) -> PickCollisions:
        """Checks A picks in one parallel call.

        Parameters
        ----------
        T_world_arm
            (A, 4, 4) pose of the arm's DH base frame in the world (base pose @ ``T_base_arm``).
        q_pre, q_grasp, q_lift
            (A, D) configurations, the representations the arm moves through.
        tray
            (A,) tray release branch (index into :attr:`tray_q`).
        objects
            The objects on the table.
        skip
            (A,) index into ``objects`` of the grasped object (not checked), or -1.
        payload_T_flange, payload_half
            (A, 4, 4) and (A, 3): the carried box (:func:`payload_box`); zero half extents
            mean nothing is carried.
        grasp_width
            Finger opening on the object, m, (A,) or one for all (:func:`grasp_width`).
        fixed
            ``(T_world_centre, half extents)`` boxes that exclude an action (the table:
            :func:`table_box`), grown by ``fixed_margin``.
        full
            Go on after an exclusion and report every object hit too (counting contacts of
            motions that also hit the table, the base or the arm itself).
        """
        a, d = len(np.atleast_1d(skip)), self.kin.dof
        f = np.ascontiguousarray
        w = np.broadcast_to(np.asarray(grasp_width, dtype=np.float64), (a,))
        out = self.core.pick_collisions(
            f(self.home),
            f(T_world_arm, dtype=np.float64).reshape(a, 4, 4),
            f(q_pre, dtype=np.float64).reshape(a, d),
            f(q_grasp, dtype=np.float64).reshape(a, d),
            f(q_lift, dtype=np.float64).reshape(a, d),
            f(self.tray_q[np.asarray(tray, dtype=np.int64)]).reshape(a, d),
            f(self.closed_capsules(w)),
            f(skip, dtype=np.int64).reshape(a),
            f(payload_T_flange, dtype=np.float64).reshape(a, 4, 4),
            f(payload_half, dtype=np.float64).reshape(a, 3),
            *self._obstacle_args(fixed, fixed_margin, objects),
            resolution=self.resolution,
            full=full,
        )
        return PickCollisions(out["excluded"], out["hits"], int(out["configs_checked"]))

    def check_actions(
        self,
        actions: PickActions,
        objects: ObjectObstacles,
        fixed: Sequence[tuple[FloatArray, FloatArray]] = (),
        fixed_margin: float = 0.0,
    ) -> PickCollisions:
        """:meth:`check` of a :class:`PickActions` batch."""
        a = actions
        return self.check(
            a.T_world_arm,
            a.q_pre,
            a.q_grasp,
            a.q_lift,
            a.tray,
            objects,
            a.skip,
            a.payload_T_flange,
            a.payload_half,
            a.grasp_width,
            fixed,
            fixed_margin,
        )

    def check_segments(
        self,
        T_world_arm: FloatArray,
        segments: FloatArray,
        mode: npt.NDArray[np.uint8] | Sequence[int],
        objects: ObjectObstacles,
        grasp_width: float = 0.0,
        payload: tuple[FloatArray, FloatArray] | None = None,
        fixed: Sequence[tuple[FloatArray, FloatArray]] = (),
        fixed_margin: float = 0.0,
        full: bool = False,
    ) -> PickCollisions:
        """Checks S straight joint segments at one arm base pose (the execution side).

        ``segments`` (S, 2, D) are start and end configurations; ``mode`` (S,) is 0 (gripper
        open), 1 (closed to ``grasp_width``) or 2 (closed and carrying ``payload``, a
        ``(T_flange_box, half)`` pair). No object is skipped: leave the carried one out of
        ``objects``. A zero-length segment is a static check of one configuration. ``full``:
        an exclusion does not stop a segment's check (as in :meth:`check`).
        """
        s = np.asarray(segments, dtype=np.float64).reshape(-1, 2, self.kin.dof)
        md = np.asarray(mode, dtype=np.uint8).reshape(-1)
        if payload is None:
            if (md == 2).any():
                raise ValueError("mode 2 (carrying) needs a payload")
            payload = (np.eye(4), np.zeros(3))
        f = np.ascontiguousarray
        out = self.core.segments_collisions(
            f(T_world_arm, dtype=np.float64),
            f(s),
            f(md),
            f(self.closed_capsules(grasp_width)[0]),
            f(payload[0], dtype=np.float64),
            f(payload[1], dtype=np.float64),
            *self._obstacle_args(fixed, fixed_margin, objects),
            resolution=self.resolution,
            full=full,
        )
        return PickCollisions(out["excluded"], out["hits"], int(out["configs_checked"]))
