//! One episode: a scene's start state × one instruction × one method, in a straight line —
//! observe → the method's stages → execute → judge → measure → record.

use crate::geometry::{Pose, Vector3};
use crate::grasp::{Execution, Failure, Feature, GraspPlan, execute};
use crate::method::stages::StageFailure;
use crate::method::{StageOutputs, Stages};
use crate::metrics;
use crate::objects::Category;
use crate::perception::stages::LabelledInstance;
use crate::perception::stages::{Observation, TargetTruth, Truth, box_centre_point};
use crate::robot::Arm;
use crate::scene::{Instruction, InstructionType, SceneFile, SceneWorld};
use crate::sim::{Observed, Snapshot};
use std::time::Instant;

/// A scene ready for episodes: its world at the start state and the one look the camera took
/// of it (one episode's changing state lives in the world, reset before each).
pub struct SceneRun<'a> {
    /// The file stem, e.g. `scene_01`.
    pub name: String,
    /// The scene.
    pub scene: &'a SceneFile,
    /// The truth of each object at the start state, in scene order.
    pub truths: Vec<TargetTruth>,
    /// Each object as the instance image labels it, in scene order (ground-truth proposals).
    pub labels: Vec<LabelledInstance>,
    /// The scene's world.
    pub scene_world: SceneWorld,
    /// The state every episode starts from.
    pub start: Snapshot,
    /// The camera's look at the start state: what the robot perceives and what only the
    /// simulator knows.
    pub observed: Observed,
    /// Per object, whether its view shows a mug handle (decides the pose metric's symmetry).
    pub handle_visible: Vec<bool>,
    /// Time the look took (render + sensor model), milliseconds.
    pub render_ms: f64,
    /// Executions already simulated: the simulation is deterministic from the start state, so
    /// the same plan on the same target always ends the same way, and instructions that lead
    /// to the same plan share one run.
    pub executions: Vec<(usize, GraspPlan, Execution)>,
}

/// What one episode measured (a row of episodes.csv).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeRecord {
    /// Scene name.
    pub scene: String,
    /// Instruction id.
    pub instruction: String,
    /// Description type a–e.
    pub kind: InstructionType,
    /// Instruction text.
    pub text: String,
    /// Target object id.
    pub target: String,
    /// Target category.
    pub category: Category,
    /// Method name.
    pub method: String,
    /// The object the grounding chose, if any.
    pub chosen: Option<String>,
    /// Counts toward L_Auc.
    pub localized: bool,
    /// Counts toward G_Suc.
    pub grasped: bool,
    /// Why it failed (`None` on success).
    pub failure: Option<Failure>,
    /// More on the failure.
    pub detail: String,
    /// The arm of the plan, if one was made.
    pub arm: Option<Arm>,
    /// The grasped feature, if a plan was made.
    pub feature: Option<Feature>,
    /// Estimated vs true centre, cm (methods with a 3D estimate).
    #[serde(with = "super::exact_float::option")]
    pub position_error_cm: Option<f64>,
    /// Estimated vs true rotation, degrees (under the target's symmetry in this view).
    #[serde(with = "super::exact_float::option")]
    pub rotation_error_deg: Option<f64>,
    /// Perception and planning time, ms.
    #[serde(with = "super::exact_float")]
    pub plan_ms: f64,
    /// Of it, the perceiving stages' (grounding and pose), ms.
    #[serde(with = "super::exact_float")]
    pub perception_ms: f64,
    /// Physics time, ms (0 when an identical plan's run was replayed).
    #[serde(with = "super::exact_float")]
    pub physics_ms: f64,
    /// The scene's look's time, ms (one look serves every episode of a scene).
    #[serde(with = "super::exact_float")]
    pub render_ms: f64,
    /// Simulated seconds.
    #[serde(with = "super::exact_float")]
    pub simulated_s: f64,
}

/// The outcome of an episode, with what a picture of it needs.
pub struct EpisodeOutcome {
    /// The measurements.
    pub record: EpisodeRecord,
    /// The planned grasp pose, if any.
    pub grasp: Option<Pose>,
    /// What stage 1 chose, if anything.
    pub grounding: Option<crate::perception::stages::Grounding>,
    /// Stage 2's estimate, if any.
    pub estimate: Option<crate::perception::stages::Estimate>,
    /// The target's index in the scene.
    pub target: usize,
    /// The state at the top of the lift, if reached.
    pub top_of_lift: Option<Snapshot>,
}

