"""Candidate base poses per grasp: batch IK on a world-aligned grid of floor poses.

For a grasp (a TCP pose in the world), the candidate base poses are the grid poses
``(i λ, j λ, k φ)`` whose footprint is clear of the table and from which

* an IK branch reaches the grasp, the pre-grasp (``pregrasp_offset`` back along the TCP's
  approach axis z) and the lift pose (``lift_height`` straight up) within the joint limits,
  with no joint jumping more than :data:`MAX_JOINT_STEP` between them;
* the straight approach is a joint move whose TCP stays within :data:`APPROACH_TOLERANCE` of
  the pre-grasp → grasp line (checked at :data:`APPROACH_SAMPLES` interior points);
* the capsule model (``robot.yaml``, ``collision``) clears the table block and the mobile
  base's body at the pre-grasp, along the approach, at the grasp and at the lift pose;
* with ``sweep`` (the geometry-aware costs), the whole pick, all five joint legs, also clears
  the table, the base and the arm itself (:class:`tableclear.reachability.objects.PickChecker`,
  gripper open, nothing carried: the collision stage of the costs then checks the exact
  gripper and the carried object, and the other objects).

Among the branches that pass, the one with the least pick time is kept
(:class:`tableclear.costs.grasp.GraspTimer`), with its manipulability.

Why a world grid and not a map in the grasp frame (the paper's IRM, Sec. 4.1.1): see
``docs/costs.md``. In short, a world grid lets one base pose serve several objects, which is
what the sequencer exploits, and it keeps the number of distinct base positions small, which
makes the K×K navigation matrix cheap; the batch IK makes direct evaluation fast enough.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tableclear.costs.grasp import GraspTimer, nearest_equivalent
from tableclear.geometry import FloatArray, IntArray, invert, planar_matrix
from tableclear.reachability.cache import NpzCache, hash_key
from tableclear.reachability.collision import CapsuleModel, dh_frames

# The grid, its budget and its regions live in grid.py; importable from here as before.
from tableclear.reachability.grid import GridSpec as GridSpec
from tableclear.reachability.grid import Region as Region
from tableclear.reachability.grid import grid_budget_problem as grid_budget_problem
from tableclear.reachability.grid import grid_problems as grid_problems
from tableclear.robot._derived import derived
from tableclear.robot.kinematics import ArmKinematics
from tableclear.robot.model import RobotModel
from tableclear.scene.schema import Table

Payload = tuple[FloatArray, FloatArray, float]
"""What a grasp carries: the object's box in the flange frame (``T_flange_box``, half extents)
and the fingers' opening on it, m (see :func:`tableclear.reachability.objects.payload_box`)."""

MAX_JOINT_STEP = 1.0
"""Largest joint change (rad) allowed between grasp and pre-grasp or lift in one branch; a
10 cm move needing more is a branch flip near a singularity, not a smooth motion."""
APPROACH_TOLERANCE = 0.01
"""Largest distance (m) of the TCP from the straight approach line during the joint move."""
APPROACH_SAMPLES = 3
"""Interior samples of the approach checked for collision and straightness."""
CACHE_VERSION = "reach-4"
"""Bumped whenever the meaning of cached arrays changes."""


