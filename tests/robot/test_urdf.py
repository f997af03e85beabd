"""URDF -> serial chain: structure, FK against UR's DH model and yourdfpy, and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tableclear import UserInputError
from tableclear.robot import ArmKinematics, default_robot
from tableclear.robot.urdf import SerialChain, load_urdf_chain

# URDF files are read with the optional extra (pip install 'tableclear[urdf]'; CI has it).
pytest.importorskip("yourdfpy")

DATA = Path(__file__).parents[1] / "data" / "urdf"
UR5E = DATA / "ur5e.urdf"
PANDA = DATA / "panda.urdf"

# URDF base_link is UR's DH frame 0 turned by pi about z (REP-103: x forward); tool0 is DH
# frame 6 (the tool flange) exactly: T_base_link_tool0(q) = RZ_PI @ T_06(q).
RZ_PI = np.diag([-1.0, -1.0, 1.0, 1.0])


def ur5e() -> SerialChain:
    return load_urdf_chain(UR5E, "base_link", "tool0")


def panda() -> SerialChain:
    return load_urdf_chain(PANDA, "panda_link0", "panda_hand_tcp")


def test_ur5e_chain_structure() -> None:
    c = ur5e()
    assert c.joint_names == (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    )
    assert c.dof == 6 and not c.prismatic.any()
    np.testing.assert_allclose(c.lower, [-2 * np.pi] * 2 + [-np.pi] + [-2 * np.pi] * 3)
    np.testing.assert_allclose(c.velocity, np.pi)
    # The base_link -> base_link_inertia turn is folded into the first origin.
    np.testing.assert_allclose(c.origins[0][:3, 3], [0, 0, 0.1625])
    np.testing.assert_allclose(c.origins[0][:2, :2], [[-1, 0], [0, -1]], atol=1e-15)


def test_panda_chain_ignores_the_finger_branch() -> None:
    c = panda()
    assert c.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    np.testing.assert_allclose(c.lower[3], -3.0718)
    np.testing.assert_allclose(c.upper[5], 3.7525)
    np.testing.assert_allclose(c.tip[:3, 3], [0, 0, 0.107 + 0.1034])


def test_ur5e_fk_matches_the_dh_model() -> None:
    c = ur5e()
    kin = ArmKinematics.of(default_robot())
    rng = np.random.default_rng(1)
    q = rng.uniform(c.lower, c.upper, size=(5000, 6))
    a = c.fk(q)
    b = RZ_PI @ kin.fk(q)
    assert np.abs(a[:, :3, 3] - b[:, :3, 3]).max() < 1e-9
    assert np.abs(a[:, :3, :3] - b[:, :3, :3]).max() < 1e-9


@pytest.mark.parametrize(
    ("path", "base", "tip"),
    [(UR5E, "base_link", "tool0"), (PANDA, "panda_link0", "panda_hand_tcp")],
)
def test_chain_fk_matches_yourdfpy(path: Path, base: str, tip: str) -> None:
    yourdfpy = pytest.importorskip("yourdfpy")
    c = load_urdf_chain(path, base, tip)
    model = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    rng = np.random.default_rng(2)
    for q in rng.uniform(np.maximum(c.lower, -4), np.minimum(c.upper, 4), size=(20, c.dof)):
        model.update_cfg(dict(zip(c.joint_names, q, strict=True)))
        ref = model.get_transform(tip, base)
        np.testing.assert_allclose(c.fk(q), ref, atol=1e-12)


def test_single_and_batch_fk_agree() -> None:
    c = panda()
    q = np.linspace(c.lower, c.upper, 5)
    np.testing.assert_array_equal(c.fk(q)[2], c.fk(q[2]))
    with pytest.raises(UserInputError, match="finite"):
        c.fk(np.full(7, np.nan))


# ---------------------------------------------------------------------------------------
# Bad input: every error names the file and the element.

LIMIT = '<limit lower="-3" upper="3" effort="1" velocity="1"/>'


def chain_urdf(
    n: int, extra: str = "", joint: str = "", kinds: dict[int, str] | None = None
) -> str:
    """A URDF with links l0..ln and revolute joints j1..jn about z; ``joint`` is put inside
    every joint element, ``kinds`` overrides some joints' type, ``extra`` is appended."""
    kinds = kinds or {}
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = "".join(
        f'<joint name="j{i}" type="{kinds.get(i, "revolute")}"><parent link="l{i - 1}"/>'
        f'<child link="l{i}"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>'
        f"{joint or LIMIT}</joint>"
        for i in range(1, n + 1)
    )
    return f'<?xml version="1.0"?><robot name="t">{links}{joints}{extra}</robot>'


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "arm.urdf"
    p.write_text(text)
    return p


