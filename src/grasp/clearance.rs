//! Whether a gripper can move along its approach without hitting anything the robot knows of:
//! the table (as measured in the depth, `perception::table`), the points the depth camera sees and the surfaces of
//! the other objects as perception completes them (a glass body, an opaque one's far side), less
//! those of the target itself.

use super::PRE_GRASP_M;
use crate::geometry::{Pose, Vector3, backproject_pixel, inside_box};
use crate::perception::pose::crops::TABLE_BAND_M;
use crate::perception::stages::{Estimate, Observation};
use crate::robot::description::Primitive;
use crate::robot::grip::backed_off;
use crate::robot::{ArmChain, ArmJoints, RobotDescription};
use crate::sim::TABLE;

/// Depth pixels are sampled on this grid for the obstacle cloud.
pub const CLOUD_STRIDE: u32 = 3;
/// The target's own points: within its estimated box grown by this much, metres.
pub const TARGET_MARGIN_M: f64 = 0.015;
/// Finger tips must stay this far above the table at the grasp, metres.
pub const TABLE_CLEARANCE_M: f64 = 0.004;
/// Boxes of the gripper are grown by this much when checking, metres.
pub const GRIPPER_MARGIN_M: f64 = 0.004;
/// Steps along the approach at which the gripper is checked, metres.
pub const SWEEP_STEP_M: f64 = 0.01;

/// An axis-aligned box in the grip frame: (min, max) corners.
type GripBox = ([f64; 3], [f64; 3]);

/// The gripper's solid parts in the grip frame (z approaching, y closing), open to `opening`:
/// two fingers (1.7 cm wide, 7.5 cm long, tips 1.5 cm past the grip site) and the gripper
/// base.
fn gripper_boxes(opening: f64) -> [GripBox; 3] {
    let half = opening / 2.0;
    let finger = |sign: f64| -> GripBox {
        let (a, b) = (sign * half, sign * (half + 0.011));
        ([-0.0087, a.min(b), -0.06], [0.0087, a.max(b), 0.015])
    };
    [
        finger(1.0),
        finger(-1.0),
        ([-0.025, -0.055, -0.10], [0.025, 0.055, -0.06]),
    ]
}

/// What the depth camera shows of the cell: the table and what stands on it, in the world frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Obstacles {
    /// The table top's height as measured, metres.
    pub table_z: f64,
    /// Every point but the target's own (outside its estimated box): what the gripper must
    /// miss on its way in, since it closes on the target.
    pub others: Vec<Vector3>,
    /// Every point: what the arm must miss from home to above the pre-grasp, the target
    /// included (knocking it over on the way is as much a failure as hitting a neighbour).
    pub all: Vec<Vector3>,
}

/// Points on the surface of an estimated object are this far apart, metres (less than a
/// finger's width, so that no finger passes between them).
pub const SURFACE_STEP_M: f64 = 0.008;

/// The depth points that could be in the way, and points on the surfaces of `others` (the
/// frame's other objects as perception completes them: what the depth camera does not see of
/// them), split by the target's estimated box (with no target, both sets are every point).
pub fn obstacle_cloud(
    obs: &Observation,
    target: Option<&Estimate>,
    others: &[Estimate],
) -> Obstacles {
    let k = &obs.intrinsics;
    let table_z = obs.table_z();
    let mut all = Vec::new();
    for v in (0..k.height).step_by(CLOUD_STRIDE as usize) {
        for u in (0..k.width).step_by(CLOUD_STRIDE as usize) {
            let Some(p) = backproject_pixel(k, obs.depth_m, u, v) else {
                continue;
            };
            let p = obs.camera.to_world(&p).coords;
            if p.z >= table_z + TABLE_BAND_M {
                all.push(p);
            }
        }
    }
    all.extend(others.iter().flat_map(cylinder_surface));
    let others = all
        .iter()
        .copied()
        .filter(|p| !target.is_some_and(|e| inside_box(&e.pose, &e.size, p, TARGET_MARGIN_M)))
        .collect();
    Obstacles {
        table_z,
        others,
        all,
    }
}

