//! The exact DP with a tray: states (grasped set `S`, load bucket `l`, base `b`).
//!
//! `E[S][l][b]` is the cheapest way to have grasped exactly `S`, the last grasp from `b`,
//! with at most `l` slots loaded since the last drop-off visit (`l = 1..=L`, `L` the
//! capacity; one bucket when the capacity cannot bind, see
//! [`crate::solver::constraints::capacity`]). Less load is never worse, so "at most" is
//! what each bucket stores, and a transition reads one row per bucket:
//!
//! * **relax** (per `S` of layer k): `R_S[j][b'] = min_b E[S][j][b] + nav[b][b']` for
//!   `j = 1..=L` (for `S = {}`: `start_nav[b']` for every `j`, the tray empty), and the
//!   visit row `V_S[b'] = min_b E[S][L][b] + via[b][b']` (none for `S = {}`).
//! * **extend** (per `T`, pulling): for `n` in `T`, an allowed option `(b', g, w)` of `n`
//!   and `l >= w`: `E[T][l][b'] = min(R_(T-n)[l - w][b'], V_(T-n)[b']) + g` (the first
//!   term only when `l - w >= 1`, or `T - n = {}`).
//!
//! The job closes with `finish[b]` (the final visit with drop-offs, else `end_nav` or 0)
//! from bucket `L`. Bounds are those of [`Compact::relaxed`] (admissible, see there),
//! pruning, the time limit and the lower bound work as in the plain DP; dominance is
//! not used here. The plan, visits included, is walked back from the stored values with
//! the forward arithmetic, like [`super::reconstruct`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::kernel::relax;
use super::layout::{for_bits, Layout};
use super::{binom, state_entries, DpOptions, Tally, INF};
use crate::solver::bounds::{Bounds, SubsetBound};
use crate::solver::constraints::Legs;
use crate::solver::{heuristic, local, to_actions, Compact, Problem, Solution, SolveError, Stats};

/// Bytes of the tray DP: the plain estimate with every state and relaxation row times
/// its load factor (`L` buckets, `L + 2` rows).
pub(super) fn estimate(c: &Compact, legs: &Legs) -> u64 {
    let n = c.n as u64;
    let l = u64::from(legs.buckets);
    let subsets = 1u64 << n;
    let max_layer = binom(n, n / 2);
    let words = c.k.div_ceil(64) as u64;
    let entries = state_entries(c).saturating_mul(l);
    subsets * (4 + 4 + 8)
        + entries.saturating_mul(8)
        + max_layer.saturating_mul(c.k as u64 * 8 * (l + 2) + 1 + 16)
        + n * words * 8
}

