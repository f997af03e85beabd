"""Kinematics against an independent forward model built directly from the DH table."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from tableclear import UserInputError
from tableclear.robot import ArmKinematics, default_robot
from ur5e_oracle import oracle_fk

ROBOT = default_robot()
KIN = ArmKinematics.of(ROBOT)


def test_dh_file_matches_published_table() -> None:
    dh = ROBOT.arm.dh
    assert [dh.d1, dh.a2, dh.a3, dh.d4, dh.d5, dh.d6] == [
        0.1625,
        -0.425,
        -0.3922,
        0.1333,
        0.0997,
        0.0996,
    ]


def test_fk_matches_independent_model() -> None:
    rng = np.random.default_rng(1)
    q = rng.uniform(-2 * np.pi, 2 * np.pi, size=(500, 6))
    t = KIN.fk(q)
    for qi, ti in zip(q, t, strict=True):
        np.testing.assert_allclose(ti, oracle_fk(qi), atol=1e-12)


def test_fk_single_vector_shape() -> None:
    assert KIN.fk(np.zeros(6)).shape == (4, 4)


joint_vectors = arrays(np.float64, (6,), elements=st.floats(-np.pi, np.pi, allow_nan=False))


@given(st.lists(joint_vectors, min_size=50, max_size=50))
def test_fk_of_ik_is_exact_for_every_solution(qs: list[np.ndarray]) -> None:
    # 200 examples x 50 targets = 10,000 random reachable targets under the CI profile.
    q = np.array(qs)
    targets = np.array([oracle_fk(qi) for qi in q])
    sols = KIN.ik(targets)
    assert sols.count().min() >= 1
    lower, upper = np.array(ROBOT.arm.lower), np.array(ROBOT.arm.upper)
    for t, qk, vk in zip(targets, sols.q, sols.valid, strict=True):
        for s in np.flatnonzero(vk):
            assert np.all(qk[s] >= lower) and np.all(qk[s] <= upper)
            back = oracle_fk(qk[s])
            assert np.abs(back[:3, 3] - t[:3, 3]).max() <= 1e-9
            assert np.abs(back[:3, :3] - t[:3, :3]).max() <= 1e-9


def test_configurations_where_branches_meet_are_solved_exactly() -> None:
    # Joint angles drawn from values where IK branches meet or the closed form is at its
    # worst (0, pi/2, pi, and tiny offsets from them): the batch kernel hands these targets
    # to the scalar path, which must still find the configuration's pose, exactly.
    special = np.array([0.0, np.pi, -np.pi, np.pi / 2, -np.pi / 2, 1e-9, -1e-9, 1e-7, 0.3, -2.0])
    rng = np.random.default_rng(7)
    q = special[rng.integers(0, len(special), size=(1500, 6))]
    targets = np.array([oracle_fk(qi) for qi in q])
    sols = KIN.ik(targets)
    assert sols.count().min() >= 1
    assert np.isfinite(sols.q).all()
    for t, qk, vk in zip(targets, sols.q, sols.valid, strict=True):
        for s in np.flatnonzero(vk):
            back = oracle_fk(qk[s])
            assert np.abs(back[:3, 3] - t[:3, 3]).max() <= 1e-9
            assert np.abs(back[:3, :3] - t[:3, :3]).max() <= 1e-9


def test_a_target_gets_the_same_answer_alone_or_in_any_batch() -> None:
    rng = np.random.default_rng(11)
    targets = KIN.fk(rng.uniform(-np.pi, np.pi, size=(67, 6)))
    whole = KIN.ik(targets)
    for k in (0, 7, 8, 66):
        alone = KIN.ik(targets[k])
        np.testing.assert_array_equal(alone.q[0], whole.q[k])
        np.testing.assert_array_equal(alone.valid[0], whole.valid[k])
    part = KIN.ik(targets[3:60])
    np.testing.assert_array_equal(part.q, whole.q[3:60])


def test_generic_configuration_has_eight_solutions() -> None:
    q = np.array([0.4, -1.1, 1.3, -0.9, 1.2, 0.3])
    sols = KIN.ik(oracle_fk(q))
    assert sols.count()[0] == 8
    # The configuration we started from is among them.
    diffs = np.abs((sols.q[0] - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
    assert diffs.min() < 1e-9


@pytest.mark.parametrize(
    ("q", "expected"),
    [
        # Wrist singular (q5 = 0) on this shoulder branch: its two wrist branches coincide (2
        # elbow solutions, q6 fixed at 0), while the other shoulder branch is regular (4): 6.
        (np.array([0.4, -1.1, 1.3, -0.9, 0.0, 0.3]), 6),
        # Elbow stretched (q3 = 0): the target lies on the workspace boundary, which only the
        # original shoulder/wrist branch reaches, and its elbow branches coincide: 1.
        (np.array([0.4, -1.1, 0.0, -0.9, 1.2, 0.3]), 1),
    ],
)
def test_singular_configurations_give_finite_solutions(q: np.ndarray, expected: int) -> None:
    sols = KIN.ik(oracle_fk(q))
    assert np.isfinite(sols.q).all()
    assert sols.count()[0] == expected
    for s in np.flatnonzero(sols.valid[0]):
        np.testing.assert_allclose(oracle_fk(sols.q[0, s]), oracle_fk(q), atol=1e-9)


def test_shoulder_singularity_has_no_nan() -> None:
    # Wrist centre on the base z axis: no shoulder angle satisfies the d4 offset exactly.
    t = np.eye(4)
    t[:3, 3] = [0.0, 0.0, 0.6]
    t[:3, 2] = [0.0, 0.0, 1.0]
    sols = KIN.ik(t)
    assert np.isfinite(sols.q).all()


def test_unreachable_and_nonfinite_targets_have_no_solution() -> None:
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]
    bad = np.full((4, 4), np.nan)
    sols = KIN.ik(np.stack([far, bad]))
    assert sols.count().tolist() == [0, 0]
    assert np.isfinite(sols.q).all()


def test_joint_limits_exclude_solutions() -> None:
    from tableclear.robot.model import ArmSpec

    narrow = ArmSpec.model_validate(
        {**ROBOT.arm.model_dump(), "lower": (-0.5,) * 6, "upper": (0.5,) * 6, "home": (0.0,) * 6}
    )
    q = np.array([0.4, -1.1, 1.3, -0.9, 1.2, 0.3])
    assert ArmKinematics(narrow).ik(oracle_fk(q)).count()[0] == 0


def test_ik_into_reused_outputs_matches_fresh_outputs() -> None:
    rng = np.random.default_rng(3)
    a = KIN.fk(rng.uniform(-np.pi, np.pi, size=(300, 6)))
    b = KIN.fk(rng.uniform(-np.pi, np.pi, size=(300, 6)))
    b[::7, 0, 3] = 5.0  # unreachable targets: their slots must be cleared, not left stale
    out = KIN.ik(a)
    again = KIN.ik(b, out=out)
    assert again is out
    fresh = KIN.ik(b)
    np.testing.assert_array_equal(out.valid, fresh.valid)
    np.testing.assert_array_equal(out.q, fresh.q)
    with pytest.raises(UserInputError, match="out holds 300 targets"):
        KIN.ik(a[:10], out=out)


def test_every_vector_unit_gives_the_same_bits_and_the_scalar_inverse_the_same_solutions() -> None:
    from tableclear import _core

    rng = np.random.default_rng(5)
    t = KIN.fk(rng.uniform(-np.pi, np.pi, size=(501, 6)))
    args = (KIN._dh, t, KIN.lower, KIN.upper, KIN.tol)
    isas = _core.ik_isas()
    assert isas[-2:] == ["baseline", "scalar"]
    q, valid = _core.ur_ik(*args)
    for isa in isas[:-1]:
        qi, vi = _core.ur_ik(*args, isa=isa)
        np.testing.assert_array_equal(qi, q)
        np.testing.assert_array_equal(vi, valid)
    qs, vs = _core.ur_ik(*args, isa="scalar")
    np.testing.assert_array_equal(vs, valid)
    assert np.abs(np.angle(np.exp(1j * (qs - q)))).max() < 1e-9
    with pytest.raises(ValueError, match="unknown"):
        _core.ur_ik(*args, isa="avx9000")
