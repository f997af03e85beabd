//! Numerical inverse kinematics of any serial chain of 6 or 7 joints (issue 16, URDF arms).
//!
//! A [`Chain`] is what a URDF gives between two links: per movable joint a fixed transform
//! (the joint's `origin`, with fixed joints folded in), an axis and a type, then a fixed tip
//! transform. At construction every joint is re-expressed about its local z axis (the fixed
//! transforms absorb a rotation taking z to the axis), so a joint costs one general 3x4
//! product and a cheap rotation about z.
//!
//! The inverse is Levenberg-Marquardt on the 6-D pose error (position, and the rotation
//! vector of `R_target R^T` in the base frame) with the geometric Jacobian: the step solves
//! `(J J^T + lambda I) y = e`, `dq = J^T y` (a 6x6 Cholesky for 6 and 7 joints alike; for 7
//! joints it is the damped minimum-norm step), with `lambda = mu E + 1e-12`, `E = |e|^2 / 2`
//! (Sugihara's damping, so the iteration becomes Gauss-Newton, quadratic, near a solution).
//! A step that does not lower `E` is refused and `mu` raised (it starts at 0.01). Joints on
//! a limit that the step pushes further out are dropped from the step, which is recomputed
//! with the others (an active set); after every step the joints are clamped into their
//! limits. A seed stops once both error parts are within 0.1 of the tolerance, and is
//! abandoned after `max_iters` iterations, when `mu` explodes, or when it is still more than
//! ~3 cm / 30 mrad off after 6 steps (a local minimum or a limit: converging seeds are
//! quadratic by then).
//!
//! Seeds are deterministic: optionally the first solution of the previous target of the same
//! task (a fixed block of [`TASK`] targets, so the result does not depend on the thread
//! count), then the `n_seeds` entries of a table of `table_size` Halton configurations (in
//! the joint box; ranges wider than 2 pi are seeded in [-pi, pi]) whose tip poses are nearest
//! the target's, nearest first. The table is sorted by the cells of a grid over its tip
//! positions; a target's candidates are the entries of its cell and the neighbouring ones
//! (more rings until there are `n_seeds`), handed out lazily. Tables are cached per chain.
//!
//! For 6 joints the seeds run until `max_solutions` distinct solutions are found (after the
//! nearest seeds, the table in Halton order, for branches far from the target's pose). For 7
//! joints the first solution is found by the free 7-joint iteration; then the redundant
//! joint is sampled: it is locked at `redundant_samples` values evenly spread over its range
//! and the 6-joint remainder is solved. The samples are visited outward from the first
//! solution's value, alternately above and below, each seeded by the last success on its
//! side with the locked joint moved (continuation along the self-motion), then by the 2
//! nearest table seeds. So the solutions of a 7-DoF target spread along its self-motion.
//!
//! Every returned solution is canonical (revolute joints wrapped into (-pi, pi] when that is
//! within the limits, else shifted by 2 pi into them), within the limits, distinct from the
//! others by more than `min_distance` rad (or m) in some joint (angles compared modulo 2 pi),
//! and re-checked by FK: position error and rotation angle both at most `tol`.

use std::f64::consts::PI;

use rayon::prelude::*;

use super::{affine_from_4x4, mul, Affine};

mod frames;
mod near;
mod seeds;
mod solve;
#[cfg(test)]
mod tests;

pub use frames::from_xyz_rpy;
use frames::{align_z, apply_joint, rotation_error, transpose_rot, wrap};
pub use seeds::{Nearest, SeedSet};

/// Most movable joints of a chain.
pub const MAX_DOF: usize = 7;

/// Targets per parallel task (and the scope of the warm start).
pub const TASK: usize = 64;

const IDENTITY: Affine = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
];

/// How a joint moves: about or along its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

impl JointKind {
    /// The kinds of joints from their prismatic flags (the bindings' `prismatic` arrays).
    pub fn from_flags(prismatic: impl IntoIterator<Item = bool>) -> Vec<JointKind> {
        prismatic
            .into_iter()
            .map(|p| {
                if p {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                }
            })
            .collect()
    }
}

/// A serial chain: base link to tip link through `dof` movable joints.
#[derive(Clone, Debug)]
pub struct Chain {
    dof: usize,
    /// Fixed transform before joint `i`, in frames whose z is the joint axis.
    fixed: [Affine; MAX_DOF],
    /// Fixed transform from the last joint's (z-aligned) frame to the tip link.
    tip: Affine,
    kind: [JointKind; MAX_DOF],
    lower: [f64; MAX_DOF],
    upper: [f64; MAX_DOF],
}

