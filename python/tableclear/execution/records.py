"""The records of a simulated execution: its parameters, what happened, and its JSON form.

:class:`ExecutionParams` sets up a run of :func:`tableclear.execution.execute`; the run
returns an :class:`ExecutionResult` of :class:`StepRecord` (per object), :class:`DriveRecord`,
:class:`AttemptRecord` (per grasp attempt, with the contacts its legs made with the true
objects, :class:`~tableclear.execution.contacts.Contact`), :class:`ReplanRecord`,
:class:`DropoffRecord` (per trip to a drop-off) and a :class:`Sample` timeline.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from tableclear.execution.remaining import RemainingProblem
from tableclear.execution.replan import ObjectActions
from tableclear.execution.views import Exploration, ViewRecord
from tableclear.planning import Plan

TIME_TOL = 1e-6
"""Slack (s) when comparing modelled and executed times that should be equal."""


@dataclass(frozen=True)
class ExecutionParams:
    """Parameters of the simulated execution (all randomness from ``seed``).

    Parameters
    ----------
    seed
        Seed of every random draw.
    speed_sigma, speed_clip
        Speed factor of each drive and pick: ``1 + N(0, speed_sigma)`` clipped to
        ``±speed_clip · speed_sigma``; 0 executes at exactly the modelled speeds.
    wrist_position_sigma, wrist_yaw_sigma_deg
        Wrist-camera pose error per axis (m) and yaw error (deg). The external cameras'
        anchors are off by ~5-10 mm (``docs/worldmodel.md``); a close-up view is better.
    wrist_gate
        Largest distance (m) from the world model's estimate at which the wrist camera finds
        the object.
    look_time
        Time (s) of one wrist-camera view (not part of the planned cost).
    wrist_depth_factor
        A view's position error along its optical axis (projected on the floor) over the one
        across it (``wrist_position_sigma``); see :mod:`~tableclear.execution.views`.
    view_prior_sigma
        Prior position standard deviation (m) of an object whose scene entry has no
        ``position_sigma``.
    view_sigma_threshold
        A look takes views until the largest position standard deviation is at most this (m).
    max_views
        Most views of one look.
    min_visible_fraction
        A view seeing less of the object's camera-facing surface measures nothing.
    view_standoff, view_elevation_deg
        Distance (m) of the wrist camera from the object's centre and its elevation above the
        table plane (deg).
    grasp_failure_prob
        Probability that a grasp attempt fails.
    max_attempts
        Attempts per object before it is given up (left on the table).
    slip_sigma
        Displacement (m, per axis) of an object by a failed grasp.
    replan_threshold
        Replan when the DP from the current base beats the rest of the plan by more than
        this (s); a changed action that is still possible is otherwise kept.
    sample_dt
        Time step (s) of the recorded timeline (for the animation).
    """

    seed: int = 0
    speed_sigma: float = 0.03
    speed_clip: float = 3.0
    wrist_position_sigma: float = 0.002
    wrist_yaw_sigma_deg: float = 1.0
    wrist_gate: float = 0.10
    look_time: float = 0.5
    wrist_depth_factor: float = 2.0
    view_prior_sigma: float = 0.005
    view_sigma_threshold: float = 0.002
    max_views: int = 4
    min_visible_fraction: float = 0.3
    view_standoff: float = 0.30
    view_elevation_deg: float = 55.0
    grasp_failure_prob: float = 0.1
    max_attempts: int = 3
    slip_sigma: float = 0.005
    replan_threshold: float = 0.1
    sample_dt: float = 0.1

    def __post_init__(self) -> None:
        if not 0 <= self.grasp_failure_prob <= 1:
            raise ValueError(f"grasp_failure_prob must be in [0, 1], got {self.grasp_failure_prob}")
        if self.max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {self.max_attempts}")
        if not 0 <= self.speed_sigma * self.speed_clip < 1:
            raise ValueError("speed_sigma * speed_clip must be in [0, 1)")
        if self.sample_dt <= 0:
            raise ValueError(f"sample_dt must be > 0, got {self.sample_dt}")
        if self.max_views < 1:
            raise ValueError(f"max_views must be >= 1, got {self.max_views}")
        if not 0 < self.min_visible_fraction <= 1:
            raise ValueError(
                f"min_visible_fraction must be in (0, 1], got {self.min_visible_fraction}"
            )
        if self.wrist_depth_factor <= 0 or self.view_standoff <= 0:
            raise ValueError("wrist_depth_factor and view_standoff must be > 0")

    @property
    def max_relative_deviation(self) -> float:
        """Largest relative difference of an executed motion time from the modelled one."""
        m = self.speed_sigma * self.speed_clip
        return m / (1.0 - m)


@dataclass(frozen=True)
class Contact:
    """A contact of the executed robot with the true scene during one arm leg.

    Attributes
    ----------
    time
        Start of the leg, s.
    object_id
        World-model id of the object being picked.
    attempt
        Attempt number of that object (1 for the first).
    leg
        The leg, e.g. ``"pre-grasp → grasp"``.
    mode
        ``"open"``, ``"closed"`` or ``"carrying"``: the gripper's state on the leg.
    touched
        True id of the object touched, or ``"table"``, ``"mobile base"``, ``"self-collision"``.
    """

    time: float
    object_id: str
    attempt: int
    leg: str
    mode: str
    touched: str

    def to_json(self) -> dict[str, Any]:
        """The contact as a JSON object."""
        return {
            "time": self.time,
            "object_id": self.object_id,
            "attempt": self.attempt,
            "leg": self.leg,
            "mode": self.mode,
            "touched": self.touched,
        }

    def describe(self) -> str:
        """One line for the log."""
        return f"contact with {self.touched} on {self.leg} ({self.mode}) picking {self.object_id}"


@dataclass(frozen=True)
class DriveRecord:
    """One drive of the base: planned (modelled) against executed time.

    ``via`` lists the base poses passed on the way (a chain of the closed navigation
    matrix; K + d for drop-off d); ``factor`` is the speed factor. ``origin`` is None from
    the start pose and from a drop-off (``from_dropoff``, its id; the planned time is its
    ``from_nav``).
    """

    start: float
    origin: int | None
    target: int
    via: list[int]
    planned: float
    executed: float
    factor: float
    path: list[tuple[float, float]]
    from_dropoff: str | None = None


@dataclass(frozen=True)
class DropoffRecord:
    """One trip to a drop-off: the drive there (planned against executed) and the unloading.

    Attributes
    ----------
    start
        Time the drive there began, s.
    dropoff, dropoff_id
        Index into ``CostModel.dropoffs``, and the scene's id.
    origin
        Base index the robot drove from (None: the start pose or another drop-off).
    planned, executed, factor
        The drive's planned time (the drop-off's ``to_nav`` entry), executed time and speed
        factor.
    unload
        Time spent unloading (the drop-off's ``unload_time``, not scaled), s.
    slots, objects
        Tray slots unloaded, and the world-model ids of the objects.
    why
        ``planned`` (a visit of the plan in force), ``tray full`` (the next object did not
        fit: a safety net that exact replans leave unused) or ``final`` (after the last
        object).
    via, path
        Nodes passed on the way (as :attr:`DriveRecord.via`) and the base's polyline.
    """

    start: float
    dropoff: int
    dropoff_id: str
    origin: int | None
    planned: float
    executed: float
    factor: float
    unload: float
    slots: int
    objects: tuple[str, ...]
    why: str
    via: list[int] = field(default_factory=list)
    path: list[tuple[float, float]] = field(default_factory=list)

    @property
    def end(self) -> float:
        """Time the tray was empty, s."""
        return self.start + self.executed + self.unload

    def describe(self) -> str:
        """One line for the log."""
        via = f" via {len(self.via)} poses" if self.via else ""
        return (
            f"drop-off {self.dropoff_id} ({self.why}){via}: drive planned {self.planned:.2f} s, "
            f"took {self.executed:.2f} s; unloaded {self.slots} slots "
            f"({', '.join(self.objects)}) in {self.unload:.2f} s"
        )

    def to_json(self) -> dict[str, Any]:
        """The trip as a JSON object."""
        return {
            "start": self.start,
            "dropoff": self.dropoff,
            "dropoff_id": self.dropoff_id,
            "origin": self.origin,
            "planned": self.planned,
            "executed": self.executed,
            "factor": self.factor,
            "unload": self.unload,
            "slots": self.slots,
            "objects": list(self.objects),
            "why": self.why,
            "via": self.via,
        }


@dataclass(frozen=True)
class AttemptRecord:
    """One grasp attempt: the modelled and executed durations, and whether it held.

    ``expected`` is the attempt's legs at the nominal speed (Ruckig) plus the gripper times;
    for a successful pick it is the cost model's pick time. ``blockers`` are the world-model
    ids of the objects the action needed gone first; ``contacts`` what its executed legs
    touched in the true scene.
    """

    start: float
    base: int
    grasp: str
    expected: float
    executed: float
    factor: float
    success: bool
    object_id: str = ""
    blockers: tuple[str, ...] = ()
    contacts: tuple[Contact, ...] = ()


@dataclass(frozen=True)
class ReplanRecord:
    """One replan: why, the cost of the rest of the old plan and of the new one.

    Attributes
    ----------
    reason
        ``invalid`` (the planned action is impossible at the refined pose), ``cheaper``,
        ``not found`` (false anchor), ``unreachable`` (refined pose out of reach) or
        ``grasp failed``.
    before, after
        Cost of the rest of the old plan (inf when invalid) and of the new plan, s.
    sub
        The remaining problem the DP solved.
    sequence
        The new plan, as (problem object index, action slot) pairs.
    plan
        The DP's plan of ``sub.problem`` (check it with
        :func:`tableclear.planning.validate_plan`).
    actions
        The actions of every remaining object the replan used.
    """

    time: float
    object_id: str
    reason: str
    at_base: int | None
    before: float
    after: float
    optimal: bool
    remaining: list[str]
    sub: RemainingProblem
    sequence: list[tuple[int, int]]
    actions: dict[int, ObjectActions]
    plan: Plan


@dataclass
class StepRecord:
    """What happened to one object of the plan.

    ``planned_nav`` and ``planned_pick`` are the costs in the plan in force when the robot
    set off for it; ``expected_pick`` is the modelled pick time at the wrist camera's pose
    (what the arm executed); ``refine_shift`` is the distance (m) between the world model's
    estimate and the wrist camera's. ``outcome`` is ``grasped``, ``failed``, ``not found``,
    ``unreachable``, ``blocked`` (every action needs an object that stays on the table) or
    ``left`` (a cycle of blockers), with ``reason`` for the last two; ``contacts`` are every
    contact of its attempts with the true scene.
    """

    object_id: str
    true_id: str | None
    class_name: str
    outcome: str = "pending"
    base: int | None = None
    grasp: str = ""
    planned_nav: float = 0.0
    planned_pick: float = 0.0
    expected_pick: float = 0.0
    executed_nav: float = 0.0
    executed_pick: float = 0.0
    failed_time: float = 0.0
    look_time: float = 0.0
    attempts: int = 0
    refine_shift: float = float("nan")
    end: float = 0.0
    reason: str = ""
    contacts: list[Contact] = field(default_factory=list)
    views: int = 0
    view_sigma: float = float("nan")
    view_log: list[ViewRecord] = field(default_factory=list)

    def add_look(self, ex: Exploration, look_time: float) -> None:
        """Record a look sequence, ``look_time`` per view (its views numbered as the next look)."""
        look = 1 + (self.view_log[-1].look if self.view_log else 0)
        self.views += len(ex.views)
        self.look_time += look_time * len(ex.views)
        self.view_sigma = ex.sigma
        self.view_log += [replace(v, look=look) for v in ex.views]


@dataclass(frozen=True)
class Sample:
    """The state at one time of the timeline, for drawing.

    ``tcp`` is the gripper's (x, y) in the world, ``carried`` the true id of the object in
    the gripper, ``on_table`` the true objects still on the table with their (x, y, yaw),
    ``tray`` the slots taken on the tray and ``delivered`` the objects unloaded at
    drop-offs so far.
    """

    t: float
    base: tuple[float, float, float]
    tcp: tuple[float, float]
    carried: str | None
    on_table: dict[str, tuple[float, float, float]]
    label: str
    tray: int = 0
    delivered: int = 0


@dataclass
class ExecutionResult:
    """Everything the execution did, in order.

    Attributes
    ----------
    steps
        One record per object of the world model, in the order they were dealt with.
    drives, attempts, replans
        Every drive, grasp attempt and replan.
    log
        Human-readable events with their times.
    timeline
        Sampled states for the animation.
    planned_cost
        Cost of the original plan, s.
    total_time
        Executed time from start to the last object, s.
    missed
        True objects the world model had no anchor for (never planned).
    dropoffs
        Every trip to a drop-off (none without a tray).
    capacity
        The tray's slots (None: unlimited).
    """

    steps: list[StepRecord]
    drives: list[DriveRecord]
    attempts: list[AttemptRecord]
    replans: list[ReplanRecord]
    log: list[tuple[float, str]]
    timeline: list[Sample]
    planned_cost: float
    total_time: float
    missed: list[str]
    params: ExecutionParams
    dropoffs: list[DropoffRecord] = field(default_factory=list)
    capacity: int | None = None

    @property
    def grasped(self) -> list[str]:
        """World-model ids of the objects put on the tray, in order."""
        return [s.object_id for s in self.steps if s.outcome == "grasped"]

    @property
    def contacts(self) -> list[Contact]:
        """Every contact of the executed arm with the true scene, in time order."""
        return [c for a in self.attempts for c in a.contacts]

    @property
    def modelled_time(self) -> float:
        """What the executed motions take at the modelled speeds (drives + picks + looks +
        drop-off trips: drive and unloading), s."""
        return (
            sum(d.planned for d in self.drives)
            + sum(a.expected for a in self.attempts)
            + sum(s.look_time for s in self.steps)
            + sum(v.planned + v.unload for v in self.dropoffs)
        )

    @property
    def max_load(self) -> int:
        """Most slots on the tray at once: the load only grows between trips, so it is the
        largest unloading (0 without trips)."""
        return max((v.slots for v in self.dropoffs), default=0)

    def to_json(self) -> dict[str, Any]:
        """A JSON summary: steps, drives, attempts, replans, drop-off trips and totals (the
        tray fields only with a tray)."""

        def num(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        return {
            "params": {k: getattr(self.params, k) for k in self.params.__dataclass_fields__},
            "planned_cost": self.planned_cost,
            "total_time": self.total_time,
            "modelled_time": self.modelled_time,
            "max_relative_deviation": self.params.max_relative_deviation,
            "grasped": self.grasped,
            "left_on_table": [s.object_id for s in self.steps if s.outcome != "grasped"],
            "missed_by_world_model": self.missed,
            "num_contacts": len(self.contacts),
            "contacts": [c.to_json() for c in self.contacts],
            "views": {s.object_id: s.views for s in self.steps},
            "steps": [
                {
                    "object_id": s.object_id,
                    "true_id": s.true_id,
                    "class": s.class_name,
                    "outcome": s.outcome,
                    "base": s.base,
                    "grasp": s.grasp,
                    "planned_nav": s.planned_nav,
                    "planned_pick": s.planned_pick,
                    "expected_pick": s.expected_pick,
                    "executed_nav": s.executed_nav,
                    "executed_pick": s.executed_pick,
                    "failed_time": s.failed_time,
                    "look_time": s.look_time,
                    "attempts": s.attempts,
                    "refine_shift": num(s.refine_shift),
                    "end": s.end,
                    "reason": s.reason,
                    "contacts": [c.to_json() for c in s.contacts],
                    "views": s.views,
                    "view_sigma": num(s.view_sigma),
                    "view_log": [v.to_json() for v in s.view_log],
                }
                for s in self.steps
            ],
            "drives": [
                {
                    "start": d.start,
                    "origin": d.origin,
                    "target": d.target,
                    "via": d.via,
                    "planned": d.planned,
                    "executed": d.executed,
                    "factor": d.factor,
                    **({"from_dropoff": d.from_dropoff} if d.from_dropoff is not None else {}),
                }
                for d in self.drives
            ],
            "attempts": [
                {
                    "start": a.start,
                    "base": a.base,
                    "grasp": a.grasp,
                    "expected": a.expected,
                    "executed": a.executed,
                    "factor": a.factor,
                    "success": a.success,
                    "object_id": a.object_id,
                    "blockers": list(a.blockers),
                    "contacts": [c.to_json() for c in a.contacts],
                }
                for a in self.attempts
            ],
            "replans": [
                {
                    "time": r.time,
                    "object_id": r.object_id,
                    "reason": r.reason,
                    "at_base": r.at_base,
                    "before": num(r.before),
                    "after": r.after,
                    "optimal": r.optimal,
                    "remaining": r.remaining,
                }
                for r in self.replans
            ],
            "log": [[t, msg] for t, msg in self.log],
            **(
                {"capacity": self.capacity, "dropoffs": [v.to_json() for v in self.dropoffs]}
                if self.capacity is not None or self.dropoffs
                else {}
            ),
        }
