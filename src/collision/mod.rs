//! Collision checks of whole straight joint-space motions of the capsule arm against the
//! table, the mobile base, itself and the objects on the table.
//!
//! # Model
//!
//! The robot is the UR DH chain ([`crate::reachability::dh_frames`]) carrying capsules (a
//! segment in one DH frame plus a radius) and, while an object is carried, a *payload*: an
//! oriented box fixed in the flange frame (frame 6). Obstacles are oriented boxes and
//! cylinders posed by their centre frames ([`shapes::Shape`]). Each primitive test
//! ([`shapes`]) is conservative: it never reports clear shapes that overlap.
//!
//! # Motion check: bisection with a displacement bound
//!
//! A leg is a straight joint segment `qa -> qb`. Joint `i` (1-based) turns about the z axis
//! of DH frame `i - 1`, which passes through that frame's origin. A point `p` attached to
//! frame `f` moves, when only joint `i <= f` turns by `dq`, along a circle about that axis,
//! by at most `|dq| rho_i` with `rho_i` any bound of its distance to the axis; joints after `f`
//! do not move it. The distance from the axis is at most the distance from frame `i - 1`'s
//! origin, which is at most the chain length to frame `f`'s origin plus `|p|` in frame `f`:
//!
//! ```text
//! rho_i = sum_{m = i..f} (|a_m| + |d_m|) + |p|_f          (the plain bound)
//! D     = sum_i |qb_i - qa_i| rho_i                        (integrating |dp/ds| along the line)
//! ```
//!
//! The code uses three tightenings of `rho_i`, each still a bound of the distance from the
//! axis: link `m`'s offsets `d_m` (along `z_{m-1}`) and `a_m` (along `x_m`) are orthogonal, so
//! a link adds `hypot(a_m, d_m)`; link `i`'s own `d_i` runs along the axis of joint `i` and
//! adds nothing (`|a_i|` only); and for the joint driving frame `f` (`i = f`) the axis is a
//! fixed line in frame `f`, so `rho_f` is the exact largest distance of the body's points from
//! it (zero for capsules on the flange axis under the last joint). For a self-collision pair
//! only the joints between the two capsules' frames move one capsule relative to the other
//! (the distance is frame-invariant, so the pair is checked as if the nearer capsule were
//! fixed): the pair's bound sums over those joints only, for the distal capsule.
//!
//! For a capsule `|p|_f <= max(|a|, |b|)` (every point of the segment; the radius ball moves
//! with its centre), for the payload it is its farthest corner. At the midpoint `qm` every
//! configuration of the segment is within `|dq|/2` per joint, so every point of the body is
//! within `D / 2` of its place at `qm`: the body swept over the segment lies inside the body
//! at `qm` grown by `D / 2`. One inflated check at `qm` therefore proves the whole segment
//! clear for that (body, obstacle) pair. When it fails the segment is bisected and the
//! pair is refined on both halves; pairs that clear are dropped, so far obstacles are cleared
//! at the root and only near ones are refined. Once a pair's `D <= resolution` (no point of
//! that body moves more than `resolution` between the two sample configurations) the pair
//! is decided by the exact (un-inflated) test at the segment's two end points.
//!
//! Worst case of that last step: a pair whose exact test passes at two samples at most
//! `resolution` apart (in body displacement) can dip between them into the tested (grown)
//! shape by at most `resolution / 2`. With obstacle margins `>= resolution / 2` (objects: 1 cm
//! and more; resolution default 1 cm) no point of the robot comes closer to the exact
//! obstacle than `margin - resolution / 2`. An object found hit is not checked again for
//! that action; a hit of a fixed obstacle, the base or a self-collision pair ends the
//! action's check.

pub mod shapes;
pub mod sweep;

pub use shapes::Shape;
pub use sweep::{
    check_pick, check_picks, check_segment, check_segments, Body, Excluded, Leg, LegMode, Obstacle,
    Payload, PickInput, Robot, Scene, Scratch, Verdict, MAX_CAPSULES,
};
