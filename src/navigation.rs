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

/// Per-pose tables: travel to and from every visible node, and to every edge state.
struct EndTables {
    yaw: f64,
    /// Per node: heading from the pose to the node (yaw when they coincide).
    h_out: Vec<f64>,
    /// Per node: heading from the node to the pose (yaw when they coincide).
    h_in: Vec<f64>,
    /// Per node: rotate from the pose's yaw to `h`, then drive to the node (inf if hidden).
    depart: Vec<f64>,
    /// Per node: drive from the node to the pose, then rotate to its yaw (inf if hidden).
    arrive: Vec<f64>,
    /// Per edge state: least time from the pose to arriving at the head of that edge.
    to_state: Vec<f64>,
    /// Per edge state: from arriving at the edge's head, turn to the pose and reach it.
    from_state: Vec<f64>,
}

fn end_tables(world: &World, g: &Graph, p: P2, yaw: f64, lim: &Limits) -> EndTables {
    let v = g.nodes.len();
    let s = g.edges.len();
    let mut h_out = vec![0.0; v];
    let mut h_in = vec![0.0; v];
    let mut depart = vec![f64::INFINITY; v];
    let mut arrive = vec![f64::INFINITY; v];
    for (u, n) in g.nodes.iter().enumerate() {
        if !world.segment_free(p, *n) {
            continue;
        }
        let (dx, dy) = (n[0] - p[0], n[1] - p[1]);
        let d = dx.hypot(dy);
        (h_out[u], h_in[u]) = if d < 1e-9 {
            (yaw, yaw)
        } else {
            let h = dy.atan2(dx);
            (h, h + PI)
        };
        let drive = lim.drive(d);
        depart[u] = lim.turn(yaw, h_out[u]) + drive;
        arrive[u] = drive + lim.turn(h_in[u], yaw);
    }
    // First edge from a visible node i: turn from the heading h_out[i] onto it, drive it.
    let mut first = vec![f64::INFINITY; s];
    for (e, &(i, j)) in g.edges.iter().enumerate() {
        if depart[i].is_finite() {
            let len = (g.nodes[j][0] - g.nodes[i][0]).hypot(g.nodes[j][1] - g.nodes[i][1]);
            first[e] = depart[i] + lim.turn(h_out[i], g.heading[e]) + lim.drive(len);
        }
    }
    let mut to_state = vec![f64::INFINITY; s];
    for (a, &fa) in first.iter().enumerate() {
        if !fa.is_finite() {
            continue;
        }
        for (slot, &rest) in to_state.iter_mut().zip(&g.best[a * s..(a + 1) * s]) {
            let c = fa + rest;
            if c < *slot {
                *slot = c;
            }
        }
    }
    // Last: arrived at node j = head of edge e with heading g.heading[e]; turn to face the
    // pose (heading h_in[j]), drive and rotate.
    let mut from_state = vec![f64::INFINITY; s];
    for (e, &(_, j)) in g.edges.iter().enumerate() {
        if arrive[j].is_finite() {
            from_state[e] = lim.turn(g.heading[e], h_in[j]) + arrive[j];
        }
    }
    EndTables {
        yaw,
        h_out,
        h_in,
        depart,
        arrive,
        to_state,
        from_state,
    }
}

/// Poses sharing one point (and not sitting on a graph node) share the geometry of every
/// leg to them: visibility, heading and drive time. Returns the groups' member lists.
fn group_by_point(pts: &[P2], nodes: &[P2]) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by(|&a, &b| {
        (pts[a][0], pts[a][1])
            .partial_cmp(&(pts[b][0], pts[b][1]))
            .expect("finite points")
    });
    let on_node = |p: P2| {
        nodes
            .iter()
            .any(|n| (n[0] - p[0]).hypot(n[1] - p[1]) < 1e-9)
    };
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &k in &order {
        let shared = match groups.last() {
            Some(g) => pts[g[0]] == pts[k] && !on_node(pts[k]),
            None => false,
        };
        if shared {
            groups.last_mut().expect("non-empty").push(k);
        } else {
            groups.push(vec![k]);
        }
    }
    groups
}

/// Column data in group order, flat so that the inner loop streams through memory.
struct Columns {
    /// Pose index of each column position.
    perm: Vec<usize>,
    /// Group boundaries: positions `bounds[g]..bounds[g + 1]`.
    bounds: Vec<usize>,
    yaw: Vec<f64>,
    /// (K, V) `arrive` and (K, S) `from_state` tables, in column order.
    arrive: Vec<f64>,
    from_state: Vec<f64>,
}

