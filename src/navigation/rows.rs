//! The travel-time matrix of a differential-drive base ([`nav_rows`]): per pose, its
//! tables to and from the visibility graph's nodes and edge states ([`EndTables`]); then, per
//! group of poses at one point, the rows against every column group (straight leg, one
//! corner, or the graph's closed states), in parallel over the row groups.

use super::{Graph, Limits, World, P2};
use rayon::prelude::*;
use std::f64::consts::PI;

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
pub(crate) fn group_by_point(pts: &[P2], nodes: &[P2]) -> Vec<Vec<usize>> {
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
    /// Per column (in column order) its `arrive` (V) then its `from_state` (S) table:
    /// the through-graph half of every leg into it, against a row pose's `via` terms.
    ends: Vec<f64>,
    /// Per column group: its point, and its `h_in` table (V), flat so that the per-group
    /// set-up streams too (reaching them through each group's [`EndTables`] missed the cache).
    group_pt: Vec<P2>,
    group_h_in: Vec<f64>,
}

/// `min(init, min_u x[u] + y[u])`, four lanes at a time. Times are finite or +inf, never
/// NaN, so a plain comparison is the minimum (cheaper than f64::min, which must handle
/// NaN) and the order of the terms does not change the result.
#[inline(always)]
fn least_sum(x: &[f64], y: &[f64], init: f64) -> f64 {
    let mut acc = [f64::INFINITY; 4];
    let (xs, ys) = (x.chunks_exact(4), y.chunks_exact(4));
    let mut best = init;
    for (a, b) in xs.remainder().iter().zip(ys.remainder()) {
        let t = a + b;
        best = if t < best { t } else { best };
    }
    for (a, b) in xs.zip(ys) {
        for l in 0..4 {
            let t = a[l] + b[l];
            acc[l] = if t < acc[l] { t } else { acc[l] };
        }
    }
    for t in acc {
        best = if t < best { t } else { best };
    }
    best
}

/// What every row group reads: the world, the limits, the per-pose tables and columns.
struct Shared<'a> {
    world: &'a World,
    lim: &'a Limits,
    tables: &'a [EndTables],
    cols: &'a Columns,
    pts: &'a [P2],
    dock: &'a [f64],
}

/// Rows of the matrix for a group of poses sharing one point: travel times (with docking)
/// from each member to every pose. The geometry of each leg is computed once per pair of
/// point groups, the yaw-dependent parts once per pose pair.
fn fill_group(sh: &Shared, members: &mut [(usize, &mut [f64])]) {
    #[cfg(target_arch = "x86_64")]
    {
        // Wheels target baseline x86-64; the inner minima use 4-wide AVX2 when the CPU
        // has it.
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { fill_group_avx2(sh, members) };
            return;
        }
    }
    fill_group_portable(sh, members);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fill_group_avx2(sh: &Shared, members: &mut [(usize, &mut [f64])]) {
    fill_group_portable(sh, members);
}

#[inline(always)]
fn fill_group_portable(sh: &Shared, members: &mut [(usize, &mut [f64])]) {
    let Shared {
        world,
        lim,
        tables,
        cols,
        pts,
        dock,
    } = *sh;
    let i0 = members[0].0;
    let p = pts[i0];
    let a0 = &tables[i0];
    let v = a0.depart.len();
    let s = a0.to_state.len();
    let mut turn = vec![f64::INFINITY; v];
    let mut via = vec![f64::INFINITY; v + s];
    let mut tail = Vec::new();
    for (gi, gw) in cols.bounds.windows(2).enumerate() {
        let (lo, hi) = (gw[0], gw[1]);
        let q = cols.group_pt[gi];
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
        // The first column's arrive table and the group's h_in (shared by its members).
        let b0_arrive = &cols.ends[lo * (v + s)..lo * (v + s) + v];
        let b0_h_in = &cols.group_h_in[gi * v..(gi + 1) * v];
        for (u, t) in turn.iter_mut().enumerate() {
            *t = if a0.depart[u].is_finite() && b0_arrive[u].is_finite() {
                lim.turn(a0.h_out[u], b0_h_in[u])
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
            let (a, row) = (&tables[*i], &mut **row);
            let head = if visible {
                lim.turn(a.yaw, h) + drive
            } else {
                f64::INFINITY
            };
            // The through-graph halves from this row pose: by one corner (the turn there
            // is the group pair's), then by the graph's edge states.
            for ((x, t), dep) in via[..v].iter_mut().zip(&turn).zip(&a.depart) {
                *x = dep + t;
            }
            via[v..].copy_from_slice(&a.to_state);
            for (c, end) in (lo..hi).zip(&tail) {
                let ends = &cols.ends[c * (v + s)..(c + 1) * (v + s)];
                row[cols.perm[c]] = least_sum(&via, ends, head + end);
            }
        }
    }
    for (i, row) in members.iter_mut() {
        let di = dock[*i];
        for (x, dj) in row.iter_mut().zip(dock) {
            *x = *x + di + dj;
        }
        row[*i] = 0.0;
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
        ends: perm
            .iter()
            .flat_map(|&j| {
                tables[j]
                    .arrive
                    .iter()
                    .chain(&tables[j].from_state)
                    .copied()
            })
            .collect(),
        group_pt: groups.iter().map(|grp| pts[grp[0]]).collect(),
        group_h_in: groups
            .iter()
            .flat_map(|grp| tables[grp[0]].h_in.iter().copied())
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
    let shared = Shared {
        world,
        lim,
        tables: &tables,
        cols: &cols,
        pts,
        dock,
    };
    work.into_par_iter().for_each(|mut members| {
        fill_group(&shared, &mut members);
    });
    out
}
