//! Tests of the motion check on URDF chains: the chain displacement bound (with a prismatic
//! joint and points near the driving axis) and the UR5e written as a chain.

use super::bound::chain_rho;
use super::*;
use crate::collision::arm::tests::{random_chain, ur_chain, ur_link};
use crate::collision::arm::{joints, LinkChain};
use crate::collision::shapes::sub;
use crate::kinematics::{lcg, UrDh};

/// The max over a dense sampling of `qa -> qb` of the world displacement of `pts` (fixed in
/// `frame`) from `qa`, and of the displacement seen from frame `near`, each divided by the
/// fraction `t` of the segment; with `t` = 1/40 .. 1 (the bound is linear in `t`).
fn sampled(
    c: &LinkChain,
    frame: usize,
    near: usize,
    pts: &[Vec3],
    qa: &Joints,
    qb: &Joints,
) -> Vec<(f64, f64, f64)> {
    let f0 = c.frames(qa);
    let inv0 = invert(&f0[near]);
    let mut out = Vec::new();
    for k in 1..=40 {
        let t = k as f64 / 40.0;
        let q: Joints = std::array::from_fn(|i| qa[i] + t * (qb[i] - qa[i]));
        let f = c.frames(&q);
        let inv = invert(&f[near]);
        for &p in pts {
            let (w0, w1) = (apply(&f0[frame], p), apply(&f[frame], p));
            let (r0, r1) = (apply(&inv0, w0), apply(&inv, w1));
            out.push((t, norm3(sub(w1, w0)), norm3(sub(r1, r0))));
        }
    }
    out
}

#[test]
fn chain_displacement_bound_holds_on_random_chains_and_segments() {
    let mut s = 17u64;
    let mut tight = 0usize;
    for _ in 0..600 {
        let c = random_chain(&mut s);
        let dof = c.dof();
        let mut u = || lcg(&mut s);
        let frame = (u() * (dof + 1) as f64) as usize % (dof + 1);
        let near = (u() * (frame as f64 + 1.0)) as usize % (frame + 1);
        let mut pts: Vec<Vec3> = (0..3)
            .map(|_| std::array::from_fn(|_| (u() - 0.5) * 0.4))
            .collect();
        // A point near the axis of the joint driving the frame (the exact tightening).
        if frame > 0 {
            let ax = c.axis(frame - 1);
            let h = (u() - 0.5) * 0.3;
            let mut p: Vec3 = std::array::from_fn(|j| h * ax[j] + (u() - 0.5) * 0.01);
            if frame == dof {
                p = apply(&invert(c.tip()), p);
            }
            pts.push(p);
        }
        let qa: Joints = joints(&(0..dof).map(|_| (u() - 0.5) * 6.0).collect::<Vec<_>>());
        let qb: Joints = joints(
            &(0..dof)
                .map(|i| {
                    if c.is_prismatic(i) {
                        (u() - 0.5) * 0.6
                    } else {
                        qa[i] + (u() - 0.5) * 3.0
                    }
                })
                .collect::<Vec<_>>(),
        );
        let rh = chain_rho(&c, frame, &pts, &qa, &qb);
        let dq: Joints = std::array::from_fn(|i| (qb[i] - qa[i]).abs());
        let d: f64 = (0..dof).map(|k| dq[k] * rh[k]).sum();
        let d_rel: f64 = (near..dof).map(|k| dq[k] * rh[k]).sum();
        assert!(rh[frame.min(dof)..].iter().all(|&x| x == 0.0));
        // Bodies are convex hulls of their vertices: check an interior point too.
        let w = [0.2, 0.5, 0.3];
        let hull: Vec<Vec3> = pts
            .iter()
            .copied()
            .chain([std::array::from_fn(|j| {
                w[0] * pts[0][j] + w[1] * pts[1][j] + w[2] * pts[2][j]
            })])
            .collect();
        for (t, dw, dr) in sampled(&c, frame, near, &hull, &qa, &qb) {
            assert!(dw <= t * d + 1e-12, "{dw} > {t} * {d}");
            assert!(dr <= t * d_rel + 1e-12, "{dr} > {t} * {d_rel}");
            if dw > 0.5 * t * d {
                tight += 1;
            }
        }
    }
    // The bound is not vacuous: many samples move more than half of it.
    assert!(tight > 1000, "{tight}");
}

