//! Which (subset, base) states exist and where they live: subsets ordered by popcount,
//! and per subset only the bases where its last grasp can have happened (the union of its
//! objects' option bases, indexed by rank in a bitset).

use rayon::prelude::*;

use crate::solver::Compact;

pub(super) struct Layout {
    pub(super) words: usize,
    /// Subsets ordered by popcount, then value.
    pub(super) masks: Vec<u32>,
    pub(super) layer_start: Vec<usize>,
    pub(super) rank_in_layer: Vec<u32>,
    /// Table offset of each subset, in `masks` order (one extra at the end).
    pub(super) offsets: Vec<usize>,
    /// Per object, the bitset of compact bases it has options at (`n * words`).
    obj_bits: Vec<u64>,
}

impl Layout {
    pub(super) fn new(c: &Compact) -> Layout {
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

    pub(super) fn union(&self, mask: u32, out: &mut [u64]) {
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

    pub(super) fn index(&self, mask: u32) -> usize {
        self.layer_start[mask.count_ones() as usize] + self.rank_in_layer[mask as usize] as usize
    }

    pub(super) fn range(&self, mask: u32) -> std::ops::Range<usize> {
        let i = self.index(mask);
        self.offsets[i]..self.offsets[i + 1]
    }
}

/// Visit the set bits of a bitset in ascending order with their rank.
#[inline]
pub(super) fn for_bits(u: &[u64], mut f: impl FnMut(usize, usize)) {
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
