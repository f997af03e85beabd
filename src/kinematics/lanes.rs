//! Fixed-width lanes of `f64` for the batch inverse: `L` targets are solved side by side.
//!
//! Every operation is a plain loop over `[f64; L]` marked `#[inline(always)]`, so that inside
//! a function compiled for AVX2 or AVX-512 (see `batch`) LLVM turns each one into a single
//! vector instruction, and elsewhere into SSE2/NEON or scalar code. No operation is fused
//! (no `mul_add`): every lane width rounds exactly like the scalar `L = 1`, so a target's
//! result never depends on which lane, batch or instruction set solved it.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// `L` doubles.
#[derive(Clone, Copy, Debug)]
pub struct F<const L: usize>(pub [f64; L]);

/// `L` lane masks, each all ones (true) or all zeros (false), as vector compares produce.
#[derive(Clone, Copy, Debug)]
pub struct M<const L: usize>(pub [u64; L]);

/// `[expr for l in 0..len]` as a plain loop. `array::from_fn` and `array::map` take a
/// closure that LLVM may leave out of line, and then every lane operation is a call.
macro_rules! each {
    ($l:ident, $len:expr, $zero:expr => $e:expr) => {{
        let mut out = [$zero; $len];
        for $l in 0..$len {
            out[$l] = $e;
        }
        out
    }};
}

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const L: usize> $trait for F<L> {
            type Output = F<L>;
            #[inline(always)]
            fn $method(self, rhs: F<L>) -> F<L> {
                F(each!(l, L, 0.0 => self.0[l] $op rhs.0[l]))
            }
        }
        impl<const L: usize> $trait<f64> for F<L> {
            type Output = F<L>;
            #[inline(always)]
            fn $method(self, rhs: f64) -> F<L> {
                F(each!(l, L, 0.0 => self.0[l] $op rhs))
            }
        }
        impl<const L: usize> $trait<F<L>> for f64 {
            type Output = F<L>;
            #[inline(always)]
            fn $method(self, rhs: F<L>) -> F<L> {
                F(each!(l, L, 0.0 => self $op rhs.0[l]))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl<const L: usize> Neg for F<L> {
    type Output = F<L>;
    #[inline(always)]
    fn neg(self) -> F<L> {
        F(each!(l, L, 0.0 => -self.0[l]))
    }
}

#[inline(always)]
fn mask_of(b: bool) -> u64 {
    if b {
        u64::MAX
    } else {
        0
    }
}

macro_rules! compare {
    ($name:ident, $op:tt) => {
        #[inline(always)]
        pub fn $name(self, rhs: F<L>) -> M<L> {
            M(each!(l, L, 0 => mask_of(self.0[l] $op rhs.0[l])))
        }
    };
}

impl<const L: usize> F<L> {
    #[inline(always)]
    pub fn splat(v: f64) -> F<L> {
        F([v; L])
    }

    #[inline(always)]
    pub fn sqrt(self) -> F<L> {
        F(each!(l, L, 0.0 => self.0[l].sqrt()))
    }

    #[inline(always)]
    pub fn abs(self) -> F<L> {
        F(each!(l, L, 0.0 => self.0[l].abs()))
    }

    /// Lane-wise maximum; NaN in `self` gives `rhs`, as `maxpd` does.
    #[inline(always)]
    pub fn max(self, rhs: F<L>) -> F<L> {
        F(each!(l, L, 0.0 => {
            if self.0[l] > rhs.0[l] {
                self.0[l]
            } else {
                rhs.0[l]
            }
        }))
    }

    /// Lane-wise maximum that keeps NaN: a NaN operand gives NaN.
    #[inline(always)]
    pub fn max_nan(self, rhs: F<L>) -> F<L> {
        F(each!(l, L, 0.0 => {
            let (a, b) = (self.0[l], rhs.0[l]);
            if a > b || a.is_nan() {
                a
            } else {
                b
            }
        }))
    }

    /// Clamp into `[lo, hi]`; NaN stays NaN.
    #[inline(always)]
    pub fn clamp(self, lo: f64, hi: f64) -> F<L> {
        F(each!(l, L, 0.0 => {
            let v = self.0[l];
            if v < lo {
                lo
            } else if v > hi {
                hi
            } else {
                v
            }
        }))
    }

    compare!(lt, <);
    compare!(le, <=);
    compare!(gt, >);
    compare!(ge, >=);

    /// True where the lane is finite (neither NaN nor infinite).
    #[inline(always)]
    pub fn finite(self) -> M<L> {
        M(each!(l, L, 0 => mask_of(self.0[l].abs() < f64::INFINITY)))
    }

    /// True where the sign bit is set (also for -0.0 and negative NaN).
    #[inline(always)]
    pub fn sign_negative(self) -> M<L> {
        M(each!(l, L, 0 => mask_of(self.0[l].is_sign_negative())))
    }

    /// The magnitude of `self` with the sign of `sign`.
    #[inline(always)]
    pub fn copysign(self, sign: F<L>) -> F<L> {
        F(each!(l, L, 0.0 => self.0[l].copysign(sign.0[l])))
    }
}

impl<const L: usize> M<L> {
    #[inline(always)]
    pub fn splat(b: bool) -> M<L> {
        M([mask_of(b); L])
    }

    /// `a` where the mask is set, else `b` (a bitwise blend).
    #[inline(always)]
    pub fn select(self, a: F<L>, b: F<L>) -> F<L> {
        F(each!(l, L, 0.0 => {
            f64::from_bits((a.0[l].to_bits() & self.0[l]) | (b.0[l].to_bits() & !self.0[l]))
        }))
    }

    #[inline(always)]
    pub fn lane(self, l: usize) -> bool {
        self.0[l] != 0
    }
}

impl<const L: usize> BitAnd for M<L> {
    type Output = M<L>;
    #[inline(always)]
    fn bitand(self, rhs: M<L>) -> M<L> {
        M(each!(l, L, 0 => self.0[l] & rhs.0[l]))
    }
}

impl<const L: usize> BitOr for M<L> {
    type Output = M<L>;
    #[inline(always)]
    fn bitor(self, rhs: M<L>) -> M<L> {
        M(each!(l, L, 0 => self.0[l] | rhs.0[l]))
    }
}

impl<const L: usize> Not for M<L> {
    type Output = M<L>;
    #[inline(always)]
    fn not(self) -> M<L> {
        M(each!(l, L, 0 => !self.0[l]))
    }
}

/// Coefficients of `G(z) = (atan(sqrt z) / sqrt z - 1) / z` on `z in [0, tan^2(pi/8)]`,
/// lowest power first: a degree-10 Chebyshev fit made by `tools/atan_coefficients.py`.
/// With them, `atan(u) = u + u z G(z)` for `|u| <= tan(pi/8)` is within 5e-17 of the exact
/// value (the script checks it against a 50-digit series), i.e. at float64 rounding.
const ATAN_G: [f64; 11] = [
    -0.3333333333333335,
    0.19999999999996815,
    -0.14285714284955728,
    0.11111111039382242,
    -0.09090905577789848,
    0.07692206606588207,
    -0.06664841459947057,
    0.058610027663728734,
    -0.05100269245681807,
    0.03965572205667133,
    -0.019690822004180538,
];

/// tan(pi/8) = sqrt(2) - 1.
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;

/// Four-quadrant arctangent of `y / x` in `[-pi, pi]`, lane by lane, without branches.
///
/// Agrees with `f64::atan2` to a few units in the last place for finite inputs, including
/// the signed zeros (`atan2(-0, -1) = -pi`); `atan2(0, 0)` is 0. Infinite inputs are not
/// supported (the batch inverse sends non-finite targets to the scalar path).
#[inline(always)]
pub fn atan2<const L: usize>(y: F<L>, x: F<L>) -> F<L> {
    let (ax, ay) = (x.abs(), y.abs());
    // Fold into the first octant: t = lo / hi in [0, 1].
    let swap = ay.gt(ax);
    let (lo, hi) = (swap.select(ax, ay), swap.select(ay, ax));
    // Above tan(pi/8), atan(t) = pi/4 + atan((t - 1) / (t + 1)); one division serves both.
    let big = lo.gt(hi * TAN_PI_8);
    let num = big.select(lo - hi, lo);
    let den = big.select(lo + hi, hi);
    // Only x = y = 0 gives 0 / 0 here.
    let u = hi.gt(F::splat(0.0)).select(num / den, F::splat(0.0));
    let z = u * u;
    let mut g = F::splat(ATAN_G[10]);
    for &c in ATAN_G[..10].iter().rev() {
        g = g * z + c;
    }
    let octant = big.select(F::splat(FRAC_PI_4), F::splat(0.0)) + (u + u * z * g);
    let quadrant = swap.select(FRAC_PI_2 - octant, octant);
    let half = x.sign_negative().select(PI - quadrant, quadrant);
    half.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::super::lcg;
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    #[test]
    fn atan2_matches_libm_over_every_octant() {
        let mut s = 3u64;
        let mut worst = 0.0f64;
        for i in 0..2_000_000 {
            let a = lcg(&mut s) * 2.0 * PI - PI;
            // Radii from 1e-12 to 1e3 so the ratio, not the scale, is what is tested.
            let r = 10f64.powf(-12.0 + 15.0 * ((i % 1000) as f64) / 1000.0);
            let (y, x) = (r * a.sin(), r * a.cos());
            let got = atan2(F([y]), F([x])).0[0];
            let want = y.atan2(x);
            let err = ulps(got, want);
            assert!(
                err <= 2.0,
                "atan2({y}, {x}) = {got}, libm {want}: {err} ulp"
            );
            worst = worst.max(err);
        }
        // The bound is reached: the comparison is not vacuous.
        assert!(worst >= 0.5, "worst error {worst} ulp");
    }

    #[test]
    fn atan2_special_values() {
        let cases = [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, -0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1e-300, 1.0),
            (1.0, 1e-300),
            (TAN_PI_8, 1.0),
            (1.0, TAN_PI_8),
            (0.0, 0.0),
            (-0.0, -0.0),
        ];
        for (y, x) in cases {
            let got = atan2(F([y]), F([x])).0[0];
            let want = y.atan2(x);
            assert!(
                (got - want).abs() <= 4e-16 && got.is_sign_negative() == want.is_sign_negative(),
                "atan2({y}, {x}) = {got}, libm {want}"
            );
        }
    }

    #[test]
    fn lanes_round_like_a_single_lane() {
        let ys = F([0.3, -2.0, 1e-9, -0.0, 5.0, 0.7, -0.1, 3.0]);
        let xs = F([-1.0, 0.5, 1.0, -3.0, -0.2, 0.7, -0.1, 1e-12]);
        let wide = atan2(ys, xs);
        for l in 0..8 {
            let one = atan2(F([ys.0[l]]), F([xs.0[l]])).0[0];
            assert_eq!(wide.0[l].to_bits(), one.to_bits());
        }
    }
}
