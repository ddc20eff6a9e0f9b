//! Writing a captured frame to disk in the layout other tools read.

use super::observe::Observed;
use crate::geometry::{Intrinsics, PoseRecord};
use crate::imaging::{self, ImageError};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What `camera.json` holds: K and the camera's pose.
#[derive(Serialize)]
struct CameraFile<'a> {
    intrinsics: &'a Intrinsics,
    #[serde(rename = "K")]
    k: [[f64; 3]; 3],
    /// The calibrated pose (what perception uses).
    world_from_camera: PoseRecord,
    /// The true pose (ground truth).
    world_from_camera_actual: PoseRecord,
    camera_frame: &'static str,
    depth: &'static str,
}

/// The files one capture writes.
#[derive(Clone, Debug)]
pub struct CaptureFiles {
    /// 8-bit RGB.
    pub rgb: PathBuf,
    /// 16-bit depth in millimetres, 0 = no return.
    pub depth: PathBuf,
    /// 16-bit MuJoCo body ids.
    pub instances: PathBuf,
    /// Intrinsics and camera pose.
    pub camera: PathBuf,
}

/// Writes `rgb.png`, `depth.png` (the sensor's depth, or the exact one with `exact_depth`),
/// `instances.png` and `camera.json` into `dir`.
pub fn write_capture(
    dir: &Path,
    observed: &Observed,
    exact_depth: bool,
) -> Result<CaptureFiles, ImageError> {
    let (percept, truth) = (&observed.percept, &observed.truth);
    let depth_m = if exact_depth {
        &truth.depth_m
    } else {
        &percept.depth_m
    };
    let fail = |path: &Path, e: std::io::Error| ImageError::Write {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| fail(dir, e))?;
    let k = percept.intrinsics;
    let files = CaptureFiles {
        rgb: dir.join("rgb.png"),
        depth: dir.join("depth.png"),
        instances: dir.join("instances.png"),
        camera: dir.join("camera.json"),
    };
    imaging::write_rgb_png(&files.rgb, k.width, k.height, &percept.rgb)?;
    imaging::write_gray16_png(
        &files.depth,
        k.width,
        k.height,
        &imaging::depth_to_millimetres(depth_m),
    )?;
    imaging::write_gray16_png(&files.instances, k.width, k.height, &truth.instance)?;
    let m = k.matrix();
    let camera = CameraFile {
        intrinsics: &k,
        k: [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ],
        world_from_camera: PoseRecord::from(&percept.camera.world_from_camera),
        world_from_camera_actual: PoseRecord::from(&truth.camera_actual.world_from_camera),
        camera_frame: "OpenCV: x right, y down, z forward; world = Baxter base, x forward, y left, z up",
        depth: "z-depth in millimetres (16-bit PNG), 0 = no return",
    };
    let json = serde_json::to_string_pretty(&camera).expect("camera record serialises");
    crate::files::write_atomically(&files.camera, (json + "\n").as_bytes())
        .map_err(|e| fail(&files.camera, e))?;
    Ok(files)
}
