"""Simulated execution of a plan, with eye-in-hand re-estimation and replanning.

The robot works through the plan against a *true* scene (the ground truth the world model
only estimated):

1. **Drive** to the step's base pose (:func:`~tableclear.execution.motion.planned_drive`).
2. **Look** with the wrist camera at the object to grasp: next-best views until the
   position is certain enough (:mod:`~tableclear.execution.views`), each view measuring the
   true position with noise much smaller than the external cameras' (``wrist_position_sigma``;
   the yaw once, ``wrist_yaw_sigma_deg``; a box's yaw is kept within 90° of the world
   model's, as its shape is symmetric; a cylinder's yaw is not observed). No measurement
   within ``wrist_gate`` of the estimate: the anchor was a false one, and it is dropped.
3. **Re-cost** the object's actions at the refined pose (:func:`refine_actions`). When the
   planned action is no longer possible from this base, or the DP over the remaining objects
   from this base beats the rest of the current plan by more than ``replan_threshold``,
   **replan**: the remaining plan becomes the DP's.
4. **Pick** with Ruckig trajectories home → pre-grasp → grasp → close → lift → tray → open →
   home. With probability ``grasp_failure_prob`` the gripper closes on nothing: the arm
   lifts, opens, returns home, the object may have been nudged (``slip_sigma``), and the
   robot looks again (step 2) and retries, up to ``max_attempts``; then it gives up on the
   object and replans the rest.
5. **Unload** (with a tray, :mod:`~tableclear.execution.tray`): after the grasps the plan
   in force says, drive to its drop-off, unload (``unload_time``) and drive on; after the
   last object, deliver what is on the tray. A replan plans from the tray's load. Should
   the next object not fit (exact replans leave this unused), unload first at the nearest.

Every motion runs with a random *speed factor* (time scaling, see
:mod:`~tableclear.execution.motion`) drawn per drive and per pick from
``1 + N(0, speed_sigma)`` clipped to ``±speed_clip·speed_sigma``. All randomness comes from
one seed, split into independent streams (speeds, wrist noise, failures, slips), so that
changing one parameter leaves the other draws unchanged.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tableclear.costs.grasp import GraspTimer
from tableclear.costs.navigation import NavWorld
from tableclear.costs.problem import CostModel
from tableclear.execution.contacts import MODES, ContactChecker, pick_legs
from tableclear.execution.motion import ArmLeg, BaseDrive, arm_leg
from tableclear.execution.records import (
    TIME_TOL,
    AttemptRecord,
    Contact,
    DriveRecord,
    DropoffRecord,
    ExecutionParams,
    ExecutionResult,
    ReplanRecord,
    StepRecord,
)
from tableclear.execution.remaining import RemainingProblem, remaining_problem
from tableclear.execution.replan import (
    ObjectActions,
    actions_from_costs,
    checker_of,
    geometry_aware,
    refine_actions,
    refined_world,
)
from tableclear.execution.timeline import Motion, Timeline
from tableclear.execution.tray import NavGraph, Tray
from tableclear.execution.views import explore_scene
from tableclear.geometry import FloatArray, planar_matrix, quat_to_matrix, wrap_angle, yaw_of_matrix
from tableclear.pipeline import ScenePlan
from tableclear.planning import Plan, solve
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import Scene


def match_truth(believed: Scene, truth: Scene, gate: float) -> dict[str, str]:
    """World-model object id → true object id, by least total xy distance within ``gate``.

    Classes are not required to agree: the wrist camera sees the true class.
    """
    if not believed.objects or not truth.objects:
        return {}
    pb = np.array([o.position[:2] for o in believed.objects])
    pt = np.array([o.position[:2] for o in truth.objects])
    d = np.hypot(*(pb[:, None, :] - pt[None, :, :]).transpose(2, 0, 1))
    # Imported here: scipy.optimize takes about 1 s to import, which every CLI
    # command would otherwise pay at start-up.
    from scipy.optimize import linear_sum_assignment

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
        self.graph = NavGraph.of(self.costs)
        self.tray = Tray.of(self.costs)
        self.at_drop: int | None = None  # the drop-off the robot stands at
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
        self.true_rot = {o.id: o.T_world_object[:3, :3] for o in truth.objects}
        self.contact_checker = ContactChecker(self.robot, truth.tables, self.lib)
        self.checker = checker_of(self.costs) if geometry_aware(self.costs) else None
        # What the world model believes: problem objects off the table, refined poses.
        self.gone: set[int] = set()
        self.believed = sp.scene
        c = self.costs
        self._problem_of = {c.scene.objects[r].id: n for n, r in enumerate(c.object_rows)}
        self.steps: dict[int, StepRecord] = {}
        self.order: list[int] = []
        self.truth_of = match_truth(sp.scene, truth, params.wrist_gate)
        self.carried: str | None = None
        self.drives: list[DriveRecord] = []
        self.attempts: list[AttemptRecord] = []
        self.replans: list[ReplanRecord] = []
        self.visits: list[DropoffRecord] = []
        self.log: list[tuple[float, str]] = []
        self.timeline = Timeline(self.robot, params.sample_dt)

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

    def _record(self, t0: float, t1: float, poses: Motion, qs: Motion, label: str) -> None:
        tray = (self.tray.load, self.tray.delivered)
        self.timeline.record(t0, t1, poses, qs, label, self.carried, self.true_pose, tray)

    def _snapshot(self, label: str) -> None:
        tray = (self.tray.load, self.tray.delivered)
        self.timeline.snapshot(self.clock, self.pose, self.q, label, self.true_pose, tray)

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

    def _go(self, target: int, label: str) -> tuple[BaseDrive, list[int], float, float]:
        """Drive to node ``target`` of :attr:`graph`: (drive, nodes passed, planned, factor)."""
        origin = self.graph.node(self.at, self.at_drop)
        drive, via = self.graph.drive(self.world, origin, self.pose, target)
        planned = self.graph.time(origin, target)
        f = self._factor()
        t0 = self.clock
        self.clock += drive.duration / f
        q = self.q.copy()
        self._record(
            t0,
            self.clock,
            lambda t: drive.poses(t, f),
            lambda t: np.tile(q, (len(t), 1)),
            label,
        )
        if abs(drive.duration - planned) > TIME_TOL:
            self._say(
                f"note: the drive's modelled time {drive.duration:.3f} s differs from the "
                f"navigation matrix's {planned:.3f} s"
            )
        self.pose = self.graph.poses[target].copy()
        return drive, via, planned, f

    def _drive(self, target: int) -> DriveRecord:
        t0, origin, drop = self.clock, self.at, self.at_drop
        drive, via, planned, f = self._go(target, "drive")
        frm = None if drop is None else self.costs.dropoffs[drop].id
        rec = DriveRecord(t0, origin, target, via, planned, drive.duration / f, f, drive.path, frm)
        self.drives.append(rec)
        self.at, self.at_drop = target, None
        return rec

    def _trip(self, d: int, why: str) -> None:
        """Drive to drop-off ``d``, unload, and stand there."""
        t0, origin = self.clock, self.at
        drive, via, planned, f = self._go(self.graph.num_bases + d, "to drop-off")
        self.at, self.at_drop = None, d
        dc = self.costs.dropoffs[d]
        self._hold(float(dc.unload_time), "unload")
        slots, objs = self.tray.unload()
        v = DropoffRecord(t0, d, dc.id, origin, planned, drive.duration / f, f,
                          float(dc.unload_time), slots, tuple(objs), why, via, drive.path)  # fmt: skip
        self.visits.append(v)
        self._say(v.describe())

    def _look(self, n: int, step: StepRecord) -> tuple[str | None, FloatArray | None]:
        """Wrist-camera estimate of object n by next-best views (:mod:`.views`): (true class,
        T_world_object) or (None, None)."""
        p = self.p
        tid = self.truth_of.get(self._id(n))
        believed = self.costs.scene.objects[self.costs.object_rows[n]]
        gone = {self._id(m) for m in self.gone}
        true = {k: (self.true_class[k], self._true_T(k)) for k in self.true_pose}
        b_xy = np.asarray(believed.position[:2])
        ex = explore_scene(self.believed, self._id(n), gone, true, tid, self.pose, p, self.r_wrist, self.lib, b_xy)  # fmt: skip
        for v in ex.views:
            self._hold(p.look_time, "look")
            self._say(v.describe(step.object_id))
        step.add_look(ex, p.look_time)
        if ex.estimate is None or tid is None:
            return None, None
        z, yaw = (float(v) for v in self.true_pose[tid][2:])
        est = ex.estimate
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

    def _true_T(self, tid: str) -> FloatArray:
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.true_rot[tid], self.true_pose[tid][:3]
        return T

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

    def _leave(self, actions: dict[int, ObjectActions], n: int, outcome: str, why: str) -> None:
        """Object ``n`` stays on the table for good: ``outcome`` with reason ``why``."""
        st = self.steps[n]
        st.outcome, st.reason, st.end = outcome, why, self.clock
        self.order.append(n)
        actions.pop(n, None)
        self._say(f"{st.object_id} stays on the table ({outcome}): {why}")

    def _names(self, objs: Any) -> str:
        return ", ".join(self._id(int(m)) for m in objs)

    def _leave_unplanned(
        self, actions: dict[int, ObjectActions], sub: RemainingProblem, plan: Plan
    ) -> None:
        """The objects a (re)plan cannot clear: blocked by objects that stay, or in a cycle."""
        for n, need in sub.blocked.items():
            why = f"every action needs one of {self._names(need)} off the table first"
            self._leave(actions, n, "blocked", why)
        for left in plan.left:
            n = sub.objects[int(str(left["object"]))]
            self._leave(actions, n, "left", str(left["reason"]))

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
            sub = remaining_problem(self.costs, actions, self.at, self.gone, self.tray.load, self.at_drop)  # fmt: skip
            solved = (sub, solve(sub.problem, method="dp"))
        sub, plan = solved
        seq = sub.decode(plan)
        self.tray.follow(seq, sub.visits(plan))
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
                plan,
            )
        )
        old = "inf" if not np.isfinite(before) else f"{before:.2f} s"
        self._say(
            f"replan ({reason}, {self._id(n)}): rest of the plan {old} -> {plan.cost:.2f} s, "
            f"new order {', '.join(self._id(m) for m, _ in seq)}"
        )
        self._leave_unplanned(actions, sub, plan)
        return seq

    def _refine(self, n: int, cls: str, T: FloatArray) -> ObjectActions:
        """Object ``n``'s actions at its refined pose; the world model takes the pose."""
        world = self.believed.model_copy(
            update={
                "objects": [
                    o for o in self.believed.objects if self._problem_of.get(o.id) not in self.gone
                ]
            }
        )
        new = refine_actions(self.costs, n, cls, T, self.lib, world, self.checker)
        obj = self.costs.scene.objects[self.costs.object_rows[n]]
        self.believed = refined_world(self.believed, obj, cls, T)
        return new

    def _contacts(
        self, n: int, a: ObjectActions, s: int, legs: list[ArmLeg | float], ok: bool, t0: float
    ) -> list[Contact]:
        """Contacts of an attempt's legs with the true objects on the table (but its own)."""
        st = self.steps[n]
        objects = []
        for tid in self.true_pose:
            if tid != st.true_id:
                objects.append((tid, self.true_class[tid], self._true_T(tid)))
        g = next(g for g in self.lib[a.class_name].grasps if g.name == a.grasp[s])
        executed = pick_legs(legs, ok, t0)
        found = self.contact_checker.check(
            self.pose, executed, objects, (a.class_name, g.T_object_tcp)
        )
        out = []
        for i, touched in found:
            leg = executed[i]
            out.append(
                Contact(
                    leg.start, st.object_id, st.attempts + 1, leg.name, MODES[leg.mode], touched
                )
            )
        return out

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
        self.tray.follow(queue, [(v.after, v.dropoff) for v in self.sp.plan.dropoffs])
        steps = self.steps
        for n in range(len(c.object_rows)):
            o = c.scene.objects[c.object_rows[n]]
            steps[n] = StepRecord(o.id, self.truth_of.get(o.id), o.class_name)
        for left in self.sp.plan.left:
            self._leave(actions, int(str(left["object"])), "left", str(left["reason"]))
        order = self.order
        looked: dict[int, int] = {}
        tries: dict[int, int] = {}
        plan_pick: dict[int, float] = {}
        self._snapshot("start")
        guard = 0
        while queue:
            guard += 1
            if guard > 100 * (len(c.object_rows) + 1):
                raise RuntimeError("execution did not terminate (replanning loop)")
            if self.tray.first is not None:
                self._trip(self.tray.first, "planned")
                continue
            n, s = queue[0]
            a = actions[n]
            k = int(a.base[s])
            st = steps[n]
            if any(m not in self.gone for m in a.blockers[s]):
                # Never take an action before its blockers are off the table.
                queue = self._replan(actions, "blocked", n, float("inf"))
                continue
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
                    st.outcome, st.end = "not found", self.clock
                    order.append(n)
                    actions.pop(n)
                    self.gone.add(n)
                    queue = self._replan(actions, "not found", n, float("inf"))
                    continue
                new = self._refine(n, cls, T)
                self._say(
                    f"wrist camera on {st.object_id}: {st.refine_shift * 1000:.1f} mm off, "
                    f"{len(new)} actions (were {len(a)})"
                    + (f", {new.dropped} off the plan's base poses left out" if new.dropped else "")
                )
                if len(new) == 0 or not self.tray.holds(new.load):
                    why = "no action at the refined pose" if len(new) else "too big for the tray"
                    self._leave(actions, n, "unreachable", why)
                    queue = self._replan(actions, "unreachable", n, float("inf"))
                    continue
                actions[n] = new
                here = new.at_base(k, self.gone)
                rest = queue[1:]
                before = (
                    self.tray.rest_cost(c, actions, (n, here), rest, self.gone)
                    if here is not None
                    else float("inf")
                )
                if not np.isfinite(before):
                    queue = self._replan(actions, "invalid", n, before)
                    continue
                sub = remaining_problem(c, actions, self.at, self.gone, self.tray.load)
                best = solve(sub.problem, method="dp")
                if best.cost < before - p.replan_threshold:
                    queue = self._replan(actions, "cheaper", n, before, (sub, best))
                    continue
                assert here is not None
                queue[0] = (n, here)
                s, a = here, new
            if not self.tray.fits(a.load):  # a safety net: exact replans plan the trips
                self._say(f"{st.object_id} does not fit on the tray: unloading first")
                self._trip(self.tray.nearest(self.graph, self.at, k), "tray full")
                continue
            # Pick.
            f = self._factor()
            ok = bool(self.r_fail.random() >= p.grasp_failure_prob)
            tid = st.true_id
            legs = self._pick_legs(a, s, f, ok)
            t_start = self.clock
            contacts = self._contacts(n, a, s, legs, ok, t_start)
            if ok:
                # The object rides in the gripper from the close onwards.
                spent = self._arm(legs[:3], "pick")
                self.carried = tid
                spent += self._arm(legs[3:], "pick")
                self.carried = None
                if tid is not None:
                    self.true_pose.pop(tid, None)
                self.tray.put(n, a.load, st.object_id)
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
            blockers = tuple(self._id(m) for m in a.blockers[s])
            self.attempts.append(
                AttemptRecord(
                    t_start, k, a.grasp[s], nominal, spent, f, ok, st.object_id, blockers,
                    tuple(contacts),
                )
            )  # fmt: skip
            st.contacts += contacts
            for ct in contacts:
                self._say(f"{ct.describe()}, at {ct.time:.2f} s")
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
                self.gone.add(n)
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
        if self.tray.load and c.dropoffs:
            node = self.graph.node(self.at, self.at_drop)
            drop = self.tray.first
            self._trip(self.tray.nearest(self.graph, node, None) if drop is None else drop, "final")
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
            timeline=self.timeline.samples,
            planned_cost=self.sp.plan.cost,
            total_time=self.clock,
            missed=missed,
            params=p,
            dropoffs=self.visits,
            capacity=c.capacity,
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
        Object library; default: the plan's (``sp.costs.library``), else the shipped one.

    Returns
    -------
    ExecutionResult
        Every drive, look, attempt and replan, the per-object outcome and a timeline.
    """
    return _Executor(sp, truth, params or ExecutionParams(), library or sp.costs.library).run()
