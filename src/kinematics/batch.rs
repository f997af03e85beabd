//! Batch inverse kinematics: the closed form of [`inverse_all`], for `L` targets at a time.
//!
//! The scalar inverse branches on every target (which of the 8 candidates exist, whether a
//! wrist is singular, whether a solution needs polishing) and calls libm's `atan2`/`acos`
//! one at a time (a third of its profile). Here all 8 candidates of `L` targets are computed
//! side by side without branches, with a polynomial `atan2` (`lanes::atan2`), and a
//! candidate is kept by a mask: it exists, fits the joint limits and passes the FK re-check.
//!
//! Targets near a singularity, where two candidates may coincide or the closed form loses
//! digits, are recognised by a sine below [`NEAR_SINGULAR`] (or a residual that needs the
//! polish) and are redone by [`inverse_all`], which handles them. Away from them the two
//! agree: no two candidates can be equal, so there is nothing to deduplicate (the shoulder
//! branches differ by 2 phi in q1, the wrist branches by 2 q5 in q5, the elbow ones by 2 q3
//! in q3, each at least 2e-6, well above the 1e-7 of the duplicate test).

use std::f64::consts::{FRAC_PI_2, PI};
use std::mem::MaybeUninit;

use rayon::prelude::*;

use super::lanes::{atan2, F, M};
use super::{
    affine_from_4x4, inverse_all, IkOptions, UrDh, ACOS_SLACK, MAX_SOLUTIONS, POLISH_BELOW,
};

/// Below this sine of phi, q5 or q3, a target goes to the scalar inverse.
const NEAR_SINGULAR: f64 = 1e-6;

/// Values per target: a row-major 4x4 pose in, 8 x 6 joint values and 8 flags out.
const IN: usize = 16;
const OUT_Q: usize = MAX_SOLUTIONS * 6;

/// Targets per parallel task: large enough to amortise the task, small enough to balance.
const TASK: usize = 512;

type Row<const L: usize> = [F<L>; 4];
type Pose<const L: usize> = [Row<L>; 3];

/// Product of two rigid transforms given as 3x4 `[R | p]`, lane by lane.
#[inline(always)]
fn mul<const L: usize>(a: &Pose<L>, b: &Pose<L>) -> Pose<L> {
    let mut c = [[F::splat(0.0); 4]; 3];
    for i in 0..3 {
        for j in 0..4 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
        c[i][3] = c[i][3] + a[i][3];
    }
    c
}

/// Wrap into (-pi, pi], then pick the first of a, a - 2 pi, a + 2 pi within `[lo, hi]`.
///
/// The same steps as the scalar `fit_limits`, whose loops three steps each replace here:
/// every angle is within 5 pi of zero (the widest, q4 = q234 + pi - q2 - q3, is a sum of
/// four atan2 values and pi).
#[inline(always)]
fn fit<const L: usize>(angle: F<L>, lo: f64, hi: f64) -> (F<L>, M<L>) {
    let (pi, tau) = (F::splat(PI), 2.0 * PI);
    let mut a = angle;
    for _ in 0..3 {
        a = a.gt(pi).select(a - tau, a);
    }
    for _ in 0..3 {
        a = a.le(-pi).select(a + tau, a);
    }
    let (lo, hi) = (F::splat(lo), F::splat(hi));
    let within = |v: F<L>| v.ge(lo) & v.le(hi);
    let (below, above) = (a - tau, a + tau);
    let (in0, in1, in2) = (within(a), within(below), within(above));
    (in0.select(a, in1.select(below, above)), in0 | in1 | in2)
}

/// (sin, cos) of `atan2(y, x)` from its arguments.
#[inline(always)]
fn sc_of<const L: usize>(y: F<L>, x: F<L>) -> (F<L>, F<L>) {
    let r = (x * x + y * y).sqrt();
    (y / r, x / r)
}

