//! Exhaustive enumeration of every order and every action choice: the test oracle.
//!
//! It works on the original action list (no compaction, no bounds, no shared code with
//! the DP beyond [`Problem`]), so that it checks the DP independently. Actions whose
//! blockers are not all grasped are skipped; the objects it never manages to grasp on any
//! branch are exactly the unclearable ones, found without the closure the other solvers
//! share.

use super::{Problem, Solution, SolveError, Stats};

struct Search<'a> {
    p: &'a Problem,
    by_object: Vec<Vec<usize>>,
    stack: Vec<usize>,
    best: Vec<usize>,
    best_cost: f64,
    leaves: u64,
    /// Objects grasped on at least one branch (a bitmask).
    reached: u64,
}

impl Search<'_> {
    fn go(&mut self, done: u64, at: Option<usize>, cost: f64) {
        let n = self.p.num_objects;
        if self.stack.len() == n {
            self.leaves += 1;
            let total = cost
                + match (&self.p.end_nav, at) {
                    (Some(e), Some(b)) => e[b],
                    _ => 0.0,
                };
            if total < self.best_cost {
                self.best_cost = total;
                self.best.clone_from(&self.stack);
            }
            return;
        }
        for obj in 0..n {
            if done >> obj & 1 == 1 {
                continue;
            }
            for i in 0..self.by_object[obj].len() {
                let ai = self.by_object[obj][i];
                let p = self.p;
                let a = &p.actions[ai];
                if a.blockers.iter().any(|&m| done >> m & 1 == 0) {
                    continue;
                }
                self.reached |= 1 << obj;
                let step = match at {
                    None => self.p.start_nav[a.base],
                    Some(b) => self.p.nav(b, a.base),
                } + a.cost;
                self.stack.push(ai);
                self.go(done | 1 << obj, Some(a.base), cost + step);
                self.stack.pop();
            }
        }
    }
}

/// Number of leaves the enumeration visits: `N! * Π (actions of each object)`.
pub fn leaf_count(p: &Problem) -> f64 {
    let mut per = vec![0f64; p.num_objects];
    for a in &p.actions {
        per[a.object] += 1.0;
    }
    (1..=p.num_objects).map(|i| i as f64).product::<f64>() * per.iter().product::<f64>()
}

/// Enumerate everything; refuses when more than `max_leaves` leaves would be visited.
pub fn solve(p: &Problem, max_leaves: f64) -> Result<Solution, SolveError> {
    let leaves = leaf_count(p);
    if p.num_objects > 20 || leaves > max_leaves {
        return Err(SolveError::TooLarge(format!(
            "brute force would enumerate {leaves:.3e} plans (limit {max_leaves:.0e}); it is a \
             test oracle for tiny instances, use method 'dp'"
        )));
    }
    let mut by_object = vec![Vec::new(); p.num_objects];
    for (i, a) in p.actions.iter().enumerate() {
        by_object[a.object].push(i);
    }
    let mut s = Search {
        p,
        by_object,
        stack: Vec::new(),
        best: Vec::new(),
        best_cost: f64::INFINITY,
        leaves: 0,
        reached: 0,
    };
    s.go(0, None, 0.0);
    let missing: Vec<usize> = (0..p.num_objects)
        .filter(|&m| s.reached >> m & 1 == 0)
        .collect();
    if !missing.is_empty() {
        return Err(SolveError::Unclearable(missing));
    }
    Ok(Solution {
        sequence: s.best,
        cost: s.best_cost,
        optimal: true,
        lower_bound: s.best_cost,
        stats: Stats {
            leaves: s.leaves,
            ..Stats::default()
        },
    })
}