@dataclass(frozen=True)
class GraspCandidates:
    """The candidate base poses of one grasp pose, with the chosen IK branch of each.

    Attributes
    ----------
    index
        (M, 3) grid indices (i, j, k) of the base poses.
    q_pre, q_grasp, q_lift
        (M, 6) joint configurations along the pick (the representations the arm moves through).
    branch
        (M,) IK branch slot (see :class:`tableclear.robot.IkSolutions`).
    tray
        (M,) tray release branch used by the timed pick.
    time
        (M,) pick time, s.
    manipulability
        (M,) Yoshikawa manipulability ``|det J|`` at the grasp (J at the TCP).
    n_reach
        Number of grid poses (footprint clear of the table) with an IK solution of the grasp.
    n_kinematic
        Of those, poses with a branch that also reaches pre-grasp and lift smoothly.
    """

    index: IntArray
    q_pre: FloatArray
    q_grasp: FloatArray
    q_lift: FloatArray
    branch: IntArray
    tray: IntArray
    time: FloatArray
    manipulability: FloatArray
    n_reach: int
    n_kinematic: int

    def to_arrays(self) -> dict[str, npt.NDArray[np.generic]]:
        """The fields as arrays (for the cache)."""
        out: dict[str, npt.NDArray[np.generic]] = {
            k: getattr(self, k)
            for k in ("index", "q_pre", "q_grasp", "q_lift", "branch", "tray", "time")
        }
        out["manipulability"] = self.manipulability
        out["counts"] = np.array([self.n_reach, self.n_kinematic], dtype=np.int64)
        return out

    @classmethod
    def empty(cls) -> GraspCandidates:
        """No candidate at all (a grasp evaluated nowhere: an empty region)."""
        z6 = np.zeros((0, 6))
        zi = np.zeros(0, dtype=np.int64)
        return cls(
            np.zeros((0, 3), dtype=np.int64), z6, z6, z6, zi, zi, np.zeros(0), np.zeros(0), 0, 0
        )

    @classmethod
    def from_arrays(cls, z: dict[str, npt.NDArray[np.generic]]) -> GraspCandidates:
        """Inverse of :meth:`to_arrays`."""
        c = np.asarray(z["counts"], dtype=np.int64)
        return cls(
            index=np.asarray(z["index"], dtype=np.int64),
            q_pre=np.asarray(z["q_pre"], dtype=np.float64),
            q_grasp=np.asarray(z["q_grasp"], dtype=np.float64),
            q_lift=np.asarray(z["q_lift"], dtype=np.float64),
            branch=np.asarray(z["branch"], dtype=np.int64),
            tray=np.asarray(z["tray"], dtype=np.int64),
            time=np.asarray(z["time"], dtype=np.float64),
            manipulability=np.asarray(z["manipulability"], dtype=np.float64),
            n_reach=int(c[0]),
            n_kinematic=int(c[1]),
        )


def grasp_key(
    robot: RobotModel,
    grid: GridSpec,
    T_world_tcp: FloatArray,
    table: Table,
    sweep: bool = False,
    payload: Payload | None = None,
    region: Region | None = None,
) -> str:
    """Cache key of a grasp's candidates: robot, λ, φ, the grasp pose, the table block,
    whether whole picks are swept and the region the poses are restricted to (if any).

    The table enters because the footprint and arm-vs-table checks are part of the result;
    the room and obstacles do not (they are filtered afterwards).
    """
    return _grasp_key(_setting_key(robot, grid, table, sweep, region), T_world_tcp, payload)


def _setting_key(
    robot: RobotModel, grid: GridSpec, table: Table, sweep: bool, region: Region | None
) -> str:
    """The digest of what a batch of grasps shares (all but the grasp and its payload)."""
    extra = {} if region is None else {"region": region.key()}
    return hash_key(
        {
            **extra,
            "v": CACHE_VERSION,
            "robot": derived(robot, "fingerprint-digest", lambda: hash_key(robot.fingerprint())),
            "lam": round(grid.lam, 12),
            "phi": round(grid.phi, 12),
            "table": [list(table.pose), list(table.size)],
            "tol": [MAX_JOINT_STEP, APPROACH_TOLERANCE, APPROACH_SAMPLES],
            "sweep": sweep,
        }
    )


def _grasp_key(setting: str, T_world_tcp: FloatArray, payload: Payload | None) -> str:
    grasp = np.round(np.asarray(T_world_tcp, dtype=np.float64)[:3].ravel(), 9).tolist()
    pl = (
        None
        if payload is None
        else np.round(np.r_[np.asarray(payload[0])[:3].ravel(), payload[1], payload[2]], 9).tolist()
    )
    return hash_key({"setting": setting, "grasp": grasp, "payload": pl})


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


def _manipulability(frames: FloatArray, T_flange_tcp: FloatArray) -> FloatArray:
    """|det J| of the geometric Jacobian at the TCP for DH frames (N, 7, 4, 4)."""
    p_tcp = (frames[:, 6] @ T_flange_tcp)[:, :3, 3]
    z = frames[:, :6, :3, 2]
    p = frames[:, :6, :3, 3]
    jac = np.empty((len(frames), 6, 6))
    jac[:, :3, :] = np.swapaxes(np.cross(z, p_tcp[:, None, :] - p), 1, 2)
    jac[:, 3:, :] = np.swapaxes(z, 1, 2)
    out: FloatArray = np.abs(np.linalg.det(jac))
    return out


