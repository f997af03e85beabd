//! Forward and closed-form inverse kinematics of Universal Robots arms (UR3e/UR5e/UR10e...).
//!
//! All UR arms share one Denavit-Hartenberg structure (standard DH, `T_i = Rz(q_i) Tz(d_i)
//! Tx(a_i) Rx(alpha_i)` with `alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]`); only the six lengths
//! `d1, a2, a3, d4, d5, d6` differ. Frame 0 is UR's DH base frame, frame 6 the tool flange.
//!
//! The inverse follows the classic geometric decomposition of the UR wrist (the shoulder
//! angle from the wrist-centre offset `d4`, the wrist angle from the first joint's axis seen
//! in the flange frame, then a planar two-link elbow). It is derived in `docs/kinematics.md`.
//! Every candidate is re-checked with the forward model before it is returned.

use std::f64::consts::PI;

pub mod batch;
mod lanes;
pub mod numeric;
mod polish;

use polish::polish;

pub use batch::{inverse_batch_par, inverse_batch_par_uninit, Isa};

/// A rigid transform as a row-major 3x4 matrix `[R | p]`.
pub type Affine = [[f64; 4]; 3];

/// UR DH lengths in metres: `[d1, a2, a3, d4, d5, d6]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UrDh {
    pub d1: f64,
    pub a2: f64,
    pub a3: f64,
    pub d4: f64,
    pub d5: f64,
    pub d6: f64,
}

impl UrDh {
    /// UR5e, from Universal Robots' published DH table
    /// ("DH parameters for calculations of kinematics and dynamics", universal-robots.com).
    pub const UR5E: UrDh = UrDh {
        d1: 0.1625,
        a2: -0.425,
        a3: -0.3922,
        d4: 0.1333,
        d5: 0.0997,
        d6: 0.0996,
    };

    pub fn from_slice(v: &[f64]) -> UrDh {
        UrDh {
            d1: v[0],
            a2: v[1],
            a3: v[2],
            d4: v[3],
            d5: v[4],
            d6: v[5],
        }
    }
}

/// Options of the inverse: joint limits and the residual accepted by the FK re-check.
#[derive(Clone, Copy, Debug)]
pub struct IkOptions {
    pub lower: [f64; 6],
    pub upper: [f64; 6],
    /// Largest accepted position error (m) and rotation-matrix entry error (~rad).
    pub tol: f64,
    /// Value given to q6 when the wrist is singular (q5 = 0 or pi) and q6 is free.
    pub q6_free: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            lower: [-2.0 * PI; 6],
            upper: [2.0 * PI; 6],
            tol: 1e-9,
            q6_free: 0.0,
        }
    }
}

/// Solutions with a residual above this fraction of the tolerance are polished, so that what
/// is returned meets the tolerance with a margin under anyone's forward model.
const POLISH_BELOW: f64 = 0.01;

/// How far outside [-1, 1] a cosine may fall from rounding and still be taken as +-1.
/// Generous: clamping is harmless because every candidate is re-checked with FK.
const ACOS_SLACK: f64 = 1e-7;

/// Number of analytic branches: shoulder (2) x wrist (2) x elbow (2).
pub const MAX_SOLUTIONS: usize = 8;

const IDENTITY: Affine = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
];

/// Product of two rigid transforms.
#[inline]
pub(crate) fn mul(a: &Affine, b: &Affine) -> Affine {
    let mut c = [[0.0; 4]; 3];
    for i in 0..3 {
        for j in 0..4 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
        c[i][3] += a[i][3];
    }
    c
}

#[inline]
fn inverse(a: &Affine) -> Affine {
    let mut r = [[0.0; 4]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = a[j][i];
        }
        r[i][3] = -(r[i][0] * a[0][3] + r[i][1] * a[1][3] + r[i][2] * a[2][3]);
    }
    r
}

/// One standard-DH link transform `Rz(theta) Tz(d) Tx(a) Rx(alpha)` with alpha in {0, +-pi/2}
/// given as (cos alpha, sin alpha) = (ca, sa).
#[inline]
fn dh(theta: f64, d: f64, a: f64, ca: f64, sa: f64) -> Affine {
    let (st, ct) = theta.sin_cos();
    [
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
    ]
}

