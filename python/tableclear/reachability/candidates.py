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

import numpy as np

from tableclear.geometry import FloatArray
from tableclear.reachability.cache import NpzCache, hash_key, robot_digest

# The evaluator and its result live in evaluator.py; importable from here as before.
from tableclear.reachability.evaluator import APPROACH_SAMPLES as APPROACH_SAMPLES
from tableclear.reachability.evaluator import APPROACH_TOLERANCE as APPROACH_TOLERANCE
from tableclear.reachability.evaluator import MAX_JOINT_STEP as MAX_JOINT_STEP
from tableclear.reachability.evaluator import CandidateEvaluator as CandidateEvaluator
from tableclear.reachability.evaluator import GraspCandidates as GraspCandidates
from tableclear.reachability.evaluator import Payload as Payload

# The grid, its budget and its regions live in grid.py; importable from here as before.
from tableclear.reachability.grid import GridSpec as GridSpec
from tableclear.reachability.grid import Region as Region
from tableclear.reachability.grid import grid_budget_problem as grid_budget_problem
from tableclear.reachability.grid import grid_problems as grid_problems
from tableclear.reachability.memo import PoseMemo
from tableclear.robot.model import RobotModel
from tableclear.scene.schema import Table

CACHE_VERSION = "reach-4"
"""Bumped whenever the meaning of cached arrays changes."""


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
            "robot": robot_digest(robot),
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
    memo: PoseMemo | None = None,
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
    memo
        Outcomes per (grasp, base pose) shared with other grids (:class:`PoseMemo`): the
        evaluator takes the poses it holds from it and adds the others.
    """
    pl: list[Payload | None] = (
        list(payloads) if payloads is not None else [None] * len(T_world_tcps)
    )
    per: list[Region | None] = list(regions) if regions is not None else [region] * len(pl)
    out: list[GraspCandidates | None] = [None] * len(pl)
    keys: list[str] = []
    if cache is not None and cache.enabled:  # no key to hash when nothing is looked up
        settings = {r: _setting_key(robot, grid, table, sweep, r) for r in dict.fromkeys(per)}
        keys = [
            _grasp_key(settings[r], T, p) for T, p, r in zip(T_world_tcps, pl, per, strict=True)
        ]
        for i, k in enumerate(keys):
            z = cache.load("grasp", k)
            out[i] = GraspCandidates.from_arrays(z) if z is not None else None
    elif cache is not None:
        cache.misses += len(pl)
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
            memo,
        )
        for i, c in zip(missing, fresh, strict=True):
            out[i] = c
            if keys:
                assert cache is not None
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
    memo: PoseMemo | None = None,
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
            memo,
        )
        for i, c in zip(mine, got, strict=True):
            out[i] = c
    return [c for c in out if c is not None]
