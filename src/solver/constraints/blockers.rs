//! Blockers: objects that must have been grasped before an action can be taken (the arm
//! would otherwise sweep through them).
//!
//! Everything about them lives here: their representation per action/option
//! ([`Blockers`]), whether an option is allowed given the grasped set (a bitmask for the
//! DP, a [`Grasped`] bitset of any size for the other solvers), their validation, the
//! Pareto comparison used when duplicate `(object, base)` options are reduced, and the
//! *clearable closure*: from nothing grasped, repeatedly add any object having an action
//! whose blockers are all grasped. Adding objects never disables an action, so the fixed
//! point is the unique largest set of objects that any plan can clear.

use crate::solver::ProblemError;

/// The blockers of one action (or compact option): sorted, duplicate-free object indices.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Blockers {
    list: Vec<usize>,
    /// The same set as a bitmask; exact when every index is below 64 (the DP's range).
    mask: u64,
}

impl Blockers {
    /// From object indices (validated by [`validate`]); order does not matter.
    pub fn new(objects: &[usize]) -> Blockers {
        let mut list = objects.to_vec();
        list.sort_unstable();
        list.dedup();
        let mask = list
            .iter()
            .filter(|&&m| m < 64)
            .fold(0u64, |acc, &m| acc | 1 << m);
        Blockers { list, mask }
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The blocking objects, ascending.
    pub fn objects(&self) -> &[usize] {
        &self.list
    }

    /// Allowed once the objects in the bitmask `done` are grasped. Only for N <= 64.
    #[inline(always)]
    pub fn allows_mask(&self, done: u64) -> bool {
        self.mask & !done == 0
    }

    /// Allowed once the objects in `done` are grasped (any N).
    #[inline]
    pub fn allows(&self, done: &Grasped) -> bool {
        self.list.iter().all(|&m| done.has(m))
    }

    /// The first blocker not yet grasped, if any.
    pub fn first_missing(&self, done: &Grasped) -> Option<usize> {
        self.list.iter().copied().find(|&m| !done.has(m))
    }

    /// Every blocker of `self` is one of `other`'s: `self` is allowed whenever `other` is.
    pub fn subset_of(&self, other: &Blockers) -> bool {
        // Both sorted: one merge pass.
        let mut it = other.list.iter();
        self.list.iter().all(|m| it.any(|x| x == m))
    }
}

/// Option `a = (cost, blockers)` makes option `b` at the same base useless: it is no more
/// expensive and allowed whenever `b` is.
pub fn dominates(a_cost: f64, a: &Blockers, b_cost: f64, b: &Blockers) -> bool {
    a_cost <= b_cost && a.subset_of(b)
}

/// A set of grasped objects, for any number of objects.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Grasped(Vec<u64>);

impl Grasped {
    pub fn new(n: usize) -> Grasped {
        Grasped(vec![0; n.div_ceil(64)])
    }

    #[inline]
    pub fn has(&self, m: usize) -> bool {
        self.0[m / 64] >> (m % 64) & 1 == 1
    }

    #[inline]
    pub fn insert(&mut self, m: usize) {
        self.0[m / 64] |= 1 << (m % 64);
    }

