//! Geometry every stage shares: rigid transforms, the camera model and back-projection.
//!
//! Conventions (DESIGN.md): metres and radians; the world frame is Baxter's `base`
//! (x forward, y left, z up); camera frames are OpenCV's (x right, y down, z forward).

mod camera;
mod points;

pub use camera::{CameraPose, Intrinsics, mujoco_camera_to_opencv};
pub use points::{
    PixelRect, backproject, backproject_indexed, backproject_pixel, in_largest_cluster,
    largest_cluster,
};

/// A rigid transform (rotation + translation) in double precision.
pub type Pose = nalgebra::Isometry3<f64>;
/// A point in 3D.
pub type Point3 = nalgebra::Point3<f64>;
/// A 3D vector.
pub type Vector3 = nalgebra::Vector3<f64>;
/// A 3×3 rotation matrix.
pub type Matrix3 = nalgebra::Matrix3<f64>;

/// Whether point `p` lies inside the box of extents `size` at `pose` (frame from the box's
/// centred frame), grown by `margin` on every side.
pub fn inside_box(pose: &Pose, size: &[f64; 3], p: &Vector3, margin: f64) -> bool {
    let local = pose.inverse_transform_point(&(*p).into());
    (0..3).all(|i| local[i].abs() <= size[i] / 2.0 + margin)
}

/// A pose as JSON files write it: position in metres and a unit quaternion (w, x, y, z).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseRecord {
    /// Translation, metres.
    pub position: [f64; 3],
    /// Rotation as a unit quaternion, scalar first.
    pub quaternion_wxyz: [f64; 4],
}

impl From<&Pose> for PoseRecord {
    fn from(p: &Pose) -> PoseRecord {
        let t = p.translation.vector;
        let q = p.rotation;
        PoseRecord {
            position: [t.x, t.y, t.z],
            quaternion_wxyz: [q.w, q.i, q.j, q.k],
        }
    }
}

impl From<&PoseRecord> for Pose {
    fn from(r: &PoseRecord) -> Pose {
        let [w, x, y, z] = r.quaternion_wxyz;
        Pose::from_parts(
            nalgebra::Translation3::new(r.position[0], r.position[1], r.position[2]),
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
        )
    }
}
