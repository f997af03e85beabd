"""An in-process memo of grasp evaluations per base pose, shared by cost computations on
different grids (:class:`PoseMemo`).

What :class:`~tableclear.reachability.evaluator.CandidateEvaluator` finds for a grasp at a
base pose (whether IK reaches it, whether a branch reaches its pre-grasp and lift poses
smoothly, and the fastest branch that passes every check) depends on the robot, the table,
the grasp, its payload and the pose; not on the grid or the region the pose came from. The
coarse-to-fine planner (:mod:`tableclear.refine`) evaluates grids whose poses partly
coincide: every level holds the earlier plans' own poses, and a level's box centres are
poses of the level before. With one memo for the whole ladder, a pose is evaluated once.

The persistent :class:`~tableclear.reachability.cache.NpzCache` stores whole per-grasp
results of one grid and region on disk; this memo works one pose at a time, in memory, for
the life of one call such as :func:`tableclear.refine.refine_plan`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields

import numpy as np
import numpy.typing as npt

from tableclear.geometry import FloatArray, IntArray

POSE_QUANTUM = 1e-9
"""Resolution (m, rad) of the pose keys: grid poses of different grids that are the same
pose (``i λ₁ = j λ₂``) agree far closer than this, and distinct ones differ far more."""


@dataclass(frozen=True)
class PoseRows:
    """The outcome of grasps at base poses, one row per (grasp, pose).

    Attributes
    ----------
    reach
        (n,) an IK solution of the grasp exists.
    kinematic
        (n,) a branch also reaches the pre-grasp and lift poses smoothly.
    kept
        (n,) a branch passes every check: the row is a candidate, with the fields below
        (zeros where not kept).
    q_pre, q_grasp, q_lift
        (n, D) the kept branch's configurations.
    branch, tray
        (n,) its IK slot and tray release branch.
    time, manipulability
        (n,) its pick time (s) and manipulability.
    """

    reach: npt.NDArray[np.bool_]
    kinematic: npt.NDArray[np.bool_]
    kept: npt.NDArray[np.bool_]
    q_pre: FloatArray
    q_grasp: FloatArray
    q_lift: FloatArray
    branch: IntArray
    tray: IntArray
    time: FloatArray
    manipulability: FloatArray

    @classmethod
    def empty(cls, n: int, dof: int) -> PoseRows:
        """``n`` rows that reach nothing."""
        no = np.zeros(n, dtype=bool)
        q = np.zeros((n, dof))
        zi = np.zeros(n, dtype=np.int64)
        return cls(
            no, no.copy(), no.copy(), q, q.copy(), q.copy(), zi, zi.copy(), np.zeros(n), np.zeros(n)
        )

    def take(self, sel: npt.NDArray[np.intp] | npt.NDArray[np.bool_]) -> PoseRows:
        return PoseRows(*(getattr(self, f)[sel] for f in _FIELDS))

    def put(self, at: npt.NDArray[np.intp], rows: PoseRows) -> None:
        """Write ``rows`` into rows ``at`` of this one (in place)."""
        for f in _FIELDS:
            getattr(self, f)[at] = getattr(rows, f)

    @classmethod
    def concat(cls, parts: Sequence[PoseRows]) -> PoseRows:
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in _FIELDS))


_FIELDS = tuple(f.name for f in fields(PoseRows))

GraspId = tuple[object, ...]
"""What a grasp's outcomes depend on besides the pose (see :meth:`PoseMemo.grasp_id`)."""


@dataclass
class _GraspRows:
    index: dict[tuple[int, int, int], int] = field(default_factory=dict)
    parts: list[PoseRows] = field(default_factory=list)
    rows: PoseRows | None = None

    def table(self) -> PoseRows:
        if len(self.parts) > 1 or self.rows is None:
            self.rows = PoseRows.concat(self.parts)
            self.parts = [self.rows]
        return self.rows