#[inline]
fn link(i: usize, theta: f64, p: &UrDh) -> Affine {
    match i {
        0 => dh(theta, p.d1, 0.0, 0.0, 1.0),
        1 => dh(theta, 0.0, p.a2, 1.0, 0.0),
        2 => dh(theta, 0.0, p.a3, 1.0, 0.0),
        3 => dh(theta, p.d4, 0.0, 0.0, 1.0),
        4 => dh(theta, p.d5, 0.0, 0.0, -1.0),
        _ => dh(theta, p.d6, 0.0, 1.0, 0.0),
    }
}

/// A (sin, cos) pair.
#[derive(Clone, Copy)]
struct Sc {
    s: f64,
    c: f64,
}

#[inline]
fn sc(angle: f64) -> Sc {
    let (s, c) = angle.sin_cos();
    Sc { s, c }
}

/// The (sin, cos) of `atan2(y, x)`, without evaluating either function.
#[inline]
fn sc_of(y: f64, x: f64) -> Sc {
    let r = (x * x + y * y).sqrt();
    if r > 0.0 {
        Sc { s: y / r, c: x / r }
    } else {
        Sc { s: 0.0, c: 1.0 }
    }
}

/// T01 = Rz(q1) Tz(d1) Rx(pi/2).
#[inline]
fn shoulder(q1: Sc, p: &UrDh) -> Affine {
    [
        [q1.c, 0.0, q1.s, 0.0],
        [q1.s, 0.0, -q1.c, 0.0],
        [0.0, 1.0, 0.0, p.d1],
    ]
}

/// T46 = Rz(q5) Tz(d5) Rx(-pi/2) Rz(q6) Tz(d6).
#[inline]
fn wrist(q5: Sc, q6: Sc, p: &UrDh) -> Affine {
    [
        [q5.c * q6.c, -q5.c * q6.s, -q5.s, -p.d6 * q5.s],
        [q5.s * q6.c, -q5.s * q6.s, q5.c, p.d6 * q5.c],
        [-q6.s, -q6.c, 0.0, p.d5],
    ]
}

/// Closed-form T06 = T01 T14 T46, where T14 is the planar chain of joints 2-4 about z1.
#[inline]
fn forward_sc(q1: Sc, q2: Sc, q23: Sc, q234: Sc, q5: Sc, q6: Sc, p: &UrDh) -> Affine {
    let t14 = [
        [q234.c, 0.0, q234.s, p.a2 * q2.c + p.a3 * q23.c],
        [q234.s, 0.0, -q234.c, p.a2 * q2.s + p.a3 * q23.s],
        [0.0, 1.0, 0.0, p.d4],
    ];
    mul(&mul(&shoulder(q1, p), &t14), &wrist(q5, q6, p))
}

/// Pose of the flange (frame 6) in the DH base frame (frame 0).
pub fn forward(q: &[f64; 6], p: &UrDh) -> Affine {
    let q23 = q[1] + q[2];
    forward_sc(
        sc(q[0]),
        sc(q[1]),
        sc(q23),
        sc(q23 + q[3]),
        sc(q[4]),
        sc(q[5]),
        p,
    )
}

/// Pose of the flange by chaining the six standard-DH link matrices (the textbook model;
/// kept to cross-check the closed form).
pub fn forward_chain(q: &[f64; 6], p: &UrDh) -> Affine {
    let mut t = IDENTITY;
    for (i, &qi) in q.iter().enumerate() {
        t = mul(&t, &link(i, qi, p));
    }
    t
}

/// Largest entry-wise difference of rotation and of translation between two poses.
#[inline]
pub fn pose_error(a: &Affine, b: &Affine) -> (f64, f64) {
    let mut rot = 0.0f64;
    let mut pos = 0.0f64;
    for i in 0..3 {
        for j in 0..3 {
            rot = rot.max((a[i][j] - b[i][j]).abs());
        }
        pos = pos.max((a[i][3] - b[i][3]).abs());
    }
    (pos, rot)
}

/// `acos` that accepts rounding just outside [-1, 1] and refuses anything beyond it.
#[inline]
fn acos_tol(x: f64) -> Option<f64> {
    if !x.is_finite() || x.abs() > 1.0 + ACOS_SLACK {
        None
    } else {
        Some(x.clamp(-1.0, 1.0).acos())
    }
}