/// Solve the `L` targets in `t` (16 values each) into `q` (48 each) and `valid` (8 each).
///
/// Returns a bit per lane that the scalar inverse must redo; its outputs here are garbage.
#[inline(always)]
fn solve_lanes<const L: usize>(
    t: &[f64],
    p: &UrDh,
    opt: &IkOptions,
    q: &mut [MaybeUninit<f64>],
    valid: &mut [MaybeUninit<bool>],
) -> u64 {
    let mut t06: Pose<L> = [[F::splat(0.0); 4]; 3];
    for (i, row) in t06.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            for l in 0..L {
                v.0[l] = t[l * IN + i * 4 + j];
            }
        }
    }
    let mut finite = M::splat(true);
    for v in t06.iter().flatten() {
        finite = finite & v.finite();
    }
    let mut redo = !finite;
    let zero = F::splat(0.0);
    let tol = F::splat(POLISH_BELOW * opt.tol);
    let polishable = F::splat(1e-4);
    let singular = F::splat(NEAR_SINGULAR);

    // Wrist centre, and the shoulder angle q1 = psi + pi/2 +- phi (see `inverse_all`).
    let p05x = t06[0][3] - p.d6 * t06[0][2];
    let p05y = t06[1][3] - p.d6 * t06[1][2];
    let r = (p05x * p05x + p05y * p05y).sqrt();
    let cphi = p.d4 / r;
    let ok_shoulder = finite & cphi.abs().le(F::splat(1.0 + ACOS_SLACK));
    let cf = cphi.clamp(-1.0, 1.0);
    let sf = ((1.0 - cf) * (1.0 + cf)).max(zero).sqrt();
    redo = redo | (ok_shoulder & sf.lt(singular));
    let psi = atan2(p05y, p05x);
    let phi = atan2(sf, cf);
    let (sp, cp) = (p05y / r, p05x / r);

    for (si, s_sign) in [1.0, -1.0].into_iter().enumerate() {
        let q1 = psi + FRAC_PI_2 + s_sign * phi;
        let (ss, cs) = (sp * cf + s_sign * cp * sf, cp * cf - s_sign * sp * sf);
        let (s1, c1) = (cs, -ss);
        // T16 = T01^-1 T06 with T01 = [[c1, 0, s1, 0], [s1, 0, -c1, 0], [0, 1, 0, d1]].
        let mut r16: Pose<L> = [[zero; 4]; 3];
        for j in 0..4 {
            r16[0][j] = c1 * t06[0][j] + s1 * t06[1][j];
            r16[1][j] = t06[2][j];
            r16[2][j] = s1 * t06[0][j] - c1 * t06[1][j];
        }
        r16[1][3] = t06[2][3] - p.d1;
        // Row 2 of R16 is the joint-1 axis in the flange frame: (s5 c6, -s5 s6, c5).
        let s5abs = (r16[2][0] * r16[2][0] + r16[2][1] * r16[2][1]).sqrt();
        let q5abs = atan2(s5abs, r16[2][2]);
        let (s5n, c5n) = sc_of(s5abs, r16[2][2]);
        redo = redo | (ok_shoulder & s5n.lt(singular));
        let q6a = atan2(-r16[2][1], r16[2][0]);
        let (s6a, c6a) = (-r16[2][1] / s5abs, r16[2][0] / s5abs);
        // The second wrist branch has -q5, q6 + pi and q2 + q3 + q4 + pi.
        let mut q234a = (zero, zero, zero);
        for (wi, w_sign) in [1.0, -1.0].into_iter().enumerate() {
            let (q5, s5, c5) = (w_sign * q5abs, w_sign * s5n, c5n);
            let (q6, s6, c6) = if wi == 0 {
                (q6a, s6a, c6a)
            } else {
                (q6a + PI, -s6a, -c6a)
            };
            // T14 = T16 T46^-1. Its translation does not depend on q5:
            // p14 = p16 + d5 (s6 x16 + c6 y16) - d6 z16, with x16, y16, z16 the columns of R16.
            let px = r16[0][3] + p.d5 * (s6 * r16[0][0] + c6 * r16[0][1]) - p.d6 * r16[0][2];
            let py = r16[1][3] + p.d5 * (s6 * r16[1][0] + c6 * r16[1][1]) - p.d6 * r16[1][2];
            let (q234, s234, c234) = if wi == 0 {
                // Column 0 of R14 = R16 R46^T: R16 times row 0 of R46, (c5 c6, -c5 s6, -s5).
                let x = r16[0][0] * (c5 * c6) - r16[0][1] * (c5 * s6) - r16[0][2] * s5;
                let y = r16[1][0] * (c5 * c6) - r16[1][1] * (c5 * s6) - r16[1][2] * s5;
                let (sy, cx) = sc_of(y, x);
                q234a = (atan2(y, x), sy, cx);
                q234a
            } else {
                (q234a.0 + PI, -q234a.1, -q234a.2)
            };

            // FK re-check of the orientation (shared by both elbows): T06 = T04 T46.
            let t04: Pose<L> = [
                [c1 * c234, s1, c1 * s234, s1 * p.d4],
                [s1 * c234, -c1, s1 * s234, -c1 * p.d4],
                [s234, zero, -c234, F::splat(p.d1)],
            ];
            let t46: Pose<L> = [
                [c5 * c6, -c5 * s6, -s5, -p.d6 * s5],
                [s5 * c6, -s5 * s6, c5, p.d6 * c5],
                [-s6, -c6, zero, F::splat(p.d5)],
            ];
            let t06_rot = mul(&t04, &t46);
            let mut err_rot = zero;
            for i in 0..3 {
                for j in 0..3 {
                    err_rot = err_rot.max_nan((t06_rot[i][j] - t06[i][j]).abs());
                }
            }

            // The planar elbow of joints 2 and 3.
            let c3 = (px * px + py * py - (p.a2 * p.a2 + p.a3 * p.a3)) / (2.0 * p.a2 * p.a3);
            let ok_elbow = ok_shoulder & c3.abs().le(F::splat(1.0 + ACOS_SLACK));
            let c3r = c3.clamp(-1.0, 1.0);
            let s3abs = ((1.0 - c3r) * (1.0 + c3r)).max(zero).sqrt();
            redo = redo | (ok_elbow & s3abs.lt(singular));
            let q3abs = atan2(s3abs, c3r);
            let toward_wrist = atan2(py, px);
            let (s_tw, c_tw) = sc_of(py, px);
            let (by, bx) = (p.a3 * s3abs, p.a2 + p.a3 * c3r);
            let beta = atan2(by, bx);
            let (s_b, c_b) = sc_of(by, bx);
            for (ei, e_sign) in [1.0, -1.0].into_iter().enumerate() {
                let q3 = e_sign * q3abs;
                let q2 = toward_wrist - e_sign * beta;
                let q4 = q234 - q2 - q3;
                // Position re-check, with the sines and cosines of q2 and q2 + q3 from the
                // difference and sum formulas.
                let sb = e_sign * s_b;
                let (s2, c2) = (s_tw * c_b - c_tw * sb, c_tw * c_b + s_tw * sb);
                let s3 = e_sign * s3abs;
                let (s23, c23) = (s2 * c3r + c2 * s3, c2 * c3r - s2 * s3);
                let (dx, dy) = (p.a2 * c2 + p.a3 * c23, p.a2 * s2 + p.a3 * s23);
                let ex = (t06_rot[0][3] + c1 * dx - t06[0][3]).abs();
                let ey = (t06_rot[1][3] + s1 * dx - t06[1][3]).abs();
                let ez = (t06_rot[2][3] + dy - t06[2][3]).abs();
                let err = err_rot.max_nan(ex).max_nan(ey).max_nan(ez);

                let raw = [q1, q2, q3, q4, q5, q6];
                let mut fitted = ok_elbow;
                let mut joints = [zero; 6];
                for j in 0..6 {
                    let (v, ok) = fit(raw[j], opt.lower[j], opt.upper[j]);
                    joints[j] = v;
                    fitted = fitted & ok;
                }
                let keep = fitted & err.le(tol);
                redo = redo | (fitted & err.gt(tol) & err.lt(polishable));
                let slot = si * 4 + wi * 2 + ei;
                for (j, v) in joints.iter().enumerate() {
                    let v = keep.select(*v, zero);
                    for l in 0..L {
                        q[l * OUT_Q + slot * 6 + j].write(v.0[l]);
                    }
                }
                for l in 0..L {
                    valid[l * MAX_SOLUTIONS + slot].write(keep.lane(l));
                }
            }
        }
    }
    (0..L).fold(0u64, |bits, l| bits | (u64::from(redo.lane(l)) << l))
}

