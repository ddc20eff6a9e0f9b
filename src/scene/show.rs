//! A scene for a person to check: the camera's view with each object's id at its centre, and
//! its instructions listed beside it.

use super::file::{Instruction, SceneFile};
use super::resolve::SceneView;
use super::world::{SceneWorldError, scene_camera, scene_world};
use crate::geometry::{Pose, Vector3};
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
    /// No such instruction.
    #[error(
        "the scene has no instruction `{0}` (its ids are i01, i02, …: see `langgrasp scenes show FILE`)"
    )]
    NoInstruction(String),
}

/// The target's ring in audit pictures.
const TARGET_RGB: [u8; 3] = [40, 220, 60];
/// The anchors' rings.
const ANCHOR_RGB: [u8; 3] = [255, 150, 20];
/// Audit panels per row of the sheet.
const PANELS_PER_ROW: u32 = 4;
/// Text lines under each audit panel.
const PANEL_TEXT_LINES: u32 = 3;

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

/// The audit picture of one instruction: the camera's view with the target ringed green and
/// the objects its anchor phrases mean ringed orange, the words and the resolver's answer
/// above.
pub fn instruction_picture(
    scene: &SceneFile,
    library: &Library,
    lib_dir: &Path,
    id: &str,
) -> Result<Canvas, ShowError> {
    let instruction = scene
        .instructions
        .iter()
        .find(|i| i.id == id)
        .ok_or_else(|| ShowError::NoInstruction(id.to_string()))?;
    let rgb = scene_rgb(scene, library, lib_dir)?;
    let view = SceneView::of_scene(scene, library);
    let panel = marked_view(scene, library, &view, &rgb, instruction);
    let mut canvas = Canvas::new(panel.width, panel.height + 2 * LINE_H + MARGIN, [250; 3]);
    canvas.blit(
        0,
        2 * LINE_H + MARGIN,
        panel.width,
        panel.height,
        &panel.rgb,
    );
    for (i, line) in caption(&view, instruction).iter().enumerate() {
        canvas.text(MARGIN, 4 + i as u32 * LINE_H, 1, line, [10, 10, 10]);
    }
    Ok(canvas)
}

/// Every instruction of a scene as a half-size audit panel, four to a row, each with its words
/// and the resolver's answer beneath.
pub fn audit_sheet(
    scene: &SceneFile,
    library: &Library,
    lib_dir: &Path,
) -> Result<Canvas, ShowError> {
    let rgb = scene_rgb(scene, library, lib_dir)?;
    let view = SceneView::of_scene(scene, library);
    let k = scene_camera(&scene.camera).intrinsics;
    let (w, h) = (k.width / 2, k.height / 2 + PANEL_TEXT_LINES * LINE_H + 4);
    let rows = (scene.instructions.len() as u32).div_ceil(PANELS_PER_ROW);
    let mut canvas = Canvas::new(PANELS_PER_ROW * w, rows.max(1) * h, [250; 3]);
    for (n, instruction) in scene.instructions.iter().enumerate() {
        let (x, y) = (
            (n as u32 % PANELS_PER_ROW) * w,
            (n as u32 / PANELS_PER_ROW) * h,
        );
        let panel = marked_view(scene, library, &view, &rgb, instruction).half();
        canvas.blit(x, y, panel.width, panel.height, &panel.rgb);
        for (i, line) in caption(&view, instruction).iter().enumerate() {
            canvas.text(
                x + 3,
                y + panel.height + 2 + i as u32 * LINE_H,
                1,
                line,
                [10, 10, 10],
            );
        }
    }
    Ok(canvas)
}

/// What the robot gets from a scene's camera, for a contact sheet: its colour image, or with
/// `depth` its measured depth (the scene's depth sensor; near light, far dark, no return red).
/// Each object's true centre is marked with a cross where the robot's calibration projects it,
/// so that a calibration error shows as crosses off their objects.
pub fn robot_view(
    scene: &SceneFile,
    library: &Library,
    lib_dir: &Path,
    depth: bool,
) -> Result<Canvas, ShowError> {
    let mut sw = scene_world(scene, library, lib_dir, RenderQuality::default())?;
    let mut camera = crate::sim::Camera::new(&sw.world, scene.depth_sensor())?;
    let seen = camera.observe(&mut sw.world)?.percept;
    let k = seen.intrinsics;
    let mut canvas = Canvas::new(k.width, k.height, [0; 3]);
    if depth {
        let rgb: Vec<u8> = seen.depth_m.iter().flat_map(|z| depth_colour(*z)).collect();
        canvas.blit(0, 0, k.width, k.height, &rgb);
    } else {
        canvas.blit(0, 0, k.width, k.height, &seen.rgb);
    }
    for o in &scene.objects {
        let centre = Pose::from(&o.pose).translation.vector;
        if let Some((u, v)) = k.project(&seen.camera.to_camera(&centre.into())) {
            canvas.line((u - 9.0, v), (u + 9.0, v), 2, CROSS_RGB);
            canvas.line((u, v - 9.0), (u, v + 9.0), 2, CROSS_RGB);
        }
    }
    Ok(canvas)
}

