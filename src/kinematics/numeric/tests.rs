//! The numerical IK against the UR closed form and on the Panda.

use super::*;
use crate::kinematics::{forward, lcg, UrDh};
use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

/// The Franka Panda (franka_description, Apache-2.0): link0 to the hand TCP.
pub(crate) fn panda() -> Chain {
    let o = [
        ([0.0, 0.0, 0.333], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
        ([0.0, -0.316, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([0.0825, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([-0.0825, 0.384, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([0.088, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    ];
    let origins: Vec<Affine> = o.iter().map(|(x, r)| from_xyz_rpy(*x, *r)).collect();
    let tip = mul(
        &from_xyz_rpy([0.0, 0.0, 0.107], [0.0, 0.0, -PI / 4.0]),
        &from_xyz_rpy([0.0, 0.0, 0.1034], [0.0; 3]),
    );
    Chain::new(
        &origins,
        &[[0.0, 0.0, 1.0]; 7],
        &[JointKind::Revolute; 7],
        &tip,
        &[
            -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
        ],
        &[2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    )
    .unwrap()
}

/// The UR5e as standard DH links, each `Rz(q) Tz(d) Tx(a) Rx(alpha)`: the origin of joint
/// i+1 is `Tz(d_i) Tx(a_i) Rx(alpha_i)`.
fn ur5e_dh_chain() -> Chain {
    let p = UrDh::UR5E;
    let d = [p.d1, 0.0, 0.0, p.d4, p.d5, p.d6];
    let a = [0.0, p.a2, p.a3, 0.0, 0.0, 0.0];
    let al = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let link = |i: usize| from_xyz_rpy([a[i], 0.0, d[i]], [al[i], 0.0, 0.0]);
    let mut origins = vec![IDENTITY];
    for i in 0..5 {
        origins.push(link(i));
    }
    Chain::new(
        &origins,
        &[[0.0, 0.0, 1.0]; 6],
        &[JointKind::Revolute; 6],
        &link(5),
        &[-2.0 * PI; 6],
        &[2.0 * PI; 6],
    )
    .unwrap()
}

#[test]
fn numeric_fk_matches_ur_closed_form() {
    let c = ur5e_dh_chain();
    let mut s = 7u64;
    for _ in 0..200 {
        let q: [f64; 6] = std::array::from_fn(|_| (lcg(&mut s) - 0.5) * 4.0 * PI);
        let a = c.fk(&q);
        let b = forward(&q, &UrDh::UR5E);
        for i in 0..3 {
            for j in 0..4 {
                assert!((a[i][j] - b[i][j]).abs() < 1e-12, "{a:?} {b:?}");
            }
        }
    }
}

#[test]
fn numeric_axis_alignment_keeps_fk() {
    // A joint about -y equals one about +y turned the other way.
    let o = [from_xyz_rpy([0.1, 0.2, 0.3], [0.3, -0.2, 0.1]); 6];
    let tip = from_xyz_rpy([0.0, 0.0, 0.1], [0.0; 3]);
    let lim = ([-PI; 6], [PI; 6]);
    let axes = [
        [0.0, -1.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 0.0, -1.0],
        [0.6, 0.0, 0.8],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let c = Chain::new(&o, &axes, &[JointKind::Revolute; 6], &tip, &lim.0, &lim.1).unwrap();
    let q = [0.3, -0.5, 0.7, 1.1, -0.2, 0.4];
    // Reference: origin * rotation(axis, q), Rodrigues.
    let rot = |a: [f64; 3], t: f64| -> Affine {
        let (s, c) = t.sin_cos();
        let v = 1.0 - c;
        [
            [
                c + a[0] * a[0] * v,
                a[0] * a[1] * v - a[2] * s,
                a[0] * a[2] * v + a[1] * s,
                0.0,
            ],
            [
                a[1] * a[0] * v + a[2] * s,
                c + a[1] * a[1] * v,
                a[1] * a[2] * v - a[0] * s,
                0.0,
            ],
            [
                a[2] * a[0] * v - a[1] * s,
                a[2] * a[1] * v + a[0] * s,
                c + a[2] * a[2] * v,
                0.0,
            ],
        ]
    };
    let mut m = IDENTITY;
    for i in 0..6 {
        m = mul(&mul(&m, &o[i]), &rot(axes[i], q[i]));
    }
    m = mul(&m, &tip);
    let f = c.fk(&q);
    for i in 0..3 {
        for j in 0..4 {
            assert!((m[i][j] - f[i][j]).abs() < 1e-12);
        }
    }
}

#[test]
fn numeric_ik_panda_round_trip() {
    let c = panda();
    let opt = NumericOptions {
        max_solutions: 4,
        ..NumericOptions::default()
    };
    let seeds = c.seeds(opt.table_size);
    let mut s = 11u64;
    let (mut solved, n) = (0, 300);
    for _ in 0..n {
        let q: Vec<f64> = (0..7)
            .map(|i| c.lower[i] + lcg(&mut s) * (c.upper[i] - c.lower[i]))
            .collect();
        let t = c.fk(&q);
        let mut out = vec![0.0; 4 * 7];
        let k = c.ik_one(&t, &opt, &seeds, None, &mut Nearest::default(), &mut out);
        if k > 0 {
            solved += 1;
        }
        for j in 0..k {
            let sol = &out[j * 7..j * 7 + 7];
            let (ep, er) = c.pose_error(sol, &t);
            assert!(ep <= 1e-6 && er <= 1e-6);
            for (i, v) in sol.iter().enumerate() {
                assert!(*v >= c.lower[i] && *v <= c.upper[i]);
            }
        }
    }
    assert!(solved as f64 >= 0.98 * n as f64, "{solved} of {n}");
}

#[test]
fn numeric_sin_cos_matches_libm() {
    let mut s = 3u64;
    let mut worst = 0.0f64;
    for i in 0..200_000 {
        let scale = [1.0, 4.0, 40.0, 1e4][i % 4];
        let x = (lcg(&mut s) - 0.5) * 2.0 * scale;
        let (a, b) = frames::sin_cos(x);
        let (c, d) = x.sin_cos();
        worst = worst.max((a - c).abs()).max((b - d).abs());
    }
    assert!(worst < 1e-15, "{worst:e}");
    for x in [0.0, PI / 4.0, PI / 2.0, -PI, 1e6, f64::INFINITY] {
        let (a, b) = frames::sin_cos(x);
        let (c, d) = x.sin_cos();
        assert!(a.to_bits() == c.to_bits() || (a - c).abs() < 1e-15, "{x}");
        assert!(b.is_nan() && d.is_nan() || (b - d).abs() < 1e-15, "{x}");
    }
}

#[test]
fn numeric_rotation_error_near_half_turn() {
    let a = from_xyz_rpy([0.0; 3], [PI - 1e-9, 0.0, 0.0]);
    let w = rotation_error(&a, &IDENTITY);
    assert!(
        (w[0].abs() - (PI - 1e-9)).abs() < 1e-6 && w[1].abs() < 1e-6,
        "{w:?}"
    );
    let b = from_xyz_rpy([0.0; 3], [0.2, 0.3, -0.4]);
    let w = rotation_error(&b, &b);
    assert!(w.iter().all(|x| x.abs() < 1e-15));
}

/// `cargo test --release --lib numeric_profile -- --ignored --nocapture` (TABLE=size):
/// time, seeds and iterations per Panda target from random joints, one solution each.
#[test]
#[ignore]
fn numeric_profile_panda() {
    let c = panda();
    let opt = NumericOptions {
        max_solutions: 1,
        warm_start: false,
        table_size: std::env::var("TABLE").map_or(4096, |v| v.parse().unwrap()),
        ..NumericOptions::default()
    };
    let mut s = 5u64;
    let n = 5000;
    let targets: Vec<Affine> = (0..n)
        .map(|_| {
            let q: Vec<f64> = (0..7)
                .map(|i| c.lower[i] + lcg(&mut s) * (c.upper[i] - c.lower[i]))
                .collect();
            c.fk(&q)
        })
        .collect();
    let t0 = std::time::Instant::now();
    let seeds = c.seeds(opt.table_size);
    let built = t0.elapsed();
    let (mut near, mut out, mut solved) = (Nearest::default(), vec![0.0; 7], 0);
    let before = solve::prof::get();
    let mut el = f64::INFINITY; // the fastest of 5 passes (the machine is shared)
    for pass in 0..5 {
        let t0 = std::time::Instant::now();
        for t in &targets {
            let k = c.ik_one(t, &opt, &seeds, None, &mut near, &mut out);
            solved += usize::from(pass == 0 && k > 0);
        }
        el = el.min(t0.elapsed().as_secs_f64());
    }
    let p = solve::prof::get();
    let per = |i: usize| (p[i] - before[i]) as f64 / (5 * n) as f64;
    println!(
        "table {} built in {built:?}; {:.2} us/target on one thread (best of 5); solved {:.2} %; \
         {:.2} seeds and {:.2} iterations per target",
        opt.table_size,
        el * 1e6 / n as f64,
        solved as f64 * 100.0 / n as f64,
        per(0),
        per(1)
    );
}

#[test]
fn numeric_seed_grid_hands_out_nearest_first_and_is_cached() {
    let c = panda();
    let table = c.seed_table(1024);
    assert!(Arc::ptr_eq(&table, &c.seed_table(1024)));
    let mut near = Nearest::default();
    let mut s = 9u64;
    for far in [false, true] {
        for _ in 0..50 {
            let q: Vec<f64> = (0..7)
                .map(|i| c.lower[i] + lcg(&mut s) * (c.upper[i] - c.lower[i]))
                .collect();
            let mut t = c.fk(&q);
            if far {
                t[0][3] += 10.0; // outside the grid: the rings grow until there are enough
            }
            table.near(&t, 48, &mut near);
            let got: Vec<usize> = (0..48).map_while(|i| near.get(i)).collect();
            assert_eq!(got.len(), 48);
            let d: Vec<f64> = got.iter().map(|&k| table.distance(k, &t)).collect();
            assert!(d.windows(2).all(|w| w[0] <= w[1]), "{d:?}");
            let mut u = got.clone();
            u.sort_unstable();
            u.dedup();
            assert_eq!(u.len(), 48);
        }
    }
    // Every Halton index maps to one table entry.
    let mut h = table.halton.clone();
    h.sort_unstable();
    assert!(h.iter().enumerate().all(|(i, &k)| k as usize == i));
}