/// Rows of the matrix for a group of poses sharing one point: travel times (with docking)
/// from each member to every pose. The geometry of each leg is computed once per pair of
/// point groups, the yaw-dependent parts once per pose pair.
fn fill_group(
    world: &World,
    lim: &Limits,
    members: &mut [(usize, &mut [f64])],
    tables: &[EndTables],
    cols: &Columns,
    pts: &[P2],
    dock: &[f64],
) {
    let i0 = members[0].0;
    let p = pts[i0];
    let a0 = &tables[i0];
    let v = a0.depart.len();
    let s = a0.to_state.len();
    let mut turn = vec![f64::INFINITY; v];
    let mut via = vec![f64::INFINITY; v];
    let mut tail = Vec::new();
    for gw in cols.bounds.windows(2) {
        let (lo, hi) = (gw[0], gw[1]);
        let first = cols.perm[lo];
        let q = pts[first];
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let d = dx.hypot(dy);
        if d < 1e-9 {
            for (i, row) in members.iter_mut() {
                let yi = tables[*i].yaw;
                for c in lo..hi {
                    row[cols.perm[c]] = lim.turn(yi, cols.yaw[c]);
                }
            }
            continue;
        }
        // Shared by both groups: the straight leg and the turn at each single corner.
        let visible = world.segment_free(p, q);
        let h = if visible { dy.atan2(dx) } else { 0.0 };
        let drive = lim.drive(d);
        let b0 = &tables[first];
        for (u, t) in turn.iter_mut().enumerate() {
            *t = if a0.depart[u].is_finite() && b0.arrive[u].is_finite() {
                lim.turn(a0.h_out[u], b0.h_in[u])
            } else {
                f64::INFINITY
            };
        }
        // The turn onto each column's yaw after the straight leg: the same for every member.
        tail.clear();
        tail.extend((lo..hi).map(|c| {
            if visible {
                lim.turn(h, cols.yaw[c])
            } else {
                f64::INFINITY
            }
        }));
        for (i, row) in members.iter_mut() {
            let a = &tables[*i];
            let head = if visible {
                lim.turn(a.yaw, h) + drive
            } else {
                f64::INFINITY
            };
            for ((x, t), dep) in via.iter_mut().zip(&turn).zip(&a.depart) {
                *x = dep + t;
            }
            for (c, end) in (lo..hi).zip(&tail) {
                let mut best = head + end;
                // Times are finite or +inf, never NaN: a plain comparison is the minimum
                // (cheaper than f64::min, which must handle NaN).
                for (x, y) in via.iter().zip(&cols.arrive[c * v..(c + 1) * v]) {
                    let t = x + y;
                    if t < best {
                        best = t;
                    }
                }
                for (x, y) in a.to_state.iter().zip(&cols.from_state[c * s..(c + 1) * s]) {
                    let t = x + y;
                    if t < best {
                        best = t;
                    }
                }
                row[cols.perm[c]] = best;
            }
        }
    }
    for (i, row) in members.iter_mut() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = if *i == j {
                0.0
            } else {
                *x + dock[*i] + dock[j]
            };
        }
    }
}

/// Rows of the travel-time matrix between poses.
///
/// `pts`/`yaw` are the poses the base drives between (docking points, outside every piece);
/// `dock[k]` is added once when leaving pose k and once when arriving at it (the straight
/// drive between a base pose and its docking point). Entry `(r, j)` is the time from pose
/// `rows[r]` to pose `j`; zero on the diagonal; infinite when no path exists.
pub fn nav_rows(
    world: &World,
    nodes: Vec<P2>,
    lim: &Limits,
    pts: &[P2],
    yaw: &[f64],
    dock: &[f64],
    rows: &[usize],
) -> Vec<f64> {
    let k = pts.len();
    if k == 0 || rows.is_empty() {
        return Vec::new();
    }
    let groups = group_by_point(pts, &nodes);
    let row_pts: Vec<P2> = rows.iter().map(|&i| pts[i]).collect();
    let row_groups = group_by_point(&row_pts, &nodes);
    let g = Graph::new(world, nodes, lim);
    let tables: Vec<EndTables> = (0..k)
        .into_par_iter()
        .map(|i| end_tables(world, &g, pts[i], yaw[i], lim))
        .collect();
    let perm: Vec<usize> = groups.iter().flatten().copied().collect();
    let mut bounds = vec![0usize];
    for grp in &groups {
        bounds.push(bounds.last().copied().unwrap_or(0) + grp.len());
    }
    let cols = Columns {
        yaw: perm.iter().map(|&j| yaw[j]).collect(),
        arrive: perm
            .iter()
            .flat_map(|&j| tables[j].arrive.iter().copied())
            .collect(),
        from_state: perm
            .iter()
            .flat_map(|&j| tables[j].from_state.iter().copied())
            .collect(),
        perm,
        bounds,
    };
    let mut out = vec![0.0f64; rows.len() * k];
    let mut slots: Vec<Option<&mut [f64]>> = out.chunks_mut(k).map(Some).collect();
    let work: Vec<Vec<(usize, &mut [f64])>> = row_groups
        .iter()
        .map(|grp| {
            grp.iter()
                .map(|&r| (rows[r], slots[r].take().expect("each row once")))
                .collect()
        })
        .collect();
    work.into_par_iter().for_each(|mut members| {
        fill_group(world, lim, &mut members, &tables, &cols, pts, dock);
    });
    out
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