pub(super) fn solve(
    p: &Problem,
    c: &Compact,
    legs: &Legs,
    opt: &DpOptions,
    t0: Instant,
    bytes: u64,
) -> Result<Solution, SolveError> {
    let deadline = opt.time_limit.map(|d| t0 + d);
    let relaxed = c.relaxed();
    let bounds = Bounds::new(&relaxed);
    let sub = opt.subset_bound.then(|| SubsetBound::new(&relaxed));
    let root_lb = bounds.root();
    let inc = local::improve(c, &heuristic::feasible_start(c), opt.local_rounds);
    let (inc_cost, inc_visits) = c.placed(&inc);
    let ub = inc_cost.min(opt.cutoff.unwrap_or(INF));
    let mut stats = Stats {
        subsets: 1 << c.n,
        memory_bytes: bytes,
        incumbent_cost: inc_cost,
        root_lower_bound: root_lb.min(inc_cost),
        subset_bound: opt.subset_bound,
        ..Stats::default()
    };
    let incumbent = |stats: Stats, lb: f64| -> Result<Solution, SolveError> {
        if !inc_cost.is_finite() {
            // Only without drop-offs, when no choice of options fits the tray.
            return Err(SolveError::Infeasible(p.tray.infeasible(p.load_range().0)));
        }
        let sequence = to_actions(c, &inc);
        let cost = p
            .evaluate_with(&sequence, &inc_visits)
            .expect("incumbent is a plan");
        let optimal = lb >= inc_cost;
        Ok(Solution {
            sequence,
            unloads: inc_visits.clone(),
            cost,
            optimal,
            lower_bound: if optimal { cost } else { lb.min(cost) },
            stats,
        })
    };
    if c.n == 0 {
        return incumbent(stats, 0.0);
    }
    let lay = Layout::new(c);
    let (n, k) = (c.n, c.k);
    let nb = legs.buckets as usize;
    let rows = nb + 2;
    let slots = *lay.offsets.last().expect("offsets has 2^n + 1 entries");
    stats.states = (slots * nb) as u64;
    let mut table = vec![INF; slots * nb];
    let max_layer = (0..=n)
        .map(|l| lay.layer_start[l + 1] - lay.layer_start[l])
        .max()
        .unwrap_or(1);
    // Per subset of the layer: rows 0..=L (R_S[j], row 0 only for the empty set) and the
    // visit row L + 1.
    let mut d = vec![INF; max_layer * rows * k];
    let mut alive = vec![false; max_layer];
    let abort = AtomicBool::new(false);
    let timed_out = || {
        if deadline.is_some_and(|t| Instant::now() > t) {
            abort.store(true, Ordering::Relaxed);
        }
        abort.load(Ordering::Relaxed)
    };
    let mut frontier_lb = root_lb;
    for layer in 0..n {
        let (ls, le) = (lay.layer_start[layer], lay.layer_start[layer + 1]);
        let len = le - ls;
        let tab = &table;
        let tally = d[..len * rows * k]
            .par_chunks_mut(rows * k)
            .zip(alive[..len].par_iter_mut())
            .enumerate()
            .with_min_len(32)
            .map_init(
                || vec![0u64; lay.words],
                |u, (i, (block, live))| {
                    *live = false;
                    let mut t = Tally::default();
                    if timed_out() {
                        return t;
                    }
                    let s = lay.masks[ls + i];
                    let mut rest = bounds.remaining(s as u64);
                    if let Some(sub) = &sub {
                        rest = rest.max(sub.remaining(s as u64));
                    }
                    block.fill(INF);
                    if s == 0 {
                        t.lb_min = rest;
                        *live = rest < ub;
                        for j in 0..=nb {
                            block[j * k..(j + 1) * k].copy_from_slice(&c.start);
                        }
                        (t.expanded, t.pruned) = (u64::from(*live), u64::from(!*live));
                        return t;
                    }
                    let (o0, o1) = (lay.offsets[ls + i], lay.offsets[ls + i + 1]);
                    let size = o1 - o0;
                    let vals = &tab[o0 * nb..o1 * nb];
                    lay.union(s, u);
                    for j in 1..=nb {
                        let bucket = &vals[(j - 1) * size..j * size];
                        for_bits(u, |pos, b| {
                            let v = bucket[pos];
                            if v == INF {
                                return;
                            }
                            if j == nb {
                                t.lb_min = t.lb_min.min(v + rest);
                            }
                            if v + rest >= ub {
                                t.pruned += 1;
                                return;
                            }
                            t.expanded += 1;
                            relax(
                                &mut block[j * k..(j + 1) * k],
                                &c.nav[b * k..(b + 1) * k],
                                v,
                            );
                            if j == nb {
                                relax(&mut block[(nb + 1) * k..], &legs.via[b * k..(b + 1) * k], v);
                            }
                        });
                    }
                    *live = t.expanded > 0;
                    t
                },
            )
            .reduce(Tally::default, Tally::merge);
        if abort.load(Ordering::Relaxed) {
            break;
        }
        stats.expanded += tally.expanded;
        stats.pruned += tally.pruned;
        frontier_lb = frontier_lb.max(tally.lb_min.min(ub));

        let (ns, ne) = (lay.layer_start[layer + 1], lay.layer_start[layer + 2]);
        let (_, upper) = table.split_at_mut(lay.offsets[ns] * nb);
        let mut rest = &mut upper[..(lay.offsets[ne] - lay.offsets[ns]) * nb];
        let mut chunks: Vec<&mut [f64]> = Vec::with_capacity(ne - ns);
        for gi in ns..ne {
            let (a, b) = rest.split_at_mut((lay.offsets[gi + 1] - lay.offsets[gi]) * nb);
            chunks.push(a);
            rest = b;
        }
        let (dd, al) = (&d, &alive);
        chunks
            .into_par_iter()
            .enumerate()
            .with_min_len(32)
            .for_each_init(
                || (vec![0u64; lay.words], vec![0usize; lay.words]),
                |(u, cum), (i, chunk)| {
                    if timed_out() {
                        return;
                    }
                    let t = lay.masks[ns + i];
                    lay.union(t, u);
                    let mut acc = 0;
                    for (cw, w) in cum.iter_mut().zip(u.iter()) {
                        *cw = acc;
                        acc += w.count_ones() as usize;
                    }
                    let size = acc;
                    chunk.fill(INF);
                    let mut m = t;
                    while m != 0 {
                        let obj = m.trailing_zeros() as usize;
                        m &= m - 1;
                        let s = t ^ (1 << obj);
                        let r = lay.rank_in_layer[s as usize] as usize;
                        if !al[r] {
                            continue;
                        }
                        let block = &dd[r * rows * k..(r + 1) * rows * k];
                        let visit = &block[(nb + 1) * k..];
                        let bl = &c.blockers[obj];
                        for (o, &(b, g, _)) in c.options[obj].iter().enumerate() {
                            if !bl[o].allows_mask(s as u64) {
                                continue;
                            }
                            let w = legs.w(c.loads[obj][o]) as usize;
                            let pos = cum[b / 64]
                                + (u[b / 64] & ((1u64 << (b % 64)) - 1)).count_ones() as usize;
                            for l in w.max(1)..=nb {
                                let j = l - w;
                                let mut x = visit[b];
                                if j >= 1 || s == 0 {
                                    let y = block[j * k + b];
                                    if y < x {
                                        x = y;
                                    }
                                }
                                let v = x + g;
                                let slot = &mut chunk[(l - 1) * size + pos];
                                if v < *slot {
                                    *slot = v;
                                }
                            }
                        }
                    }
                },
            );
        if abort.load(Ordering::Relaxed) {
            break;
        }
        stats.layers_done = layer + 1;
    }
    stats.timed_out = abort.load(Ordering::Relaxed);
    if stats.timed_out {
        return incumbent(stats, frontier_lb);
    }
    let full = ((1u64 << n) - 1) as u32;
    let mut u = vec![0u64; lay.words];
    lay.union(full, &mut u);
    let r = lay.range(full);
    let size = r.len();
    let vals = &table[r.start * nb + (nb - 1) * size..r.start * nb + nb * size];
    let (mut best, mut best_b, mut best_stored) = (INF, usize::MAX, INF);
    for_bits(&u, |pos, b| {
        let v = vals[pos] + legs.finish[b];
        if v < best {
            (best, best_b, best_stored) = (v, b, vals[pos]);
        }
    });
    if best >= inc_cost || best_b == usize::MAX {
        if !inc_cost.is_finite() && best == INF {
            return Err(SolveError::Infeasible(p.tray.infeasible(p.load_range().0)));
        }
        if inc_cost.is_finite() {
            return incumbent(stats, best.min(ub));
        }
    }
    let (seq, mut visits) = reconstruct(c, legs, &lay, &table, full, best_b, best_stored);
    if legs.d > 0 {
        visits.push((n, legs.finish_arg[best_b]));
    }
    let sequence = to_actions(c, &seq);
    let cost = p
        .evaluate_with(&sequence, &visits)
        .expect("DP sequence is a plan");
    let optimal = best < ub;
    Ok(Solution {
        sequence,
        unloads: visits,
        cost,
        optimal,
        lower_bound: if optimal { cost } else { ub },
        stats,
    })
}

