//! The motion check (bisection with a displacement bound, see the module comment of
//! [`crate::collision`]) of one leg; the batch drivers over picks and free segments are in
//! `drive.rs`.

use super::arm::{ArmModel, Joints, MAX_JOINTS};
use super::shapes::{
    apply, box_box, capsule_box, capsule_capsule, capsule_cylinder, dot, invert, sub,
};
use super::shapes::{Shape, Vec3};
use crate::kinematics::{mul, Affine};
use crate::reachability::dh_frames;

mod bound;
mod drive;
mod model;

use bound::{arm_rho, norm3};
pub use drive::*;
pub use model::*;

/// An obstacle placed in the arm base frame.
#[derive(Clone, Copy, Debug)]
struct Placed {
    t_arm: Affine,
    t_inv: Affine,
    shape: Shape,
    margin: f64,
    /// Radius of a ball about the centre that holds the shape (its bounding box's corner).
    bound: f64,
}

impl Placed {
    fn new(t_arm: Affine, shape: Shape, margin: f64) -> Placed {
        Placed {
            t_arm,
            t_inv: invert(&t_arm),
            shape,
            margin,
            bound: norm3(shape.bounding_half()),
        }
    }
}

/// Targets of a pair: fixed obstacles, then the base, then objects, then capsules (self).
#[derive(Clone, Copy, Debug)]
struct Pair {
    body: u16,
    target: u16,
}

/// The geometry of one configuration: capsule segments and the payload pose, arm frame.
#[derive(Clone, Copy)]
struct Geo {
    seg: [[Vec3; 2]; MAX_CAPSULES],
    payload: Affine,
}

/// Per-thread buffers, reused between legs.
#[derive(Default)]
pub struct Scratch {
    pairs: Vec<Pair>,
    geos: Vec<Geo>,
    /// Bisection stacks of the UR arm (6 joints) and of chains (up to 7).
    stack6: Vec<Node<6>>,
    stack7: Vec<Node<MAX_JOINTS>>,
}

/// The bisection stack of legs with `N` joint slots.
trait Stack<const N: usize> {
    fn stack(&mut self) -> &mut Vec<Node<N>>;
}

impl Stack<6> for Scratch {
    fn stack(&mut self) -> &mut Vec<Node<6>> {
        &mut self.stack6
    }
}

impl Stack<MAX_JOINTS> for Scratch {
    fn stack(&mut self) -> &mut Vec<Node<MAX_JOINTS>> {
        &mut self.stack7
    }
}

#[derive(Clone, Copy)]
struct Node<const N: usize> {
    qa: [f64; N],
    qb: [f64; N],
    ga: u32,
    gb: u32,
    start: u32,
    len: u32,
}

/// One action's (or one segment batch's) view of the world in the arm base frame.
pub(super) struct Ctx<'a> {
    arm: &'a ArmModel,
    dof: usize,
    fixed: Vec<Placed>,
    base: Placed,
    objects: Vec<Placed>,
    skip: Option<usize>,
    self_pairs: &'a [(usize, usize)],
    resolution: f64,
    /// Record an exclusion and go on collecting object hits instead of stopping (to count
    /// the contacts of a motion that also hits the table, the base or itself).
    full: bool,
    excluded: std::cell::Cell<Option<Excluded>>,
}