/// Options of [`Chain::ik_batch`].
#[derive(Clone, Copy, Debug)]
pub struct NumericOptions {
    /// Slots per target in the output.
    pub max_solutions: usize,
    /// Halton seeds tried per target (per sample of the redundant joint).
    pub n_seeds: usize,
    /// Iterations per seed.
    pub max_iters: usize,
    /// Accepted position (m) and rotation-angle (rad) error of the FK re-check.
    pub tol: f64,
    /// Two solutions closer than this in every joint are one.
    pub min_distance: f64,
    /// Seed with the previous target's first solution (within a task).
    pub warm_start: bool,
    /// The joint sampled for 7-joint chains.
    pub redundant_joint: usize,
    /// How many values of the redundant joint are tried.
    pub redundant_samples: usize,
    /// Halton configurations whose poses are computed once per batch; each target starts
    /// from the `n_seeds` of them whose tip poses are nearest its own.
    pub table_size: usize,
}

impl Default for NumericOptions {
    fn default() -> Self {
        NumericOptions {
            max_solutions: 8,
            n_seeds: 48,
            max_iters: 20,
            tol: 1e-6,
            min_distance: 1e-3,
            warm_start: true,
            redundant_joint: 6,
            redundant_samples: 8,
            table_size: 4096,
        }
    }
}

/// A target pose split for the error: position and rotation rows.
struct Work<'a> {
    chain: &'a Chain,
    target: Affine,
    opt: &'a NumericOptions,
}