/// Wrap an angle into (-pi, pi], then shift by 2 pi if needed to land within `[lo, hi]`.
/// The representative nearest zero is preferred, so results are deterministic.
#[inline]
fn fit_limits(angle: f64, lo: f64, hi: f64) -> Option<f64> {
    // Angles here are sums of a few atan2/acos values, so a couple of shifts suffice and are
    // much cheaper than fmod in this hot loop.
    let mut a = angle;
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    [a, a - 2.0 * PI, a + 2.0 * PI]
        .into_iter()
        .find(|&cand| cand >= lo && cand <= hi)
}

/// All analytic IK branches for a flange pose `t06` in the DH base frame.
///
/// Slot `k` of the returned array holds branch `k` (bit 2 = shoulder, bit 1 = wrist, bit 0 =
/// elbow); `None` when that branch does not exist, violates a joint limit, fails the FK
/// re-check, or repeats an earlier branch (which happens only at singularities).
pub fn inverse_all(t06: &Affine, p: &UrDh, opt: &IkOptions) -> [Option<[f64; 6]>; MAX_SOLUTIONS] {
    let mut out = [None; MAX_SOLUTIONS];
    // Wrist centre (origin of frame 5): back off d6 along the flange z axis.
    let p05x = t06[0][3] - p.d6 * t06[0][2];
    let p05y = t06[1][3] - p.d6 * t06[1][2];
    let r = p05x.hypot(p05y);
    if r < 1e-12 {
        return out;
    }
    let psi = p05y.atan2(p05x);
    let Some(phi) = acos_tol(p.d4 / r) else {
        return out;
    };
    // sin/cos of q1 = psi + pi/2 +- phi by the sum formulas (cos phi = d4 / r).
    let (sp, cp) = (p05y / r, p05x / r);
    let (sf, cf) = (
        (1.0 - (p.d4 / r).powi(2)).max(0.0).sqrt(),
        (p.d4 / r).clamp(-1.0, 1.0),
    );
    for (si, s_sign) in [1.0, -1.0].into_iter().enumerate() {
        let q1 = psi + PI / 2.0 + s_sign * phi;
        // sin(psi + s phi) and cos(psi + s phi); adding pi/2 maps (s, c) to (c, -s).
        let (ss, cs) = (sp * cf + s_sign * cp * sf, cp * cf - s_sign * sp * sf);
        let sc1 = Sc { s: cs, c: -ss };
        let t16 = mul(&inverse(&shoulder(sc1, p)), t06);
        // The joint-1 axis z1 seen in the flange frame is (s5 c6, -s5 s6, c5): row 2 of R16.
        // atan2 keeps q5's digits near 0 and pi, where acos(c5) would lose half of them.
        let s5abs = (t16[2][0] * t16[2][0] + t16[2][1] * t16[2][1]).sqrt();
        let q5abs = s5abs.atan2(t16[2][2]);
        let sc5abs = sc_of(s5abs, t16[2][2]);
        // The second wrist branch (q5 -> -q5) has q6 + pi and q2 + q3 + q4 + pi: reuse them.
        let mut first: Option<((f64, Sc), (f64, Sc))> = None;
        for (wi, w_sign) in [1.0, -1.0].into_iter().enumerate() {
            let q5 = w_sign * q5abs;
            let sc5 = Sc {
                s: w_sign * sc5abs.s,
                c: sc5abs.c,
            };
            let s5 = sc5.s;
            let mut pair = [None, None];
            if s5.abs() >= 1e-10 {
                let (w6, w234) = match first {
                    Some((a6, a234)) => (half_turn(a6), Some(half_turn(a234))),
                    None => {
                        let (y6, x6) = (-t16[2][1] / s5, t16[2][0] / s5);
                        ((y6.atan2(x6), sc_of(y6, x6)), None)
                    }
                };
                let (res, used234) = solve_elbow(t06, &t16, (q1, sc1), (q5, sc5), w6, w234, p, opt);
                pair = res;
                first = Some((w6, used234));
            }
            if s5.abs() < 1e-6 {
                // (Nearly) singular wrist: q6 is free or ill-conditioned, so also try the exact
                // singular configuration with a q6 that keeps the elbow in reach.
                let q5s = if q5.cos() > 0.0 { 0.0 } else { w_sign * PI };
                let q6s = singular_wrist_q6(&t16, q5s, p, opt.q6_free);
                let (alt, _) = solve_elbow(
                    t06,
                    &t16,
                    (q1, sc1),
                    (q5s, sc(q5s)),
                    (q6s, sc(q6s)),
                    None,
                    p,
                    opt,
                );
                for e in 0..2 {
                    pair[e] = pair[e].or(alt[e]);
                }
            }
            for (ei, sol) in pair.into_iter().enumerate() {
                let Some(q) = sol else { continue };
                let dup = out
                    .iter()
                    .flatten()
                    .any(|o: &[f64; 6]| o.iter().zip(q.iter()).all(|(a, b)| angle_close(*a, *b)));
                if !dup {
                    out[si * 4 + wi * 2 + ei] = Some(q);
                }
            }
        }
    }
    out
}