class CandidateEvaluator:
    """Evaluates grasp poses on the base grid for one robot, table and grid.

    Parameters
    ----------
    robot, table, grid
        What the candidates depend on.
    sweep
        Also sweep each branch's whole pick against the table, the base and the arm itself,
        and keep the fastest branch that clears them.
    region
        Only grid poses in this region are candidates (None: the whole grid).
    """

    def __init__(
        self,
        robot: RobotModel,
        table: Table,
        grid: GridSpec,
        sweep: bool = False,
        region: Region | None = None,
    ) -> None:
        self.robot = robot
        self.table = table
        self.grid = grid
        self.region_idx = None if region is None else region.indices(grid)
        self._region_hit: npt.NDArray[np.bool_] | None = None
        self.kin = ArmKinematics.of(robot)
        self.timer = GraspTimer.of(robot)
        self.caps = CapsuleModel.of(robot)
        self.sweeper = None
        self._payloads: list[Payload] | None = None
        if sweep and self.caps is not None:
            from tableclear.reachability.objects import PickChecker, table_box

            self.sweeper = PickChecker(robot)
            self.sweep_fixed = [table_box(table)]
        self.T_base_arm = robot.T_base_arm
        self.T_flange_tcp = robot.T_flange_tcp
        self.T_tcp_flange = invert(robot.T_flange_tcp)
        dh = robot.arm.dh
        # Any IK solution has its wrist centre (frame 5) within this distance of the shoulder
        # point (frame 1 origin): the planar 2R chain plus the d4 offset reach frame 4, and
        # frame 5 is d5 further. An exact bound, so the prefilter drops no reachable pose.
        self.wrist_reach = float(np.hypot(abs(dh.a2) + abs(dh.a3), dh.d4) + dh.d5)
        self.mount_offset = float(np.hypot(*self.T_base_arm[:2, 3]))
        # The table as a solid block from the floor to its top, in the table frame; the
        # mobile base's body as a box over its footprint, in the base frame.
        t, b = table, robot.base
        self.table_box = (
            np.array([-t.size[0] / 2, -t.size[1] / 2, -1.0]),
            np.array([t.size[0] / 2, t.size[1] / 2, t.size[2]]),
        )
        bh = self.caps.base_height if self.caps is not None else 0.0
        self.base_box = (
            np.array([-b.length / 2, -b.width / 2, -1.0]),
            np.array([b.length / 2, b.width / 2, bh]),
        )

    # -- stage 1: grid poses near the grasp, footprint clear of the table -------------------
    def prefilter(
        self, T_world_tcp: FloatArray, allowed: npt.NDArray[np.bool_] | None = None
    ) -> IntArray:
        """Grid indices (M, 3) within the exact reach bound of a grasp, footprint off the table;
        ``allowed`` (one per region pose) restricts the region's poses further."""
        g, dh = self.grid, self.robot.arm.dh
        T_world_flange = T_world_tcp @ self.T_tcp_flange
        p05 = T_world_flange[:3, 3] - dh.d6 * T_world_flange[:3, 2]
        r = self.wrist_reach + self.mount_offset
        region_hit = None
        if self.region_idx is not None:
            # The region's poses within the same disk: the same set as below, intersected.
            ri = self.region_idx
            near = np.hypot(ri[:, 0] * g.lam - p05[0], ri[:, 1] * g.lam - p05[1]) <= r
            if allowed is not None:
                near &= allowed
            idx = ri[near]
            region_hit = self._region_footprint_hit()[near]
        else:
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
        # Shoulder point (frame 1 origin) in the world, exactly, for every pose.
        p01_base = self.T_base_arm @ np.array([0.0, 0.0, dh.d1, 1.0])
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        p01 = np.column_stack(
            [
                pose[:, 0] + c * p01_base[0] - s * p01_base[1],
                pose[:, 1] + s * p01_base[0] + c * p01_base[1],
                np.full(len(pose), p01_base[2]),
            ]
        )
        keep = np.linalg.norm(p01 - p05, axis=1) <= self.wrist_reach + 1e-9
        hit = self._footprint_hit(pose) if region_hit is None else region_hit
        out: IntArray = idx[keep & ~hit]
        return out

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

    # -- stage 2..4 -------------------------------------------------------------------------
    def evaluate(
        self,
        T_world_tcps: list[FloatArray],
        payloads: list[Payload] | None = None,
        regions: Sequence[Region] | None = None,
    ) -> list[GraspCandidates]:
        """Candidates of several grasp poses, with one batch IK call per stage; ``payloads``
        (one per grasp pose) make the sweep exact: closed fingers and the carried object;
        ``regions`` (one per grasp pose, each within the evaluator's region) restrict each
        grasp to its own part of the region, in the same batch."""
        self._payloads = payloads
        if regions is None:
            idx_list = [self.prefilter(T) for T in T_world_tcps]
        else:
            assert self.region_idx is not None, "per-grasp regions need a region"
            ri = self.region_idx
            poses = self.grid.pose(ri[:, 0], ri[:, 1], ri[:, 2])
            masks: dict[Region, npt.NDArray[np.bool_]] = {}
            idx_list = []
            for T, part in zip(T_world_tcps, regions, strict=True):
                if part not in masks:
                    masks[part] = part.contains(poses)
                idx_list.append(self.prefilter(T, masks[part]))
        owner = np.concatenate(
            [np.full(len(ix), i, dtype=np.int64) for i, ix in enumerate(idx_list)]
        )
        idx = np.concatenate(idx_list) if idx_list else np.zeros((0, 3), dtype=np.int64)
        T_world_tcp = np.stack(T_world_tcps)[owner] if len(owner) else np.zeros((0, 4, 4))
        pose = self.grid.pose(idx[:, 0], idx[:, 1], idx[:, 2])
        T_world_arm = planar_matrix(pose[:, 0], pose[:, 1], pose[:, 2]) @ self.T_base_arm
        T_arm_world = invert(T_world_arm)

        sol = self.kin.ik(T_arm_world @ T_world_tcp @ self.T_tcp_flange)
        reach = sol.valid.any(axis=1)
        n_reach = np.bincount(owner[reach], minlength=len(T_world_tcps))
        r = np.flatnonzero(reach)
        idx, owner, T_world_tcp, T_arm_world = idx[r], owner[r], T_world_tcp[r], T_arm_world[r]
        qg, vg = sol.q[r], sol.valid[r]

        g = self.robot.gripper
        T_pre = np.eye(4)
        T_pre[2, 3] = -g.pregrasp_offset
        T_lift = np.eye(4)
        T_lift[2, 3] = g.lift_height
        n = len(r)
        both = self.kin.ik(
            np.concatenate(
                [
                    T_arm_world @ T_world_tcp @ T_pre @ self.T_tcp_flange,
                    T_arm_world @ T_lift @ T_world_tcp @ self.T_tcp_flange,
                ]
            )
        )
        qp, vp = both.q[:n], both.valid[:n]
        ql, vl = both.q[n:], both.valid[n:]

        lo, hi = self.timer.lower, self.timer.upper
        # Work on the (row, slot) pairs where all three poses have that branch.
        pr, ps = np.nonzero(vg & vp & vl)
        qp2 = nearest_equivalent(qp[pr, ps], self.timer.home, lo, hi)
        qg2 = nearest_equivalent(qg[pr, ps], qp2, lo, hi)
        ql2 = nearest_equivalent(ql[pr, ps], qg2, lo, hi)
        smooth = (np.abs(qg2 - qp2).max(-1) < MAX_JOINT_STEP) & (
            np.abs(ql2 - qg2).max(-1) < MAX_JOINT_STEP
        )
        pr, ps, qp2, qg2, ql2 = pr[smooth], ps[smooth], qp2[smooth], qg2[smooth], ql2[smooth]
        n_kin = np.bincount(owner[np.unique(pr)], minlength=len(T_world_tcps))
        ptime, ptray = self.timer.chain(qp2, qg2, ql2)

        # Try branches in order of pick time; a row keeps the first one that is collision-free.
        order = np.lexsort((ptime, pr))
        pr, ps, ptime, ptray = pr[order], ps[order], ptime[order], ptray[order]
        qp2, qg2, ql2 = qp2[order], qg2[order], ql2[order]
        chosen = np.full(n, -1, dtype=np.int64)  # index into the pair arrays
        first = np.flatnonzero(np.r_[True, pr[1:] != pr[:-1]]) if len(pr) else np.zeros(0, int)
        last = np.r_[first[1:], len(pr)]
        cursor = first.copy()
        while len(cursor):
            rows = pr[cursor]
            free = self._clear(
                qp2[cursor], qg2[cursor], ql2[cursor], T_arm_world[rows], T_world_tcp[rows]
            )
            if self.sweeper is not None and free.any():
                sel = cursor[free]
                free[free] = self._swept_clear(
                    qp2[sel], qg2[sel], ql2[sel], ptray[sel], T_arm_world[pr[sel]], owner[pr[sel]]
                )
            chosen[rows[free]] = cursor[free]
            nxt = cursor[~free] + 1
            alive = nxt < last[~free]
            cursor, last = nxt[alive], last[~free][alive]

        keep = np.flatnonzero(chosen >= 0)
        c = chosen[keep]
        q_grasp = qg2[c]
        frames = dh_frames(self.robot.arm.dh.array(), q_grasp)
        manip = _manipulability(frames, self.T_flange_tcp) if len(keep) else np.zeros(0)
        out = []
        for i in range(len(T_world_tcps)):
            m = owner[keep] == i
            out.append(
                GraspCandidates(
                    index=idx[keep][m],
                    q_pre=qp2[c][m],
                    q_grasp=q_grasp[m],
                    q_lift=ql2[c][m],
                    branch=ps[c][m].astype(np.int64),
                    tray=ptray[c][m].astype(np.int64),
                    time=ptime[c][m],
                    manipulability=manip[m],
                    n_reach=int(n_reach[i]),
                    n_kinematic=int(n_kin[i]),
                )
            )
        return out

    def _swept_clear(
        self,
        q_pre: FloatArray,
        q_grasp: FloatArray,
        q_lift: FloatArray,
        tray: IntArray,
        T_arm_world: FloatArray,
        grasp: IntArray,
    ) -> npt.NDArray[np.bool_]:
        """Rows whose whole pick clears the table, the base and the arm itself: with the
        grasp pose's payload (fingers closed on the object, the object carried) when known,
        else with the fingers open and nothing carried."""
        from tableclear.reachability.objects import ObjectObstacles

        assert self.sweeper is not None
        m = len(q_pre)
        T_box: FloatArray = np.broadcast_to(np.eye(4), (m, 4, 4))
        half, width = np.zeros((m, 3)), np.full(m, np.inf)  # open fingers, nothing carried
        if self._payloads is not None:
            T_box = np.stack([self._payloads[g][0] for g in grasp]).reshape(m, 4, 4)
            half = np.stack([self._payloads[g][1] for g in grasp]).reshape(m, 3)
            width = np.array([self._payloads[g][2] for g in grasp], dtype=np.float64)
        res = self.sweeper.check(
            invert(T_arm_world),
            q_pre,
            q_grasp,
            q_lift,
            tray,
            ObjectObstacles.of([]),
            np.full(m, -1, dtype=np.int64),
            T_box,
            half,
            width,
            fixed=self.sweep_fixed,
        )
        out: npt.NDArray[np.bool_] = res.excluded == 0
        return out

    def _clear(
        self,
        q_pre: FloatArray,
        q_grasp: FloatArray,
        q_lift: FloatArray,
        T_arm_world: FloatArray,
        T_world_tcp: FloatArray,
    ) -> npt.NDArray[np.bool_]:
        """Rows whose approach is straight and whose capsules clear the table and base."""
        m = len(q_pre)
        s = np.linspace(0.0, 1.0, APPROACH_SAMPLES + 2)[1:-1]
        interp = q_pre[:, None, :] + s[None, :, None] * (q_grasp - q_pre)[:, None, :]
        samples = np.concatenate(
            [q_pre[:, None], interp, q_grasp[:, None], q_lift[:, None]], axis=1
        )  # (m, S, 6)
        # Straightness: TCP at the interior samples vs the line pre-grasp -> grasp (arm frame).
        interior = samples[:, 1 : 1 + APPROACH_SAMPLES].reshape(-1, 6)
        T_arm_flange = self.kin.fk(np.ascontiguousarray(interior)).reshape(m, -1, 4, 4)
        tcp = (T_arm_flange @ self.T_flange_tcp)[..., :3, 3]
        T_arm_tcp = T_arm_world @ T_world_tcp
        end = T_arm_tcp[:, :3, 3]
        axis = T_arm_tcp[:, :3, 2]
        rel = tcp - end[:, None, :]
        along = np.einsum("msi,mi->ms", rel, axis)
        off = np.linalg.norm(rel - along[..., None] * axis[:, None, :], axis=-1)
        ok: npt.NDArray[np.bool_] = off.max(axis=1) <= APPROACH_TOLERANCE
        if self.caps is None or not ok.any():
            return ok
        rows = np.flatnonzero(ok)
        T_table_arm = invert(self.table.T_world_table) @ invert(T_arm_world[rows])
        ok[rows] = self.caps.clear(
            self.robot.arm.dh.array(),
            samples[rows],
            T_table_arm,
            self.T_base_arm,
            self.table_box,
            self.base_box,
        )
        return ok


