"""Base drives and arm legs: durations match the cost model, profiles respect the limits."""

from __future__ import annotations

import numpy as np
import pytest

from tableclear.costs.grasp import GraspTimer
from tableclear.costs.navigation import NavWorld, trapezoid
from tableclear.costs.problem import compute_costs
from tableclear.execution import arm_leg, base_drive, planned_drive, trapezoid_distance
from tableclear.geometry import wrap_angle
from tableclear.pipeline import ScenePlan


@pytest.mark.parametrize("d", [0.05, 0.3, 2.5])
def test_trapezoid_profile_reaches_the_goal_in_the_modelled_time(d: float) -> None:
    v, a = 1.0, 0.5
    total = float(trapezoid(d, v, a))
    t = np.linspace(0.0, total, 2001)
    s = trapezoid_distance(t, d, v, a)
    assert s[0] == 0.0 and s[-1] == pytest.approx(d, abs=1e-12)
    speed = np.diff(s) / np.diff(t)
    assert (speed >= -1e-12).all()
    assert speed.max() <= v + 1e-9
    acc = np.diff(speed) / np.diff(t[:-1])
    assert np.abs(acc).max() <= a * 1.01
    # Before the end the goal is not yet reached: the profile does not finish early.
    assert trapezoid_distance(0.95 * total, d, v, a) < d - 1e-6


def test_planned_drives_take_the_navigation_matrix_time(planned: ScenePlan) -> None:
    c = planned.costs
    world = NavWorld.of(planned.scene, c.robot)
    start = np.asarray(planned.scene.robot.start)
    rng = np.random.default_rng(1)
    pairs: list[tuple[int | None, int]] = [
        (None, int(j)) for j in rng.integers(len(c.bases), size=10)
    ]
    pairs += [(int(i), int(j)) for i, j in rng.integers(len(c.bases), size=(60, 2))]
    for i, j in pairs:
        drive, via = planned_drive(world, c.bases, c.nav, c.start_nav, i, start, j)
        want = c.start_nav[j] if i is None else c.nav[i, j]
        assert drive.duration == pytest.approx(want, abs=1e-6), (i, j, via)
        if drive.primitives:
            end = drive.poses(np.array([0.0, drive.duration]))
            origin = start if i is None else c.bases[i]
            np.testing.assert_allclose(end[0, :2], origin[:2], atol=1e-9)
            np.testing.assert_allclose(end[1, :2], c.bases[j][:2], atol=1e-9)
            assert abs(wrap_angle(end[0, 2] - origin[2])) < 1e-9
            assert abs(wrap_angle(end[1, 2] - c.bases[j][2])) < 1e-9


def test_speed_factor_scales_a_drive_in_time(planned: ScenePlan) -> None:
    c = planned.costs
    world = NavWorld.of(planned.scene, c.robot)
    drive = base_drive(world, np.asarray(planned.scene.robot.start), c.bases[0])
    t = np.linspace(0.0, drive.duration, 50)
    np.testing.assert_allclose(drive.poses(t / 1.1, 1.1), drive.poses(t), atol=1e-12)
    # Positions between samples move no faster than the base's speed limit.
    p = drive.poses(np.linspace(0.0, drive.duration, 4001))
    step = np.hypot(*np.diff(p[:, :2], axis=0).T) / (drive.duration / 4000)
    assert step.max() <= c.robot.base.max_linear_speed + 1e-6


@pytest.mark.parametrize("factor", [0.9, 1.0, 1.1])
def test_arm_leg_is_ruckig_time_scaled(planned: ScenePlan, factor: float) -> None:
    robot = planned.costs.robot
    timer = GraspTimer.of(robot)
    q1 = planned.costs.action_q[0]
    leg = arm_leg(robot, timer.home, q1, factor)
    assert leg.duration == pytest.approx(float(timer.leg(timer.home, q1)) / factor, abs=1e-6)
    q = leg.positions(np.linspace(0.0, leg.duration, 801))
    np.testing.assert_allclose(q[0], timer.home, atol=1e-9)
    np.testing.assert_allclose(q[-1], q1, atol=1e-9)
    vel = np.abs(np.diff(q, axis=0)) / (leg.duration / 800)
    assert (vel.max(axis=0) <= np.asarray(robot.arm.max_velocity) * factor + 1e-6).all()


def test_chains_of_the_closed_matrix_are_driven_through_their_stopover(
    planned: ScenePlan,
) -> None:
    # A navigation property: the geometry-blind costs keep more base poses, and so more
    # pairs whose closed time needs a stopover, than the default (geometry-aware) ones.
    c = compute_costs(planned.scene, robot=planned.costs.robot, object_collisions=False)
    world = NavWorld.of(planned.scene, c.robot)
    nav = c.nav
    k = len(nav)
    # Pairs whose closed time equals a two-leg chain through a third base pose.
    via = nav[:, :, None] + nav[None, :, :]  # [i, k, j]
    idx = np.arange(k)
    via[idx, idx, :] = np.inf
    via[:, idx, idx] = np.inf
    tight = np.argwhere(via.min(axis=1) <= nav + 1e-9)
    tight = tight[tight[:, 0] != tight[:, 1]]
    assert len(tight) > 0
    start = np.asarray(planned.scene.robot.start)
    chains = 0
    for i, j in tight[:800]:
        # Only the pairs where the direct drive is slower than the matrix need a stopover.
        if base_drive(world, c.bases[i], c.bases[j]).duration <= nav[i, j] + 1e-6:
            continue
        drive, stops = planned_drive(world, c.bases, nav, c.start_nav, int(i), start, int(j))
        assert stops, (i, j)
        assert drive.duration == pytest.approx(nav[i, j], abs=1e-6)
        chains += 1
    assert chains > 0
