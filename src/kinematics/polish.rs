//! The Newton polish of a closed-form UR solution (near singularities the closed form
//! loses digits; a few Gauss-Newton steps on the pose residual restore them).

use super::*;

/// Pose residual as a 6-vector: position error and the rotation error's axis-angle vector.
fn residual(q: &[f64; 6], target: &Affine, p: &UrDh) -> [f64; 6] {
    let t = forward(q, p);
    // R_err = R_target R^T; its skew part gives the small rotation still missing.
    let mut re = [[0.0; 3]; 3];
    for (i, row) in re.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| target[i][k] * t[j][k]).sum();
        }
    }
    [
        target[0][3] - t[0][3],
        target[1][3] - t[1][3],
        target[2][3] - t[2][3],
        0.5 * (re[2][1] - re[1][2]),
        0.5 * (re[0][2] - re[2][0]),
        0.5 * (re[1][0] - re[0][1]),
    ]
}

/// Refine a near-solution with damped Gauss-Newton steps (finite-difference Jacobian);
/// returns it only when it then meets the tolerance within the joint limits.
#[allow(clippy::needless_range_loop)] // dense 6x7 elimination reads best with indices
#[cold]
#[inline(never)] // rare (near singularities): keep it out of the hot loop
pub(super) fn polish(
    mut q: [f64; 6],
    target: &Affine,
    p: &UrDh,
    opt: &IkOptions,
) -> Option<[f64; 6]> {
    const H: f64 = 1e-7;
    for _ in 0..8 {
        let e = residual(&q, target, p);
        let mut jac = [[0.0; 6]; 6]; // jac[row][joint]
        for j in 0..6 {
            let mut qh = q;
            qh[j] += H;
            let eh = residual(&qh, target, p);
            for r in 0..6 {
                jac[r][j] = (e[r] - eh[r]) / H; // d(FK)/dq = -d(residual)/dq
            }
        }
        // (J^T J + mu I) dq = J^T e, solved by Gaussian elimination with partial pivoting.
        let mut a = [[0.0; 7]; 6];
        for i in 0..6 {
            for k in 0..6 {
                a[i][k] = (0..6).map(|r| jac[r][i] * jac[r][k]).sum();
            }
            a[i][i] += 1e-12;
            a[i][6] = (0..6).map(|r| jac[r][i] * e[r]).sum();
        }
        for c in 0..6 {
            let piv = (c..6).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
            a.swap(c, piv);
            if a[c][c].abs() < 1e-300 {
                return None;
            }
            for r in 0..6 {
                if r != c {
                    let f = a[r][c] / a[c][c];
                    for k in c..7 {
                        a[r][k] -= f * a[c][k];
                    }
                }
            }
        }
        for j in 0..6 {
            q[j] += a[j][6] / a[j][j];
        }
        let (ep, er) = pose_error(&forward(&q, p), target);
        if ep.max(er) <= POLISH_BELOW * opt.tol {
            let mut fitted = [0.0; 6];
            for j in 0..6 {
                fitted[j] = fit_limits(q[j], opt.lower[j], opt.upper[j])?;
            }
            return Some(fitted);
        }
    }
    None
}
