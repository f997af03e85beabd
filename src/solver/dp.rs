//! The exact dynamic program over states (grasped set `S`, current base `b`).
//!
//! `C[S][b]` is the cheapest way to have grasped exactly `S`, the last grasp made from
//! base `b`. Layers of equal `|S|` are processed in turn, each in two parallel phases:
//!
//! * **relax** (per subset `S` of layer k): `D_S[b'] = min_b C[S][b] + nav[b][b']`
//!   (or `start_nav[b']` for the empty set), one min-plus product shared by every next
//!   object. States whose cost plus an admissible bound on the rest ([`Bounds`]) cannot
//!   beat the incumbent are skipped here.
//! * **extend** (per subset `T` of layer k+1, pulling): `C[T][b'] = min over n in T and
//!   options (b', g) of n: D_(T-n)[b'] + g`. Each worker writes only its own `T`, and the
//!   minimum is taken in a fixed order, so the result does not depend on thread timing.
//!
//! Memory is kept lean by storing, per subset, only the bases where its last grasp can
//! have happened (the union of its objects' option bases, indexed by rank in a bitset),
//! and the relaxation rows only for the current layer. The plan is reconstructed
//! backwards by recomputing which predecessor produced each stored value (bit-exact, as
//! the forward pass used the same arithmetic), so no predecessor table is kept.
//!
//! Room to grow: the state is `(S, b)` and the transition "add object n from one of its
//! options". Precedence ("n only once m is gone") is a filter on `n` given `S` in the
//! extend phase, which keeps every argument above valid (the bound stays admissible).
//! A tray capacity adds the tray load to the state (or, with unit loads, `|S| mod cap`,
//! which the layer already knows) and a drop-off leg to the relaxation when it is full.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::bounds::{Bounds, SubsetBound};
use super::{heuristic, local, to_actions, Compact, Problem, Solution, SolveError, Stats};

/// Knobs of the exact solver.
#[derive(Clone, Debug)]
pub struct DpOptions {
    /// Stop after this long and return the incumbent with a proven lower bound.
    pub time_limit: Option<Duration>,
    /// Refuse before allocating when the estimate exceeds this many bytes.
    pub memory_budget: u64,
    /// Search only for plans strictly cheaper than this (e.g. known from another run).
    pub cutoff: Option<f64>,
    /// Rounds of local search applied to the baseline to form the incumbent.
    pub local_rounds: usize,
    /// Dominance between states of one subset: `None` decides by size, `Some(true)`
    /// computes the triangle slack whatever the size, `Some(false)` disables it.
    pub dominance: Option<bool>,
    /// Also apply the subset-dependent bound ([`SubsetBound`]). It prunes more but costs
    /// about `options * |R|` per subset; off by default, as it did not pay for itself in
    /// one-off trials (no benchmark in `benchmarks/` times it).
    pub subset_bound: bool,
}

/// Default memory budget of the DP tables: 8 GiB.
pub const DEFAULT_MEMORY_BUDGET: u64 = 8 << 30;

impl Default for DpOptions {
    fn default() -> Self {
        DpOptions {
            time_limit: None,
            memory_budget: DEFAULT_MEMORY_BUDGET,
            cutoff: None,
            local_rounds: local::DEFAULT_ROUNDS,
            dominance: None,
            subset_bound: false,
        }
    }
}

/// Largest object count a bitmask state supports.
pub const MAX_OBJECTS: usize = 30;

const INF: f64 = f64::INFINITY;

/// Bytes the DP will allocate for this problem (tables, layer buffers, indices).
pub fn memory_estimate(p: &Problem) -> u64 {
    estimate(&Compact::new(p))
}

fn binom(n: u64, k: u64) -> u64 {
    (0..k).fold(1u64, |acc, i| acc * (n - i) / (i + 1))
}

/// Number of (subset, base) table entries, in closed form: a base hosting options of m
/// objects appears in every subset except the 2^(n-m) that avoid all of them.
fn state_entries(c: &Compact) -> u64 {
    let n = c.n as u64;
    let mut count = vec![0u64; c.k];
    for opts in &c.options {
        for &(b, _, _) in opts {
            count[b] += 1;
        }
    }
    count.iter().map(|&m| (1u64 << n) - (1u64 << (n - m))).sum()
}