/// Write the scalar inverse's answer for one target.
fn solve_one(
    t: &[f64],
    p: &UrDh,
    opt: &IkOptions,
    q: &mut [MaybeUninit<f64>],
    valid: &mut [MaybeUninit<bool>],
) {
    let sols = inverse_all(&affine_from_4x4(t), p, opt);
    for (s, sol) in sols.iter().enumerate() {
        valid[s].write(sol.is_some());
        for (j, v) in sol.unwrap_or([0.0; 6]).into_iter().enumerate() {
            q[s * 6 + j].write(v);
        }
    }
}

/// Solve `t` in groups of `L` lanes, then what is left one lane at a time (every width
/// rounds alike, so a target's answer does not depend on where in the batch it is), and redo
/// the flagged targets with the scalar inverse.
#[inline(always)]
fn solve_all<const L: usize>(
    t: &[f64],
    p: &UrDh,
    opt: &IkOptions,
    q: &mut [MaybeUninit<f64>],
    valid: &mut [MaybeUninit<bool>],
) {
    let n = t.len() / IN;
    let full = n / L * L;
    solve_groups::<L>(
        &t[..full * IN],
        p,
        opt,
        &mut q[..full * OUT_Q],
        &mut valid[..full * MAX_SOLUTIONS],
    );
    solve_groups::<1>(
        &t[full * IN..],
        p,
        opt,
        &mut q[full * OUT_Q..],
        &mut valid[full * MAX_SOLUTIONS..],
    );
}

