"""Capsule collision checks over URDF serial chains (``_core.capsules_clear_chain``,
``_core.CollisionRobot.from_chain``).

Oracles, none of them the code under test: the chain link frames in numpy (Rodrigues per
joint, the convention of ``src/collision/arm.rs``), the UR5e DH arm written as a chain (its
verdicts must be the DH checker's), and a dense sampling of every leg with exact point
distances to the obstacles (a sampled capsule point closer than its radius plus the margin,
less half the resolution, is a hit the checker must report).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from capsule_reference import segments_hit_box
from chain_reference import chain_frames, dense_oracle, legs, to_chain_rows, tz, ur_chain, ur_links

from tableclear import _core
from tableclear.reachability.collision import CapsuleModel, dh_frames
from tableclear.reachability.objects import (
    CYLINDER,
    ObjectObstacles,
    PickActions,
    PickChecker,
    candidate_actions,
    table_box,
)
from tableclear.robot import default_robot
from tableclear.robot.urdf import SerialChain, load_urdf_chain
from tableclear.scene import random_scene

DATA = Path(__file__).resolve().parents[1] / "data" / "urdf"
ROBOT = default_robot()
CAPS = CapsuleModel.of(ROBOT)
assert CAPS is not None
DH = np.ascontiguousarray(ROBOT.arm.dh.array())
EPS = 1e-6  # slack of the dense oracle's threshold, m
f = np.ascontiguousarray

# -- the UR5e as a chain ---------------------------------------------------------------------
LINKS = ur_links(DH)
UR_CHAIN = ur_chain(LINKS)


def to_chain(rows: np.ndarray) -> np.ndarray:
    return to_chain_rows(rows, LINKS)


def waypoints(home: np.ndarray, a: PickActions, k: int, tray_q: np.ndarray) -> np.ndarray:
    return np.stack([home, a.q_pre[k], a.q_grasp[k], a.q_lift[k], tray_q, home])


def test_ur5e_chain_frames_are_the_dh_frames() -> None:
    rng = np.random.default_rng(1)
    q = rng.uniform(-2 * np.pi, 2 * np.pi, (500, 6))
    fc, fd = chain_frames(*UR_CHAIN, q), dh_frames(DH, q)
    assert np.allclose(fc[:, 6], fd[:, 6], atol=1e-12)
    assert np.allclose(fc[:, 0], fd[:, 0], atol=0)
    for i in range(1, 6):
        assert np.allclose(fc[:, i] @ LINKS[i - 1], fd[:, i], atol=1e-12)
    # And frame D is chain_fk's tip pose.
    lim = np.full(6, 2 * np.pi)
    fk = _core.chain_fk(*UR_CHAIN, -lim, lim, f(q))
    assert np.allclose(fk, fc[:, 6], atol=1e-12)


# -- capsules_clear_chain --------------------------------------------------------------------
TABLE = (np.array([-0.5, -0.5, -1.0]), np.array([0.5, 0.5, 0.0]))
BASE = (np.array([-0.6, -0.3, -0.5]), np.array([-0.3, 0.3, -0.05]))


def _clear_args(rng: np.random.Generator, m: int, s: int, d: int) -> tuple[np.ndarray, ...]:
    samples = rng.uniform(-np.pi, np.pi, (m, s, d))
    T_table_arm = np.tile(np.eye(4), (m, 1, 1))
    T_table_arm[:, 2, 3] = rng.uniform(0.1, 1.0, m)  # table top at z in (-1.0, -0.1)
    T_base_arm = np.eye(4)
    T_base_arm[0, 3] = 0.05
    return f(samples), f(T_table_arm), f(T_base_arm)


def test_capsules_clear_chain_of_the_ur5e_equals_the_dh_check() -> None:
    rng = np.random.default_rng(2)
    samples, tt, tb = _clear_args(rng, 4000, 3, 6)
    packed, vs = f(CAPS.packed()), f(CAPS.base_checked)
    boxes = (*TABLE, *BASE)

    def dh(rows: np.ndarray) -> np.ndarray:
        return _core.capsules_clear(DH, samples, tt, tb, f(rows), vs, *boxes)

    want = dh(packed)
    got = _core.capsules_clear_chain(*UR_CHAIN, samples, tt, tb, f(to_chain(packed)), vs, *boxes)
    assert 0.2 < want.mean() < 0.8, want.mean()
    differ = np.flatnonzero(got != want)
    # Frames agree to ~1e-15 m: a disagreement must be a case decided by radii 1e-9 apart.
    grow, shrink = packed.copy(), packed.copy()
    grow[:, 7] += 1e-9
    shrink[:, 7] -= 1e-9
    borderline = dh(grow) != dh(shrink)
    assert len(differ) <= 5 and borderline[differ].all(), differ


def panda() -> SerialChain:
    return load_urdf_chain(DATA / "panda.urdf", "panda_link0", "panda_hand_tcp")


def panda_arrays() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    c = panda()
    return f(c.origins), f(c.axes), f(c.prismatic), f(c.tip)


def panda_capsules() -> np.ndarray:
    """(8, 8) capsule rows: link i from frame i's origin to joint i's origin (both in frame i),
    and the hand from the last joint's child link to the TCP (in frame 7)."""
    o, _, _, tip = panda_arrays()
    rows = [[i, 0, 0, 0, *o[i][:3, 3], 0.06] for i in range(7)]
    rows.append([7, *np.linalg.inv(tip)[:3, 3], 0, 0, 0, 0.04])
    return np.array(rows, dtype=np.float64)


