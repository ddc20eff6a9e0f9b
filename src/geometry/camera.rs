//! The pinhole camera: intrinsics, the camera's pose, and the one MuJoCo ↔ OpenCV conversion.

use super::{Matrix3, Point3, Pose, Vector3};
use nalgebra::{Rotation3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// Below this |forward × z| (the sine of the angle between the view and world up) the view
/// counts as vertical in [`CameraPose::looking_at`].
const PARALLEL_TO_UP: f64 = 1e-9;

/// Pinhole intrinsics in OpenCV's convention (pixel (u, v) has its centre at integer u, v).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point, x.
    pub cx: f64,
    /// Principal point, y.
    pub cy: f64,
}

impl Intrinsics {
    /// RealSense D415 colour stream at 640×480 (fx = fy = 615 px), as DESIGN.md sets it.
    ///
    /// The principal point is the image centre: (W − 1)/2, (H − 1)/2 in the pixel-centre
    /// convention, which is where an OpenGL render's optical axis falls (DESIGN's 320, 240 rounded).
    pub const D415_640X480: Intrinsics = Intrinsics {
        width: 640,
        height: 480,
        fx: 615.0,
        fy: 615.0,
        cx: 319.5,
        cy: 239.5,
    };

    /// Vertical field of view in degrees (what MuJoCo's `fovy` takes).
    pub fn fovy_degrees(&self) -> f64 {
        (2.0 * (0.5 * self.height as f64 / self.fy).atan()).to_degrees()
    }