fn estimate(c: &Compact) -> u64 {
    let n = c.n as u64;
    if c.n > MAX_OBJECTS {
        return u64::MAX;
    }
    let subsets = 1u64 << n;
    let entries = state_entries(c);
    let max_layer = binom(n, n / 2);
    let words = c.k.div_ceil(64) as u64;
    subsets * (4 + 4 + 8) + entries * 8 + max_layer * (c.k as u64 * 8 + 1 + 16) + n * words * 8
}

struct Layout {
    words: usize,
    /// Subsets ordered by popcount, then value.
    masks: Vec<u32>,
    layer_start: Vec<usize>,
    rank_in_layer: Vec<u32>,
    /// Table offset of each subset, in `masks` order (one extra at the end).
    offsets: Vec<usize>,
    /// Per object, the bitset of compact bases it has options at (`n * words`).
    obj_bits: Vec<u64>,
}

impl Layout {
    fn new(c: &Compact) -> Layout {
        let n = c.n;
        let words = c.k.div_ceil(64).max(1);
        let mut obj_bits = vec![0u64; n * words];
        for (o, opts) in c.options.iter().enumerate() {
            for &(b, _, _) in opts {
                obj_bits[o * words + b / 64] |= 1 << (b % 64);
            }
        }
        let total = 1usize << n;
        let mut layer_start = vec![0usize; n + 2];
        for m in 0..total {
            layer_start[(m as u32).count_ones() as usize + 1] += 1;
        }
        for l in 1..=n + 1 {
            layer_start[l] += layer_start[l - 1];
        }
        let mut fill = layer_start.clone();
        let mut masks = vec![0u32; total];
        let mut rank_in_layer = vec![0u32; total];
        for (m, rank) in rank_in_layer.iter_mut().enumerate() {
            let l = (m as u32).count_ones() as usize;
            masks[fill[l]] = m as u32;
            *rank = (fill[l] - layer_start[l]) as u32;
            fill[l] += 1;
        }
        let mut lay = Layout {
            words,
            masks,
            layer_start,
            rank_in_layer,
            offsets: Vec::new(),
            obj_bits,
        };
        let sizes: Vec<usize> = lay
            .masks
            .par_iter()
            .with_min_len(1024)
            .map_init(
                || vec![0u64; words],
                |u, &m| {
                    lay.union(m, u);
                    u.iter().map(|w| w.count_ones() as usize).sum()
                },
            )
            .collect();
        let mut offsets = Vec::with_capacity(total + 1);
        let mut acc = 0usize;
        offsets.push(0);
        for s in sizes {
            acc += s;
            offsets.push(acc);
        }
        lay.offsets = offsets;
        lay
    }

    fn union(&self, mask: u32, out: &mut [u64]) {
        out.fill(0);
        let mut m = mask;
        while m != 0 {
            let o = m.trailing_zeros() as usize;
            m &= m - 1;
            let bits = &self.obj_bits[o * self.words..(o + 1) * self.words];
            for (x, y) in out.iter_mut().zip(bits) {
                *x |= y;
            }
        }
    }

    fn index(&self, mask: u32) -> usize {
        self.layer_start[mask.count_ones() as usize] + self.rank_in_layer[mask as usize] as usize
    }

    fn range(&self, mask: u32) -> std::ops::Range<usize> {
        let i = self.index(mask);
        self.offsets[i]..self.offsets[i + 1]
    }
}

/// Visit the set bits of a bitset in ascending order with their rank.
#[inline]
fn for_bits(u: &[u64], mut f: impl FnMut(usize, usize)) {
    let mut pos = 0;
    for (w, &word) in u.iter().enumerate() {
        let mut x = word;
        while x != 0 {
            f(pos, w * 64 + x.trailing_zeros() as usize);
            pos += 1;
            x &= x - 1;
        }
    }
}

// How many of the cheapest sources the dominance pass relaxes first.
const HEAD: usize = 8;

fn cmp_src(x: &(f64, usize), y: &(f64, usize)) -> std::cmp::Ordering {
    x.0.total_cmp(&y.0).then(x.1.cmp(&y.1))
}

#[derive(Clone, Copy)]
struct Tally {
    expanded: u64,
    pruned: u64,
    dominated: u64,
    lb_min: f64,
}

impl Default for Tally {
    fn default() -> Self {
        Tally {
            expanded: 0,
            pruned: 0,
            dominated: 0,
            lb_min: INF,
        }
    }
}

impl Tally {
    fn merge(a: Tally, b: Tally) -> Tally {
        Tally {
            expanded: a.expanded + b.expanded,
            pruned: a.pruned + b.pruned,
            dominated: a.dominated + b.dominated,
            lb_min: a.lb_min.min(b.lb_min),
        }
    }
}

