//! Deterministic seeds: a Halton table of configurations, the tip pose of each, and a grid
//! over the tip positions so that a target's nearest entries are found without a scan.
//!
//! Tables are built once per chain and size and kept (a few of them) for later batches.

use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use super::{Chain, MAX_DOF};
use crate::kinematics::Affine;

/// Radical inverse of `i` in base `b` (the Halton sequence).
pub(super) fn radical_inverse(mut i: usize, b: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

pub(super) const PRIMES: [usize; MAX_DOF] = [2, 3, 5, 7, 11, 13, 17];

/// Squared length that weighs rotation-matrix differences against position ones.
const ROT_WEIGHT: f64 = 0.2;

/// Table entries per occupied grid cell, about (the cell edge follows from it).
const PER_CELL: f64 = 2.0;

/// Most cells along one axis of the grid.
const MAX_CELLS: usize = 96;

/// Deterministic seeds: a Halton set and the tip pose of each, sorted by grid cell.
pub struct SeedSet {
    pub(super) q: Vec<[f64; MAX_DOF]>,
    pub(super) pose: Vec<Affine>,
    /// `halton[k]`: where the k-th Halton configuration is in `q`.
    pub(super) halton: Vec<u32>,
    grid: Grid,
}

/// A regular grid over the tip positions; the entries of cell `c` are `start[c]..start[c+1]`.
struct Grid {
    lo: [f64; 3],
    inv_h: f64,
    dims: [i64; 3],
    start: Vec<u32>,
}

impl Grid {
    fn cell(&self, p: &Affine) -> [i64; 3] {
        std::array::from_fn(|i| ((p[i][3] - self.lo[i]) * self.inv_h).floor() as i64)
    }

    fn index(&self, c: [i64; 3]) -> usize {
        ((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]) as usize
    }
}

impl SeedSet {
    /// A table from configurations (Halton order) and their tip poses.
    pub(super) fn new(q: Vec<[f64; MAX_DOF]>, pose: Vec<Affine>) -> SeedSet {
        let n = q.len();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &pose {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i][3]);
                hi[i] = hi[i].max(p[i][3]);
            }
        }
        // Cells of PER_CELL entries if the tips filled half the bounding box.
        let ext: [f64; 3] = std::array::from_fn(|i| (hi[i] - lo[i]).max(1e-9));
        let h = (0.5 * ext[0] * ext[1] * ext[2] * PER_CELL / n as f64)
            .cbrt()
            .max(ext.iter().fold(0.0f64, |a, &e| a.max(e)) / MAX_CELLS as f64);
        let dims: [i64; 3] = std::array::from_fn(|i| ((ext[i] / h).floor() as i64 + 1).max(1));
        let mut grid = Grid {
            lo,
            inv_h: 1.0 / h,
            dims,
            start: Vec::new(),
        };
        let cells = (dims[0] * dims[1] * dims[2]) as usize;
        let cell_of: Vec<usize> = pose
            .iter()
            .map(|p| {
                let c = grid.cell(p);
                grid.index(std::array::from_fn(|i| c[i].clamp(0, dims[i] - 1)))
            })
            .collect();
        // Counting sort by cell, stable (Halton order within a cell).
        let mut start = vec![0u32; cells + 1];
        for &c in &cell_of {
            start[c + 1] += 1;
        }
        for c in 0..cells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut halton = vec![0u32; n];
        let mut sq = vec![[0.0; MAX_DOF]; n];
        let mut sp = vec![[[0.0; 4]; 3]; n];
        for k in 0..n {
            let at = fill[cell_of[k]] as usize;
            fill[cell_of[k]] += 1;
            halton[k] = at as u32;
            sq[at] = q[k];
            sp[at] = pose[k];
        }
        grid.start = start;
        SeedSet {
            q: sq,
            pose: sp,
            halton,
            grid,
        }
    }

    /// Pose distance of entry `k` to `target`: squared position plus weighted rotation.
    #[inline]
    pub(super) fn distance(&self, k: usize, target: &Affine) -> f64 {
        let p = &self.pose[k];
        let mut dp = 0.0;
        let mut dr = 0.0;
        for i in 0..3 {
            let d = p[i][3] - target[i][3];
            dp += d * d;
            for j in 0..3 {
                let d = p[i][j] - target[i][j];
                dr += d * d;
            }
        }
        dp + ROT_WEIGHT * dr
    }

    /// The entries of the cells at Chebyshev distance `r` from cell `c`, into `out`.
    fn shell(&self, c: [i64; 3], r: i64, target: &Affine, out: &mut Vec<(f64, u32)>) {
        let g = &self.grid;
        let mut range = |x0: i64, x1: i64, y: i64, z: i64| {
            let (x0, x1) = (x0.max(0), x1.min(g.dims[0] - 1));
            if x0 > x1 || y < 0 || y >= g.dims[1] || z < 0 || z >= g.dims[2] {
                return;
            }
            let a = g.start[g.index([x0, y, z])] as usize;
            let b = g.start[g.index([x1, y, z]) + 1] as usize;
            for k in a..b {
                out.push((self.distance(k, target), k as u32));
            }
        };
        for z in c[2] - r..=c[2] + r {
            for y in c[1] - r..=c[1] + r {
                if (z - c[2]).abs() == r || (y - c[1]).abs() == r {
                    range(c[0] - r, c[0] + r, y, z);
                } else {
                    range(c[0] - r, c[0] - r, y, z);
                    range(c[0] + r, c[0] + r, y, z);
                }
            }
        }
    }

    /// Candidates for the `n` entries nearest `target`: the cells around its tip position,
    /// ring by ring until there are at least `n` entries (or the grid is exhausted).
    pub(super) fn near(&self, target: &Affine, n: usize, out: &mut Nearest) {
        out.cand.clear();
        out.order.clear();
        let n = n.min(self.q.len());
        let c = self.grid.cell(target);
        let d = &self.grid.dims;
        // Rings beyond this one hold no cell of the grid.
        let last = (0..3)
            .map(|i| (c[i]).max(d[i] - 1 - c[i]))
            .max()
            .unwrap_or(0);
        // The target's cell and its neighbours at least, then more rings until n.
        let mut r = 0;
        loop {
            self.shell(c, r, target, &mut out.cand);
            r += 1;
            if r > last || (r > 1 && out.cand.len() >= n) {
                break;
            }
        }
    }
}

