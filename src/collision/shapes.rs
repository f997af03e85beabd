//! Primitive overlap tests of the collision checker, all conservative: a test may report an
//! overlap of shapes that are apart (near edges, corners and rims, by the bounds given per
//! function) but never reports clear shapes that overlap.
//!
//! Every test takes an `inflate` length: the capsule (or payload) is treated as if grown by
//! that much on every side. The motion check uses it for its displacement bound.

use crate::kinematics::Affine;
use crate::reachability::{segment_hits_box, Aabb};

pub type Vec3 = [f64; 3];

#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// `t * p` for a point `p`.
#[inline]
pub fn apply(t: &Affine, p: Vec3) -> Vec3 {
    std::array::from_fn(|i| t[i][0] * p[0] + t[i][1] * p[1] + t[i][2] * p[2] + t[i][3])
}

/// The inverse of a rigid transform (the rotation part is assumed orthonormal).
pub fn invert(t: &Affine) -> Affine {
    let mut o = [[0.0; 4]; 3];
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] = t[j][i];
        }
        o[i][3] = -(t[0][i] * t[0][3] + t[1][i] * t[1][3] + t[2][i] * t[2][3]);
    }
    o
}

/// A primitive obstacle in its centre frame: the frame's origin is the primitive's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Half extents along the frame's x, y, z axes.
    Box { half: Vec3 },
    /// A cylinder about the frame's z axis: radius and half height.
    Cylinder { radius: f64, half_height: f64 },
}

impl Shape {
    /// Half extents of the shape's bounding box in its frame (exact for a box).
    pub fn bounding_half(&self) -> Vec3 {
        match *self {
            Shape::Box { half } => half,
            Shape::Cylinder {
                radius,
                half_height,
            } => [radius, radius, half_height],
        }
    }
}

/// Whether segment `pa`-`pb` (in the box frame) comes within `r` of the box `half`: the
/// slab test against the box grown by `r` on every side. The grown box contains the exact
/// Minkowski sum (box + ball of radius `r`); it is exact on faces and over-reports by at most
/// `(sqrt(3) - 1) r` at corners (`(sqrt(2) - 1) r` along edges).
#[inline]
pub fn capsule_box(pa: Vec3, pb: Vec3, r: f64, half: Vec3) -> bool {
    let b = Aabb {
        lo: [-half[0], -half[1], -half[2]],
        hi: half,
    };
    segment_hits_box(pa, pb, r, &b)
}

/// Whether segment `pa`-`pb` (in the cylinder frame, axis = z) comes within `r` of the
/// cylinder (`radius`, `half_height`): the segment is clipped to the slab
/// `|z| <= half_height + r`, then the xy distance of the clipped piece to the axis is compared
/// with `radius + r`. The tested set `{|z| <= h + r, rho <= R + r}` contains the exact
/// Minkowski sum; it is exact on the flat faces and on the mantle and over-reports only near
/// the rims, by at most `(sqrt(2) - 1) r`.
#[inline]
pub fn capsule_cylinder(pa: Vec3, pb: Vec3, r: f64, radius: f64, half_height: f64) -> bool {
    let h = half_height + r;
    let dz = pb[2] - pa[2];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    if dz.abs() < 1e-15 {
        if pa[2].abs() > h {
            return false;
        }
    } else {
        let (ta, tb) = ((-h - pa[2]) / dz, (h - pa[2]) / dz);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
        if t0 > t1 {
            return false;
        }
    }
    // xy distance of the clipped piece (parameters t0..t1) to the origin.
    let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
    let dd = dx * dx + dy * dy;
    let t = if dd < 1e-30 {
        t0
    } else {
        (-(pa[0] * dx + pa[1] * dy) / dd).clamp(t0, t1)
    };
    let (x, y) = (pa[0] + t * dx, pa[1] + t * dy);
    let rr = radius + r;
    x * x + y * y <= rr * rr
}

