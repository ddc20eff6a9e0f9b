//! Baxter in MuJoCo: the body tree is written from the URDF description (the one source of the
//! kinematics); this file adds what URDF cannot say — servos, gravity compensation, armature,
//! and the finger pads' contact settings.

use super::description::{JointKind, LinkSpec, Primitive, RobotDescription, Shape};
use super::kinematics::{ARM_DOF, JOINT_SUFFIXES};
use super::{Arm, finger_joint};
use crate::geometry::{Matrix3, Pose};
use crate::sim::mjcf::Element;
use crate::sim::{ROBOT_VISUAL_GROUP, WorldBuilder};

/// Position-servo stiffness of the arm joints s0…w2, N·m/rad. Gravity is compensated, so the
/// servos only carry the motion and the payload.
pub const ARM_KP: [f64; ARM_DOF] = [1500.0, 1500.0, 800.0, 800.0, 250.0, 250.0, 120.0];
/// Servo damping of the arm joints, N·m·s/rad (near critical with [`ARM_ARMATURE`] added).
pub const ARM_KV: [f64; ARM_DOF] = [120.0, 120.0, 60.0, 60.0, 12.0, 12.0, 6.0];
/// Reflected rotor inertia of the arm joints, kg·m² (Baxter's series-elastic gearboxes).
pub const ARM_ARMATURE: [f64; ARM_DOF] = [0.3, 0.3, 0.15, 0.15, 0.05, 0.05, 0.03];
/// Finger servo stiffness, N/m: the 20 N effort limit is reached 5 mm short of the target.
pub const FINGER_KP: f64 = 4000.0;
/// Finger servo damping, N·s/m.
pub const FINGER_KV: f64 = 40.0;
/// Reflected mass of the finger drive, kg.
pub const FINGER_ARMATURE: f64 = 0.1;
/// Finger pads: rubber-like sliding, torsional and rolling friction.
pub const PAD_FRICTION: [f64; 3] = [1.5, 0.02, 0.01];
/// Pad contacts are stiffer than the default (time constant at 2 time steps, critical damping).
pub const PAD_SOLREF: [f64; 2] = [0.004, 1.0];
/// Pad contact impedance.
pub const PAD_SOLIMP: [f64; 5] = [0.95, 0.99, 0.001, 0.5, 2.0];
/// Pad contacts take the pads' parameters whatever they touch (MuJoCo's geom priority), so that
/// thin walls do not go soft under the squeeze.
pub const PAD_PRIORITY: u32 = 1;
/// Pads resist twisting as well as sliding (torsional friction).
pub const PAD_CONDIM: u32 = 6;
/// Robot geoms collide with the world (table, objects) but not with each other: contype 2
/// never matches conaffinity 1 between two robot geoms.
const ROBOT_CONTYPE: u32 = 2;
const ROBOT_CONAFFINITY: u32 = 1;

/// MuJoCo name of the actuator driving URDF joint `joint` (the same name).
pub fn actuator_name(joint: &str) -> &str {
    joint
}

/// The URDF (and MuJoCo) name of `arm`'s joint `index` (0 = s0).
pub fn arm_joint_name(arm: Arm, index: usize) -> String {
    format!("{}_{}", arm.name(), JOINT_SUFFIXES[index])
}

/// The names of `arm`'s two finger joints.
pub fn finger_joint_names(arm: Arm) -> [String; 2] {
    [
        format!("{}_gripper_l_finger", arm.name()),
        format!("{}_gripper_r_finger", arm.name()),
    ]
}

/// The MuJoCo site at `arm`'s grip frame.
pub fn grip_site_name(arm: Arm) -> String {
    format!("{}_grip", arm.name())
}

/// Adds Baxter (bodies, grip sites, servos) to a world.
pub fn add_baxter(builder: &mut WorldBuilder) {
    let d = RobotDescription::baxter();
    builder.add_body(body_tree(d, &d.root, &Pose::identity()));
    for arm in [Arm::Left, Arm::Right] {
        for i in 0..ARM_DOF {
            let joint = d
                .joint(&arm_joint_name(arm, i))
                .expect("the committed URDF names every arm joint");
            builder.add_actuator(servo(&joint.name, ARM_KP[i], ARM_KV[i], joint.effort));
        }
        let effort = finger_joint(arm).effort;
        for name in finger_joint_names(arm) {
            builder.add_actuator(servo(&name, FINGER_KP, FINGER_KV, effort));
        }
    }
    for j in d.joints.iter() {
        if let Some(m) = &j.mimic {
            builder.add_equality(
                Element::new("joint")
                    .attr("name", format!("{}_mimic", j.name))
                    .attr("joint1", &j.name)
                    .attr("joint2", &m.joint)
                    .attr_vec("polycoef", &[m.offset, m.multiplier, 0.0, 0.0, 0.0])
                    .attr_vec("solref", &MIMIC_SOLREF),
            );
        }
    }
}

/// The mimic coupling is stiff (a gear train, not a spring).
const MIMIC_SOLREF: [f64; 2] = [0.004, 1.0];

fn servo(joint: &str, kp: f64, kv: f64, effort: f64) -> Element {
    Element::new("position")
        .attr("name", actuator_name(joint))
        .attr("joint", joint)
        .attr("kp", kp)
        .attr("kv", kv)
        .attr_vec("forcerange", &[-effort, effort])
}

