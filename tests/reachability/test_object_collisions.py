"""Whole-motion collision checks (``src/collision/``, ``reachability/objects.py``) against
independent references: python-fcl (Pan, Chitta and Manocha, "FCL", ICRA 2012) for shapes,
the UR5e frames rebuilt from the oracle's DH table, and dense sampling for motions.

"Penetration deeper than d" is tested with fcl on the shapes shrunk by d: a capsule of
radius ``r - d`` (a box of half extents ``h - d``) still touching means the full shapes
overlap by at least d. A miss is a case the checker reports free where that holds.
"""

from __future__ import annotations

import fcl
import numpy as np
import pytest

from tableclear import _core
from tableclear.reachability.collision import CapsuleModel, dh_frames
from tableclear.reachability.objects import (
    BOX,
    CYLINDER,
    ObjectObstacles,
    PickActions,
    PickChecker,
    PickCollisions,
    candidate_actions,
    grasp_width,
    payload_box,
    self_collision_pairs,
    table_box,
)
from tableclear.robot import default_robot
from tableclear.scene import Scene, default_library, random_scene
from ur5e_oracle import ALPHA, A, D

DEPTH = 1e-3  # penetration that must never be missed, m
REQ = fcl.CollisionRequest()


# -- independent references ------------------------------------------------------------------
def oracle_frames(q: np.ndarray) -> np.ndarray:
    """(7, 4, 4) DH frames 0..6 of one configuration, the textbook product per link."""
    out = [np.eye(4)]
    for qi, a, d, al in zip(q, A, D, ALPHA, strict=True):
        c, s, ca, sa = np.cos(qi), np.sin(qi), np.cos(al), np.sin(al)
        link = np.array(
            [
                [c, -s * ca, s * sa, a * c],
                [s, c * ca, -c * sa, a * s],
                [0, sa, ca, d],
                [0, 0, 0, 1],
            ]
        )
        out.append(out[-1] @ link)
    return np.stack(out)