/// [`solve_lanes`] over consecutive groups of `L` targets (`t` holds a multiple of `L`).
#[inline(always)]
fn solve_groups<const L: usize>(
    t: &[f64],
    p: &UrDh,
    opt: &IkOptions,
    q: &mut [MaybeUninit<f64>],
    valid: &mut [MaybeUninit<bool>],
) {
    let groups = t
        .chunks_exact(L * IN)
        .zip(q.chunks_exact_mut(L * OUT_Q))
        .zip(valid.chunks_exact_mut(L * MAX_SOLUTIONS));
    for ((tg, qg), vg) in groups {
        let bits = solve_lanes::<L>(tg, p, opt, qg, vg);
        for l in (0..L).filter(|l| bits >> l & 1 == 1) {
            solve_one(
                &tg[l * IN..(l + 1) * IN],
                p,
                opt,
                &mut qg[l * OUT_Q..(l + 1) * OUT_Q],
                &mut vg[l * MAX_SOLUTIONS..(l + 1) * MAX_SOLUTIONS],
            );
        }
    }
}

/// `solve_all::<L>` compiled for a target feature (called only when the CPU has it).
macro_rules! solve_all_with {
    ($name:ident, $feature:literal, $lanes:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feature)]
        fn $name(
            t: &[f64],
            p: &UrDh,
            opt: &IkOptions,
            q: &mut [MaybeUninit<f64>],
            valid: &mut [MaybeUninit<bool>],
        ) {
            solve_all::<$lanes>(t, p, opt, q, valid)
        }
    };
}
solve_all_with!(solve_all_avx512, "avx512f", 8);
solve_all_with!(solve_all_avx2, "avx2", 4);

/// A vector instruction set the batch inverse can be compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// 8 lanes of AVX-512F.
    Avx512,
    /// 4 lanes of AVX2.
    Avx2,
    /// 2 lanes of what every CPU of the target has (SSE2 on x86-64, NEON on aarch64).
    Baseline,
    /// No lanes: [`inverse_all`] one target at a time, with libm's atan2 and acos. The
    /// reference the lanes are measured against; the same solutions, to rounding.
    Scalar,
}

impl Isa {
    pub const ALL: [Isa; 4] = [Isa::Avx512, Isa::Avx2, Isa::Baseline, Isa::Scalar];

    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Baseline => "baseline",
            Isa::Scalar => "scalar",
        }
    }

    pub fn from_name(name: &str) -> Option<Isa> {
        Isa::ALL.into_iter().find(|i| i.name() == name)
    }

    /// Whether this CPU can run it.
    pub fn supported(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            Isa::Baseline | Isa::Scalar => true,
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest one this CPU supports (what the batch functions use by default).
    pub fn best() -> Isa {
        Isa::ALL
            .into_iter()
            .find(|i| i.supported())
            .unwrap_or(Isa::Baseline)
    }
}

/// [`inverse_batch_par`] on this thread, into possibly-uninitialised outputs.
fn inverse_batch_uninit(
    isa: Isa,
    t: &[f64],
    p: &UrDh,
    opt: &IkOptions,
    q: &mut [MaybeUninit<f64>],
    valid: &mut [MaybeUninit<bool>],
) {
    let n = t.len() / IN;
    assert!(
        t.len() == n * IN && q.len() == n * OUT_Q && valid.len() == n * MAX_SOLUTIONS,
        "inverse_batch_par: buffers for different numbers of targets"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if isa == Isa::Avx512 && isa.supported() {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { solve_all_avx512(t, p, opt, q, valid) };
        }
        if isa == Isa::Avx2 && isa.supported() {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { solve_all_avx2(t, p, opt, q, valid) };
        }
    }
    if isa == Isa::Scalar {
        for ((tk, qk), vk) in t
            .chunks_exact(IN)
            .zip(q.chunks_exact_mut(OUT_Q))
            .zip(valid.chunks_exact_mut(MAX_SOLUTIONS))
        {
            solve_one(tk, p, opt, qk, vk);
        }
        return;
    }
    solve_all::<2>(t, p, opt, q, valid)
}

