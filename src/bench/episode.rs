//! One episode: a scene's start state × one instruction × one method, from the observation
//! through the method's stages to the judged lift, with what it measured.

use super::method::{GroundingStage, Method, PlannerStage, PoseStage};
use crate::dataset::crops::CropKind;
use crate::geometry::{Pose, Vector3};
use crate::grasp::{
    Execution, Failure, GraspPlanner, IngressPlanner, PlanError, PlanInput, SixDofPlanner, execute,
};
use crate::metrics;
use crate::objects::ObjectRecord;
use crate::perception::pose_net::LearnedPose;
use crate::perception::stages::{
    Estimate, Grounder, Grounding, Observation, OracleGrounder, OraclePose, PoseEstimator,
    TargetTruth, box_centre_point,
};
use crate::scene::{Instruction, SceneFile, SceneWorld};
use crate::sim::{Frame, Snapshot};
use std::collections::HashMap;
use std::time::Instant;

/// A scene ready for episodes: its world at the start state, the camera's frame of it, and the
/// sensor's depth.
pub struct SceneContext<'a> {
    /// The file stem, e.g. `scene_01`.
    pub name: String,
    /// The scene.
    pub scene: &'a SceneFile,
    /// Library records of its objects, in scene order.
    pub records: Vec<&'a ObjectRecord>,
    /// The world.
    pub world: SceneWorld,
    /// The state every episode starts from.
    pub start: Snapshot,
    /// The rendered frame of the start state.
    pub frame: Frame,
    /// The sensor model's depth of that frame.
    pub depth: Vec<f32>,
    /// Time the frame took to render, milliseconds.
    pub render_ms: f64,
    /// Executions already simulated, by target and plan: the simulation is deterministic from
    /// the start state, so the same plan on the same target always ends the same way, and
    /// instructions that lead to the same plan share one run.
    pub executions: HashMap<String, Execution>,
    /// The learned pose stage, loaded on first use.
    pub learned: Option<LearnedPose>,
    /// Where the learned models are.
    pub models_dir: std::path::PathBuf,
}

/// What one episode measured (a row of episodes.csv).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EpisodeRecord {
    /// Scene name.
    pub scene: String,
    /// Instruction id.
    pub instruction: String,
    /// Description type a–e.
    pub kind: String,
    /// Instruction text.
    pub text: String,
    /// Target object id.
    pub target: String,
    /// Target category.
    pub category: String,
    /// Method name.
    pub method: String,
    /// The object the grounding chose (`none` if it chose nothing).
    pub chosen: String,
    /// Counts toward L_Auc.
    pub localized: bool,
    /// Counts toward G_Suc.
    pub grasped: bool,
    /// Why it failed (empty on success).
    pub failure: String,
    /// More on the failure.
    pub detail: String,
    /// The arm used (`none` without a plan).
    pub arm: String,
    /// The grasped feature.
    pub feature: String,
    /// Estimated vs true centre, cm (methods with a 3D estimate).
    pub position_error_cm: Option<f64>,
    /// Estimated vs true rotation, degrees (symmetry-aware).
    pub rotation_error_deg: Option<f64>,
    /// Perception and planning time, ms.
    pub plan_ms: f64,
    /// Physics time, ms (0 when an identical plan's run was replayed).
    pub physics_ms: f64,
    /// The scene frame's render time, ms (one frame serves every episode of a scene).
    pub render_ms: f64,
    /// Simulated seconds.
    pub simulated_s: f64,
}

/// The outcome of an episode, with what an image of it needs.
pub struct EpisodeOutcome {
    /// The measurements.
    pub record: EpisodeRecord,
    /// The planned grasp pose, if any.
    pub grasp: Option<Pose>,
    /// The state at the top of the lift, if reached.
    pub top_of_lift: Option<Snapshot>,
}

