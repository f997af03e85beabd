//! The abstract sequencing problem (`tableclear-problem/1`) and the cost of a sequence.
//!
//! Objects `0..N` must each be grasped once through one of their actions `(object, base,
//! grasp cost)`. A plan is an ordered list of action indices; its cost is
//! `start_nav[b1] + Σ grasp + Σ nav[b(i-1)][b(i)] (+ end_nav[bN])`, with `nav[b][b] = 0`
//! so that consecutive grasps from one base cost no navigation. An action may carry
//! blockers, objects that must be grasped before it (see [`constraints::blockers`]).

use std::fmt;

use super::constraints::capacity::{Legs, Tray};
use super::constraints::{self, Blockers, Grasped};
use super::Matrix;

/// One way of grasping an object: stand at `base`, spend `cost` seconds, once every
/// object in `blockers` is gone.
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    pub object: usize,
    pub base: usize,
    pub cost: f64,
    /// Objects that must all have been grasped before this action (never `object`).
    pub blockers: Vec<usize>,
    /// Tray slots the object takes (>= 1; see [`constraints::capacity`]).
    pub load: u32,
}

impl Action {
    /// An action without blockers.
    pub fn new(object: usize, base: usize, cost: f64) -> Action {
        Action {
            object,
            base,
            cost,
            blockers: Vec::new(),
            load: 1,
        }
    }
}

/// A validated problem instance. Matrices are row-major: `nav[i * num_bases + j]`.
#[derive(Clone, Debug)]
pub struct Problem {
    pub num_objects: usize,
    pub num_bases: usize,
    pub start_nav: Vec<f64>,
    /// Shared with the compact form when every base hosts an action (no copy).
    pub nav: Matrix,
    pub end_nav: Option<Vec<f64>>,
    pub actions: Vec<Action>,
    /// Capacity and drop-offs; the default (unlimited, none) changes nothing.
    pub tray: Tray,
}

/// Why a problem (or a sequence) is invalid; the message names the field or object.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProblemError(pub String);

impl fmt::Display for ProblemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ProblemError {}

fn check_vec(name: &str, v: &[f64], len: usize) -> Result<(), ProblemError> {
    if v.len() != len {
        return Err(ProblemError(format!(
            "{name} has {} entries, expected num_bases = {len}",
            v.len()
        )));
    }
    if let Some((k, x)) = v
        .iter()
        .enumerate()
        .find(|(_, x)| !x.is_finite() || **x < 0.0)
    {
        return Err(ProblemError(format!(
            "{name}[{k}] = {x} is not a finite non-negative time"
        )));
    }
    Ok(())
}

/// Whether every entry is a finite non-negative time, in four lanes with no branch per
/// entry: the least entry must be >= 0, and `x * 0.0` is NaN exactly for +-inf and NaN.
fn all_times(x: &[f64]) -> bool {
    let (mut lo, mut bad) = ([0.0f64; 4], [0.0f64; 4]);
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..4 {
            lo[l] = if c[l] < lo[l] { c[l] } else { lo[l] };
            bad[l] += c[l] * 0.0;
        }
    }
    rest.iter().all(|&x| x >= 0.0 && x.is_finite())
        && lo.iter().all(|&l| l >= 0.0)
        && bad.iter().all(|&b| b == 0.0)
}

