"""Visual exploration: next-best views against a plain Bayesian update, occlusion, stopping."""

from __future__ import annotations

import numpy as np
import pytest

from tableclear import random_scene
from tableclear.execution import ExecutionParams, execute
from tableclear.execution.views import (
    WRIST_INTRINSICS,
    explore,
    fuse,
    information_gain,
    measurement_covariance,
    view_visibility,
    wrist_camera,
)
from tableclear.geometry import FloatArray, planar_matrix
from tableclear.pipeline import ScenePlan
from tableclear.scene.library import default_library

from .test_simulate import EXACT

LIB = default_library()
TABLE = random_scene(0).table
TOP = TABLE.pose[0], TABLE.pose[1], TABLE.size[2]  # table centre, on its top
MUG, BLEACH = "025_mug", "021_bleach_cleanser"


def _at(x: float, y: float, yaw: float = 0.0) -> FloatArray:
    T = planar_matrix(TOP[0] + x, TOP[1] + y, yaw)
    T[2, 3] = TOP[2]
    return T


def _bayes(P: FloatArray, R: FloatArray) -> FloatArray:
    """The posterior covariance in information form, written out."""
    return np.linalg.inv(np.linalg.inv(P) + np.linalg.inv(R))


def _R(azimuth: float, s_depth: float, s_lat: float, visible: float) -> FloatArray:
    # Depth along (cos a, sin a), lateral along (-sin a, cos a), each variance / visible.
    u = np.array([np.cos(azimuth), np.sin(azimuth)])
    w = np.array([-np.sin(azimuth), np.cos(azimuth)])
    return (s_depth**2 * np.outer(u, u) + s_lat**2 * np.outer(w, w)) / visible


def test_gain_and_fusion_match_a_plain_bayesian_update() -> None:
    rng = np.random.default_rng(5)
    for _ in range(20):
        a = rng.normal(size=(2, 2)) * 0.004
        P = a @ a.T + 1e-6 * np.eye(2)
        az, vis = rng.uniform(-np.pi, np.pi), rng.uniform(0.3, 1.0)
        R = measurement_covariance(az, 0.004, 0.002, vis)
        np.testing.assert_allclose(R, _R(az, 0.004, 0.002, vis), rtol=1e-12, atol=1e-18)
        post = _bayes(P, R)
        gain = 0.5 * np.log(np.linalg.det(P)) - 0.5 * np.log(np.linalg.det(post))
        assert information_gain(P, R) == pytest.approx(gain, rel=1e-9)
        x, z = rng.normal(size=2) * 0.01, rng.normal(size=2) * 0.01
        mean = post @ (np.linalg.solve(P, x) + np.linalg.solve(R, z))
        x1, P1 = fuse(x, P, z, R)
        np.testing.assert_allclose(P1, post, rtol=1e-8, atol=1e-14)
        np.testing.assert_allclose(x1, mean, rtol=1e-8, atol=1e-12)
        assert np.linalg.det(P1) < np.linalg.det(P)
    # Exact measurement: infinite gain, the measurement itself; no uncertainty: no gain.
    z = np.array([0.1, 0.2])
    assert information_gain(np.eye(2) * 1e-4, np.zeros((2, 2))) == float("inf")
    x1, P1 = fuse(np.zeros(2), np.eye(2) * 1e-4, z, np.zeros((2, 2)))
    assert np.array_equal(x1, z) and not P1.any()
    assert information_gain(np.zeros((2, 2)), np.eye(2) * 1e-6) == 0.0


def test_wrist_camera_looks_at_the_centre_from_the_standoff() -> None:
    c = np.array([1.0, 2.0, 0.8])
    cam = wrist_camera(c, np.radians(30), 0.3, np.radians(55))
    T = cam.T_world_camera
    assert np.linalg.norm(T[:3, 3] - c) == pytest.approx(0.3)
    assert np.degrees(np.arcsin((T[2, 3] - c[2]) / 0.3)) == pytest.approx(55)
    np.testing.assert_allclose(T[:3, 2], (c - T[:3, 3]) / 0.3, atol=1e-12)
    # The D405's field of view: 87° x 58°.
    k = WRIST_INTRINSICS
    assert np.degrees(2 * np.arctan(k.width / 2 / k.fx)) == pytest.approx(87)
    assert np.degrees(2 * np.arctan(k.height / 2 / k.fy)) == pytest.approx(58)


def _objects(n: int = 5) -> list[tuple[str, FloatArray]]:
    """The default scene's first n objects."""
    return [(o.class_name, o.T_world_object) for o in random_scene(0).objects[:n]]


def _run(params: ExecutionParams, seed: int = 0, objects=None, target: int = 0, truth=None):  # type: ignore[no-untyped-def]
    objs = objects or _objects()
    base = objs[target][1][:2, 3] + np.array([0.8, 0.3])
    return explore(
        objs,
        target,
        0.006,
        truth or objs,
        target,
        base,
        params,
        np.random.default_rng(seed),
        LIB,
        TABLE,
    )


