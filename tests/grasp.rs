//! Grasping in MuJoCo: for a known pose of a known object of each category, the 6-DoF planner's
//! first choice (its best-ranked feasible candidate) lifts it and the judge calls it a success.

use langgrasp::geometry::{PixelRect, Point3, Vector3};
use langgrasp::grasp::six_dof::{Candidate, candidates, seen_mug_rim};
use langgrasp::grasp::{Failure, GraspPlanner, IngressPlanner, PlanInput, SixDofPlanner, execute};
use langgrasp::objects::{Library, ObjectRecord, upright_pose};
use langgrasp::perception::stages::{Estimate, Grounding, Observation};
use langgrasp::robot::{Arm, ArmChain};
use langgrasp::scene::SceneWorld;
use langgrasp::scene::world::{Tabletop, assemble};
use langgrasp::sim::{Appearance, Camera, CameraRig, DepthSensor, Observed, RenderQuality, TABLE};

/// Library object `id` alone on the table at (x, y, yaw), settled, and the camera's look at it:
/// the world, the look, the object's record and its true grounding (visible mask and box).
fn alone_on_table(
    id: &str,
    x: f64,
    y: f64,
    yaw: f64,
) -> (SceneWorld, Observed, ObjectRecord, Grounding) {
    let dir = Library::default_dir();
    let library = Library::load(&dir).unwrap();
    let record: ObjectRecord = library.get(id, &dir).unwrap().clone();
    let pose = upright_pose(&record, x, y, TABLE.top_z + 0.001, yaw);
    let objects = vec![("o1".to_string(), &record, pose)];
    let mut sw = assemble(
        &dir,
        &objects,
        &[],
        CameraRig::d415_on_base(),
        Appearance::default(),
        Tabletop::BENCHMARK,
        RenderQuality::default(),
    )
    .unwrap();
    sw.world.step(250).unwrap();
    let observed = Camera::new(&sw.world, DepthSensor::d415(1))
        .unwrap()
        .observe(&mut sw.world)
        .unwrap();
    let body = sw.bodies[0].1;
    let mask: Vec<bool> = observed
        .truth
        .instance
        .iter()
        .map(|&b| b as usize == body)
        .collect();
    let grounding = Grounding {
        bbox: PixelRect::of_mask(&mask, &observed.percept.intrinsics).unwrap(),
        mask: Some(mask),
        category: record.category,
        score: 1.0,
        note: None,
    };
    (sw, observed, record, grounding)
}

/// The 6-DoF planner's plan for the object alone on the table, given its true size and its
/// true pose moved by `shift` (as an estimate may be off), and the planner's candidates.
fn plan_with_pose_off_by(
    sw: &SceneWorld,
    observed: &Observed,
    record: &ObjectRecord,
    grounding: &Grounding,
    shift: Vector3,
) -> (Vec<Candidate>, langgrasp::grasp::GraspPlan) {
    let obs = Observation::new(&observed.percept, "");
    let mut pose = sw.object_pose(0);
    pose.translation.vector += shift;
    let estimate = Estimate {
        category: record.category,
        pose,
        size: record.size,
    };
    let input = PlanInput {
        observation: &obs,
        grounding,
        estimate: Some(&estimate),
        others: &[],
    };
    let plan = SixDofPlanner::default().plan(&input).unwrap();
    let rim = seen_mug_rim(&obs, grounding, &estimate);
    (candidates(&estimate, rim), plan)
}

/// Places library object `id` alone on the table at (x, y, yaw), plans with its true pose
/// moved by `shift` and runs the plan; returns the feature grasped.
fn lift_alone_misplaced(id: &str, x: f64, y: f64, yaw: f64, shift: Vector3) -> &'static str {
    let (mut sw, observed, record, grounding) = alone_on_table(id, x, y, yaw);
    let (candidates, plan) = plan_with_pose_off_by(&sw, &observed, &record, &grounding, shift);
    assert!(
        candidates.iter().any(|c| c.grasp == plan.grasp),
        "the plan is a candidate"
    );
    let run = execute(&mut sw, 0, &plan);
    assert_eq!(run.failure, None, "{id}: {:?} {}", run.failure, run.detail);
    plan.feature.name()
}

/// [`lift_alone_misplaced`] with the true pose.
fn lift_alone(id: &str, x: f64, y: f64, yaw: f64) -> &'static str {
    lift_alone_misplaced(id, x, y, yaw, Vector3::zeros())
}

#[test]
fn slim_bottle_body_grasp_lifts_it() {
    assert_eq!(lift_alone("bottle_bench_04", 0.62, -0.12, 0.0), "body");
}

#[test]
fn wide_bottle_neck_grasp_lifts_it() {
    assert_eq!(lift_alone("bottle_bench_08", 0.62, -0.12, 0.0), "neck");
}

#[test]
fn bowl_rim_grasp_lifts_bowl() {
    assert_eq!(lift_alone("bowl_bench_04", 0.60, 0.12, 0.0), "rim");
}

#[test]
fn mug_rim_grasp_lifts_mug() {
    assert_eq!(lift_alone("mug_bench_02", 0.60, 0.12, 1.0), "rim");
}