impl Problem {
    /// Build and validate a problem; every error names the offending field or object.
    pub fn new(
        num_objects: usize,
        num_bases: usize,
        start_nav: Vec<f64>,
        nav: impl Into<Matrix>,
        end_nav: Option<Vec<f64>>,
        actions: Vec<Action>,
    ) -> Result<Problem, ProblemError> {
        let nav: Matrix = nav.into();
        if num_bases == 0 && num_objects > 0 {
            return Err(ProblemError("num_bases is 0 but there are objects".into()));
        }
        check_vec("start_nav", &start_nav, num_bases)?;
        if nav.len() != num_bases * num_bases {
            return Err(ProblemError(format!(
                "nav has {} entries, expected num_bases^2 = {}",
                nav.len(),
                num_bases * num_bases
            )));
        }
        // Fast path (vectorised, no branch per entry); the loop below names the culprit.
        let clean = all_times(&nav) && (0..num_bases).all(|i| nav[i * num_bases + i] == 0.0);
        for i in (0..num_bases).filter(|_| !clean) {
            for j in 0..num_bases {
                let x = nav[i * num_bases + j];
                if !x.is_finite() || x < 0.0 {
                    return Err(ProblemError(format!(
                        "nav[{i}][{j}] = {x} is not a finite non-negative time"
                    )));
                }
                if i == j && x != 0.0 {
                    return Err(ProblemError(format!(
                        "nav[{i}][{i}] = {x}, but staying at a base must cost 0"
                    )));
                }
            }
        }
        if let Some(e) = &end_nav {
            check_vec("end_nav", e, num_bases)?;
        }
        let mut has_action = vec![false; num_objects];
        for (i, a) in actions.iter().enumerate() {
            if a.object >= num_objects {
                return Err(ProblemError(format!(
                    "actions[{i}].object = {} is out of range 0..{num_objects}",
                    a.object
                )));
            }
            if a.base >= num_bases {
                return Err(ProblemError(format!(
                    "actions[{i}].base = {} is out of range 0..{num_bases}",
                    a.base
                )));
            }
            if !a.cost.is_finite() || a.cost < 0.0 {
                return Err(ProblemError(format!(
                    "actions[{i}].cost = {} (object {}) is not a finite non-negative time",
                    a.cost, a.object
                )));
            }
            constraints::blockers::validate(i, a.object, &a.blockers, num_objects)?;
            if a.load == 0 {
                return Err(ProblemError(format!(
                    "actions[{i}].load = 0 (object {}) must be an integer >= 1",
                    a.object
                )));
            }
            has_action[a.object] = true;
        }
        if let Some(n) = has_action.iter().position(|h| !h) {
            return Err(ProblemError(format!("object {n} has no action")));
        }
        Ok(Problem {
            num_objects,
            num_bases,
            start_nav,
            nav,
            end_nav,
            actions,
            tray: Tray::default(),
        })
    }

    /// The same problem with a tray (capacity, drop-offs), validated against it.
    pub fn with_tray(mut self, tray: Tray) -> Result<Problem, ProblemError> {
        tray.validate(
            self.num_bases,
            self.end_nav.is_some(),
            self.actions
                .iter()
                .enumerate()
                .map(|(i, a)| (i, a.object, a.load)),
        )?;
        self.tray = tray;
        Ok(self)
    }

    /// Per object, the smallest and the largest load among its actions, summed.
    pub fn load_range(&self) -> (u64, u64) {
        let mut lo = vec![u64::MAX; self.num_objects];
        let mut hi = vec![0u64; self.num_objects];
        for a in &self.actions {
            lo[a.object] = lo[a.object].min(u64::from(a.load));
            hi[a.object] = hi[a.object].max(u64::from(a.load));
        }
        let sum = |v: Vec<u64>| v.iter().map(|&x| x.min(u32::MAX as u64)).sum();
        (sum(lo), sum(hi))
    }

    /// The tray's tables over the original bases (`None` when the tray changes nothing).
    pub fn legs(&self) -> Option<Legs> {
        if self.tray.is_plain() {
            return None;
        }
        let bases: Vec<usize> = (0..self.num_bases).collect();
        Legs::new(
            &self.tray,
            self.load_range().1,
            &bases,
            self.end_nav.as_deref(),
        )
    }

    #[inline]
    pub fn nav(&self, i: usize, j: usize) -> f64 {
        self.nav[i * self.num_bases + j]
    }

    /// The objects no plan can grasp (their every action waits, directly or through a
    /// chain, on an object that cannot be grasped), ascending; empty for most problems.
    pub fn unclearable(&self) -> Vec<usize> {
        let bl: Vec<Blockers> = self
            .actions
            .iter()
            .map(|a| Blockers::new(&a.blockers))
            .collect();
        constraints::unclearable(
            self.num_objects,
            self.actions.iter().zip(&bl).map(|(a, b)| (a.object, b)),
        )
    }