// Walk back from (full set, bucket L, base b) with the forward pass's exact arithmetic;
// returns the grasps and the visits between them (not the final one).
#[allow(clippy::type_complexity)]
fn reconstruct(
    c: &Compact,
    legs: &Legs,
    lay: &Layout,
    table: &[f64],
    full: u32,
    mut b: usize,
    mut v: f64,
) -> (Vec<(usize, usize)>, Vec<(usize, usize)>) {
    let nb = legs.buckets as usize;
    let k = c.k;
    let mut seq = Vec::with_capacity(c.n);
    let mut visits = Vec::new();
    let (mut t, mut l) = (full, nb);
    let mut u = vec![0u64; lay.words];
    'outer: while t != 0 {
        let mut m = t;
        while m != 0 {
            let obj = m.trailing_zeros() as usize;
            m &= m - 1;
            let s = t ^ (1 << obj);
            for (o, &(ob, g, _)) in c.options[obj].iter().enumerate() {
                let w = legs.w(c.loads[obj][o]) as usize;
                if ob != b || w > l || !c.blockers[obj][o].allows_mask(s as u64) {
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
                let r = lay.range(s);
                let size = r.len();
                let base = r.start * nb;
                let bucket = |j: usize| &table[base + (j - 1) * size..base + j * size];
                let mut found = None;
                // Direct, from bucket l - w.
                if l > w {
                    let vals = bucket(l - w);
                    for_bits(&u, |pos, pb| {
                        let x = vals[pos];
                        if found.is_none() && x != INF && (x + c.nav[pb * k + b]) + g == v {
                            found = Some((pb, x, l - w, false));
                        }
                    });
                }
                // Through a visit, from bucket L.
                if found.is_none() {
                    let vals = bucket(nb);
                    for_bits(&u, |pos, pb| {
                        let x = vals[pos];
                        if found.is_none() && x != INF && (x + legs.via(pb, b)) + g == v {
                            found = Some((pb, x, nb, true));
                        }
                    });
                }
                if let Some((pb, x, j, through)) = found {
                    seq.push((obj, o));
                    if through {
                        visits.push((s.count_ones() as usize, legs.via_arg[pb * k + b]));
                    }
                    (t, b, v, l) = (s, pb, x, j);
                    continue 'outer;
                }
            }
        }
        unreachable!("every stored DP value has a predecessor");
    }
    seq.reverse();
    visits.reverse();
    (seq, visits)
}
