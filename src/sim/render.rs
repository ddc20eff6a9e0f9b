//! Off-screen rendering on the CPU: an RGB + z-depth pass and an instance-id pass, each in its
//! own GL context (the id pass must render single-sampled, and an `mjrContext` must not be
//! shared between two passes).

use super::gl::{GlContext, gl_lock};
use super::world::World;
use crate::geometry::{CameraPose, Intrinsics};
use crate::native::NativeError;
use mujoco_rs::mujoco_c::{mjtObj, mjtRndFlag};
use mujoco_rs::prelude::*;
use std::mem::ManuallyDrop;
use std::rc::Rc;
use std::time::{Duration, Instant};

/// MuJoCo geom group of the robot's visual geoms: its own (the objects' are in group 1), so
/// that a render can leave the robot out. MuJoCo draws groups 0–2 by default.
pub const ROBOT_VISUAL_GROUP: usize = 2;

/// Instance id of pixels that show the world body (floor) or nothing.
pub const NO_INSTANCE: u16 = 0;

/// One rendered camera frame with everything the camera (and, for metrics, the simulator) knows.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Intrinsics K of the image.
    pub intrinsics: Intrinsics,
    /// Row-major RGB, 8 bits per channel.
    pub rgb: Vec<u8>,
    /// Row-major z-depth in metres (distance along the optical axis); 0 = no return.
    pub depth_m: Vec<f32>,
    /// Row-major MuJoCo body id each pixel shows ([`NO_INSTANCE`] for the floor or nothing).
    pub instance: Vec<u16>,
    /// Row-major MuJoCo geom id each pixel shows (−1 for nothing).
    pub geom: Vec<i32>,
    /// The camera pose the robot believes (calibrated): the only pose perception may use.
    pub camera: CameraPose,
    /// The pose the camera really rendered from (ground truth, for metrics and tests).
    pub camera_actual: CameraPose,
}

impl Frame {
    /// Row-major index of pixel (u, v).
    pub fn index(&self, u: u32, v: u32) -> usize {
        v as usize * self.intrinsics.width as usize + u as usize
    }
}

/// Where one pass's time went.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct PassTimings {
    /// Scene update and rasterisation, up to the driver finishing.
    pub raster: Duration,
    /// glReadPixels into client memory.
    pub readback: Duration,
    /// Flipping rows and converting (depth to metres, id colours to ids).
    pub decode: Duration,
}

impl PassTimings {
    /// The whole pass.
    pub fn total(&self) -> Duration {
        self.raster + self.readback + self.decode
    }
}

/// Time spent in the last render, per pass.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct RenderTimings {
    /// RGB + depth pass.
    pub color: PassTimings,
    /// Instance-id pass.
    pub instances: PassTimings,
}

/// Errors while rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The GL context could not be made or used.
    #[error(transparent)]
    Gl(#[from] NativeError),
    /// MuJoCo refused to read the frame back.
    #[error("reading pixels back failed: {0}")]
    ReadBack(String),
}

/// The two GL contexts a [`Renderer`] draws in. A renderer for another world can be made in
/// the same pair: the driver keeps what it compiled for the first (on llvmpipe, making fresh
/// contexts and compiling their shaders is half of what one dataset image costs).
pub struct RenderContexts {
    color: Rc<GlContext>,
    segment: Rc<GlContext>,
    size: (u32, u32),
}

impl RenderContexts {
    /// A pair for frames of `k`'s size.
    pub fn new(k: &Intrinsics) -> Result<RenderContexts, RenderError> {
        Ok(RenderContexts {
            color: Rc::new(GlContext::new(k.width, k.height)?),
            segment: Rc::new(GlContext::new(k.width, k.height)?),
            size: (k.width, k.height),
        })
    }
}

/// A MuJoCo scene + rendering context bound to a GL context.
struct Pass {
    // Freed in `Drop`, with its GL context current, before the GL context can go.
    context: ManuallyDrop<MjrContext>,
    scene: MjvScene,
    option: MjvOption,
    camera: MjvCamera,
    gl: Rc<GlContext>,
}

impl Pass {
    fn new(
        gl: &Rc<GlContext>,
        model: &MjModel,
        camera_id: usize,
        flags: &[(mjtRndFlag, bool)],
    ) -> Result<Pass, RenderError> {
        let _gl = gl_lock();
        gl.make_current()?;
        // SAFETY: `gl` is current on this thread.
        let mut context = unsafe { MjrContext::new(model) };
        context.offscreen();
        let mut scene = MjvScene::new(model, model.ffi().ngeom as usize + 100);
        // SAFETY: only the rendering flags are written, within the array's bounds.
        let scene_flags = unsafe { &mut scene.ffi_mut().flags };
        for &(flag, on) in flags {
            scene_flags[flag as usize] = on as u8;
        }
        Ok(Pass {
            context: ManuallyDrop::new(context),
            scene,
            option: MjvOption::default(),
            camera: MjvCamera::new_fixed(camera_id),
            gl: Rc::clone(gl),
        })
    }