/// Runs one episode from the scene's start state.
pub fn run_episode(
    ctx: &mut SceneContext,
    instruction: &Instruction,
    method: Method,
) -> EpisodeOutcome {
    ctx.world.world.restore(&ctx.start);
    let target = ctx
        .scene
        .objects
        .iter()
        .position(|o| o.id == instruction.target)
        .expect("validated scenes have their targets");
    let record = ctx.records[target];
    let truth = TargetTruth {
        body: ctx.world.bodies[target].1,
        category: record.category,
        pose: ctx.world.object_pose(target),
        size: record.size,
    };
    let obs = Observation {
        rgb: &ctx.frame.rgb,
        depth_m: &ctx.depth,
        intrinsics: ctx.frame.intrinsics,
        camera: ctx.frame.camera,
        instruction: &instruction.text,
    };
    let mut row = EpisodeRecord {
        scene: ctx.name.clone(),
        instruction: instruction.id.clone(),
        kind: instruction.kind.letter().into(),
        text: instruction.text.clone(),
        target: instruction.target.clone(),
        category: record.category.name().into(),
        method: method.name.into(),
        chosen: "none".into(),
        localized: false,
        grasped: false,
        failure: String::new(),
        detail: String::new(),
        arm: "none".into(),
        feature: String::new(),
        position_error_cm: None,
        rotation_error_deg: None,
        plan_ms: 0.0,
        physics_ms: 0.0,
        render_ms: ctx.render_ms,
        simulated_s: 0.0,
    };
    let started = Instant::now();
    let grounding = match ground(method, &truth, &ctx.frame, &obs) {
        Ok(g) => g,
        Err(why) => return fail(row, Failure::NoOutput, why, started),
    };
    let chosen = chosen_object(ctx, &grounding);
    row.chosen = chosen
        .map(|i| ctx.scene.objects[i].id.clone())
        .unwrap_or_else(|| "none".into());
    let target_mask: Vec<bool> = ctx
        .frame
        .instance
        .iter()
        .map(|&b| b as usize == truth.body)
        .collect();
    let hit = grounding
        .mask
        .as_ref()
        .is_some_and(|m| metrics::mask_iou(m, &target_mask) >= metrics::GROUNDING_IOU);
    let estimate = match estimate(
        method,
        &truth,
        ctx.frame.camera_actual,
        (&mut ctx.learned, &ctx.models_dir),
        &obs,
        &grounding,
    ) {
        Ok(e) => e,
        Err(why) => return fail(row, Failure::NoOutput, why, started),
    };
    let point: Option<Vector3> = match &estimate {
        Some(e) => Some(e.centre()),
        None => box_centre_point(&obs, &grounding.bbox),
    };
    row.localized = metrics::localized(hit, point.as_ref(), &truth.pose, &truth.size);
    if let Some(e) = &estimate {
        row.position_error_cm = Some(metrics::translation_error_cm(&e.pose, &truth.pose));
        row.rotation_error_deg = Some(metrics::rotation_error_deg(
            truth.category.symmetry(),
            &e.pose,
            &truth.pose,
        ));
    }
    let input = PlanInput {
        observation: &obs,
        grounding: &grounding,
        estimate: estimate.as_ref(),
    };
    let planned = match method.planner {
        PlannerStage::SixDof => SixDofPlanner::default().plan(&input),
        PlannerStage::Ingress => IngressPlanner::default().plan(&input),
    };
    row.plan_ms = started.elapsed().as_secs_f64() * 1e3;
    let plan = match planned {
        Ok(p) => p,
        Err(e) => {
            let failure = plan_failure(&e);
            return fail(row, failure, e.to_string(), started);
        }
    };
    row.arm = plan.arm.name().into();
    row.feature = plan.feature.clone();
    let key = format!("{target} {plan:?}");
    let run = match ctx.executions.get(&key) {
        Some(done) => done.clone(),
        None => {
            let run = execute(&mut ctx.world, target, &plan);
            row.physics_ms = run.physics.as_secs_f64() * 1e3;
            ctx.executions.insert(key, run.clone());
            run
        }
    };
    row.simulated_s = run.simulated_s;
    row.grasped = run.failure.is_none();
    if let Some(f) = run.failure {
        let f = if chosen != Some(target) {
            Failure::WrongObject
        } else {
            f
        };
        row.failure = f.name().into();
        row.detail = run.detail;
    }
    EpisodeOutcome {
        record: row,
        grasp: Some(plan.grasp),
        top_of_lift: run.top_of_lift,
    }
}

fn fail(
    mut row: EpisodeRecord,
    failure: Failure,
    detail: String,
    started: Instant,
) -> EpisodeOutcome {
    if row.plan_ms == 0.0 {
        row.plan_ms = started.elapsed().as_secs_f64() * 1e3;
    }
    row.failure = failure.name().into();
    row.detail = detail;
    EpisodeOutcome {
        record: row,
        grasp: None,
        top_of_lift: None,
    }
}

fn plan_failure(e: &PlanError) -> Failure {
    match e {
        PlanError::MissingInput { .. } => Failure::NoOutput,
        PlanError::NoFit(_) => Failure::Unreachable,
        PlanError::NoCandidate { .. } if e.is_unreachable() => Failure::Unreachable,
        PlanError::NoCandidate { .. } => Failure::CollisionOnApproach,
    }
}

fn ground(
    method: Method,
    truth: &TargetTruth,
    frame: &Frame,
    obs: &Observation,
) -> Result<Grounding, String> {
    match method.grounding {
        GroundingStage::Oracle => OracleGrounder::new(truth, &frame.instance)
            .ground(obs)
            .map_err(|e| e.to_string()),
    }
}

/// Stage 2 of `method`; the learned stage is loaded from the models folder on first use.
fn estimate(
    method: Method,
    truth: &TargetTruth,
    camera_actual: crate::geometry::CameraPose,
    (learned, models): (&mut Option<LearnedPose>, &std::path::Path),
    obs: &Observation,
    grounding: &Grounding,
) -> Result<Option<Estimate>, String> {
    match method.pose {
        PoseStage::None => Ok(None),
        PoseStage::LearnedMask => {
            if learned.is_none() {
                *learned = Some(
                    LearnedPose::load(models, CropKind::Mask, true).map_err(|e| e.to_string())?,
                );
            }
            let stage = learned.as_mut().expect("loaded above");
            stage
                .estimate(obs, grounding)
                .map(Some)
                .map_err(|e| e.to_string())
        }
        PoseStage::Oracle => OraclePose::new(truth, camera_actual)
            .estimate(obs, grounding)
            .map(Some)
            .map_err(|e| e.to_string()),
    }
}

/// The scene object that most of the grounding's mask (or box) covers.
fn chosen_object(ctx: &SceneContext, g: &Grounding) -> Option<usize> {
    let w = ctx.frame.intrinsics.width as usize;
    let mut counts = vec![0usize; ctx.world.bodies.len()];
    for (i, &body) in ctx.frame.instance.iter().enumerate() {
        let (u, v) = ((i % w) as u32, (i / w) as u32);
        let inside = match &g.mask {
            Some(m) => m[i],
            None => u >= g.bbox.x0 && u < g.bbox.x1 && v >= g.bbox.y0 && v < g.bbox.y1,
        };
        if inside
            && let Some(k) = ctx
                .world
                .bodies
                .iter()
                .position(|&(_, b)| b == body as usize)
        {
            counts[k] += 1;
        }
    }
    let (best, &n) = counts
        .iter()
        .enumerate()
        .max_by_key(|&(i, n)| (*n, usize::MAX - i))?;
    (n > 0).then_some(best)
}
