//! One Levenberg-Marquardt descent from a seed (see the module documentation).

use super::{rotation_error, Work, MAX_DOF};
use crate::kinematics::Affine;

impl Work<'_> {
    /// Pose error of `t` against the target: position then rotation vector.
    #[inline]
    pub(super) fn error(&self, t: &Affine) -> [f64; 6] {
        let g = &self.target;
        let w = rotation_error(g, t);
        [
            g[0][3] - t[0][3],
            g[1][3] - t[1][3],
            g[2][3] - t[2][3],
            w[0],
            w[1],
            w[2],
        ]
    }

    /// Levenberg-Marquardt from `q` (in place); `locked` keeps one joint fixed. True when
    /// the error is within the tolerance (the caller re-checks the canonical form).
    pub(super) fn solve(&self, q: &mut [f64; MAX_DOF], locked: Option<usize>) -> bool {
        let c = self.chain;
        let dof = c.dof;
        for (i, qi) in q.iter_mut().enumerate().take(dof) {
            *qi = qi.clamp(c.lower[i], c.upper[i]);
        }
        let mut jac = [[0.0; 6]; MAX_DOF];
        let t = c.fk_jacobian(q, &mut jac);
        let mut e = self.error(&t);
        let mut en = norm2(&e);
        let converged = (self.opt.tol * CONVERGED).powi(2);
        let accept = self.opt.tol * self.opt.tol;
        let mut mu = MU0;
        if let Some(r) = locked {
            jac[r] = [0.0; 6];
        }
        let mut new_jac = [[0.0; 6]; MAX_DOF];
        #[cfg(test)]
        prof::bump(0);
        for it in 0..self.opt.max_iters {
            #[cfg(test)]
            prof::bump(1);
            if split_ok(&e, converged) {
                return true;
            }
            // A seed that converges does so quadratically once near: one still a centimetre
            // (or 10 mrad) off after STALL_AFTER steps is in a local minimum or on a limit.
            if it >= STALL_AFTER && en > STALL_ERROR2 {
                return false;
            }
            // (J J^T + lambda I) y = e; dq = J^T y.
            let lambda = mu * 0.5 * en + 1e-12;
            let Some(mut dq) = damped_step(&jac, &e, lambda) else {
                return false;
            };
            // Joints on a limit that the step pushes further out are dropped and the step
            // recomputed with the others, until none is (an active set).
            let mut held = jac;
            for _ in 0..ROUNDS {
                let mut any = false;
                for i in 0..dof {
                    if held[i] != [0.0; 6]
                        && ((q[i] <= c.lower[i] && dq[i] < 0.0)
                            || (q[i] >= c.upper[i] && dq[i] > 0.0))
                    {
                        held[i] = [0.0; 6];
                        any = true;
                    }
                }
                if !any {
                    break;
                }
                match damped_step(&held, &e, lambda) {
                    Some(d) => dq = d,
                    None => return false,
                }
            }
            let mut qn = *q;
            for i in 0..dof {
                qn[i] = (q[i] + dq[i]).clamp(c.lower[i], c.upper[i]);
            }
            let tn = c.fk_jacobian(&qn, &mut new_jac);
            let en_new_e = self.error(&tn);
            let en_new = norm2(&en_new_e);
            if en_new < en {
                *q = qn;
                e = en_new_e;
                en = en_new;
                jac = new_jac;
                if let Some(r) = locked {
                    jac[r] = [0.0; 6];
                }
                mu = (mu * 0.3).max(1e-6);
            } else {
                mu *= 10.0;
                if mu > 1e8 {
                    break;
                }
            }
        }
        split_ok(&e, accept)
    }
}

/// A seed stops once both error parts are within this share of the tolerance (one more
/// Gauss-Newton step would square the error; the FK re-check uses the full tolerance).
const CONVERGED: f64 = 1e-1;

const ROUNDS: usize = 3;

/// The damped least-squares step `J^T (J J^T + lambda I)^-1 e` (columns of `jac` per joint;
/// unused columns are zero, so all `MAX_DOF` are summed and the loops have fixed bounds).
#[inline(always)]
fn damped_step(jac: &[[f64; 6]; MAX_DOF], e: &[f64; 6], lambda: f64) -> Option<[f64; MAX_DOF]> {
    let mut a = [[0.0; 6]; 6];
    for col in jac {
        for r in 0..6 {
            for s in 0..6 {
                a[r][s] += col[r] * col[s];
            }
        }
    }
    for (r, row) in a.iter_mut().enumerate() {
        row[r] += lambda;
    }
    let mut y = *e;
    if !cholesky_solve(&mut a, &mut y) {
        return None;
    }
    Some(std::array::from_fn(|i| {
        let c = &jac[i];
        c[0] * y[0] + c[1] * y[1] + c[2] * y[2] + c[3] * y[3] + c[4] * y[4] + c[5] * y[5]
    }))
}

/// The first damping factor (0.01: fewer refused steps than 1 on the Panda profile).
const MU0: f64 = 0.01;

/// Steps after which a seed still [`STALL_ERROR2`] (squared error) off is abandoned.
const STALL_AFTER: usize = 6;
const STALL_ERROR2: f64 = 1e-3;

#[inline]
fn norm2(e: &[f64; 6]) -> f64 {
    e.iter().map(|x| x * x).sum()
}

/// Position and rotation parts each within `tol2` (squared).
#[inline]
fn split_ok(e: &[f64; 6], tol2: f64) -> bool {
    e[0] * e[0] + e[1] * e[1] + e[2] * e[2] <= tol2
        && e[3] * e[3] + e[4] * e[4] + e[5] * e[5] <= tol2
}

/// Solve `A x = b` for a symmetric positive definite 6x6 `A` (lower triangle used) in place.
#[inline]
#[allow(clippy::needless_range_loop)] // index loops read as the textbook algorithm
fn cholesky_solve(a: &mut [[f64; 6]; 6], b: &mut [f64; 6]) -> bool {
    let mut inv = [0.0; 6];
    for j in 0..6 {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        inv[j] = 1.0 / d.sqrt();
        for i in j + 1..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s * inv[j];
        }
    }
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i][k] * b[k];
        }
        b[i] = s * inv[i];
    }
    for i in (0..6).rev() {
        let mut s = b[i];
        for k in i + 1..6 {
            s -= a[k][i] * b[k];
        }
        b[i] = s * inv[i];
    }
    true
}

/// Counters of the profile test: seeds started and iterations, per thread.
#[cfg(test)]
pub(crate) mod prof {
    use std::cell::Cell;
    thread_local! { static C: [Cell<u64>; 2] = Default::default(); }
    pub fn bump(i: usize) {
        C.with(|c| c[i].set(c[i].get() + 1));
    }
    pub fn get() -> [u64; 2] {
        C.with(|c| [c[0].get(), c[1].get()])
    }
}
