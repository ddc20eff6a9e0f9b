//! Per-episode pictures: the camera's image with the planned grasp drawn on it, beside the
//! view at the top of the lift.

use super::episode::{EpisodeOutcome, SceneRun};
use crate::geometry::{Pose, Vector3};
use crate::imaging::{Canvas, ImageError, write_rgb_png};
use crate::robot::grip::{approach_of, closing_of};
use crate::sim::{Camera, RenderError};
use std::path::Path;

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// Writing failed.
    #[error(transparent)]
    Write(#[from] ImageError),
}

const LABEL_H: u32 = 16;

/// Writes the strip of one episode to `path`.
pub fn episode_strip(
    scene: &mut SceneRun,
    camera: &mut Camera,
    outcome: &EpisodeOutcome,
    path: &Path,
) -> Result<(), PictureError> {
    let k = scene.observed.percept.intrinsics;
    let mut canvas = Canvas::new(2 * k.width, k.height + LABEL_H, [250, 250, 250]);
    canvas.blit(0, LABEL_H, k.width, k.height, &scene.observed.percept.rgb);
    if let Some(grasp) = &outcome.grasp {
        draw_grasp(&mut canvas, scene, grasp);
    }
    if let Some(top) = &outcome.top_of_lift {
        scene.scene_world.world.restore(top);
        let rgb = camera.rgb(&mut scene.scene_world.world)?;
        canvas.blit(k.width, LABEL_H, k.width, k.height, &rgb);
    }
    let r = &outcome.record;
    let verdict = if r.grasped {
        "grasped".to_string()
    } else {
        format!("failed: {}", r.failure.map_or("", |f| f.name()))
    };
    let label = format!(
        "{} {} {}: {} -> {}",
        r.scene, r.instruction, r.method, r.text, verdict
    );
    canvas.text(4, 4, 1, &label, [10, 10, 10]);
    write_rgb_png(path, canvas.width, canvas.height, &canvas.rgb)?;
    Ok(())
}

/// The grasp as the camera would see it: the approach line and the two finger positions.
fn draw_grasp(canvas: &mut Canvas, scene: &SceneRun, grasp: &Pose) {
    let k = scene.observed.percept.intrinsics;
    // The picture was rendered from the true pose, so the grasp is drawn through it.
    let camera = scene.observed.truth.camera_actual;
    let project = |p: Vector3| {
        k.project(&camera.to_camera(&p.into()))
            .map(|(u, v)| (u, v + LABEL_H as f64))
    };
    let centre = grasp.translation.vector;
    let back = centre - approach_of(grasp) * 0.1;
    let across = closing_of(grasp) * 0.0125;
    if let (Some(a), Some(b)) = (project(back), project(centre)) {
        canvas.line(a, b, 3, [255, 220, 0]);
    }
    if let (Some(a), Some(b)) = (project(centre - across), project(centre + across)) {
        canvas.line(a, b, 3, [0, 220, 255]);
    }
}
