//! Tray capacity and drop-off trips.
//!
//! The robot carries grasped objects on a tray of `capacity` slots (an action's object
//! takes `load` slots). A *drop-off visit* between two grasps, at bases `b` then `b'`,
//! replaces the leg `nav[b][b']` by `to_nav_d[b] + unload_d + from_nav_d[b']` and empties
//! the tray; with drop-offs the job ends with a final visit (`to_nav_d[b] + unload_d`).
//! Between two visits the load never exceeds the capacity.
//!
//! Everything about it lives here: the data ([`Tray`], [`Dropoff`]), its validation, the
//! derived per-leg tables ([`Legs`]: `via[b][b'] = min_d to_d[b] + unload_d + from_d[b']`
//! and `finish[b]`, with their arg-minima), the optimal placement of visits for a fixed
//! grasp sequence ([`Legs::place`], `O(N * buckets)`), the cost of an explicit placement
//! ([`Legs::cost_with`]) and the heuristic's "nearest drop-off when the next object no
//! longer fits" policy ([`Legs::nearest_policy`]).
//!
//! Load *buckets*: a state "load <= l" is never worse than "load <= l + 1" (less load is
//! never worse), so the exact solvers keep, per load `l = 1..=cap`, the cheapest cost
//! with load at most `l`. When the capacity cannot bind (unlimited, or at least the
//! largest possible total load) one bucket suffices and loads are ignored ([`Legs::w`]).

use crate::solver::ProblemError;

const INF: f64 = f64::INFINITY;

/// One drop-off location (a bin, a dishwasher, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct Dropoff {
    /// From the start pose (carried for completeness: a visit is never the first move).
    pub start_nav: f64,
    /// `K` times, base `k` -> drop-off.
    pub to_nav: Vec<f64>,
    /// `K` times, drop-off -> base `k`.
    pub from_nav: Vec<f64>,
    /// Time spent emptying the tray there.
    pub unload: f64,
}

/// The tray: capacity (`None` = unlimited) and the drop-offs (empty = none).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tray {
    pub capacity: Option<u32>,
    pub dropoffs: Vec<Dropoff>,
}

fn check_time(name: &str, x: f64) -> Result<(), ProblemError> {
    if !x.is_finite() || x < 0.0 {
        return Err(ProblemError(format!(
            "{name} = {x} is not a finite non-negative time"
        )));
    }
    Ok(())
}

fn check_row(name: &str, v: &[f64], k: usize) -> Result<(), ProblemError> {
    if v.len() != k {
        return Err(ProblemError(format!(
            "{name} has {} entries, expected num_bases = {k}",
            v.len()
        )));
    }
    for (b, &x) in v.iter().enumerate() {
        check_time(&format!("{name}[{b}]"), x)?;
    }
    Ok(())
}

impl Tray {
    /// No capacity and no drop-off: the problem means exactly what it meant before.
    pub fn is_plain(&self) -> bool {
        self.capacity.is_none() && self.dropoffs.is_empty()
    }

    /// Check the tray for `k` bases and the actions' `(index, object, load)`.
    pub fn validate(
        &self,
        k: usize,
        has_end: bool,
        loads: impl Iterator<Item = (usize, usize, u32)>,
    ) -> Result<(), ProblemError> {
        if self.capacity == Some(0) {
            return Err(ProblemError(
                "capacity = 0 must be an integer >= 1 (or absent for an unlimited tray)".into(),
            ));
        }
        for (i, obj, w) in loads {
            if w == 0 {
                return Err(ProblemError(format!(
                    "actions[{i}].load = 0 (object {obj}) must be an integer >= 1"
                )));
            }
            if let Some(cap) = self.capacity.filter(|&c| w > c) {
                return Err(ProblemError(format!(
                    "actions[{i}].load = {w} (object {obj}) exceeds the tray capacity {cap}: \
                     that action can never be taken"
                )));
            }
        }
        if has_end && !self.dropoffs.is_empty() {
            return Err(ProblemError(
                "end_nav is given, but with drop-offs the job ends at the final drop-off \
                 visit; remove end_nav"
                    .into(),
            ));
        }
        for (d, x) in self.dropoffs.iter().enumerate() {
            check_time(&format!("dropoffs[{d}].start_nav"), x.start_nav)?;
            check_row(&format!("dropoffs[{d}].to_nav"), &x.to_nav, k)?;
            check_row(&format!("dropoffs[{d}].from_nav"), &x.from_nav, k)?;
            check_time(&format!("dropoffs[{d}].unload_time"), x.unload)?;
        }
        Ok(())
    }