/// An angle turned by half a turn, with its (sin, cos).
#[inline]
fn half_turn((a, s): (f64, Sc)) -> (f64, Sc) {
    (a + PI, Sc { s: -s.s, c: -s.c })
}

/// The two elbow branches for given q1, q5 and q6, fitted to the limits and FK-checked;
/// also returns the q2 + q3 + q4 used (`q234`, computed unless given).
#[allow(clippy::too_many_arguments)]
fn solve_elbow(
    t06: &Affine,
    t16: &Affine,
    (q1, sc1): (f64, Sc),
    (q5, sc5): (f64, Sc),
    (q6, sc6): (f64, Sc),
    q234: Option<(f64, Sc)>,
    p: &UrDh,
    opt: &IkOptions,
) -> ([Option<[f64; 6]>; 2], (f64, Sc)) {
    let mut out = [None, None];
    // T14 = T16 T46^-1: a planar 2R chain (joints 2, 3) plus the wrist-1 angle.
    let t46 = wrist(sc5, sc6, p);
    let t14 = mul(t16, &inverse(&t46));
    let (px, py) = (t14[0][3], t14[1][3]);
    let (q234, sc234) =
        q234.unwrap_or_else(|| (t14[1][0].atan2(t14[0][0]), sc_of(t14[1][0], t14[0][0])));
    let c3 = (px * px + py * py - p.a2 * p.a2 - p.a3 * p.a3) / (2.0 * p.a2 * p.a3);
    let Some(q3abs) = acos_tol(c3) else {
        return (out, (q234, sc234));
    };
    // The flange's orientation depends on q1, q2 + q3 + q4, q5 and q6 only, so it is checked
    // once for both elbow branches; their positions differ and are checked each.
    let t04 = mul(
        &shoulder(sc1, p),
        &[
            [sc234.c, 0.0, sc234.s, 0.0],
            [sc234.s, 0.0, -sc234.c, 0.0],
            [0.0, 1.0, 0.0, p.d4],
        ],
    );
    let t06_rot = mul(&t04, &t46);
    let (_, er) = pose_error(&t06_rot, t06);
    let c3r = c3.clamp(-1.0, 1.0);
    let s3abs = (1.0 - c3r * c3r).max(0.0).sqrt();
    let toward_wrist = py.atan2(px);
    let beta = (p.a3 * s3abs).atan2(p.a2 + p.a3 * c3r);
    let (sc_tw, sc_b) = (sc_of(py, px), sc_of(p.a3 * s3abs, p.a2 + p.a3 * c3r));
    for (ei, e_sign) in [1.0, -1.0].into_iter().enumerate() {
        let q3 = e_sign * q3abs;
        let q2 = toward_wrist - e_sign * beta;
        let q4 = q234 - q2 - q3;
        let raw = [q1, q2, q3, q4, q5, q6];
        let mut q = [0.0; 6];
        let fitted = (0..6).all(|j| match fit_limits(raw[j], opt.lower[j], opt.upper[j]) {
            Some(v) => {
                q[j] = v;
                true
            }
            None => false,
        });
        if !fitted {
            continue;
        }
        // Re-check with the forward model. The sines and cosines of the returned angles come
        // from the atan2/acos arguments and the angle-sum formulas, not from sin/cos calls:
        // the same values to rounding, at a fraction of the cost (the tests check the
        // returned angles themselves against an independent forward model).
        // sin/cos of q2 + q3 by the addition formulas, from the trigonometry of q2 and q3.
        // sin/cos of q2 = toward_wrist -+ beta by the difference formulas.
        let (sb, cb) = (e_sign * sc_b.s, sc_b.c);
        let sc2 = Sc {
            s: sc_tw.s * cb - sc_tw.c * sb,
            c: sc_tw.c * cb + sc_tw.s * sb,
        };
        let (s3, c3) = (e_sign * s3abs, c3r);
        let sc23 = Sc {
            s: sc2.s * c3 + sc2.c * s3,
            c: sc2.c * c3 - sc2.s * s3,
        };
        // p06 = T06_rot's translation + R01 (planar offset of joints 2-3 in frame 1).
        let (dx, dy) = (p.a2 * sc2.c + p.a3 * sc23.c, p.a2 * sc2.s + p.a3 * sc23.s);
        let mut ep = 0.0f64;
        for i in 0..3 {
            let v = t06_rot[i][3] + t04_r01(sc1, i, dx, dy);
            ep = ep.max((v - t06[i][3]).abs());
        }
        let err = ep.max(er);
        if err <= POLISH_BELOW * opt.tol {
            out[ei] = Some(q);
        } else if err < 1e-4 {
            // Near a singularity the closed form loses digits (acos near +-1, division by a
            // tiny sin q5); a few damped Newton steps restore full precision.
            out[ei] = polish(q, t06, p, opt).or(if err <= 0.5 * opt.tol { Some(q) } else { None });
        }
    }
    (out, (q234, sc234))
}

