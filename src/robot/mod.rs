//! Baxter as the paper set it up: the URDF description, arm kinematics and inverse kinematics,
//! Cartesian paths, the MuJoCo model with its actuators, and the two grippers.

pub mod control;
pub mod description;
pub mod grip;
pub mod ik;
pub mod kinematics;
pub mod mjcf;
pub mod path;
pub mod reach;

pub use control::Baxter;
pub use description::RobotDescription;
pub use ik::{DampedLeastSquares, IkError, IkSolver};
pub use kinematics::{ARM_DOF, ArmChain, ArmFrame, ArmJoints, HOME, home};
pub use mjcf::add_baxter;
pub use path::{JointTrajectory, PathError, solve_path, straight_line};

/// Which of Baxter's arms (and so which gripper).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Arm {
    /// Left arm: the narrow gripper.
    Left,
    /// Right arm: the wide gripper.
    Right,
}

/// Range of distances between the finger pads a gripper can close on, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpeningRange {
    /// Fully closed.
    pub min: f64,
    /// Fully open.
    pub max: f64,
}

impl OpeningRange {
    /// Whether a feature `width` metres wide fits between the open fingers and is pinched when
    /// they close (it must be wider than the closed opening).
    pub fn fits(&self, width: f64) -> bool {
        width > self.min + GRIP_SQUEEZE_M && width < self.max - GRIP_CLEARANCE_M
    }
}

/// The fingers must close at least this far past the feature to squeeze it.
pub const GRIP_SQUEEZE_M: f64 = 0.002;
/// The open fingers must clear the feature by this much to slide over it.
pub const GRIP_CLEARANCE_M: f64 = 0.004;

/// The opening range of each gripper in the paper's set-up (left 0–2.5 cm, right 2–6 cm), read
/// from the URDF's finger joints: each finger frame sits on its pad's inner face, so the opening
/// is twice the finger's offset from the centre.
pub fn opening_range(arm: Arm) -> OpeningRange {
    let finger = finger_joint(arm);
    let offset = finger.origin.translation.vector.y.abs();
    OpeningRange {
        min: 2.0 * (offset + finger.lower),
        max: 2.0 * (offset + finger.upper),
    }
}

/// The URDF joint of one of `arm`'s two (mirrored) fingers.
pub fn finger_joint(arm: Arm) -> &'static description::JointSpec {
    let name = format!("{}_gripper_l_finger", arm.name());
    RobotDescription::baxter()
        .joint(&name)
        .expect("the committed Baxter URDF has both grippers' fingers")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urdf_fingers_give_the_papers_opening_ranges() {
        assert_eq!(
            opening_range(Arm::Left),
            OpeningRange {
                min: 0.0,
                max: 0.025
            }
        );
        assert_eq!(
            opening_range(Arm::Right),
            OpeningRange {
                min: 0.02,
                max: 0.06
            }
        );
    }
}