/// The calibration crosses of [`robot_view`].
const CROSS_RGB: [u8; 3] = [0, 255, 255];
/// Depths [`robot_view`] spreads over its grey levels, metres.
const DEPTH_SPAN_M: (f32, f32) = (0.6, 1.6);

fn depth_colour(z: f32) -> [u8; 3] {
    if z <= 0.0 {
        return [200, 30, 30];
    }
    let t = ((z - DEPTH_SPAN_M.0) / (DEPTH_SPAN_M.1 - DEPTH_SPAN_M.0)).clamp(0.0, 1.0);
    let grey = (255.0 * (1.0 - t)).round() as u8;
    [grey; 3]
}

fn scene_rgb(scene: &SceneFile, library: &Library, lib_dir: &Path) -> Result<Vec<u8>, ShowError> {
    let mut sw = scene_world(scene, library, lib_dir, RenderQuality::default())?;
    let mut renderer = Renderer::new(&sw.world)?;
    Ok(renderer.render_rgbd(&mut sw.world)?.0)
}

/// The view with the instruction's target and anchors ringed.
fn marked_view(
    scene: &SceneFile,
    library: &Library,
    view: &SceneView,
    rgb: &[u8],
    instruction: &Instruction,
) -> Canvas {
    let rig = scene_camera(&scene.camera);
    let k = rig.intrinsics;
    let mut canvas = Canvas::new(k.width, k.height, [0; 3]);
    canvas.blit(0, 0, k.width, k.height, rgb);
    let records = scene.records(library);
    let ring = |canvas: &mut Canvas, i: usize, colour: [u8; 3]| {
        let pose = Pose::from(&scene.objects[i].pose);
        let size = records[i].size;
        let corners: Vec<(f64, f64)> = (0..8)
            .filter_map(|c| {
                let local = Vector3::new(
                    if c & 1 == 0 { -0.5 } else { 0.5 } * size[0],
                    if c & 2 == 0 { -0.5 } else { 0.5 } * size[1],
                    if c & 4 == 0 { -0.5 } else { 0.5 } * size[2],
                );
                let world = pose.transform_point(&local.into());
                k.project(&rig.actual.to_camera(&world))
            })
            .collect();
        let lo = corners
            .iter()
            .fold((f64::MAX, f64::MAX), |a, p| (a.0.min(p.0), a.1.min(p.1)));
        let hi = corners
            .iter()
            .fold((f64::MIN, f64::MIN), |a, p| (a.0.max(p.0), a.1.max(p.1)));
        canvas.outline(
            (lo.0 - 3.0, lo.1 - 3.0),
            (hi.0 + 3.0, hi.1 + 3.0),
            4,
            colour,
        );
    };
    if let Some(relation) = &instruction.parts.relation {
        for anchor in &relation.anchors {
            for i in view.anchor(anchor) {
                ring(&mut canvas, i, ANCHOR_RGB);
            }
        }
    }
    if let Some(t) = scene
        .objects
        .iter()
        .position(|o| o.id == instruction.target)
    {
        ring(&mut canvas, t, TARGET_RGB);
    }
    canvas
}

/// The instruction's id, type and words (wrapped), and what the resolver makes of them.
fn caption(view: &SceneView, instruction: &Instruction) -> Vec<String> {
    const WIDTH: usize = 52;
    let mut lines = vec![format!(
        "{} ({}) target {}",
        instruction.id,
        instruction.kind.letter(),
        instruction.target
    )];
    let mut line = String::new();
    for word in instruction.text.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > WIDTH {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    lines.push(line);
    let resolved = view.resolve(&instruction.parts);
    if resolved != [instruction.target.as_str()] {
        lines[0].push_str(&format!("  RESOLVES TO [{}]", resolved.join(", ")));
    }
    lines.truncate(PANEL_TEXT_LINES as usize);
    lines
}
