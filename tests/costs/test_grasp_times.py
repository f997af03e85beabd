"""Pick times: the closed-form S-curve equals Ruckig; plausibility and monotonicity."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tableclear.costs.grasp import (
    GraspTimer,
    nearest_equivalent,
    ruckig_leg_time,
    ruckig_trajectory,
    scurve_time,
)
from tableclear.costs.problem import compute_costs
from tableclear.robot import default_robot
from tableclear.robot.model import RobotModel
from tableclear.scene import random_scene

# Each test computes reachability afresh rather than reading an earlier test's cache.
pytestmark = pytest.mark.usefixtures("private_cache")


joint = st.floats(-6.0, 6.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(q0=st.lists(joint, min_size=6, max_size=6), q1=st.lists(joint, min_size=6, max_size=6))
def test_closed_form_leg_time_equals_ruckig(q0: list[float], q1: list[float]) -> None:
    rob = default_robot()
    t = float(GraspTimer.of(rob).leg(np.array(q0), np.array(q1)))
    # Ruckig reports zero time for moves below its precision (~1e-12 rad), where the exact
    # pure-jerk profile still takes a few µs; 0.1 ms covers that and nothing else.
    assert t == pytest.approx(ruckig_leg_time(rob, np.array(q0), np.array(q1)), rel=1e-7, abs=1e-4)


def test_executed_legs_follow_the_straight_joint_line_the_checks_sweep() -> None:
    # The collision checks sweep the straight line q0 -> q1; Ruckig's own samples of the
    # executed trajectory must stay on it (phase synchronisation), at the modelled duration.
    robot = default_robot()
    rng = np.random.default_rng(3)
    for _ in range(50):
        q0, q1 = rng.uniform(-3.0, 3.0, 6), rng.uniform(-3.0, 3.0, 6)
        traj = ruckig_trajectory(robot, q0, q1)
        d = q1 - q0
        for t in np.linspace(0.0, traj.duration, 40):
            p = np.array(traj.at_time(t)[0])
            s = float(np.dot(p - q0, d) / np.dot(d, d))
            assert -1e-9 <= s <= 1 + 1e-9
            assert np.abs(p - (q0 + s * d)).max() < 1e-8
        assert traj.duration == pytest.approx(ruckig_leg_time(robot, q0, q1))


@settings(max_examples=100, deadline=None)
@given(
    d=st.floats(1e-4, 10.0),
    v=st.floats(0.2, 4.0),
    a=st.floats(0.2, 10.0),
    j=st.floats(1.0, 100.0),
)
def test_scurve_matches_ruckig_for_any_limits(d: float, v: float, a: float, j: float) -> None:
    from ruckig import InputParameter, Ruckig, Trajectory

    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [d]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    traj = Trajectory(1)
    Ruckig(1).calculate(inp, traj)
    assert float(scurve_time(np.array(d), v, a, j)) == pytest.approx(
        traj.duration, rel=1e-7, abs=1e-9
    )


@given(d1=st.floats(0, 10), d2=st.floats(0, 10))
def test_scurve_is_monotone_in_distance(d1: float, d2: float) -> None:
    lo, hi = sorted((d1, d2))
    assert scurve_time(np.array(lo), 3.0, 2.5, 15.0) <= scurve_time(np.array(hi), 3.0, 2.5, 15.0)


def test_nearest_equivalent_stays_in_limits_and_is_closest() -> None:
    lo, hi = np.full(6, -2 * np.pi), np.full(6, 2 * np.pi)
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, (200, 6))
    ref = rng.uniform(-6, 6, (200, 6))
    out = nearest_equivalent(q, ref, lo, hi)
    assert ((out >= lo) & (out <= hi)).all()
    assert np.allclose(np.cos(out), np.cos(q)) and np.allclose(np.sin(out), np.sin(q))
    for m in (-2, -1, 0, 1, 2):
        alt = q + 2 * np.pi * m
        ok = (alt >= lo) & (alt <= hi)
        assert (np.abs(out - ref)[ok] <= np.abs(alt - ref)[ok] + 1e-12).all()


def test_pick_times_are_plausible_and_add_up() -> None:
    costs = compute_costs(random_scene(0))
    t = costs.action_time
    # A UR5e pick to an on-board tray and back home: a few seconds, well under 15.
    assert t.min() > 3.0 and t.max() < 15.0
    timer = GraspTimer.of(default_robot())
    assert timer.tray_home_time.min() > 0.5


def _scaled(robot: RobotModel, factor: float) -> RobotModel:
    arm = robot.arm.model_copy(
        update={
            "max_velocity": tuple(v * factor for v in robot.arm.max_velocity),
            "max_acceleration": tuple(v * factor for v in robot.arm.max_acceleration),
            "max_jerk": tuple(v * factor for v in robot.arm.max_jerk),
        }
    )
    return robot.model_copy(update={"arm": arm})


def test_faster_arm_never_picks_slower_and_gripper_time_adds_exactly() -> None:
    rob = default_robot()
    rng = np.random.default_rng(0)
    qp, qg, ql = (rng.uniform(-3, 3, (300, 6)) for _ in range(3))
    base, _ = GraspTimer.of(rob).chain(qp, qg, ql)
    fast, _ = GraspTimer.of(_scaled(rob, 1.5)).chain(qp, qg, ql)
    assert (fast < base).all()
    g = rob.gripper.model_copy(update={"close_time": rob.gripper.close_time + 1.0})
    slow, _ = GraspTimer.of(rob.model_copy(update={"gripper": g})).chain(qp, qg, ql)
    np.testing.assert_allclose(slow - base, 1.0, atol=1e-12)


def test_breakdown_sums_to_the_chain_time() -> None:
    rob = default_robot()
    timer = GraspTimer.of(rob)
    rng = np.random.default_rng(3)
    qp, qg, ql = (rng.uniform(-3, 3, 6) for _ in range(3))
    total, tray = timer.chain(qp, qg, ql)
    parts = timer.breakdown(qp, qg, ql, int(tray))
    assert sum(parts.values()) == pytest.approx(float(total))
    # And each leg against Ruckig itself, the independent reference.
    qt = timer.tray_q[int(tray)]
    legs = {
        "home_to_pregrasp": (timer.home, qp),
        "approach": (qp, qg),
        "lift": (qg, ql),
        "to_tray": (ql, qt),
        "to_home": (qt, timer.home),
    }
    for name, (q0, q1) in legs.items():
        assert parts[name] == pytest.approx(ruckig_leg_time(rob, q0, q1), rel=1e-6), name
    assert parts["close"] == rob.gripper.close_time and parts["open"] == rob.gripper.open_time
