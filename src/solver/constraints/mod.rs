//! Constraints on the sequencing problem, one module each.
//!
//! A *filter* constraint removes options given the grasped set: it never changes the
//! cost of a plan, it only removes plans. That is what keeps the solvers' arguments valid
//! (the DP's relaxations and bounds, local search's moves): every bound computed without
//! the constraint is still a lower bound on the cost of the plans that remain.
//!
//! * [`blockers`]: precedence. An action may require other objects to be gone first.
//! * [`capacity`]: the tray. The capacity is a filter (on the load since the last
//!   unloading, which the exact DP adds to its state); drop-offs are not: a visit
//!   replaces a leg `nav[b][b']` by `via[b][b'] = min_d to_d[b] + unload_d + from_d[b']`
//!   and closes the job with `finish[b] = min_d to_d[b] + unload_d`. Every leg of a plan
//!   therefore costs at least `min(nav, via)` and its close exactly some `finish`, so the
//!   bounds are computed on that relaxation ([`crate::solver::Compact::relaxed`]) and stay
//!   admissible.

pub mod blockers;
pub mod capacity;

pub use blockers::{clearable, unclearable, Blockers, Grasped};
pub use capacity::{Dropoff, Legs, Tray};