    /// Cost of a sequence of action indices, checking that it grasps every object once
    /// and takes no action before its blockers are gone. With a tray, the drop-off visits
    /// are placed optimally ([`Legs::place`]); see [`Problem::evaluate_with`].
    pub fn evaluate(&self, seq: &[usize]) -> Result<f64, ProblemError> {
        Ok(self.evaluate_placed(seq)?.0)
    }

    /// [`Problem::evaluate`] with the optimal visits `(after, dropoff)` it assumed.
    pub fn evaluate_placed(
        &self,
        seq: &[usize],
    ) -> Result<(f64, Vec<(usize, usize)>), ProblemError> {
        let plain = self.check_sequence(seq)?;
        let Some(legs) = self.legs() else {
            return Ok((plain, Vec::new()));
        };
        let (cost, visits) = legs.place(&self.start_nav, &self.nav, &self.steps(seq));
        if !cost.is_finite() {
            return Err(ProblemError(self.tray.infeasible(self.sequence_load(seq))));
        }
        Ok((cost, visits))
    }

    /// Cost of a sequence with explicit drop-off visits `(after, dropoff)`: `after` grasps
    /// are done before the visit (1..=N, increasing; the final one has `after = N`).
    pub fn evaluate_with(
        &self,
        seq: &[usize],
        visits: &[(usize, usize)],
    ) -> Result<f64, ProblemError> {
        let plain = self.check_sequence(seq)?;
        match self.legs() {
            None if visits.is_empty() => Ok(plain),
            None => Err(ProblemError(
                "the plan visits a drop-off but the problem has none".into(),
            )),
            Some(legs) => legs.cost_with(&self.start_nav, &self.nav, &self.steps(seq), visits),
        }
    }

    fn steps(&self, seq: &[usize]) -> Vec<(usize, f64, u32)> {
        seq.iter()
            .map(|&ai| {
                let a = &self.actions[ai];
                (a.base, a.cost, a.load)
            })
            .collect()
    }

    fn sequence_load(&self, seq: &[usize]) -> u64 {
        seq.iter().map(|&ai| u64::from(self.actions[ai].load)).sum()
    }

    // The checks of `evaluate` and the cost without a tray.
    fn check_sequence(&self, seq: &[usize]) -> Result<f64, ProblemError> {
        let mut seen = vec![false; self.num_objects];
        let mut done = Grasped::new(self.num_objects);
        let mut cost = 0.0;
        let mut at: Option<usize> = None;
        for &ai in seq {
            let a = self
                .actions
                .get(ai)
                .ok_or_else(|| ProblemError(format!("action index {ai} does not exist")))?;
            if std::mem::replace(&mut seen[a.object], true) {
                return Err(ProblemError(format!(
                    "object {} is grasped twice",
                    a.object
                )));
            }
            if let Some(m) = a.blockers.iter().copied().find(|&m| !done.has(m)) {
                return Err(ProblemError(format!(
                    "action {ai} grasps object {} before its blocker object {m} is gone",
                    a.object
                )));
            }
            done.insert(a.object);
            cost += match at {
                None => self.start_nav[a.base],
                Some(b) => self.nav(b, a.base),
            };
            cost += a.cost;
            at = Some(a.base);
        }
        if let Some(n) = seen.iter().position(|s| !s) {
            return Err(ProblemError(format!("object {n} is never grasped")));
        }
        if let (Some(e), Some(b)) = (&self.end_nav, at) {
            cost += e[b];
        }
        Ok(cost)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::testutil::tiny;
    use crate::solver::Compact;

    #[test]
    fn all_times_agrees_with_a_test_per_entry() {
        let odd = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1e-300,
            -0.0,
            0.0,
            5e307,
        ];
        let mut r = crate::solver::testutil::Lcg::new(7);
        for len in 0..40 {
            for _ in 0..30 {
                let mut x: Vec<f64> = (0..len).map(|_| r.below(1000) as f64 / 7.0).collect();
                for _ in 0..r.below(3) {
                    if len > 0 {
                        let at = r.below(len as u64) as usize;
                        x[at] = odd[r.below(odd.len() as u64) as usize];
                    }
                }
                let want = x.iter().all(|&v| v.is_finite() && v >= 0.0);
                assert_eq!(all_times(&x), want, "{x:?}");
            }
        }
    }