def test_capsules_clear_chain_of_a_panda_equals_the_numpy_slab_test() -> None:
    rng = np.random.default_rng(3)
    chain = panda_arrays()
    samples, tt, tb = _clear_args(rng, 2000, 3, 7)
    caps = panda_capsules()
    vs = np.array([False, False, True, True, True, True, True, True])
    got = _core.capsules_clear_chain(*chain, samples, tt, tb, f(caps), vs, *TABLE, *BASE)
    fr = chain_frames(*chain, samples.reshape(-1, 7)).reshape(2000, 3, 8, 4, 4)
    frame = caps[:, 0].astype(int)
    pa = (fr[:, :, frame] @ np.c_[caps[:, 1:4], np.ones(8)][..., None])[..., :3, 0]
    pb = (fr[:, :, frame] @ np.c_[caps[:, 4:7], np.ones(8)][..., None])[..., :3, 0]

    def moved(t: np.ndarray, p: np.ndarray) -> np.ndarray:
        return np.einsum("...ij,...j->...i", t[..., :3, :3], p) + t[..., :3, 3]

    ttb = tt[:, None, None]
    hit = segments_hit_box(moved(ttb, pa), moved(ttb, pb), caps[:, 7], *TABLE).any(axis=(1, 2))
    hb = segments_hit_box(moved(tb, pa), moved(tb, pb), caps[:, 7], *BASE)
    hit |= (hb & vs).any(axis=(1, 2))
    assert 0.1 < got.mean() < 0.9, got.mean()
    assert np.array_equal(got, ~hit)


# -- picks: the UR5e as a chain against the DH checker ---------------------------------------
CHECKER = PickChecker(ROBOT)
CHAIN_ROBOT = _core.CollisionRobot.from_chain(
    *UR_CHAIN,
    f(to_chain(CAPS.packed())),
    f(CAPS.base_checked),
    f(CHECKER.self_pairs),
    f(CHECKER.T_arm_basebox),
    f(CHECKER.base_half),
)


def _scene(seed: int) -> tuple[tuple[np.ndarray, np.ndarray], PickActions, ObjectObstacles]:
    scene = random_scene(seed=seed, num_objects=8)
    return table_box(scene.table), candidate_actions(scene), ObjectObstacles.from_scene(scene)


def _picks(
    robot: _core.CollisionRobot,
    table: tuple[np.ndarray, np.ndarray],
    a: PickActions,
    objs: ObjectObstacles,
    chain: bool,
) -> dict[str, np.ndarray]:
    closed = CHECKER.closed_capsules(a.grasp_width)
    out: dict[str, np.ndarray] = robot.pick_collisions(
        f(CHECKER.home),
        f(a.T_world_arm),
        f(a.q_pre),
        f(a.q_grasp),
        f(a.q_lift),
        f(CHECKER.tray_q[a.tray]),
        f(to_chain(closed) if chain else closed),
        f(a.skip, dtype=np.int64),
        f(a.payload_T_flange),
        f(a.payload_half),
        f(table[0][None]),
        f(table[1][None]),
        np.zeros(1),
        f(objs.T_world_centre),
        f(objs.kind),
        f(objs.size),
        f(objs.margin),
        resolution=CHECKER.resolution,
    )
    return out


