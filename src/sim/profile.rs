//! Speed of the simulator's parts, measured: physics steps per second and milliseconds per frame.

use super::render::{PassTimings, RenderError, Renderer};
use super::world::{SimError, World};
use serde::Serialize;
use std::time::{Duration, Instant};

/// Measured speed at one quality setting.
#[derive(Clone, Debug, Serialize)]
pub struct RenderProfile {
    /// Shadows on or off.
    pub shadows: bool,
    /// MSAA samples of the RGB pass.
    pub samples: u32,
    /// Frames rendered (after one warm-up frame).
    pub frames: usize,
    /// Median milliseconds for RGB + depth, read-back and conversion included.
    pub rgbd_ms: f64,
    /// Median milliseconds for the instance pass, read-back and decoding included.
    pub instances_ms: f64,
    /// Median split of the RGB + depth pass (raster, readback, decode), ms.
    pub rgbd_split_ms: [f64; 3],
    /// Median split of the instance pass (raster, readback, decode), ms.
    pub instances_split_ms: [f64; 3],
}

/// Errors while profiling.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// Building or stepping the world failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// Physics steps per second of `world` stepped `steps` times.
pub fn physics_steps_per_second(world: &mut World, steps: usize) -> Result<f64, ProfileError> {
    let start = Instant::now();
    world.step(steps)?;
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// Renders `frames` frames of `world` (at the quality it was built with) and reports the median
/// times.
pub fn profile_rendering(world: &mut World, frames: usize) -> Result<RenderProfile, ProfileError> {
    let quality = world.quality();
    let mut renderer = Renderer::new(world)?;
    renderer.render(world)?;
    let mut color = Vec::with_capacity(frames);
    let mut ids = Vec::with_capacity(frames);
    for _ in 0..frames {
        world.step(5)?;
        renderer.render(world)?;
        color.push(renderer.timings().color);
        ids.push(renderer.timings().instances);
    }
    Ok(RenderProfile {
        shadows: quality.shadows,
        samples: quality.samples,
        frames,
        rgbd_ms: median_ms(color.iter().map(PassTimings::total)),
        instances_ms: median_ms(ids.iter().map(PassTimings::total)),
        rgbd_split_ms: split_ms(&color),
        instances_split_ms: split_ms(&ids),
    })
}

fn split_ms(passes: &[PassTimings]) -> [f64; 3] {
    let part = |f: fn(&PassTimings) -> Duration| median_ms(passes.iter().map(f));
    [part(|p| p.raster), part(|p| p.readback), part(|p| p.decode)]
}

fn median_ms(times: impl Iterator<Item = Duration>) -> f64 {
    let ms: Vec<f64> = times.map(|d| d.as_secs_f64() * 1e3).collect();
    crate::timing::Spread::of(&ms).median
}
