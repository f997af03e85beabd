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
//!   visit row `V_S[b'] = min_b E[S][L][b] + via[b][b']` (none for `S = {}`), computed
//!   as `min_d (min_b E[S][L][b] + to_d[b]) + unload_d + from_d[b']` in `O(K D)`.
//!   `R_S[j]` starts from `R_S[j - 1]` and relaxes only the bases whose value dropped;
//!   dominance (the triangle slack of `nav`, and the visit row) skips sources; each
//!   relaxation covers only the blocks of bases the extension reads.
//! * **extend** (per `T`, pulling): for `n` in `T`, an allowed option `(b', g, w)` of `n`
//!   and `l >= w`: `E[T][l][b'] = min(R_(T-n)[l - w][b'], V_(T-n)[b']) + g` (the first
//!   term only when `l - w >= 1`, or `T - n = {}`), then prefix minima over `l`.
//!
//! The job closes with `finish[b]` (the final visit with drop-offs, else `end_nav` or 0)
//! from bucket `L`. Bounds are those of [`Compact::relaxed`] raised by [`LoadBound`] (the
//! visits the tray forces; admissible, see there and docs/solver.md), per bucket;
//! pruning, the time limit and the lower bound work as in the plain DP. The plan, visits
//! included, is walked back from the stored values with the forward arithmetic, like
//! [`super::reconstruct`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::kernel::{relax, triangle_slack};
use super::layout::{for_bits, Layout};
use super::{binom, cmp_src, state_entries, DpOptions, Tally, HEAD, INF};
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
    let load_bound = LoadBound::new(c, legs, &bounds);
    let root_lb = {
        let mut r = vec![0.0; legs.buckets as usize + 1];
        let base = sub
            .as_ref()
            .map_or(bounds.root(), |s| s.remaining(0).max(bounds.root()));
        load_bound.fill(0, base, &mut r);
        r[0]
    };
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
    // Dominance inside a bucket (the direct rows use `nav` only): as in the plain DP.
    let slack = if opt.dominance.unwrap_or(stats.states > 8 * (k * k) as u64) {
        triangle_slack(&c.nav, k)
    } else {
        INF
    };
    let dominance = slack.is_finite();
    stats.triangle_slack = dominance.then_some(slack);
    let nd = legs.d;
    let full = ((1u64 << n) - 1) as u32;
    // V[b'] <= V[b] + nav[b][b'] + from_slack for every pair (the visit row is
    // min_d h_d + from_d[b']); a small margin absorbs the rounding of the factored sums.
    let from_slack = if nd > 0 {
        let mut s = 0.0f64;
        for dd in 0..nd {
            let from = &legs.from[dd * k..(dd + 1) * k];
            for b in 0..k {
                for (b2, &f2) in from.iter().enumerate() {
                    s = s.max(f2 - (from[b] + c.nav[b * k + b2]));
                }
            }
        }
        s + 1e-9
    } else {
        INF
    };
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
                || {
                    (
                        vec![0u64; lay.words],
                        Vec::<(f64, usize)>::new(),
                        vec![0.0f64; nb + 1],
                        vec![INF; nd],
                        (vec![0u64; lay.words], Vec::<(usize, usize)>::new()),
                    )
                },
                |(u, srcs, rest, heads, (tgt, runs)), (i, (block, live))| {
                    *live = false;
                    let mut t = Tally::default();
                    if timed_out() {
                        return t;
                    }
                    let s = lay.masks[ls + i];
                    let mut base = bounds.remaining(s as u64);
                    if let Some(sub) = &sub {
                        base = base.max(sub.remaining(s as u64));
                    }
                    load_bound.fill(s as u64, base, rest);
                    block.fill(INF);
                    if s == 0 {
                        t.lb_min = rest[0];
                        *live = rest[0] < ub;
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
                    // Only the bases the extension reads: those of the objects not in S,
                    // in aligned runs of CHUNK (the kernel works on contiguous slices).
                    lay.union(full ^ s, tgt);
                    target_runs(tgt, k, runs);
                    // The visit row, factored through the drop-offs:
                    // V[b'] = min_d (min_b E[S][L][b] + to_d[b]) + unload_d + from_d[b'].
                    if nd > 0 {
                        let bucket = &vals[(nb - 1) * size..nb * size];
                        let rj = rest[nb];
                        heads.fill(INF);
                        let mut any = false;
                        for_bits(u, |pos, b| {
                            let v = bucket[pos];
                            if v == INF || v + rj >= ub {
                                return;
                            }
                            any = true;
                            for (dd, h) in heads.iter_mut().enumerate() {
                                let x = v + legs.to[dd * k + b];
                                if x < *h {
                                    *h = x;
                                }
                            }
                        });
                        if any {
                            let visit = &mut block[(nb + 1) * k..];
                            for (dd, &h) in heads.iter().enumerate() {
                                relax(visit, &legs.from[dd * k..(dd + 1) * k], h + legs.unload[dd]);
                            }
                        }
                        *live = any;
                    }
                    for j in 1..=nb {
                        let bucket = &vals[(j - 1) * size..j * size];
                        let lower = (j > 1).then(|| &vals[(j - 2) * size..(j - 1) * size]);
                        let (done, row) = block.split_at_mut(j * k);
                        let (row, visit_row) = row.split_at_mut(k);
                        let visit_row = &visit_row[(nb - j) * k..];
                        if j > 1 {
                            // Every source of bucket j - 1 is one of bucket j: start from
                            // its row and relax only the bases that got cheaper.
                            let prev = &done[(j - 1) * k..];
                            for &(lo, hi) in runs.iter() {
                                row[lo..hi].copy_from_slice(&prev[lo..hi]);
                            }
                        }
                        let rj = rest[j];
                        srcs.clear();
                        for_bits(u, |pos, b| {
                            let v = bucket[pos];
                            if v == INF {
                                return;
                            }
                            // A state of load l* sits in every bucket j >= l*, each bound
                            // by rest[j] >= rest[l*]: the minimum over buckets bounds it.
                            t.lb_min = t.lb_min.min(v + rj);
                            if lower.is_some_and(|w| v >= w[pos]) {
                                // Relaxed (or pruned, or dominated) in bucket j - 1
                                // with the same value; the bound only grows with j.
                                t.dominated += 1;
                                return;
                            }
                            if v + rj >= ub {
                                t.pruned += 1;
                                return;
                            }
                            srcs.push((v, b));
                        });
                        if dominance {
                            let head = HEAD.min(srcs.len());
                            if srcs.len() > head {
                                srcs.select_nth_unstable_by(head, cmp_src);
                            }
                            srcs[..head].sort_unstable_by(cmp_src);
                        }
                        let head = if dominance { HEAD.min(srcs.len()) } else { 0 };
                        for (x, &(v, b)) in srcs.iter().enumerate() {
                            // After a visit the tray is empty, so a state no cheaper than
                            // the visit row at its base gains nothing from its own row.
                            if v >= visit_row[b] + from_slack {
                                t.dominated += 1;
                                continue;
                            }
                            if dominance && v >= row[b] + slack {
                                t.dominated += 1;
                                continue;
                            }
                            t.expanded += 1;
                            let nav = &c.nav[b * k..(b + 1) * k];
                            if x < head {
                                // The cheapest sources, over every base: their values at
                                // the other sources' bases are what dominance compares.
                                relax(row, nav, v);
                                continue;
                            }
                            for &(lo, hi) in runs.iter() {
                                relax(&mut row[lo..hi], &nav[lo..hi], v);
                            }
                        }
                    }
                    *live |= t.expanded > 0;
                    t
                },
            )
            .reduce(Tally::default, Tally::merge);
        if abort.load(Ordering::Relaxed) {
            break;
        }
        stats.expanded += tally.expanded;
        stats.pruned += tally.pruned;
        stats.dominated += tally.dominated;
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
                    // Keep "at most l" explicit. The rows already guarantee it (R_S[j]
                    // holds every source of R_S[j - 1], each bucket pruned by its own
                    // bound), so this only guards the invariant the bounds rely on.
                    for l in 1..nb {
                        let (lo, hi) = chunk.split_at_mut(l * size);
                        for (h, &x) in hi[..size].iter_mut().zip(&lo[(l - 1) * size..]) {
                            if x < *h {
                                *h = x;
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

// Granularity of the relaxed target runs (a multiple of the 4-wide kernel).
const CHUNK: usize = 8;

// The runs `[lo, hi)` of aligned CHUNK-blocks of `0..k` holding a bit of `bits`, merged.
fn target_runs(bits: &[u64], k: usize, runs: &mut Vec<(usize, usize)>) {
    runs.clear();
    let mut lo = 0;
    while lo < k {
        let (w, off) = (lo / 64, lo % 64);
        if (bits[w] >> off) & ((1u64 << CHUNK) - 1) != 0 {
            let hi = (lo + CHUNK).min(k);
            match runs.last_mut() {
                Some(r) if r.1 == lo => r.1 = hi,
                _ => runs.push((lo, hi)),
            }
        }
        lo += CHUNK;
    }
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
    let rank = |u: &[u64], b: usize| {
        u[..b / 64]
            .iter()
            .map(|w| w.count_ones() as usize)
            .sum::<usize>()
            + (u[b / 64] & ((1u64 << (b % 64)) - 1)).count_ones() as usize
    };
    'outer: while t != 0 {
        // A value copied up by the prefix minima came from a lower bucket: go there.
        lay.union(t, &mut u);
        let r = lay.range(t);
        let (size, pos) = (r.len(), rank(&u, b));
        while l > 1 && table[r.start * nb + (l - 2) * size + pos] == v {
            l -= 1;
        }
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
                // Direct: the row of bucket l - w holds sources of every bucket up to it.
                for j in (1..=l.saturating_sub(w)).rev() {
                    let vals = bucket(j);
                    for_bits(&u, |pos, pb| {
                        let x = vals[pos];
                        if found.is_none() && x != INF && (x + c.nav[pb * k + b]) + g == v {
                            found = Some((pb, x, j, None));
                        }
                    });
                    if found.is_some() {
                        break;
                    }
                }
                // Through a visit, from bucket L, with the factored sums of the forward pass.
                if found.is_none() {
                    let vals = bucket(nb);
                    for_bits(&u, |pos, pb| {
                        let x = vals[pos];
                        if found.is_some() || x == INF {
                            return;
                        }
                        for dd in 0..legs.d {
                            let y = ((x + legs.to[dd * k + pb]) + legs.unload[dd])
                                + legs.from[dd * k + b];
                            if y + g == v {
                                found = Some((pb, x, nb, Some(dd)));
                                return;
                            }
                        }
                    });
                }
                if let Some((pb, x, j, through)) = found {
                    seq.push((obj, o));
                    if let Some(dd) = through {
                        visits.push((s.count_ones() as usize, dd));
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

/// Admissible bounds on the rest of a plan that count the drop-off visits the tray
/// forces (see docs/solver.md, "Bounds with the tray").
///
/// From a state of load `l` with remaining objects `R` and drop-offs, every plan makes at
/// least `ceil((l + W(R)) / C)` more visits, the final one included, where `W(R)` sums
/// the smallest (tracked) load of each object in `R`; so at least `V = ceil((l + W) / C)
/// - 1` legs into objects of `R` go through a drop-off. Such a leg into `r` costs at
/// least `vin[r] = min_(b,g) g + min_p via[p][b]` with its grasp, and at least the
/// relaxed term `lb_in[r]` of [`Bounds`] anyway, so the in-sum grows by the `V` smallest
/// `e[r] = max(0, vin[r] - lb_in[r])` over `R`. In the averaged sum each visit leg has
/// `via - min(nav, via) >= delta` (the smallest such gap over all pairs of bases) and is
/// counted twice, except the first leg, once: it grows by `(V - 1/2) * delta`. Without
/// drop-offs a state with `l + W > C` has no completion at all.
pub(super) struct LoadBound {
    cap: u64,
    tracked: bool,
    drop: bool,
    wmin: Vec<u64>,
    extra: Vec<f64>,
    delta: f64,
    lb_in: Vec<f64>,
    lb_avg: Option<Vec<f64>>,
    min_end: f64,
}

impl LoadBound {
    pub(super) fn new(c: &Compact, legs: &Legs, bounds: &Bounds) -> LoadBound {
        let k = c.k;
        const SAFE: f64 = 1e-10;
        // min_p via[p][b] per base.
        let mut via_in = vec![INF; k];
        for p in 0..k {
            for (x, &y) in via_in.iter_mut().zip(&legs.via[p * k..(p + 1) * k]) {
                *x = x.min(y);
            }
        }
        let extra = (0..c.n)
            .map(|r| {
                let vin = c.options[r]
                    .iter()
                    .map(|&(b, g, _)| g + via_in[b])
                    .fold(INF, f64::min);
                let e = vin * (1.0 - SAFE) - bounds.lb_in[r] * (1.0 + SAFE);
                if e.is_finite() {
                    e.max(0.0)
                } else {
                    0.0
                }
            })
            .collect();
        let mut delta = INF;
        for (&nv, &vv) in c.nav.iter().zip(&legs.via) {
            delta = delta.min((vv - nv).max(0.0));
        }
        let delta = if delta.is_finite() {
            delta * (1.0 - SAFE)
        } else {
            0.0
        };
        LoadBound {
            cap: u64::from(legs.buckets),
            tracked: legs.tracked,
            drop: legs.d > 0,
            wmin: c
                .loads
                .iter()
                .map(|ls| ls.iter().map(|&w| u64::from(legs.w(w))).min().unwrap_or(0))
                .collect(),
            extra,
            delta,
            lb_in: bounds.lb_in.clone(),
            lb_avg: bounds.lb_avg.clone(),
            min_end: bounds.min_end,
        }
    }

    /// `out[l]`, `l = 0..=C`: a bound on the rest after grasping `done`, with load `l`
    /// since the last visit, never below `base` (the bound without the tray's visits).
    pub(super) fn fill(&self, done: u64, base: f64, out: &mut [f64]) {
        out.fill(base);
        if !self.tracked {
            return;
        }
        let n = self.wmin.len();
        let mut e = [0.0f64; 64];
        let (mut cnt, mut w, mut si, mut sa) = (0usize, 0u64, self.min_end, 0.0);
        for r in (0..n).filter(|&r| done >> r & 1 == 0) {
            e[cnt] = self.extra[r];
            cnt += 1;
            w += self.wmin[r];
            si += self.lb_in[r];
            if let Some(a) = &self.lb_avg {
                sa += a[r];
            }
        }
        let e = &mut e[..cnt];
        e.sort_unstable_by(f64::total_cmp);
        for (l, o) in out.iter_mut().enumerate() {
            let load = l as u64 + w;
            if !self.drop {
                if load > self.cap {
                    *o = INF;
                }
                continue;
            }
            let visits = (load.div_ceil(self.cap) as usize)
                .saturating_sub(1)
                .min(cnt);
            if visits == 0 {
                continue;
            }
            let mut b = si + e[..visits].iter().sum::<f64>();
            if self.lb_avg.is_some() {
                b = b.max(sa + (visits as f64 - 0.5) * self.delta);
            }
            *o = o.max(b * (1.0 - SAFE_REL));
        }
    }
}

const SAFE_REL: f64 = 1e-12;