    /// The 3×3 matrix K.
    pub fn matrix(&self) -> Matrix3 {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Projects a point in the camera frame to pixel coordinates; `None` behind the camera.
    pub fn project(&self, p: &Point3) -> Option<(f64, f64)> {
        (p.z > 0.0).then(|| (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// The camera-frame point at pixel (u, v) with z-depth `z` metres.
    pub fn unproject(&self, u: f64, v: f64, z: f64) -> Point3 {
        Point3::new((u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z)
    }

    /// Unit direction, in the camera frame, of the ray through pixel (u, v).
    pub fn ray(&self, u: f64, v: f64) -> Vector3 {
        self.unproject(u, v, 1.0).coords.normalize()
    }
}

/// Where a camera is: `world_from_camera` maps OpenCV camera coordinates into the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    /// The camera's pose in the world frame (camera axes: x right, y down, z forward).
    pub world_from_camera: Pose,
}

impl CameraPose {
    /// A camera at `eye` whose optical axis passes through `target`, image x level with the world
    /// (a vertical view gets image x along world −y: the limit of a camera facing +x tilted there).
    pub fn looking_at(eye: Point3, target: Point3) -> CameraPose {
        let forward = (target - eye).normalize();
        // Image up is world up where it can be; looking straight up or down, it is the limit of
        // a camera that faces +x and tilts there (the far side of the table at the top).
        let across = forward.cross(&Vector3::z());
        let right = if across.norm() > PARALLEL_TO_UP {
            across.normalize()
        } else {
            forward
                .cross(&(-forward.z.signum() * Vector3::x()))
                .normalize()
        };
        let down = forward.cross(&right);
        let rotation =
            Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[right, down, forward]));
        CameraPose {
            world_from_camera: Pose::from_parts(
                Translation3::from(eye.coords),
                UnitQuaternion::from_rotation_matrix(&rotation),
            ),
        }
    }

    /// The camera centre in the world.
    pub fn position(&self) -> Point3 {
        Point3::from(self.world_from_camera.translation.vector)
    }

    /// A camera-frame point expressed in the world.
    pub fn to_world(&self, p: &Point3) -> Point3 {
        self.world_from_camera * p
    }

    /// A world point expressed in the camera frame.
    pub fn to_camera(&self, p: &Point3) -> Point3 {
        self.world_from_camera.inverse_transform_point(p)
    }

    /// The camera's orientation in MuJoCo's convention (looks down −z, y up), for MJCF.
    pub fn mujoco_orientation(&self) -> UnitQuaternion<f64> {
        self.world_from_camera.rotation * opencv_from_mujoco_camera()
    }
}

/// OpenCV camera axes from MuJoCo's camera axes: a half turn about x (y and z flip).
fn opencv_from_mujoco_camera() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

/// Converts a MuJoCo camera pose (`cam_xpos`, row-major `cam_xmat`) to an OpenCV [`CameraPose`].
///
/// This is the only place where the two camera conventions meet.
pub fn mujoco_camera_to_opencv(xpos: [f64; 3], xmat: [f64; 9]) -> CameraPose {
    let m = Matrix3::from_row_slice(&xmat);
    let world_from_mujoco =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    CameraPose {
        world_from_camera: Pose::from_parts(
            Translation3::new(xpos[0], xpos[1], xpos[2]),
            world_from_mujoco * opencv_from_mujoco_camera(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d415_fovy_is_about_42_6_degrees() {
        let fovy = Intrinsics::D415_640X480.fovy_degrees();
        assert!((fovy - 42.63).abs() < 0.01, "fovy {fovy}");
    }

    #[test]
    fn project_inverts_unproject() {
        let k = Intrinsics::D415_640X480;
        let p = k.unproject(100.25, 400.5, 0.83);
        let (u, v) = k.project(&p).unwrap();
        assert!((u - 100.25).abs() < 1e-9 && (v - 400.5).abs() < 1e-9);
    }

    #[test]
    fn looking_at_puts_target_on_optical_axis() {
        let cam = CameraPose::looking_at(Point3::new(0.1, 0.0, 0.5), Point3::new(0.8, 0.2, -0.2));
        let t = cam.to_camera(&Point3::new(0.8, 0.2, -0.2));
        assert!(t.x.abs() < 1e-12 && t.y.abs() < 1e-12 && t.z > 0.0);
        // image down points towards world −z for a camera looking down at a table
        let down = cam.world_from_camera.rotation * Vector3::y();
        assert!(down.z < 0.0);
    }

    #[test]
    fn looking_straight_down_or_up_gives_a_rotation_continuous_with_a_tilted_view() {
        let eye = Point3::new(0.6, 0.0, 1.2);
        for (target, tilted) in [
            (
                Point3::new(0.6, 0.0, 0.0),
                Point3::new(0.6 + 1e-4, 0.0, 0.0),
            ),
            (
                Point3::new(0.6, 0.0, 2.0),
                Point3::new(0.6 + 1e-4, 0.0, 2.0),
            ),
        ] {
            let cam = CameraPose::looking_at(eye, target);
            let r = cam.world_from_camera.rotation;
            assert!(r.coords.iter().all(|v| v.is_finite()), "{r:?}");
            let t = cam.to_camera(&target);
            assert!(t.x.abs() < 1e-12 && t.y.abs() < 1e-12 && t.z > 0.0, "{t:?}");
            let near = CameraPose::looking_at(eye, tilted)
                .world_from_camera
                .rotation;
            assert!(
                r.angle_to(&near) < 1e-3,
                "{} rad from the tilted view",
                r.angle_to(&near)
            );
        }
        // Straight down, image right is the robot's right (−y) and image down points at it (−x).
        let down = CameraPose::looking_at(eye, Point3::new(0.6, 0.0, 0.0)).world_from_camera;
        assert!((down.rotation * Vector3::x() - -Vector3::y()).norm() < 1e-12);
        assert!((down.rotation * Vector3::y() - -Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn mujoco_round_trip_keeps_the_pose() {
        let cam = CameraPose::looking_at(Point3::new(0.1, -0.1, 0.5), Point3::new(0.7, 0.1, -0.2));
        let q = cam.mujoco_orientation();
        let m = q.to_rotation_matrix();
        let mut xmat = [0.0; 9];
        for r in 0..3 {
            for c in 0..3 {
                xmat[3 * r + c] = m[(r, c)];
            }
        }
        let back = mujoco_camera_to_opencv([0.1, -0.1, 0.5], xmat);
        let diff = back.world_from_camera.inverse() * cam.world_from_camera;
        assert!(diff.translation.vector.norm() < 1e-12 && diff.rotation.angle() < 1e-9);
    }
}