/// A target's candidate seeds, handed out nearest first on demand.
#[derive(Default)]
pub struct Nearest {
    cand: Vec<(f64, u32)>,
    /// The entries handed out so far, in order.
    pub(super) order: Vec<u32>,
}

impl Nearest {
    /// The `i`-th nearest candidate (selecting more as needed), or None when exhausted.
    pub(super) fn get(&mut self, i: usize) -> Option<usize> {
        while self.order.len() <= i {
            let best = self
                .cand
                .iter()
                .enumerate()
                .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0).then(a.1 .1.cmp(&b.1 .1)))?
                .0;
            let (_, k) = self.cand.swap_remove(best);
            self.order.push(k);
        }
        Some(self.order[i] as usize)
    }
}

/// Cached tables, most recent last: (key, table).
type Cache = Vec<(Vec<u64>, Arc<SeedSet>)>;
static CACHE: Mutex<Cache> = Mutex::new(Vec::new());
const CACHE_LEN: usize = 4;

impl Chain {
    /// Bit patterns of everything the seed table depends on.
    fn table_key(&self, n: usize) -> Vec<u64> {
        let mut key = vec![n as u64, self.dof as u64];
        for i in 0..self.dof {
            key.extend(self.fixed[i].iter().flatten().map(|x| x.to_bits()));
            key.push(self.kind[i] as u64);
            key.push(self.lower[i].to_bits());
            key.push(self.upper[i].to_bits());
        }
        key.extend(self.tip.iter().flatten().map(|x| x.to_bits()));
        key
    }

    /// `n` deterministic seeds (a Halton set in the seed box) and their tip poses.
    pub fn seeds(&self, n: usize) -> SeedSet {
        let q: Vec<[f64; MAX_DOF]> = (0..n.max(1))
            .into_par_iter()
            .map(|k| {
                let mut s = [0.0; MAX_DOF];
                for (i, si) in s.iter_mut().enumerate().take(self.dof) {
                    let (lo, hi) = self.seed_range(i);
                    // Skip index 0 (all zeros, the corner of the box).
                    *si = lo + radical_inverse(k + 1, PRIMES[i]) * (hi - lo);
                }
                s
            })
            .collect();
        let pose = q.par_iter().map(|s| self.fk(&s[..self.dof])).collect();
        SeedSet::new(q, pose)
    }

    /// The table of `n` seeds of this chain, built on first use and then kept.
    pub fn seed_table(&self, n: usize) -> Arc<SeedSet> {
        let key = self.table_key(n);
        {
            let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(at) = cache.iter().position(|(k, _)| *k == key) {
                let hit = cache.remove(at);
                let table = hit.1.clone();
                cache.push(hit);
                return table;
            }
        }
        let table = Arc::new(self.seeds(n));
        let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        if cache.len() >= CACHE_LEN {
            cache.remove(0);
        }
        cache.push((key, table.clone()));
        table
    }
}