def test_from_chain_ur5e_agrees_with_the_dh_checker_and_the_dense_oracle() -> None:
    same = total = checked = found = 0
    for seed in range(5):
        table, a, objs = _scene(seed)
        dh = _picks(CHECKER.core, table, a, objs, chain=False)
        ch = _picks(CHAIN_ROBOT, table, a, objs, chain=True)
        eq = (dh["excluded"] == ch["excluded"]) & (dh["hits"] == ch["hits"]).all(axis=1)
        same += int(eq.sum())
        total += len(eq)
        if seed > 1:
            continue
        # The chain's verdicts are never clear where the dense oracle finds a hit.
        rng = np.random.default_rng(seed)
        free = np.flatnonzero(ch["excluded"] == 0)
        other = np.flatnonzero(ch["excluded"] != 0)
        picks = [*rng.choice(free, min(40, len(free)), replace=False)]
        picks += [*rng.choice(other, min(10, len(other)), replace=False)]
        base = (CHECKER.T_arm_basebox, CHECKER.base_half, CAPS.base_checked)
        for k in picks:
            way = waypoints(CHECKER.home, a, k, CHECKER.tray_q[a.tray[k]])
            frames = chain_frames(*UR_CHAIN, legs(way).reshape(-1, 6)).reshape(5, 100, 7, 4, 4)
            closed = to_chain(CHECKER.closed_capsules(a.grasp_width[k])[0])
            opened = to_chain(CAPS.packed())
            rows = [opened, opened, closed, closed, opened]
            T_arm_world = np.linalg.inv(a.T_world_arm[k])
            obstacles = [
                (
                    None if j == a.skip[k] else T_arm_world @ objs.T_world_centre[j],
                    int(objs.kind[j]),
                    objs.size[j],
                    float(objs.margin[j]),
                )
                for j in range(len(objs))
            ]
            fixed = [(T_arm_world @ table[0], table[1], np.ones(len(opened), dtype=bool)), base]
            payload = (a.payload_T_flange[k], a.payload_half[k])
            tol = CHECKER.resolution / 2 + EPS
            hits, excluded = dense_oracle(frames, rows, payload, obstacles, fixed, tol)
            if excluded:
                assert ch["excluded"][k] != 0, k
            if ch["excluded"][k] == 0:
                assert not (hits & ~ch["hits"][k]).any(), k
                found += int(hits.sum())
            checked += 1
    print(f"UR5e chain vs DH: {same}/{total} actions identical; oracle on {checked} picks")
    assert same >= 0.99 * total, (same, total)
    assert found >= 5, "too few oracle hits among the sampled picks: nothing was tested"


# -- a 7-joint chain -------------------------------------------------------------------------
PANDA_HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
FLOOR = (tz(-0.6), np.array([2.0, 2.0, 0.5]))  # top at z = -0.1
FAR_BASE = f(tz(-10.0))


def panda_robot() -> _core.CollisionRobot:
    caps = panda_capsules()
    return _core.CollisionRobot.from_chain(
        *panda_arrays(),
        f(caps),
        np.zeros(len(caps), dtype=bool),
        np.zeros((0, 2), dtype=np.int64),
        FAR_BASE,
        np.full(3, 0.1),
    )


