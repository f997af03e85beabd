"""The evaluation of grasp poses on the base grid: prefilter
(:mod:`tableclear.reachability.prefilter`), batch IK, branch choice, straight approach,
capsule checks and the whole-pick sweep (:class:`CandidateEvaluator`), and what it returns
(:class:`GraspCandidates`). :mod:`tableclear.reachability.candidates`
describes the candidates and caches them per grasp."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tableclear.costs.grasp import GraspTimer, nearest_equivalent
from tableclear.geometry import FloatArray, IntArray, invert, planar_matrix
from tableclear.reachability.cache import robot_digest
from tableclear.reachability.collision import CapsuleModel
from tableclear.reachability.grid import GridSpec, Region
from tableclear.reachability.memo import PoseMemo, PoseRows
from tableclear.reachability.prefilter import GridPrefilter
from tableclear.robot.kinematics import kinematics_of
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


@dataclass(frozen=True)
class GraspCandidates:
    """The candidate base poses of one grasp pose, with the chosen IK branch of each.

    Attributes
    ----------
    index
        (M, 3) grid indices (i, j, k) of the base poses.
    q_pre, q_grasp, q_lift
        (M, D) joint configurations along the pick (the representations the arm moves through).
    branch
        (M,) IK slot of the grasp's solution (see :class:`tableclear.robot.IkSolutions`).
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
    def empty(cls, dof: int = 6) -> GraspCandidates:
        """No candidate at all (a grasp evaluated nowhere: an empty region)."""
        z6 = np.zeros((0, dof))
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
        self.kin = kinematics_of(robot)
        self.pre = GridPrefilter(robot, table, grid, region)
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
        """:meth:`GridPrefilter.poses` of one grasp pose."""
        return self.pre.poses(T_world_tcp, allowed)

    # -- stage 2..4 -------------------------------------------------------------------------
    def evaluate(
        self,
        T_world_tcps: list[FloatArray],
        payloads: list[Payload] | None = None,
        regions: Sequence[Region] | None = None,
        memo: PoseMemo | None = None,
    ) -> list[GraspCandidates]:
        """Candidates of several grasp poses, with one batch IK call per stage; ``payloads``
        (one per grasp pose) make the sweep exact: closed fingers and the carried object;
        ``regions`` (one per grasp pose, each within the evaluator's region) restrict each
        grasp to its own part of the region, in the same batch; ``memo``: (grasp, pose)
        outcomes it holds are taken from it instead of evaluated, and the others are added
        to it (the same candidates either way)."""
        self._payloads = payloads
        if self.pre.region_idx is None:
            assert regions is None, "per-grasp regions need a region"
            idx_list = [self.prefilter(T) for T in T_world_tcps]
        elif regions is None:
            idx_list = self.pre.region_poses(T_world_tcps, [None] * len(T_world_tcps))
        else:
            ri = self.pre.region_idx
            poses = self.grid.pose(ri[:, 0], ri[:, 1], ri[:, 2])
            masks: dict[Region, npt.NDArray[np.bool_]] = {}
            for part in regions:
                if part not in masks:
                    masks[part] = part.contains(poses)
            idx_list = self.pre.region_poses(T_world_tcps, [masks[p] for p in regions])
        owner = np.concatenate(
            [np.full(len(ix), i, dtype=np.int64) for i, ix in enumerate(idx_list)]
        )
        idx = np.concatenate(idx_list) if idx_list else np.zeros((0, 3), dtype=np.int64)
        if memo is None:
            rows = self._evaluate_rows(idx, owner, T_world_tcps)
        else:
            setting = self._memo_setting()
            ids = [
                memo.grasp_id(setting, T, None if payloads is None else payloads[i])
                for i, T in enumerate(T_world_tcps)
            ]
            keys = memo.pose_keys(self.grid.pose(idx[:, 0], idx[:, 1], idx[:, 2]))
            hit, held = memo.lookup(ids, owner, keys)
            miss = np.flatnonzero(~hit)
            fresh = self._evaluate_rows(idx[miss], owner[miss], T_world_tcps)
            memo.store(ids, owner[miss], [keys[i] for i in miss], fresh)
            rows = PoseRows.empty(len(idx), self.kin.dof)
            rows.put(miss, fresh)
            if held is not None:
                rows.put(np.flatnonzero(hit), held)
        out = []
        for i in range(len(T_world_tcps)):
            m = owner == i
            k = m & rows.kept
            out.append(
                GraspCandidates(
                    index=idx[k],
                    q_pre=rows.q_pre[k],
                    q_grasp=rows.q_grasp[k],
                    q_lift=rows.q_lift[k],
                    branch=rows.branch[k],
                    tray=rows.tray[k],
                    time=rows.time[k],
                    manipulability=rows.manipulability[k],
                    n_reach=int(rows.reach[m].sum()),
                    n_kinematic=int(rows.kinematic[m].sum()),
                )
            )
        return out

    def _memo_setting(self) -> tuple[object, ...]:
        """What every outcome of this evaluator depends on besides the grasp and the pose
        (the :class:`PoseMemo` key's first part)."""
        t = self.table
        return (
            robot_digest(self.robot),
            tuple(t.pose),
            tuple(t.size),
            self.sweeper is not None,
            MAX_JOINT_STEP,
            APPROACH_TOLERANCE,
            APPROACH_SAMPLES,
        )

    def _evaluate_rows(
        self, idx: IntArray, owner: IntArray, T_world_tcps: list[FloatArray]
    ) -> PoseRows:
        """The outcome of grasp ``T_world_tcps[owner[i]]`` at grid pose ``idx[i]``, for every
        row: IK, branches, smoothness, pick times, then the branches in order of pick time
        until one clears every check."""
        n_all = len(idx)
        T_world_tcp = np.stack(T_world_tcps)[owner] if len(owner) else np.zeros((0, 4, 4))
        pose = self.grid.pose(idx[:, 0], idx[:, 1], idx[:, 2])
        T_world_arm = planar_matrix(pose[:, 0], pose[:, 1], pose[:, 2]) @ self.T_base_arm
        T_arm_world = invert(T_world_arm)

        out = PoseRows.empty(n_all, self.kin.dof)
        sol = self.kin.ik(T_arm_world @ T_world_tcp @ self.T_tcp_flange)
        reach = sol.valid.any(axis=1)
        out.reach[:] = reach
        r = np.flatnonzero(reach)
        T_world_tcp, T_arm_world = T_world_tcp[r], T_arm_world[r]
        n = len(r)
        pr, ps, qp, qg, ql = self._branches(sol.q[r], sol.valid[r], T_arm_world, T_world_tcp)

        lo, hi = self.timer.lower, self.timer.upper
        qp2 = nearest_equivalent(qp, self.timer.home, lo, hi)
        qg2 = nearest_equivalent(qg, qp2, lo, hi)
        ql2 = nearest_equivalent(ql, qg2, lo, hi)
        smooth = (np.abs(qg2 - qp2).max(-1) < MAX_JOINT_STEP) & (
            np.abs(ql2 - qg2).max(-1) < MAX_JOINT_STEP
        )
        pr, ps, qp2, qg2, ql2 = pr[smooth], ps[smooth], qp2[smooth], qg2[smooth], ql2[smooth]
        out.kinematic[r[np.unique(pr)]] = True
        ptime, ptray = self.timer.chain(qp2, qg2, ql2)

        # Try branches in order of pick time; a row keeps the first one that is collision-free.
        order = np.lexsort((ptime, pr))
        pr, ps, ptime, ptray = pr[order], ps[order], ptime[order], ptray[order]
        qp2, qg2, ql2 = qp2[order], qg2[order], ql2[order]
        chosen = np.full(n, -1, dtype=np.int64)  # index into the pair arrays
        first = np.flatnonzero(np.r_[True, pr[1:] != pr[:-1]]) if len(pr) else np.zeros(0, int)
        last = np.r_[first[1:], len(pr)]
        cursor = first.copy()
        grasp_of = owner[r]
        while len(cursor):
            rows = pr[cursor]
            free = self._clear(
                qp2[cursor], qg2[cursor], ql2[cursor], T_arm_world[rows], T_world_tcp[rows]
            )
            if self.sweeper is not None and free.any():
                sel = cursor[free]
                free[free] = self._swept_clear(
                    qp2[sel],
                    qg2[sel],
                    ql2[sel],
                    ptray[sel],
                    T_arm_world[pr[sel]],
                    grasp_of[pr[sel]],
                )
            chosen[rows[free]] = cursor[free]
            nxt = cursor[~free] + 1
            alive = nxt < last[~free]
            cursor, last = nxt[alive], last[~free][alive]

        keep = np.flatnonzero(chosen >= 0)
        c = chosen[keep]
        at = r[keep]
        out.kept[at] = True
        out.q_pre[at], out.q_grasp[at], out.q_lift[at] = qp2[c], qg2[c], ql2[c]
        out.branch[at] = ps[c].astype(np.int64)
        out.tray[at] = ptray[c].astype(np.int64)
        out.time[at] = ptime[c]
        out.manipulability[at] = self.kin.manipulability(qg2[c], self.T_flange_tcp)
        return out

    def _branches(
        self,
        q: FloatArray,
        valid: npt.NDArray[np.bool_],
        T_arm_world: FloatArray,
        T_world_tcp: FloatArray,
    ) -> tuple[IntArray, IntArray, FloatArray, FloatArray, FloatArray]:
        """The (row, slot) pairs of grasp solutions whose pre-grasp and lift poses are solved
        on the same branch, with their raw configurations ``(rows, slots, q_pre, q_grasp,
        q_lift)``.

        A UR arm's slots are branches: the pre-grasp and lift poses are solved for every
        branch, and a pair needs the same slot at all three. A URDF arm's slots are not: the
        pre-grasp and lift poses are solved from each grasp solution (tracking IK), which
        stays on its branch for a 10 cm move.
        """
        g = self.robot.gripper
        T_pre = np.eye(4)
        T_pre[2, 3] = -g.pregrasp_offset
        T_lift = np.eye(4)
        T_lift[2, 3] = g.lift_height
        pre = T_arm_world @ T_world_tcp @ T_pre @ self.T_tcp_flange
        lift = T_arm_world @ T_lift @ T_world_tcp @ self.T_tcp_flange
        if self.kin.consistent_slots:
            n = len(q)
            both = self.kin.ik(np.concatenate([pre, lift]))
            qp, vp = both.q[:n], both.valid[:n]
            ql, vl = both.q[n:], both.valid[n:]
            # Work on the (row, slot) pairs where all three poses have that branch.
            pr, ps = np.nonzero(valid & vp & vl)
            return pr, ps, qp[pr, ps], q[pr, ps], ql[pr, ps]
        pr, ps = np.nonzero(valid)
        qg = q[pr, ps]
        qp, okp = self.kin.ik_near(pre[pr], qg)
        ql, okl = self.kin.ik_near(lift[pr], qg)
        ok = okp & okl
        return pr[ok], ps[ok], qp[ok], qg[ok], ql[ok]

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
        )  # (m, S, D)
        # Straightness: TCP at the interior samples vs the line pre-grasp -> grasp (arm frame).
        interior = samples[:, 1 : 1 + APPROACH_SAMPLES].reshape(-1, q_pre.shape[-1])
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
            self.kin,
            samples[rows],
            T_table_arm,
            self.T_base_arm,
            self.table_box,
            self.base_box,
        )
        return ok
