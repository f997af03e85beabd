//! The batch drivers of the motion check: whole picks (five legs) and free segments, one
//! action per rayon task.

use rayon::prelude::*;

use super::{
    Body, Ctx, Excluded, Leg, LegMode, Payload, PickInput, Robot, Scene, Scratch, Verdict,
};
use crate::kinematics::Affine;

/// Checks one pick: home -> pre -> grasp (open), grasp -> lift (closed), lift -> tray
/// (closed, carrying), tray -> home (open). With `full`, an exclusion does not stop the
/// check: it is reported with every object hit along the whole pick.
pub fn check_pick(
    robot: &Robot,
    scene: &Scene<'_>,
    pick: &PickInput,
    resolution: f64,
    full: bool,
    s: &mut Scratch,
) -> Verdict {
    let mut ctx = Ctx::new(robot, scene, &pick.t_world_arm, pick.skip, resolution);
    ctx.full = full;
    let mut hits = vec![false; scene.objects.len()];
    let mut configs = 0u64;
    let w = [
        pick.home,
        pick.q_pre,
        pick.q_grasp,
        pick.q_lift,
        pick.q_tray,
        pick.home,
    ];
    let modes = [
        LegMode::Open,
        LegMode::Open,
        LegMode::Closed,
        LegMode::Carrying,
        LegMode::Open,
    ];
    for (k, &mode) in modes.iter().enumerate() {
        let leg = Leg {
            qa: w[k],
            qb: w[k + 1],
            mode,
        };
        let bodies = if mode == LegMode::Open {
            &robot.open[..]
        } else {
            &pick.closed[..]
        };
        let r = ctx.leg(
            &leg,
            bodies,
            pick.payload.as_ref(),
            &mut hits,
            &mut configs,
            s,
        );
        if let Err(code) = r {
            hits.iter_mut().for_each(|h| *h = false);
            return Verdict {
                excluded: code,
                hits,
                configs,
            };
        }
    }
    Verdict {
        excluded: ctx.excluded.get().unwrap_or(Excluded::Free),
        hits,
        configs,
    }
}

/// Checks every pick in parallel (rayon); results in input order.
pub fn check_picks(
    robot: &Robot,
    scene: &Scene<'_>,
    picks: &[PickInput],
    resolution: f64,
    full: bool,
) -> Vec<Verdict> {
    picks
        .par_iter()
        .map_init(Scratch::default, |s, p| {
            check_pick(robot, scene, p, resolution, full, s)
        })
        .collect()
}

/// Checks one free segment at arm base pose `t_world_arm` (no object skipped); `full` as in
/// [`check_pick`].
#[allow(clippy::too_many_arguments)]
pub fn check_segment(
    robot: &Robot,
    scene: &Scene<'_>,
    t_world_arm: &Affine,
    leg: &Leg,
    closed: &[Body],
    payload: Option<&Payload>,
    resolution: f64,
    full: bool,
    s: &mut Scratch,
) -> Verdict {
    let mut ctx = Ctx::new(robot, scene, t_world_arm, None, resolution);
    ctx.full = full;
    let mut hits = vec![false; scene.objects.len()];
    let mut configs = 0u64;
    let bodies = if leg.mode == LegMode::Open {
        &robot.open[..]
    } else {
        closed
    };
    match ctx.leg(leg, bodies, payload, &mut hits, &mut configs, s) {
        Ok(()) => Verdict {
            excluded: ctx.excluded.get().unwrap_or(Excluded::Free),
            hits,
            configs,
        },
        Err(code) => Verdict {
            excluded: code,
            hits: vec![false; scene.objects.len()],
            configs,
        },
    }
}

/// Checks free segments in parallel (rayon); results in input order.
#[allow(clippy::too_many_arguments)]
pub fn check_segments(
    robot: &Robot,
    scene: &Scene<'_>,
    t_world_arm: &Affine,
    legs: &[Leg],
    closed: &[Body],
    payload: Option<&Payload>,
    resolution: f64,
    full: bool,
) -> Vec<Verdict> {
    legs.par_iter()
        .map_init(Scratch::default, |s, leg| {
            check_segment(
                robot,
                scene,
                t_world_arm,
                leg,
                closed,
                payload,
                resolution,
                full,
                s,
            )
        })
        .collect()
}
