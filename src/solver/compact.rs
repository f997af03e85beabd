//! The solvers' form of a problem: its bases re-indexed to those that host an action,
//! duplicate actions reduced to their Pareto set, the tray's tables attached.

use super::constraints::blockers::dominates;
use super::constraints::capacity::Legs;
use super::constraints::{self, Blockers, Grasped};
use super::{Matrix, Problem};

/// The problem re-indexed over the bases that host at least one action ("compact bases"),
/// with duplicate `(object, base)` actions reduced to their Pareto set: an action is
/// dropped only if another at the same base is no more expensive and has a subset of its
/// blockers (of equal ones the first is kept). Without blockers that is the cheapest one.
#[derive(Clone, Debug)]
pub struct Compact {
    pub n: usize,
    /// Number of compact bases.
    pub k: usize,
    pub start: Vec<f64>,
    /// `k * k`, row-major; the problem's own matrix when every base hosts an action.
    pub nav: Matrix,
    pub end: Option<Vec<f64>>,
    /// Per object: `(compact base, grasp cost, original action index)`, ascending base
    /// (several per base only when blockers differ), then ascending action index.
    pub options: Vec<Vec<(usize, f64, usize)>>,
    /// The blockers of each option, parallel to `options`.
    pub blockers: Vec<Vec<Blockers>>,
    /// The load of each option, parallel to `options`.
    pub loads: Vec<Vec<u32>>,
    /// The tray's tables over the compact bases; `None` when the tray changes nothing
    /// (no drop-off, capacity unlimited or never binding): then every solver runs its
    /// plain code path.
    pub legs: Option<Legs>,
}

impl Compact {
    pub fn new(p: &Problem) -> Compact {
        let mut used = vec![false; p.num_bases];
        for a in &p.actions {
            used[a.base] = true;
        }
        // Original base index of each compact base (ascending).
        let base_of: Vec<usize> = (0..p.num_bases).filter(|&b| used[b]).collect();
        let mut index = vec![usize::MAX; p.num_bases];
        for (c, &b) in base_of.iter().enumerate() {
            index[b] = c;
        }
        let k = base_of.len();
        let nav = if k == p.num_bases {
            // Every base is used: the compact bases are the original ones, share the data.
            p.nav.clone()
        } else {
            let mut nav = Vec::with_capacity(k * k);
            for &bi in &base_of {
                let row = &p.nav[bi * p.num_bases..(bi + 1) * p.num_bases];
                nav.extend(base_of.iter().map(|&bj| row[bj]));
            }
            Matrix::from(nav)
        };
        // Per object, its actions by (compact base, action index).
        let mut by_object: Vec<Vec<(usize, usize)>> = vec![Vec::new(); p.num_objects];
        for (ai, a) in p.actions.iter().enumerate() {
            by_object[a.object].push((index[a.base], ai));
        }
        let mut options = Vec::with_capacity(p.num_objects);
        let mut blockers = Vec::with_capacity(p.num_objects);
        let mut loads = Vec::with_capacity(p.num_objects);
        let mut run: Vec<((usize, f64, usize), Blockers)> = Vec::new();
        // Dominance also needs no more load (loads are all 1 without a tray).
        let load = |ai: usize| p.actions[ai].load;
        for mut acts in by_object {
            acts.sort_unstable();
            let (mut opts, mut bls, mut lds) = (Vec::new(), Vec::new(), Vec::new());
            for same_base in acts.chunk_by(|x, y| x.0 == y.0) {
                run.clear();
                for &(c, ai) in same_base {
                    let a = &p.actions[ai];
                    let bl = Blockers::new(&a.blockers);
                    // An earlier option that dominates this one wins (ties: the first).
                    if run
                        .iter()
                        .any(|(o, ob)| dominates(o.1, ob, a.cost, &bl) && load(o.2) <= a.load)
                    {
                        continue;
                    }
                    // Otherwise this one replaces every option it dominates.
                    run.retain(|(o, ob)| !(dominates(a.cost, &bl, o.1, ob) && a.load <= load(o.2)));
                    run.push(((c, a.cost, ai), bl));
                }
                run.sort_by_key(|x| x.0 .2);
                for (o, b) in run.drain(..) {
                    lds.push(load(o.2));
                    opts.push(o);
                    bls.push(b);
                }
            }
            options.push(opts);
            blockers.push(bls);
            loads.push(lds);
        }
        let end: Option<Vec<f64>> = p
            .end_nav
            .as_ref()
            .map(|e| base_of.iter().map(|&b| e[b]).collect());
        let legs = Legs::new(&p.tray, p.load_range().1, &base_of, end.as_deref());
        Compact {
            n: p.num_objects,
            k,
            start: base_of.iter().map(|&b| p.start_nav[b]).collect(),
            end,
            nav,
            options,
            blockers,
            loads,
            legs,
        }
    }

