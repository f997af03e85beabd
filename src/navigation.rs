//! Travel times of a differential-drive base between planar poses, around convex obstacles.
//!
//! The base's centre moves along polylines in the free plane: the obstacles are convex
//! polygons already grown by the footprint's circumscribed radius, so wherever the centre
//! may go the base can also turn on the spot. A leg from pose `(p, yaw)` to `(p', yaw')`
//! rotates to the first segment's heading, drives each segment with a trapezoidal speed
//! profile (stopping at its end), turns on the spot at each vertex, and rotates to `yaw'`.
//! Vertices are the obstacles' corners (a visibility graph); the time is minimised over every
//! such polyline exactly: a Floyd-Warshall pass over directed graph edges (the state must
//! include the arrival heading because turning costs time), then a min over the states at
//! each end.
//!
//! Everything here is pure Rust; `python.rs` wraps [`nav_rows`]. A holonomic base's times
//! are in [`holonomic`].

pub mod holonomic;
mod rows;

pub(crate) use rows::group_by_point;
pub use rows::nav_rows;

use rayon::prelude::*;
use std::f64::consts::PI;

pub type P2 = [f64; 2];

/// Speed and acceleration limits, translational (m/s, m/s^2) and rotational (rad/s, rad/s^2).
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub v: f64,
    pub a: f64,
    pub w: f64,
    pub alpha: f64,
}

impl Limits {
    /// Time to turn on the spot from yaw `from` to yaw `to`, s.
    #[inline]
    pub fn turn(&self, from: f64, to: f64) -> f64 {
        trapezoid(angle_diff(from, to), self.w, self.alpha)
    }

    /// Time to drive a straight distance `d` from rest to rest, s.
    #[inline]
    pub fn drive(&self, d: f64) -> f64 {
        trapezoid(d, self.v, self.a)
    }
}

/// Minimum rest-to-rest time over distance `d` with speed `v` and acceleration `a` limits.
#[inline]
pub fn trapezoid(d: f64, v: f64, a: f64) -> f64 {
    let d = d.abs();
    if d * a >= v * v {
        d / v + v / a
    } else {
        2.0 * (d / a).sqrt()
    }
}

/// Smallest absolute difference of two angles, in [0, pi].
#[inline]
pub fn angle_diff(a: f64, b: f64) -> f64 {
    // Inputs are headings, yaws or heading + pi, so |b - a| is a few turns at most; a loop
    // is much cheaper than `rem_euclid` in the O(K^2) kernel.
    let mut d = (b - a).abs();
    while d > 2.0 * PI {
        d -= 2.0 * PI;
    }
    if d > PI {
        2.0 * PI - d
    } else {
        d
    }
}

/// A convex obstacle piece: counter-clockwise vertices, outward edge normals and offsets
/// (`n . x <= c` inside), and its bounding box.
pub struct Piece {
    pub verts: Vec<P2>,
    normals: Vec<P2>,
    offsets: Vec<f64>,
    lo: P2,
    hi: P2,
}

impl Piece {
    pub fn new(verts: Vec<P2>) -> Piece {
        let n = verts.len();
        let mut normals = Vec::with_capacity(n);
        let mut offsets = Vec::with_capacity(n);
        for k in 0..n {
            let a = verts[k];
            let b = verts[(k + 1) % n];
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let el = ex.hypot(ey);
            if el < 1e-15 {
                continue;
            }
            let nrm = [ey / el, -ex / el];
            normals.push(nrm);
            offsets.push(nrm[0] * a[0] + nrm[1] * a[1]);
        }
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for v in &verts {
            for d in 0..2 {
                lo[d] = lo[d].min(v[d]);
                hi[d] = hi[d].max(v[d]);
            }
        }
        Piece {
            verts,
            normals,
            offsets,
            lo,
            hi,
        }
    }