    /// The error for a problem whose objects cannot fit on the tray without a drop-off.
    pub fn infeasible(&self, needed: u64) -> String {
        infeasible(self.capacity.unwrap_or(u32::MAX), needed)
    }
}

/// The message for `needed` slots of load on a tray of `cap` without a drop-off.
pub fn infeasible(cap: u32, needed: u64) -> String {
    if needed <= u64::from(cap) {
        return format!(
            "infeasible: no plan fits the tray capacity {cap} and the scene has no drop-off: \
             the lightest actions (total load {needed}) wait on blockers that only heavier \
             actions clear; add a drop-off or raise the capacity"
        );
    }
    format!(
        "infeasible: the tray capacity is {cap} but the objects need a total load of at \
         least {needed}, and the scene has no drop-off to unload at; add a drop-off, raise \
         the capacity, or plan fewer objects"
    )
}

/// The tray's derived tables over `k` bases (original or compact indexing).
#[derive(Clone, Debug)]
pub struct Legs {
    pub k: usize,
    /// Load buckets of the exact solvers: the capacity when it can bind, else 1.
    pub buckets: u32,
    /// Whether loads are tracked (the capacity can bind).
    pub tracked: bool,
    /// Number of drop-offs.
    pub d: usize,
    /// `via[b * k + b']` and the drop-off achieving it (lowest index of equal ones).
    pub via: Vec<f64>,
    pub via_arg: Vec<usize>,
    /// Closing cost at base b: the final visit with drop-offs, else `end_nav` (or 0).
    pub finish: Vec<f64>,
    /// Drop-off of the final visit (`usize::MAX` without drop-offs).
    pub finish_arg: Vec<usize>,
    pub(crate) to: Vec<f64>,
    pub(crate) from: Vec<f64>,
    pub(crate) unload: Vec<f64>,
    capacity: Option<u32>,
}

impl Legs {
    /// The tables over the bases `base_of` (local index -> original base), or `None` when
    /// the tray changes nothing: no drop-off and a capacity that cannot bind.
    /// `max_total` is the largest total load a plan can have; `end` the end pose row
    /// (local indexing), only without drop-offs.
    pub fn new(
        tray: &Tray,
        max_total: u64,
        base_of: &[usize],
        end: Option<&[f64]>,
    ) -> Option<Legs> {
        let tracked = tray.capacity.is_some_and(|c| u64::from(c) < max_total);
        if tray.dropoffs.is_empty() && !tracked {
            return None;
        }
        let k = base_of.len();
        let d = tray.dropoffs.len();
        let row = |f: fn(&Dropoff) -> &Vec<f64>| -> Vec<f64> {
            tray.dropoffs
                .iter()
                .flat_map(|x| base_of.iter().map(move |&b| f(x)[b]))
                .collect()
        };
        let to = row(|x| &x.to_nav);
        let from = row(|x| &x.from_nav);
        let unload: Vec<f64> = tray.dropoffs.iter().map(|x| x.unload).collect();
        let mut via = vec![INF; k * k];
        let mut via_arg = vec![usize::MAX; k * k];
        let mut finish = match end {
            Some(e) if d == 0 => e.to_vec(),
            _ if d == 0 => vec![0.0; k],
            _ => vec![INF; k],
        };
        let mut finish_arg = vec![usize::MAX; k];
        for dd in 0..d {
            for b in 0..k {
                let head = to[dd * k + b] + unload[dd];
                if head < finish[b] {
                    (finish[b], finish_arg[b]) = (head, dd);
                }
                for b2 in 0..k {
                    let v = head + from[dd * k + b2];
                    if v < via[b * k + b2] {
                        (via[b * k + b2], via_arg[b * k + b2]) = (v, dd);
                    }
                }
            }
        }
        Some(Legs {
            k,
            buckets: if tracked {
                tray.capacity.unwrap_or(1)
            } else {
                1
            },
            tracked,
            d,
            via,
            via_arg,
            finish,
            finish_arg,
            to,
            from,
            unload,
            capacity: tray.capacity,
        })
    }

