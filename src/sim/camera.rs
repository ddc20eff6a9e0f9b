//! The RealSense D415 on Baxter's base: one definition of where it is and what it sees.

use super::mjcf::Element;
use crate::geometry::{CameraPose, Intrinsics, Point3};

/// The MJCF name of the benchmark camera.
pub const D415_CAMERA_NAME: &str = "d415";

/// Nominal D415 position in the base frame: on a mast at the front of the base, above the
/// arms' mounts, so that the table's near half is in view below the grippers' work space.
pub const D415_EYE: [f64; 3] = [0.12, 0.0, 0.55];
/// The point on the table the D415's optical axis passes through.
pub const D415_TARGET: [f64; 3] = [0.75, 0.0, -0.19];

/// A camera as the world has it: the pose it really renders from, and the pose the robot's
/// calibration says it has (perception and planning use only the latter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraRig {
    /// Intrinsics of the colour and (aligned) depth stream.
    pub intrinsics: Intrinsics,
    /// The true pose in the world.
    pub actual: CameraPose,
    /// The calibrated pose.
    pub calibrated: CameraPose,
}

impl CameraRig {
    /// The D415 at its nominal mount, perfectly calibrated.
    pub fn d415_on_base() -> CameraRig {
        let pose = CameraPose::looking_at(Point3::from(D415_EYE), Point3::from(D415_TARGET));
        CameraRig {
            intrinsics: Intrinsics::D415_640X480,
            actual: pose,
            calibrated: pose,
        }
    }

    /// The MJCF `<camera>` at the true pose.
    pub fn mjcf_element(&self) -> Element {
        let q = self.actual.mujoco_orientation();
        let t = self.actual.world_from_camera.translation.vector;
        Element::new("camera")
            .attr("name", D415_CAMERA_NAME)
            .attr_vec("pos", &[t.x, t.y, t.z])
            .attr_vec("quat", &[q.w, q.i, q.j, q.k])
            // MuJoCo takes fovy in degrees whatever the compiler's angle unit.
            .attr("fovy", self.intrinsics.fovy_degrees())
    }
}
