//! Collision checks of whole straight joint-space motions of the capsule arm against the
//! table, the mobile base, itself and the objects on the table.
//!
//! # Model
//!
//! The robot is an arm ([`arm::ArmModel`]: the UR DH chain of
//! [`crate::reachability::dh_frames`], or a URDF serial chain of 6 or 7 joints with the link
//! frames of [`arm`]) carrying capsules (a segment in one link frame plus a radius) and, while
//! an object is carried, a *payload*: an oriented box fixed in the flange frame (frame `D`,
//! the last: 6 for the UR arm). Obstacles are oriented boxes and
//! cylinders posed by their centre frames ([`shapes::Shape`]). Each primitive test
//! ([`shapes`]) is conservative: it never reports clear shapes that overlap.
//!
//! # Motion check: bisection with a displacement bound
//!
//! A leg is a straight joint segment `qa -> qb`. In both models joint `k` (0-based) drives
//! frame `k + 1`: when only joint `k < f` moves by `dq`, a point `p` attached to frame `f`
//! moves along a circle about the joint's axis (a revolute joint), by at most `|dq| rho_k`
//! with `rho_k` any bound of its distance to the axis, or along the joint's axis by exactly
//! `|dq|` (a prismatic joint, `rho_k = 1`); joints `k >= f` do not move it. Then
//!
//! ```text
//! D = sum_k |qb_k - qa_k| rho_k                            (integrating |dp/ds| along the line)
//! ```
//!
//! bounds the displacement of the point between any two configurations of the segment.
//!
//! *UR DH arm.* Joint `k` turns about the z axis of DH frame `k`, which passes through that
//! frame's origin. The distance from the axis is at most the distance from that origin, which
//! is at most the chain length to frame `f`'s origin plus `|p|` in frame `f`:
//!
//! ```text
//! rho_k = sum_{m = k..f-1} (|a_m| + |d_m|) + |p|_f        (the plain bound; a, d 0-based)
//! ```
//!
//! The code uses three tightenings of `rho_k`, each still a bound of the distance from the
//! axis: link `m`'s offsets `d_m` (along the previous z) and `a_m` (along its x) are
//! orthogonal, so a link adds `hypot(a_m, d_m)`; link `k`'s own `d_k` runs along the axis of
//! joint `k` and adds nothing (`|a_k|` only); and for the joint driving frame `f`
//! (`k = f - 1`) the axis is a fixed line in frame `f`, so `rho_k` is the exact largest
//! distance of the body's points from it (zero for capsules on the flange axis under the last
//! joint).
//!
//! *URDF chain* (frames in [`arm`]). Revolute joint `k`'s axis passes through the origin of
//! its child frame `k + 1` with the joint at zero (a rotation about an axis through a point
//! fixes it; the following motion of the chain is rigid), so with `t_m` the translation of
//! `origins[m]`:
//!
//! ```text
//! rho_k = sum_{m = k+1..f-1} (|t_m| + [m prismatic] max(|qa_m|, |qb_m|))
//!         + [f = D] |t(tip)| + |p|_f                       (the plain bound)
//! ```
//!
//! (a prismatic joint between adds its extension, which is largest at a corner of the box
//! spanned by the leg, and so bounded on every piece of its bisection). For the joint driving
//! frame `f` the exact distance from the axis (through the origin of frame `f` along
//! `axes[f-1]`, mapped by `tip` for `f = D`) is used when smaller.
//!
//! For a self-collision pair only the joints between the two capsules' frames move one
//! capsule relative to the other (the distance is frame-invariant, so the pair is checked as
//! if the nearer capsule were fixed): the pair's bound sums over those joints only, for the
//! distal capsule.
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

pub mod arm;
pub mod shapes;
pub mod sweep;

pub use arm::{joints, ArmModel, Joints, LinkChain, MAX_JOINTS};
pub use shapes::Shape;
pub use sweep::{
    check_pick, check_picks, check_segment, check_segments, Body, Excluded, Leg, LegMode, Obstacle,
    Payload, PickInput, Robot, Scene, Scratch, Verdict, MAX_CAPSULES,
};