impl SceneRun<'_> {
    /// The ground truth of an episode whose target is object `target`.
    pub(crate) fn truth(&self, target: usize) -> Truth<'_> {
        Truth {
            target: &self.truths[target],
            instance: &self.observed.truth.instance,
            camera_actual: self.observed.truth.camera_actual,
            labels: &self.labels,
        }
    }

    /// Runs `plan` on object `target` from the start state, or replays an identical plan's run.
    fn execute(&mut self, target: usize, plan: &GraspPlan) -> (Execution, bool) {
        if let Some((_, _, done)) = self
            .executions
            .iter()
            .find(|(t, p, _)| *t == target && p == plan)
        {
            return (done.clone(), true);
        }
        self.scene_world.world.restore(&self.start);
        let run = execute(&mut self.scene_world, target, plan);
        self.executions.push((target, plan.clone(), run.clone()));
        (run, false)
    }
}

/// Runs one episode of `instruction` with the built `stages` of method `method`.
pub fn run_episode(
    scene: &mut SceneRun,
    stages: &mut Stages,
    method: &str,
    instruction: &Instruction,
) -> EpisodeOutcome {
    let target = scene
        .scene
        .objects
        .iter()
        .position(|o| o.id == instruction.target)
        .expect("validated scenes have their targets");
    let started = Instant::now();
    let outputs = stages.run(
        &Observation::new(&scene.observed.percept, &instruction.text),
        &scene.truth(target),
    );
    let plan_ms = started.elapsed().as_secs_f64() * 1e3;
    let executed = match &outputs.plan {
        Ok(plan) => Ok(scene.execute(target, plan)),
        Err(stopped) => Err(stopped.clone()),
    };
    let happened = Happened {
        instruction,
        method,
        target,
        outputs,
        executed,
        plan_ms,
    };
    let record = happened.measure(scene);
    let Happened {
        outputs, executed, ..
    } = happened;
    EpisodeOutcome {
        record,
        grasp: outputs.plan.as_ref().ok().map(|p| p.grasp),
        grounding: outputs.grounding,
        estimate: outputs.estimate,
        target,
        top_of_lift: executed.ok().and_then(|(run, _)| run.top_of_lift),
    }
}

/// What happened in one episode, before it is measured.
struct Happened<'a> {
    instruction: &'a Instruction,
    method: &'a str,
    /// The target's index in the scene.
    target: usize,
    outputs: StageOutputs,
    /// The plan's run and whether it replayed an earlier one, or why the stages gave no plan.
    executed: Result<(Execution, bool), StageFailure>,
    /// Perception and planning time, ms.
    plan_ms: f64,
}

impl Happened<'_> {
    /// Every metric of the episode, in one place after the stages (DESIGN.md's definitions).
    fn measure(&self, scene: &SceneRun) -> EpisodeRecord {
        let Happened {
            instruction,
            method,
            target,
            outputs,
            executed,
            plan_ms,
        } = self;
        let (target, plan_ms) = (*target, *plan_ms);
        let episode_truth = scene.truth(target);
        let truth = episode_truth.target;
        let grounding = outputs.grounding.as_ref();
        let chosen = grounding.and_then(|g| chosen_object(scene, g));
        let target_mask = episode_truth.target_mask();
        let hit = grounding
            .and_then(|g| g.mask.as_ref())
            .is_some_and(|m| metrics::mask_iou(m, &target_mask) >= metrics::GROUNDING_IOU);
        let obs = Observation::new(&scene.observed.percept, &instruction.text);
        let point: Option<Vector3> = if outputs.three_d {
            outputs.estimate.as_ref().map(|e| e.centre())
        } else {
            grounding.and_then(|g| box_centre_point(&obs, &g.bbox))
        };
        // Without a grounding there is no hit; without an estimate a 3D method has no point.
        let localized = metrics::localized(hit, point.as_ref(), &truth.pose, &truth.size);
        let symmetry = metrics::symmetry_of(truth.category, scene.handle_visible[target]);
        let (failure, detail) = match executed {
            Err(f) => (Some(f.failure), f.detail.clone()),
            Ok((run, _)) => match run.failure {
                None => (None, String::new()),
                Some(_) if chosen != Some(target) => {
                    (Some(Failure::WrongObject), run.detail.clone())
                }
                Some(f) => (Some(f), run.detail.clone()),
            },
        };
        // What the grounder noted (an instruction cut to the encoder's window) goes with it.
        let detail = match grounding.and_then(|g| g.note.as_deref()) {
            Some(note) if detail.is_empty() => note.to_string(),
            Some(note) => format!("{detail}; {note}"),
            None => detail,
        };
        let plan = outputs.plan.as_ref().ok();
        EpisodeRecord {
            scene: scene.name.clone(),
            instruction: instruction.id.clone(),
            kind: instruction.kind,
            text: instruction.text.clone(),
            target: instruction.target.clone(),
            category: truth.category,
            method: method.to_string(),
            chosen: chosen.map(|i| scene.scene.objects[i].id.clone()),
            localized,
            grasped: executed
                .as_ref()
                .is_ok_and(|(run, _)| run.failure.is_none()),
            failure,
            detail,
            arm: plan.map(|p| p.arm),
            feature: plan.map(|p| p.feature),
            position_error_cm: outputs
                .estimate
                .as_ref()
                .map(|e| metrics::translation_error_cm(&e.pose, &truth.pose)),
            rotation_error_deg: outputs
                .estimate
                .as_ref()
                .map(|e| metrics::rotation_error_deg(symmetry, &e.pose, &truth.pose)),
            plan_ms,
            perception_ms: outputs.perception_ms,
            physics_ms: match executed {
                Ok((run, false)) => run.physics.as_secs_f64() * 1e3,
                _ => 0.0,
            },
            render_ms: scene.render_ms,
            simulated_s: executed.as_ref().map_or(0.0, |(run, _)| run.simulated_s),
        }
    }
}

