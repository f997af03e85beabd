//! The arm the capsules ride on: the UR DH arm or a serial chain of URDF joints, each posing
//! its link frames `0 ..= dof` in the arm base frame.
//!
//! # Chain link frames
//!
//! A chain has `D` joints with `origins[i]` (the fixed transform from the previous joint's
//! child link, or the base link, to joint `i`'s frame), unit `axes[i]` in joint `i`'s frame,
//! a kind per joint and `tip` (the fixed transform from the last joint's child link to the
//! tip link). For joints `q`:
//!
//! ```text
//! frame 0 = I                                                    (the base link)
//! frame i = origins[0] J_0(q_0) origins[1] J_1(q_1) ... origins[i-1] J_{i-1}(q_{i-1})
//!                                                     (1 <= i <= D - 1: joint i-1's child link)
//! frame D = origins[0] J_0(q_0) ... origins[D-1] J_{D-1}(q_{D-1}) tip   (the tip link, flange)
//! ```
//!
//! with `J_k` the rotation about `axes[k]` by `q_k` (Rodrigues) or the translation along it
//! by `q_k` for a prismatic joint. Joint `k` thus drives frame `k + 1`, as joint `k + 1`
//! (1-based) drives DH frame `k + 1` of the UR arm: the two models share the indexing of
//! frames and joints.

use super::shapes::Vec3;
use crate::kinematics::{mul, Affine, UrDh};
use crate::reachability::dh_frames;

/// Most joints of an arm.
pub const MAX_JOINTS: usize = 7;

/// A joint vector; entries past the arm's `dof` are zero.
pub type Joints = [f64; MAX_JOINTS];

/// Link frames `0 ..= dof` (later entries unused).
pub type Frames = [Affine; MAX_JOINTS + 1];

pub(crate) const IDENTITY: Affine = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
];

/// A serial chain in the URDF convention of the module comment.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkChain {
    dof: usize,
    origins: [Affine; MAX_JOINTS],
    axes: [Vec3; MAX_JOINTS],
    prismatic: [bool; MAX_JOINTS],
    tip: Affine,
}

impl LinkChain {
    /// A chain of 1 to 7 joints; axes are normalised (non-zero finite vectors required),
    /// every transform must be finite.
    pub fn new(
        origins: &[Affine],
        axes: &[Vec3],
        prismatic: &[bool],
        tip: &Affine,
    ) -> Result<LinkChain, String> {
        let dof = origins.len();
        if dof == 0 || dof > MAX_JOINTS {
            return Err(format!("a chain has 1 to {MAX_JOINTS} joints, got {dof}"));
        }
        if axes.len() != dof || prismatic.len() != dof {
            return Err("origins, axes and prismatic must have one entry per joint".into());
        }
        let finite = |m: &Affine| m.iter().flatten().all(|x| x.is_finite());
        if !origins.iter().all(finite) || !finite(tip) {
            return Err("joint origins and the tip transform must be finite".into());
        }
        let mut c = LinkChain {
            dof,
            origins: [IDENTITY; MAX_JOINTS],
            axes: [[0.0, 0.0, 1.0]; MAX_JOINTS],
            prismatic: [false; MAX_JOINTS],
            tip: *tip,
        };
        for i in 0..dof {
            let a = axes[i];
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            if !(n.is_finite() && n > 1e-12) {
                return Err(format!(
                    "joint {i}: the axis must be a non-zero finite vector"
                ));
            }
            c.origins[i] = origins[i];
            c.axes[i] = [a[0] / n, a[1] / n, a[2] / n];
            c.prismatic[i] = prismatic[i];
        }
        Ok(c)
    }

    pub fn dof(&self) -> usize {
        self.dof
    }

    pub fn origin(&self, i: usize) -> &Affine {
        &self.origins[i]
    }

    pub fn axis(&self, i: usize) -> Vec3 {
        self.axes[i]
    }

    pub fn is_prismatic(&self, i: usize) -> bool {
        self.prismatic[i]
    }

    pub fn tip(&self) -> &Affine {
        &self.tip
    }

    /// Link frames `0 ..= dof` for joints `q` (the first `dof` entries used).
    pub fn frames(&self, q: &[f64]) -> Frames {
        let mut out = [IDENTITY; MAX_JOINTS + 1];
        let mut m = IDENTITY;
        for i in 0..self.dof {
            m = mul(&m, &self.origins[i]);
            m = mul(&m, &joint(self.axes[i], self.prismatic[i], q[i]));
            out[i + 1] = m;
        }
        out[self.dof] = mul(&m, &self.tip);
        out
    }
}

/// The motion of one joint: rotation about unit `u` by `q` or translation along it by `q`.
pub(crate) fn joint(u: Vec3, prismatic: bool, q: f64) -> Affine {
    if prismatic {
        return [
            [1.0, 0.0, 0.0, u[0] * q],
            [0.0, 1.0, 0.0, u[1] * q],
            [0.0, 0.0, 1.0, u[2] * q],
        ];
    }
    let (s, c) = q.sin_cos();
    let v = 1.0 - c;
    let [x, y, z] = u;
    [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s, 0.0],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s, 0.0],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v, 0.0],
    ]
}

/// The arm of a collision model (one per robot, borrowed by the checks: the size of the
/// chain variant costs nothing, and keeping it inline spares an indirection per frame).
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum ArmModel {
    /// The UR DH arm: 6 joints, DH frames 0..6.
    Ur(UrDh),
    /// A URDF serial chain (6 or 7 joints in the Python API).
    Chain(LinkChain),
}

impl ArmModel {
    pub fn dof(&self) -> usize {
        match self {
            ArmModel::Ur(_) => 6,
            ArmModel::Chain(c) => c.dof,
        }
    }

    /// Link frames `0 ..= dof` in the arm base frame.
    #[inline]
    pub fn frames(&self, q: &Joints) -> Frames {
        match self {
            ArmModel::Ur(dh) => {
                let f = dh_frames(&[q[0], q[1], q[2], q[3], q[4], q[5]], dh);
                let mut out = [IDENTITY; MAX_JOINTS + 1];
                out[..7].copy_from_slice(&f);
                out
            }
            ArmModel::Chain(c) => c.frames(q),
        }
    }
}

/// A joint vector from a slice of at most [`MAX_JOINTS`] values, zero-padded.
pub fn joints(q: &[f64]) -> Joints {
    let mut out = [0.0; MAX_JOINTS];
    out[..q.len()].copy_from_slice(q);
    out
}

#[cfg(test)]
pub(crate) mod tests;
