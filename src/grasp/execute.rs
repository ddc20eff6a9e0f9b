//! Executing a grasp plan in MuJoCo through Baxter's actuators only: from home over the
//! pre-grasp, the straight approach, closing, the straight lift, and the hold, judged by
//! [`LiftJudge`].

use super::GraspPlan;
use super::judge::{Failure, LiftJudge};
use crate::robot::{JointTrajectory, home};
use crate::scene::SceneWorld;
use crate::sim::{SimError, Snapshot, World};
use std::time::{Duration, Instant};

/// Fastest joint speed from home to the pre-grasp, rad/s: the velocity limit of Baxter's
/// shoulder and elbow joints (baxter.urdf; the wrists allow 4.0).
pub const TRANSIT_SPEED: f64 = 1.5;
/// Fastest joint speed on the descent to the pre-grasp, rad/s (clear of every object).
pub const DESCENT_SPEED: f64 = 1.0;
/// Fastest joint speed on the straight approach and the lift, rad/s (in contact, slowly).
pub const APPROACH_SPEED: f64 = 0.5;
/// Time the fingers get to close, seconds.
pub const CLOSE_S: f64 = 0.6;
/// The hold the judge watches, seconds (DESIGN.md).
pub const HOLD_S: f64 = 1.0;
/// An episode may simulate at most this long, seconds.
pub const MAX_EPISODE_S: f64 = 20.0;
/// Fingers that close to within this of their stop have nothing between them, metres.
pub const EMPTY_GRIP_M: f64 = 0.002;

/// What happened when a plan was run.
#[derive(Clone, Debug)]
pub struct Execution {
    /// `None` on success.
    pub failure: Option<Failure>,
    /// A few words on what went wrong.
    pub detail: String,
    /// Simulated time, seconds.
    pub simulated_s: f64,
    /// Wall time spent stepping physics.
    pub physics: Duration,
    /// The state at the top of the lift (for pictures), if the lift was reached.
    pub top_of_lift: Option<Snapshot>,
    /// How high the target got, metres.
    pub target_rise: f64,
}

/// Runs `plan` on object `target` of `sw` (which must be at the episode's start state).
pub fn execute(sw: &mut SceneWorld, target: usize, plan: &GraspPlan) -> Execution {
    let started = Instant::now();
    let t0 = sw.world.time();
    let rest_z: Vec<f64> = (0..sw.bodies.len())
        .map(|i| sw.object_pose(i).translation.vector.z)
        .collect();
    let mut judge = LiftJudge::new(rest_z, target);
    let mut top = None;
    let outcome = run_phases(sw, target, plan, &mut judge, &mut top);
    let (failure, detail) = match outcome {
        Ok(None) => (judge.verdict(), String::new()),
        Ok(Some((failure, detail))) => (Some(failure), detail),
        Err(e) => (Some(Failure::UnstableSimulation), e.to_string()),
    };
    Execution {
        failure,
        detail,
        simulated_s: sw.world.time() - t0,
        physics: started.elapsed(),
        top_of_lift: top,
        target_rise: judge.highest_target_rise(),
    }
}

type Early = Option<(Failure, String)>;

fn run_phases(
    sw: &mut SceneWorld,
    target: usize,
    plan: &GraspPlan,
    judge: &mut LiftJudge,
    top: &mut Option<Snapshot>,
) -> Result<Early, SimError> {
    let arm = plan.arm;
    let transit = JointTrajectory::new(
        std::iter::once(home(arm))
            .chain(plan.transit.iter().copied())
            .collect(),
        TRANSIT_SPEED,
        0.5,
    );
    let descent = JointTrajectory::new(plan.descent.clone(), DESCENT_SPEED, 0.3);
    let approach = JointTrajectory::new(plan.approach.clone(), APPROACH_SPEED, 0.3);
    let lift = JointTrajectory::new(plan.lift.clone(), APPROACH_SPEED, 0.3);
    let total = transit.duration()
        + descent.duration()
        + approach.duration()
        + lift.duration()
        + CLOSE_S
        + HOLD_S
        + 0.5;
    if total > MAX_EPISODE_S {
        return Ok(Some((
            Failure::TimedOut,
            format!("the motion would take {total:.1} s"),
        )));
    }
    let baxter = sw.baxter.clone();
    let table = sw.world.body_id("table")?;
    let target_body = sw.bodies[target].1;
    let mut hit: Option<String> = None;
    baxter.command_gripper(&mut sw.world, arm, plan.opening);
    for (phase, trajectory, settle) in [
        ("transit", &transit, 0.0),
        ("descent", &descent, 0.0),
        ("approach", &approach, 0.1),
    ] {
        baxter.follow(&mut sw.world, arm, trajectory, settle, |w| {
            hit = robot_contact(w, &baxter, table, target_body, &sw.bodies);
            hit.is_none()
        })?;
        if let Some(what) = hit.take() {
            return Ok(Some((
                Failure::CollisionOnApproach,
                format!("{phase}: touched {what}"),
            )));
        }
    }
    baxter.command_gripper(&mut sw.world, arm, 0.0);
    let heights = |w: &World, sw_bodies: &[(String, usize)]| -> Vec<f64> {
        sw_bodies
            .iter()
            .map(|&(_, b)| w.body_position(b).z)
            .collect()
    };
    let bodies = sw.bodies.clone();
    baxter.wait(&mut sw.world, CLOSE_S, |w| {
        judge.observe_lift(&heights(w, &bodies));
        true
    })?;
    let range = crate::robot::opening_range(arm);
    if baxter.gripper_opening(&sw.world, arm) < range.min + EMPTY_GRIP_M {
        return Ok(Some((
            Failure::Missed,
            "the fingers closed on nothing".into(),
        )));
    }
    baxter.follow(&mut sw.world, arm, &lift, 0.2, |w| {
        judge.observe_lift(&heights(w, &bodies));
        true
    })?;
    *top = Some(sw.world.snapshot());
    baxter.wait(&mut sw.world, HOLD_S, |w| {
        judge.observe_hold(&heights(w, &bodies));
        true
    })?;
    Ok(None)
}

/// A contact between the robot and the table or an object other than the target, named.
fn robot_contact(
    w: &World,
    baxter: &crate::robot::Baxter,
    table: usize,
    target: usize,
    objects: &[(String, usize)],
) -> Option<String> {
    for (b1, b2) in w.contact_bodies() {
        let other = match (baxter.owns_body(b1), baxter.owns_body(b2)) {
            (true, false) => b2,
            (false, true) => b1,
            _ => continue,
        };
        if other == target {
            continue;
        }
        if other == table {
            return Some("the table".into());
        }
        if let Some((id, _)) = objects.iter().find(|(_, b)| *b == other) {
            return Some(format!("object {id}"));
        }
    }
    None
}
