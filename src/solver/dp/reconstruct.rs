//! The plan, walked back from the final state without a predecessor table.

use super::layout::{for_bits, Layout};
use crate::solver::Compact;

const INF: f64 = f64::INFINITY;

// Walk back from (full set, base b) by finding, at each step, a predecessor whose stored
// value reproduces the current one with the forward pass's exact arithmetic.
pub(super) fn reconstruct(
    c: &Compact,
    lay: &Layout,
    table: &[f64],
    full: u32,
    mut b: usize,
    mut v: f64,
) -> Vec<(usize, usize)> {
    let mut seq = Vec::with_capacity(c.n);
    let mut t = full;
    let mut u = vec![0u64; lay.words];
    'outer: while t != 0 {
        let mut m = t;
        while m != 0 {
            let obj = m.trailing_zeros() as usize;
            m &= m - 1;
            let s = t ^ (1 << obj);
            // Every option of `obj` at `b` that the forward pass could use from `s`: with
            // blockers an object may have several at one base.
            for (o, &(ob, g, _)) in c.options[obj].iter().enumerate() {
                if ob != b || !c.blockers[obj][o].allows_mask(s as u64) {
                    continue;
                }
                if s == 0 {
                    if c.start[b] + g == v {
                        seq.push((obj, o));
                        break 'outer;
                    }
                    continue;
                }
                lay.union(s, &mut u);
                let vals = &table[lay.range(s)];
                let mut found = None;
                for_bits(&u, |pos, pb| {
                    if found.is_none() && vals[pos] != INF && (vals[pos] + c.nav(pb, b)) + g == v {
                        found = Some((pb, vals[pos]));
                    }
                });
                if let Some((pb, pv)) = found {
                    seq.push((obj, o));
                    (t, b, v) = (s, pb, pv);
                    continue 'outer;
                }
            }
        }
        unreachable!("every stored DP value has a predecessor");
    }
    seq.reverse();
    seq
}
