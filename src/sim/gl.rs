//! A headless OpenGL context on EGL (Mesa's llvmpipe on a CPU-only machine).
//!
//! Each [`super::Renderer`] pass owns one of these: MuJoCo's `mjrContext` keeps GL objects
//! that belong to the context it was made in, so two `MjrContext`s never share one.

use crate::native::NativeError;
use glutin::api::egl::context::PossiblyCurrentContext;
use glutin::api::egl::device::Device;
use glutin::api::egl::display::Display;
use glutin::api::egl::surface::Surface;
use glutin::config::{ConfigSurfaceTypes, ConfigTemplateBuilder};
use glutin::context::{ContextApi, ContextAttributesBuilder, GlProfile, Version};
use glutin::prelude::{GlDisplay, NotCurrentGlContext, PossiblyCurrentGlContext};
use glutin::surface::{PbufferSurface, SurfaceAttributesBuilder};
use std::num::NonZeroU32;

/// The process's one GL lock: every call that makes, uses or frees a GL or MuJoCo render context
/// holds it, so two threads never drive the driver at once. With two dataset workers, one
/// making MuJoCo's render context (its fonts) while the other rendered crashed llvmpipe in 3 of
/// 5 runs under `MALLOC_PERTURB_` (a use of freed memory, which without the perturbation can
/// pass unnoticed or corrupt the heap: the rare "corrupted size vs. prev_size" abort).
pub fn gl_lock() -> std::sync::MutexGuard<'static, ()> {
    static GL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // A panic while holding it leaves no GL state half-made that the next holder relies on.
    GL.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// An off-screen GL context with a pbuffer surface of the frame's size.
pub struct GlContext {
    // Taken when dropped (see `Drop`); `Some` for the context's whole life.
    context: Option<PossiblyCurrentContext>,
    surface: Surface<PbufferSurface>,
    gl_finish: GlFinish,
}

/// `glFinish`, looked up from the context's driver: it lets the profile tell rasterisation
/// apart from read-back.
type GlFinish = unsafe extern "C" fn();

impl GlContext {
    /// Opens a context on the first EGL device that gives one; current on this thread.
    pub fn new(width: u32, height: u32) -> Result<GlContext, NativeError> {
        let (w, h) = match (NonZeroU32::new(width), NonZeroU32::new(height)) {
            (Some(w), Some(h)) => (w, h),
            _ => {
                return Err(NativeError::Egl(format!(
                    "frame size {width}×{height} is empty"
                )));
            }
        };
        let _gl = gl_lock();
        let devices = Device::query_devices()
            .map_err(|e| NativeError::Egl(format!("no EGL devices: {e}")))?;
        let mut last = String::from("no EGL device found");
        for device in devices {
            match open_on(&device, w, h) {
                Ok(ctx) => return Ok(ctx),
                Err(e) => last = e.to_string(),
            }
        }
        Err(NativeError::Egl(last))
    }

    /// Blocks until the driver has executed every queued command (the context must be current).
    pub fn finish(&self) {
        // SAFETY: called with this context current, after make_current succeeded.
        unsafe { (self.gl_finish)() }
    }

    /// Makes this context current on the calling thread (the caller holds [`gl_lock`]).
    pub fn make_current(&self) -> Result<(), NativeError> {
        self.context
            .as_ref()
            .expect("a live context")
            .make_current(&self.surface)
            .map_err(|e| NativeError::Egl(format!("make current failed: {e}")))
    }
}

impl Drop for GlContext {
    /// Releases the context from this thread before destroying it. EGL destroys a context that
    /// is current only when its thread releases it, which for a worker is its exit, in a
    /// thread-local destructor of Mesa's, where it could run while the process's exit handlers
    /// tear the same driver down. Released first, it goes here and now.
    fn drop(&mut self) {
        let _gl = gl_lock();
        if let Some(context) = self.context.take() {
            // Not current any more, or never made so: either way dropping it destroys it.
            let _ = context.make_not_current();
        }
    }
}

fn open_on(device: &Device, w: NonZeroU32, h: NonZeroU32) -> glutin::error::Result<GlContext> {
    // SAFETY: `device` comes from `query_devices`, and no native display is passed.
    let display = unsafe { Display::with_device(device, None)? };
    let template = ConfigTemplateBuilder::new()
        .with_surface_type(ConfigSurfaceTypes::PBUFFER)
        .with_alpha_size(0)
        .with_depth_size(24)
        .with_stencil_size(8)
        .build();
    // SAFETY: the display is initialised and the template asks for standard attributes.
    let config = unsafe { display.find_configs(template)? }.next().ok_or(
        glutin::error::ErrorKind::NotSupported("no pbuffer config with a 24-bit depth buffer"),
    )?;
    // MuJoCo's renderer uses the fixed-function pipeline: it needs a compatibility profile.
    let attrs = ContextAttributesBuilder::new()
        .with_profile(GlProfile::Compatibility)
        .with_context_api(ContextApi::OpenGl(Some(Version::new(2, 0))))
        .build(None);
    // SAFETY: display and config are valid and belong together.
    let not_current = unsafe { display.create_context(&config, &attrs)? };
    let surface_attrs = SurfaceAttributesBuilder::<PbufferSurface>::new().build(w, h);
    // SAFETY: display and config are valid; the size is non-zero.
    let surface = unsafe { display.create_pbuffer_surface(&config, &surface_attrs)? };
    let context = not_current.make_current(&surface)?;
    let ptr = display.get_proc_address(c"glFinish");
    if ptr.is_null() {
        return Err(glutin::error::ErrorKind::NotSupported("the driver has no glFinish").into());
    }
    // SAFETY: a non-null address of glFinish, which takes no arguments and returns nothing.
    let gl_finish = unsafe { std::mem::transmute::<*const std::ffi::c_void, GlFinish>(ptr) };
    Ok(GlContext {
        context: Some(context),
        surface,
        gl_finish,
    })
}