def capsule_points(caps: CapsuleModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World (= arm base) end points (C, 3) of every capsule at q."""
    f = oracle_frames(q)[caps.frame]
    ha = np.c_[caps.a, np.ones(len(caps.a))]
    hb = np.c_[caps.b, np.ones(len(caps.b))]
    return np.einsum("cij,cj->ci", f, ha)[:, :3], np.einsum("cij,cj->ci", f, hb)[:, :3]


def _z_to(v: np.ndarray) -> np.ndarray:
    """A rotation taking z to the unit vector v."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, v)
    s, c = np.linalg.norm(axis), float(z @ v)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * kx @ kx


def fcl_capsule(pa: np.ndarray, pb: np.ndarray, r: float) -> fcl.CollisionObject:
    v = pb - pa
    n = float(np.linalg.norm(v))
    rot = _z_to(v / n) if n > 1e-12 else np.eye(3)
    return fcl.CollisionObject(
        fcl.Capsule(max(r, 1e-6), max(n, 1e-9)), fcl.Transform(rot, (pa + pb) / 2)
    )


def fcl_shape(
    T: np.ndarray, kind: int, size: np.ndarray, shrink: float = 0.0
) -> fcl.CollisionObject:
    s = np.maximum(np.asarray(size) - shrink, 1e-6)
    geom = fcl.Box(*(2 * s)) if kind == BOX else fcl.Cylinder(s[0], 2 * s[2])
    return fcl.CollisionObject(geom, fcl.Transform(T[:3, :3], T[:3, 3]))


def collide(o1: fcl.CollisionObject, o2: fcl.CollisionObject) -> bool:
    return bool(fcl.collide(o1, o2, REQ, fcl.CollisionResult()))


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    x, y, z, w = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def yaw_rotation(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


# -- the checker with bare primitives --------------------------------------------------------
DH = default_robot().arm.dh.array()
NO_PAIRS = np.zeros((0, 2), dtype=np.int64)
FAR_BASE = np.eye(4)
FAR_BASE[2, 3] = -100.0


def static_robot(pa: np.ndarray, pb: np.ndarray, r: float) -> _core.CollisionRobot:
    """A 'robot' of one capsule fixed in frame 0 (arm base = world)."""
    caps = np.array([[0.0, *pa, *pb, r]])
    return _core.CollisionRobot(DH, caps, np.array([False]), NO_PAIRS, FAR_BASE, np.zeros(3))


def object_hits(
    robot: _core.CollisionRobot,
    caps: np.ndarray,
    T: np.ndarray,
    kind: np.ndarray,
    size: np.ndarray,
    margin: np.ndarray,
    q: np.ndarray | None = None,
    mode: int = 0,
    payload: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """(M,) hits of one static configuration against M objects."""
    q = np.zeros(6) if q is None else q
    pT, ph = payload if payload is not None else (np.eye(4), np.zeros(3))
    out = robot.segments_collisions(
        np.eye(4),
        np.stack([q, q])[None],
        np.array([mode], dtype=np.uint8),
        caps,
        pT,
        ph,
        np.zeros((0, 4, 4)),
        np.zeros((0, 3)),
        np.zeros(0),
        np.ascontiguousarray(T),
        np.asarray(kind, dtype=np.uint8),
        np.ascontiguousarray(size),
        np.asarray(margin, dtype=np.float64),
    )
    assert out["excluded"][0] == 0
    hits: np.ndarray = out["hits"][0]
    return hits


def random_objects(
    rng: np.random.Generator, centre: np.ndarray, n: int, spread: float, kinds: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    T = np.tile(np.eye(4), (n, 1, 1))
    kind = rng.choice(kinds, size=n)
    size = rng.uniform(0.01, 0.12, size=(n, 3))
    for i in range(n):
        if kind[i] == CYLINDER:
            size[i, 1] = size[i, 0]
            # Objects stand upright: a vertical axis with a random yaw.
            T[i, :3, :3] = yaw_rotation(rng.uniform(0, 2 * np.pi))
        else:
            T[i, :3, :3] = random_rotation(rng)
    T[:, :3, 3] = centre + rng.uniform(-spread, spread, size=(n, 3))
    return T, kind.astype(np.uint8), size


@pytest.mark.parametrize("kinds", [(BOX,), (CYLINDER,)], ids=["box", "cylinder"])
def test_capsule_primitive_never_misses_a_penetration(kinds: tuple[int, ...]) -> None:
    rng = np.random.default_rng(1 + kinds[0])
    misses = false_alarms = reported = near_edge = 0
    for _ in range(40):
        pa = rng.uniform(-0.1, 0.1, 3)
        pb = pa + rng.normal(size=3) * rng.uniform(0.0, 0.2)
        r = rng.uniform(0.01, 0.06)
        caps = np.array([[0.0, *pa, *pb, r]])
        robot = static_robot(pa, pb, r)
        T, kind, size = random_objects(rng, (pa + pb) / 2, 150, 0.25, kinds)
        margin = rng.uniform(0.0, 0.02, len(kind)) * (rng.random(len(kind)) < 0.5)
        hits = object_hits(robot, caps, T, kind, size, margin)
        for i in range(len(kind)):
            deep = collide(
                fcl_capsule(pa, pb, r + margin[i] - DEPTH), fcl_shape(T[i], kind[i], size[i])
            )
            misses += bool(deep and not hits[i])
            if hits[i]:
                reported += 1
                touch = collide(
                    fcl_capsule(pa, pb, r + margin[i] + DEPTH), fcl_shape(T[i], kind[i], size[i])
                )
                if not touch:
                    false_alarms += 1
                    # Only the grown box's corners or the rims over-report: the same capsule
                    # grown by the worst-case excess does touch.
                    excess = (np.sqrt(3) - 1) * (r + margin[i]) + DEPTH
                    grown = fcl_capsule(pa, pb, r + margin[i] + excess)
                    near_edge += collide(grown, fcl_shape(T[i], kind[i], size[i]))
    assert reported > 500, "too few overlapping placements to test anything"
    assert misses == 0
    # Every false alarm is within the documented corner/rim excess (i.e. near an edge: on
    # faces the tests are exact), and they stay a minority even with capsules as thick as
    # the objects (radius + margin up to 8 cm vs half extents from 1 cm).
    assert near_edge == false_alarms
    assert false_alarms < 0.25 * reported, (false_alarms, reported)


def test_payload_box_never_misses_a_penetration() -> None:
    rng = np.random.default_rng(5)
    # One capsule far below everything; the payload rides on the flange at q.
    caps = np.array([[0.0, 0.0, 0.0, -50.0, 0.0, 0.0, -50.0, 0.0]])
    robot = _core.CollisionRobot(DH, caps, np.array([False]), NO_PAIRS, FAR_BASE, np.zeros(3))
    misses = reported = 0
    for _ in range(30):
        q = rng.uniform(-np.pi, np.pi, 6)
        pT = np.eye(4)
        pT[:3, :3] = random_rotation(rng)
        pT[:3, 3] = rng.uniform(-0.05, 0.05, 3) + np.array([0, 0, 0.2])
        ph = rng.uniform(0.02, 0.1, 3)
        T_world_box = oracle_frames(q)[6] @ pT
        T, kind, size = random_objects(rng, T_world_box[:3, 3], 100, 0.2, (BOX, CYLINDER))
        margin = rng.uniform(0.0, 0.02, len(kind))
        hits = object_hits(robot, caps, T, kind, size, margin, q=q, mode=2, payload=(pT, ph))
        # Reference: the payload shrunk by DEPTH comes within the margin (a ball) of the
        # object (the checker grows the object's bounding box instead: a superset).
        for i in range(len(kind)):
            box = fcl_shape(T_world_box, BOX, ph - DEPTH)
            obj = fcl_shape(T[i], kind[i], size[i])
            dist = fcl.distance(box, obj, fcl.DistanceRequest(), fcl.DistanceResult())
            deep = collide(box, obj) or dist < margin[i]
            misses += bool(deep and not hits[i])
            reported += bool(hits[i])
    assert reported > 300
    assert misses == 0


# -- the UR5e capsule model ------------------------------------------------------------------
ROBOT = default_robot()
CHECKER = PickChecker(ROBOT)
CAPS = CHECKER.caps


def _arm_objects(
    rng: np.random.Generator, q: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n objects placed near random points of the arm's capsules at q."""
    a, b = capsule_points(CAPS, q)
    c = rng.integers(0, len(a), n)
    t = rng.random(n)[:, None]
    near = a[c] + t * (b[c] - a[c]) + rng.normal(size=(n, 3)) * 0.06
    T = np.zeros((n, 4, 4))
    Tk, kind, size = random_objects(rng, np.zeros(3), n, 0.0, (BOX, CYLINDER))
    T[:] = Tk
    T[:, :3, 3] = near
    size *= 0.6
    size[kind == CYLINDER, 1] = size[kind == CYLINDER, 0]
    return T, kind, size


def _fcl_hits(
    q: np.ndarray, T: np.ndarray, kind: np.ndarray, size: np.ndarray, shrink: float
) -> np.ndarray:
    a, b = capsule_points(CAPS, q)
    caps = [fcl_capsule(a[c], b[c], CAPS.radius[c] - shrink) for c in range(len(a))]
    out = np.zeros(len(kind), dtype=bool)
    for i in range(len(kind)):
        centre, bound = T[i, :3, 3], np.linalg.norm(size[i]) + 0.1
        obj = fcl_shape(T[i], int(kind[i]), size[i])
        for c in range(len(a)):
            # Cheap exact prefilter: segment-to-centre distance beyond every overlap.
            d = b[c] - a[c]
            u = np.clip((centre - a[c]) @ d / max(d @ d, 1e-18), 0, 1)
            if np.linalg.norm(a[c] + u * d - centre) > bound:
                continue
            if collide(caps[c], obj):
                out[i] = True
                break
    return out


def _segments(
    q0: np.ndarray, q1: np.ndarray, T: np.ndarray, kind: np.ndarray, size: np.ndarray,
    resolution: float,
) -> np.ndarray:  # fmt: skip
    objs = ObjectObstacles(T, kind, size, np.zeros(len(kind)))
    core = _core.CollisionRobot(
        DH, CAPS.packed(), np.zeros(len(CAPS.names), dtype=bool), NO_PAIRS, FAR_BASE, np.zeros(3)
    )
    out = core.segments_collisions(
        np.eye(4),
        np.stack([q0, q1])[None],
        np.zeros(1, dtype=np.uint8),
        CAPS.packed(),
        np.eye(4),
        np.zeros(3),
        np.zeros((0, 4, 4)),
        np.zeros((0, 3)),
        np.zeros(0),
        objs.T_world_centre,
        objs.kind,
        objs.size,
        objs.margin,
        resolution=resolution,
    )
    assert out["excluded"][0] == 0
    hits: np.ndarray = out["hits"][0]
    return hits


def test_static_configurations_near_objects_never_miss() -> None:
    rng = np.random.default_rng(11)
    deep_total = 0
    for _ in range(40):
        q = rng.uniform(-np.pi, np.pi, 6)
        T, kind, size = _arm_objects(rng, q, 25)
        hits = _segments(q, q, T, kind, size, 0.01)
        deep = _fcl_hits(q, T, kind, size, DEPTH)
        deep_total += int(deep.sum())
        assert not (deep & ~hits).any()
    assert deep_total > 100


def test_motions_never_miss_a_densely_sampled_penetration() -> None:
    rng = np.random.default_rng(12)
    checked = 0
    for _ in range(10):
        q0 = rng.uniform(-np.pi, np.pi, 6)
        q1 = q0 + rng.uniform(-0.6, 0.6, 6)
        T, kind, size = _arm_objects(rng, q0 + rng.random() * (q1 - q0), 6)
        dense = np.zeros(len(kind), dtype=bool)
        deep5 = np.zeros(len(kind), dtype=bool)
        for s in np.linspace(0.0, 1.0, 2000):
            q = q0 + s * (q1 - q0)
            left = ~dense
            if left.any():
                dense[left] |= _fcl_hits(q, T[left], kind[left], size[left], DEPTH)
        for s in np.linspace(0.0, 1.0, 200):
            q = q0 + s * (q1 - q0)
            left = ~deep5
            if left.any():
                deep5[left] |= _fcl_hits(q, T[left], kind[left], size[left], 5e-3)
        # resolution 2 mm: the worst case (resolution / 2 = 1 mm) is within DEPTH.
        fine = _segments(q0, q1, T, kind, size, 0.002)
        assert not (dense & ~fine).any()
        # default 1 cm: never misses penetrations deeper than its bound, 5 mm.
        coarse = _segments(q0, q1, T, kind, size, 0.01)
        assert not (deep5 & ~coarse).any()
        checked += int(dense.sum())
    assert checked > 20


def test_displacement_bound_holds() -> None:
    """Capsule end points never move more than sum |dq_i| rho_i, with rho_i the chain
    length from frame i-1 to the capsule's frame plus the point's norm (the module comment's
    bound in its simplest form, sum |a_m| + |d_m|)."""
    rng = np.random.default_rng(13)
    for _ in range(100):
        q0 = rng.uniform(-np.pi, np.pi, 6)
        q1 = q0 + rng.uniform(-1.0, 1.0, 6)
        a0, b0 = capsule_points(CAPS, q0)
        worst = np.zeros(len(a0))
        for s in np.linspace(0, 1, 60)[1:]:
            a, b = capsule_points(CAPS, q0 + s * (q1 - q0))
            moved = np.maximum(np.linalg.norm(a - a0, axis=1), np.linalg.norm(b - b0, axis=1))
            worst = np.maximum(worst, moved)
        for c in range(len(a0)):
            f = CAPS.frame[c]
            pn = max(np.linalg.norm(CAPS.a[c]), np.linalg.norm(CAPS.b[c]))
            rho = [
                sum(abs(A[m]) + abs(D[m]) for m in range(i, f)) + pn if i < f else 0
                for i in range(6)
            ]
            assert worst[c] <= float(np.abs(q1 - q0) @ rho) + 1e-12


# -- self-collision --------------------------------------------------------------------------
def _self_excluded(q: np.ndarray) -> int:
    """The exclusion code of a static configuration with only the self pairs checked."""
    core = _core.CollisionRobot(
        DH, CAPS.packed(), np.zeros(len(CAPS.names), dtype=bool), CHECKER.self_pairs, FAR_BASE,
        np.zeros(3),
    )  # fmt: skip
    objs = ObjectObstacles.of([])
    out = core.segments_collisions(
        np.eye(4), np.stack([q, q])[None], np.zeros(1, np.uint8), CAPS.packed(), np.eye(4),
        np.zeros(3), np.zeros((0, 4, 4)), np.zeros((0, 3)), np.zeros(0),
        objs.T_world_centre, objs.kind, objs.size, objs.margin,
    )  # fmt: skip
    return int(out["excluded"][0])


def _fcl_self(q: np.ndarray, shrink: float) -> bool:
    a, b = capsule_points(CAPS, q)
    return any(
        collide(
            fcl_capsule(a[i], b[i], CAPS.radius[i] - shrink),
            fcl_capsule(a[j], b[j], CAPS.radius[j] - shrink),
        )
        for i, j in CHECKER.self_pairs
    )


def test_folded_wrist_is_a_self_collision_and_home_is_not() -> None:
    home = CHECKER.home
    assert _self_excluded(home) == 0
    # Elbow folded shut with the wrist turned back: the tool lies on the upper arm.
    folded = np.array([0.0, -1.5708, 2.9, -1.5708, 0.0, 0.0])
    assert _fcl_self(folded, DEPTH), "reference: the folded arm must collide with itself"
    assert _self_excluded(folded) == 3
    # Random configurations: never free where fcl finds a pair penetrating.
    rng = np.random.default_rng(14)
    found = 0
    for q in rng.uniform(-np.pi, np.pi, (300, 6)):
        if _fcl_self(q, DEPTH):
            found += 1
            assert _self_excluded(q) == 3
    assert found > 10


def test_padded_home_rule_drops_only_pairs_that_never_collide() -> None:
    strict = {
        tuple(p)
        for p in self_collision_pairs(CAPS, dh_frames(DH, CHECKER.home[None])[0], padding=0.0)
    }
    padded = {tuple(p) for p in CHECKER.self_pairs}
    dropped = strict - padded
    names = {(CAPS.names[i], CAPS.names[j]) for i, j in dropped}
    assert names == {
        ("pan-housing", "upper-arm"),
        ("wrist-1", "wrist-3"),
        ("wrist-2", "gripper-body"),
    }
    rng = np.random.default_rng(15)
    for q in rng.uniform(-2 * np.pi, 2 * np.pi, (2000, 6)):
        a, b = capsule_points(CAPS, q)
        for i, j in dropped:
            assert not collide(
                fcl_capsule(a[i], b[i], CAPS.radius[i]), fcl_capsule(a[j], b[j], CAPS.radius[j])
            )


# -- picks -----------------------------------------------------------------------------------
def _check(scene: Scene, a: PickActions, objs: ObjectObstacles) -> PickCollisions:
    return CHECKER.check_actions(a, objs, fixed=[table_box(scene.table)])


@pytest.fixture(scope="module")
def scene_actions() -> tuple[Scene, PickActions]:
    scene = random_scene(seed=0, num_objects=6)
    return scene, candidate_actions(scene)


def test_picks_are_deterministic_and_find_a_planted_blocker(
    scene_actions: tuple[Scene, PickActions],
) -> None:
    scene, a = scene_actions
    objs = ObjectObstacles.from_scene(scene)
    r1, r2 = _check(scene, a, objs), _check(scene, a, objs)
    assert np.array_equal(r1.excluded, r2.excluded)
    assert np.array_equal(r1.hits, r2.hits)
    assert r1.configs_checked == r2.configs_checked
    # Plant a mug at the pre-grasp TCP of a free action: that action is now blocked by it.
    free = np.flatnonzero(r1.excluded == 0)
    assert len(free)
    k = int(free[0])
    T_tcp = a.T_world_arm[k] @ oracle_frames(a.q_pre[k])[6] @ ROBOT.T_flange_tcp
    mug = default_library()["025_mug"]
    T_mug = np.eye(4)
    T_mug[:3, 3] = T_tcp[:3, 3] - [0, 0, mug.height / 2]
    planted = ObjectObstacles.of(
        [(o.T_world_object, default_library()[o.class_name]) for o in scene.objects]
        + [(T_mug, mug)]
    )
    r3 = _check(scene, a, planted)
    assert r3.hits[k, -1]
    # Everything else about the other objects is unchanged where no exclusion intervenes.
    same = (r3.excluded == 0) & (r1.excluded == 0)
    assert np.array_equal(r3.hits[same, :-1], r1.hits[same])


def test_picks_never_miss_a_blocker_found_by_dense_sampling_of_their_legs(
    scene_actions: tuple[Scene, PickActions],
) -> None:
    """Five legs per pick with their modes (open, closed, carrying) vs fcl at 100 samples
    per leg: a blocker penetrating the margin-grown object by more than resolution / 2 +
    DEPTH at a sample is always reported (objects only; the grasped one is skipped)."""
    scene, a = scene_actions
    objs = ObjectObstacles.from_scene(scene)
    r = _check(scene, a, objs)
    # Four blocked and four unblocked free picks.
    free = r.excluded == 0
    blocked = r.hits.any(axis=1)
    picks = [*np.flatnonzero(free & blocked)[:4], *np.flatnonzero(free & ~blocked)[:4]]
    tol = CHECKER.resolution / 2 + DEPTH
    found = 0
    for k in picks:
        home, qt = CHECKER.home, CHECKER.tray_q[a.tray[k]]
        way = [home, a.q_pre[k], a.q_grasp[k], a.q_lift[k], qt, home]
        closed = CHECKER.closed_capsules(a.grasp_width[k])[0]
        T_arm_world = np.linalg.inv(a.T_world_arm[k])
        others = [j for j in range(len(objs)) if j != a.skip[k]]
        fobjs = {
            j: fcl_shape(T_arm_world @ objs.T_world_centre[j], objs.kind[j], objs.size[j])
            for j in others
        }
        dense = np.zeros(len(objs), dtype=bool)
        for leg, mode in enumerate(["open", "open", "closed", "carrying", "open"]):
            rows = CAPS.packed() if mode == "open" else closed
            for s in np.linspace(0.0, 1.0, 100):
                q = way[leg] + s * (way[leg + 1] - way[leg])
                f = oracle_frames(q)
                for j in others:
                    if dense[j]:
                        continue
                    m = objs.margin[j]
                    for c in range(len(rows)):
                        fr = int(rows[c, 0])
                        pa = (f[fr] @ np.r_[rows[c, 1:4], 1.0])[:3]
                        pb = (f[fr] @ np.r_[rows[c, 4:7], 1.0])[:3]
                        if (
                            np.linalg.norm(
                                (pa + pb) / 2
                                - T_arm_world[:3, :] @ np.r_[objs.T_world_centre[j, :3, 3], 1.0]
                            )
                            > 0.6
                        ):
                            continue
                        if collide(fcl_capsule(pa, pb, rows[c, 7] + m - tol), fobjs[j]):
                            dense[j] = True
                            break
                    if mode == "carrying" and not dense[j]:
                        box = fcl_shape(
                            f[6] @ a.payload_T_flange[k], BOX, a.payload_half[k] - DEPTH
                        )
                        d = fcl.distance(box, fobjs[j], fcl.DistanceRequest(), fcl.DistanceResult())
                        dense[j] = collide(box, fobjs[j]) or d < m - tol + DEPTH
        found += int(dense.sum())
        assert not (dense & ~r.hits[k]).any(), k
    assert found >= 2, "too few blockers among the sampled picks: nothing was tested"


def test_object_centre_frames_sit_half_a_height_above_the_bottom_face() -> None:
    mug = default_library()["025_mug"]
    box = default_library()["003_cracker_box"]
    T = np.eye(4)
    objs = ObjectObstacles.of([(T, mug), (T, box)], margin=0.0)
    assert np.allclose(objs.T_world_centre[0, :3, 3], [0, 0, mug.height / 2])
    assert np.allclose(objs.size[0], [0.04, 0.04, mug.height / 2])
    assert np.allclose(objs.size[1], np.asarray(box.size) / 2)
    # A capsule dipping 0.5 mm into the mug's top hits it; one 2 mm above it does not.
    for gap, want in ((-0.0005, True), (0.002, False)):
        z = mug.height + 0.02 + gap
        robot = static_robot(np.array([-0.1, 0, z]), np.array([0.1, 0, z]), 0.02)
        caps = np.array([[0.0, -0.1, 0, z, 0.1, 0, z, 0.02]])
        hits = object_hits(
            robot, caps, objs.T_world_centre[:1], objs.kind[:1], objs.size[:1], np.zeros(1)
        )
        assert bool(hits[0]) == want


def test_payload_and_grasp_width_of_the_library() -> None:
    lib = default_library()
    box = lib["003_cracker_box"]
    top = box.grasps[0].T_object_tcp
    # Top grasp across the 60 mm thickness.
    assert grasp_width(box, top, lib.gripper_stroke) == pytest.approx(0.06)
    T_flange_box, half = payload_box(box, top, ROBOT.T_flange_tcp)
    # The box's centre is 0.18 - 0.105 = 0.075 m beyond the TCP along the approach axis.
    centre_tcp = np.linalg.inv(ROBOT.T_flange_tcp) @ T_flange_box
    assert np.allclose(centre_tcp[:3, 3], [0, 0, 0.075])
    assert np.allclose(half, np.asarray(box.size) / 2)
    # Closed fingers: centre lines width/2 + radius from the TCP along its y axis.
    closed = CHECKER.closed_capsules(0.06)[0]
    left = CAPS.names.index("finger-left")
    assert closed[left, 2] == pytest.approx(0.03 + CAPS.radius[left])


def test_segment_modes_use_open_or_closed_fingers_and_the_payload() -> None:
    q = CHECKER.home
    f6 = oracle_frames(q)[6]
    left = CAPS.names.index("finger-left")
    # A 6 mm cube on the open left finger near its tip (clear of the gripper body's grown
    # box): hit open, clear closed to 2 cm.
    mid = CAPS.a[left] + 0.9 * (CAPS.b[left] - CAPS.a[left])
    cube = np.eye(4)
    cube[:3, 3] = (f6 @ np.r_[mid, 1.0])[:3]
    objs = ObjectObstacles(
        cube[None], np.array([BOX], np.uint8), np.full((1, 3), 0.003), np.zeros(1)
    )
    seg = np.stack([q, q])[None]
    r0 = CHECKER.check_segments(np.eye(4), seg, [0], objs, grasp_width=0.02)
    r1 = CHECKER.check_segments(np.eye(4), seg, [1], objs, grasp_width=0.02)
    assert (r0.excluded[0], r0.hits[0, 0]) == (0, True)
    assert (r1.excluded[0], r1.hits[0, 0]) == (0, False)
    # A payload 30 cm beyond the flange (past the fingers): its cube-sized obstacle is hit only when carried.
    pT = np.eye(4)
    pT[2, 3] = 0.3
    cube[:3, 3] = (f6 @ pT)[:3, 3]
    objs = ObjectObstacles(
        cube[None], np.array([BOX], np.uint8), np.full((1, 3), 0.003), np.zeros(1)
    )
    payload = (pT, np.full(3, 0.02))
    r1 = CHECKER.check_segments(np.eye(4), seg, [1], objs, grasp_width=0.02, payload=payload)
    r2 = CHECKER.check_segments(np.eye(4), seg, [2], objs, grasp_width=0.02, payload=payload)
    assert (r1.hits[0, 0], r2.hits[0, 0]) == (False, True)


def test_bad_inputs_raise_value_errors() -> None:
    objs = ObjectObstacles.of([])
    q = CHECKER.home
    with pytest.raises(ValueError, match="segments"):
        CHECKER.core.segments_collisions(
            np.eye(4), np.zeros((1, 3, 6)), np.zeros(1, np.uint8), CAPS.packed(), np.eye(4),
            np.zeros(3), np.zeros((0, 4, 4)), np.zeros((0, 3)), np.zeros(0),
            objs.T_world_centre, objs.kind, objs.size, objs.margin,
        )  # fmt: skip
    bad = np.stack([q, q])[None].copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        CHECKER.check_segments(np.eye(4), bad, [0], objs)
    with pytest.raises(ValueError, match="orthonormal"):
        CHECKER.check_segments(
            2 * np.eye(4) - np.diag([0, 0, 0, 1.0]), np.stack([q, q])[None], [0], objs
        )
    with pytest.raises(ValueError, match="resolution"):
        PickChecker(ROBOT, resolution=0.0).check_segments(
            np.eye(4), np.stack([q, q])[None], [0], objs
        )