/// The MuJoCo body of `link` (placed at `origin` in its parent) and, recursively, its children.
fn body_tree(d: &RobotDescription, link: &str, origin: &Pose) -> Element {
    let spec = d
        .link(link)
        .expect("joints name known links (checked on load)");
    let mut body = Element::new("body").attr("name", link);
    set_pose(&mut body, origin);
    body.set("gravcomp", 1);
    if let Some(j) = d
        .joints
        .iter()
        .find(|j| j.child == link)
        .and_then(joint_element)
    {
        body.push(j);
    }
    if let Some(inertial) = &spec.inertial {
        // MuJoCo's fullinertia cannot take a frame rotation: rotate the tensor into the link.
        let [ixx, ixy, ixz, iyy, iyz, izz] = inertial.inertia;
        let tensor = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let r = inertial.origin.rotation.to_rotation_matrix();
        let i = r.matrix() * tensor * r.matrix().transpose();
        let c = inertial.origin.translation.vector;
        body.push(
            Element::new("inertial")
                .attr_vec("pos", &[c.x, c.y, c.z])
                .attr("mass", inertial.mass)
                .attr_vec(
                    "fullinertia",
                    &[
                        i[(0, 0)],
                        i[(1, 1)],
                        i[(2, 2)],
                        i[(0, 1)],
                        i[(0, 2)],
                        i[(1, 2)],
                    ],
                ),
        );
    }
    for geom in link_geoms(spec) {
        body.push(geom);
    }
    if let Some(arm) = [Arm::Left, Arm::Right]
        .into_iter()
        .find(|&a| grip_site_name(a) == link)
    {
        body.push(
            Element::new("site")
                .attr("name", grip_site_name(arm))
                .attr("size", 0.005)
                .attr("group", 4),
        );
    }
    for child in d.child_joints(link) {
        body.push(body_tree(d, &child.child, &child.origin));
    }
    body
}

fn joint_element(j: &super::description::JointSpec) -> Option<Element> {
    let (kind, armature) = match j.kind {
        JointKind::Fixed => return None,
        JointKind::Revolute => {
            let i = JOINT_SUFFIXES
                .iter()
                .position(|s| j.name.ends_with(&format!("_{s}")))
                .unwrap_or(0);
            ("hinge", ARM_ARMATURE[i])
        }
        JointKind::Prismatic => ("slide", FINGER_ARMATURE),
    };
    Some(
        Element::new("joint")
            .attr("name", &j.name)
            .attr("type", kind)
            .attr_vec("axis", &[j.axis.x, j.axis.y, j.axis.z])
            .attr_vec("range", &[j.lower, j.upper])
            .attr("armature", armature),
    )
}

fn link_geoms(spec: &LinkSpec) -> Vec<Element> {
    let is_finger = spec.name.ends_with("_finger");
    let visuals = spec.visuals.iter().enumerate().map(|(i, s)| {
        let mut g = shape_geom(s)
            .attr("name", format!("{}_visual{i}", spec.name))
            .attr("group", ROBOT_VISUAL_GROUP)
            .attr("contype", 0)
            .attr("conaffinity", 0)
            .attr("mass", 0);
        if let Some(rgba) = s.rgba {
            g.set("rgba", crate::sim::mjcf::join(&rgba));
        }
        g
    });
    let collisions = spec.collisions.iter().enumerate().map(|(i, s)| {
        let mut g = shape_geom(s)
            .attr("name", format!("{}_collision{i}", spec.name))
            .attr("group", 3)
            .attr("contype", ROBOT_CONTYPE)
            .attr("conaffinity", ROBOT_CONAFFINITY)
            .attr("mass", 0)
            .attr("rgba", "0.5 0.5 0.5 0");
        if is_finger {
            g.set("friction", crate::sim::mjcf::join(&PAD_FRICTION));
            g.set("solref", crate::sim::mjcf::join(&PAD_SOLREF));
            g.set("solimp", crate::sim::mjcf::join(&PAD_SOLIMP));
            g.set("condim", PAD_CONDIM);
            g.set("priority", PAD_PRIORITY);
        }
        g
    });
    visuals.chain(collisions).collect()
}

fn shape_geom(s: &Shape) -> Element {
    let mut g = Element::new("geom");
    match s.primitive {
        Primitive::Box(size) => {
            g = g
                .attr("type", "box")
                .attr_vec("size", &[size[0] / 2.0, size[1] / 2.0, size[2] / 2.0]);
        }
        Primitive::Cylinder { radius, length } => {
            g = g
                .attr("type", "cylinder")
                .attr_vec("size", &[radius, length / 2.0]);
        }
        Primitive::Sphere(r) => {
            g = g.attr("type", "sphere").attr_vec("size", &[r]);
        }
    }
    set_pose(&mut g, &s.origin);
    g
}

fn set_pose(e: &mut Element, pose: &Pose) {
    let t = pose.translation.vector;
    let q = pose.rotation;
    e.set("pos", crate::sim::mjcf::join(&[t.x, t.y, t.z]));
    e.set("quat", crate::sim::mjcf::join(&[q.w, q.i, q.j, q.k]));
}
