//! The displacement bound of the motion check: how far any point of a body fixed in one link
//! frame can move when the joints move (see the module comment of [`crate::collision`]).

use super::super::arm::{ArmModel, Joints, LinkChain, MAX_JOINTS};
use super::super::shapes::{apply, dot, sub, Vec3};
use crate::kinematics::UrDh;
use crate::reachability::ALPHA_COS_SIN;

/// Per joint, a bound of the distance from the joint's axis (1 for a prismatic joint: its
/// rate of displacement) of every point of a body fixed in frame `frame` with vertices
/// `pts`, at every configuration of the box spanned by `qa` and `qb` (which holds the leg
/// `qa -> qb` and every piece of its bisection).
pub(super) fn arm_rho(
    arm: &ArmModel,
    frame: usize,
    pts: &[Vec3],
    qa: &Joints,
    qb: &Joints,
) -> Joints {
    match arm {
        ArmModel::Ur(dh) => {
            let r = rho(dh, frame, pts);
            let mut out = [0.0; MAX_JOINTS];
            out[..6].copy_from_slice(&r);
            out
        }
        ArmModel::Chain(c) => chain_rho(c, frame, pts, qa, qb),
    }
}

/// [`arm_rho`] of a chain. Revolute joint `k`'s axis passes through the origin of its child
/// frame `k + 1` before the joint turns (the rotation fixes that point), so a point of frame
/// `f > k` is within `sum_{m = k+1 .. f-1} (|t(origins[m])| + |q_m| [m prismatic])
/// + [f = D] |t(tip)| + |p|_f` of it, `|q_m|` bounded by `max(|qa_m|, |qb_m|)`. For the joint
/// driving the frame (`k = f - 1`) the axis is a fixed line in frame `f` (through the origin
/// along `axes[k]`, mapped by `tip` for `f = D`): the exact largest distance is used.
pub(super) fn chain_rho(
    c: &LinkChain,
    frame: usize,
    pts: &[Vec3],
    qa: &Joints,
    qb: &Joints,
) -> Joints {
    let dof = c.dof();
    let pn = pts.iter().map(|&p| norm3(p)).fold(0.0, f64::max);
    // step[m]: the largest length of origins[m] J_m over the box of the leg.
    let step: [f64; MAX_JOINTS] = std::array::from_fn(|m| {
        if m >= dof {
            return 0.0;
        }
        let o = c.origin(m);
        let t = norm3([o[0][3], o[1][3], o[2][3]]);
        if c.is_prismatic(m) {
            t + qa[m].abs().max(qb[m].abs())
        } else {
            t
        }
    });
    let tip = c.tip();
    let tail = if frame == dof {
        norm3([tip[0][3], tip[1][3], tip[2][3]])
    } else {
        0.0
    };
    let mut out = [0.0; MAX_JOINTS];
    for k in 0..frame.min(dof) {
        out[k] = if c.is_prismatic(k) {
            1.0
        } else {
            step[k + 1..frame].iter().sum::<f64>() + tail + pn
        };
    }
    if frame > 0 && frame <= dof && !c.is_prismatic(frame - 1) {
        let u = c.axis(frame - 1);
        let exact = pts
            .iter()
            .map(|&p| {
                let w = if frame == dof { apply(tip, p) } else { p };
                let t = dot(w, u);
                norm3([w[0] - t * u[0], w[1] - t * u[1], w[2] - t * u[2]])
            })
            .fold(0.0, f64::max);
        out[frame - 1] = out[frame - 1].min(exact);
    }
    out
}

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
