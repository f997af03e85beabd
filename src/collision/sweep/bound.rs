//! The displacement bound of the motion check: how far any point of a body fixed in one DH
//! frame can move when the joints move (see the module comment of [`crate::collision`]).

use super::super::shapes::{dot, sub, Vec3};
use crate::kinematics::UrDh;
use crate::reachability::ALPHA_COS_SIN;

/// Per joint (0-based `k`), a bound of the distance from joint `k`'s axis of every point
/// whose convex hull is a body fixed in DH frame `frame` (see the module comment): zero for
/// `k >= frame`; for the joint that drives the frame (`k = frame - 1`) the exact largest
/// distance of the points from that axis, which is a fixed line in the frame; otherwise
/// `|a_k| + sum_{m > k, m < frame} hypot(a_m, d_m) + max |p|`.
pub(super) fn rho(dh: &UrDh, frame: usize, pts: &[Vec3]) -> [f64; 6] {
    let a = [0.0, dh.a2, dh.a3, 0.0, 0.0, 0.0];
    let d = [dh.d1, 0.0, 0.0, dh.d4, dh.d5, dh.d6];
    let links: [f64; 6] = std::array::from_fn(|m| f64::hypot(a[m], d[m]));
    let pn = pts.iter().map(|&p| norm3(p)).fold(0.0, f64::max);
    let mut out = [0.0; 6];
    for k in 0..frame {
        out[k] = a[k].abs() + links[k + 1..frame].iter().sum::<f64>() + pn;
    }
    if frame > 0 {
        // Joint `frame - 1` turns about z of the frame before the static part
        // S = Tz(d) Tx(a) Rx(alpha) of the link; in frame coordinates that axis is the line
        // through S^-1 (0, 0, 0) along S^-1 z.
        let k = frame - 1;
        let (ca, sa) = ALPHA_COS_SIN[k];
        let o = [-a[k], -d[k] * sa, -d[k] * ca];
        let u = [0.0, sa, ca];
        let exact = pts
            .iter()
            .map(|&p| {
                let w = sub(p, o);
                let t = dot(w, u);
                norm3([w[0] - t * u[0], w[1] - t * u[1], w[2] - t * u[2]])
            })
            .fold(0.0, f64::max);
        out[k] = out[k].min(exact);
    }
    out
}

pub(super) fn norm3(v: Vec3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
