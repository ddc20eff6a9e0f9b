//! The contact sheet: every instance of a split rendered in the simulator, one labelled tile each.

use super::library::{Library, LibraryError, ObjectRecord, Split, object_body, upright_pose};
use crate::geometry::{CameraPose, Point3};
use crate::imaging::Canvas;
use crate::sim::{CameraRig, RenderError, RenderQuality, Renderer, SimError, TABLE, WorldBuilder};
use std::path::Path;

/// Tile size in the sheet (a 640×480 render averaged down 4×).
const TILE: (u32, u32) = (160, 120);
/// Label strip under each tile.
const LABEL_H: u32 = 22;
/// Tiles per row.
const COLUMNS: u32 = 11;

/// Errors while making a contact sheet.
#[derive(Debug, thiserror::Error)]
pub enum SheetError {
    /// Reading the library failed.
    #[error(transparent)]
    Library(#[from] LibraryError),
    /// The world would not build.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// Renders one instance alone on the table, the camera framing it from the front and above.
fn render_tile(dir: &Path, record: &ObjectRecord) -> Result<Vec<u8>, SheetError> {
    let mut builder = WorldBuilder::tabletop(RenderQuality::default());
    let (x, y) = (TABLE.centre_xy[0] - 0.1, 0.0);
    // Turned so that a mug's handle points to the camera's right.
    let pose = upright_pose(record, x, y, TABLE.top_z, -std::f64::consts::FRAC_PI_2);
    let (assets, body) = object_body(dir, record, "object", &pose, None)?;
    assets.into_iter().for_each(|a| {
        builder.add_asset(a);
    });
    builder.add_body(body);
    let target = Point3::new(x, y, TABLE.top_z + record.size[1] / 2.0);
    let reach = 1.7 * record.scale.max(0.12);
    let eye = target + nalgebra::Vector3::new(-0.8, 0.0, 0.5).normalize() * reach;
    let mut rig = CameraRig::d415_on_base();
    rig.actual = CameraPose::looking_at(eye, target);
    rig.calibrated = rig.actual;
    builder.set_camera(rig);
    let mut world = builder.build()?;
    let (rgb, _) = Renderer::new(&world)?.render_rgbd(&mut world)?;
    Ok(downsample4(&rgb, 640, 480))
}

fn downsample4(rgb: &[u8], w: usize, h: usize) -> Vec<u8> {
    let (tw, th) = (w / 4, h / 4);
    let mut out = vec![0u8; 3 * tw * th];
    for ty in 0..th {
        for tx in 0..tw {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..4 {
                    for dx in 0..4 {
                        sum += rgb[3 * ((4 * ty + dy) * w + 4 * tx + dx) + c] as u32;
                    }
                }
                out[3 * (ty * tw + tx) + c] = (sum / 16) as u8;
            }
        }
    }
    out
}

/// Renders every instance of `split` into one labelled sheet.
pub fn contact_sheet(dir: &Path, library: &Library, split: Split) -> Result<Canvas, SheetError> {
    let records: Vec<&ObjectRecord> = library
        .objects
        .iter()
        .filter(|o| o.split == split)
        .collect();
    let rows = (records.len() as u32).div_ceil(COLUMNS);
    let mut sheet = Canvas::new(COLUMNS * TILE.0, rows * (TILE.1 + LABEL_H), [250, 250, 250]);
    for (i, record) in records.iter().enumerate() {
        let (col, row) = (i as u32 % COLUMNS, i as u32 / COLUMNS);
        let (x, y) = (col * TILE.0, row * (TILE.1 + LABEL_H));
        sheet.blit(x, y, TILE.0, TILE.1, &render_tile(dir, record)?);
        sheet.text(x + 3, y + TILE.1 + 2, 1, &record.id, [20, 20, 20]);
        sheet.text(x + 3, y + TILE.1 + 12, 1, &record.colour.name, [90, 90, 90]);
    }
    Ok(sheet)
}
