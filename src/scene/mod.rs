//! Benchmark scenes as data: seeded five-object arrangements, their instructions in the
//! paper's five description types, and the referent resolver that defines the spatial words.
//!
//! - [`file`]: the scene file and its checks; [`parts`]: what an instruction says;
//! - [`resolve`]: which objects satisfy the parts (the one definition of the spatial words);
//! - [`instructions`] and [`wording`]: generating instructions that mean their target alone;
//! - [`generate`]: seeded placement, physics settling, visibility, and the scene files written;
//! - [`props`]: things on the table no instruction names (the suite's distractors and
//!   occluders);
//! - [`world`]: a scene as a MuJoCo world (and the default world of props); [`show`]: the scene
//!   drawn for a person to check;
//! - [`perturb`]: the robustness suite's shifts of a clean scene, factor by factor, and [`shift`]:
//!   what a shifted scene file records of its shift; [`distract`]: its props added; [`reword`]: the suite's held-out wording;
//! - [`lexicon`]: the committed word lexicon, its training half and its held-out half.

pub mod distract;
pub mod file;
pub mod generate;
pub mod instructions;
pub mod lexicon;
pub mod parts;
pub mod perturb;
pub mod props;
pub mod resolve;
pub mod reword;
pub mod shift;
pub mod show;
pub mod wording;
pub mod world;

pub use file::{Instruction, InstructionType, SceneError, SceneFile, SceneObject};
pub use generate::{generate_scene, scene_seed};
pub use parts::{Anchor, Attribute, Location, Parts, Relation, RelationWord};
pub use resolve::SceneView;
pub use world::{SceneWorld, default_world, scene_world};

use std::path::{Path, PathBuf};

/// The committed scenes folder of this checkout.
pub fn default_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// The file name of scene `k` (1-based).
pub fn scene_file_name(k: usize) -> String {
    format!("scene_{k:02}.json")
}

/// The scene files in `dir`, sorted by name.
pub fn scene_files(dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let entries = std::fs::read_dir(dir).map_err(|e| SceneError::Read {
        path: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "json")
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("scene_"))
        })
        .collect();
    files.sort();
    Ok(files)
}