def test_generated_chain_loads(tmp_path: Path) -> None:
    c = load_urdf_chain(write(tmp_path, chain_urdf(6)), "l0", "l6")
    assert c.dof == 6
    np.testing.assert_allclose(c.fk(np.zeros(6))[:3, 3], [0, 0, 0.6])


@pytest.mark.parametrize(
    ("text", "base", "tip", "match"),
    [
        (chain_urdf(6), "l0", "hand", r"tip_link 'hand' is not a <link>"),
        (chain_urdf(6), "world", "l6", r"base_link 'world' is not a <link>"),
        (chain_urdf(6), "l6", "l0", r"no path from base_link 'l6' to tip_link 'l0'"),
        (
            chain_urdf(
                6,
                extra='<link name="x"/><joint name="jx" type="fixed"><parent link="x"/>'
                '<child link="l3"/></joint>',
            ),
            "l0",
            "l6",
            r"link 'l3' is the child of joints 'j3' and 'jx': a closed loop",
        ),
        (
            chain_urdf(6, joint="<axis xyz='0 0 1'/>"),
            "l0",
            "l6",
            r"revolute joint 'j1' has no <limit",
        ),
        (chain_urdf(6, kinds={2: "floating"}), "l0", "l6", r"joint 'j2' has type 'floating'"),
        (chain_urdf(6, kinds={4: "planar"}), "l0", "l6", r"joint 'j4' has type 'planar'"),
        (chain_urdf(5), "l0", "l5", r"has 5 movable joints .*6 or 7"),
        (chain_urdf(8), "l0", "l8", r"has 8 movable joints"),
        (chain_urdf(6, kinds={3: "fixed"}), "l0", "l6", r"has 5 movable joints"),
        (
            chain_urdf(6, joint=LIMIT.replace(' velocity="1"', "")),
            "l0",
            "l6",
            r"joint 'j1': <limit> has no velocity",
        ),
        (
            chain_urdf(6, joint='<limit lower="1" upper="-1" effort="1" velocity="1"/>'),
            "l0",
            "l6",
            r"limits \[1.0, -1.0\] are not an interval",
        ),
        ("<robot name='t'><link name='a'/>", "a", "a", r"not a well-formed URDF"),
    ],
)
def test_bad_chains_are_refused(tmp_path: Path, text: str, base: str, tip: str, match: str) -> None:
    p = write(tmp_path, text)
    with pytest.raises(UserInputError, match=match) as e:
        load_urdf_chain(p, base, tip)
    assert str(p) in str(e.value)


def test_mimic_on_the_chain_is_refused(tmp_path: Path) -> None:
    text = chain_urdf(6).replace(
        '<child link="l5"/>', '<child link="l5"/><mimic joint="j4" multiplier="1"/>'
    )
    p = write(tmp_path, text)
    with pytest.raises(UserInputError, match=r"joint 'j5' mimics 'j4'") as e:
        load_urdf_chain(p, "l0", "l6")
    assert str(p) in str(e.value)


def test_continuous_and_prismatic_joints(tmp_path: Path) -> None:
    text = chain_urdf(6, kinds={1: "continuous", 6: "prismatic"})
    c = load_urdf_chain(write(tmp_path, text), "l0", "l6")
    assert np.isinf(c.lower[0]) and np.isinf(c.upper[0])
    assert c.prismatic.tolist() == [False] * 5 + [True]
    np.testing.assert_allclose(c.fk(np.array([0, 0, 0, 0, 0, 0.25]))[:3, 3], [0, 0, 0.85])
