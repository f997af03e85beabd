//! The table-clearing sequencer: choose one action per object and an order that minimise
//! navigation plus grasp time (the paper's C_DP recursion, Sec. 4.3).
//!
//! * [`dp`]: exact dynamic program over (grasped set, current base), with a shared min-plus
//!   relaxation per subset, bound-based pruning against an incumbent, rayon layers and a
//!   memory estimate that refuses oversized instances up front.
//! * [`heuristic`]: the paper's greedy baseline ("nearest base that can grasp something").
//! * [`local`]: local search on top of a sequence (used as the DP's incumbent).
//! * [`meta`]: a memetic metaheuristic for problems beyond the DP (anytime, seeded).
//! * [`brute`]: exhaustive enumeration, a test oracle only.
//!
//! Pure Rust: no Python types here (the bindings live in `crate::python`).

pub mod bounds;
pub mod brute;
pub mod compact;
pub mod constraints;
pub mod dominance;
pub mod dp;
pub mod heuristic;
pub mod local;
pub mod matrix;
pub mod meta;
pub mod problem;
#[cfg(test)]
pub(crate) mod testutil;

use std::fmt;

pub use compact::Compact;
pub use constraints::{Dropoff, Tray};
pub use matrix::Matrix;
pub use problem::{Action, Problem, ProblemError};

/// Counters reported with a solution (they end up in the plan's `stats`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    /// Subsets of objects the DP tabulated (`2^N`).
    pub subsets: u64,
    /// (subset, base) slots allocated.
    pub states: u64,
    /// States relaxed (not pruned, finite cost).
    pub expanded: u64,
    /// Finite states discarded by the bound.
    pub pruned: u64,
    /// States skipped because a cheaper state of the same subset dominates them.
    pub dominated: u64,
    /// Bases removed before the search because another base dominates them
    /// ([`dominance`]).
    pub dominated_bases: u64,
    /// Largest triangle-inequality violation of `nav`, when dominance was used.
    pub triangle_slack: Option<f64>,
    /// Whether the subset-dependent bound was used.
    pub subset_bound: bool,
    /// Popcount layers fully processed.
    pub layers_done: usize,
    /// Bytes the DP estimated (and then allocated).
    pub memory_bytes: u64,
    /// Cost of the incumbent the DP started from (the upper bound).
    pub incumbent_cost: f64,
    /// The static lower bound at the root.
    pub root_lower_bound: f64,
    /// Whether the time limit stopped the search.
    pub timed_out: bool,
    /// Leaves enumerated (brute force only).
    pub leaves: u64,
    /// The metaheuristic's counters (that method only).
    pub meta: Option<MetaStats>,
}

/// What the metaheuristic did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetaStats {
    /// Generations bred, summed over the islands.
    pub generations: u64,
    /// Island restarts, summed.
    pub restarts: u64,
    /// Islands (one thread each).
    pub threads: usize,
    pub seed: u64,
    /// When the returned plan was found, in seconds from the start.
    pub best_found_s: f64,
}

/// A sequence of action indices (into `Problem::actions`) and what is known about it.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    pub sequence: Vec<usize>,
    /// Drop-off visits `(after, dropoff)`: `after` grasps are done before the visit
    /// (1..=N, increasing; with drop-offs the last has `after = N`). Empty without a tray.
    pub unloads: Vec<(usize, usize)>,
    pub cost: f64,
    /// True only when the search proved that no cheaper plan exists.
    pub optimal: bool,
    /// A proven lower bound on the optimum (equal to `cost` when `optimal`).
    pub lower_bound: f64,
    pub stats: Stats,
}

/// Why a solver refused to run.
#[derive(Clone, Debug, PartialEq)]
pub enum SolveError {
    /// The DP would need more memory than allowed.
    MemoryBudget {
        needed: u64,
        budget: u64,
        objects: usize,
        bases: usize,
    },
    /// Too many objects for a bitmask state (or for brute force).
    TooLarge(String),
    /// A sequence handed in (e.g. an incumbent) is not a plan of this problem.
    Invalid(ProblemError),
    /// These objects (ascending) cannot be grasped by any plan: every action of each waits
    /// on a blocker that cannot be grasped first (a cycle, or a chain ending in one).
    Unclearable(Vec<usize>),
    /// No plan fits the tray (the message names capacity and needed load).
    Infeasible(String),
}