impl<'a> Ctx<'a> {
    pub(super) fn new(
        robot: &'a Robot,
        scene: &Scene<'_>,
        t_world_arm: &Affine,
        skip: Option<usize>,
        resolution: f64,
    ) -> Ctx<'a> {
        let t_arm_world = invert(t_world_arm);
        let place = |o: &Obstacle| Placed::new(mul(&t_arm_world, &o.t_world), o.shape, o.margin);
        Ctx {
            arm: &robot.arm,
            dof: robot.arm.dof(),
            fixed: scene.fixed.iter().map(place).collect(),
            base: Placed::new(
                robot.t_arm_basebox,
                Shape::Box {
                    half: robot.base_half,
                },
                0.0,
            ),
            objects: scene.objects.iter().map(place).collect(),
            skip,
            self_pairs: &robot.self_pairs,
            resolution,
            full: false,
            excluded: std::cell::Cell::new(None),
        }
    }

    fn geo(&self, q: &[f64], bodies: &[Body], payload: Option<&Payload>) -> Geo {
        // The UR arm's 7 DH frames are used in place (no copy into the 8 of a chain).
        match self.arm {
            ArmModel::Ur(dh) => {
                let q6 = [q[0], q[1], q[2], q[3], q[4], q[5]];
                Self::geo_of(&dh_frames(&q6, dh), bodies, payload)
            }
            ArmModel::Chain(c) => Self::geo_of(&c.frames(q)[..=c.dof()], bodies, payload),
        }
    }

    /// The geometry for link frames `f` (`0 ..= dof`: the last one is the flange).
    #[inline(always)]
    fn geo_of(f: &[Affine], bodies: &[Body], payload: Option<&Payload>) -> Geo {
        let mut g = Geo {
            seg: [[[0.0; 3]; 2]; MAX_CAPSULES],
            payload: [[0.0; 4]; 3],
        };
        for (s, b) in g.seg.iter_mut().zip(bodies) {
            *s = [apply(&f[b.frame], b.a), apply(&f[b.frame], b.b)];
        }
        if let Some(p) = payload {
            g.payload = mul(&f[f.len() - 1], &p.t_flange_box);
        }
        g
    }

    fn target_count(&self) -> usize {
        self.fixed.len() + 1 + self.objects.len()
    }

    /// Whether the pair overlaps at `g` with the body (for a self pair: the two capsules
    /// together) grown by `e`.
    #[inline]
    fn pair_hits(
        &self,
        p: Pair,
        g: &Geo,
        e: f64,
        bodies: &[Body],
        payload: Option<&Payload>,
    ) -> bool {
        let (b, t) = (p.body as usize, p.target as usize);
        let nt = self.target_count();
        if t >= nt {
            let c = t - nt;
            return capsule_capsule(g.seg[b], bodies[b].radius, g.seg[c], bodies[c].radius, e);
        }
        let o = self.obstacle(t);
        if b < bodies.len() {
            let [pa, pb] = g.seg[b];
            let r = bodies[b].radius + o.margin + e;
            // Broad phase: the ball about the segment's midpoint through its ends, grown by
            // r, against the obstacle's bounding ball (both contain their shapes).
            let m = [
                0.5 * (pa[0] + pb[0]) - o.t_arm[0][3],
                0.5 * (pa[1] + pb[1]) - o.t_arm[1][3],
                0.5 * (pa[2] + pb[2]) - o.t_arm[2][3],
            ];
            let reach = 0.5 * norm3(sub(pb, pa)) + r + o.bound;
            if dot(m, m) > reach * reach {
                return false;
            }
            let (pa, pb) = (apply(&o.t_inv, pa), apply(&o.t_inv, pb));
            match o.shape {
                Shape::Box { half } => capsule_box(pa, pb, r, half),
                Shape::Cylinder {
                    radius,
                    half_height,
                } => capsule_cylinder(pa, pb, r, radius, half_height),
            }
        } else {
            // The payload against the obstacle's bounding box grown by margin + inflation.
            let pl = payload.expect("payload pair without a payload");
            let grow = o.margin + e;
            let h = o.shape.bounding_half();
            box_box(
                &g.payload,
                pl.half,
                &o.t_arm,
                [h[0] + grow, h[1] + grow, h[2] + grow],
            )
        }
    }

    fn obstacle(&self, t: usize) -> &Placed {
        let nf = self.fixed.len();
        if t < nf {
            &self.fixed[t]
        } else if t == nf {
            &self.base
        } else {
            &self.objects[t - nf - 1]
        }
    }

    /// The object index of target `t`, if it is an object.
    #[inline]
    fn object_of(&self, t: usize) -> Option<usize> {
        let nf = self.fixed.len();
        (t > nf && t < self.target_count()).then(|| t - nf - 1)
    }

    fn exclusion(&self, t: usize) -> Excluded {
        let nf = self.fixed.len();
        if t < nf {
            Excluded::Fixed
        } else if t == nf {
            Excluded::Base
        } else {
            Excluded::SelfCollision
        }
    }

    /// Checks one leg; object hits go to `hits`, an exclusion is returned as `Err`.
    pub(super) fn leg(
        &self,
        leg: &Leg,
        bodies: &[Body],
        payload: Option<&Payload>,
        hits: &mut [bool],
        configs: &mut u64,
        s: &mut Scratch,
    ) -> Result<(), Excluded> {
        // The UR arm bisects six joints, as it always did; chains all seven slots (past the
        // dof both the joint steps and the bounds are zero).
        match self.arm {
            ArmModel::Ur(_) => self.leg_n::<6>(leg, bodies, payload, hits, configs, s),
            ArmModel::Chain(_) => self.leg_n::<MAX_JOINTS>(leg, bodies, payload, hits, configs, s),
        }
    }

    fn leg_n<const N: usize>(
        &self,
        leg: &Leg,
        bodies: &[Body],
        payload: Option<&Payload>,
        hits: &mut [bool],
        configs: &mut u64,
        s: &mut Scratch,
    ) -> Result<(), Excluded>
    where
        Scratch: Stack<N>,
    {
        let payload = if leg.mode == LegMode::Carrying {
            payload
        } else {
            None
        };
        let nc = bodies.len();
        // rho per body: capsules, then the payload.
        let (arm, dof) = (self.arm, self.dof);
        let first = |r: Joints| -> [f64; N] { std::array::from_fn(|i| r[i]) };
        let mut rhos = [[0.0f64; N]; MAX_CAPSULES + 1];
        for (r, b) in rhos.iter_mut().zip(bodies) {
            *r = first(arm_rho(arm, b.frame, &[b.a, b.b], &leg.qa, &leg.qb));
        }
        if let Some(p) = payload {
            let corners: [Vec3; 8] = std::array::from_fn(|k| {
                let c: Vec3 = std::array::from_fn(|j| {
                    if k >> j & 1 == 1 {
                        p.half[j]
                    } else {
                        -p.half[j]
                    }
                });
                apply(&p.t_flange_box, c)
            });
            rhos[nc] = first(arm_rho(arm, dof, &corners, &leg.qa, &leg.qb));
        }
        let nb = nc + usize::from(payload.is_some());

        s.pairs.clear();
        s.geos.clear();
        Stack::<N>::stack(s).clear();
        let nf = self.fixed.len();
        let nt = self.target_count();
        for (c, b) in bodies.iter().enumerate() {
            for t in 0..nt {
                if t == nf && !b.vs_base {
                    continue;
                }
                if let Some(j) = self.object_of(t) {
                    if hits[j] || self.skip == Some(j) {
                        continue;
                    }
                }
                s.pairs.push(Pair {
                    body: c as u16,
                    target: t as u16,
                });
            }
        }
        if payload.is_some() {
            for t in 0..nt {
                if let Some(j) = self.object_of(t) {
                    if hits[j] || self.skip == Some(j) {
                        continue;
                    }
                }
                s.pairs.push(Pair {
                    body: nc as u16,
                    target: t as u16,
                });
            }
        }
        for &(i, j) in self.self_pairs {
            s.pairs.push(Pair {
                body: i as u16,
                target: (nt + j) as u16,
            });
        }
        if s.pairs.is_empty() {
            return Ok(());
        }
        s.geos.push(self.geo(&leg.qa, bodies, payload));
        s.geos.push(self.geo(&leg.qb, bodies, payload));
        *configs += 2;
        let len = s.pairs.len() as u32;
        Stack::<N>::stack(s).push(Node {
            qa: first(leg.qa),
            qb: first(leg.qb),
            ga: 0,
            gb: 1,
            start: 0,
            len,
        });
        while let Some(n) = Stack::<N>::stack(s).pop() {
            let dq: [f64; N] = std::array::from_fn(|i| (n.qb[i] - n.qa[i]).abs());
            let mut disp = [0.0f64; MAX_CAPSULES + 1];
            for k in 0..nb {
                disp[k] = (0..N).map(|i| dq[i] * rhos[k][i]).sum();
            }
            // Self pairs: only the joints between the two capsules' frames move one relative
            // to the other, so the pair's bound is the distal capsule's sum over those joints.
            let rel = |p: Pair| -> f64 {
                let (i, j) = (p.body as usize, p.target as usize - nt);
                let (near, far) = if bodies[i].frame <= bodies[j].frame {
                    (i, j)
                } else {
                    (j, i)
                };
                (bodies[near].frame..N).map(|k| dq[k] * rhos[far][k]).sum()
            };
            let qm: [f64; N] = std::array::from_fn(|i| 0.5 * (n.qa[i] + n.qb[i]));
            let gm = self.geo(&qm, bodies, payload);
            *configs += 1;
            let kept_start = s.pairs.len();
            for idx in n.start..n.start + n.len {
                let p = s.pairs[idx as usize];
                let t = p.target as usize;
                let obj = self.object_of(t);
                if obj.is_some_and(|j| hits[j]) {
                    continue;
                }
                let d = if t >= nt {
                    rel(p)
                } else {
                    disp[p.body as usize]
                };
                if !self.pair_hits(p, &gm, 0.5 * d, bodies, payload) {
                    continue;
                }
                if d <= self.resolution {
                    let (ga, gb) = (&s.geos[n.ga as usize], &s.geos[n.gb as usize]);
                    if self.pair_hits(p, ga, 0.0, bodies, payload)
                        || self.pair_hits(p, gb, 0.0, bodies, payload)
                    {
                        match obj {
                            Some(j) => hits[j] = true,
                            None if self.full => {
                                if self.excluded.get().is_none() {
                                    self.excluded.set(Some(self.exclusion(t)));
                                }
                            }
                            None => return Err(self.exclusion(t)),
                        }
                    }
                    continue;
                }
                s.pairs.push(p);
            }
            let kept = (s.pairs.len() - kept_start) as u32;
            if kept > 0 {
                let gi = s.geos.len() as u32;
                s.geos.push(gm);
                let start = kept_start as u32;
                Stack::<N>::stack(s).push(Node {
                    qa: qm,
                    qb: n.qb,
                    ga: gi,
                    gb: n.gb,
                    start,
                    len: kept,
                });
                Stack::<N>::stack(s).push(Node {
                    qa: n.qa,
                    qb: qm,
                    ga: n.ga,
                    gb: gi,
                    start,
                    len: kept,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod chain_tests;
#[cfg(test)]
mod tests;