impl Chain {
    /// A chain from per-joint origins (4x4 row-major, top 3 rows used), unit-or-not axes,
    /// kinds, the tip transform and limits (infinite allowed for revolute joints).
    pub fn new(
        origins: &[Affine],
        axes: &[[f64; 3]],
        kinds: &[JointKind],
        tip: &Affine,
        lower: &[f64],
        upper: &[f64],
    ) -> Result<Chain, String> {
        let dof = origins.len();
        if dof == 0 || dof > MAX_DOF {
            return Err(format!(
                "a chain has 1 to {MAX_DOF} movable joints, got {dof}"
            ));
        }
        if axes.len() != dof || kinds.len() != dof || lower.len() != dof || upper.len() != dof {
            return Err("origins, axes, kinds and limits must have one entry per joint".into());
        }
        let finite = |m: &Affine| m.iter().flatten().all(|x| x.is_finite());
        if !origins.iter().all(finite) || !finite(tip) {
            return Err("joint origins and the tip transform must be finite".into());
        }
        let mut c = Chain {
            dof,
            fixed: [IDENTITY; MAX_DOF],
            tip: IDENTITY,
            kind: [JointKind::Revolute; MAX_DOF],
            lower: [0.0; MAX_DOF],
            upper: [0.0; MAX_DOF],
        };
        let mut prev_inv = IDENTITY; // A_{i-1}^T
        for i in 0..dof {
            let a = axes[i];
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            if !(n.is_finite() && n > 1e-12) {
                return Err(format!(
                    "joint {i}: the axis must be a non-zero finite vector"
                ));
            }
            let al = align_z([a[0] / n, a[1] / n, a[2] / n]);
            c.fixed[i] = mul(&mul(&prev_inv, &origins[i]), &al);
            prev_inv = transpose_rot(&al);
            c.kind[i] = kinds[i];
            let (lo, hi) = (lower[i], upper[i]);
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(format!(
                    "joint {i}: limits [{lo}, {hi}] are not an interval"
                ));
            }
            if kinds[i] == JointKind::Prismatic && !(lo.is_finite() && hi.is_finite()) {
                return Err(format!("joint {i}: a prismatic joint needs finite limits"));
            }
            c.lower[i] = lo;
            c.upper[i] = hi;
        }
        c.tip = mul(&prev_inv, tip);
        Ok(c)
    }

    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Pose of the tip link in the base link frame.
    pub fn fk(&self, q: &[f64]) -> Affine {
        let mut m = IDENTITY;
        for (i, &qi) in q.iter().enumerate().take(self.dof) {
            m = mul(&m, &self.fixed[i]);
            apply_joint(&mut m, self.kind[i], qi);
        }
        mul(&m, &self.tip)
    }

    /// Tip pose and the geometric Jacobian (columns: linear then angular velocity in the
    /// base frame, per joint).
    #[inline]
    fn fk_jacobian(&self, q: &[f64; MAX_DOF], jac: &mut [[f64; 6]; MAX_DOF]) -> Affine {
        let mut m = IDENTITY;
        let mut axis = [[0.0; 3]; MAX_DOF];
        let mut origin = [[0.0; 3]; MAX_DOF];
        for i in 0..self.dof {
            m = mul(&m, &self.fixed[i]);
            apply_joint(&mut m, self.kind[i], q[i]);
            axis[i] = [m[0][2], m[1][2], m[2][2]];
            origin[i] = [m[0][3], m[1][3], m[2][3]];
        }
        let t = mul(&m, &self.tip);
        let pe = [t[0][3], t[1][3], t[2][3]];
        for i in 0..self.dof {
            let z = axis[i];
            jac[i] = match self.kind[i] {
                JointKind::Revolute => {
                    let d = [
                        pe[0] - origin[i][0],
                        pe[1] - origin[i][1],
                        pe[2] - origin[i][2],
                    ];
                    [
                        z[1] * d[2] - z[2] * d[1],
                        z[2] * d[0] - z[0] * d[2],
                        z[0] * d[1] - z[1] * d[0],
                        z[0],
                        z[1],
                        z[2],
                    ]
                }
                JointKind::Prismatic => [z[0], z[1], z[2], 0.0, 0.0, 0.0],
            };
        }
        t
    }

    /// The seed box of joint `i`: its limits, cut to [-pi, pi] for wide revolute ranges.
    fn seed_range(&self, i: usize) -> (f64, f64) {
        let (lo, hi) = (self.lower[i], self.upper[i]);
        if self.kind[i] == JointKind::Revolute && hi - lo > 2.0 * PI {
            (lo.max(-PI), hi.min(PI))
        } else {
            (lo, hi)
        }
    }

    /// The canonical representative of a joint vector, or None if outside the limits.
    fn canonical(&self, q: &[f64; MAX_DOF]) -> Option<[f64; MAX_DOF]> {
        let mut out = *q;
        for i in 0..self.dof {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            let v = q[i];
            if self.kind[i] == JointKind::Revolute {
                let w = wrap(v);
                out[i] = [w, w - 2.0 * PI, w + 2.0 * PI]
                    .into_iter()
                    .find(|a| *a >= lo && *a <= hi)
                    .unwrap_or(v);
            }
            if !(out[i] >= lo && out[i] <= hi) {
                return None;
            }
        }
        Some(out)
    }

    /// Position error (m) and rotation angle (rad) of the tip at `q` against `target`.
    pub fn pose_error(&self, q: &[f64], target: &Affine) -> (f64, f64) {
        let t = self.fk(q);
        let dp = [
            target[0][3] - t[0][3],
            target[1][3] - t[1][3],
            target[2][3] - t[2][3],
        ];
        let w = rotation_error(target, &t);
        (
            (dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]).sqrt(),
            (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt(),
        )
    }

    fn distinct(&self, a: &[f64], b: &[f64], min_distance: f64) -> bool {
        (0..self.dof).any(|i| {
            let d = a[i] - b[i];
            let d = if self.kind[i] == JointKind::Revolute {
                wrap(d)
            } else {
                d
            };
            d.abs() > min_distance
        })
    }

    /// Solve one target into `out` (`max_solutions * dof` values; unused slots get NaN).
    /// Returns how many solutions were found.
    pub fn ik_one(
        &self,
        target: &Affine,
        opt: &NumericOptions,
        seeds: &SeedSet,
        warm: Option<&[f64]>,
        near: &mut Nearest,
        out: &mut [f64],
    ) -> usize {
        let w = Work {
            chain: self,
            target: *target,
            opt,
        };
        let dof = self.dof;
        out.fill(f64::NAN);
        let mut count = 0usize;
        let push = |q: &[f64; MAX_DOF], out: &mut [f64], count: &mut usize| -> bool {
            let Some(c) = self.canonical(q) else {
                return false;
            };
            let (ep, er) = self.pose_error(&c[..dof], target);
            if !(ep <= opt.tol && er <= opt.tol) {
                return false;
            }
            for k in 0..*count {
                if !self.distinct(&out[k * dof..(k + 1) * dof], &c, opt.min_distance) {
                    return false;
                }
            }
            out[*count * dof..(*count + 1) * dof].copy_from_slice(&c[..dof]);
            *count += 1;
            true
        };
        if opt.max_solutions == 0 {
            return 0;
        }
        let mut q = [0.0; MAX_DOF];
        let seven = dof == 7 && opt.redundant_samples > 0;
        // Free iterations: warm start, then the Halton seeds. For 7 joints only until the
        // first solution; 6 joints until all slots are full.
        let free_goal = if seven { 1 } else { opt.max_solutions };
        if let Some(wq) = warm {
            q[..dof].copy_from_slice(wq);
            if w.solve(&mut q, None) {
                push(&q, out, &mut count);
            }
        }
        // Nearest table entries first, then (for more solutions) the plain Halton order.
        seeds.near(target, opt.n_seeds, near);
        for i in 0..opt.n_seeds {
            if count >= free_goal {
                break;
            }
            let Some(k) = near.get(i) else {
                break;
            };
            q = seeds.q[k];
            if w.solve(&mut q, None) {
                push(&q, out, &mut count);
            }
        }
        if !seven {
            for &k in seeds.halton.iter().take(opt.n_seeds) {
                if count >= free_goal {
                    break;
                }
                if near.order.contains(&k) {
                    continue;
                }
                q = seeds.q[k as usize];
                if w.solve(&mut q, None) {
                    push(&q, out, &mut count);
                }
            }
        }
        if !seven || count == 0 || count >= opt.max_solutions {
            return count;
        }
        // 7 joints: sample the redundant joint and solve the 6-joint remainder.
        let r = opt.redundant_joint.min(dof - 1);
        let (lo, hi) = self.seed_range(r);
        let first: [f64; MAX_DOF] = {
            let mut f = [0.0; MAX_DOF];
            f[..dof].copy_from_slice(&out[..dof]);
            f
        };
        // The samples above the first solution's value in increasing order and those below
        // in decreasing order, alternately: each side walks along the self-motion, seeded by
        // its last success (continuation), then by the 2 nearest table seeds.
        let k_n = opt.redundant_samples;
        let values = (0..k_n).map(|k| lo + (k as f64 + 0.5) / k_n as f64 * (hi - lo));
        // Both are popped from the back, nearest the first solution first.
        let mut up: Vec<f64> = values.clone().filter(|v| *v >= first[r]).collect();
        let down: Vec<f64> = values.filter(|v| *v < first[r]).collect();
        up.reverse();
        let mut last = [first, first];
        let mut sides = [up, down];
        while count < opt.max_solutions && sides.iter().any(|s| !s.is_empty()) {
            for side in 0..2 {
                if count >= opt.max_solutions {
                    break;
                }
                let Some(v) = sides[side].pop() else {
                    continue;
                };
                q = last[side];
                q[r] = v;
                let mut ok = w.solve(&mut q, Some(r));
                if !ok {
                    for s in (0..2).filter_map(|i| near.get(i)) {
                        q = seeds.q[s];
                        q[r] = v;
                        if w.solve(&mut q, Some(r)) {
                            ok = true;
                            break;
                        }
                    }
                }
                if ok && push(&q, out, &mut count) {
                    last[side] = q;
                }
            }
        }
        count
    }

    /// Solve a batch of row-major 4x4 targets in parallel: `q_out` holds
    /// `N * max_solutions * dof` values, `counts` `N`.
    pub fn ik_batch(
        &self,
        targets: &[f64],
        opt: &NumericOptions,
        q_out: &mut [f64],
        counts: &mut [u32],
    ) {
        let n = counts.len();
        let per = opt.max_solutions * self.dof;
        assert_eq!(targets.len(), n * 16);
        assert_eq!(q_out.len(), n * per);
        let seeds = self.seed_table(opt.table_size.max(opt.n_seeds));
        if per == 0 {
            counts.fill(0);
            return;
        }
        q_out
            .par_chunks_mut(TASK * per)
            .zip(counts.par_chunks_mut(TASK))
            .zip(targets.par_chunks(TASK * 16))
            .for_each(|((qs, cs), ts)| {
                let mut warm: Option<usize> = None; // index in this task of the last solved
                let mut near = Nearest::default();
                for (j, c) in cs.iter_mut().enumerate() {
                    let t = affine_from_4x4(&ts[j * 16..j * 16 + 16]);
                    let (done, rest) = qs.split_at_mut(j * per);
                    let w = match (opt.warm_start, warm) {
                        (true, Some(k)) => Some(&done[k * per..k * per + self.dof]),
                        _ => None,
                    };
                    let found = self.ik_one(&t, opt, &seeds, w, &mut near, &mut rest[..per]);
                    *c = found as u32;
                    if found > 0 {
                        warm = Some(j);
                    }
                }
            });
    }
}
