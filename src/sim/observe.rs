//! The one way the harness looks at a world: the camera renders, the depth sensor model turns
//! the exact depth into what a D415 reports, and the result comes apart into what the robot
//! perceives ([`Percept`]) and what only the simulator knows ([`FrameTruth`]).

use super::render::{Frame, RenderContexts, RenderError, Renderer};
use super::sensor::{DepthSensor, transparent_geoms};
use super::world::World;
use crate::geometry::{CameraPose, Intrinsics};

/// What the robot perceives of one frame: the sensor's RGB-D and the calibrated camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Percept {
    /// Intrinsics K of the image.
    pub intrinsics: Intrinsics,
    /// Row-major RGB, 8 bits per channel.
    pub rgb: Vec<u8>,
    /// Row-major z-depth from the sensor model, metres (0 = no return).
    pub depth_m: Vec<f32>,
    /// The camera pose the robot's calibration gives: the only pose perception may use.
    pub camera: CameraPose,
}

/// What the simulator knows about the same frame and perception never sees (for oracles,
/// metrics, pictures and training labels).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTruth {
    /// Row-major MuJoCo body id each pixel shows (0 for the floor or nothing).
    pub instance: Vec<u16>,
    /// The exact rendered z-depth, metres, before the sensor model.
    pub depth_m: Vec<f32>,
    /// The pose the camera really rendered from.
    pub camera_actual: CameraPose,
}

/// One look at the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Observed {
    /// What the robot perceives.
    pub percept: Percept,
    /// What only the simulator knows.
    pub truth: FrameTruth,
}

/// A world's camera with its depth sensor model: renders and measures in one call.
pub struct Camera {
    renderer: Renderer,
    sensor: DepthSensor,
    transparent: Vec<bool>,
}

impl Camera {
    /// The camera of `world` with `sensor`'s depth model.
    pub fn new(world: &World, sensor: DepthSensor) -> Result<Camera, RenderError> {
        Ok(Camera {
            renderer: Renderer::new(world)?,
            sensor,
            transparent: transparent_geoms(world.model()),
        })
    }

    /// The camera of `world` with `sensor`'s depth model, drawing in `contexts`.
    pub fn in_contexts(
        world: &World,
        sensor: DepthSensor,
        contexts: &RenderContexts,
    ) -> Result<Camera, RenderError> {
        Ok(Camera {
            renderer: Renderer::in_contexts(world, contexts)?,
            sensor,
            transparent: transparent_geoms(world.model()),
        })
    }

    /// The camera's renderer, for other passes of the same world (each renderer costs MuJoCo's
    /// upload of the model, and two GL contexts unless made [`Camera::in_contexts`]).
    pub fn renderer_mut(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// Renders the world's current state and measures its depth as the sensor would.
    pub fn observe(&mut self, world: &mut World) -> Result<Observed, RenderError> {
        let frame = self.renderer.render(world)?;
        let depth = self.sensor.measure(&frame, &self.transparent);
        Ok(split(frame, depth))
    }

    /// Only the colour image of the world's current state (for pictures).
    pub fn rgb(&mut self, world: &mut World) -> Result<Vec<u8>, RenderError> {
        Ok(self.renderer.render_rgbd(world)?.0)
    }
}

fn split(frame: Frame, sensor_depth: Vec<f32>) -> Observed {
    Observed {
        percept: Percept {
            intrinsics: frame.intrinsics,
            rgb: frame.rgb,
            depth_m: sensor_depth,
            camera: frame.camera,
        },
        truth: FrameTruth {
            instance: frame.instance,
            depth_m: frame.depth_m,
            camera_actual: frame.camera_actual,
        },
    }
}
