//! What the motion check takes and returns: the robot's bodies, the obstacles, the legs of a
//! pick and the verdict.

use super::super::arm::{ArmModel, Joints};
use super::super::shapes::{Shape, Vec3};
use crate::kinematics::Affine;

/// Most capsules a robot may have (the fixed-size per-configuration buffers).
pub const MAX_CAPSULES: usize = 16;

/// One capsule: a segment `a`-`b` in link frame `frame` (0 = arm base .. dof = flange) and
/// a radius; `vs_base` says whether it is checked against the mobile base's box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    pub frame: usize,
    pub a: Vec3,
    pub b: Vec3,
    pub radius: f64,
    pub vs_base: bool,
}

/// A carried object: a box with centre pose `t_flange_box` in the flange frame (frame dof).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Payload {
    pub t_flange_box: Affine,
    pub half: Vec3,
}

/// An obstacle: a primitive with its centre pose `t_world` and a margin by which it is grown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    pub t_world: Affine,
    pub shape: Shape,
    pub margin: f64,
}

/// The robot part, fixed for a batch.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The arm: UR DH or a URDF chain; joint vectors hold its `dof` values first.
    pub arm: ArmModel,
    /// Capsules with the gripper open.
    pub open: Vec<Body>,
    /// Capsule index pairs checked for self-collision.
    pub self_pairs: Vec<(usize, usize)>,
    /// Pose of the mobile base's body box (its centre) in the arm base frame.
    pub t_arm_basebox: Affine,
    pub base_half: Vec3,
}

/// The world part: fixed obstacles (a hit excludes the action) and objects (a hit records
/// the object as a blocker).
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    pub fixed: &'a [Obstacle],
    pub objects: &'a [Obstacle],
}

/// Which bodies move along a leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegMode {
    /// Open-gripper capsules.
    Open,
    /// Closed-gripper capsules.
    Closed,
    /// Closed-gripper capsules and the payload.
    Carrying,
}

/// Why an action is excluded (the codes of the Python API).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Excluded {
    Free = 0,
    Fixed = 1,
    Base = 2,
    SelfCollision = 3,
}

/// One straight joint segment with its mode.
#[derive(Clone, Copy, Debug)]
pub struct Leg {
    pub qa: Joints,
    pub qb: Joints,
    pub mode: LegMode,
}

/// One pick: arm base pose, waypoints, closed capsules, grasped object, payload.
#[derive(Clone, Debug)]
pub struct PickInput {
    pub t_world_arm: Affine,
    pub home: Joints,
    pub q_pre: Joints,
    pub q_grasp: Joints,
    pub q_lift: Joints,
    pub q_tray: Joints,
    pub closed: Vec<Body>,
    /// Index of the grasped object (skipped), if any.
    pub skip: Option<usize>,
    pub payload: Option<Payload>,
}

/// The result of one action or segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    pub excluded: Excluded,
    /// Per object, whether it is hit (all false when the action is excluded: the check stops
    /// at the first exclusion, so hits found before it would be incomplete).
    pub hits: Vec<bool>,
    /// Configurations whose geometry was computed.
    pub configs: u64,
}