    /// Draws the world's current state (the caller holds [`gl_lock`] until it has read back).
    fn draw(&mut self, world: &mut World, k: &Intrinsics) -> Result<MjrRectangle, RenderError> {
        self.gl.make_current()?;
        self.scene.update(
            world.data_mut(),
            &self.option,
            &MjvPerturb::default(),
            &mut self.camera,
        );
        let viewport = MjrRectangle::new(0, 0, k.width as i32, k.height as i32);
        self.scene.render(&viewport, &self.context);
        self.gl.finish();
        Ok(viewport)
    }
}

impl Drop for Pass {
    fn drop(&mut self) {
        let _gl = gl_lock();
        // mjr_freeContext needs this pass's GL context current.
        let _ = self.gl.make_current();
        // SAFETY: dropped once, here; the field is not used again.
        unsafe { ManuallyDrop::drop(&mut self.context) };
    }
}

/// Renders the world's D415 camera: RGB, depth and instance ids.
pub struct Renderer {
    color: Pass,
    segment: Pass,
    intrinsics: Intrinsics,
    near_far: (f64, f64),
    rgb: Vec<u8>,
    depth_raw: Vec<f32>,
    ids_rgb: Vec<u8>,
    timings: RenderTimings,
}

impl Renderer {
    /// Makes both passes for `world` in fresh GL contexts (its model fixes the scene size and
    /// the quality settings).
    pub fn new(world: &World) -> Result<Renderer, RenderError> {
        Renderer::in_contexts(world, &RenderContexts::new(&world.intrinsics())?)
    }

    /// Makes both passes for `world` in `contexts` (made for frames of the world's size).
    pub fn in_contexts(world: &World, contexts: &RenderContexts) -> Result<Renderer, RenderError> {
        let k = world.intrinsics();
        if contexts.size != (k.width, k.height) {
            return Err(RenderError::Gl(NativeError::Egl(format!(
                "GL contexts made for {}×{} frames cannot render {}×{}",
                contexts.size.0, contexts.size.1, k.width, k.height
            ))));
        }
        let model = world.model();
        let shadows = world.quality().shadows;
        let color = Pass::new(
            &contexts.color,
            model,
            world.camera_id(),
            &[
                (mjtRndFlag::mjRND_SHADOW, shadows),
                (mjtRndFlag::mjRND_SKYBOX, false),
            ],
        )?;
        // Multisampling would blend id colours at edges: the id pass always renders single-sampled.
        let single_sampled = single_sampled(model);
        let segment = Pass::new(
            &contexts.segment,
            single_sampled.as_ref().unwrap_or(model),
            world.camera_id(),
            &[
                (mjtRndFlag::mjRND_SEGMENT, true),
                (mjtRndFlag::mjRND_IDCOLOR, true),
                (mjtRndFlag::mjRND_SHADOW, false),
                (mjtRndFlag::mjRND_SKYBOX, false),
            ],
        )?;
        let extent = model.stat().extent;
        let map = &model.vis().map;
        let n = k.pixel_count();
        Ok(Renderer {
            color,
            segment,
            intrinsics: k,
            near_far: (map.znear as f64 * extent, map.zfar as f64 * extent),
            rgb: vec![0; 3 * n],
            depth_raw: vec![0.0; n],
            ids_rgb: vec![0; 3 * n],
            timings: RenderTimings::default(),
        })
    }

    /// Renders both passes of the world's current state into a [`Frame`].
    pub fn render(&mut self, world: &mut World) -> Result<Frame, RenderError> {
        let (rgb, depth_m) = self.render_rgbd(world)?;
        let (instance, geom) = self.render_instances(world)?;
        Ok(Frame {
            intrinsics: self.intrinsics,
            rgb,
            depth_m,
            instance,
            geom,
            camera: world.calibrated_camera_pose(),
            camera_actual: world.true_camera_pose(),
        })
    }