/// The scene object that most of the grounding's mask (or box) covers.
pub(crate) fn chosen_object(
    scene: &SceneRun,
    g: &crate::perception::stages::Grounding,
) -> Option<usize> {
    let w = scene.observed.percept.intrinsics.width as usize;
    let bodies = &scene.scene_world.bodies;
    let mut counts = vec![0usize; bodies.len()];
    for (i, &body) in scene.observed.truth.instance.iter().enumerate() {
        let inside = match &g.mask {
            Some(m) => m[i],
            None => g.bbox.contains((i % w) as u32, (i / w) as u32),
        };
        if inside && let Some(k) = bodies.iter().position(|&(_, b)| b == body as usize) {
            counts[k] += 1;
        }
    }
    let (best, &n) = counts
        .iter()
        .enumerate()
        .max_by_key(|&(i, n)| (*n, usize::MAX - i))?;
    (n > 0).then_some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::{Stages, named_methods};
    use crate::objects::Library;
    use proptest::prelude::*;

    /// Scene 1's look and some methods' built stages.
    type Prepared = (SceneRun<'static>, Vec<(String, Stages)>);

    /// The object library and committed scene 1.
    fn scene_01() -> (Library, crate::scene::SceneFile) {
        let library = Library::load(&Library::default_dir()).unwrap();
        let scenes =
            super::super::run::load_scenes(&crate::scene::default_dir(), &library).unwrap();
        let scene = scenes[0].1.clone();
        (library, scene)
    }

    proptest! {
        // 64 cases in `make test` (each grounds and plans twice); `make fuzz` sets PROPTEST_CASES.
        #![proptest_config(ProptestConfig {
            cases: std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(64),
            ..ProptestConfig::default()
        })]
        /// Any text as the instruction: the grounders that read it (INGRESS-style and learned)
        /// choose a proposal inside the image or record why not; none panics.
        #[test]
        fn fuzz_instructions_reach_grounding_without_panic(text in prop_oneof![
            ".{0,80}",
            "[a-z ]{0,300}",
            proptest::collection::vec(
                proptest::sample::select(vec![
                    "the", "red", "mug", "left", "of", "bowl", "bottle", "behind", "me", "hand",
                    "🍺", "ÄÖ", "\u{0}", "  ", "MUG", "cupp", "to", "between", "two",
                ]),
                0..40,
            ).prop_map(|w| w.join(" ")),
        ]) {
            thread_local! {
                // The scene's look and the two methods' stages, made once per test thread.
                static READY: std::cell::RefCell<Option<Prepared>> =
                    const { std::cell::RefCell::new(None) };
            }
            READY.with(|ready| {
                let mut ready = ready.borrow_mut();
                let (run, methods) = ready.get_or_insert_with(|| {
                    let (library, scene) = scene_01();
                    let library: &'static Library = Box::leak(Box::new(library));
                    let scene: &'static crate::scene::SceneFile = Box::leak(Box::new(scene));
                    let (run, _) = super::super::run::prepare_scene(
                        library,
                        &Library::default_dir(),
                        "scene_01",
                        scene,
                    )
                    .unwrap();
                    let models = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
                    let methods = named_methods()
                        .into_iter()
                        .filter(|m| m.name == "ingress" || m.name == "ours-mask")
                        .map(|m| (m.name.clone(), Stages::build(&m.composition, &models).unwrap()))
                        .collect();
                    (run, methods)
                });
                let k = run.observed.percept.intrinsics;
                for (name, stages) in methods.iter_mut() {
                    let obs = Observation::new(&run.observed.percept, &text);
                    let out = stages.run(&obs, &run.truth(0));
                    match (&out.grounding, &out.plan) {
                        (Some(g), _) => prop_assert!(
                            g.bbox.x1 <= k.width && g.bbox.y1 <= k.height,
                            "{name}: a box outside the image"
                        ),
                        (None, Err(f)) => prop_assert!(
                            matches!(f.failure, Failure::NoMatch | Failure::NoOutput),
                            "{name}: {:?}", f
                        ),
                        (None, Ok(_)) => prop_assert!(false, "{name}: a plan without grounding"),
                    }
                }
                Ok(())
            })?;
        }
    }

    /// The grounder's 3D measurements of the true proposals agree with the scene: every opaque
    /// object's height within 1.5 cm and its footprint within 5 cm of where the resolver puts
    /// it (the visible surface's median lies nearer the camera than the centre), and the width
    /// of each one without a handle within 15% of its diameter (what its volume is made of).
    #[test]
    fn the_grounders_measurements_agree_with_the_scene() {
        use crate::perception::grounding::matt_inputs::measure;
        use crate::perception::proposals::truth_proposals;
        let (library, scene) = scene_01();
        let (run, _) =
            super::super::run::prepare_scene(&library, &Library::default_dir(), "scene_01", &scene)
                .unwrap();
        let view = crate::scene::SceneView::of_scene(&scene, &library);
        let obs = Observation::new(&run.observed.percept, "");
        let proposals = truth_proposals(&obs, &run.observed.truth.instance, &run.labels);
        assert_eq!(proposals.len(), scene.objects.len());
        for (p, o) in proposals.iter().zip(&view.objects) {
            let m = measure(
                &obs,
                p,
                crate::perception::grounding::metric_extent(&obs, p),
            );
            if o.colour == "transparent" {
                continue;
            }
            assert!(
                (m.height - o.height).abs() < 0.015,
                "{}: {m:?} against {o:?}",
                o.id
            );
            assert!(
                (m.forward - o.forward).hypot(m.sideways - o.sideways) < 0.05,
                "{}: {m:?} against {o:?}",
                o.id
            );
            if o.category != crate::objects::Category::Mug {
                let diameter = 2.0 * o.radius;
                assert!(
                    (m.width - diameter).abs() < 0.15 * diameter,
                    "{}: {m:?} against a diameter of {diameter}",
                    o.id
                );
            }
        }
    }

    /// What each method makes of scene 1's first instruction with the damaged depth below, as
    /// measured (deterministic): grasped, or the failure it records.
    const DAMAGED_DEPTH_OUTCOMES: [(&str, bool, Option<&str>); 9] = [
        ("ingress", true, None),
        ("ours-bbox", false, Some("missed")),
        ("ours-mask", true, None),
        ("ours-bbox-noseg", false, Some("missed")),
        ("ours-mask-noseg", false, Some("missed")),
        ("oracle", true, None),
        ("ingress-oracle", true, None),
        ("box-centre-oracle", false, Some("unreachable")),
        ("oracle-grounding", true, None),
    ];

    /// A user's own sensor model or recorded frames may hand the stages depth that the
    /// harness's D415 model never gives: NaN and negative values must come back as a recorded
    /// failure or an estimate made of the valid pixels, never a panic or a non-finite number.
    #[test]
    fn nan_and_negative_depth_give_the_measured_outcomes_and_finite_estimates() {
        let (library, scene) = scene_01();
        let (mut run, _) =
            super::super::run::prepare_scene(&library, &Library::default_dir(), "scene_01", &scene)
                .unwrap();
        for (i, z) in run.observed.percept.depth_m.iter_mut().enumerate() {
            if i % 7 == 0 {
                *z = f32::NAN;
            } else if i % 11 == 0 {
                *z = -1.0;
            }
        }
        let models = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
        let instruction = &scene.instructions[0];
        for method in named_methods() {
            let mut stages = Stages::build(&method.composition, &models).unwrap();
            let outcome = run_episode(&mut run, &mut stages, &method.name, instruction);
            let r = &outcome.record;
            let outcome_now = (r.grasped, r.failure.map(|f| f.name()));
            let expected = DAMAGED_DEPTH_OUTCOMES
                .iter()
                .find(|(m, ..)| *m == method.name)
                .map(|&(_, grasped, failure)| (grasped, failure));
            assert_eq!(Some(outcome_now), expected, "{}", method.name);
            if let Some(e) = &outcome.estimate {
                let t = e.pose.translation.vector;
                assert!(
                    t.iter().all(|v| v.is_finite()) && e.size.iter().all(|v| v.is_finite()),
                    "{}: a non-finite estimate",
                    method.name
                );
            }
            for v in [r.position_error_cm, r.rotation_error_deg]
                .into_iter()
                .flatten()
            {
                assert!(v.is_finite(), "{}: a non-finite error", method.name);
            }
        }
    }
}
