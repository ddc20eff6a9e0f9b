//! Forward kinematics and the grip-site Jacobian of one Baxter arm, built from the URDF.

use super::Arm;
use super::description::{JointKind, RobotDescription};
use crate::geometry::{Pose, Vector3};
use nalgebra::{SMatrix, Translation3, UnitQuaternion};

/// Revolute joints per arm.
pub const ARM_DOF: usize = 7;
/// Joint angles of one arm, s0 s1 e0 e1 w0 w1 w2, radians.
pub type ArmJoints = [f64; ARM_DOF];
/// The 6×7 Jacobian: rows vx vy vz wx wy wz in the base frame.
pub type Jacobian = SMatrix<f64, 6, ARM_DOF>;

/// The names of an arm's joints in URDF order, without the side prefix.
pub const JOINT_SUFFIXES: [&str; ARM_DOF] = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"];

/// Joint angles the arms rest at between motions: hands raised beside the table, out of the
/// camera's view, fingers open.
pub const HOME: [ArmJoints; 2] = [
    // left
    [0.75, -0.9, -0.6, 1.9, 0.4, 1.0, 0.0],
    // right
    [-0.75, -0.9, 0.6, 1.9, -0.4, 1.0, 0.0],
];

/// The home configuration of `arm`.
pub fn home(arm: Arm) -> ArmJoints {
    match arm {
        Arm::Left => HOME[0],
        Arm::Right => HOME[1],
    }
}

/// A frame on the arm that FK can report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmFrame {
    /// The URDF's `<arm>_hand` link.
    Hand,
    /// The grip site between the finger pads (the tool frame IK targets).
    Grip,
}

/// One link of the chain: its fixed offset from the previous link, then (maybe) a revolute joint.
#[derive(Clone, Debug, PartialEq)]
struct Segment {
    link: String,
    origin: Pose,
    joint: Option<(usize, Vector3)>,
}

/// What goes wrong building an arm chain from a description.
#[derive(Debug, thiserror::Error)]
#[error("the robot description has no usable {arm:?} arm: {why}")]
pub struct ChainError {
    arm: Arm,
    why: String,
}

/// The kinematic chain from `base` to one arm's grip site.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmChain {
    arm: Arm,
    segments: Vec<Segment>,
    hand_segment: usize,
    lower: ArmJoints,
    upper: ArmJoints,
    joint_names: Vec<String>,
}

impl ArmChain {
    /// The chain of `arm` in the committed Baxter.
    pub fn baxter(arm: Arm) -> ArmChain {
        ArmChain::from_description(RobotDescription::baxter(), arm)
            .expect("the committed Baxter URDF is checked by the test suite")
    }

    /// Builds the chain `base → <arm>_grip` from a description.
    pub fn from_description(d: &RobotDescription, arm: Arm) -> Result<ArmChain, ChainError> {
        let side = arm.name();
        let fail = |why: String| ChainError { arm, why };
        let tip = format!("{side}_grip");
        let joints = d
            .chain_to(&tip)
            .ok_or_else(|| fail(format!("no link `{tip}` reachable from `{}`", d.root)))?;
        let mut segments = Vec::new();
        let mut lower = [0.0; ARM_DOF];
        let mut upper = [0.0; ARM_DOF];
        let mut joint_names = Vec::new();
        for j in joints {
            let joint = match j.kind {
                JointKind::Fixed => None,
                JointKind::Revolute => {
                    let i = joint_names.len();
                    if i == ARM_DOF {
                        return Err(fail(format!("more than {ARM_DOF} revolute joints")));
                    }
                    lower[i] = j.lower;
                    upper[i] = j.upper;
                    joint_names.push(j.name.clone());
                    Some((i, j.axis))
                }
                JointKind::Prismatic => {
                    return Err(fail(format!("prismatic joint `{}` in the arm", j.name)));
                }
            };
            segments.push(Segment {
                link: j.child.clone(),
                origin: j.origin,
                joint,
            });
        }
        if joint_names.len() != ARM_DOF {
            return Err(fail(format!(
                "{} revolute joints, expected {ARM_DOF}",
                joint_names.len()
            )));
        }
        let hand = format!("{side}_hand");
        let hand_segment = segments
            .iter()
            .position(|s| s.link == hand)
            .ok_or_else(|| fail(format!("no link `{hand}` on the way to `{tip}`")))?;
        Ok(ArmChain {
            arm,
            segments,
            hand_segment,
            lower,
            upper,
            joint_names,
        })
    }

    /// Which arm.
    pub fn arm(&self) -> Arm {
        self.arm
    }

    /// Lower joint limits.
    pub fn lower(&self) -> &ArmJoints {
        &self.lower
    }

    /// Upper joint limits.
    pub fn upper(&self) -> &ArmJoints {
        &self.upper
    }

    /// The URDF joint names, s0 first.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Whether every angle lies within its limits.
    pub fn within_limits(&self, q: &ArmJoints) -> bool {
        (0..ARM_DOF).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }

    /// The first angle outside its limits, described with the joint's name and range.
    pub fn limit_violation(&self, q: &ArmJoints) -> Option<String> {
        (0..ARM_DOF)
            .find(|&i| !(self.lower[i]..=self.upper[i]).contains(&q[i]))
            .map(|i| {
                format!(
                    "{} = {} rad is outside its limits [{}, {}]",
                    self.joint_names[i], q[i], self.lower[i], self.upper[i]
                )
            })
    }

