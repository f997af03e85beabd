//! Constraints on the sequencing problem, one module each.
//!
//! A constraint here is a *filter on options given the grasped set*: it never changes the
//! cost of a plan, it only removes plans. That is what keeps the solvers' arguments valid
//! (the DP's relaxations and bounds, local search's moves): every bound computed without
//! the constraint is still a lower bound on the cost of the plans that remain.
//!
//! * [`blockers`]: precedence. An action may require other objects to be gone first.

pub mod blockers;

pub use blockers::{clearable, unclearable, Blockers, Grasped};