/// Points [`SURFACE_STEP_M`] apart over the side and top of the upright cylinder that fills
/// `e`'s box about its canonical y axis, in the world.
fn cylinder_surface(e: &Estimate) -> Vec<Vector3> {
    let (radius, half_height) = (e.size[0].max(e.size[2]) / 2.0, e.size[1] / 2.0);
    let rings = (2.0 * half_height / SURFACE_STEP_M).ceil().max(1.0) as usize;
    let around = |r: f64| (std::f64::consts::TAU * r / SURFACE_STEP_M).ceil().max(3.0) as usize;
    let mut local = Vec::new();
    let mut circle = |r: f64, y: f64| {
        let n = around(r);
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            local.push(Vector3::new(r * a.cos(), y, r * a.sin()));
        }
    };
    for j in 0..=rings {
        circle(
            radius,
            -half_height + 2.0 * half_height * j as f64 / rings as f64,
        );
    }
    let discs = (radius / SURFACE_STEP_M).floor() as usize;
    for j in 0..discs {
        circle(radius * j as f64 / discs as f64, half_height);
    }
    local
        .into_iter()
        .map(|p| e.pose.transform_point(&p.into()).coords)
        .collect()
}

/// Why an approach is not clear.
#[derive(Clone, Debug, PartialEq)]
pub enum Blocked {
    /// The finger tips would go into the table.
    Table,
    /// Depth points lie in the gripper's way, this far before the grasp (metres).
    Points {
        /// Distance before the grasp where the first hit is.
        at_m: f64,
    },
}

/// Checks the gripper, open to `opening`, from the pre-grasp to `grasp` against the table top at
/// `table_z` and `cloud`.
pub fn approach_clear(
    grasp: &Pose,
    opening: f64,
    table_z: f64,
    cloud: &[Vector3],
) -> Result<(), Blocked> {
    let boxes = gripper_boxes(opening);
    if fingertip_height(grasp, &boxes) < table_z + TABLE_CLEARANCE_M {
        return Err(Blocked::Table);
    }
    let pre = backed_off(grasp, PRE_GRASP_M);
    sweep_clear(&pre, grasp, opening, cloud)
}

/// Checks the gripper, open to `opening`, moving in a straight line from `from` to `to`
/// (orientation of `to`) against `cloud`; a hit reports its distance before `to`.
pub fn sweep_clear(from: &Pose, to: &Pose, opening: f64, cloud: &[Vector3]) -> Result<(), Blocked> {
    let boxes = gripper_boxes(opening);
    let line = to.translation.vector - from.translation.vector;
    let length = line.norm();
    let steps = (length / SWEEP_STEP_M).ceil().max(1.0) as usize;
    for s in 0..=steps {
        let back = length * s as f64 / steps as f64;
        let mut pose = *to;
        if length > 0.0 {
            pose.translation.vector -= line / length * back;
        }
        if gripper_hits(&pose, &boxes, GRIPPER_MARGIN_M, cloud) {
            return Err(Blocked::Points { at_m: back });
        }
    }
    Ok(())
}

/// Arm links are grown by this much when checked against the cloud, metres.
pub const LINK_MARGIN_M: f64 = 0.01;
/// The open gripper is grown by this much when checked along a joint-space motion (the servos
/// follow a fast transit to within a centimetre or so), metres.
pub const PATH_GRIPPER_MARGIN_M: f64 = 0.01;
/// Joint-space motions are checked at configurations this far apart (the largest joint's
/// change, radians): the hand moves at most about 4 cm between two checks.
pub const PATH_STEP_RAD: f64 = 0.04;

/// Checks the arm along a joint path — piecewise linear through `waypoints` — against the
/// table top at `table_z` and `cloud`: its links (their URDF collision shapes, grown by [`LINK_MARGIN_M`]) and
/// the gripper with its fingers open to `opening` (grown by [`GRIPPER_MARGIN_M`]).
pub fn arm_path_clear(
    chain: &ArmChain,
    waypoints: &[ArmJoints],
    opening: f64,
    table_z: f64,
    cloud: &[Vector3],
) -> Result<(), String> {
    if waypoints.is_empty() {
        return Ok(());
    }
    let description = RobotDescription::baxter();
    let boxes = gripper_boxes(opening);
    for q in &sample_path(waypoints, PATH_STEP_RAD) {
        for (link, pose) in chain.link_poses(q) {
            let Some(spec) = description.link(link) else {
                continue;
            };
            for shape in &spec.collisions {
                let frame = pose * shape.origin;
                if over_table(&frame.translation.vector)
                    && lowest_point(&shape.primitive, &frame) < table_z + TABLE_CLEARANCE_M
                {
                    return Err(format!("the {link} would touch the table"));
                }
                let inverse = frame.inverse();
                let (centre, reach2) = (
                    frame.translation.vector,
                    shape_reach(&shape.primitive).powi(2),
                );
                if cloud.iter().any(|p| {
                    (p - centre).norm_squared() <= reach2
                        && inside_shape(
                            &shape.primitive,
                            &inverse.transform_point(&(*p).into()).coords,
                        )
                }) {
                    return Err(format!("the {link} would pass through seen points"));
                }
            }
        }
        let grip = chain.fk(q, crate::robot::ArmFrame::Grip);
        if over_table(&grip.translation.vector)
            && fingertip_height(&grip, &boxes) < table_z + TABLE_CLEARANCE_M
        {
            return Err("the fingers would touch the table".into());
        }
        if gripper_hits(&grip, &boxes, PATH_GRIPPER_MARGIN_M, cloud) {
            return Err("the fingers would pass through seen points".into());
        }
    }
    Ok(())
}

