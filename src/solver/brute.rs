//! Exhaustive enumeration of every order and every action choice: the test oracle.
//!
//! It works on the original action list (no compaction, no bounds, no shared code with
//! the DP beyond [`Problem`]), so that it checks the DP independently. Actions whose
//! blockers are not all grasped are skipped; the objects it never manages to grasp on any
//! branch are exactly the unclearable ones, found without the closure the other solvers
//! share.
//!
//! With a tray, every full sequence is tried with every placement of drop-off visits:
//! each gap between two grasps gets no visit or a visit to any drop-off, and with
//! drop-offs the job closes with a visit to any of them; placements that overfill the
//! tray are skipped. Costs are summed here from the raw rows, not from [`Legs`].
//!
//! [`Legs`]: super::constraints::Legs

use super::{Problem, Solution, SolveError, Stats};

struct Search<'a> {
    p: &'a Problem,
    by_object: Vec<Vec<usize>>,
    stack: Vec<usize>,
    best: Vec<usize>,
    best_visits: Vec<(usize, usize)>,
    best_cost: f64,
    leaves: u64,
    /// Objects grasped on at least one branch (a bitmask).
    reached: u64,
}

impl Search<'_> {
    fn go(&mut self, done: u64, at: Option<usize>, cost: f64) {
        let n = self.p.num_objects;
        if self.stack.len() == n {
            if self.p.tray.is_plain() || n == 0 {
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
            } else {
                let mut visits = Vec::new();
                self.place(1, &mut visits);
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

impl Search<'_> {
    // Choose the visit after `after` grasps (none, or each drop-off), then the next gap.
    fn place(&mut self, after: usize, visits: &mut Vec<(usize, usize)>) {
        let n = self.stack.len();
        let d = self.p.tray.dropoffs.len();
        if after == n {
            if d == 0 {
                self.leaf(visits);
            }
            for dd in 0..d {
                visits.push((n, dd));
                self.leaf(visits);
                visits.pop();
            }
            return;
        }
        self.place(after + 1, visits);
        for dd in 0..d {
            visits.push((after, dd));
            self.place(after + 1, visits);
            visits.pop();
        }
    }

    // Score one full sequence with one placement of visits.
    fn leaf(&mut self, visits: &[(usize, usize)]) {
        self.leaves += 1;
        let p = self.p;
        let drop = &p.tray.dropoffs;
        let cap = p.tray.capacity.map_or(u64::MAX, u64::from);
        let visit_after = |i: usize| visits.iter().find(|v| v.0 == i).map(|v| v.1);
        let (mut cost, mut load) = (0.0, 0u64);
        for (i, &ai) in self.stack.iter().enumerate() {
            let a = &p.actions[ai];
            if i == 0 {
                cost += p.start_nav[a.base];
            } else {
                let prev = p.actions[self.stack[i - 1]].base;
                match visit_after(i) {
                    Some(dd) => {
                        let x = &drop[dd];
                        cost += x.to_nav[prev] + x.unload + x.from_nav[a.base];
                        load = 0;
                    }
                    None => cost += p.nav(prev, a.base),
                }
            }
            cost += a.cost;
            load += u64::from(a.load);
            if load > cap {
                return;
            }
        }
        if let Some(&last) = self.stack.last() {
            let b = p.actions[last].base;
            cost += match (visit_after(self.stack.len()), &p.end_nav) {
                (Some(dd), _) => drop[dd].to_nav[b] + drop[dd].unload,
                (None, Some(e)) => e[b],
                (None, None) => 0.0,
            };
        }
        if cost < self.best_cost {
            self.best_cost = cost;
            self.best.clone_from(&self.stack);
            self.best_visits = visits.to_vec();
        }
    }
}

/// Number of leaves the enumeration visits: `N! * Π (actions of each object)`.
pub fn leaf_count(p: &Problem) -> f64 {
    let mut per = vec![0f64; p.num_objects];
    for a in &p.actions {
        per[a.object] += 1.0;
    }
    let d = p.tray.dropoffs.len() as f64;
    let placements = if p.num_objects == 0 {
        1.0
    } else {
        (d + 1.0).powi(p.num_objects as i32 - 1) * d.max(1.0)
    };
    (1..=p.num_objects).map(|i| i as f64).product::<f64>()
        * per.iter().product::<f64>()
        * placements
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
        best_visits: Vec::new(),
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
    if s.best_cost == f64::INFINITY {
        let need = p.load_range().0;
        return Err(SolveError::Infeasible(p.tray.infeasible(need)));
    }
    Ok(Solution {
        sequence: s.best,
        unloads: s.best_visits,
        cost: s.best_cost,
        optimal: true,
        lower_bound: s.best_cost,
        stats: Stats {
            leaves: s.leaves,
            ..Stats::default()
        },
    })
}
