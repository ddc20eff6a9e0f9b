//! A scene for a person to check: the camera's view with each object's id at its centre, and
//! its instructions listed beside it.

use super::file::SceneFile;
use super::world::{SceneWorldError, scene_world};
use crate::imaging::Canvas;
use crate::objects::Library;
use crate::sim::{RenderError, RenderQuality, Renderer};
use std::path::Path;

/// Why a scene could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum ShowError {
    /// The world could not be built.
    #[error(transparent)]
    World(#[from] SceneWorldError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
}

const PANEL_W: u32 = 660;
const LINE_H: u32 = 11;
const MARGIN: u32 = 8;

/// The rendered scene with labels and the instruction list.
pub fn scene_sheet(
    scene: &SceneFile,
    library: &Library,
    lib_dir: &Path,
) -> Result<Canvas, ShowError> {
    let mut sw = scene_world(scene, library, lib_dir, RenderQuality::default())?;
    let mut renderer = Renderer::new(&sw.world)?;
    let frame = renderer.render(&mut sw.world)?;
    let k = frame.intrinsics;
    let lines = instruction_lines(scene, library);
    let height = k.height.max(2 * MARGIN + LINE_H * lines.len() as u32);
    let mut canvas = Canvas::new(k.width + PANEL_W, height, [250, 250, 250]);
    canvas.blit(0, 0, k.width, k.height, &frame.rgb);
    for o in &scene.objects {
        let p = crate::geometry::Pose::from(&o.pose).translation.vector;
        let Some((u, v)) = k.project(&frame.camera_actual.to_camera(&p.into())) else {
            continue;
        };
        let label = o.id.as_str();
        let w = Canvas::text_width(label, 2) + 6;
        let (x, y) = (
            (u as i64 - w as i64 / 2).max(0) as u32,
            (v as i64 - 9).max(0) as u32,
        );
        canvas.fill_rect(x, y, w, 18, [20, 20, 20]);
        canvas.text(x + 3, y + 2, 2, label, [255, 255, 255]);
    }
    for (i, (line, header)) in lines.iter().enumerate() {
        let colour = if *header { [10, 10, 10] } else { [60, 60, 60] };
        let x = k.width + MARGIN + if *header { 0 } else { 12 };
        canvas.text(x, MARGIN + i as u32 * LINE_H, 1, line, colour);
    }
    Ok(canvas)
}

/// One header per object (id, library id, colour and category), then its instructions.
fn instruction_lines(scene: &SceneFile, library: &Library) -> Vec<(String, bool)> {
    let mut lines = vec![(format!("scene seed {}", scene.seed), true)];
    for (o, record) in scene.objects.iter().zip(scene.records(library)) {
        lines.push((
            format!(
                "{}: {} ({} {})",
                o.id,
                o.object,
                record.colour.name,
                record.category.name()
            ),
            true,
        ));
        for ins in scene.instructions.iter().filter(|i| i.target == o.id) {
            lines.push((
                format!("{} ({}) {}", ins.id, ins.kind.letter(), ins.text),
                false,
            ));
        }
    }
    lines
}