/// The farthest any point of the boxes grown by `margin` lies from the grip site, with a hair
/// to spare for rounding.
fn boxes_reach(boxes: &[GripBox], margin: f64) -> f64 {
    let far = |lo: f64, hi: f64| (lo - margin).abs().max((hi + margin).abs());
    boxes
        .iter()
        .map(|(lo, hi)| {
            (0..3)
                .map(|i| far(lo[i], hi[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
        + 1e-6
}

/// Whether any cloud point lies in the gripper's boxes, grown by `margin`, at `pose`.
fn gripper_hits(pose: &Pose, boxes: &[GripBox], margin: f64, cloud: &[Vector3]) -> bool {
    let inverse = pose.inverse();
    let (centre, reach2) = (pose.translation.vector, boxes_reach(boxes, margin).powi(2));
    cloud.iter().any(|p| {
        // Farther than any grown box reaches: no need to look closer.
        if (p - centre).norm_squared() > reach2 {
            return false;
        }
        let q = inverse.transform_point(&(*p).into());
        boxes
            .iter()
            .any(|(lo, hi)| (0..3).all(|i| q[i] >= lo[i] - margin && q[i] <= hi[i] + margin))
    })
}

/// Whether a point is above the table's top (within its outline, with a hand's width to spare).
fn over_table(p: &Vector3) -> bool {
    (p.x - TABLE.centre_xy[0]).abs() <= TABLE.half_xy[0] + 0.1
        && (p.y - TABLE.centre_xy[1]).abs() <= TABLE.half_xy[1] + 0.1
}

/// The lowest point of a collision primitive placed at `frame`.
fn lowest_point(p: &Primitive, frame: &Pose) -> f64 {
    let centre = frame.translation.vector;
    match *p {
        Primitive::Sphere(r) => centre.z - r,
        Primitive::Box(size) => (0..8)
            .map(|c| {
                let corner = Vector3::new(
                    if c & 1 == 0 { -0.5 } else { 0.5 } * size[0],
                    if c & 2 == 0 { -0.5 } else { 0.5 } * size[1],
                    if c & 4 == 0 { -0.5 } else { 0.5 } * size[2],
                );
                frame.transform_point(&corner.into()).z
            })
            .fold(f64::INFINITY, f64::min),
        Primitive::Cylinder { radius, length } => {
            let axis = frame.rotation * Vector3::z();
            // The rim's lowest point at each end: the radius along the steepest descent
            // across the axis.
            let across = (1.0 - axis.z * axis.z).max(0.0).sqrt() * radius;
            centre.z - (axis.z.abs() * length / 2.0) - across
        }
    }
}

/// Configurations along a piecewise-linear joint path, no two consecutive ones more than `step`
/// apart in any joint.
fn sample_path(waypoints: &[ArmJoints], step: f64) -> Vec<ArmJoints> {
    let mut out = vec![waypoints[0]];
    for pair in waypoints.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let largest = (0..a.len())
            .map(|i| (b[i] - a[i]).abs())
            .fold(0.0, f64::max);
        let n = (largest / step).ceil().max(1.0) as usize;
        out.extend((1..=n).map(|k| {
            let t = k as f64 / n as f64;
            std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
        }));
    }
    out
}

/// The farthest a point [`inside_shape`] can lie from the shape's origin, with a hair to spare.
fn shape_reach(p: &Primitive) -> f64 {
    let m = LINK_MARGIN_M;
    let r = match *p {
        Primitive::Box(size) => size
            .iter()
            .map(|s| (s / 2.0 + m).powi(2))
            .sum::<f64>()
            .sqrt(),
        Primitive::Cylinder { radius, length } => {
            ((radius + m).powi(2) + (length / 2.0 + m).powi(2)).sqrt()
        }
        Primitive::Sphere(r) => r + m,
    };
    r + 1e-6
}

/// Whether `q`, in the shape's frame, lies inside the primitive grown by [`LINK_MARGIN_M`].
fn inside_shape(p: &Primitive, q: &Vector3) -> bool {
    let m = LINK_MARGIN_M;
    match *p {
        Primitive::Box(size) => (0..3).all(|i| q[i].abs() <= size[i] / 2.0 + m),
        Primitive::Cylinder { radius, length } => {
            q.z.abs() <= length / 2.0 + m && q.x * q.x + q.y * q.y <= (radius + m).powi(2)
        }
        Primitive::Sphere(r) => q.norm() <= r + m,
    }
}

/// The lowest point of the gripper's boxes at `pose`.
fn fingertip_height(pose: &Pose, boxes: &[GripBox]) -> f64 {
    let mut lowest = f64::INFINITY;
    for (lo, hi) in boxes {
        for corner in 0..8 {
            let c = Vector3::new(
                if corner & 1 == 0 { lo[0] } else { hi[0] },
                if corner & 2 == 0 { lo[1] } else { hi[1] },
                if corner & 4 == 0 { lo[2] } else { hi[2] },
            );
            lowest = lowest.min(pose.transform_point(&c.into()).z);
        }
    }
    lowest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::grip::top_down;

    #[test]
    fn a_point_between_the_fingers_is_clear_and_one_under_a_finger_is_not() {
        let grasp = top_down(Vector3::new(0.6, 0.0, TABLE.top_z + 0.05), 0.0);
        // Between the pads (the target's place).
        assert!(
            approach_clear(
                &grasp,
                0.025,
                TABLE.top_z,
                &[Vector3::new(0.6, 0.0, TABLE.top_z + 0.05)]
            )
            .is_ok()
        );
        // Under the +y finger, 4 cm above the grasp: the finger sweeps through it.
        let p = Vector3::new(0.6, 0.018, TABLE.top_z + 0.09);
        assert!(matches!(
            approach_clear(&grasp, 0.025, TABLE.top_z, &[p]),
            Err(Blocked::Points { .. })
        ));
    }

    #[test]
    fn an_object_the_depth_camera_sees_through_blocks_a_finger_that_would_enter_it() {
        let (depth, rgb) = (vec![0.0f32; 640 * 480], vec![0u8; 640 * 480 * 3]);
        let camera = crate::geometry::CameraPose::looking_at(
            crate::geometry::Point3::new(0.2, 0.1, 0.35),
            crate::geometry::Point3::new(0.75, 0.0, TABLE.top_z),
        );
        let obs = Observation {
            rgb: &rgb,
            depth_m: &depth,
            intrinsics: crate::geometry::Intrinsics::D415_640X480,
            camera,
            instruction: "",
            table: Some(crate::perception::table::MeasuredTable::level(
                &camera,
                TABLE.top_z,
            )),
        };
        // A glass bottle 6 cm across standing 4 cm to the +y side of the target's centre: the
        // +y finger's path runs 1–3 cm from that centre, into the bottle.
        let glass = Estimate {
            category: crate::objects::Category::Bottle,
            pose: Pose::from_parts(
                nalgebra::Translation3::new(0.6, 0.04, TABLE.top_z + 0.10),
                nalgebra::UnitQuaternion::from_axis_angle(
                    &Vector3::x_axis(),
                    std::f64::consts::FRAC_PI_2,
                ),
            ),
            size: [0.06, 0.20, 0.06],
        };
        let grasp = top_down(Vector3::new(0.6, 0.0, TABLE.top_z + 0.05), 0.0);
        let unseen = obstacle_cloud(&obs, None, &[]);
        assert!(unseen.all.is_empty());
        assert!(approach_clear(&grasp, 0.025, TABLE.top_z, &unseen.others).is_ok());
        let placed = obstacle_cloud(&obs, None, std::slice::from_ref(&glass));
        assert!(matches!(
            approach_clear(&grasp, 0.025, TABLE.top_z, &placed.others),
            Err(Blocked::Points { .. })
        ));
        // The points are on the bottle's side or top, nowhere else.
        for p in &placed.all {
            let r = ((p.x - 0.6).powi(2) + (p.y - 0.04).powi(2)).sqrt();
            let on_side = (r - 0.03).abs() < 1e-9 && p.z <= TABLE.top_z + 0.2 + 1e-9;
            let on_top = r <= 0.03 + 1e-9 && (p.z - TABLE.top_z - 0.2).abs() < 1e-9;
            assert!(on_side || on_top, "{p:?}");
        }
    }

    #[test]
    fn fingers_may_not_reach_into_the_table() {
        let grasp = top_down(Vector3::new(0.6, 0.0, TABLE.top_z + 0.01), 0.0);
        assert_eq!(
            approach_clear(&grasp, 0.025, TABLE.top_z, &[]),
            Err(Blocked::Table)
        );
    }
}