/// [`inverse_batch_par`] into possibly-uninitialised outputs (every element is written).
pub fn inverse_batch_par_uninit(
    isa: Isa,
    t: &[f64],
    p: &UrDh,
    opt: &IkOptions,
    q: &mut [MaybeUninit<f64>],
    valid: &mut [MaybeUninit<bool>],
) {
    q.par_chunks_mut(TASK * OUT_Q)
        .zip(valid.par_chunks_mut(TASK * MAX_SOLUTIONS))
        .zip(t.par_chunks(TASK * IN))
        .for_each(|((qk, vk), tk)| inverse_batch_uninit(isa, tk, p, opt, qk, vk));
}

/// Every IK branch for each target of `t` (row-major 4x4 poses, 16 values each), over the
/// rayon thread pool: slot `k` of target `i` goes to `q[i * 48 + 6 k ..][..6]` and
/// `valid[i * 8 + k]`, with zeros in invalid slots. Every slot is written, so reused buffers
/// hold nothing stale.
///
/// The result is the same set of solutions as [`inverse_all`] returns target by target,
/// and bit for bit the same for every vector `isa` ([`Isa::best`] is the fastest); an `isa`
/// this CPU lacks runs as `Baseline`.
///
/// # Panics
/// When the slices do not hold the same number of targets.
pub fn inverse_batch_par(
    isa: Isa,
    t: &[f64],
    p: &UrDh,
    opt: &IkOptions,
    q: &mut [f64],
    valid: &mut [bool],
) {
    inverse_batch_par_uninit(isa, t, p, opt, as_uninit(q), as_uninit(valid));
}

/// View initialised outputs as possibly-uninitialised ones, to be overwritten.
fn as_uninit<T: Copy>(v: &mut [T]) -> &mut [MaybeUninit<T>] {
    // SAFETY: MaybeUninit<T> has T's layout, and the batch functions only ever write
    // initialised values through the view (never `uninit()`), so `v` stays initialised.
    unsafe { &mut *(v as *mut [T] as *mut [MaybeUninit<T>]) }
}

#[cfg(test)]
mod tests {
    use super::super::{forward, forward_chain, lcg, pose_error};
    use super::*;

    /// Flange poses of joint vectors, flattened as the batch reads them.
    fn targets(qs: &[[f64; 6]]) -> Vec<f64> {
        let mut t = Vec::with_capacity(qs.len() * IN);
        for q in qs {
            let a = forward(q, &UrDh::UR5E);
            for row in a {
                t.extend_from_slice(&row);
            }
            t.extend_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        }
        t
    }

    fn solve<const L: usize>(t: &[f64], opt: &IkOptions) -> (Vec<f64>, Vec<bool>) {
        let n = t.len() / IN;
        let (mut q, mut v) = (vec![f64::NAN; n * OUT_Q], vec![true; n * MAX_SOLUTIONS]);
        solve_all::<L>(t, &UrDh::UR5E, opt, as_uninit(&mut q), as_uninit(&mut v));
        (q, v)
    }

    fn same_angle(a: f64, b: f64) -> bool {
        let d = (a - b).abs();
        d < 1e-9 || (d - 2.0 * PI).abs() < 1e-9 || (d - 4.0 * PI).abs() < 1e-9
    }

    /// Random joint vectors, and ones built from angles where branches meet (0, pi/2, pi).
    fn configurations(n: usize, seed: u64) -> Vec<[f64; 6]> {
        let special = [
            0.0,
            PI,
            -PI,
            PI / 2.0,
            -PI / 2.0,
            1e-9,
            -1e-9,
            1e-7,
            0.3,
            -2.0,
        ];
        let mut s = seed;
        (0..n)
            .map(|k| {
                let mut q = [0.0; 6];
                for v in q.iter_mut() {
                    *v = if k % 2 == 0 {
                        (lcg(&mut s) * 2.0 - 1.0) * PI
                    } else {
                        special[(lcg(&mut s) * special.len() as f64) as usize]
                    };
                }
                q
            })
            .collect()
    }

