//! The simulator: a MuJoCo world assembled from parts, stepped, and rendered off-screen.

mod camera;
mod capture;
mod gl;
pub mod mjcf;
mod profile;
pub mod props;
mod render;
mod sensor;
mod world;

pub use camera::{CameraRig, D415_CAMERA_NAME, D415_EYE, D415_TARGET};
pub use capture::{CaptureFiles, write_capture};
pub use profile::{ProfileError, RenderProfile, physics_steps_per_second, profile_rendering};
pub use render::{Frame, NO_INSTANCE, PassTimings, RenderError, RenderTimings, Renderer};
pub use sensor::{DepthSensor, axial_sigma, transparent_geoms};
pub use world::{
    Appearance, FLOOR_Z, RenderQuality, SimError, Snapshot, TABLE, TIMESTEP, Table, World,
    WorldBuilder,
};
