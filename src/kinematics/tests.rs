use super::*;

#[test]
fn closed_form_matches_link_chain() {
    let p = UrDh::UR5E;
    let mut s = 11u64;
    for _ in 0..1000 {
        let mut q = [0.0; 6];
        for v in q.iter_mut() {
            *v = (lcg(&mut s) * 2.0 - 1.0) * 2.0 * PI;
        }
        let (ep, er) = pose_error(&forward(&q, &p), &forward_chain(&q, &p));
        assert!(ep < 1e-12 && er < 1e-12);
    }
}

#[test]
fn zero_configuration_matches_ur_geometry() {
    // At q = 0 the UR arm is stretched along -x of frame 0 (a2, a3 < 0).
    let p = UrDh::UR5E;
    let t = forward(&[0.0; 6], &p);
    assert!((t[0][3] - (p.a2 + p.a3)).abs() < 1e-12);
    assert!((t[1][3] - (-(p.d4 + p.d6))).abs() < 1e-12);
    assert!((t[2][3] - (p.d1 - p.d5)).abs() < 1e-12);
}

#[test]
fn inverse_recovers_random_configurations() {
    let p = UrDh::UR5E;
    let opt = IkOptions::default();
    let mut s = 7u64;
    for _ in 0..2000 {
        let mut q = [0.0; 6];
        for v in q.iter_mut() {
            *v = (lcg(&mut s) * 2.0 - 1.0) * PI;
        }
        let t = forward(&q, &p);
        let sols = inverse_all(&t, &p, &opt);
        assert!(sols.iter().flatten().count() >= 1);
        let found = sols
            .iter()
            .flatten()
            .any(|o| o.iter().zip(q.iter()).all(|(a, b)| angle_close(*a, *b)));
        assert!(found, "original configuration not among the solutions");
        for sol in sols.iter().flatten() {
            let (ep, er) = pose_error(&forward(sol, &p), &t);
            assert!(ep < 1e-9 && er < 1e-9);
        }
    }
}

#[test]
fn wrist_singularity_is_finite() {
    let p = UrDh::UR5E;
    let q = [0.3, -1.2, 1.0, -0.5, 0.0, 0.7];
    let t = forward(&q, &p);
    let sols = inverse_all(&t, &p, &IkOptions::default());
    let n = sols.iter().flatten().count();
    assert!(n >= 1);
    for sol in sols.iter().flatten() {
        assert!(sol.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn stretched_arm_with_singular_wrist_is_solved() {
    let p = UrDh::UR5E;
    for q in [
        [0.0, 0.0, 0.0, -1.0, 0.0, 1.0],
        [0.2, -0.7, 0.0, 0.4, PI, -0.3],
    ] {
        let t = forward(&q, &p);
        let n = inverse_all(&t, &p, &IkOptions::default())
            .iter()
            .flatten()
            .count();
        assert!(n >= 1, "no solution for {q:?}");
    }
}

#[test]
fn unreachable_target_has_no_solution() {
    let p = UrDh::UR5E;
    let mut t = forward(&[0.0; 6], &p);
    t[0][3] = 5.0;
    assert_eq!(
        inverse_all(&t, &p, &IkOptions::default())
            .iter()
            .flatten()
            .count(),
        0
    );
}