def grasp_candidates(
    robot: RobotModel,
    table: Table,
    grid: GridSpec,
    T_world_tcps: list[FloatArray],
    cache: NpzCache | None = None,
    sweep: bool = False,
    payloads: list[Payload] | None = None,
    region: Region | None = None,
    regions: Sequence[Region] | None = None,
) -> list[GraspCandidates]:
    """Candidates of every grasp pose, from the cache where possible, else computed together.

    Parameters
    ----------
    robot, table, grid
        The robot, the table block, the base grid.
    T_world_tcps
        Grasp (TCP) poses in the world frame.
    cache
        Where results are looked up and stored; None disables caching.
    sweep
        Keep, per base pose, the fastest branch whose whole pick clears the table, the base
        and the arm itself (see :class:`CandidateEvaluator`).
    payloads
        With ``sweep``: per grasp pose, what it carries (closed fingers, the object's box).
    region
        Only grid poses in this region are candidates (None: the whole grid).
    regions
        Instead of ``region``: one region per grasp pose (each grasp's candidates are those
        of its own region alone, cached as such), evaluated together in one batch over
        their union.
    """
    pl: list[Payload | None] = (
        list(payloads) if payloads is not None else [None] * len(T_world_tcps)
    )
    per: list[Region | None] = list(regions) if regions is not None else [region] * len(pl)
    settings = {r: _setting_key(robot, grid, table, sweep, r) for r in dict.fromkeys(per)}
    keys = [_grasp_key(settings[r], T, p) for T, p, r in zip(T_world_tcps, pl, per, strict=True)]
    out: list[GraspCandidates | None] = []
    for k in keys:
        z = cache.load("grasp", k) if cache is not None else None
        out.append(GraspCandidates.from_arrays(z) if z is not None else None)
    missing = [i for i, c in enumerate(out) if c is None]
    if missing:
        mine: list[Region] | None = None
        if regions is not None:
            mine = [regions[i] for i in missing]
            union = Region(tuple(dict.fromkeys(b for r in mine for b in r.boxes)))
            ev = CandidateEvaluator(robot, table, grid, sweep, union)
        else:
            ev = CandidateEvaluator(robot, table, grid, sweep, region)
        fresh = ev.evaluate(
            [T_world_tcps[i] for i in missing],
            None if payloads is None else [payloads[i] for i in missing],
            mine,
        )
        for i, c in zip(missing, fresh, strict=True):
            out[i] = c
            if cache is not None:
                cache.store("grasp", keys[i], c.to_arrays())
    return [c for c in out if c is not None]