    /// The capacity (`None` = unlimited).
    pub fn capacity(&self) -> Option<u32> {
        self.capacity
    }

    /// The load the exact solvers count for an object of load `w` (0 when untracked).
    #[inline]
    pub fn w(&self, w: u32) -> u32 {
        if self.tracked {
            w
        } else {
            0
        }
    }

    #[inline]
    pub fn via(&self, b: usize, b2: usize) -> f64 {
        self.via[b * self.k + b2]
    }

    /// The drop-off closest to base `b` (smallest `to_nav`, ties lowest index).
    pub fn nearest(&self, b: usize) -> usize {
        (0..self.d)
            .min_by(|&x, &y| self.to[x * self.k + b].total_cmp(&self.to[y * self.k + b]))
            .expect("nearest needs a drop-off")
    }

    /// Cost of the visit leg through drop-off `dd` from base `b` to `b2`.
    #[inline]
    fn leg(&self, dd: usize, b: usize, b2: usize) -> f64 {
        self.to[dd * self.k + b] + self.unload[dd] + self.from[dd * self.k + b2]
    }

    /// The cheapest placement of visits for grasps `(base, grasp, load)` in this order:
    /// its cost (+inf when the loads cannot fit, which needs a problem without drop-offs)
    /// and the visits `(after, dropoff)`, the final one included.
    pub fn place(
        &self,
        start: &[f64],
        nav: &[f64],
        steps: &[(usize, f64, u32)],
    ) -> (f64, Vec<(usize, usize)>) {
        let Some(&(b0, g0, w0)) = steps.first() else {
            return (0.0, Vec::new());
        };
        let nb = self.buckets as usize;
        // f[i * nb + l - 1]: cheapest cost after grasp i with load <= l; how[..]: whether
        // that value came through a visit before grasp i.
        let mut f = vec![INF; steps.len() * nb];
        let mut how = vec![false; steps.len() * nb];
        let w0 = self.w(w0) as usize;
        for l in w0.max(1)..=nb {
            f[l - 1] = start[b0] + g0;
        }
        for i in 1..steps.len() {
            let (pb, _, _) = steps[i - 1];
            let (b, g, w) = steps[i];
            let w = self.w(w) as usize;
            let any = f[i * nb - 1];
            let via = any + self.via(pb, b);
            for l in w.max(1)..=nb {
                let mut v = INF;
                if l > w {
                    v = f[(i - 1) * nb + l - w - 1] + nav[pb * self.k + b];
                }
                let through = via < v;
                if through {
                    v = via;
                }
                f[i * nb + l - 1] = v + g;
                how[i * nb + l - 1] = through;
            }
        }
        let n = steps.len();
        let last = steps[n - 1].0;
        let total = f[n * nb - 1] + self.finish[last];
        if !total.is_finite() {
            return (INF, Vec::new());
        }
        let mut visits = Vec::new();
        if self.d > 0 {
            visits.push((n, self.finish_arg[last]));
        }
        let mut l = nb;
        for i in (1..n).rev() {
            let (pb, b) = (steps[i - 1].0, steps[i].0);
            if how[i * nb + l - 1] {
                visits.push((i, self.via_arg[pb * self.k + b]));
                l = nb;
            } else {
                l -= self.w(steps[i].2) as usize;
            }
        }
        visits.reverse();
        (total, visits)
    }

