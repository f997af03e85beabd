"""A URDF arm in a robot file: loading and bad input, the Kinematics interface of a chain
against independent oracles, and the UR5e from URDF against the DH model in reachability."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from tableclear import UserInputError
from tableclear.reachability.candidates import GridSpec
from tableclear.reachability.evaluator import CandidateEvaluator
from tableclear.robot import ChainKinematics, kinematics_of, load_robot
from tableclear.robot.model import _default_data
from tableclear.scene import default_library, random_scene

pytest.importorskip("yourdfpy")

ROOT = Path(__file__).resolve().parents[2]
URDF = ROOT / "tests" / "data" / "urdf"
PANDA_ROBOT = ROOT / "examples" / "data" / "panda_holonomic.yaml"


def write(tmp_path: Path, data: dict[str, Any], name: str = "robot.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def panda_data() -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load(PANDA_ROBOT.read_text())
    data["arm"]["urdf"] = str(URDF / "panda.urdf")
    return data


def ur5e_urdf_data(limits_of_urdf: bool = False) -> tuple[dict[str, Any], dict[str, Any]]:
    """The shipped robot without capsules, and the same robot with its arm from ur5e.urdf.

    The URDF's base_link is the DH frame 0 turned by pi about z, so the URDF arm's mount is
    the DH mount turned by pi (quaternion (0, 0, 1, 0)); tool0 is the DH flange."""
    dh = copy.deepcopy(_default_data())
    dh.pop("collision")
    if limits_of_urdf:  # the ROS description limits the elbow to +-180 deg
        dh["arm"]["lower"][2], dh["arm"]["upper"][2] = -math.pi, math.pi
    arm = dh["arm"]
    urdf = copy.deepcopy(dh)
    urdf["arm"] = {
        "model": "UR5e",
        "urdf": str(URDF / "ur5e.urdf"),
        "base_link": "base_link",
        "tip_link": "tool0",
        "home": arm["home"],
        "max_velocity": arm["max_velocity"],
        "max_acceleration": arm["max_acceleration"],
        "max_jerk": arm["max_jerk"],
        "mount": {"position": arm["mount"]["position"], "orientation": [0.0, 0.0, 1.0, 0.0]},
    }
    return dh, urdf


# -- loading ---------------------------------------------------------------------------


def test_the_example_panda_loads_with_its_urdf_beside_it() -> None:
    robot = load_robot(PANDA_ROBOT)
    kin = kinematics_of(robot)
    assert isinstance(kin, ChainKinematics) and kin.dof == 7
    assert robot.base.drive == "holonomic"
    # Limits from the URDF (franka_description: joint 4 in [-3.0718, -0.0698]).
    assert kin.lower[3] == pytest.approx(-3.0718) and kin.upper[3] == pytest.approx(-0.0698)
    assert kin.velocity[0] == pytest.approx(2.175)
    assert robot.collision is not None and max(c.frame for c in robot.collision.capsules) == 7


def test_a_relative_urdf_path_is_read_from_the_robot_files_directory(tmp_path: Path) -> None:
    (tmp_path / "arms").mkdir()
    (tmp_path / "arms" / "p.urdf").write_text((URDF / "panda.urdf").read_text())
    data = panda_data()
    data["arm"]["urdf"] = "arms/p.urdf"
    robot = load_robot(write(tmp_path, data))
    assert robot.arm.urdf == str(tmp_path / "arms" / "p.urdf")  # type: ignore[union-attr]


def test_an_edited_urdf_changes_the_fingerprint(tmp_path: Path) -> None:
    text = (URDF / "panda.urdf").read_text()
    (tmp_path / "p.urdf").write_text(text)
    data = panda_data()
    data["arm"]["urdf"] = "p.urdf"
    before = load_robot(write(tmp_path, data)).fingerprint()
    (tmp_path / "p.urdf").write_text(text.replace('xyz="0 0 0.333"', 'xyz="0 0 0.343"'))
    after = load_robot(write(tmp_path, data)).fingerprint()
    assert before != after


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda a: a.update(urdf="nope.urdf"), r"robot.yaml: arm.urdf: .*nope.urdf: no such URDF"),
        (
            lambda a: a.update(tip_link="panda_link9"),
            r"robot.yaml: arm.urdf: .*tip_link 'panda_link9' is not a <link>",
        ),
        (lambda a: a.pop("base_link"), r"robot.yaml: arm: .*missing or not a string: base_link"),
        (lambda a: a.update(home=[0.0] * 6), r"robot.yaml: arm: .*7 joints.*home gives 6"),
        (
            lambda a: a.update(home=[0.0] * 7),
            r"robot.yaml: arm: home: joint 4 \(panda_joint4\) = 0.0 is outside its URDF limits",
        ),
        (lambda a: a.update(max_jerk=[1.0] * 6), r"max_jerk gives 6 values"),
        (lambda a: a.update(max_acceleration=[0.0] * 7), r"max_acceleration: every entry"),
        (lambda a: a.pop("max_acceleration"), r"robot.yaml: arm.*max_acceleration"),
        (lambda a: a.update(dh={"d1": 0.1}), r"robot.yaml: arm.*dh"),
    ],
)
def test_bad_urdf_arms_are_refused_naming_the_file_and_field(
    tmp_path: Path, edit: Any, match: str
) -> None:
    data = panda_data()
    data["arm"]["urdf"] = str(URDF / "panda.urdf")
    edit(data["arm"])
    with pytest.raises(UserInputError, match=match):
        load_robot(write(tmp_path, data))


def test_a_capsule_past_the_flange_is_refused(tmp_path: Path) -> None:
    data = panda_data()
    data["collision"]["capsules"][0]["frame"] = 7  # fine: the flange of a 7-joint arm
    load_robot(write(tmp_path, data))
    dh = copy.deepcopy(_default_data())
    dh["collision"]["capsules"][0]["frame"] = 7
    with pytest.raises(UserInputError, match=r"capsule 'pan-housing': frame 7 is past the flange"):
        load_robot(write(tmp_path, dh, "ur.yaml"))


# -- the chain's Kinematics against independent oracles --------------------------------


@pytest.fixture(scope="module")
def panda() -> ChainKinematics:
    kin = kinematics_of(load_robot(PANDA_ROBOT))
    assert isinstance(kin, ChainKinematics)
    return kin


def random_q(kin: ChainKinematics, n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(kin.lower, kin.upper, size=(n, kin.dof))


def test_link_frames_end_at_the_flange_and_joints_turn_about_their_axes(
    panda: ChainKinematics,
) -> None:
    q = random_q(panda, 50)
    f = panda.frames(q)
    assert f.shape == (50, 8, 4, 4)
    np.testing.assert_allclose(f[:, -1], panda.fk(q), atol=1e-12)
    # Turning joint i moves no point of frame i's origin: it is on the joint's axis; and the
    # frames before it do not move at all.
    origin, z = panda.joint_axes(f)
    for i in range(panda.dof):
        q2 = q.copy()
        q2[:, i] += 0.3
        f2 = panda.frames(q2)
        np.testing.assert_allclose(f2[:, : i + 1], f[:, : i + 1], atol=1e-12)
        o2, z2 = panda.joint_axes(f2)
        np.testing.assert_allclose(o2[:, i], origin[:, i], atol=1e-12)
        np.testing.assert_allclose(z2[:, i], z[:, i], atol=1e-12)


def test_manipulability_matches_a_finite_difference_jacobian(panda: ChainKinematics) -> None:
    q = random_q(panda, 20, seed=1)
    T_flange_tcp = np.eye(4)
    T_flange_tcp[2, 3] = 0.1034
    got = panda.manipulability(q, T_flange_tcp)
    h = 1e-6
    for n in range(len(q)):
        cols = []
        base = panda.fk(q[n]) @ T_flange_tcp
        for i in range(panda.dof):
            dq = q[n].copy()
            dq[i] += h
            moved = panda.fk(dq) @ T_flange_tcp
            v = (moved[:3, 3] - base[:3, 3]) / h
            w_hat = (moved[:3, :3] - base[:3, :3]) / h @ base[:3, :3].T
            w = np.array([w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]])
            cols.append(np.r_[v, w])
        jac = np.array(cols).T
        want = math.sqrt(max(np.linalg.det(jac @ jac.T), 0.0))
        assert got[n] == pytest.approx(want, rel=1e-4, abs=1e-9)


def test_the_reach_bound_holds_for_every_sampled_configuration(panda: ChainKinematics) -> None:
    p, c, r = panda.reach_bound()
    T = panda.fk(random_q(panda, 20_000, seed=2))
    d = np.linalg.norm(T[:, :3, :3] @ c + T[:, :3, 3] - p, axis=1)
    assert d.max() <= r + 1e-12
    assert d.max() > 0.9 * r  # and it is not loose by much


def test_tracking_ik_stays_next_to_its_seed(panda: ChainKinematics) -> None:
    q0 = random_q(panda, 400, seed=3)
    # Keep configurations well inside the limits, so a 5 cm move stays within them.
    mid = (panda.lower + panda.upper) / 2
    q0 = mid + 0.7 * (q0 - mid)
    T = panda.fk(q0)
    T[:, 2, 3] -= 0.05
    q, ok = panda.ik_near(T, q0)
    assert ok.mean() > 0.95
    np.testing.assert_allclose(panda.fk(q[ok])[:, :3, 3], T[ok][:, :3, 3], atol=1e-6)
    # Damped least squares takes near minimum-norm steps: most solutions move the joints
    # about as much as the 5 cm need; a few near singularities move more, and the reachability
    # stage drops those over its 1 rad step (MAX_JOINT_STEP).
    step = np.abs(q[ok] - q0[ok]).max(axis=1)
    assert np.median(step) < 0.3
    assert (step < 1.0).mean() > 0.99
    assert np.isnan(q[~ok]).all()


def test_the_ur_kernels_ik_near_picks_the_branch_of_the_seed() -> None:
    """The UR arm's ik_near solves the pose, and no farther from the seed than q0, a
    solution itself: with the seed a little off q0, that is q0's branch (up to whole turns)
    but where two branches nearly meet."""
    kin = kinematics_of(load_robot())
    rng = np.random.default_rng(4)
    q0 = rng.uniform(-math.pi, math.pi, (300, 6))
    seed = q0 + rng.normal(0.0, 0.01, q0.shape)
    T = kin.fk(q0)
    q, ok = kin.ik_near(T, seed)
    assert ok.all()
    np.testing.assert_allclose(kin.fk(q), T, atol=1e-9)

    def dist(a: np.ndarray) -> np.ndarray:
        out: np.ndarray = np.abs((a - seed + math.pi) % (2 * math.pi) - math.pi).max(axis=1)
        return out

    assert (dist(q) <= dist(q0) + 1e-7).all()
    same = np.abs((q - q0 + math.pi) % (2 * math.pi) - math.pi).max(axis=1) < 1e-7
    assert same.mean() > 0.98


# -- the UR5e from URDF against the DH model ------------------------------------------


def test_the_ur5e_from_urdf_gives_the_dh_models_candidate_base_poses(tmp_path: Path) -> None:
    """The same robot with its arm from DH lengths and from ur5e.urdf: every grasp has the
    same grid poses with a reachable grasp and the same candidates (poses with a smooth,
    straight pick), and the same pick time for almost all of them (the numerical IK and the
    tracking IK may find another branch's representation than the analytic branch-by-slot
    pairing)."""
    dh_data, urdf_data = ur5e_urdf_data(limits_of_urdf=True)
    dh = load_robot(write(tmp_path, dh_data, "dh.yaml"))
    ur = load_robot(write(tmp_path, urdf_data, "urdf.yaml"))
    assert isinstance(kinematics_of(ur), ChainKinematics)
    scene = random_scene(seed=3, num_objects=5)
    lib = default_library()
    Ts = [
        o.T_world_object @ g.T_object_tcp for o in scene.objects for g in lib[o.class_name].grasps
    ]
    grid = GridSpec(0.25, np.radians(45))
    a = CandidateEvaluator(dh, scene.table, grid).evaluate(Ts)
    b = CandidateEvaluator(ur, scene.table, grid).evaluate(Ts)
    same_time = total = 0
    for ca, cb in zip(a, b, strict=True):
        assert ca.n_reach == cb.n_reach
        assert ca.n_kinematic == cb.n_kinematic
        ka = {tuple(x): t for x, t in zip(ca.index, ca.time, strict=True)}
        kb = {tuple(x): t for x, t in zip(cb.index, cb.time, strict=True)}
        assert ka.keys() == kb.keys()
        total += len(ka)
        same_time += sum(abs(ka[k] - kb[k]) < 1e-6 for k in ka)
    assert total > 300
    assert same_time >= 0.9 * total