    /// Whether segment `p`-`q` enters the piece's interior (deeper than `eps`).
    #[inline]
    fn blocks(&self, p: P2, q: P2, eps: f64) -> bool {
        if p[0].max(q[0]) <= self.lo[0] + eps
            || p[0].min(q[0]) >= self.hi[0] - eps
            || p[1].max(q[1]) <= self.lo[1] + eps
            || p[1].min(q[1]) >= self.hi[1] - eps
        {
            return false;
        }
        for (nrm, &c) in self.normals.iter().zip(&self.offsets) {
            let sp = nrm[0] * p[0] + nrm[1] * p[1];
            let sq = nrm[0] * q[0] + nrm[1] * q[1];
            if sp.min(sq) >= c - eps {
                return false; // separated by this edge's line
            }
        }
        let d = [q[0] - p[0], q[1] - p[1]];
        let len = d[0].hypot(d[1]);
        if len > 1e-15 {
            // The segment's own line separates it when every vertex lies on one side.
            let (nx, ny) = (-d[1], d[0]);
            let s0 = nx * p[0] + ny * p[1];
            let tol = eps * len;
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in &self.verts {
                let s = nx * v[0] + ny * v[1] - s0;
                lo = lo.min(s);
                hi = hi.max(s);
            }
            if lo >= -tol || hi <= tol {
                return false;
            }
        }
        true
    }
}

/// The free plane: convex obstacle pieces and wall segments.
pub struct World {
    pub pieces: Vec<Piece>,
    pub walls: Vec<[P2; 2]>,
    /// Touching tolerance, m: a segment grazing a piece's boundary is free.
    pub eps: f64,
}

#[inline]
fn cross(o: P2, a: P2, b: P2) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

impl World {
    /// Whether segment `p`-`q` avoids every piece's interior and crosses no wall.
    pub fn segment_free(&self, p: P2, q: P2) -> bool {
        if self.pieces.iter().any(|pc| pc.blocks(p, q, self.eps)) {
            return false;
        }
        for w in &self.walls {
            let d1 = cross(w[0], w[1], p);
            let d2 = cross(w[0], w[1], q);
            let d3 = cross(p, q, w[0]);
            let d4 = cross(p, q, w[1]);
            if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
                return false;
            }
        }
        true
    }
}

/// The visibility graph of the obstacle corners, with minimal times between directed edges.
pub struct Graph {
    pub nodes: Vec<P2>,
    /// Directed edges (from, to) between mutually visible nodes.
    pub edges: Vec<(usize, usize)>,
    heading: Vec<f64>,
    /// `best[s * S + t]`: least time from "arrived at the head of edge s" to "arrived at the
    /// head of edge t" (turns and drives in between), infinite when impossible.
    best: Vec<f64>,
}

impl Graph {
    pub fn new(world: &World, nodes: Vec<P2>, lim: &Limits) -> Graph {
        let mut edges = Vec::new();
        for i in 0..nodes.len() {
            for j in 0..nodes.len() {
                if i != j && world.segment_free(nodes[i], nodes[j]) {
                    edges.push((i, j));
                }
            }
        }
        let s = edges.len();
        let heading: Vec<f64> = edges
            .iter()
            .map(|&(i, j)| (nodes[j][1] - nodes[i][1]).atan2(nodes[j][0] - nodes[i][0]))
            .collect();
        let mut best = vec![f64::INFINITY; s * s];
        for a in 0..s {
            best[a * s + a] = 0.0;
            for b in 0..s {
                if edges[a].1 == edges[b].0 && edges[b].1 != edges[a].0 {
                    let (i, j) = edges[b];
                    let len = (nodes[j][0] - nodes[i][0]).hypot(nodes[j][1] - nodes[i][1]);
                    let turn = lim.turn(heading[a], heading[b]);
                    best[a * s + b] = turn + lim.drive(len);
                }
            }
        }
        min_plus_closure(&mut best, s);
        Graph {
            nodes,
            edges,
            heading,
            best,
        }
    }
}

/// Min-plus (Floyd-Warshall) closure of a K x K matrix in place: afterwards
/// `m[i][j] <= m[i][k] + m[k][j]` for all i, j, k. Entries only decrease; each becomes the
/// least time of a chain of legs (stopping over at other poses).
pub fn min_plus_closure(m: &mut [f64], k: usize) {
    assert_eq!(m.len(), k * k, "matrix must be K x K");
    let mut row_k = vec![0.0f64; k];
    for mid in 0..k {
        row_k.copy_from_slice(&m[mid * k..(mid + 1) * k]);
        m.par_chunks_mut(k).for_each(|row| {
            let via = row[mid];
            if via.is_finite() {
                for (x, &y) in row.iter_mut().zip(row_k.iter()) {
                    let c = via + y;
                    if c < *x {
                        *x = c;
                    }
                }
            }
        });
    }
}

#[cfg(test)]
mod tests;
