//! Tests of the motion check: the displacement bound, the bisection, exclusions and the full
//! mode.

use super::bound::rho;
use super::*;
use crate::collision::arm::joints;
use crate::kinematics::{lcg, UrDh};
use crate::reachability::dh_frames;

const ID: Affine = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
];

fn translate(p: Vec3) -> Affine {
    [
        [1.0, 0.0, 0.0, p[0]],
        [0.0, 1.0, 0.0, p[1]],
        [0.0, 0.0, 1.0, p[2]],
    ]
}

/// A two-capsule robot: a forearm-like link in frame 3 and a tool in frame 6.
fn robot() -> Robot {
    Robot {
        arm: ArmModel::Ur(UrDh::UR5E),
        open: vec![
            Body {
                frame: 3,
                a: [0.3922, 0.0, 0.0],
                b: [0.0, 0.0, 0.0],
                radius: 0.05,
                vs_base: false,
            },
            Body {
                frame: 6,
                a: [0.0, 0.0, 0.0],
                b: [0.0, 0.0, 0.15],
                radius: 0.04,
                vs_base: true,
            },
        ],
        self_pairs: vec![],
        t_arm_basebox: translate([0.0, 0.0, -5.0]),
        base_half: [0.1, 0.1, 0.1],
    }
}

use crate::collision::shapes::sub;

fn points(q: &[f64; 6], r: &Robot) -> Vec<Vec3> {
    let f = r.arm.frames(&joints(q));
    r.open
        .iter()
        .flat_map(|b| [apply(&f[b.frame], b.a), apply(&f[b.frame], b.b)])
        .collect()
}

#[test]
fn displacement_bounds_hold_on_random_bodies_and_segments() {
    // Random points in every frame (off the axes too), random segments: the world
    // displacement after a fraction t of the segment never exceeds t D, and a point's
    // displacement seen from an earlier frame never exceeds t times the self-pair bound.
    let dh = UrDh::UR5E;
    let mut s = 3u64;
    for _ in 0..400 {
        let mut u = || lcg(&mut s);
        let frame = (u() * 7.0) as usize % 7;
        let near = (u() * (frame as f64 + 1.0)) as usize % (frame + 1);
        let pts: Vec<Vec3> = (0..3)
            .map(|_| std::array::from_fn(|_| (u() - 0.5) * 0.4))
            .collect();
        let qa: [f64; 6] = std::array::from_fn(|_| (u() - 0.5) * 6.0);
        let qb: [f64; 6] = std::array::from_fn(|i| qa[i] + (u() - 0.5) * 3.0);
        // Bodies are convex hulls of pts: bound them by their vertices.
        let rh = rho(&dh, frame, &pts);
        let dq: [f64; 6] = std::array::from_fn(|i| (qb[i] - qa[i]).abs());
        let d: f64 = (0..6).map(|k| dq[k] * rh[k]).sum();
        let d_rel: f64 = (near..6).map(|k| dq[k] * rh[k]).sum();
        let w = [0.2, 0.5, 0.3];
        let hull: Vec<Vec3> = pts
            .iter()
            .copied()
            .chain([std::array::from_fn(|j| {
                w[0] * pts[0][j] + w[1] * pts[1][j] + w[2] * pts[2][j]
            })])
            .collect();
        let f0 = dh_frames(&qa, &dh);
        let inv0 = invert(&f0[near]);
        for k in 1..=40 {
            let t = k as f64 / 40.0;
            let q: [f64; 6] = std::array::from_fn(|i| qa[i] + t * (qb[i] - qa[i]));
            let f = dh_frames(&q, &dh);
            let inv = invert(&f[near]);
            for &p in &hull {
                let (w0, w1) = (apply(&f0[frame], p), apply(&f[frame], p));
                assert!(norm3(sub(w1, w0)) <= t * d + 1e-12);
                let (r0, r1) = (apply(&inv0, w0), apply(&inv, w1));
                assert!(norm3(sub(r1, r0)) <= t * d_rel + 1e-12);
            }
        }
    }
}

#[test]
fn drive_joint_axis_distance_is_exact_on_the_flange_axis() {
    // Points on the flange z axis do not move when only joint 6 turns.
    let r = rho(&UrDh::UR5E, 6, &[[0.0, 0.0, -0.1], [0.0, 0.0, 0.09]]);
    assert!(r[5].abs() < 1e-15);
    assert!(r[..5].iter().all(|&x| x > 0.0));
}

#[test]
fn far_obstacle_is_cleared_at_the_root_and_near_one_is_hit() {
    let r = robot();
    let far = Obstacle {
        t_world: translate([5.0, 5.0, 0.0]),
        shape: Shape::Box { half: [0.1; 3] },
        margin: 0.01,
    };
    let q0 = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0];
    let q1 = [0.5, -1.2, 1.3, -1.57, -1.57, 0.0];
    // Place a cylinder exactly at the tool tip halfway along the motion.
    let qm: [f64; 6] = std::array::from_fn(|i| 0.5 * (q0[i] + q1[i]));
    let tip = points(&qm, &r)[3];
    let near = Obstacle {
        t_world: translate(tip),
        shape: Shape::Cylinder {
            radius: 0.02,
            half_height: 0.02,
        },
        margin: 0.0,
    };
    let objects = [far, near];
    let scene = Scene {
        fixed: &[],
        objects: &objects,
    };
    let leg = Leg {
        qa: joints(&q0),
        qb: joints(&q1),
        mode: LegMode::Open,
    };
    let mut s = Scratch::default();
    let v = check_segment(&r, &scene, &ID, &leg, &[], None, 0.01, false, &mut s);
    assert_eq!(v.excluded, Excluded::Free);
    assert_eq!(v.hits, vec![false, true]);
    // Alone, the far obstacle needs the two end points and one midpoint.
    let alone = Scene {
        fixed: &[],
        objects: &objects[..1],
    };
    let v = check_segment(&r, &alone, &ID, &leg, &[], None, 0.01, false, &mut s);
    assert_eq!((v.hits, v.configs), (vec![false], 3));
    // A fixed obstacle excludes.
    let scene = Scene {
        fixed: &objects[1..],
        objects: &objects[..1],
    };
    let v = check_segment(&r, &scene, &ID, &leg, &[], None, 0.01, false, &mut s);
    assert_eq!(v.excluded, Excluded::Fixed);
    assert_eq!(v.hits, vec![false]);
    // In full mode the exclusion is reported and the objects are still checked: the far
    // object alone (no exclusion) and next to the fixed one give the same hits.
    let full = check_segment(&r, &scene, &ID, &leg, &[], None, 0.01, true, &mut s);
    let free = check_segment(&r, &alone, &ID, &leg, &[], None, 0.01, true, &mut s);
    assert_eq!(full.excluded, Excluded::Fixed);
    assert_eq!(free.excluded, Excluded::Free);
    assert_eq!(full.hits, free.hits);
}