    #[test]
    fn batch_agrees_with_the_scalar_inverse() {
        for opt in [
            IkOptions::default(),
            IkOptions {
                // Limits away from the special angles: a solution exactly at a limit may
                // fall either side of it by a rounding.
                lower: [-3.0, -3.0, -2.8, -3.05, -1.0, -3.0],
                upper: [3.0, 0.2, 2.8, 3.05, 2.5, 3.0],
                ..IkOptions::default()
            },
        ] {
            let qs = configurations(4000, 5);
            let t = targets(&qs);
            let (q, v) = solve::<4>(&t, &opt);
            for k in 0..qs.len() {
                let sols = inverse_all(
                    &affine_from_4x4(&t[k * IN..(k + 1) * IN]),
                    &UrDh::UR5E,
                    &opt,
                );
                for (s, sol) in sols.iter().enumerate() {
                    let got = &q[k * OUT_Q + s * 6..k * OUT_Q + s * 6 + 6];
                    assert_eq!(
                        v[k * MAX_SOLUTIONS + s],
                        sol.is_some(),
                        "target {k} slot {s}: q {:?}, {opt:?}, batch {got:?}",
                        qs[k]
                    );
                    match sol {
                        Some(want) => assert!(
                            got.iter().zip(want).all(|(a, b)| same_angle(*a, *b)),
                            "target {k} slot {s}: {got:?} against {want:?}"
                        ),
                        None => assert!(got.iter().all(|&a| a == 0.0)),
                    }
                }
            }
        }
    }

    #[test]
    fn every_batch_solution_passes_the_link_chain_model() {
        let opt = IkOptions::default();
        let qs = configurations(20000, 9);
        let t = targets(&qs);
        let (q, v) = solve::<8>(&t, &opt);
        for k in 0..qs.len() {
            let goal = affine_from_4x4(&t[k * IN..(k + 1) * IN]);
            let mut found = 0;
            for s in 0..MAX_SOLUTIONS {
                if v[k * MAX_SOLUTIONS + s] {
                    let sol: [f64; 6] = q[k * OUT_Q + s * 6..k * OUT_Q + s * 6 + 6]
                        .try_into()
                        .unwrap();
                    let (ep, er) = pose_error(&forward_chain(&sol, &UrDh::UR5E), &goal);
                    assert!(
                        ep <= 1e-9 && er <= 1e-9,
                        "target {k} slot {s}: {ep:e} m, {er:e}"
                    );
                    found += 1;
                }
            }
            assert!(found >= 1, "no solution for {:?}", qs[k]);
        }
    }

    #[test]
    fn every_width_and_batch_position_gives_identical_bits() {
        let opt = IkOptions::default();
        let qs = configurations(203, 13); // not a multiple of any width: tails are used
        let t = targets(&qs);
        let reference = solve::<1>(&t, &opt);
        assert_eq!(solve::<2>(&t, &opt), reference);
        assert_eq!(solve::<4>(&t, &opt), reference);
        assert_eq!(solve::<8>(&t, &opt), reference);
        // And through the entry points, compiled for each instruction set this CPU has.
        for isa in Isa::ALL
            .into_iter()
            .filter(|&i| i.supported() && i != Isa::Scalar)
        {
            let mut q = vec![0.0; qs.len() * OUT_Q];
            let mut v = vec![false; qs.len() * MAX_SOLUTIONS];
            inverse_batch_par(isa, &t, &UrDh::UR5E, &opt, &mut q, &mut v);
            assert!((q, v) == reference, "{isa:?} differs");
        }
        let (mut q1, mut v1) = (vec![0.0; OUT_Q], vec![false; MAX_SOLUTIONS]);
        inverse_batch_par(
            Isa::best(),
            &t[7 * IN..8 * IN],
            &UrDh::UR5E,
            &opt,
            &mut q1,
            &mut v1,
        );
        assert_eq!(q1, reference.0[7 * OUT_Q..8 * OUT_Q]);
        assert_eq!(v1, reference.1[7 * MAX_SOLUTIONS..8 * MAX_SOLUTIONS]);
    }

    #[test]
    fn nonfinite_and_unreachable_targets_have_no_solution() {
        let mut t = targets(&[[0.1, -1.0, 1.0, -0.5, 1.0, 0.2]; 4]);
        t[3] = f64::NAN;
        t[IN + 5] = f64::INFINITY;
        t[2 * IN + 3] = 5.0; // 5 m away
        let (q, v) = solve::<4>(&t, &IkOptions::default());
        assert!(q.iter().all(|x| x.is_finite()));
        assert!(v[..3 * MAX_SOLUTIONS].iter().all(|&b| !b));
        assert!(v[3 * MAX_SOLUTIONS..].iter().any(|&b| b));
    }
}