def panda_scene(
    rng: np.random.Generator, n_act: int, n_obj: int
) -> tuple[dict[str, np.ndarray], list[tuple[np.ndarray, int, np.ndarray, float]]]:
    c = panda()
    lo, hi = c.lower, c.upper

    def near(q: np.ndarray, w: float) -> np.ndarray:
        return np.clip(q + rng.uniform(-w, w, q.shape), lo, hi)

    q_pre = near(np.tile(PANDA_HOME, (n_act, 1)), 1.2)
    q_grasp = near(q_pre, 0.4)
    q_lift = near(q_grasp, 0.4)
    q_tray = near(np.tile(PANDA_HOME, (n_act, 1)), 1.5)
    T_obj = np.tile(np.eye(4), (n_obj, 1, 1))
    T_obj[:, :3, 3] = rng.uniform([0.2, -0.8, 0.0], [0.9, 0.8, 0.9], (n_obj, 3))
    kind = rng.integers(0, 2, n_obj).astype(np.uint8)
    size = rng.uniform(0.02, 0.06, (n_obj, 3))
    size[kind == CYLINDER, 1] = size[kind == CYLINDER, 0]
    margin = np.full(n_obj, 0.01)
    carry = rng.random(n_act) < 0.5
    payload_T = np.tile(tz(0.05), (n_act, 1, 1))
    payload_half = np.where(carry[:, None], [0.03, 0.03, 0.04], 0.0)
    skip = np.where(rng.random(n_act) < 0.5, rng.integers(0, n_obj, n_act), -1)
    args = {
        "home": f(PANDA_HOME),
        "T_world_arm": f(np.tile(np.eye(4), (n_act, 1, 1))),
        "q_pre": f(q_pre),
        "q_grasp": f(q_grasp),
        "q_lift": f(q_lift),
        "q_tray": f(q_tray),
        "caps_closed": f(np.broadcast_to(panda_capsules(), (n_act, 8, 8))),
        "skip": f(skip, dtype=np.int64),
        "payload_T_flange": f(payload_T),
        "payload_half": f(payload_half),
        "fixed_T": f(FLOOR[0][None]),
        "fixed_half": f(FLOOR[1][None]),
        "fixed_margin": np.zeros(1),
        "obj_T": f(T_obj),
        "obj_kind": kind,
        "obj_size": f(size),
        "obj_margin": margin,
    }
    obstacles = [(T_obj[j], int(kind[j]), size[j], float(margin[j])) for j in range(n_obj)]
    return args, obstacles


def test_panda_picks_never_miss_a_densely_sampled_hit() -> None:
    rng = np.random.default_rng(7)
    robot = panda_robot()
    assert robot.num_joints == 7
    args, obstacles = panda_scene(rng, 150, 8)
    out = robot.pick_collisions(**args)
    chain, caps = panda_arrays(), panda_capsules()
    tol = 0.01 / 2 + EPS
    found = clear = 0
    for k in range(150):
        way = np.stack(
            [
                args["home"],
                *(args[n][k] for n in ("q_pre", "q_grasp", "q_lift", "q_tray")),
                args["home"],
            ]
        )
        frames = chain_frames(*chain, legs(way).reshape(-1, 7)).reshape(5, 100, 8, 4, 4)
        obs = [o if j != args["skip"][k] else (None, *o[1:]) for j, o in enumerate(obstacles)]
        fixed = [(FLOOR[0], FLOOR[1], np.ones(len(caps), dtype=bool))]
        payload = (args["payload_T_flange"][k], args["payload_half"][k])
        hits, excluded = dense_oracle(frames, [caps] * 5, payload, obs, fixed, tol)
        if excluded:
            assert out["excluded"][k] != 0, k
        if out["excluded"][k] == 0:
            assert not (hits & ~out["hits"][k]).any(), k
            found += int(hits.sum())
            clear += int(not out["hits"][k].any())
    assert found >= 20 and clear >= 5, (found, clear)


