//! Tests of the chain link frames: the tip frame against `Chain::fk`, a hand-computed
//! two-joint chain, and the UR5e DH arm written as a chain.

use super::*;
use crate::kinematics::lcg;
use crate::kinematics::numeric::{Chain, JointKind};

fn translate(p: Vec3) -> Affine {
    [
        [1.0, 0.0, 0.0, p[0]],
        [0.0, 1.0, 0.0, p[1]],
        [0.0, 0.0, 1.0, p[2]],
    ]
}

fn rot_x(a: f64) -> Affine {
    joint([1.0, 0.0, 0.0], false, a)
}

fn close(a: &Affine, b: &Affine, tol: f64) -> bool {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .all(|(x, y)| (x - y).abs() <= tol)
}

/// A random rigid transform: rotation by up to pi about a random axis, translation up to
/// `reach` per coordinate.
pub(crate) fn random_rigid(u: &mut impl FnMut() -> f64, reach: f64) -> Affine {
    let axis = [u() - 0.5, u() - 0.5, u() - 0.5 + 1e-3];
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let mut m = joint(
        [axis[0] / n, axis[1] / n, axis[2] / n],
        false,
        (u() - 0.5) * 6.0,
    );
    for r in &mut m {
        r[3] = (u() - 0.5) * 2.0 * reach;
    }
    m
}

/// A random chain of 6 or 7 joints with one prismatic joint at a random place.
pub(crate) fn random_chain(s: &mut u64) -> LinkChain {
    let mut u = || lcg(s);
    let dof = 6 + (u() * 2.0) as usize % 2;
    let origins: Vec<Affine> = (0..dof).map(|_| random_rigid(&mut u, 0.3)).collect();
    let axes: Vec<Vec3> = (0..dof)
        .map(|_| [u() - 0.5, u() - 0.5, u() - 0.5 + 1e-3])
        .collect();
    let p = (u() * dof as f64) as usize % dof;
    let prismatic: Vec<bool> = (0..dof).map(|i| i == p).collect();
    let tip = random_rigid(&mut u, 0.2);
    LinkChain::new(&origins, &axes, &prismatic, &tip).unwrap()
}

#[test]
fn tip_frame_matches_numeric_chain_fk() {
    let mut s = 11u64;
    for _ in 0..200 {
        let c = random_chain(&mut s);
        let d = c.dof();
        let kinds: Vec<JointKind> = (0..d)
            .map(|i| {
                if c.is_prismatic(i) {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                }
            })
            .collect();
        let origins: Vec<Affine> = (0..d).map(|i| *c.origin(i)).collect();
        let axes: Vec<Vec3> = (0..d).map(|i| c.axis(i)).collect();
        let lim = vec![1.0; d];
        let neg: Vec<f64> = lim.iter().map(|x| -x).collect();
        let chain = Chain::new(&origins, &axes, &kinds, c.tip(), &neg, &lim).unwrap();
        let q: Vec<f64> = (0..d).map(|_| (lcg(&mut s) - 0.5) * 6.0).collect();
        let f = c.frames(&q);
        assert!(close(&f[d], &chain.fk(&q), 1e-12));
    }
}

#[test]
fn two_joint_chain_by_hand() {
    // Joint 0 about z at height 1, joint 1 about y 2 along x, the tip 0.5 along z.
    let origins = [translate([0.0, 0.0, 1.0]), translate([2.0, 0.0, 0.0])];
    let tip = translate([0.0, 0.0, 0.5]);
    let h = std::f64::consts::FRAC_PI_2;
    let c = LinkChain::new(
        &origins,
        &[[0.0, 0.0, 2.0], [0.0, 1.0, 0.0]],
        &[false; 2],
        &tip,
    )
    .unwrap();
    let f = c.frames(&[h, h]);
    assert!(close(&f[0], &IDENTITY, 0.0));
    let f1 = [
        [0.0, -1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 1.0],
    ];
    assert!(close(&f[1], &f1, 1e-15));
    // Rz(90) Ry(90): x -> -z, y -> -x, z -> y; origin (0, 2, 1) plus the tip's (0, 0.5, 0).
    let f2 = [
        [0.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 2.5],
        [-1.0, 0.0, 0.0, 1.0],
    ];
    assert!(close(&f[2], &f2, 1e-15));
    // Joint 1 prismatic along x by 0.3: the origin moves to (0, 2.3, 1.5), no rotation.
    let c = LinkChain::new(
        &origins,
        &[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
        &[false, true],
        &tip,
    )
    .unwrap();
    let f = c.frames(&[h, 0.3]);
    let f2 = [
        [0.0, -1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 2.3],
        [0.0, 0.0, 1.0, 1.5],
    ];
    assert!(close(&f[2], &f2, 1e-15));
}

/// The fixed part `Tz(d_k) Tx(a_k) Rx(alpha_k)` of UR DH link `k` (0-based).
pub(crate) fn ur_link(dh: &UrDh, k: usize) -> Affine {
    let d = [dh.d1, 0.0, 0.0, dh.d4, dh.d5, dh.d6];
    let a = [0.0, dh.a2, dh.a3, 0.0, 0.0, 0.0];
    let alpha = [
        std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
        0.0,
    ];
    mul(&translate([a[k], 0.0, d[k]]), &rot_x(alpha[k]))
}

/// The UR DH arm as a chain: joint k turns about z after the fixed part of DH link k - 1;
/// DH frame i (1..=5) is chain frame i times `ur_link(i - 1)`, frame 6 is the chain's tip.
pub(crate) fn ur_chain(dh: &UrDh) -> LinkChain {
    let origins: Vec<Affine> = (0..6)
        .map(|k| if k == 0 { IDENTITY } else { ur_link(dh, k - 1) })
        .collect();
    LinkChain::new(
        &origins,
        &[[0.0, 0.0, 1.0]; 6],
        &[false; 6],
        &ur_link(dh, 5),
    )
    .unwrap()
}

#[test]
fn ur5e_as_a_chain_has_the_dh_frames() {
    let dh = UrDh::UR5E;
    let (ur, chain) = (ArmModel::Ur(dh), ArmModel::Chain(ur_chain(&dh)));
    assert_eq!(chain.dof(), 6);
    let mut s = 5u64;
    for _ in 0..200 {
        let q: Joints = joints(&std::array::from_fn::<f64, 6, _>(|_| {
            (lcg(&mut s) - 0.5) * 12.0
        }));
        let (fd, fc) = (ur.frames(&q), chain.frames(&q));
        assert!(close(&fd[0], &fc[0], 0.0));
        assert!(close(&fd[6], &fc[6], 1e-12));
        for i in 1..6 {
            assert!(close(&fd[i], &mul(&fc[i], &ur_link(&dh, i - 1)), 1e-12));
        }
    }
}