    #[test]
    fn evaluate_counts_nav_grasp_and_end() {
        let p = tiny();
        assert_eq!(p.evaluate(&[0, 1]).unwrap(), 1.0 + 5.0 + 3.0 + 6.0 + 0.25);
        // Same base twice: no navigation in between.
        assert_eq!(p.evaluate(&[0, 2]).unwrap(), 1.0 + 5.0 + 7.0 + 0.5);
        assert!(p.evaluate(&[0]).unwrap_err().0.contains("object 1"));
        assert!(p.evaluate(&[1, 2]).unwrap_err().0.contains("twice"));
    }

    #[test]
    fn validation_names_the_field() {
        let p = tiny();
        let bad = |f: &dyn Fn(&mut Problem)| {
            let mut q = p.clone();
            f(&mut q);
            Problem::new(
                q.num_objects,
                q.num_bases,
                q.start_nav,
                q.nav,
                q.end_nav,
                q.actions,
            )
            .unwrap_err()
            .0
        };
        assert!(bad(&|q| q.actions[0].base = 9).contains("actions[0].base"));
        assert!(bad(&|q| q.actions[1].cost = f64::NAN).contains("actions[1].cost"));
        assert!(bad(&|q| q.actions[1].cost = -1.0).contains("object 1"));
        assert!(bad(&|q| {
            q.nav.to_mut().pop();
        })
        .contains("nav has 3"));
        assert!(bad(&|q| q.nav.to_mut()[3] = 1.0).contains("nav[1][1]"));
        assert!(bad(&|q| q.start_nav.push(0.0)).contains("start_nav"));
        assert!(bad(&|q| {
            q.actions.remove(0);
        })
        .contains("object 0 has no action"));
    }

    #[test]
    fn blockers_are_validated_with_field_value_and_object() {
        let p = tiny();
        let bad = |i: usize, bl: Vec<usize>| {
            let mut q = p.clone();
            q.actions[i].blockers = bl;
            Problem::new(2, 2, q.start_nav, q.nav, q.end_nav, q.actions)
                .unwrap_err()
                .0
        };
        let e = bad(0, vec![7]);
        assert!(
            e.contains("actions[0].blockers[0] = 7") && e.contains("0..2"),
            "{e}"
        );
        let e = bad(2, vec![1]);
        assert!(
            e.contains("actions[2].blockers[0] = 1") && e.contains("own"),
            "{e}"
        );
        let e = bad(1, vec![0, 0]);
        assert!(
            e.contains("actions[1].blockers[1] = 0") && e.contains("twice"),
            "{e}"
        );
    }

    #[test]
    fn evaluate_rejects_a_grasp_before_its_blocker() {
        let mut p = tiny();
        // Object 1 from base 1 only after object 0.
        p.actions[1].blockers = vec![0];
        assert_eq!(p.evaluate(&[0, 1]).unwrap(), 1.0 + 5.0 + 3.0 + 6.0 + 0.25);
        let e = p.evaluate(&[1, 0]).unwrap_err().0;
        assert!(
            e.contains("action 1 grasps object 1 before its blocker object 0"),
            "{e}"
        );
        // The unblocked action of object 1 may go first.
        assert_eq!(p.evaluate(&[2, 0]).unwrap(), 1.0 + 7.0 + 5.0 + 0.5);
        let c = Compact::new(&p);
        assert_eq!(c.cost_of(&[(1, 1), (0, 0)]), f64::INFINITY);
        assert_eq!(c.cost_of(&[(0, 0), (1, 1)]), p.evaluate(&[0, 1]).unwrap());
        assert!(p.unclearable().is_empty());
        p.actions[0].blockers = vec![1];
        p.actions[2].blockers = vec![0];
        assert_eq!(p.unclearable(), vec![0, 1]);
    }
}
