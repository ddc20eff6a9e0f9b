//! The category-aware 6-DoF planner: grasp candidates from the estimated pose and size alone
//! (a bottle by its body or neck from the side, a bowl by its rim, a mug by its rim or
//! handle), ranked by preference and kept only when the gripper fits, IK reaches the
//! pre-grasp, the straight approach and the lift, and the approach is clear.

use super::clearance::{
    Blocked, Obstacles, approach_clear, arm_path_clear, obstacle_cloud, sweep_clear,
};
use super::rim::{RimCircle, seen_rim};
use super::{
    ABOVE_M, Feature, GraspPlan, GraspPlanner, LIFT_M, OVER_HOME_HEIGHT_M, PRE_GRASP_M, PlanError,
    PlanInput, TRANSIT_HEIGHT_M,
};
use crate::geometry::{Pose, Vector3};
use crate::objects::{Category, HANDLE_BAR_PRIOR, NECK_DIAMETER_PRIOR, RIM_THICKNESS_PRIOR};
use crate::perception::stages::{Estimate, Grounding, Observation};
use crate::robot::grip::{backed_off, grip_pose, side, top_down};
use crate::robot::{
    Arm, ArmChain, ArmFrame, ArmJoints, DampedLeastSquares, IkSolver, home, opening_range,
    solve_path, straight_line,
};

/// A mug's rim is pinched this far below its top (the grip site is at the pads' centre)…
pub const RIM_DEPTH_M: f64 = 0.014;
/// …and a bowl's this far: a bowl hangs from its pinch, and deeper the pads met the wall
/// where it curves inward, so that wide shallow bowls pivoted out of the grip (the oracle's
/// slips on the 50 tuning scenes: 12 at 14 mm, 0 at 10 mm, 24 at 18 mm).
pub const BOWL_RIM_DEPTH_M: f64 = 0.010;
/// A neck is held this far below the bottle's top (under the cap's lip).
pub const NECK_BELOW_TOP_M: f64 = 0.024;
/// A body is held at this fraction of the height from the bottom.
pub const BODY_HEIGHT_FRACTION: f64 = 0.3;
/// A bowl's wall curves inward below its rim, so bowl rim pinches lean their finger tips toward
/// the bowl's centre by these angles (radians, most preferred first); a mug's wall is upright.
pub const BOWL_RIM_TILTS: [f64; 3] = [0.45, 0.25, 0.0];
/// Rim grasps keep this far (radians) from a mug's handle.
pub const HANDLE_KEEPOUT_RAD: f64 = 0.9;
/// Side-grasp headings tried, relative to the line from the shoulder (radians).
const HEADING_OFFSETS: [f64; 5] = [0.0, -0.4, 0.4, -0.8, 0.8];
/// Rim angles tried, relative to the direction of the arm's shoulder (radians).
const RIM_OFFSETS: [f64; 9] = [0.0, -0.4, 0.4, -0.8, 0.8, -1.2, 1.2, -1.6, 1.6];
/// Finger yaws tried for top-down grasps of a symmetric part.
const YAWS: [f64; 4] = [0.0, 0.785, 1.571, 2.356];
/// Reasons kept in a failure message.
const REASONS_KEPT: usize = 4;

/// One grasp to try.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// What it holds.
    pub feature: Feature,
    /// Arm.
    pub arm: Arm,
    /// Grip-site pose.
    pub grasp: Pose,
    /// Opening while approaching.
    pub opening: f64,
}

/// The category-aware planner.
#[derive(Clone, Debug, Default)]
pub struct SixDofPlanner {
    solver: DampedLeastSquares,
}

impl GraspPlanner for SixDofPlanner {
    fn plan(&self, input: &PlanInput) -> Result<GraspPlan, PlanError> {
        let estimate = input.estimate.ok_or(PlanError::MissingInput {
            planner: "6-DoF",
            what: "a pose estimate",
        })?;
        let rim = seen_mug_rim(input.observation, input.grounding, estimate);
        let candidates = candidates(estimate, rim);
        if candidates.is_empty() {
            return Err(PlanError::NoFit(format!(
                "no feature of the {} (size {:.1} × {:.1} × {:.1} cm) fits either gripper",
                estimate.category.name(),
                estimate.size[0] * 100.0,
                estimate.size[1] * 100.0,
                estimate.size[2] * 100.0
            )));
        }
        let obstacles = obstacle_cloud(input.observation, Some(estimate), input.others);
        first_feasible(&self.solver, candidates, &obstacles)
    }
}