def grasp_candidates_on_tables(
    robot: RobotModel,
    tables: list[Table],
    table_of: list[int],
    grid: GridSpec,
    T_world_tcps: list[FloatArray],
    cache: NpzCache | None = None,
    sweep: bool = False,
    payloads: list[Payload] | None = None,
    region: Region | None = None,
    regions: Sequence[Region] | None = None,
) -> list[GraspCandidates]:
    """:func:`grasp_candidates` of grasp poses on several tables: grasp ``i`` is on
    ``tables[table_of[i]]``, whose block its candidates are checked against (footprint,
    arm and, with ``sweep``, the whole pick). Candidates come back in the grasps' order.

    The other tables and the obstacles are not part of these (cached) candidates: the
    footprint filter and the collision stage of the costs check them.
    """
    if len(table_of) != len(T_world_tcps):
        raise ValueError("table_of needs one table index per grasp pose")
    out: list[GraspCandidates | None] = [None] * len(T_world_tcps)
    for t in sorted(set(table_of)):
        mine = [i for i, k in enumerate(table_of) if k == t]
        got = grasp_candidates(
            robot,
            tables[t],
            grid,
            [T_world_tcps[i] for i in mine],
            cache,
            sweep,
            None if payloads is None else [payloads[i] for i in mine],
            region,
            None if regions is None else [regions[i] for i in mine],
        )
        for i, c in zip(mine, got, strict=True):
            out[i] = c
    return [c for c in out if c is not None]