    /// Clamps every angle into its limits.
    pub fn clamp(&self, q: &mut ArmJoints) {
        for (v, (lo, hi)) in q.iter_mut().zip(self.lower.iter().zip(&self.upper)) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// The middle of each joint's range.
    pub fn mid_range(&self) -> ArmJoints {
        std::array::from_fn(|i| 0.5 * (self.lower[i] + self.upper[i]))
    }

    /// The pose of every link on the chain in the base frame, with the link names.
    pub fn link_poses(&self, q: &ArmJoints) -> Vec<(&str, Pose)> {
        let mut pose = Pose::identity();
        self.segments
            .iter()
            .map(|s| {
                pose *= s.origin;
                if let Some((i, axis)) = s.joint {
                    pose *= joint_rotation(axis, q[i]);
                }
                (s.link.as_str(), pose)
            })
            .collect()
    }

    /// The pose of `frame` in the base frame.
    pub fn fk(&self, q: &ArmJoints, frame: ArmFrame) -> Pose {
        let end = match frame {
            ArmFrame::Hand => self.hand_segment + 1,
            ArmFrame::Grip => self.segments.len(),
        };
        self.fk_segments(q, end)
    }

    /// The pose after the first `end` segments.
    fn fk_segments(&self, q: &ArmJoints, end: usize) -> Pose {
        let mut pose = Pose::identity();
        for s in &self.segments[..end] {
            pose *= s.origin;
            if let Some((i, axis)) = s.joint {
                pose *= joint_rotation(axis, q[i]);
            }
        }
        pose
    }

    fn first_joint_segment(&self) -> usize {
        self.segments
            .iter()
            .position(|s| s.joint.is_some())
            .expect("an arm chain has joints")
    }

    /// The grip-site pose and its Jacobian (linear velocity of the grip site, then angular
    /// velocity, per joint rate).
    pub fn grip_jacobian(&self, q: &ArmJoints) -> (Pose, Jacobian) {
        let mut pose = Pose::identity();
        let mut axes = [(Vector3::zeros(), Vector3::zeros()); ARM_DOF];
        for s in &self.segments {
            pose *= s.origin;
            if let Some((i, axis)) = s.joint {
                pose *= joint_rotation(axis, q[i]);
                axes[i] = (pose.rotation * axis, pose.translation.vector);
            }
        }
        let tip = pose.translation.vector;
        let mut j = Jacobian::zeros();
        for (i, (w, p)) in axes.iter().enumerate() {
            let v = w.cross(&(tip - p));
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(w);
        }
        (pose, j)
    }

    /// The origin of the s0 joint: on the first joint's axis, so it stays put whatever the
    /// angles (the point the arm's reach is measured from).
    pub fn shoulder(&self) -> Vector3 {
        self.fk_segments(&[0.0; ARM_DOF], self.first_joint_segment() + 1)
            .translation
            .vector
    }

    /// An upper bound on the distance from the shoulder to the grip site: the sum of the
    /// link offsets after s0.
    pub fn reach(&self) -> f64 {
        self.segments[self.first_joint_segment() + 1..]
            .iter()
            .map(|s| s.origin.translation.vector.norm())
            .sum()
    }
}

impl Arm {
    /// The URDF side prefix, `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Left => "left",
            Arm::Right => "right",
        }
    }
}

fn joint_rotation(axis: Vector3, angle: f64) -> Pose {
    Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), angle),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let chain = ArmChain::baxter(Arm::Right);
        let q = [0.3, -0.4, 0.5, 1.1, -0.2, 0.7, 0.4];
        let (p0, j) = chain.grip_jacobian(&q);
        let h = 1e-7;
        for i in 0..ARM_DOF {
            let mut qh = q;
            qh[i] += h;
            let p1 = chain.fk(&qh, ArmFrame::Grip);
            let v = (p1.translation.vector - p0.translation.vector) / h;
            let w = (p1.rotation * p0.rotation.inverse()).scaled_axis() / h;
            let col = j.column(i);
            assert!(
                (v - col.fixed_rows::<3>(0)).norm() < 1e-5,
                "joint {i} linear"
            );
            assert!(
                (w - col.fixed_rows::<3>(3)).norm() < 1e-5,
                "joint {i} angular"
            );
        }
    }

    #[test]
    fn arms_mirror_each_other_about_the_xz_plane() {
        let q = [0.2, -0.5, 0.3, 1.0, 0.1, 0.6, -0.3];
        let mirrored = [-0.2, -0.5, -0.3, 1.0, -0.1, 0.6, 0.3];
        let r = ArmChain::baxter(Arm::Right).fk(&q, ArmFrame::Hand);
        let l = ArmChain::baxter(Arm::Left).fk(&mirrored, ArmFrame::Hand);
        let (rt, lt) = (r.translation.vector, l.translation.vector);
        // 0.7854 is not exactly π/4 in the published mounts, hence the loose bound.
        assert!(
            (rt.x - lt.x).abs() < 1e-4 && (rt.y + lt.y).abs() < 1e-4 && (rt.z - lt.z).abs() < 1e-4
        );
    }
}