/// The largest violation of the triangle inequality, `max_ij nav[i][j] - min_m (nav[i][m]
/// + nav[m][j])` (0 for a metric; about 1 for rounded Euclidean TSPLIB distances).
pub fn triangle_slack(nav: &[f64], k: usize) -> f64 {
    let mut via = vec![INF; k];
    let mut slack = 0.0f64;
    for i in 0..k {
        via.fill(INF);
        for m in 0..k {
            relax(&mut via, &nav[m * k..(m + 1) * k], nav[i * k + m]);
        }
        for (v, d) in via.iter().zip(&nav[i * k..(i + 1) * k]) {
            slack = slack.max(d - v);
        }
    }
    slack
}

/// `row[j] = min(row[j], v + nav[j])`: the min-plus kernel, where the DP spends its time.
#[inline(always)]
fn relax_portable(row: &mut [f64], nav: &[f64], v: f64) {
    for (r, &w) in row.iter_mut().zip(nav) {
        let x = v + w;
        // A select rather than f64::min, which the compiler turns into packed minimums.
        *r = if x < *r { x } else { *r };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn relax_avx2(row: &mut [f64], nav: &[f64], v: f64) {
    relax_portable(row, nav, v);
}

#[inline]
fn relax(row: &mut [f64], nav: &[f64], v: f64) {
    #[cfg(target_arch = "x86_64")]
    {
        // Wheels target baseline x86-64; use 4-wide AVX2 when the CPU has it.
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { relax_avx2(row, nav, v) };
            return;
        }
    }
    relax_portable(row, nav, v);
}

/// Solve exactly (unless the time limit strikes); see the module documentation.
pub fn solve(p: &Problem, opt: &DpOptions) -> Result<Solution, SolveError> {
    let t0 = Instant::now();
    let deadline = opt.time_limit.map(|d| t0 + d);
    let c = Compact::new(p);
    if c.n > MAX_OBJECTS {
        return Err(SolveError::TooLarge(format!(
            "the exact DP handles at most {MAX_OBJECTS} objects, this problem has {}; use \
             method 'heuristic' or 'local'",
            c.n
        )));
    }
    let bytes = estimate(&c);
    if bytes > opt.memory_budget {
        return Err(SolveError::MemoryBudget {
            needed: bytes,
            budget: opt.memory_budget,
            objects: c.n,
            bases: c.k,
        });
    }
    let bounds = Bounds::new(&c);
    let use_sub = opt.subset_bound;
    let sub = use_sub.then(|| SubsetBound::new(&c));
    let root_lb = bounds.root();
    let inc = local::improve(&c, &heuristic::baseline_compact(&c), opt.local_rounds);
    let inc_cost = c.cost_of(&inc);
    let ub = inc_cost.min(opt.cutoff.unwrap_or(INF));
    let mut stats = Stats {
        subsets: 1 << c.n,
        memory_bytes: bytes,
        incumbent_cost: inc_cost,
        root_lower_bound: root_lb.min(inc_cost),
        subset_bound: use_sub,
        ..Stats::default()
    };
    // `lb` is a proven bound compared against `inc_cost` (the value the search used);
    // the reported cost is re-evaluated on the original problem.
    let incumbent = |stats: Stats, lb: f64| {
        let sequence = to_actions(&c, &inc);
        let cost = p.evaluate(&sequence).expect("incumbent is a plan");
        let optimal = lb >= inc_cost;
        Solution {
            sequence,
            cost,
            optimal,
            lower_bound: if optimal { cost } else { lb.min(cost) },
            stats,
        }
    };
    if c.n == 0 {
        return Ok(incumbent(stats, 0.0));
    }

    let lay = Layout::new(&c);
    let n = c.n;
    let k = c.k;
    stats.states = *lay.offsets.last().expect("offsets has 2^n + 1 entries") as u64;
    let mut table = vec![INF; stats.states as usize];
    let max_layer = (0..=n)
        .map(|l| lay.layer_start[l + 1] - lay.layer_start[l])
        .max()
        .unwrap_or(1);
    let mut d = vec![INF; max_layer * k];
    let mut alive = vec![false; max_layer];
    let abort = AtomicBool::new(false);
    let timed_out = || {
        if deadline.is_some_and(|t| Instant::now() > t) {
            abort.store(true, Ordering::Relaxed);
        }
        abort.load(Ordering::Relaxed)
    };
    let mut frontier_lb = root_lb;
    // Dominance: if C[S][b] >= C[S][b2] + nav[b2][b] + slack, where slack bounds the
    // violations of the triangle inequality, then for every target b',
    // C[S][b2] + nav[b2][b'] <= C[S][b] + nav[b][b'], so relaxing b is useless. Computing
    // the slack costs about k^3: worth it only when the relaxations (states * k) dwarf it.
    let slack = if opt.dominance.unwrap_or(stats.states > 8 * (k * k) as u64) {
        triangle_slack(&c.nav, k)
    } else {
        INF
    };
    let dominance = slack.is_finite();
    let (mut last_dominated, mut last_expanded) = (0u64, 0u64);
    stats.triangle_slack = dominance.then_some(slack);

    for layer in 0..n {
        // Relax every subset of this layer.
        let (ls, le) = (lay.layer_start[layer], lay.layer_start[layer + 1]);
        let len = le - ls;
        let tab = &table;
        // Reordering sources only pays when dominance actually bites; decided per layer
        // from the previous one's counts, which are deterministic.
        let reorder = dominance && (layer <= 1 || last_dominated * 20 > last_expanded);
        let tally = d[..len * k]
            .par_chunks_mut(k)
            .zip(alive[..len].par_iter_mut())
            .enumerate()
            .with_min_len(32)
            .map_init(
                || (vec![0u64; lay.words], Vec::<(f64, usize)>::new()),
                |(u, srcs), (i, (row, live))| {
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
                    if s == 0 {
                        t.lb_min = rest;
                        *live = rest < ub;
                        row.copy_from_slice(&c.start);
                        (t.expanded, t.pruned) = (u64::from(*live), u64::from(!*live));
                        return t;
                    }
                    let vals = &tab[lay.offsets[ls + i]..lay.offsets[ls + i + 1]];
                    lay.union(s, u);
                    row.fill(INF);
                    srcs.clear();
                    for_bits(u, |pos, b| {
                        let v = vals[pos];
                        if v == INF {
                            return;
                        }
                        t.lb_min = t.lb_min.min(v + rest);
                        if v + rest >= ub {
                            t.pruned += 1;
                        } else {
                            srcs.push((v, b));
                        }
                    });
                    if reorder {
                        // Cheapest first, as they dominate most others. Sorting all of
                        // them costs more than it saves: put the few cheapest first.
                        let head = HEAD.min(srcs.len());
                        if srcs.len() > head {
                            srcs.select_nth_unstable_by(head, cmp_src);
                        }
                        srcs[..head].sort_unstable_by(cmp_src);
                    }
                    for &(v, b) in srcs.iter() {
                        if dominance && v >= row[b] + slack {
                            t.dominated += 1;
                            continue;
                        }
                        t.expanded += 1;
                        relax(row, &c.nav[b * k..(b + 1) * k], v);
                    }
                    *live = t.expanded > 0;
                    t
                },
            )
            .reduce(Tally::default, Tally::merge);
        let (expanded, pruned, lb_min) = (tally.expanded, tally.pruned, tally.lb_min);
        stats.dominated += tally.dominated;
        (last_dominated, last_expanded) = (tally.dominated, tally.expanded);
        if abort.load(Ordering::Relaxed) {
            break;
        }
        stats.expanded += expanded;
        stats.pruned += pruned;
        // Every plan passes through one state of this layer: the cheapest state plus its
        // bound (or the incumbent, for plans through pruned states) bounds the optimum.
        frontier_lb = frontier_lb.max(lb_min.min(ub));

        // Extend into the next layer.
        let (ns, ne) = (lay.layer_start[layer + 1], lay.layer_start[layer + 2]);
        let (_, upper) = table.split_at_mut(lay.offsets[ns]);
        let mut rest = &mut upper[..lay.offsets[ne] - lay.offsets[ns]];
        let mut chunks: Vec<&mut [f64]> = Vec::with_capacity(ne - ns);
        for gi in ns..ne {
            let (a, b) = rest.split_at_mut(lay.offsets[gi + 1] - lay.offsets[gi]);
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
                    chunk.fill(INF);
                    let mut m = t;
                    while m != 0 {
                        let obj = m.trailing_zeros() as usize;
                        m &= m - 1;
                        let r = lay.rank_in_layer[(t ^ (1 << obj)) as usize] as usize;
                        if !al[r] {
                            continue;
                        }
                        let row = &dd[r * k..(r + 1) * k];
                        for &(b, g, _) in &c.options[obj] {
                            let pos = cum[b / 64]
                                + (u[b / 64] & ((1u64 << (b % 64)) - 1)).count_ones() as usize;
                            let v = row[b] + g;
                            if v < chunk[pos] {
                                chunk[pos] = v;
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
        return Ok(incumbent(stats, frontier_lb));
    }

    // Close with the end pose; lowest base wins ties.
    let full = ((1u64 << n) - 1) as u32;
    let mut u = vec![0u64; lay.words];
    lay.union(full, &mut u);
    let vals = &table[lay.range(full)];
    let (mut best, mut best_b, mut best_stored) = (INF, usize::MAX, INF);
    for_bits(&u, |pos, b| {
        let v = vals[pos] + c.end(b);
        if v < best {
            (best, best_b, best_stored) = (v, b, vals[pos]);
        }
    });
    if best >= inc_cost || best_b == usize::MAX {
        // Nothing beats the incumbent; it is optimal unless a cutoff below it was given,
        // in which case we only know that no plan is cheaper than the cutoff.
        return Ok(incumbent(stats, best.min(ub)));
    }
    let seq = reconstruct(&c, &lay, &table, full, best_b, best_stored);
    let sequence = to_actions(&c, &seq);
    let cost = p.evaluate(&sequence).expect("DP sequence is a plan");
    // Every plan cheaper than `ub` survives pruning, so the optimum is at least
    // min(best, ub); with a cutoff below the optimum the plan found may lie above it.
    let optimal = best < ub;
    Ok(Solution {
        sequence,
        cost,
        optimal,
        lower_bound: if optimal { cost } else { ub },
        stats,
    })
}

// Walk back from (full set, base b) by finding, at each step, a predecessor whose stored
// value reproduces the current one with the forward pass's exact arithmetic.
fn reconstruct(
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
            let Some(o) = c.options[obj].iter().position(|x| x.0 == b) else {
                continue;
            };
            let g = c.options[obj][o].1;
            let s = t ^ (1 << obj);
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
        unreachable!("every stored DP value has a predecessor");
    }
    seq.reverse();
    seq
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::testutil::random_problem;
    use crate::solver::{brute, heuristic, local};

    #[test]
    fn matches_brute_force_on_random_small_instances() {
        for seed in 0..1500u64 {
            let p = random_problem(seed, 1 + (seed % 6) as usize, 1 + (seed % 7) as usize);
            let exact = brute::solve(&p, 1e8).unwrap();
            let dp = solve(&p, &DpOptions::default()).unwrap();
            assert!(dp.optimal, "seed {seed}");
            let tol = 1e-9 * exact.cost.max(1.0);
            assert!(
                (dp.cost - exact.cost).abs() <= tol,
                "seed {seed}: dp {} brute {}",
                dp.cost,
                exact.cost
            );
            assert_eq!(p.evaluate(&dp.sequence).unwrap(), dp.cost, "seed {seed}");
            assert!(dp.cost <= heuristic::solve(&p).cost + tol, "seed {seed}");
            assert!(dp.cost <= local::solve(&p).cost + tol, "seed {seed}");
            assert!(
                heuristic::solve(&p).lower_bound <= exact.cost + tol,
                "seed {seed}"
            );
        }
    }

    #[test]
    fn subset_bound_keeps_the_optimum() {
        for seed in 0..1500u64 {
            let p = random_problem(seed, 1 + (seed % 6) as usize, 1 + (seed % 7) as usize);
            let exact = brute::solve(&p, 1e8).unwrap();
            let opt = DpOptions {
                subset_bound: true,
                ..DpOptions::default()
            };
            let dp = solve(&p, &opt).unwrap();
            assert!(dp.optimal && dp.stats.subset_bound);
            assert!(
                (dp.cost - exact.cost).abs() <= 1e-9 * exact.cost.max(1.0),
                "seed {seed}"
            );
        }
    }

    #[test]
    fn dominance_on_metric_instances_matches_brute_force() {
        let mut used = 0;
        for seed in 0..800u64 {
            let p = metric_closure(random_problem(
                seed,
                1 + (seed % 6) as usize,
                1 + (seed % 7) as usize,
            ));
            let exact = brute::solve(&p, 1e8).unwrap();
            let opt = DpOptions {
                dominance: Some(true),
                ..DpOptions::default()
            };
            let dp = solve(&p, &opt).unwrap();
            assert!(
                dp.stats.triangle_slack.unwrap() < 1e-12,
                "seed {seed}: closure is metric"
            );
            used += dp.stats.dominated;
            assert!(
                (dp.cost - exact.cost).abs() <= 1e-9 * exact.cost.max(1.0),
                "seed {seed}"
            );
        }
        assert!(used > 0, "dominance never triggered");
        // Dominance with the slack of a non-metric matrix stays exact.
        for seed in 0..400u64 {
            let p = random_problem(seed, 1 + (seed % 6) as usize, 1 + (seed % 7) as usize);
            let exact = brute::solve(&p, 1e8).unwrap();
            let opt = DpOptions {
                dominance: Some(true),
                ..DpOptions::default()
            };
            let dp = solve(&p, &opt).unwrap();
            assert!(
                (dp.cost - exact.cost).abs() <= 1e-9 * exact.cost.max(1.0),
                "seed {seed}"
            );
        }
        // 0 -> 1 -> 2 costs 2 but 0 -> 2 costs 5: slack 3.
        let nav = [0.0, 1.0, 5.0, 1.0, 0.0, 1.0, 5.0, 1.0, 0.0];
        assert_eq!(triangle_slack(&nav, 3), 3.0);
    }

    fn metric_closure(mut p: Problem) -> Problem {
        crate::navigation::min_plus_closure(&mut p.nav, p.num_bases);
        p
    }

    #[test]
    fn larger_instances_agree_with_local_search_bound_and_are_deterministic() {
        for seed in 0..20u64 {
            let p = random_problem(1000 + seed, 9, 12);
            let a = solve(&p, &DpOptions::default()).unwrap();
            let b = solve(&p, &DpOptions::default()).unwrap();
            assert_eq!(a, b);
            assert!(a.cost <= local::solve(&p).cost);
            // With the weaker greedy incumbent (no local search) the answer must be the same.
            let no_prune = solve(
                &p,
                &DpOptions {
                    local_rounds: 0,
                    ..DpOptions::default()
                },
            )
            .unwrap();
            assert!((no_prune.cost - a.cost).abs() < 1e-9);
        }
    }

    #[test]
    fn cutoff_below_optimum_proves_a_bound_only() {
        let p = random_problem(7, 5, 6);
        let opt = solve(&p, &DpOptions::default()).unwrap();
        let s = solve(
            &p,
            &DpOptions {
                cutoff: Some(opt.cost - 1.0),
                ..DpOptions::default()
            },
        )
        .unwrap();
        assert!(!s.optimal || s.cost <= opt.cost - 1.0);
        assert!(s.lower_bound <= opt.cost);
        let s = solve(
            &p,
            &DpOptions {
                cutoff: Some(opt.cost + 1.0),
                ..DpOptions::default()
            },
        )
        .unwrap();
        assert!(s.optimal && (s.cost - opt.cost).abs() < 1e-9);
    }

    #[test]
    fn time_limit_returns_incumbent_with_valid_bound() {
        let p = random_problem(11, 12, 40);
        let exact = solve(&p, &DpOptions::default()).unwrap();
        let s = solve(
            &p,
            &DpOptions {
                time_limit: Some(Duration::ZERO),
                ..DpOptions::default()
            },
        )
        .unwrap();
        assert!(s.stats.timed_out);
        assert!(s.lower_bound <= exact.cost + 1e-9);
        assert!(s.cost >= exact.cost - 1e-9);
        assert_eq!(s.optimal, s.lower_bound >= s.cost);
    }

    #[test]
    fn memory_budget_refuses_with_a_suggestion() {
        let p = random_problem(3, 12, 30);
        let need = memory_estimate(&p);
        let e = solve(
            &p,
            &DpOptions {
                memory_budget: need - 1,
                ..DpOptions::default()
            },
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("memory budget") && msg.contains("heuristic"),
            "{msg}"
        );
        assert!(solve(
            &p,
            &DpOptions {
                memory_budget: need,
                ..DpOptions::default()
            }
        )
        .is_ok());
    }

    #[test]
    fn memory_estimate_counts_states_exactly() {
        let p = random_problem(5, 8, 20);
        let c = Compact::new(&p);
        let lay = Layout::new(&c);
        let states = *lay.offsets.last().unwrap() as u64;
        // The closed-form count the estimate uses against the layout's enumeration.
        assert_eq!(state_entries(&c), states);
        let s = solve(&p, &DpOptions::default()).unwrap();
        assert_eq!(s.stats.states, states);
        assert!(memory_estimate(&p) >= states * 8);
    }
}
