use super::*;

fn square_world() -> World {
    World {
        pieces: vec![Piece::new(vec![
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 1.0],
            [-1.0, 1.0],
        ])],
        walls: vec![],
        eps: 1e-9,
    }
}

const LIM: Limits = Limits {
    v: 1.0,
    a: 0.5,
    w: 1.0,
    alpha: 1.0,
};

#[test]
fn closure_enforces_the_triangle_inequality() {
    let mut m = vec![0.0, 1.0, 5.0, 1.0, 0.0, 1.0, 5.0, 1.0, 0.0];
    min_plus_closure(&mut m, 3);
    assert_eq!(m[2], 2.0);
    assert_eq!(m[6], 2.0);
    assert_eq!(m[1], 1.0);
}

#[test]
fn trapezoid_matches_both_regimes() {
    assert!((trapezoid(8.0, 1.0, 0.5) - 10.0).abs() < 1e-12);
    assert!((trapezoid(0.5, 1.0, 0.5) - 2.0).abs() < 1e-12);
}

#[test]
fn segments_through_the_square_are_blocked_and_grazing_is_free() {
    let w = square_world();
    assert!(!w.segment_free([-2.0, 0.0], [2.0, 0.0]));
    assert!(w.segment_free([-2.0, 1.0], [2.0, 1.0]));
    assert!(w.segment_free([-2.0, 2.0], [2.0, 2.0]));
    assert!(!w.segment_free([0.0, 0.0], [0.0, 0.0]));
}

#[test]
fn detour_around_the_square_is_finite_and_longer_than_the_straight_line() {
    let w = square_world();
    let nodes = w.pieces[0].verts.clone();
    let pts = [[-2.0, 0.0], [2.0, 0.0]];
    let t = nav_rows(&w, nodes, &LIM, &pts, &[0.0, 0.0], &[0.0, 0.0], &[0, 1]);
    assert_eq!(t[0], 0.0);
    // Two corners: at least the path length 2 * (1 + sqrt(2)) ~ 4.83 m at 1 m/s.
    assert!(t[1].is_finite() && t[1] > 4.83);
    // Back the other way the base must first turn around: asymmetric.
    assert!(t[2] > t[1] + 1.0);
}
