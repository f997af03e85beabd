//! Tracking IK: one solution per target, from a given seed (the pre-grasp and lift poses of
//! a grasp, 10 cm from it, solved from the grasp's own solution so that the arm moves
//! between nearby configurations of one branch).

use rayon::prelude::*;

use super::{affine_from_4x4, Chain, NumericOptions, Work, MAX_DOF};

impl Chain {
    /// The solution reached by Levenberg-Marquardt from `seed` alone, if it converges within
    /// the limits and passes the FK re-check (`opt.tol`, `opt.max_iters`).
    pub fn ik_near(
        &self,
        target: &super::Affine,
        seed: &[f64],
        opt: &NumericOptions,
    ) -> Option<[f64; MAX_DOF]> {
        let dof = self.dof;
        let w = Work {
            chain: self,
            target: *target,
            opt,
        };
        let mut q = [0.0; MAX_DOF];
        q[..dof].copy_from_slice(&seed[..dof]);
        if !w.solve(&mut q, None) {
            return None;
        }
        let c = self.canonical(&q)?;
        let (ep, er) = self.pose_error(&c[..dof], target);
        (ep <= opt.tol && er <= opt.tol).then_some(c)
    }

    /// [`Chain::ik_near`] over a batch in parallel: `targets` row-major 4x4 (N * 16),
    /// `seeds` N * dof; `q_out` N * dof (NaN where none), `ok` N.
    pub fn ik_near_batch(
        &self,
        targets: &[f64],
        seeds: &[f64],
        opt: &NumericOptions,
        q_out: &mut [f64],
        ok: &mut [bool],
    ) {
        let dof = self.dof;
        let n = ok.len();
        assert_eq!(targets.len(), n * 16);
        assert_eq!(seeds.len(), n * dof);
        assert_eq!(q_out.len(), n * dof);
        q_out
            .par_chunks_mut(dof)
            .zip(ok.par_iter_mut())
            .zip(targets.par_chunks(16).zip(seeds.par_chunks(dof)))
            .for_each(
                |((q, flag), (t, s))| match self.ik_near(&affine_from_4x4(t), s, opt) {
                    Some(c) => {
                        q.copy_from_slice(&c[..dof]);
                        *flag = true;
                    }
                    None => {
                        q.fill(f64::NAN);
                        *flag = false;
                    }
                },
            );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::numeric::frames::from_xyz_rpy;
    use crate::kinematics::numeric::JointKind;

    const H: f64 = std::f64::consts::FRAC_PI_2;

    /// A 7-joint arm with Panda-like offsets.
    fn arm() -> Chain {
        let o = [
            from_xyz_rpy([0.0, 0.0, 0.333], [0.0, 0.0, 0.0]),
            from_xyz_rpy([0.0, 0.0, 0.0], [-H, 0.0, 0.0]),
            from_xyz_rpy([0.0, -0.316, 0.0], [H, 0.0, 0.0]),
            from_xyz_rpy([0.0825, 0.0, 0.0], [H, 0.0, 0.0]),
            from_xyz_rpy([-0.0825, 0.384, 0.0], [-H, 0.0, 0.0]),
            from_xyz_rpy([0.0, 0.0, 0.0], [H, 0.0, 0.0]),
            from_xyz_rpy([0.088, 0.0, 0.0], [H, 0.0, 0.0]),
        ];
        let tip = from_xyz_rpy([0.0, 0.0, 0.107], [0.0, 0.0, 0.0]);
        Chain::new(
            &o,
            &[[0.0, 0.0, 1.0]; 7],
            &[JointKind::Revolute; 7],
            &tip,
            &[-2.9, -1.76, -2.9, -3.07, -2.9, -0.02, -2.9],
            &[2.9, 1.76, 2.9, -0.07, 2.9, 3.75, 2.9],
        )
        .expect("valid chain")
    }

    #[test]
    fn a_nearby_target_is_solved_next_to_its_seed() {
        let c = arm();
        let opt = NumericOptions::default();
        let q0 = [0.1, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5];
        let t0 = c.fk(&q0);
        // 5 cm down along the base z axis.
        let mut t1 = t0;
        t1[2][3] -= 0.05;
        let q1 = c.ik_near(&t1, &q0, &opt).expect("converges");
        let (ep, er) = c.pose_error(&q1[..7], &t1);
        assert!(ep <= 1e-6 && er <= 1e-6);
        let step = (0..7).map(|i| (q1[i] - q0[i]).abs()).fold(0.0, f64::max);
        assert!(
            step < 0.3,
            "a 5 cm move stays on the seed's branch, moved {step} rad"
        );
    }

    #[test]
    fn an_unreachable_target_gives_none() {
        let c = arm();
        let mut t = c.fk(&[0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]);
        t[0][3] += 5.0;
        let opt = NumericOptions::default();
        assert!(c
            .ik_near(&t, &[0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0], &opt)
            .is_none());
        let mut q = [0.0; 7];
        let mut ok = [true];
        let flat: Vec<f64> = t
            .iter()
            .flatten()
            .copied()
            .chain([0.0, 0.0, 0.0, 1.0])
            .collect();
        c.ik_near_batch(
            &flat,
            &[0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0],
            &opt,
            &mut q,
            &mut ok,
        );
        assert!(!ok[0] && q.iter().all(|v| v.is_nan()));
    }
}