/// The plan of the first of `candidates` (in preference order) whose approach, motion and
/// path are clear of `obstacles` and solve by IK; else why none is, with the first few
/// reasons.
pub fn first_feasible(
    solver: &dyn IkSolver,
    candidates: impl IntoIterator<Item = Candidate>,
    obstacles: &Obstacles,
) -> Result<GraspPlan, PlanError> {
    let mut tried = 0;
    let mut reasons = Vec::new();
    let mut unreachable = true;
    // The raised-home waypoint depends only on the arm: solved once per arm, when first needed.
    let mut over = [None, None];
    for c in candidates {
        tried += 1;
        let slot = usize::from(c.arm == Arm::Right);
        let over_home =
            *over[slot].get_or_insert_with(|| raised_home(solver, c.arm, obstacles.table_z));
        match checked_plan(solver, &c, obstacles, over_home) {
            Ok(plan) => return Ok(plan),
            Err(rejection) => {
                unreachable &= matches!(rejection, Rejection::Unreachable(_));
                if reasons.len() < REASONS_KEPT {
                    reasons.push(format!(
                        "{} ({:?} arm): {rejection}",
                        c.feature.name(),
                        c.arm
                    ));
                }
            }
        }
    }
    Err(PlanError::NoCandidate {
        tried,
        unreachable,
        reasons: reasons.join("; "),
    })
}

