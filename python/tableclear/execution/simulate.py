"""Simulated execution of a plan, with eye-in-hand re-estimation and replanning.

The robot works through the plan against a *true* scene (the ground truth the world model
only estimated):

1. **Drive** to the step's base pose (:func:`~tableclear.execution.motion.planned_drive`).
2. **Look** with the wrist camera at the object to grasp: its estimate is the true pose plus
   noise much smaller than the external cameras' (``wrist_position_sigma``,
   ``wrist_yaw_sigma_deg``; a box's yaw is kept within 90° of the world model's, as its
   shape is symmetric; a cylinder's yaw is not observed). No true object within
   ``wrist_gate`` of the estimate: the anchor was a false one, and it is dropped.
3. **Re-cost** the object's actions at the refined pose (:func:`refine_actions`). When the
   planned action is no longer possible from this base, or the DP over the remaining objects
   from this base beats the rest of the current plan by more than ``replan_threshold``,
   **replan**: the remaining plan becomes the DP's.
4. **Pick** with Ruckig trajectories home → pre-grasp → grasp → close → lift → tray → open →
   home. With probability ``grasp_failure_prob`` the gripper closes on nothing: the arm
   lifts, opens, returns home, the object may have been nudged (``slip_sigma``), and the
   robot looks again (step 2) and retries, up to ``max_attempts``; then it gives up on the
   object and replans the rest.

Every motion runs with a random *speed factor* (time scaling, see
:mod:`~tableclear.execution.motion`) drawn per drive and per pick from
``1 + N(0, speed_sigma)`` clipped to ``±speed_clip·speed_sigma``. All randomness comes from
one seed, split into independent streams (speeds, wrist noise, failures, slips), so that
changing one parameter leaves the other draws unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from tableclear.costs.grasp import GraspTimer
from tableclear.costs.navigation import NavWorld
from tableclear.costs.problem import CostModel
from tableclear.execution.motion import ArmLeg, BaseDrive, arm_leg, planned_drive
from tableclear.execution.replan import (
    ObjectActions,
    RemainingProblem,
    actions_from_costs,
    refine_actions,
    remaining_problem,
    sequence_cost,
)
from tableclear.geometry import FloatArray, planar_matrix, quat_to_matrix, wrap_angle, yaw_of_matrix
from tableclear.pipeline import ScenePlan
from tableclear.planning import Plan, solve
from tableclear.robot.kinematics import ArmKinematics
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import Scene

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
        Time (s) of one wrist-camera look (not part of the planned cost).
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

    @property
    def max_relative_deviation(self) -> float:
        """Largest relative difference of an executed motion time from the modelled one."""
        m = self.speed_sigma * self.speed_clip
        return m / (1.0 - m)


@dataclass(frozen=True)
class DriveRecord:
    """One drive of the base: planned (modelled) against executed time.

    ``via`` lists the base poses passed on the way (a chain of the closed navigation
    matrix); ``factor`` is the speed factor.
    """

    start: float
    origin: int | None
    target: int
    via: list[int]
    planned: float
    executed: float
    factor: float
    path: list[tuple[float, float]]


@dataclass(frozen=True)
class AttemptRecord:
    """One grasp attempt: the modelled and executed durations, and whether it held.

    ``expected`` is the attempt's legs at the nominal speed (Ruckig) plus the gripper times;
    for a successful pick it is the cost model's pick time.
    """

    start: float
    base: int
    grasp: str
    expected: float
    executed: float
    factor: float
    success: bool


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


@dataclass
class StepRecord:
    """What happened to one object of the plan.

    ``planned_nav`` and ``planned_pick`` are the costs in the plan in force when the robot
    set off for it; ``expected_pick`` is the modelled pick time at the wrist camera's pose
    (what the arm executed); ``refine_shift`` is the distance (m) between the world model's
    estimate and the wrist camera's.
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


@dataclass(frozen=True)
class Sample:
    """The state at one time of the timeline, for drawing.

    ``tcp`` is the gripper's (x, y) in the world, ``carried`` the true id of the object in
    the gripper, ``on_table`` the true objects still on the table with their (x, y, yaw).
    """

    t: float
    base: tuple[float, float, float]
    tcp: tuple[float, float]
    carried: str | None
    on_table: dict[str, tuple[float, float, float]]
    label: str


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

    @property
    def grasped(self) -> list[str]:
        """World-model ids of the objects put on the tray, in order."""
        return [s.object_id for s in self.steps if s.outcome == "grasped"]

    @property
    def modelled_time(self) -> float:
        """What the executed motions take at the modelled speeds (drives + picks + looks), s."""
        return (
            sum(d.planned for d in self.drives)
            + sum(a.expected for a in self.attempts)
            + sum(s.look_time for s in self.steps)
        )

    def to_json(self) -> dict[str, Any]:
        """A JSON summary: steps, drives, attempts, replans and totals."""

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
        }