#[test]
fn a_barrel_mugs_rim_is_pinched_on_its_wall_not_at_its_widest() {
    // mug_bench_03 bulges: 45.6 mm from its axis at its widest, its rim's wall 35.1 to 40.3 mm.
    let (x, y, yaw) = (0.60, 0.12, 1.0);
    let (sw, observed, record, grounding) = alone_on_table("mug_bench_03", x, y, yaw);
    let obs = Observation::new(&observed.percept, "");
    // An estimate 6 mm off toward the arm that pinches it (the narrow left gripper): from the
    // box's width alone the pinch's inner finger comes down on the rim.
    let shoulder = ArmChain::baxter(Arm::Left).shoulder();
    let toward = Vector3::new(shoulder.x - x, shoulder.y - y, 0.0).normalize();
    let shift = toward * 0.006;
    let mut pose = sw.object_pose(0);
    let axis = pose.transform_point(&Point3::new(
        -(record.size[0] - record.size[2]) / 2.0,
        0.0,
        0.0,
    ));
    pose.translation.vector += shift;
    let estimate = Estimate {
        category: record.category,
        pose,
        size: record.size,
    };
    let rim = seen_mug_rim(&obs, &grounding, &estimate).expect("the camera shows the rim");
    let off = (rim.centre[0] - axis.x).hypot(rim.centre[1] - axis.y);
    // The depth points come through the calibrated camera, the pose is the true one.
    assert!(off < 0.004, "rim centre {off:.4} m from the true axis");
    assert!(
        (rim.radius - 0.0377).abs() < 0.003,
        "rim radius {:.4} m",
        rim.radius
    );
    assert_eq!(
        lift_alone_misplaced("mug_bench_03", x, y, yaw, shift),
        "rim"
    );
}

/// Places library object `id` alone on the table and plans with the INGRESS-style planner from
/// its true 2D box only (no mask, no category use, no pose); runs the plan.
fn lift_alone_from_its_box(id: &str, x: f64, y: f64, yaw: f64) {
    let (mut sw, observed, _, mut grounding) = alone_on_table(id, x, y, yaw);
    grounding.mask = None;
    let obs = Observation::new(&observed.percept, "");
    let input = PlanInput {
        observation: &obs,
        grounding: &grounding,
        estimate: None,
        others: &[],
    };
    let plan = IngressPlanner::default().plan(&input).unwrap();
    let run = execute(&mut sw, 0, &plan);
    assert_eq!(run.failure, None, "{id}: {:?} {}", run.failure, run.detail);
}

#[test]
fn the_ingress_style_planner_lifts_a_bowl_from_its_box() {
    lift_alone_from_its_box("bowl_bench_02", 0.58, 0.12, 0.0);
}

#[test]
fn the_ingress_style_planner_lifts_a_mug_from_its_box() {
    lift_alone_from_its_box("mug_bench_04", 0.58, 0.12, 1.0);
}

#[test]
fn the_ingress_style_planner_lifts_a_bottle_from_its_box() {
    lift_alone_from_its_box("bottle_bench_04", 0.62, -0.12, 0.0);
}

#[test]
fn a_diverging_simulation_is_recorded_as_unstable_and_the_next_run_starts_clean() {
    let (mut sw, observed, record, grounding) = alone_on_table("mug_bench_02", 0.60, 0.12, 1.0);
    let (_, plan) = plan_with_pose_off_by(&sw, &observed, &record, &grounding, Vector3::zeros());
    let start = sw.world.snapshot();
    // A velocity past MuJoCo's limit (1e10): it resets the state and warns, and the state it
    // leaves is finite, so only its warning tells.
    let dof = sw.world.joint_address("o1_free").unwrap().dof;
    sw.world.reset_coordinates(&[], &[(dof + 2, 1e11)]);
    let run = execute(&mut sw, 0, &plan);
    assert_eq!(
        run.failure,
        Some(Failure::UnstableSimulation),
        "{}",
        run.detail
    );
    assert!(
        run.detail.contains("MuJoCo warning") && run.detail.contains("qvel"),
        "{}",
        run.detail
    );
    sw.world.restore(&start);
    let again = execute(&mut sw, 0, &plan);
    assert_eq!(again.failure, None, "{:?} {}", again.failure, again.detail);
}

#[test]
fn neighbours_are_completed_to_cylinders_on_their_true_axes_glass_included() {
    use langgrasp::grasp::clearance::obstacle_cloud;
    use langgrasp::perception::pose::neighbours::completed;
    let near_axis = |cloud: &[langgrasp::geometry::Vector3],
                     axis: &langgrasp::geometry::Vector3| {
        cloud
            .iter()
            .filter(|p| ((p.x - axis.x).powi(2) + (p.y - axis.y).powi(2)).sqrt() < 0.05)
            .count()
    };
    // Glass returns almost no depth: its cylinder comes from its silhouette; an opaque
    // bottle's from its depth points.
    for (id, radius) in [("bottle_bench_01", 0.026), ("bottle_bench_07", 0.044)] {
        let (sw, observed, _, grounding) = alone_on_table(id, 0.62, 0.05, 0.0);
        let obs = Observation::new(&observed.percept, "");
        let truth = sw.object_pose(0).translation.vector;
        let placed = completed(&obs, std::slice::from_ref(&grounding));
        assert_eq!(placed.len(), 1, "{id} is completed");
        let c = placed[0].centre();
        let off = ((c.x - truth.x).powi(2) + (c.y - truth.y).powi(2)).sqrt();
        assert!(off < 0.02, "{id}: placed {off:.3} m from its true axis");
        let r = placed[0].size[0] / 2.0;
        assert!((r - radius).abs() < 0.015, "{id}: radius {r:.3} m");
        let depth_only = obstacle_cloud(&obs, None, &[]);
        let with_it = obstacle_cloud(&obs, None, &placed);
        assert!(
            near_axis(&with_it.all, &truth) > near_axis(&depth_only.all, &truth),
            "{id}: its cylinder adds points"
        );
    }
}