    /// Cost of grasps `(base, grasp, load)` with the given visits `(after, dropoff)`, or
    /// an error naming what is wrong (order, range, capacity, missing final visit).
    pub fn cost_with(
        &self,
        start: &[f64],
        nav: &[f64],
        steps: &[(usize, f64, u32)],
        visits: &[(usize, usize)],
    ) -> Result<f64, ProblemError> {
        let n = steps.len();
        let mut next = visits.iter().peekable();
        let mut prev_after = 0;
        for &(after, dd) in visits {
            if after <= prev_after || after > n {
                return Err(ProblemError(format!(
                    "drop-off visit after {after} grasps: visits must come after 1..={n} \
                     grasps, in increasing order, one per gap"
                )));
            }
            if dd >= self.d {
                return Err(ProblemError(format!(
                    "drop-off visit after {after} grasps uses drop-off {dd}, out of range \
                     0..{}",
                    self.d
                )));
            }
            prev_after = after;
        }
        if self.d > 0 && n > 0 && prev_after != n {
            return Err(ProblemError(
                "no final drop-off visit after the last grasp: with drop-offs every object \
                 must be delivered"
                    .into(),
            ));
        }
        let mut cost = 0.0;
        let mut load = 0u64;
        for (i, &(b, g, w)) in steps.iter().enumerate() {
            let visit = next.next_if(|v| v.0 == i).map(|v| v.1);
            cost += match (i, visit) {
                (0, _) => start[b],
                (_, Some(dd)) => self.leg(dd, steps[i - 1].0, b),
                (_, None) => nav[steps[i - 1].0 * self.k + b],
            };
            cost += g;
            if visit.is_some() {
                load = 0;
            }
            load += u64::from(w);
            if let Some(cap) = self.capacity.filter(|&c| load > u64::from(c)) {
                return Err(ProblemError(format!(
                    "the tray holds {load} slots after grasp {} (capacity {cap}); unload at a \
                     drop-off before",
                    i + 1
                )));
            }
        }
        if let Some(&(b, _, _)) = steps.last() {
            cost += match next.next() {
                Some(&(_, dd)) => self.to[dd * self.k + b] + self.unload[dd],
                None => self.finish[b],
            };
        }
        Ok(cost)
    }

