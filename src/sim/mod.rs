//! The simulator: a MuJoCo world assembled from parts, stepped, and rendered off-screen.
//!
//! - [`World`] / [`WorldBuilder`]: the model and its state, and every query of them the harness
//!   makes (no other module touches mujoco-rs);
//! - [`Camera`]: the one observation call, rendering + the D415 depth model, split into what
//!   the robot perceives ([`Percept`]) and what only the simulator knows ([`FrameTruth`]);
//! - [`Renderer`], [`DepthSensor`]: the two halves of it;
//! - [`props`]: primitive props for the default world; [`write_capture`]: a frame on disk;
//! - profiling of physics and rendering speed.

mod camera;
mod capture;
pub mod export;
mod gl;
pub mod mjcf;
mod observe;
mod profile;
pub mod props;
mod render;
mod sensor;
mod world;

pub use camera::{CameraRig, D415_CAMERA_NAME, D415_EYE, D415_TARGET};
pub use capture::{CaptureFiles, write_capture};
pub use observe::{Camera, FrameTruth, Observed, Percept};
pub use profile::{ProfileError, RenderProfile, physics_steps_per_second, profile_rendering};
pub use render::{
    Frame, NO_INSTANCE, PassTimings, ROBOT_VISUAL_GROUP, RenderContexts, RenderError,
    RenderTimings, Renderer,
};
pub use sensor::{DepthSensor, axial_sigma, transparent_geoms};
pub use world::{
    Appearance, FLOOR_Z, JointAddress, KEY_SPECULAR, ModelElement, RenderQuality, SimError,
    Snapshot, TABLE, TIMESTEP, Table, World, WorldBuilder, replay_bare,
};

/// The version of the MuJoCo library the harness runs (for run.json's provenance).
pub fn mujoco_version() -> String {
    mujoco_rs::mujoco_version().to_string()
}
