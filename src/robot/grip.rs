//! The grip frame's convention, in one place: z is the approach direction (out of the palm,
//! along the fingers), y the direction the fingers close along, x = y × z.

use crate::geometry::{Matrix3, Pose, Vector3};
use nalgebra::{Rotation3, Translation3, UnitQuaternion};

/// A grip frame at `position` approaching along `approach` with the fingers closing along
/// `closing` (made orthogonal to the approach).
pub fn grip_pose(position: Vector3, approach: Vector3, closing: Vector3) -> Pose {
    let z = approach.normalize();
    let y = (closing - z * closing.dot(&z)).normalize();
    let x = y.cross(&z);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Pose::from_parts(
        Translation3::from(position),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// A top-down grip at `position`: approaching straight down, fingers closing along the
/// horizontal direction at angle `yaw` from the base's y axis.
pub fn top_down(position: Vector3, yaw: f64) -> Pose {
    let closing = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    grip_pose(position, -Vector3::z(), closing)
}

/// A side grip at `position`: approaching horizontally along heading `heading` (radians from
/// the base's x axis), fingers closing horizontally.
pub fn side(position: Vector3, heading: f64) -> Pose {
    let approach = Vector3::new(heading.cos(), heading.sin(), 0.0);
    grip_pose(position, approach, Vector3::z().cross(&approach))
}

/// The approach direction of a grip pose.
pub fn approach_of(pose: &Pose) -> Vector3 {
    pose.rotation * Vector3::z()
}

/// The closing direction of a grip pose.
pub fn closing_of(pose: &Pose) -> Vector3 {
    pose.rotation * Vector3::y()
}

/// `pose` moved `distance` metres back along its approach direction (a pre-grasp).
pub fn backed_off(pose: &Pose, distance: f64) -> Pose {
    let mut p = *pose;
    p.translation.vector -= approach_of(pose) * distance;
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_down_points_down_and_closes_along_y_at_zero_yaw() {
        let p = top_down(Vector3::new(0.6, 0.0, -0.1), 0.0);
        assert!((approach_of(&p) + Vector3::z()).norm() < 1e-12);
        assert!((closing_of(&p) - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn side_grip_closes_horizontally() {
        let p = side(Vector3::zeros(), 0.3);
        assert!(approach_of(&p).z.abs() < 1e-12 && closing_of(&p).z.abs() < 1e-12);
        assert!(approach_of(&p).dot(&closing_of(&p)).abs() < 1e-12);
        let back = backed_off(&p, 0.1);
        assert!((back.translation.vector + approach_of(&p) * 0.1).norm() < 1e-12);
    }
}