#[test]
fn chain_bound_is_zero_on_the_flange_axis_under_the_last_joint() {
    // The UR5e as a chain: points on the flange z axis do not move when only joint 6 turns.
    let c = ur_chain(&UrDh::UR5E);
    let z = joints(&[0.0; 6]);
    let r = chain_rho(&c, 6, &[[0.0, 0.0, -0.1], [0.0, 0.0, 0.09]], &z, &z);
    assert!(r[5].abs() < 1e-15);
    assert!(r[..5].iter().all(|&x| x > 0.0));
}

#[test]
fn ur5e_as_a_chain_gives_the_dh_verdicts_on_random_legs() {
    // Capsules in DH frames 2, 3 and 6 and the same capsules mapped into the chain's link
    // frames (DH frame i = chain frame i * link i - 1): the two robots bisect with different
    // bounds, so only a pair decided at different samples may differ, rarely.
    let dh = UrDh::UR5E;
    let dh_bodies = [
        (2, [0.425, 0.0, 0.138], [0.0, 0.0, 0.138], 0.06),
        (3, [0.3922, 0.0, 0.007], [0.0, 0.0, 0.007], 0.05),
        (6, [0.0, 0.0, 0.0], [0.0, 0.0, 0.15], 0.04),
    ];
    let body = |(frame, a, b, radius): (usize, Vec3, Vec3, f64), chain: bool| {
        let (a, b) = if chain && (1..6).contains(&frame) {
            let l = ur_link(&dh, frame - 1);
            (apply(&l, a), apply(&l, b))
        } else {
            (a, b)
        };
        Body {
            frame,
            a,
            b,
            radius,
            vs_base: false,
        }
    };
    let make = |arm: ArmModel, chain: bool| Robot {
        arm,
        open: dh_bodies.iter().map(|&b| body(b, chain)).collect(),
        self_pairs: vec![],
        t_arm_basebox: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, -5.0],
        ],
        base_half: [0.1; 3],
    };
    let (r_dh, r_ch) = (
        make(ArmModel::Ur(dh), false),
        make(ArmModel::Chain(ur_chain(&dh)), true),
    );
    let mut s = 21u64;
    let mut u = || lcg(&mut s);
    let objects: Vec<Obstacle> = (0..30)
        .map(|k| {
            let mut t = crate::collision::arm::tests::random_rigid(&mut u, 0.7);
            t[2][3] = t[2][3].abs();
            let shape = if k % 2 == 0 {
                Shape::Box {
                    half: [0.03 + 0.05 * u(), 0.03 + 0.05 * u(), 0.03 + 0.05 * u()],
                }
            } else {
                Shape::Cylinder {
                    radius: 0.02 + 0.04 * u(),
                    half_height: 0.03 + 0.05 * u(),
                }
            };
            Obstacle {
                t_world: t,
                shape,
                margin: 0.01,
            }
        })
        .collect();
    let scene = Scene {
        fixed: &[],
        objects: &objects,
    };
    let id = [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ];
    let (mut same, mut hits) = (0, 0);
    let mut sc = Scratch::default();
    for _ in 0..300 {
        let qa: [f64; 6] = std::array::from_fn(|_| (u() - 0.5) * 6.0);
        let qb: [f64; 6] = std::array::from_fn(|i| qa[i] + (u() - 0.5) * 2.0);
        let leg = Leg {
            qa: joints(&qa),
            qb: joints(&qb),
            mode: LegMode::Open,
        };
        let a = check_segment(&r_dh, &scene, &id, &leg, &[], None, 0.01, false, &mut sc);
        let b = check_segment(&r_ch, &scene, &id, &leg, &[], None, 0.01, false, &mut sc);
        same += usize::from(a.hits == b.hits);
        hits += a.hits.iter().filter(|&&h| h).count();
    }
    assert!(hits > 100, "{hits}");
    assert!(same >= 295, "{same} / 300");
}
