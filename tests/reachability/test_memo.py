"""The pose memo (``PoseMemo``): costs computed with a memo filled on other grids equal the
costs computed without one, and a memo never answers for another robot, table or grasp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tableclear import compute_costs, random_scene
from tableclear.costs.problem import CostModel
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.candidates import GridSpec, Region, grasp_candidates
from tableclear.reachability.memo import PoseMemo, PoseRows
from tableclear.robot import load_robot
from tableclear.robot.model import default_robot
from tableclear.scene.library import default_library

COLD = NpzCache(enabled=False)


def _same_costs(a: CostModel, b: CostModel) -> None:
    np.testing.assert_allclose(a.bases, b.bases, atol=1e-12)
    np.testing.assert_array_equal(a.action_object, b.action_object)
    np.testing.assert_array_equal(a.action_base, b.action_base)
    assert a.action_grasp == b.action_grasp
    assert a.action_blockers == b.action_blockers
    np.testing.assert_allclose(a.action_time, b.action_time, atol=1e-9)
    for f in ("action_q", "action_q_pre", "action_q_lift", "action_manipulability"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), atol=1e-9)
    np.testing.assert_array_equal(a.action_tray, b.action_tray)
    np.testing.assert_allclose(a.nav, b.nav, atol=1e-9)
    assert [(o.num_bases, o.reason) for o in a.objects] == [
        (o.num_bases, o.reason) for o in b.objects
    ]


@pytest.mark.parametrize("seed", [3, 8])
def test_costs_with_a_memo_from_other_grids_equal_costs_without(seed: int) -> None:
    scene = random_scene(seed, 4)
    memo = PoseMemo()
    # The first grid fills the memo; the finer grids' regions share poses with it (every
    # 0.1 m pose is a 0.05 m one) and with each other.
    coarse = compute_costs(scene, lam=0.1, phi_deg=45, cache=COLD, memo=memo)
    assert memo.hits == 0 and len(memo) == memo.misses > 0
    picks = list(range(0, len(coarse.bases), max(1, len(coarse.bases) // 6)))
    centres = [tuple(coarse.bases[k]) for k in picks]
    for lam, phi in ((0.05, 22.5), (0.025, 11.25)):
        region = Region.around(centres, 0.05, math.radians(45))
        before = memo.hits
        got = compute_costs(scene, lam=lam, phi_deg=phi, region=region, cache=COLD, memo=memo)
        assert memo.hits > before  # the test would not see a memo that never answers
        _same_costs(got, compute_costs(scene, lam=lam, phi_deg=phi, region=region, cache=COLD))
    # Per-box objects (the refine's fixed boxes: the objects picked from each centre) go
    # through the same lookups.
    served = [
        tuple(
            sorted({coarse.object_rows[o] for o in coarse.action_object[coarse.action_base == k]})
        )
        for k in picks[:3]
    ]
    region = Region(tuple((*c, 0.025, math.radians(11.25)) for c in centres[:3]), tuple(served))
    before = memo.hits
    got = compute_costs(scene, lam=0.025, phi_deg=11.25, region=region, cache=COLD, memo=memo)
    assert memo.hits > before
    _same_costs(got, compute_costs(scene, lam=0.025, phi_deg=11.25, region=region, cache=COLD))


def test_memo_never_answers_for_another_robot_table_or_grasp() -> None:
    scene = random_scene(5, 3)
    lib = default_library()
    grid = GridSpec(0.1, math.radians(45))
    Ts = [
        o.T_world_object @ g.T_object_tcp for o in scene.objects for g in lib[o.class_name].grasps
    ]
    memo = PoseMemo()
    ur5e = default_robot()
    first = grasp_candidates(ur5e, scene.table, grid, Ts, memo=memo)
    again = grasp_candidates(ur5e, scene.table, grid, Ts, memo=memo)
    assert memo.hits == memo.misses == len(memo)
    for a, b in zip(first, again, strict=True):
        for k, v in a.to_arrays().items():
            np.testing.assert_array_equal(v, b.to_arrays()[k])
    held = len(memo)
    # Another robot, another table, a moved grasp: no hit, each evaluated afresh.
    ur10e = load_robot("ur10e")
    other = grasp_candidates(ur10e, scene.table, grid, Ts, memo=memo)
    assert memo.hits == held
    want = grasp_candidates(ur10e, scene.table, grid, Ts)
    assert [len(c.time) for c in other] == [len(c.time) for c in want]
    wider = scene.table.model_copy(
        update={"size": (scene.table.size[0] + 0.2, *scene.table.size[1:])}
    )
    grasp_candidates(ur5e, wider, grid, Ts, memo=memo)
    assert memo.hits == held
    moved = [T.copy() for T in Ts]
    for T in moved:
        T[0, 3] += 1e-6
    grasp_candidates(ur5e, scene.table, grid, moved, memo=memo)
    assert memo.hits == held


def test_pose_rows_round_trip() -> None:
    memo = PoseMemo()
    rows = PoseRows.empty(3, 6)
    rows.kept[1] = rows.reach[1] = rows.kinematic[1] = True
    rows.time[1], rows.q_grasp[1] = 4.5, np.arange(6.0)
    keys = memo.pose_keys(np.array([[0.1, 0.2, 0.0], [0.3, 0.2, math.pi], [0.0, 0.0, 1.0]]))
    memo.store(["g"], np.zeros(3, dtype=np.int64), keys, rows)
    # The same poses reached on another grid (0.3 = 6 x 0.05, pi = 16 x 11.25 deg).
    other = np.array([[6 * 0.05, 4 * 0.05, 16 * math.radians(11.25)], [0.1, 0.2, 0.0]])
    hit, held = memo.lookup(["g", "h"], np.array([0, 1]), memo.pose_keys(other))
    assert hit.tolist() == [True, False] and held is not None
    assert held.kept.tolist() == [True] and held.time.tolist() == [4.5]
    np.testing.assert_array_equal(held.q_grasp[0], np.arange(6.0))