/// Row `i` of R01 applied to the in-plane vector (dx, dy, 0) of frame 1.
#[inline]
fn t04_r01(sc1: Sc, i: usize, dx: f64, dy: f64) -> f64 {
    // R01 = [[c1, 0, s1], [s1, 0, -c1], [0, 1, 0]].
    match i {
        0 => sc1.c * dx,
        1 => sc1.s * dx,
        _ => dy,
    }
}

/// q6 for a singular wrist (q5 = 0 or pi), where only q2 + q3 + q4 -+ q6 is determined.
///
/// The free angle also moves the wrist-1 point, so an arbitrary q6 can push the elbow out of
/// reach (e.g. a stretched arm with a singular wrist). We choose the wrist-1 point at the
/// distance from the shoulder that is most comfortable for the elbow, `max(|a2|, |a3|)`
/// clamped to what the wrist offset `d5` allows, which always exists when any solution does.
fn singular_wrist_q6(t16: &Affine, q5: f64, p: &UrDh, fallback: f64) -> f64 {
    let (x, y) = (t16[0][3], t16[1][3]);
    let r = x.hypot(y);
    if r < 1e-12 || p.d5.abs() < 1e-12 {
        return fallback;
    }
    let rho = p.a2.abs().max(p.a3.abs()).clamp((r - p.d5).abs(), r + p.d5);
    let cos_g = ((r * r + p.d5 * p.d5 - rho * rho) / (2.0 * r * p.d5)).clamp(-1.0, 1.0);
    // The wrist-1 point is p16 - d5 * u with u = (sin q234, -cos q234).
    let q234 = y.atan2(x) + cos_g.acos() + PI / 2.0;
    let heading = t16[1][0].atan2(t16[0][0]);
    if q5.cos() > 0.0 {
        heading - q234 // R16 = Rz(q234 + q6)
    } else {
        q234 - (heading - PI) // R16 = Rz(q234 - q6) diag(-1, 1, -1)
    }
}

/// Equal as angles (modulo 2 pi); inputs are already within a few turns of each other.
#[inline]
fn angle_close(a: f64, b: f64) -> bool {
    let d = (a - b).abs();
    d < 1e-7 || (d - 2.0 * PI).abs() < 1e-7 || (d - 4.0 * PI).abs() < 1e-7
}

/// Read a row-major 4x4 homogeneous matrix (16 values) into an `Affine`.
pub fn affine_from_4x4(v: &[f64]) -> Affine {
    [
        [v[0], v[1], v[2], v[3]],
        [v[4], v[5], v[6], v[7]],
        [v[8], v[9], v[10], v[11]],
    ]
}

/// A seeded uniform draw in [0, 1) for the tests of this module and its children (Knuth's
/// MMIX linear congruential generator, top 53 bits).
#[cfg(test)]
pub(crate) fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64) / ((1u64 << 53) as f64)
}

#[cfg(test)]
mod tests;