/// Squared distance between segments `p1`-`q1` and `p2`-`q2` (Ericson, "Real-Time Collision
/// Detection", 2005, Sec. 5.1.9, closest points of two segments).
pub fn segment_segment_dist2(p1: Vec3, q1: Vec3, p2: Vec3, q2: Vec3) -> f64 {
    let d1 = sub(q1, p1);
    let d2 = sub(q2, p2);
    let r = sub(p1, p2);
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    const EPS: f64 = 1e-18;
    let (s, t);
    if a <= EPS && e <= EPS {
        s = 0.0;
        t = 0.0;
    } else if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = dot(d1, r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = dot(d1, d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > EPS * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = [p1[0] + d1[0] * s, p1[1] + d1[1] * s, p1[2] + d1[2] * s];
    let c2 = [p2[0] + d2[0] * t, p2[1] + d2[1] * t, p2[2] + d2[2] * t];
    let w = sub(c1, c2);
    dot(w, w)
}

/// Whether two capsules come within `extra` of each other: segment-segment distance
/// `<= r1 + r2 + extra` (exact).
#[inline]
pub fn capsule_capsule(a: [Vec3; 2], r1: f64, b: [Vec3; 2], r2: f64, extra: f64) -> bool {
    let rr = r1 + r2 + extra;
    segment_segment_dist2(a[0], a[1], b[0], b[1]) <= rr * rr
}

/// Separating-axis test of two oriented boxes, both posed in one common frame (`ta`, `tb`:
/// rotation columns = the box axes, translation = the centre) with half extents `ha`, `hb`
/// (Gottschalk, Lin and Manocha, "OBBTree", SIGGRAPH 1996: the 15 axes). Touching counts as
/// overlap; a small epsilon on the rotation entries keeps near-parallel edge axes from
/// producing false separations (it can only add overlaps).
pub fn box_box(ta: &Affine, ha: Vec3, tb: &Affine, hb: Vec3) -> bool {
    const EPS: f64 = 1e-9;
    // r[i][j] = a_i . b_j; t in A's axes.
    let mut r = [[0.0f64; 3]; 3];
    let mut ar = [[0.0f64; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = ta[0][i] * tb[0][j] + ta[1][i] * tb[1][j] + ta[2][i] * tb[2][j];
            ar[i][j] = r[i][j].abs() + EPS;
        }
    }
    let d = [
        tb[0][3] - ta[0][3],
        tb[1][3] - ta[1][3],
        tb[2][3] - ta[2][3],
    ];
    let t: Vec3 = std::array::from_fn(|i| ta[0][i] * d[0] + ta[1][i] * d[1] + ta[2][i] * d[2]);
    for i in 0..3 {
        let rb = hb[0] * ar[i][0] + hb[1] * ar[i][1] + hb[2] * ar[i][2];
        if t[i].abs() > ha[i] + rb {
            return false;
        }
    }
    for j in 0..3 {
        let ra = ha[0] * ar[0][j] + ha[1] * ar[1][j] + ha[2] * ar[2][j];
        let tj = t[0] * r[0][j] + t[1] * r[1][j] + t[2] * r[2][j];
        if tj.abs() > ra + hb[j] {
            return false;
        }
    }
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            let ra = ha[i1] * ar[i2][j] + ha[i2] * ar[i1][j];
            let rb = hb[j1] * ar[i][j2] + hb[j2] * ar[i][j1];
            let tl = t[i2] * r[i1][j] - t[i1] * r[i2][j];
            if tl.abs() > ra + rb {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::lcg;

    fn rot_z(a: f64, p: Vec3) -> Affine {
        let (s, c) = a.sin_cos();
        [[c, -s, 0.0, p[0]], [s, c, 0.0, p[1]], [0.0, 0.0, 1.0, p[2]]]
    }

    #[test]
    fn invert_round_trips() {
        let t = rot_z(0.7, [0.3, -0.2, 1.0]);
        let p = [0.1, 0.2, 0.3];
        let back = apply(&invert(&t), apply(&t, p));
        for k in 0..3 {
            assert!((back[k] - p[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn cylinder_faces_and_rims() {
        // A vertical segment beside the mantle: hit at distance R + r, miss beyond.
        let (rad, h) = (0.1, 0.2);
        assert!(capsule_cylinder(
            [0.14, 0.0, -0.1],
            [0.14, 0.0, 0.1],
            0.05,
            rad,
            h
        ));
        assert!(!capsule_cylinder(
            [0.16, 0.0, -0.1],
            [0.16, 0.0, 0.1],
            0.05,
            rad,
            h
        ));
        // Above the top face.
        assert!(capsule_cylinder(
            [0.0, 0.0, 0.24],
            [0.0, 0.0, 0.5],
            0.05,
            rad,
            h
        ));
        assert!(!capsule_cylinder(
            [0.0, 0.0, 0.26],
            [0.0, 0.0, 0.5],
            0.05,
            rad,
            h
        ));
        // A horizontal segment passing the axis above the slab misses; inside it hits.
        assert!(!capsule_cylinder(
            [-1.0, 0.0, 0.3],
            [1.0, 0.0, 0.3],
            0.05,
            rad,
            h
        ));
        assert!(capsule_cylinder(
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            0.05,
            rad,
            h
        ));
        // A slanted segment whose part inside the slab is far from the axis misses.
        assert!(!capsule_cylinder(
            [0.5, 0.0, -0.1],
            [0.3, 0.0, 0.6],
            0.01,
            rad,
            h
        ));
    }

    #[test]
    fn segment_distance_matches_dense_sampling() {
        let mut s = 7u64;
        for _ in 0..300 {
            let mut p = || std::array::from_fn::<f64, 3, _>(|_| lcg(&mut s) * 2.0 - 1.0);
            let (a0, a1, b0, b1) = (p(), p(), p(), p());
            let got = segment_segment_dist2(a0, a1, b0, b1).sqrt();
            let mut best = f64::INFINITY;
            let n = 200;
            for i in 0..=n {
                let u = i as f64 / n as f64;
                let x: Vec3 = std::array::from_fn(|k| a0[k] + u * (a1[k] - a0[k]));
                // Closest point of segment b to x, exactly.
                let d = sub(b1, b0);
                let t = (dot(sub(x, b0), d) / dot(d, d)).clamp(0.0, 1.0);
                let y: Vec3 = std::array::from_fn(|k| b0[k] + t * d[k]);
                best = best.min(norm(sub(x, y)));
            }
            assert!(got <= best + 1e-12, "{got} > {best}");
            assert!(got >= best - 0.02, "{got} << {best}");
        }
    }

    #[test]
    fn box_box_separates_and_overlaps() {
        let h = [0.1, 0.1, 0.1];
        let a = rot_z(0.0, [0.0; 3]);
        assert!(box_box(&a, h, &rot_z(0.0, [0.19, 0.0, 0.0]), h));
        assert!(!box_box(&a, h, &rot_z(0.0, [0.21, 0.0, 0.0]), h));
        // Rotated 45 degrees about z: its corner reaches 0.1 sqrt(2) along x.
        let q = std::f64::consts::FRAC_PI_4;
        assert!(box_box(&a, h, &rot_z(q, [0.23, 0.0, 0.0]), h));
        assert!(!box_box(&a, h, &rot_z(q, [0.25, 0.0, 0.0]), h));
        // Diagonally placed, rotated: separated by an edge-edge or face axis.
        assert!(!box_box(&a, h, &rot_z(q, [0.2, 0.2, 0.0]), h));
    }
}
