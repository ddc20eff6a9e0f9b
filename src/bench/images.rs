//! Per-episode pictures: the camera's image with what the method decided drawn on it — the
//! chosen mask and box against the target's, the estimated 3D box against the true one, the
//! planned grasp — beside the view at the top of the lift.

use super::episode::{EpisodeOutcome, SceneRun};
use crate::geometry::{Pose, Vector3};
use crate::imaging::{Canvas, ImageError, write_rgb_png};
use crate::metrics::pose::{Box3, corners};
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

/// Height of the two label lines above the images.
const LABEL_H: u32 = 28;
/// The target's mask outline and true 3D box.
const TRUTH: [u8; 3] = [40, 220, 60];
/// The chosen mask and box.
const CHOSEN: [u8; 3] = [40, 120, 255];
/// The estimated 3D box.
const ESTIMATE: [u8; 3] = [255, 140, 0];

/// The file name of an episode's picture under OUT/images/.
pub fn image_name(scene: &str, instruction: &str, method: &str) -> String {
    format!("{scene}_{instruction}_{method}.png")
}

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
    draw_grounding(&mut canvas, scene, outcome);
    let truth = &scene.truths[outcome.target];
    draw_box(
        &mut canvas,
        scene,
        &Box3 {
            pose: truth.pose,
            size: truth.size,
        },
        TRUTH,
    );
    if let Some(e) = &outcome.estimate {
        draw_box(
            &mut canvas,
            scene,
            &Box3 {
                pose: e.pose,
                size: e.size,
            },
            ESTIMATE,
        );
    }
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
    canvas.text(4, 3, 1, &label, [10, 10, 10]);
    let legend = format!(
        "target {} (green mask, true 3D box) | chose {} (blue mask, box) | estimated 3D box orange | grasp: approach yellow, fingers cyan | right: top of the lift",
        r.target,
        r.chosen.as_deref().unwrap_or("nothing")
    );
    canvas.text(4, 15, 1, &legend, [70, 70, 70]);
    write_rgb_png(path, canvas.width, canvas.height, &canvas.rgb)?;
    Ok(())
}

/// The chosen mask tinted and its box outlined, the target's mask outlined.
fn draw_grounding(canvas: &mut Canvas, scene: &SceneRun, outcome: &EpisodeOutcome) {
    let k = scene.observed.percept.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    let body = scene.truths[outcome.target].body;
    let target: Vec<bool> = scene
        .observed
        .truth
        .instance
        .iter()
        .map(|&b| b as usize == body)
        .collect();
    if let Some(g) = &outcome.grounding {
        if let Some(mask) = &g.mask {
            for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
                let at = 3 * ((i / w + LABEL_H as usize) * canvas.width as usize + i % w);
                for (v, tint) in canvas.rgb[at..at + 3].iter_mut().zip(CHOSEN) {
                    *v = ((u16::from(*v) + u16::from(tint)) / 2) as u8;
                }
            }
        }
        let b = g.bbox;
        let y = |v: u32| f64::from(v + LABEL_H);
        canvas.outline(
            (f64::from(b.x0), y(b.y0)),
            (f64::from(b.x1.saturating_sub(1)), y(b.y1.saturating_sub(1))),
            2,
            CHOSEN,
        );
    }
    // The target's outline: mask pixels with a neighbour outside it.
    for y in 0..h {
        for x in 0..w {
            let inside = |x: usize, y: usize| target[y * w + x];
            let edge = inside(x, y)
                && (x == 0
                    || y == 0
                    || x + 1 == w
                    || y + 1 == h
                    || !inside(x - 1, y)
                    || !inside(x + 1, y)
                    || !inside(x, y - 1)
                    || !inside(x, y + 1));
            if edge {
                canvas.fill_rect(x as u32, y as u32 + LABEL_H, 2, 2, TRUTH);
            }
        }
    }
}

/// A 3D box's twelve edges as the camera sees them.
fn draw_box(canvas: &mut Canvas, scene: &SceneRun, b: &Box3, colour: [u8; 3]) {
    let c = corners(b);
    for i in 0..8 {
        for bit in [1, 2, 4] {
            let j = i ^ bit;
            if j > i
                && let (Some(a), Some(b)) = (project(scene, c[i]), project(scene, c[j]))
            {
                canvas.line(a, b, 2, colour);
            }
        }
    }
}

/// Where a world point lands on the picture (the camera image drawn below the label).
fn project(scene: &SceneRun, p: Vector3) -> Option<(f64, f64)> {
    let k = scene.observed.percept.intrinsics;
    // The picture was rendered from the true pose, so everything is drawn through it.
    let camera = scene.observed.truth.camera_actual;
    k.project(&camera.to_camera(&p.into()))
        .map(|(u, v)| (u, v + f64::from(LABEL_H)))
}

/// The grasp as the camera would see it: the approach line and the two finger positions.
fn draw_grasp(canvas: &mut Canvas, scene: &SceneRun, grasp: &Pose) {
    let project = |p: Vector3| project(scene, p);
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