fn gib(b: u64) -> f64 {
    b as f64 / (1u64 << 30) as f64
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::MemoryBudget {
                needed,
                budget,
                objects,
                bases,
            } => write!(
                f,
                "the exact DP needs about {:.2} GiB for {objects} objects over {bases} base poses, \
                 above the memory budget of {:.2} GiB; use method 'heuristic' or 'local', sample \
                 fewer base poses (a coarser lambda), or raise the memory budget",
                gib(*needed),
                gib(*budget)
            ),
            SolveError::TooLarge(m) | SolveError::Infeasible(m) => f.write_str(m),
            SolveError::Invalid(e) => write!(f, "{e}"),
            SolveError::Unclearable(objs) => {
                let list: Vec<String> = objs.iter().map(|o| o.to_string()).collect();
                write!(
                    f,
                    "object(s) {} cannot be cleared: every action of each is blocked by an \
                     object that cannot be grasped before it (a cycle of blockers); remove or \
                     correct those blockers, or use tableclear.planning.solve(), which plans \
                     the clearable objects and reports the rest",
                    list.join(", ")
                )
            }
        }
    }
}

impl std::error::Error for SolveError {}

impl From<ProblemError> for SolveError {
    fn from(e: ProblemError) -> Self {
        SolveError::Invalid(e)
    }
}

/// Refuse a problem in which some object cannot be cleared, or whose objects cannot fit
/// on the tray when there is no drop-off.
pub(crate) fn check_clearable(c: &Compact) -> Result<(), SolveError> {
    let left = c.unclearable();
    if !left.is_empty() {
        return Err(SolveError::Unclearable(left));
    }
    if let Some(l) = c.legs.as_ref().filter(|l| l.d == 0) {
        let cap = l.capacity().unwrap_or(u32::MAX);
        let need: u64 = c
            .loads
            .iter()
            .map(|w| u64::from(w.iter().copied().min().unwrap_or(0)))
            .sum();
        if need > u64::from(cap) {
            return Err(SolveError::Infeasible(constraints::capacity::infeasible(
                cap, need,
            )));
        }
    }
    Ok(())
}

/// Convert a compact `(object, option)` sequence into original action indices.
pub(crate) fn to_actions(c: &Compact, seq: &[(usize, usize)]) -> Vec<usize> {
    seq.iter().map(|&(n, o)| c.options[n][o].2).collect()
}

/// A heuristic's answer: the sequence's cost (with its optimal drop-off visits), not
/// proven optimal, with the static root bound.
pub(crate) fn unproven(c: &Compact, seq: &[(usize, usize)]) -> Result<Solution, SolveError> {
    let (mut cost, mut unloads) = c.placed(seq);
    if !cost.is_finite() {
        // Without drop-offs the cheapest options may not fit: try the lightest ones.
        let light = lightest(c, seq);
        (cost, unloads) = c.placed(&light);
        if cost.is_finite() {
            return unproven_with(c, &light, unloads, cost);
        }
    }
    unproven_with(c, seq, unloads, cost)
}

/// The same order with, per object, its lightest allowed option (cheapest of those).
pub(crate) fn lightest(c: &Compact, seq: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let mut done = constraints::Grasped::new(c.n);
    let mut out = Vec::with_capacity(seq.len());
    for &(n, o) in seq {
        let best = (0..c.options[n].len())
            .filter(|&x| c.allowed(n, x, &done))
            .min_by(|&x, &y| {
                (c.loads[n][x], c.options[n][x].1)
                    .partial_cmp(&(c.loads[n][y], c.options[n][y].1))
                    .expect("finite costs")
            })
            .unwrap_or(o);
        done.insert(n);
        out.push((n, best));
    }
    out
}

/// [`unproven`] with explicit visits and their cost.
pub(crate) fn unproven_with(
    c: &Compact,
    seq: &[(usize, usize)],
    unloads: Vec<(usize, usize)>,
    cost: f64,
) -> Result<Solution, SolveError> {
    if !cost.is_finite() {
        return Err(SolveError::Infeasible(
            "infeasible: this heuristic found no plan whose loads fit the tray (there is no \
             drop-off); use method 'dp'"
                .into(),
        ));
    }
    let lb = bounds::Bounds::new(&c.relaxed()).root().min(cost);
    Ok(Solution {
        sequence: to_actions(c, seq),
        unloads,
        cost,
        optimal: false,
        lower_bound: lb,
        stats: Stats {
            incumbent_cost: cost,
            root_lower_bound: lb,
            ..Stats::default()
        },
    })
}
