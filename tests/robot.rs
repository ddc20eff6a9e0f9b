//! Baxter in MuJoCo: the Rust kinematics agree with the simulator, IK round-trips, the servos
//! follow Cartesian paths, and each gripper lifts and holds an object in its range.

use langgrasp::geometry::{Pose, Vector3};
use langgrasp::robot::grip::{backed_off, top_down};
use langgrasp::robot::{
    Arm, ArmChain, ArmFrame, ArmJoints, Baxter, DampedLeastSquares, IkSolver, JointTrajectory,
    add_baxter, home, opening_range, solve_path, straight_line,
};
use langgrasp::sim::mjcf::Element;
use langgrasp::sim::{RenderQuality, TABLE, World, WorldBuilder};
use nalgebra::{Quaternion, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Joint speed for the tests' motions, rad/s.
const SPEED: f64 = 0.6;

fn robot_world(extra: Vec<Element>) -> (World, Baxter) {
    let mut builder = WorldBuilder::tabletop(RenderQuality::default());
    add_baxter(&mut builder);
    for body in extra {
        builder.add_body(body);
    }
    let mut world = builder.build().expect("the robot world compiles");
    let baxter = Baxter::find(&world).expect("Baxter is in the world");
    baxter.reset_home(&mut world);
    (world, baxter)
}

fn random_joints(chain: &ArmChain, rng: &mut ChaCha8Rng) -> ArmJoints {
    std::array::from_fn(|i| rng.random_range(chain.lower()[i]..=chain.upper()[i]))
}

fn body_pose(world: &World, name: &str) -> Pose {
    let id = world.body_id(name).unwrap();
    let p = world.data().xpos()[id];
    let q = world.data().xquat()[id];
    Pose::from_parts(
        nalgebra::Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
    )
}

#[test]
fn rust_fk_equals_mujoco_body_poses() {
    let (mut world, baxter) = robot_world(vec![]);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for arm in [Arm::Left, Arm::Right] {
        let chain = ArmChain::baxter(arm);
        for _ in 0..25 {
            let q = random_joints(&chain, &mut rng);
            baxter.reset_arm(&mut world, arm, &q, 0.02);
            for (link, pose) in chain.link_poses(&q) {
                let mj = body_pose(&world, link);
                let dp = (mj.translation.vector - pose.translation.vector).norm();
                let da = mj.rotation.angle_to(&pose.rotation);
                assert!(
                    dp <= 1e-6 && da <= 1e-6,
                    "{link}: {dp} m, {da} rad at {q:?}"
                );
            }
            let site = baxter.grip_pose(&world, arm);
            let grip = chain.fk(&q, ArmFrame::Grip);
            assert!((site.translation.vector - grip.translation.vector).norm() <= 1e-6);
        }
    }
}

#[test]
fn ik_round_trips_random_reachable_grip_poses() {
    let solver = DampedLeastSquares::default();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut solved, mut total) = (0, 0);
    for arm in [Arm::Left, Arm::Right] {
        let chain = ArmChain::baxter(arm);
        for _ in 0..500 {
            let target = chain.fk(&random_joints(&chain, &mut rng), ArmFrame::Grip);
            total += 1;
            let Ok(q) = solver.solve(&chain, &target, &home(arm)) else {
                continue;
            };
            assert!(chain.within_limits(&q), "limits broken: {q:?}");
            let got = chain.fk(&q, ArmFrame::Grip);
            let dp = (got.translation.vector - target.translation.vector).norm();
            let da = got.rotation.angle_to(&target.rotation).to_degrees();
            if dp <= 1e-3 && da <= 0.5 {
                solved += 1;
            }
        }
    }
    let rate = solved as f64 / total as f64;
    assert!(rate >= 0.99, "{solved} of {total} solved");
}

/// Moves `arm` from where it is to `q` in joint space.
fn move_to(world: &mut World, baxter: &Baxter, arm: Arm, q: ArmJoints) {
    let start = baxter.joints(world, arm);
    let trajectory = JointTrajectory::new(vec![start, q], SPEED, 0.3);
    baxter
        .follow(world, arm, &trajectory, 0.3, |_| true)
        .unwrap();
}

