//! A world's model written out as a folder MuJoCo itself opens: `scene.xml` with every file it
//! names copied beside it under `assets/` and named by relative path.

use super::world::World;
use std::path::{Path, PathBuf};

/// The XML file's name in an exported folder.
pub const SCENE_XML: &str = "scene.xml";

/// Writes `world`'s exact model to `dir` (created if missing); gives the XML's path.
pub fn export_mjcf(world: &World, dir: &Path) -> std::io::Result<PathBuf> {
    let assets = dir.join("assets");
    std::fs::create_dir_all(&assets)?;
    let mut xml = String::new();
    let mut copied: Vec<(String, String)> = Vec::new();
    let mut rest = world.mjcf();
    const KEY: &str = " file=\"";
    while let Some(at) = rest.find(KEY) {
        let start = at + KEY.len();
        let Some(len) = rest[start..].find('"') else {
            break;
        };
        let source = &rest[start..start + len];
        let local = match copied.iter().find(|(s, _)| s == source) {
            Some((_, local)) => local.clone(),
            None => {
                let local = asset_name(source, copied.len());
                std::fs::copy(source, assets.join(&local))
                    .map_err(|e| std::io::Error::new(e.kind(), format!("copying {source}: {e}")))?;
                copied.push((source.to_string(), local.clone()));
                local
            }
        };
        xml.push_str(&rest[..start]);
        xml.push_str("assets/");
        xml.push_str(&local);
        rest = &rest[start + len..];
    }
    xml.push_str(rest);
    let path = dir.join(SCENE_XML);
    crate::files::write_atomically(&path, xml.as_bytes())?;
    Ok(path)
}

/// A file name unique within the folder: the `n`th file keeps its own name behind its number.
fn asset_name(source: &str, n: usize) -> String {
    let base = Path::new(source)
        .file_name()
        .map(|b| b.to_string_lossy().to_string())
        .unwrap_or_else(|| "asset".into());
    format!("{n:03}_{base}")
}
