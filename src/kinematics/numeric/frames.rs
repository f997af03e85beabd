//! The chain's frame arithmetic: joints about local z, rotation errors, URDF origins.

use std::f64::consts::PI;

use super::{JointKind, IDENTITY};
use crate::kinematics::Affine;

/// A rotation taking the z axis to the unit vector `a`, as a 3x4 transform without offset.
pub(super) fn align_z(a: [f64; 3]) -> Affine {
    let c = a[2];
    if c < -1.0 + 1e-12 {
        // a = -z: a half turn about x.
        return [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, 0.0],
        ];
    }
    // v = z x a; R = I + [v]x + [v]x^2 / (1 + c).
    let v = [-a[1], a[0], 0.0];
    let k = 1.0 / (1.0 + c);
    let vx = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
    let mut r = IDENTITY;
    for i in 0..3 {
        for j in 0..3 {
            let sq: f64 = (0..3).map(|m| vx[i][m] * vx[m][j]).sum();
            r[i][j] += vx[i][j] + k * sq;
        }
    }
    r
}

pub(super) fn transpose_rot(a: &Affine) -> Affine {
    let mut r = [[0.0; 4]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = a[j][i];
        }
    }
    r
}

/// `m * Rz(q)` (revolute) or `m * Tz(q)` (prismatic), in place.
#[inline(always)]
pub(super) fn apply_joint(m: &mut Affine, kind: JointKind, q: f64) {
    match kind {
        JointKind::Revolute => {
            let (s, c) = sin_cos(q);
            for row in m.iter_mut() {
                let (x, y) = (row[0], row[1]);
                row[0] = c * x + s * y;
                row[1] = c * y - s * x;
            }
        }
        JointKind::Prismatic => {
            for row in m.iter_mut() {
                row[3] += q * row[2];
            }
        }
    }
}

/// `(sin x, cos x)` within a few 1e-17 for |x| < 1e5 (Cody-Waite reduction by pi/2 and
/// Taylor polynomials on [-pi/4, pi/4]), libm's beyond: about 3 times faster than libm.
#[inline(always)]
pub(super) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    // fdlibm's pi/2 in two parts: the first has 33 bits, so k * PIO2_1 is exact here.
    const PIO2_1: f64 = 1.570_796_326_734_125_6;
    const PIO2_1T: f64 = 6.077_100_506_506_192e-11;
    // Round to nearest by the 1.5 * 2^52 trick (no libm call; |x| < 1e5 here).
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = (x - k * PIO2_1) - k * PIO2_1T;
    let r2 = r * r;
    // 1/n! for the odd and even terms.
    let s = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0
                    + r2 * (-1.0 / 5040.0
                        + r2 * (1.0 / 362_880.0
                            + r2 * (-1.0 / 39_916_800.0
                                + r2 * (1.0 / 6_227_020_800.0
                                    + r2 * (-1.0 / 1_307_674_368_000.0))))))));
    let c = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0
                                + r2 * (-1.0 / 87_178_291_200.0
                                    + r2 * (1.0 / 20_922_789_888_000.0))))))));
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Rotation vector (axis times angle) of the rotation `R_a R_b^T`.
#[inline]
pub(super) fn rotation_error(a: &Affine, b: &Affine) -> [f64; 3] {
    let mut r = [[0.0; 3]; 3];
    for (i, ri) in r.iter_mut().enumerate() {
        for (j, rij) in ri.iter_mut().enumerate() {
            *rij = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2];
        }
    }
    let v = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    let cos = ((r[0][0] + r[1][1] + r[2][2] - 1.0) * 0.5).clamp(-1.0, 1.0);
    let sin2 = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(); // 2 sin(theta)
    if cos > 0.0 || sin2 > 1e-3 {
        let theta = sin2.atan2(2.0 * cos);
        let k = if sin2 > 1e-300 { theta / sin2 } else { 0.5 };
        return [k * v[0], k * v[1], k * v[2]];
    }
    // Near a half turn: the axis from the diagonal of R = 2 n n^T - I (+ the small skew part).
    let theta = sin2.atan2(2.0 * cos);
    let d = [r[0][0], r[1][1], r[2][2]];
    let i = if d[0] >= d[1] && d[0] >= d[2] {
        0
    } else if d[1] >= d[2] {
        1
    } else {
        2
    };
    let mut n = [0.0; 3];
    n[i] = ((d[i] + 1.0) * 0.5).max(0.0).sqrt();
    for j in 0..3 {
        if j != i {
            n[j] = (r[i][j] + r[j][i]) * 0.25 / n[i];
        }
    }
    let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    // Orient n with the skew part (sin theta n = v / 2).
    let sign = if n[0] * v[0] + n[1] * v[1] + n[2] * v[2] < 0.0 {
        -1.0
    } else {
        1.0
    };
    let k = sign * theta / norm;
    [k * n[0], k * n[1], k * n[2]]
}

/// Wrap into (-pi, pi].
#[inline]
pub(super) fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// A rigid transform from a translation and roll-pitch-yaw (URDF: `Rz(y) Ry(p) Rx(r)`).
pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Affine {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    [
        [
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            xyz[0],
        ],
        [
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            xyz[1],
        ],
        [-sp, cp * sr, cp * cr, xyz[2]],
    ]
}