def match_truth(believed: Scene, truth: Scene, gate: float) -> dict[str, str]:
    """World-model object id → true object id, by least total xy distance within ``gate``.

    Classes are not required to agree: the wrist camera sees the true class.
    """
    if not believed.objects or not truth.objects:
        return {}
    pb = np.array([o.position[:2] for o in believed.objects])
    pt = np.array([o.position[:2] for o in truth.objects])
    d = np.hypot(*(pb[:, None, :] - pt[None, :, :]).transpose(2, 0, 1))
    rows, cols = linear_sum_assignment(np.where(d <= gate, d, 1e6))
    return {
        believed.objects[r].id: truth.objects[c].id
        for r, c in zip(rows, cols, strict=True)
        if d[r, c] <= gate
    }


class _Executor:
    def __init__(
        self,
        sp: ScenePlan,
        truth: Scene,
        params: ExecutionParams,
        library: ObjectLibrary | None,
    ) -> None:
        self.sp = sp
        self.costs: CostModel = sp.costs
        self.truth = truth
        self.p = params
        self.lib = library or default_library()
        self.robot = self.costs.robot
        self.world = NavWorld.of(sp.scene, self.robot)
        self.timer = GraspTimer.of(self.robot)
        self.kin = ArmKinematics.of(self.robot)
        ss = np.random.SeedSequence(params.seed)
        r_speed, r_wrist, r_fail, r_slip = (np.random.default_rng(s) for s in ss.spawn(4))
        self.r_speed, self.r_wrist, self.r_fail, self.r_slip = r_speed, r_wrist, r_fail, r_slip
        self.clock = 0.0
        self.at: int | None = None
        self.pose = np.asarray(sp.scene.robot.start, dtype=np.float64)
        self.q = self.timer.home.copy()
        # True object poses: (x, y, z, yaw) by true id, changed by slips and grasps.
        self.true_pose: dict[str, FloatArray] = {
            o.id: np.array([*o.position, yaw_of_matrix(quat_to_matrix(o.orientation))])
            for o in truth.objects
        }
        self.true_class = {o.id: o.class_name for o in truth.objects}
        self.truth_of = match_truth(sp.scene, truth, params.wrist_gate)
        self.carried: str | None = None
        self.drives: list[DriveRecord] = []
        self.attempts: list[AttemptRecord] = []
        self.replans: list[ReplanRecord] = []
        self.log: list[tuple[float, str]] = []
        self.timeline: list[Sample] = []
        self._next_sample = 0.0

    # -- helpers ---------------------------------------------------------------------------
    def _id(self, n: int) -> str:
        return self.costs.scene.objects[self.costs.object_rows[n]].id

    def _factor(self) -> float:
        p = self.p
        dev = float(self.r_speed.normal(0.0, p.speed_sigma)) if p.speed_sigma > 0 else 0.0
        m = p.speed_sigma * p.speed_clip
        return 1.0 + float(np.clip(dev, -m, m))

    def _say(self, msg: str) -> None:
        self.log.append((self.clock, msg))

    def _tcp_xy(self, pose: FloatArray, q: FloatArray) -> FloatArray:
        T_arm_flange = self.kin.fk(np.atleast_2d(q))
        T_world_base = planar_matrix(pose[..., 0], pose[..., 1], pose[..., 2]).reshape(-1, 4, 4)
        T_world_tcp = T_world_base @ self.robot.T_base_arm @ T_arm_flange @ self.robot.T_flange_tcp
        out: FloatArray = T_world_tcp[:, :2, 3]
        return out

    def _record(self, t0: float, t1: float, poses: Any, qs: Any, label: str) -> None:
        """Samples on the global grid of ``sample_dt`` within [t0, t1)."""
        dt = self.p.sample_dt
        ts = []
        while self._next_sample < t1 - 1e-12:
            ts.append(self._next_sample)
            self._next_sample += dt
        if not ts:
            return
        tt = np.array(ts) - t0
        base = poses(tt)
        q = qs(tt)
        tcp = self._tcp_xy(base, q)
        on_table = {
            k: (float(v[0]), float(v[1]), float(v[3]))
            for k, v in self.true_pose.items()
            if k != self.carried
        }
        for i, t in enumerate(ts):
            self.timeline.append(
                Sample(
                    float(t),
                    (float(base[i, 0]), float(base[i, 1]), float(base[i, 2])),
                    (float(tcp[i, 0]), float(tcp[i, 1])),
                    self.carried,
                    on_table,
                    label,
                )
            )

    def _snapshot(self, label: str) -> None:
        """One sample of the current state at the current time (start and end)."""
        pose, q = self.pose.copy(), self.q.copy()
        tcp = self._tcp_xy(pose[None, :], q)[0]
        on_table = {k: (float(v[0]), float(v[1]), float(v[3])) for k, v in self.true_pose.items()}
        self.timeline.append(
            Sample(
                self.clock,
                (float(pose[0]), float(pose[1]), float(pose[2])),
                (float(tcp[0]), float(tcp[1])),
                None,
                on_table,
                label,
            )
        )
        self._next_sample = max(self._next_sample, self.clock + self.p.sample_dt)

    def _hold(self, duration: float, label: str) -> None:
        pose, q = self.pose.copy(), self.q.copy()
        t0 = self.clock
        self.clock += duration
        self._record(
            t0,
            self.clock,
            lambda t: np.tile(pose, (len(t), 1)),
            lambda t: np.tile(q, (len(t), 1)),
            label,
        )

    def _arm(self, legs: list[ArmLeg | float], label: str) -> float:
        """Execute arm legs (Ruckig) and gripper waits (floats); returns the time taken."""
        start = self.clock
        pose = self.pose.copy()
        for leg in legs:
            if isinstance(leg, float):
                self._hold(leg, label)
                continue
            t0 = self.clock
            self.clock += leg.duration
            self._record(t0, self.clock, lambda t: np.tile(pose, (len(t), 1)), leg.positions, label)
            self.q = np.asarray(leg.q1)
        return self.clock - start

    def _drive(self, target: int) -> DriveRecord:
        c = self.costs
        drive: BaseDrive
        drive, via = planned_drive(
            self.world, c.bases, c.nav, c.start_nav, self.at, self.pose, target
        )
        planned = float(c.start_nav[target] if self.at is None else c.nav[self.at, target])
        f = self._factor()
        t0 = self.clock
        self.clock += drive.duration / f
        q = self.q.copy()
        self._record(
            t0,
            self.clock,
            lambda t: drive.poses(t, f),
            lambda t: np.tile(q, (len(t), 1)),
            "drive",
        )
        rec = DriveRecord(t0, self.at, target, via, planned, drive.duration / f, f, drive.path)
        if abs(drive.duration - planned) > TIME_TOL:
            self._say(
                f"note: the drive's modelled time {drive.duration:.3f} s differs from the "
                f"navigation matrix's {planned:.3f} s"
            )
        self.drives.append(rec)
        self.at = target
        self.pose = c.bases[target].copy()
        return rec

    def _look(self, n: int, step: StepRecord) -> tuple[str | None, FloatArray | None]:
        """Wrist-camera estimate of object n: (true class, T_world_object) or (None, None)."""
        p = self.p
        self._hold(p.look_time, "look")
        step.look_time += p.look_time
        tid = self.truth_of.get(self._id(n))
        believed = self.costs.scene.objects[self.costs.object_rows[n]]
        if tid is None or tid not in self.true_pose:
            return None, None
        x, y, z, yaw = self.true_pose[tid]
        est = np.array([x, y]) + self.r_wrist.normal(0.0, p.wrist_position_sigma, 2)
        if float(np.hypot(*(est - np.asarray(believed.position[:2])))) > p.wrist_gate:
            return None, None
        cls = self.true_class[tid]
        b_yaw = yaw_of_matrix(quat_to_matrix(believed.orientation))
        if self.lib[cls].shape == "box":
            e_yaw = yaw + float(self.r_wrist.normal(0.0, np.radians(p.wrist_yaw_sigma_deg)))
            # A box looks the same turned by 180°: report the turn nearest the world model's.
            if abs(float(wrap_angle(e_yaw - b_yaw))) > np.pi / 2:
                e_yaw += np.pi
            e_yaw = float(wrap_angle(e_yaw))
        else:
            e_yaw = b_yaw  # a cylinder's yaw is not observable
        T = planar_matrix(float(est[0]), float(est[1]), e_yaw)
        T[2, 3] = z
        step.true_id = tid
        step.class_name = cls
        step.refine_shift = float(np.hypot(*(est - np.asarray(believed.position[:2]))))
        return cls, T

    def _pick_legs(self, a: ObjectActions, s: int, f: float, success: bool) -> list[ArmLeg | float]:
        assert a.q_pre is not None and a.q_grasp is not None and a.q_lift is not None
        assert a.tray is not None
        rob, g = self.robot, self.robot.gripper
        home = self.timer.home
        pre, grasp, lift = a.q_pre[s], a.q_grasp[s], a.q_lift[s]
        legs: list[ArmLeg | float] = [
            arm_leg(rob, home, pre, f),
            arm_leg(rob, pre, grasp, f),
            float(g.close_time),
            arm_leg(rob, grasp, lift, f),
        ]
        if success:
            tray = self.timer.tray_q[a.tray[s]]
            legs += [arm_leg(rob, lift, tray, f), float(g.open_time), arm_leg(rob, tray, home, f)]
        else:
            legs += [float(g.open_time), arm_leg(rob, lift, home, f)]
        return legs

    def _replan(
        self,
        actions: dict[int, ObjectActions],
        reason: str,
        n: int,
        before: float,
        solved: tuple[RemainingProblem, Plan] | None = None,
    ) -> list[tuple[int, int]]:
        """Replan the remaining objects from the current base (``solved``: already done)."""
        if not actions:
            return []
        if solved is None:
            sub = remaining_problem(self.costs, actions, self.at)
            solved = (sub, solve(sub.problem, method="dp"))
        sub, plan = solved
        seq = sub.decode(plan)
        self.replans.append(
            ReplanRecord(
                self.clock,
                self._id(n),
                reason,
                self.at,
                before,
                plan.cost,
                plan.optimal,
                [self._id(m) for m in sub.objects],
                sub,
                seq,
                dict(actions),
            )
        )
        old = "inf" if not np.isfinite(before) else f"{before:.2f} s"
        self._say(
            f"replan ({reason}, {self._id(n)}): rest of the plan {old} -> {plan.cost:.2f} s, "
            f"new order {', '.join(self._id(m) for m, _ in seq)}"
        )
        return seq

    # -- the run ---------------------------------------------------------------------------
    def run(self) -> ExecutionResult:
        c, p = self.costs, self.p
        actions: dict[int, ObjectActions] = {
            n: actions_from_costs(c, n) for n in range(len(c.object_rows))
        }
        slot_of: dict[int, int] = {}
        for n in actions:
            sel = np.flatnonzero(c.action_object == n)
            slot_of.update({int(g): s for s, g in enumerate(sel)})
        queue = [(st.object, slot_of[st.action]) for st in self.sp.plan.sequence]
        steps: dict[int, StepRecord] = {}
        for n in range(len(c.object_rows)):
            o = c.scene.objects[c.object_rows[n]]
            steps[n] = StepRecord(o.id, self.truth_of.get(o.id), o.class_name)
        order: list[int] = []
        looked: dict[int, int] = {}
        tries: dict[int, int] = {}
        plan_pick: dict[int, float] = {}
        self._snapshot("start")
        guard = 0
        while queue:
            guard += 1
            if guard > 100 * (len(c.object_rows) + 1):
                raise RuntimeError("execution did not terminate (replanning loop)")
            n, s = queue[0]
            a = actions[n]
            k = int(a.base[s])
            st = steps[n]
            if k != self.at:
                plan_pick[n] = float(a.time[s])
                d = self._drive(k)
                st.executed_nav += d.executed
                st.planned_nav += d.planned
                via = f" via {len(d.via)} base poses" if d.via else ""
                self._say(
                    f"drive to base {k} for {st.object_id}{via}: planned {d.planned:.2f} s, "
                    f"took {d.executed:.2f} s"
                )
            elif n not in plan_pick:
                plan_pick[n] = float(a.time[s])
            if looked.get(n) != self.at:
                cls, T = self._look(n, st)
                looked[n] = k
                if cls is None or T is None:
                    self._say(f"wrist camera: no object at {st.object_id}'s estimate")
                    st.outcome = "not found"
                    order.append(n)
                    actions.pop(n)
                    queue = self._replan(actions, "not found", n, float("inf"))
                    continue
                new = refine_actions(c, n, cls, T, self.lib)
                self._say(
                    f"wrist camera on {st.object_id}: {st.refine_shift * 1000:.1f} mm off, "
                    f"{len(new)} actions (were {len(a)})"
                    + (f", {new.dropped} off the plan's base poses left out" if new.dropped else "")
                )
                if len(new) == 0:
                    st.outcome = "unreachable"
                    order.append(n)
                    actions.pop(n)
                    queue = self._replan(actions, "unreachable", n, float("inf"))
                    continue
                actions[n] = new
                here = new.at_base(k)
                rest = queue[1:]
                before = (
                    float(new.time[here]) + sequence_cost(c, actions, rest, k)
                    if here is not None
                    else float("inf")
                )
                if here is None:
                    queue = self._replan(actions, "invalid", n, before)
                    continue
                sub = remaining_problem(c, actions, self.at)
                best = solve(sub.problem, method="dp")
                if best.cost < before - p.replan_threshold:
                    queue = self._replan(actions, "cheaper", n, before, (sub, best))
                    continue
                queue[0] = (n, here)
                s, a = here, new
            # Pick.
            f = self._factor()
            ok = bool(self.r_fail.random() >= p.grasp_failure_prob)
            tid = st.true_id
            legs = self._pick_legs(a, s, f, ok)
            t_start = self.clock
            if ok:
                # The object rides in the gripper from the close onwards.
                spent = self._arm(legs[:3], "pick")
                self.carried = tid
                spent += self._arm(legs[3:], "pick")
                self.carried = None
                if tid is not None:
                    self.true_pose.pop(tid, None)
            else:
                spent = self._arm(legs, "pick")
            tries[n] = tries.get(n, 0) + 1
            # The legs' time at nominal speed; for a successful pick, the cost model's time.
            nominal = sum(x if isinstance(x, float) else x.duration * x.factor for x in legs)
            if ok and abs(nominal - float(a.time[s])) > 1e-3:
                self._say(
                    f"note: Ruckig's pick time {nominal:.3f} s differs from the cost model's "
                    f"{a.time[s]:.3f} s"
                )
            self.attempts.append(AttemptRecord(t_start, k, a.grasp[s], nominal, spent, f, ok))
            st.attempts = tries[n]
            if ok:
                st.outcome = "grasped"
                st.base, st.grasp = k, a.grasp[s]
                st.expected_pick = float(a.time[s])
                st.executed_pick = spent
                st.planned_pick = plan_pick.get(n, float(a.time[s]))
                st.end = self.clock
                order.append(n)
                actions.pop(n)
                queue.pop(0)
                self._say(
                    f"grasped {st.object_id} ({a.grasp[s]}): modelled {a.time[s]:.2f} s, "
                    f"took {spent:.2f} s"
                )
                continue
            st.failed_time += spent
            self._say(f"grasp of {st.object_id} failed (attempt {tries[n]})")
            if tid is not None and tid in self.true_pose and p.slip_sigma > 0:
                self.true_pose[tid][:2] += self.r_slip.normal(0.0, p.slip_sigma, 2)
            looked.pop(n, None)
            if tries[n] >= p.max_attempts:
                st.outcome = "failed"
                st.end = self.clock
                order.append(n)
                actions.pop(n)
                queue = self._replan(actions, "grasp failed", n, float("inf"))
        self._snapshot("done")
        for n in range(len(c.object_rows)):
            if n not in order:
                order.append(n)
        anchored = set(self.truth_of.values())
        missed = [o.id for o in self.truth.objects if o.id not in anchored]
        return ExecutionResult(
            steps=[steps[n] for n in order],
            drives=self.drives,
            attempts=self.attempts,
            replans=self.replans,
            log=self.log,
            timeline=self.timeline,
            planned_cost=self.sp.plan.cost,
            total_time=self.clock,
            missed=missed,
            params=p,
        )


def execute(
    sp: ScenePlan,
    truth: Scene,
    params: ExecutionParams | None = None,
    library: ObjectLibrary | None = None,
) -> ExecutionResult:
    """Simulate the execution of a plan in the true scene.

    Parameters
    ----------
    sp
        The plan, with the world model's scene and its cost model.
    truth
        The true scene (where the objects really are).
    params
        Execution parameters (speeds, wrist camera, failures, seed).
    library
        Object library; the shipped one by default.

    Returns
    -------
    ExecutionResult
        Every drive, look, attempt and replan, the per-object outcome and a timeline.
    """
    return _Executor(sp, truth, params or ExecutionParams(), library).run()