    /// The heuristic's visits for grasps `(base, grasp, load)` in this order: before a
    /// grasp whose object no longer fits, the drop-off nearest to the current base; with
    /// drop-offs, the cheapest final visit. Empty when nothing must (or can) be unloaded.
    pub fn nearest_policy(&self, steps: &[(usize, f64, u32)]) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        if self.d == 0 {
            return out;
        }
        let cap = self.capacity.map_or(u64::MAX, u64::from);
        let mut load = 0u64;
        for (i, &(_, _, w)) in steps.iter().enumerate() {
            if i > 0 && load + u64::from(w) > cap {
                out.push((i, self.nearest(steps[i - 1].0)));
                load = 0;
            }
            load += u64::from(w);
        }
        if let Some(&(b, _, _)) = steps.last() {
            out.push((steps.len(), self.finish_arg[b]));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tray(cap: Option<u32>) -> Tray {
        Tray {
            capacity: cap,
            dropoffs: vec![
                Dropoff {
                    start_nav: 1.0,
                    to_nav: vec![1.0, 5.0],
                    from_nav: vec![1.0, 5.0],
                    unload: 0.5,
                },
                Dropoff {
                    start_nav: 1.0,
                    to_nav: vec![4.0, 1.0],
                    from_nav: vec![4.0, 1.0],
                    unload: 0.25,
                },
            ],
        }
    }

    #[test]
    fn validation_names_field_index_and_value() {
        let ok = tray(Some(2));
        assert!(ok
            .validate(2, false, [(0, 0, 1), (1, 1, 2)].into_iter())
            .is_ok());
        let e = ok
            .validate(2, false, [(3, 1, 3)].into_iter())
            .unwrap_err()
            .0;
        assert!(
            e.contains("actions[3].load = 3 (object 1) exceeds the tray capacity 2"),
            "{e}"
        );
        let e = ok
            .validate(2, false, [(0, 0, 0)].into_iter())
            .unwrap_err()
            .0;
        assert!(e.contains("actions[0].load = 0"), "{e}");
        let e = ok.validate(2, true, std::iter::empty()).unwrap_err().0;
        assert!(e.contains("end_nav"), "{e}");
        let e = Tray {
            capacity: Some(0),
            dropoffs: vec![],
        }
        .validate(2, false, std::iter::empty())
        .unwrap_err()
        .0;
        assert!(e.contains("capacity = 0"), "{e}");
        let mut bad = tray(None);
        bad.dropoffs[1].to_nav[1] = -2.0;
        let e = bad.validate(2, false, std::iter::empty()).unwrap_err().0;
        assert!(e.contains("dropoffs[1].to_nav[1] = -2"), "{e}");
        bad.dropoffs[1].to_nav[1] = 2.0;
        bad.dropoffs[1].from_nav.pop();
        let e = bad.validate(2, false, std::iter::empty()).unwrap_err().0;
        assert!(e.contains("dropoffs[1].from_nav has 1 entries"), "{e}");
        let mut bad = tray(None);
        bad.dropoffs[0].unload = f64::NAN;
        let e = bad.validate(2, false, std::iter::empty()).unwrap_err().0;
        assert!(e.contains("dropoffs[0].unload_time"), "{e}");
    }

    #[test]
    fn legs_take_the_cheapest_drop_off() {
        let l = Legs::new(&tray(Some(2)), 4, &[0, 1], None).unwrap();
        assert!(l.tracked && l.buckets == 2);
        // 0 -> d0 -> 0: 1 + 0.5 + 1; 1 -> d1 -> 1: 1 + 0.25 + 1; 0 -> 1: min(7.5, 5.25).
        assert_eq!(l.via(0, 0), 2.5);
        assert_eq!(l.via(1, 1), 2.25);
        assert_eq!((l.via(0, 1), l.via_arg[1]), (5.25, 1));
        assert_eq!(
            (l.finish.clone(), l.finish_arg.clone()),
            (vec![1.5, 1.25], vec![0, 1])
        );
        assert_eq!((l.nearest(0), l.nearest(1)), (0, 1));
        // Unlimited (or never binding) capacity: one bucket, loads ignored.
        let u = Legs::new(&tray(Some(4)), 4, &[0, 1], None).unwrap();
        assert!(!u.tracked && u.buckets == 1 && u.w(3) == 0);
        assert!(Legs::new(
            &Tray {
                capacity: Some(4),
                dropoffs: vec![]
            },
            4,
            &[0, 1],
            None
        )
        .is_none());
    }

    #[test]
    fn placement_is_optimal_and_matches_explicit_costs() {
        let l = Legs::new(&tray(Some(2)), 6, &[0, 1], None).unwrap();
        let start = [0.0, 0.0];
        let nav = [0.0, 10.0, 10.0, 0.0];
        // Three objects of load 1 at base 0, then one at base 1.
        let steps = [(0, 1.0, 1), (0, 1.0, 1), (0, 1.0, 1), (1, 1.0, 1)];
        let (c, v) = l.place(&start, &nav, &steps);
        // Must unload once among the first three; 0 -> 1 via d1 (5.25) beats nav (10).
        // Unloading after the first or the second grasp costs the same; the first wins.
        assert_eq!(v, vec![(1, 0), (3, 1), (4, 1)]);
        assert_eq!(c, 4.0 + 2.5 + 5.25 + 1.25);
        assert_eq!(l.cost_with(&start, &nav, &steps, &v), Ok(c));
        assert!(l
            .cost_with(&start, &nav, &steps, &[(3, 1), (4, 1)])
            .is_err());
        assert!(l
            .cost_with(&start, &nav, &steps, &[(2, 0), (3, 1)])
            .is_err());
        assert!(l
            .cost_with(&start, &nav, &steps, &[(2, 0), (4, 5)])
            .is_err());
        let p = l.nearest_policy(&steps);
        assert_eq!(p, vec![(2, 0), (4, 1)]);
        assert_eq!(
            l.cost_with(&start, &nav, &steps, &p),
            Ok(4.0 + 2.5 + 10.0 + 1.25)
        );
        // Without drop-offs and a binding capacity, too much load cannot be placed.
        let t = Tray {
            capacity: Some(2),
            dropoffs: vec![],
        };
        let n = Legs::new(&t, 3, &[0, 1], None).unwrap();
        assert_eq!(n.place(&start, &nav, &steps[..3]).0, INF);
        assert_eq!(n.place(&start, &nav, &steps[..2]), (2.0, vec![]));
    }
}
