//! Capsule-versus-box collision checks of UR arm configurations, for the reachability filter.
//!
//! Each capsule is a segment in one DH frame (0 = arm base .. 6 = flange; for a URDF chain,
//! one of its link frames 0 ..= D, see [`crate::collision::arm`]) plus a radius. A
//! capsule hits an axis-aligned box when its segment meets the box grown by the radius on
//! every side (exact on faces, conservative at edges and corners). Pure Rust; the Python
//! side (`reachability/collision.py`) holds the same test in numpy for reference.

use rayon::prelude::*;

use crate::kinematics::{mul, Affine, UrDh};

/// One capsule of the collision model.
#[derive(Clone, Copy, Debug)]
pub struct Capsule {
    pub frame: usize,
    pub a: [f64; 3],
    pub b: [f64; 3],
    pub radius: f64,
    /// Whether this capsule is checked against the mobile base's box.
    pub vs_base: bool,
}

/// An axis-aligned box `[lo, hi]` in its own frame.
#[derive(Clone, Copy, Debug)]
pub struct Aabb {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

/// `(cos, sin)` of the UR DH twists alpha = [pi/2, 0, 0, pi/2, -pi/2, 0].
pub(crate) const ALPHA_COS_SIN: [(f64, f64); 6] = [
    (0.0, 1.0),
    (1.0, 0.0),
    (1.0, 0.0),
    (0.0, 1.0),
    (0.0, -1.0),
    (1.0, 0.0),
];

#[inline]
fn apply(t: &Affine, p: &[f64; 3]) -> [f64; 3] {
    let mut o = [0.0; 3];
    for (i, oi) in o.iter_mut().enumerate() {
        *oi = t[i][0] * p[0] + t[i][1] * p[1] + t[i][2] * p[2] + t[i][3];
    }
    o
}

/// Poses of DH frames 0..6 in the arm base frame (standard DH, UR alphas).
pub fn dh_frames(q: &[f64; 6], p: &UrDh) -> [Affine; 7] {
    let d = [p.d1, 0.0, 0.0, p.d4, p.d5, p.d6];
    let a = [0.0, p.a2, p.a3, 0.0, 0.0, 0.0];
    let mut out = [[
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]; 7];
    for i in 0..6 {
        let (st, ct) = q[i].sin_cos();
        let (ca, sa) = ALPHA_COS_SIN[i];
        let link = [
            [ct, -st * ca, st * sa, a[i] * ct],
            [st, ct * ca, -ct * sa, a[i] * st],
            [0.0, sa, ca, d[i]],
        ];
        out[i + 1] = mul(&out[i], &link);
    }
    out
}

/// Whether segment `pa`-`pb` meets `bx` grown by `r` (slab test).
#[inline]
pub fn segment_hits_box(pa: [f64; 3], pb: [f64; 3], r: f64, bx: &Aabb) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        let (lo, hi) = (bx.lo[k] - r, bx.hi[k] + r);
        let d = pb[k] - pa[k];
        if d.abs() < 1e-15 {
            if pa[k] < lo || pa[k] > hi {
                return false;
            }
        } else {
            let (ta, tb) = ((lo - pa[k]) / d, (hi - pa[k]) / d);
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// For each row of samples (configurations along one motion), whether every sample's
/// capsules clear the table box (given per row as `T_table_arm`) and the base box (the
/// fixed `T_base_arm`).
pub fn rows_clear(
    p: &UrDh,
    samples: &[Vec<[f64; 6]>],
    t_table_arm: &[Affine],
    t_base_arm: &Affine,
    caps: &[Capsule],
    table: &Aabb,
    base: &Aabb,
) -> Vec<bool> {
    rows_clear_by(
        |q| dh_frames(q, p),
        samples,
        t_table_arm,
        t_base_arm,
        caps,
        table,
        base,
    )
}

/// [`rows_clear`] for any arm: `frames` poses the link frames a capsule's `frame` indexes
/// (DH frames for the UR arm, the chain link frames of [`crate::collision::arm`]).
pub fn rows_clear_by<Q, F>(
    frames: impl Fn(&Q) -> F + Sync,
    samples: &[Vec<Q>],
    t_table_arm: &[Affine],
    t_base_arm: &Affine,
    caps: &[Capsule],
    table: &Aabb,
    base: &Aabb,
) -> Vec<bool>
where
    Q: Sync,
    F: AsRef<[Affine]>,
{
    samples
        .par_iter()
        .zip(t_table_arm.par_iter())
        .map(|(row, tt)| {
            row.iter().all(|q| {
                let f = frames(q);
                let f = f.as_ref();
                caps.iter().all(|c| {
                    let pa = apply(&f[c.frame], &c.a);
                    let pb = apply(&f[c.frame], &c.b);
                    if segment_hits_box(apply(tt, &pa), apply(tt, &pb), c.radius, table) {
                        return false;
                    }
                    !(c.vs_base
                        && segment_hits_box(
                            apply(t_base_arm, &pa),
                            apply(t_base_arm, &pb),
                            c.radius,
                            base,
                        ))
                })
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::forward;

    #[test]
    fn last_frame_matches_forward_kinematics() {
        let q = [0.3, -1.1, 1.4, -0.2, 0.9, 2.0];
        let f = dh_frames(&q, &UrDh::UR5E);
        let t = forward(&q, &UrDh::UR5E);
        for i in 0..3 {
            for j in 0..4 {
                assert!((f[6][i][j] - t[i][j]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn slab_test_hits_and_misses() {
        let b = Aabb {
            lo: [0.0; 3],
            hi: [1.0; 3],
        };
        assert!(segment_hits_box([-1.0, 0.5, 0.5], [2.0, 0.5, 0.5], 0.1, &b));
        assert!(segment_hits_box(
            [-1.0, 0.5, 1.05],
            [2.0, 0.5, 1.05],
            0.1,
            &b
        ));
        assert!(!segment_hits_box(
            [-1.0, 0.5, 1.2],
            [2.0, 0.5, 1.2],
            0.1,
            &b
        ));
        assert!(segment_hits_box([0.5; 3], [0.5; 3], 0.1, &b));
        assert!(!segment_hits_box([2.0; 3], [3.0; 3], 0.1, &b));
    }
}