/// Follows the straight line from the current grip pose to `to`; returns the largest distance
/// of the simulated grip site from the line on the way, and the end error.
fn follow_line(world: &mut World, baxter: &Baxter, arm: Arm, to: &Pose) -> (f64, f64) {
    let chain = ArmChain::baxter(arm);
    let from = chain.fk(&baxter.joints(world, arm), ArmFrame::Grip);
    let poses = straight_line(&from, to);
    let path = solve_path(
        &chain,
        &DampedLeastSquares::default(),
        &baxter.joints(world, arm),
        &poses,
    )
    .expect("the line is reachable");
    let trajectory = JointTrajectory::new(path, SPEED, 0.3);
    let (a, b) = (from.translation.vector, to.translation.vector);
    let mut worst: f64 = 0.0;
    baxter
        .follow(world, arm, &trajectory, 0.3, |w| {
            let p = baxter.grip_pose(w, arm).translation.vector;
            worst = worst.max(distance_to_segment(p, a, b));
            true
        })
        .unwrap();
    let end = (baxter.grip_pose(world, arm).translation.vector - b).norm();
    (worst, end)
}

fn distance_to_segment(p: Vector3, a: Vector3, b: Vector3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

#[test]
fn arm_follows_a_cartesian_approach_within_5_mm() {
    let (mut world, baxter) = robot_world(vec![]);
    for (arm, y) in [(Arm::Right, -0.15), (Arm::Left, 0.15)] {
        let chain = ArmChain::baxter(arm);
        let grasp = top_down(Vector3::new(0.6, y, TABLE.top_z + 0.05), 0.3);
        let pre = backed_off(&grasp, 0.15);
        let q_pre = DampedLeastSquares::default()
            .solve(&chain, &pre, &home(arm))
            .unwrap();
        move_to(&mut world, &baxter, arm, q_pre);
        let (worst, end) = follow_line(&mut world, &baxter, arm, &grasp);
        assert!(
            worst <= 0.005,
            "{arm:?}: {:.1} mm off the line",
            worst * 1e3
        );
        assert!(end <= 0.005, "{arm:?}: ends {:.1} mm off", end * 1e3);
    }
}

/// A free body standing on the table at (x, y).
fn test_object(name: &str, geom: Element, half_height: f64, x: f64, y: f64) -> Element {
    Element::new("body")
        .attr("name", name)
        .attr_vec("pos", &[x, y, TABLE.top_z + half_height])
        .child(Element::new("freejoint"))
        .child(geom.attr("name", name))
}

/// Grasps `object` top-down at height `grasp_z`, lifts it 15 cm and holds it 2 s. Returns
/// (rise of the object, its slip relative to the grip site during the hold), metres.
fn lift_and_hold(
    world: &mut World,
    baxter: &Baxter,
    arm: Arm,
    object: &str,
    grasp: Pose,
) -> (f64, f64) {
    let chain = ArmChain::baxter(arm);
    let solver = DampedLeastSquares::default();
    let rest = body_pose(world, object).translation.vector;
    let q_pre = solver
        .solve(&chain, &backed_off(&grasp, 0.12), &home(arm))
        .unwrap();
    move_to(world, baxter, arm, q_pre);
    follow_line(world, baxter, arm, &grasp);
    baxter.command_gripper(world, arm, 0.0);
    baxter.wait(world, 0.6, |_| true).unwrap();
    let mut lifted = grasp;
    lifted.translation.vector.z += 0.15;
    follow_line(world, baxter, arm, &lifted);
    let offset = |w: &World| {
        let grip = baxter.grip_pose(w, arm);
        grip.inverse_transform_point(&body_pose(w, object).translation.vector.into())
    };
    let start = offset(world);
    let mut slip: f64 = 0.0;
    baxter
        .wait(world, 2.0, |w| {
            slip = slip.max((offset(w) - start).norm());
            true
        })
        .unwrap();
    let rise = body_pose(world, object).translation.vector.z - rest.z;
    (rise, slip)
}

#[test]
fn left_gripper_lifts_a_15_mm_bar_and_holds_it() {
    let half = 0.06;
    let bar = Element::new("geom")
        .attr("type", "box")
        .attr_vec("size", &[0.0075, 0.0075, half])
        .attr("mass", 0.08)
        .attr("rgba", "0.8 0.6 0.2 1");
    let (mut world, baxter) = robot_world(vec![test_object("bar", bar, half, 0.62, 0.12)]);
    baxter.wait(&mut world, 0.3, |_| true).unwrap();
    let grasp = top_down(
        Vector3::new(0.62, 0.12, TABLE.top_z + 2.0 * half - 0.02),
        0.0,
    );
    assert!(opening_range(Arm::Left).fits(0.015));
    let (rise, slip) = lift_and_hold(&mut world, &baxter, Arm::Left, "bar", grasp);
    assert!(rise >= 0.14, "bar rose {:.1} mm", rise * 1e3);
    assert!(
        slip <= 0.002,
        "bar slipped {:.2} mm in the hold",
        slip * 1e3
    );
}

#[test]
fn right_gripper_lifts_a_5_cm_cylinder_and_holds_it() {
    let half = 0.06;
    let can = Element::new("geom")
        .attr("type", "cylinder")
        .attr_vec("size", &[0.025, half])
        .attr("mass", 0.3)
        .attr("rgba", "0.2 0.5 0.8 1");
    let (mut world, baxter) = robot_world(vec![test_object("cylinder", can, half, 0.62, -0.12)]);
    baxter.wait(&mut world, 0.3, |_| true).unwrap();
    let grasp = top_down(
        Vector3::new(0.62, -0.12, TABLE.top_z + 2.0 * half - 0.025),
        0.0,
    );
    assert!(opening_range(Arm::Right).fits(0.05));
    let (rise, slip) = lift_and_hold(&mut world, &baxter, Arm::Right, "cylinder", grasp);
    assert!(rise >= 0.14, "cylinder rose {:.1} mm", rise * 1e3);
    assert!(
        slip <= 0.002,
        "cylinder slipped {:.2} mm in the hold",
        slip * 1e3
    );
}

#[test]
fn home_keeps_both_hands_off_the_table_and_out_of_the_way() {
    for arm in [Arm::Left, Arm::Right] {
        let p = ArmChain::baxter(arm)
            .fk(&home(arm), ArmFrame::Grip)
            .translation
            .vector;
        let beside = p.y.abs() > TABLE.centre_xy[1].abs() + TABLE.half_xy[1];
        let before = p.x < TABLE.centre_xy[0] - TABLE.half_xy[0];
        assert!(beside || before, "{arm:?} hand at {p:?}");
        assert!(p.z > TABLE.top_z + 0.1);
    }
}

#[test]
fn robot_cli_names_the_bad_argument() {
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_langgrasp"))
            .args(args)
            .output()
            .unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).to_string()
                + &String::from_utf8_lossy(&out.stderr),
        )
    };
    let (ok, text) = run(&["robot", "fk", "--arm", "left", "--joints", "0,0,0,0,0,0"]);
    assert!(!ok && text.contains("--joints takes 7"), "{text}");
    let (ok, text) = run(&["robot", "fk", "--arm", "left", "--joints", "0,0,0,-1,0,0,0"]);
    assert!(!ok && text.contains("left_e1"), "{text}");
    let (ok, text) = run(&[
        "robot",
        "ik",
        "--arm",
        "right",
        "--position",
        "0.6,-0.2,-0.1",
        "--quaternion",
        "0,0,2,0",
    ]);
    assert!(!ok && text.contains("unit quaternion"), "{text}");
    let (ok, text) = run(&[
        "robot",
        "ik",
        "--arm",
        "right",
        "--position",
        "0.6,-0.2,-0.1",
        "--quaternion",
        "0,0,1,0",
    ]);
    assert!(ok && text.contains("\"joints\""), "{text}");
}
