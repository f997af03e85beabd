//! The paper's heuristic baseline, with blockers.
//!
//! From the current pose, go to the base with the lowest navigation cost from which at
//! least one object not yet grasped has an *allowed* option (its blockers all gone); grasp
//! there every remaining object with an allowed option, each with its cheapest allowed
//! grasp at that base, in ascending object index, and repeat at that base while those
//! grasps unlock more; then move on. Ties go to the lowest base index, so it is
//! deterministic. Without blockers this is exactly the paper's greedy.
//!
//! With a tray, the order is the same and the drop-off visits follow the simple policy
//! of [`crate::solver::constraints::Legs::nearest_policy`]: when the next object no
//! longer fits, first go to the drop-off nearest to the current base; finish with the
//! cheapest final visit.

use super::constraints::Grasped;
use super::{check_clearable, unproven, unproven_with, Compact, Problem, Solution, SolveError};

/// The cheapest allowed option among options `lo..hi` of object `n` (first of equal ones).
fn cheapest_allowed(c: &Compact, (n, lo, hi): Here, done: &Grasped) -> Option<usize> {
    let mut best: Option<usize> = None;
    for o in lo..hi {
        let g = c.options[n][o].1;
        if c.allowed(n, o, done) && best.is_none_or(|x| g < c.options[n][x].1) {
            best = Some(o);
        }
    }
    best
}

/// An object with options at a base: `(object, first option, end of its options there)`.
type Here = (usize, usize, usize);

/// The baseline's sequence as `(object, option index)` pairs. It grasps every clearable
/// object (all of them when [`Compact::unclearable`] is empty) and stops there.
pub fn baseline_compact(c: &Compact) -> Vec<(usize, usize)> {
    // at_base[b]: the objects with options at compact base b, ascending, with the range
    // of those options (contiguous: options are sorted by base).
    let mut at_base: Vec<Vec<Here>> = vec![Vec::new(); c.k];
    for (n, opts) in c.options.iter().enumerate() {
        let mut lo = 0;
        for hi in 1..=opts.len() {
            if hi == opts.len() || opts[hi].0 != opts[lo].0 {
                at_base[opts[lo].0].push((n, lo, hi));
                lo = hi;
            }
        }
    }
    let mut done = Grasped::new(c.n);
    let mut left = vec![true; c.n];
    let mut seq = Vec::with_capacity(c.n);
    let mut at: Option<usize> = None;
    loop {
        let mut best: Option<(f64, usize)> = None;
        for (b, here) in at_base.iter().enumerate() {
            let usable = |h: &Here| left[h.0] && cheapest_allowed(c, *h, &done).is_some();
            if !here.iter().any(usable) {
                continue;
            }
            let d = match at {
                None => c.start[b],
                Some(a) => c.nav(a, b),
            };
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, b));
            }
        }
        // Nothing left that can be grasped: done, or only unclearable objects remain.
        let Some((_, b)) = best else {
            return seq;
        };
        let mut grew = true;
        while grew {
            grew = false;
            for &h in &at_base[b] {
                if !left[h.0] {
                    continue;
                }
                if let Some(o) = cheapest_allowed(c, h, &done) {
                    left[h.0] = false;
                    done.insert(h.0);
                    seq.push((h.0, o));
                    grew = true;
                }
            }
        }
        at = Some(b);
    }
}

/// The baseline, with the lightest options instead when its choice overfills a tray
/// that has no drop-off (the start of local search and the DP's incumbent).
pub fn feasible_start(c: &Compact) -> Vec<(usize, usize)> {
    let seq = baseline_compact(c);
    if c.legs.is_some() && !c.cost_of(&seq).is_finite() {
        return super::lightest(c, &seq);
    }
    seq
}

/// Run the baseline; the lower bound reported is the static root bound.
pub fn solve(p: &Problem) -> Result<Solution, SolveError> {
    let c = Compact::new(p);
    check_clearable(&c)?;
    let seq = baseline_compact(&c);
    match &c.legs {
        Some(l) if l.d > 0 => {
            let steps = c.steps(&seq);
            let visits = l.nearest_policy(&steps);
            let cost = l
                .cost_with(&c.start, &c.nav, &steps, &visits)
                .expect("the policy never overfills the tray");
            unproven_with(&c, &seq, visits, cost)
        }
        _ => unproven(&c, &seq),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::Action;

    #[test]
    fn greedy_follows_nearest_useful_base() {
        // Bases on a line at 0, 1, 5; start near base 2. Object 0 only from base 0,
        // objects 1 and 2 from base 1 (object 2 also from base 2, more expensive grasp).
        let pos = [0.0f64, 1.0, 5.0];
        let nav: Vec<f64> = (0..9).map(|i| (pos[i / 3] - pos[i % 3]).abs()).collect();
        let p = Problem::new(
            3,
            3,
            vec![6.0, 5.0, 0.5],
            nav,
            None,
            vec![
                Action::new(0, 0, 1.0),
                Action::new(1, 1, 1.0),
                Action::new(2, 1, 2.0),
                Action::new(2, 2, 3.0),
            ],
        )
        .unwrap();
        let s = solve(&p).unwrap();
        // Base 2 first (closest), grabbing object 2; then base 1 (object 1); then base 0.
        assert_eq!(s.sequence, vec![3, 1, 0]);
        assert_eq!(s.cost, 0.5 + 3.0 + 4.0 + 1.0 + 1.0 + 1.0);
        assert_eq!(p.evaluate(&s.sequence).unwrap(), s.cost);
        assert!(s.lower_bound <= s.cost);
    }

    #[test]
    fn greedy_takes_only_allowed_grasps_and_repeats_while_they_unlock_more() {
        // Base 0 next to the start, base 1 far. At base 0: object 0 is blocked by 1,
        // object 1 by 2, object 2 is free; object 3 only from base 1, blocked by 0.
        let p = Problem::new(
            4,
            2,
            vec![1.0, 9.0],
            vec![0.0, 5.0, 5.0, 0.0],
            None,
            vec![
                Action {
                    blockers: vec![1],
                    ..Action::new(0, 0, 1.0)
                },
                Action {
                    blockers: vec![2],
                    ..Action::new(1, 0, 1.0)
                },
                Action::new(2, 0, 1.0),
                Action {
                    blockers: vec![0],
                    ..Action::new(3, 1, 1.0)
                },
                // Cheaper but blocked by 3, which is never gone before 0 is: not taken.
                Action {
                    blockers: vec![3],
                    ..Action::new(0, 0, 0.5)
                },
            ],
        )
        .unwrap();
        let s = solve(&p).unwrap();
        // Passes at base 0 in ascending order: the first grasps only 2, the second 1 (0
        // was checked before 1 was gone), the third 0; then base 1 for object 3.
        assert_eq!(s.sequence, vec![2, 1, 0, 3]);
        assert_eq!(p.evaluate(&s.sequence).unwrap(), s.cost);
        // A cycle: 3 needs 0 and 0 needs 3 through every action.
        let mut q = p.clone();
        q.actions[0].blockers = vec![3];
        let e = solve(&q).unwrap_err();
        assert_eq!(e, crate::solver::SolveError::Unclearable(vec![0, 3]));
        assert!(
            e.to_string().contains("object(s) 0, 3 cannot be cleared"),
            "{e}"
        );
    }
}