class PoseMemo:
    """Outcomes of grasps at base poses, by grasp and pose, to be looked up instead of
    evaluated again (see the module docstring).

    A grasp is identified by everything its outcome depends on besides the pose
    (:meth:`grasp_id`: the evaluator's setting, the grasp pose and its payload), so one memo
    may serve several robots, tables or scenes without confusing them. It keeps every row
    it is given; ``hits`` and ``misses`` count the rows looked up.
    """

    def __init__(self) -> None:
        self._grasps: dict[GraspId, _GraspRows] = {}
        self.hits = 0
        self.misses = 0

    @staticmethod
    def grasp_id(
        setting: object,
        T_world_tcp: FloatArray,
        payload: tuple[FloatArray, FloatArray, float] | None,
    ) -> GraspId:
        """The key of a grasp: the evaluator's ``setting`` (robot, table, checks), the grasp
        pose and the payload, rounded to :data:`POSE_QUANTUM`."""
        T = tuple(np.round(np.asarray(T_world_tcp, dtype=np.float64)[:3].ravel() / POSE_QUANTUM))
        if payload is None:
            return (setting, T, None)
        pl = np.r_[np.asarray(payload[0], dtype=np.float64)[:3].ravel(), payload[1], payload[2]]
        return (setting, T, tuple(np.round(pl / POSE_QUANTUM)))

    @staticmethod
    def pose_keys(poses: FloatArray) -> list[tuple[int, int, int]]:
        """The keys of base poses (M, 3), yaw in [0, 2π) as on every grid."""
        q = np.round(np.asarray(poses, dtype=np.float64).reshape(-1, 3) / POSE_QUANTUM)
        return [(int(a), int(b), int(c)) for a, b, c in q.astype(np.int64).tolist()]

    def __len__(self) -> int:
        """Rows held."""
        return sum(len(g.index) for g in self._grasps.values())

    def lookup(
        self, grasps: Sequence[GraspId], owner: IntArray, keys: Sequence[tuple[int, int, int]]
    ) -> tuple[npt.NDArray[np.bool_], PoseRows | None]:
        """Which rows (grasp ``grasps[owner[i]]`` at pose ``keys[i]``) are held, and their
        outcomes in row order (None when none is)."""
        n = len(owner)
        where = np.full(n, -1, dtype=np.int64)
        found: list[tuple[npt.NDArray[np.intp], npt.NDArray[np.int64], PoseRows]] = []
        for g in np.unique(owner).tolist():
            held = self._grasps.get(grasps[g])
            if held is None:
                continue
            mine = np.flatnonzero(owner == g)
            at = np.array([held.index.get(keys[i], -1) for i in mine.tolist()], dtype=np.int64)
            if (at >= 0).any():
                where[mine] = at
                found.append((mine[at >= 0], at[at >= 0], held.table()))
        hit = where >= 0
        self.hits += int(hit.sum())
        self.misses += int(n - hit.sum())
        if not found:
            return hit, None
        dof = found[0][2].q_grasp.shape[1]
        out = PoseRows.empty(int(hit.sum()), dof)
        slot = np.cumsum(hit) - 1
        for rows, at, table in found:
            out.put(slot[rows], table.take(at))
        return hit, out

    def store(
        self,
        grasps: Sequence[GraspId],
        owner: IntArray,
        keys: Sequence[tuple[int, int, int]],
        rows: PoseRows,
    ) -> None:
        """Hold the outcomes ``rows`` of grasp ``grasps[owner[i]]`` at pose ``keys[i]``."""
        for g in np.unique(owner).tolist():
            mine = np.flatnonzero(owner == g)
            held = self._grasps.setdefault(grasps[g], _GraspRows())
            base = len(held.index)
            new = [i for i in mine.tolist() if keys[i] not in held.index]
            for j, i in enumerate(new):
                held.index[keys[i]] = base + j
            if new:
                held.parts.append(rows.take(np.asarray(new, dtype=np.intp)))