    #[inline]
    pub fn remove(&mut self, m: usize) {
        self.0[m / 64] &= !(1 << (m % 64));
    }
}

/// Check the blockers of `actions[i]` (grasping `object`) for a problem of `n` objects.
pub fn validate(i: usize, object: usize, blockers: &[usize], n: usize) -> Result<(), ProblemError> {
    let mut seen = Grasped::new(n);
    for (j, &m) in blockers.iter().enumerate() {
        if m >= n {
            return Err(ProblemError(format!(
                "actions[{i}].blockers[{j}] = {m} (object {object}) is out of range 0..{n}; \
                 blockers are indices of other objects"
            )));
        }
        if m == object {
            return Err(ProblemError(format!(
                "actions[{i}].blockers[{j}] = {m}: object {object} cannot block its own grasp; \
                 remove it from the list"
            )));
        }
        if seen.has(m) {
            return Err(ProblemError(format!(
                "actions[{i}].blockers[{j}] = {m} (object {object}) is listed twice; list each \
                 blocking object once"
            )));
        }
        seen.insert(m);
    }
    Ok(())
}

/// The clearable closure of `n` objects whose actions are `(object, blockers)`: which
/// objects some plan can grasp. Deterministic and `O(rounds * actions)`.
pub fn clearable<'a>(
    n: usize,
    actions: impl Iterator<Item = (usize, &'a Blockers)> + Clone,
) -> Vec<bool> {
    let mut done = Grasped::new(n);
    let mut out = vec![false; n];
    loop {
        let mut grew = false;
        for (obj, b) in actions.clone() {
            if !out[obj] && b.allows(&done) {
                out[obj] = true;
                done.insert(obj);
                grew = true;
            }
        }
        if !grew {
            return out;
        }
    }
}

/// The objects outside the clearable closure, ascending.
pub fn unclearable<'a>(
    n: usize,
    actions: impl Iterator<Item = (usize, &'a Blockers)> + Clone,
) -> Vec<usize> {
    let ok = clearable(n, actions);
    (0..n).filter(|&m| !ok[m]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(x: &[usize]) -> Blockers {
        Blockers::new(x)
    }

    #[test]
    fn allowed_by_mask_and_by_set_agree() {
        let bl = b(&[3, 1]);
        assert_eq!(bl.objects(), &[1, 3]);
        assert!(!bl.allows_mask(0b0010));
        assert!(bl.allows_mask(0b1010));
        assert!(bl.allows_mask(0b1110));
        let mut g = Grasped::new(100);
        g.insert(1);
        assert!(!bl.allows(&g));
        assert_eq!(bl.first_missing(&g), Some(3));
        g.insert(3);
        assert!(bl.allows(&g));
        g.remove(1);
        assert_eq!(bl.first_missing(&g), Some(1));
        // Beyond 64 objects the set form works.
        let big = b(&[70, 99]);
        g.insert(70);
        assert!(!big.allows(&g));
        g.insert(99);
        assert!(big.allows(&g));
        assert!(b(&[]).allows(&Grasped::new(0)) && b(&[]).allows_mask(0));
    }

    #[test]
    fn subset_and_dominance() {
        assert!(b(&[]).subset_of(&b(&[2])));
        assert!(b(&[2]).subset_of(&b(&[1, 2, 5])));
        assert!(!b(&[2, 3]).subset_of(&b(&[1, 2, 5])));
        assert!(!b(&[4]).subset_of(&b(&[])));
        assert!(dominates(1.0, &b(&[1]), 1.0, &b(&[1, 2])));
        assert!(!dominates(1.5, &b(&[1]), 1.0, &b(&[1, 2])));
        assert!(!dominates(1.0, &b(&[3]), 2.0, &b(&[1, 2])));
    }

    #[test]
    fn validation_names_field_value_and_object() {
        assert!(validate(0, 1, &[0, 2], 3).is_ok());
        let e = validate(4, 1, &[0, 5], 3).unwrap_err().0;
        assert!(
            e.contains("actions[4].blockers[1] = 5") && e.contains("0..3"),
            "{e}"
        );
        let e = validate(2, 1, &[1], 3).unwrap_err().0;
        assert!(
            e.contains("actions[2].blockers[0] = 1") && e.contains("own"),
            "{e}"
        );
        let e = validate(0, 0, &[2, 1, 2], 3).unwrap_err().0;
        assert!(
            e.contains("actions[0].blockers[2] = 2") && e.contains("twice"),
            "{e}"
        );
    }

    #[test]
    fn closure_follows_chains_and_stops_at_cycles() {
        // 0 free; 1 needs 0; 2 needs 1 or (via another action) 4; 3 and 4 block each other;
        // 5 needs 3.
        let acts = [
            (0, b(&[])),
            (1, b(&[0])),
            (2, b(&[4])),
            (2, b(&[1])),
            (3, b(&[4])),
            (4, b(&[3])),
            (5, b(&[3, 0])),
        ];
        let it = acts.iter().map(|(o, bl)| (*o, bl));
        assert_eq!(
            clearable(6, it.clone()),
            vec![true, true, true, false, false, false]
        );
        assert_eq!(unclearable(6, it), vec![3, 4, 5]);
        // Listed in reverse dependency order it takes several rounds, same answer.
        let chain = [(2, b(&[1])), (1, b(&[0])), (0, b(&[]))];
        assert_eq!(
            clearable(3, chain.iter().map(|(o, bl)| (*o, bl))),
            vec![true; 3]
        );
        assert!(clearable(0, std::iter::empty()).is_empty());
    }
}