def test_panda_segments_give_the_hits_of_their_picks() -> None:
    # The five legs of a pick as free segments (no object skipped, none excluded): their
    # object hits together are the pick's.
    rng = np.random.default_rng(8)
    robot = panda_robot()
    args, _ = panda_scene(rng, 40, 8)
    args["skip"][:] = -1
    out = robot.pick_collisions(**args)
    modes = np.array([0, 0, 1, 2, 0], dtype=np.uint8)
    obstacle_args = [args[n] for n in ("fixed_T", "fixed_half", "fixed_margin")]
    obstacle_args += [args[n] for n in ("obj_T", "obj_kind", "obj_size", "obj_margin")]
    compared = 0
    for k in np.flatnonzero(out["excluded"] == 0):
        way = np.stack(
            [
                args["home"],
                *(args[n][k] for n in ("q_pre", "q_grasp", "q_lift", "q_tray")),
                args["home"],
            ]
        )
        seg = robot.segments_collisions(
            np.eye(4),
            f(np.stack([way[:-1], way[1:]], axis=1)),
            modes,
            f(args["caps_closed"][k]),
            f(args["payload_T_flange"][k]),
            f(args["payload_half"][k]),
            *obstacle_args,
        )
        assert (seg["excluded"] == 0).all()
        assert np.array_equal(seg["hits"].any(axis=0), out["hits"][k])
        compared += 1
    assert compared >= 10


def test_chain_inputs_are_checked() -> None:
    robot = panda_robot()
    args, _ = panda_scene(np.random.default_rng(9), 3, 2)
    o, ax, pr, tip = panda_arrays()
    caps = f(panda_capsules())
    rest = (np.zeros(8, dtype=bool), np.zeros((0, 2), dtype=np.int64), FAR_BASE, np.ones(3))
    with pytest.raises(ValueError, match="6 or 7 joints, got D = 5"):
        _core.CollisionRobot.from_chain(f(o[:5]), f(ax[:5]), f(pr[:5]), tip, caps, *rest)
    with pytest.raises(ValueError, match=r"axes has shape \(6, 3\).*expected \(7, 3\)"):
        _core.CollisionRobot.from_chain(o, f(ax[:6]), pr, tip, caps, *rest)
    bad = caps.copy()
    bad[0, 0] = 8
    with pytest.raises(ValueError, match=r"caps_open: capsule frame must be an integer in 0..=7"):
        _core.CollisionRobot.from_chain(o, ax, pr, tip, bad, *rest)
    skew = o.copy()
    skew[2, 0, 1] = 0.3
    with pytest.raises(ValueError, match="origins: the rotation part must be orthonormal"):
        _core.CollisionRobot.from_chain(skew, ax, pr, tip, caps, *rest)
    zero = ax.copy()
    zero[3] = 0
    with pytest.raises(ValueError, match="joint 3: the axis must be a non-zero"):
        _core.CollisionRobot.from_chain(o, zero, pr, tip, caps, *rest)
    for name, value, match in (
        ("q_pre", f(args["q_pre"][:, :6]), r"q_pre has shape \(3, 6\), expected \(3, 7\)"),
        ("home", f(args["home"][:6]), r"home has shape \(6,\), expected \(7,\)"),
        ("q_lift", np.full((3, 7), np.nan), "q_lift must hold finite numbers"),
    ):
        with pytest.raises(ValueError, match=match):
            robot.pick_collisions(**{**args, name: value})
    with pytest.raises(ValueError, match=r"segments has shape \(1, 2, 6\), expected \(1, 2, 7\)"):
        robot.segments_collisions(
            np.eye(4),
            np.zeros((1, 2, 6)),
            np.zeros(1, dtype=np.uint8),
            caps,
            np.eye(4),
            np.zeros(3),
            *(args[n] for n in ("fixed_T", "fixed_half", "fixed_margin", "obj_T")),
            *(args[n] for n in ("obj_kind", "obj_size", "obj_margin")),
        )
    boxes = (*TABLE, *BASE)
    vs = np.zeros(8, dtype=bool)
    with pytest.raises(ValueError, match=r"samples has shape \(2, 3, 6\), expected \(M, S, 7\)"):
        _core.capsules_clear_chain(
            o,
            ax,
            pr,
            tip,
            np.zeros((2, 3, 6)),
            np.tile(np.eye(4), (2, 1, 1)),
            np.eye(4),
            caps,
            vs,
            *boxes,
        )
    with pytest.raises(ValueError, match="samples must hold finite numbers"):
        _core.capsules_clear_chain(
            o,
            ax,
            pr,
            tip,
            np.full((2, 3, 7), np.inf),
            np.tile(np.eye(4), (2, 1, 1)),
            np.eye(4),
            caps,
            vs,
            *boxes,
        )
    # The DH robot keeps its six joints.
    assert CHECKER.core.num_joints == 6