    /// The RGB image and metric z-depth (no sensor noise).
    pub fn render_rgbd(&mut self, world: &mut World) -> Result<(Vec<u8>, Vec<f32>), RenderError> {
        let k = self.intrinsics;
        let gl = gl_lock();
        let start = Instant::now();
        let viewport = self.color.draw(world, &k)?;
        let drawn = Instant::now();
        self.color
            .context
            .read_pixels(Some(&mut self.rgb), Some(&mut self.depth_raw), &viewport)
            .map_err(|e| RenderError::ReadBack(e.to_string()))?;
        let read = Instant::now();
        drop(gl);
        let width = k.width as usize;
        let rgb = flip_rows(&self.rgb, 3 * width);
        let (near, far) = (self.near_far.0 as f32, self.near_far.1 as f32);
        let mut depth = Vec::with_capacity(k.pixel_count());
        for row in self.depth_raw.chunks_exact(width).rev() {
            depth.extend(row.iter().map(|&d| linear_depth(d, near, far)));
        }
        self.timings.color = PassTimings {
            raster: drawn - start,
            readback: read - drawn,
            decode: read.elapsed(),
        };
        Ok((rgb, depth))
    }

    /// Per pixel, the body id and the geom id it shows.
    pub fn render_instances(
        &mut self,
        world: &mut World,
    ) -> Result<(Vec<u16>, Vec<i32>), RenderError> {
        let k = self.intrinsics;
        let gl = gl_lock();
        let start = Instant::now();
        let viewport = self.segment.draw(world, &k)?;
        let drawn = Instant::now();
        self.segment
            .context
            .read_pixels(Some(&mut self.ids_rgb), None, &viewport)
            .map_err(|e| RenderError::ReadBack(e.to_string()))?;
        let read = Instant::now();
        drop(gl);
        let segid_to_geom = segment_table(&self.segment.scene);
        let bodies = world.model().geom_bodyid();
        let width = k.width as usize;
        let mut instance = Vec::with_capacity(k.pixel_count());
        let mut geom = Vec::with_capacity(k.pixel_count());
        for row in self.ids_rgb.chunks_exact(3 * width).rev() {
            for px in row.chunks_exact(3) {
                let code = px[0] as usize | (px[1] as usize) << 8 | (px[2] as usize) << 16;
                let g = segid_to_geom.get(code).copied().unwrap_or(-1);
                geom.push(g);
                instance.push(if g >= 0 {
                    bodies[g as usize] as u16
                } else {
                    NO_INSTANCE
                });
            }
        }
        self.timings.instances = PassTimings {
            raster: drawn - start,
            readback: read - drawn,
            decode: read.elapsed(),
        };
        Ok((instance, geom))
    }

    /// Shows or hides the robot in the instance pass (it stays in the world and the colour pass).
    pub fn show_robot_instances(&mut self, on: bool) {
        self.segment.option.geomgroup[ROBOT_VISUAL_GROUP] = u8::from(on);
    }

    /// How long the last passes took.
    pub fn timings(&self) -> RenderTimings {
        self.timings
    }
}

/// A copy of the model with multisampling off, or `None` when it already is.
fn single_sampled(model: &MjModel) -> Option<MjModel> {
    if model.vis().quality.offsamples == 0 {
        return None;
    }
    let mut copy = model.clone();
    // SAFETY: a plain integer field of the copy's visual settings.
    unsafe { copy.ffi_mut().vis.quality.offsamples = 0 };
    Some(copy)
}

/// Maps an id colour (segid + 1) to the geom it belongs to; −1 for decor that is not a geom.
fn segment_table(scene: &MjvScene) -> Vec<i32> {
    let geoms = scene.geoms();
    let mut table = vec![-1i32; geoms.len() + 1];
    for g in geoms {
        let slot = (g.segid + 1) as usize;
        if g.segid >= 0 && slot < table.len() && g.objtype == mjtObj::mjOBJ_GEOM as i32 {
            table[slot] = g.objid;
        }
    }
    table
}

/// OpenGL's window depth in [0, 1] to z-depth in metres; the far plane (nothing hit) gives 0.
fn linear_depth(d: f32, near: f32, far: f32) -> f32 {
    if d >= 1.0 {
        return 0.0;
    }
    near / (1.0 - d * (1.0 - near / far))
}

/// OpenGL reads rows bottom-up; images are stored top-down.
fn flip_rows<T: Copy>(pixels: &[T], row_len: usize) -> Vec<T> {
    pixels
        .chunks_exact(row_len)
        .rev()
        .flatten()
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_at_the_planes_is_near_and_nothing() {
        assert!((linear_depth(0.0, 0.05, 10.0) - 0.05).abs() < 1e-7);
        assert_eq!(linear_depth(1.0, 0.05, 10.0), 0.0);
    }

    #[test]
    fn flip_reverses_rows() {
        assert_eq!(flip_rows(&[1, 2, 3, 4, 5, 6], 2), vec![5, 6, 3, 4, 1, 2]);
    }
}