def test_each_view_reduces_the_uncertainty_as_bayes_says_and_stops_at_the_threshold() -> None:
    p = ExecutionParams(wrist_position_sigma=0.002, view_sigma_threshold=0.002)
    for target in range(5):
        ex = _run(p, target=target)
        assert 1 <= len(ex.views) <= p.max_views
        P = 0.006**2 * np.eye(2)
        for i, v in enumerate(ex.views):
            if v.measured:
                R = _R(v.azimuth, 0.004, 0.002, v.visible)
                new = _bayes(P, R)
                assert np.linalg.det(new) < np.linalg.det(P)
                P = new
            pxx, pxy, pyy = v.covariance
            np.testing.assert_allclose([[pxx, pxy], [pxy, pyy]], P, rtol=1e-8, atol=1e-14)
            assert v.sigma == pytest.approx(np.sqrt(np.linalg.eigvalsh(P)[-1]))
            if i < len(ex.views) - 1:
                assert v.sigma > p.view_sigma_threshold  # it went on because it had to
        assert ex.sigma <= p.view_sigma_threshold or len(ex.views) == p.max_views
    # A threshold it cannot reach: max_views views; fewer allowed: fewer taken.
    assert len(_run(ExecutionParams(view_sigma_threshold=1e-6)).views) == 4
    assert len(_run(ExecutionParams(view_sigma_threshold=1e-6, max_views=2)).views) == 2
    # The depth axis is the worse one: one view leaves more than the threshold, a second
    # view from another azimuth brings it down.
    two = _run(p, target=0)
    assert len(two.views) >= 2 and two.views[0].sigma > p.view_sigma_threshold
    assert len({v.azimuth for v in two.views}) == len(two.views)


def test_exact_camera_one_view_exact_position() -> None:
    objs = _objects()
    ex = _run(EXACT, objects=objs, target=2)
    assert len(ex.views) == 1 and ex.views[0].offset == 0.0 and ex.sigma == 0.0
    assert ex.estimate is not None
    np.testing.assert_array_equal(ex.estimate, objs[2][1][:2, 3])
    # A false anchor: nothing measured, every allowed view tried.
    none = explore(objs, 2, None, objs, None, objs[2][1][:2, 3] + 0.8, EXACT,
                   np.random.default_rng(0), LIB, TABLE)  # fmt: skip
    assert none.estimate is None and len(none.views) == EXACT.max_views


def test_an_occluded_view_sees_less_and_is_not_taken_first() -> None:
    # A mug, the base along +x; a tall bleach bottle 9 cm towards the base, across the view.
    mug = (MUG, _at(0.0, 0.0))
    wall = (BLEACH, _at(0.09, 0.0, np.pi / 2))
    c = mug[1][:3, 3] + np.array([0, 0, LIB[MUG].height / 2])
    cam = wrist_camera(c, 0.0, 0.30, np.radians(55))
    hidden = view_visibility(cam, [mug, wall], 0, LIB, TABLE)
    clear = view_visibility(cam, [mug], 0, LIB, TABLE)
    assert clear > 0.9 and hidden < clear - 0.3
    base = c[:2] + np.array([1.0, 0.0])
    p = ExecutionParams()
    ex = explore([mug, wall], 0, 0.006, [mug, wall], 0, base, p, np.random.default_rng(0), LIB, TABLE)  # fmt: skip
    first = ex.views[0]
    assert first.offset != 0.0 and first.planned_visible > hidden + 0.3
    assert all(v.offset != 0.0 for v in ex.views if v.planned_visible < p.min_visible_fraction)
    # Without the bottle the view straight from the base comes first.
    free = explore([mug], 0, 0.006, [mug], 0, base, p, np.random.default_rng(0), LIB, TABLE)
    assert free.views[0].offset == 0.0
    # The robot believes the bottle is there, but it is not: it still avoids that view
    # (planned with the belief), and sees the mug fully from the one it takes.
    fooled = explore([mug, wall], 0, 0.006, [mug], 0, base, p, np.random.default_rng(0), LIB, TABLE)  # fmt: skip
    assert fooled.views[0].offset == first.offset and fooled.views[0].visible > 0.9


def test_same_seed_same_views_other_seed_other_estimate() -> None:
    p = ExecutionParams()
    a, b, c = _run(p, seed=3), _run(p, seed=3), _run(p, seed=4)
    assert a.views == b.views and np.array_equal(a.estimate, b.estimate)  # type: ignore[arg-type]
    assert not np.array_equal(a.estimate, c.estimate)  # type: ignore[arg-type]


def test_a_bumped_object_restarts_the_estimate() -> None:
    objs = _objects()
    moved = list(objs)
    T = objs[1][1].copy()
    T[:2, 3] += (0.05, -0.03)
    moved[1] = (objs[1][0], T)
    ex = _run(ExecutionParams(), objects=objs, target=1, truth=moved)
    assert ex.views[0].restarted and ex.estimate is not None
    # The estimate is the truth's within the measurements' noise, not pulled to the prior.
    assert np.hypot(*(ex.estimate - T[:2, 3])) < 0.01


def test_execution_records_the_views(planned: ScenePlan) -> None:
    res = execute(planned, planned.scene, EXACT)
    assert all(s.views == 1 and s.view_sigma == 0.0 for s in res.steps)
    assert all(s.refine_shift == 0.0 for s in res.steps)
    res = execute(planned, planned.scene, ExecutionParams(seed=2))
    js = res.to_json()
    assert js["views"] == {s.object_id: s.views for s in res.steps}
    for s, j in zip(res.steps, js["steps"], strict=True):
        assert s.views == len(s.view_log) == len(j["view_log"]) >= s.attempts
        assert s.look_time == pytest.approx(s.views * res.params.look_time)
        assert j["view_sigma"] == pytest.approx(s.view_log[-1].sigma)
    assert sum(s.views for s in res.steps) > len(res.steps)  # noisy: more than one view
    n_logged = sum("wrist view of" in msg for _, msg in res.log)
    assert n_logged == sum(s.views for s in res.steps)