    /// The problem every bound is computed on: each leg `min(nav, via)` and, with
    /// drop-offs, the final visit as the end pose. A plan's cost is at least the cost
    /// of its grasp sequence here (a leg costs `nav` or some `via`, the close `finish`),
    /// so bounds of the relaxation are admissible. Without a tray: `self` unchanged.
    pub fn relaxed(&self) -> std::borrow::Cow<'_, Compact> {
        let Some(l) = &self.legs else {
            return std::borrow::Cow::Borrowed(self);
        };
        let mut r = self.clone();
        r.legs = None;
        for (x, &v) in r.nav.to_mut().iter_mut().zip(&l.via) {
            *x = x.min(v);
        }
        if l.d > 0 {
            r.end = Some(l.finish.clone());
        }
        std::borrow::Cow::Owned(r)
    }

    /// The grasps `(compact base, grasp, load)` of a sequence, for the tray's functions.
    pub fn steps(&self, seq: &[(usize, usize)]) -> Vec<(usize, f64, u32)> {
        seq.iter()
            .map(|&(n, o)| (self.options[n][o].0, self.options[n][o].1, self.loads[n][o]))
            .collect()
    }

    /// The cost of a sequence with its optimal drop-off visits (none without a tray);
    /// +inf when a blocker is violated or the loads cannot fit.
    pub fn placed(&self, seq: &[(usize, usize)]) -> (f64, Vec<(usize, usize)>) {
        let Some(l) = &self.legs else {
            return (self.cost_of(seq), Vec::new());
        };
        if !self.cost_of_prefix(seq).is_finite() {
            return (f64::INFINITY, Vec::new());
        }
        l.place(&self.start, &self.nav, &self.steps(seq))
    }

    /// The objects no plan can grasp, ascending (see [`constraints::clearable`]).
    pub fn unclearable(&self) -> Vec<usize> {
        constraints::unclearable(
            self.n,
            self.blockers
                .iter()
                .enumerate()
                .flat_map(|(n, bl)| bl.iter().map(move |b| (n, b))),
        )
    }

    /// Whether option `o` of object `n` may be taken once the objects in `done` are gone.
    #[inline]
    pub fn allowed(&self, n: usize, o: usize, done: &Grasped) -> bool {
        self.blockers[n][o].allows(done)
    }

    #[inline]
    pub fn nav(&self, i: usize, j: usize) -> f64 {
        self.nav[i * self.k + j]
    }

    #[inline]
    pub fn end(&self, b: usize) -> f64 {
        self.end.as_ref().map_or(0.0, |e| e[b])
    }

    /// Cost of a partial sequence, without the end pose; +inf when an option is taken
    /// before its blockers are gone (so that no search ever accepts such a sequence).
    pub fn cost_of_prefix(&self, seq: &[(usize, usize)]) -> f64 {
        let mut cost = 0.0;
        let mut at: Option<usize> = None;
        let mut done = Grasped::new(self.n);
        for &(n, o) in seq {
            if !self.allowed(n, o, &done) {
                return f64::INFINITY;
            }
            done.insert(n);
            let (b, g, _) = self.options[n][o];
            cost += match at {
                None => self.start[b],
                Some(a) => self.nav(a, b),
            };
            cost += g;
            at = Some(b);
        }
        cost
    }

    /// Cost of a sequence given as `(object, option index)` pairs, in compact terms
    /// (with a tray, its drop-off visits placed optimally).
    pub fn cost_of(&self, seq: &[(usize, usize)]) -> f64 {
        if self.legs.is_some() {
            return self.placed(seq).0;
        }
        // Same association as `Problem::evaluate`, so both give bit-identical costs.
        let end = seq
            .last()
            .map_or(0.0, |&(n, o)| self.end(self.options[n][o].0));
        self.cost_of_prefix(seq) + end
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::testutil::tiny;
    use crate::solver::Action;

    #[test]
    fn compact_keeps_cheapest_duplicate() {
        let mut p = tiny();
        p.actions.push(Action::new(1, 1, 2.0));
        let c = Compact::new(&p);
        assert_eq!(c.k, 2);
        assert_eq!(c.options[1], vec![(0, 7.0, 2), (1, 2.0, 3)]);
    }

    #[test]
    fn compact_keeps_the_pareto_set_per_base() {
        let p = Problem::new(
            3,
            1,
            vec![0.0],
            vec![0.0],
            None,
            vec![
                Action::new(0, 0, 1.0),
                Action {
                    blockers: vec![1],
                    ..Action::new(0, 0, 0.5)
                },
                Action {
                    blockers: vec![1, 2],
                    ..Action::new(0, 0, 0.5)
                }, // dominated by 1
                Action {
                    blockers: vec![2],
                    ..Action::new(0, 0, 2.0)
                }, // dominated by 0
                Action {
                    blockers: vec![2],
                    ..Action::new(0, 0, 0.25)
                },
                Action::new(1, 0, 3.0),
                Action::new(1, 0, 3.0), // equal: the first stays
                Action {
                    blockers: vec![0],
                    ..Action::new(2, 0, 1.0)
                },
                Action::new(2, 0, 1.0), // dominates the previous one
            ],
        )
        .unwrap();
        let c = Compact::new(&p);
        let idx = |n: usize| c.options[n].iter().map(|o| o.2).collect::<Vec<_>>();
        assert_eq!(idx(0), vec![0, 1, 4]);
        assert_eq!(c.blockers[0][1].objects(), &[1]);
        assert_eq!(idx(1), vec![5]);
        assert_eq!(idx(2), vec![8]);
        assert!(c.blockers[2][0].is_empty());
    }
}