/// Why a candidate was not taken.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
enum Rejection {
    /// Something is in the way (table, depth points, the arm's path).
    #[error("{0}")]
    Blocked(String),
    /// IK finds no motion.
    #[error("{0}")]
    Unreachable(#[from] MotionError),
}

/// Why the motion of a candidate cannot be solved: which leg, and IK's reason.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{leg}: {why}")]
pub struct MotionError {
    /// The pre-grasp, the point above it, the descent, the approach or the lift.
    pub leg: &'static str,
    /// What IK said.
    pub why: String,
}

/// The plan for candidate `c`, or why not: the approach and the descent swept clear of what is
/// not the target, the motion solved, and one of the transit routes from home clear of
/// everything seen.
fn checked_plan(
    solver: &dyn IkSolver,
    c: &Candidate,
    obstacles: &Obstacles,
    over_home: Option<ArmJoints>,
) -> Result<GraspPlan, Rejection> {
    let pre = backed_off(&c.grasp, PRE_GRASP_M);
    let near = &obstacles.others;
    let table_z = obstacles.table_z;
    approach_clear(&c.grasp, c.opening, table_z, near)
        .and_then(|()| sweep_clear(&raised(&pre, table_z), &pre, c.opening, near))
        .map_err(|b| {
            let why = match b {
                Blocked::Table => "the fingers would hit the table".to_string(),
                Blocked::Points { at_m } => {
                    format!(
                        "something is in the way {:.0} cm before the grasp",
                        at_m * 100.0
                    )
                }
            };
            Rejection::Blocked(why)
        })?;
    let mut plan = plan_motion(solver, c, table_z)?;
    let chain = ArmChain::baxter(c.arm);
    let mut first_block = None;
    for route in transit_routes(over_home, &plan.transit) {
        let motion: Vec<ArmJoints> = std::iter::once(home(c.arm))
            .chain(route.iter().copied())
            .chain(plan.descent.iter().copied())
            .collect();
        match arm_path_clear(&chain, &motion, c.opening, table_z, &obstacles.all) {
            Ok(()) => {
                plan.transit = route;
                return Ok(plan);
            }
            Err(why) => {
                first_block.get_or_insert(why);
            }
        }
    }
    Err(Rejection::Blocked(first_block.unwrap_or_default()))
}

/// `pose` raised by [`ABOVE_M`], and to at least [`TRANSIT_HEIGHT_M`] above the table top at
/// `table_z`.
pub fn raised(pose: &Pose, table_z: f64) -> Pose {
    let mut p = *pose;
    let z = p.translation.vector.z + ABOVE_M;
    p.translation.vector.z = z.max(table_z + TRANSIT_HEIGHT_M);
    p
}

/// The joints with the hand straight above its home place at [`OVER_HOME_HEIGHT_M`] over the
/// table top at `table_z`, if home is lower and IK reaches it.
fn raised_home(solver: &dyn IkSolver, arm: Arm, table_z: f64) -> Option<ArmJoints> {
    let chain = ArmChain::baxter(arm);
    let start = home(arm);
    let mut over = chain.fk(&start, ArmFrame::Grip);
    if over.translation.vector.z >= table_z + OVER_HOME_HEIGHT_M {
        return None;
    }
    over.translation.vector.z = table_z + OVER_HOME_HEIGHT_M;
    solver.solve(&chain, &over, &start).ok()
}

/// The ways from home to above the pre-grasp (the last of `direct`, which is the plain joint
/// path), most preferred first: over the top — through `over_home`, the hand raised straight
/// above its home place ([`raised_home`]) — and then direct. The depth camera does not see
/// glass, so the route that keeps the arm high is tried first even when the direct one looks
/// clear.
fn transit_routes(over_home: Option<ArmJoints>, direct: &[ArmJoints]) -> Vec<Vec<ArmJoints>> {
    let over = over_home.map(|q| std::iter::once(q).chain(direct.iter().copied()).collect());
    over.into_iter().chain([direct.to_vec()]).collect()
}

fn leg<E: std::fmt::Display>(leg: &'static str) -> impl Fn(E) -> MotionError {
    move |e| MotionError {
        leg,
        why: e.to_string(),
    }
}

/// Solves the motion of a candidate over the table top at `table_z`: above and pre-grasp from
/// home, the straight approach and the lift.
pub fn plan_motion(
    solver: &dyn IkSolver,
    c: &Candidate,
    table_z: f64,
) -> Result<GraspPlan, MotionError> {
    let chain = ArmChain::baxter(c.arm);
    let start = home(c.arm);
    let pre = backed_off(&c.grasp, PRE_GRASP_M);
    let above = raised(&pre, table_z);
    let q_pre = solver
        .solve(&chain, &pre, &start)
        .map_err(leg("pre-grasp"))?;
    let q_above = solver
        .solve(&chain, &above, &q_pre)
        .map_err(leg("above the pre-grasp"))?;

    let descent = solve_path(&chain, solver, &q_above, &straight_line(&above, &pre))
        .map_err(leg("descent"))?;
    let q_pre = *descent.last().expect("paths have waypoints");
    let approach = solve_path(&chain, solver, &q_pre, &straight_line(&pre, &c.grasp))
        .map_err(leg("approach"))?;
    let mut lifted = c.grasp;
    lifted.translation.vector.z += LIFT_M;
    let at_grasp = *approach.last().expect("paths have waypoints");
    let lift = solve_path(&chain, solver, &at_grasp, &straight_line(&c.grasp, &lifted))
        .map_err(leg("lift"))?;
    Ok(GraspPlan {
        arm: c.arm,
        feature: c.feature,
        grasp: c.grasp,
        pre_grasp: q_pre,
        descent,
        approach,
        lift,
        transit: vec![q_above],
        opening: opening_range(c.arm).max,
    })
}

/// The arms whose gripper fits a feature `width` wide.
fn arms_for(width: f64) -> Vec<Arm> {
    [Arm::Left, Arm::Right]
        .into_iter()
        .filter(|&a| opening_range(a).fits(width))
        .collect()
}

/// Heading (radians, from the base's x axis) from `arm`'s shoulder to `p`.
fn heading_from_shoulder(arm: Arm, p: &Vector3) -> f64 {
    let s = ArmChain::baxter(arm).shoulder();
    (p.y - s.y).atan2(p.x - s.x)
}

/// Every candidate for `e`, most preferred first; a mug's rim pinches go round `rim` when the
/// camera showed it ([`seen_mug_rim`]).
pub fn candidates(e: &Estimate, rim: Option<RimCircle>) -> Vec<Candidate> {
    match e.category {
        Category::Bottle | Category::Can => bottle_candidates(e),
        Category::Bowl => rim_candidates(
            e,
            below_top(e, Vector3::zeros(), BOWL_RIM_DEPTH_M),
            e.size[0] / 2.0 - RIM_THICKNESS_PRIOR / 2.0,
            None,
            &BOWL_RIM_TILTS,
        ),
        Category::Mug => mug_candidates(e, rim),
    }
}

/// The canonical point `centre` (on a body's axis) raised to `depth` below the box's top, in
/// the world.
fn below_top(e: &Estimate, centre: Vector3, depth: f64) -> Vector3 {
    e.pose
        .transform_point(&(centre + Vector3::new(0.0, e.size[1] / 2.0 - depth, 0.0)).into())
        .coords
}

/// A mug's body axis (canonical, at the box's mid-height) and outer radius: the box centre lies
/// between the axis and the handle (canonical +x).
fn mug_body(e: &Estimate) -> (Vector3, f64) {
    let axis_offset = -(e.size[0] - e.size[2]) / 2.0;
    (Vector3::new(axis_offset, 0.0, 0.0), e.size[2] / 2.0)
}

/// The rim of the grounded target as the depth camera shows it, when `e` is a mug
/// ([`rim::seen_rim`]).
pub fn seen_mug_rim(obs: &Observation, g: &Grounding, e: &Estimate) -> Option<RimCircle> {
    if e.category != Category::Mug {
        return None;
    }
    let (axis, outer) = mug_body(e);
    seen_rim(
        obs,
        g,
        e,
        e.pose.transform_point(&axis.into()).coords,
        outer,
    )
}

/// Points along the object's axis: `from_bottom` metres above its bottom.
fn on_axis(e: &Estimate, from_bottom: f64) -> Vector3 {
    e.pose
        .transform_point(&Vector3::new(0.0, from_bottom - e.size[1] / 2.0, 0.0).into())
        .coords
}

fn bottle_candidates(e: &Estimate) -> Vec<Candidate> {
    let mut out = Vec::new();
    let body = on_axis(e, BODY_HEIGHT_FRACTION * e.size[1]);
    let neck = on_axis(e, e.size[1] - NECK_BELOW_TOP_M);
    let sides = [
        (Feature::Body, body, e.size[0]),
        (Feature::Neck, neck, NECK_DIAMETER_PRIOR),
    ];
    for (feature, point, width) in sides {
        if e.category == Category::Can && feature == Feature::Neck {
            continue;
        }
        for arm in arms_for(width) {
            let radial = heading_from_shoulder(arm, &point);
            for off in HEADING_OFFSETS {
                out.push(Candidate {
                    feature,
                    arm,
                    grasp: side(point, radial + off),
                    opening: opening_range(arm).max,
                });
            }
        }
    }
    if e.category == Category::Bottle {
        let cap = on_axis(e, e.size[1] - 0.015);
        for arm in arms_for(NECK_DIAMETER_PRIOR) {
            for yaw in YAWS {
                out.push(Candidate {
                    feature: Feature::Neck,
                    arm,
                    grasp: top_down(cap, yaw),
                    opening: opening_range(arm).max,
                });
            }
        }
    }
    out
}

/// Rim pinches around a level circle of `radius` (through the middle of the wall) about the
/// world point `axis_top` at the pinch's height, at each of `tilts`, nearest the arm first,
/// skipping angles within the keep-out of `avoid` (a canonical direction, the handle).
fn rim_candidates(
    e: &Estimate,
    axis_top: Vector3,
    rim_radius: f64,
    avoid: Option<Vector3>,
    tilts: &[f64],
) -> Vec<Candidate> {
    let mut out = Vec::new();
    let avoid_world = avoid.map(|d| e.pose.rotation * d);
    for arm in arms_for(RIM_THICKNESS_PRIOR) {
        let toward = heading_from_shoulder(arm, &axis_top) + std::f64::consts::PI;
        for off in RIM_OFFSETS {
            let theta = toward + off;
            let radial = Vector3::new(theta.cos(), theta.sin(), 0.0);
            if let Some(h) = avoid_world {
                let h = Vector3::new(h.x, h.y, 0.0).normalize();
                if radial.dot(&h) > HANDLE_KEEPOUT_RAD.cos() {
                    continue;
                }
            }
            let point = axis_top + radial * rim_radius;
            for &tilt in tilts {
                let approach = -Vector3::z() * tilt.cos() - radial * tilt.sin();
                out.push(Candidate {
                    feature: Feature::Rim,
                    arm,
                    grasp: grip_pose(point, approach, radial),
                    opening: opening_range(arm).max,
                });
            }
        }
    }
    out
}

fn mug_candidates(e: &Estimate, rim: Option<RimCircle>) -> Vec<Candidate> {
    let (axis, outer) = mug_body(e);
    let mut axis_top = below_top(e, axis, RIM_DEPTH_M);
    let mut rim_radius = outer - RIM_THICKNESS_PRIOR / 2.0;
    if let Some(seen) = rim {
        axis_top.x = seen.centre[0];
        axis_top.y = seen.centre[1];
        rim_radius = seen.radius;
    }
    let mut out = rim_candidates(e, axis_top, rim_radius, Some(Vector3::x()), &[0.0]);
    let bar = e
        .pose
        .transform_point(&Vector3::new(e.size[0] / 2.0 - HANDLE_BAR_PRIOR / 2.0, 0.0, 0.0).into())
        .coords;
    let across = e.pose.rotation * Vector3::z();
    for arm in arms_for(HANDLE_BAR_PRIOR) {
        out.push(Candidate {
            feature: Feature::Handle,
            arm,
            grasp: grip_pose(bar, -Vector3::z(), across),
            opening: opening_range(arm).max,
        });
    }
    out
}
