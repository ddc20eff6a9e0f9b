//! A run's folder as the run fills it: `plan.json` first (what the run is), then
//! `episodes/<scene>.json` as each scene finishes (each written whole), the tables last. A killed
//! run's folder is resumed from what is complete; shards' folders are merged from the same files.

use super::episode::EpisodeRecord;
use super::provenance::Identity;
use super::shard::Shard;
use crate::files::write_atomically;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The plan file's name in a run's folder.
pub const PLAN_FILE: &str = "plan.json";
/// The folder of per-scene episode files in a run's folder.
pub const EPISODES_DIR: &str = "episodes";
/// What a plan file says made it.
const PLAN_KIND: &str = "langgrasp bench";

/// What a run is: everything that decides its files. A folder is resumed only by the same plan.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Plan {
    /// Always `langgrasp bench`: says which command made the folder.
    pub kind: String,
    /// Versions, methods and the whole run's scenes.
    pub identity: Identity,
    /// Whether the run writes a picture per episode.
    pub images: bool,
    /// The share of the scenes this folder holds (`None`: all).
    pub shard: Option<Shard>,
    /// The master seed the scenes were generated from (`--scene-seed`), if any.
    pub scene_seed: Option<u64>,
}

/// One scene's finished episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneEpisodes {
    /// The scene's name.
    pub scene: String,
    /// sha256 of the scene file the episodes ran on.
    pub sha256: String,
    /// Its episodes, in instruction, method order.
    pub episodes: Vec<EpisodeRecord>,
}

impl Plan {
    /// A bench plan.
    pub fn new(
        identity: Identity,
        images: bool,
        shard: Option<Shard>,
        scene_seed: Option<u64>,
    ) -> Plan {
        Plan {
            kind: PLAN_KIND.into(),
            identity,
            images,
            shard,
            scene_seed,
        }
    }

    /// Episodes per scene of the whole run, in run order.
    pub fn scene_episodes(&self) -> Vec<usize> {
        let methods = self.identity.methods.len();
        self.identity
            .scenes
            .iter()
            .map(|s| s.instructions * methods)
            .collect()
    }

    /// The indices of the scenes this plan runs, in run order.
    pub fn scene_indices(&self) -> Vec<usize> {
        match self.shard {
            Some(shard) => shard.scenes(&self.scene_episodes()),
            None => (0..self.identity.scenes.len()).collect(),
        }
    }

    /// How `other` differs, one phrase per difference (empty when the same run).
    pub fn differences(&self, other: &Plan) -> Vec<String> {
        let mut out = self.identity.versions.differences(&other.identity.versions);
        out.extend(self.identity.input_differences(&other.identity));
        if self.images != other.images {
            out.push(format!("--images {} vs {}", self.images, other.images));
        }
        if self.shard != other.shard {
            let show = |s: Option<Shard>| s.map_or("none".into(), |s| s.to_string());
            out.push(format!(
                "--shard {} vs {}",
                show(self.shard),
                show(other.shard)
            ));
        }
        if self.scene_seed != other.scene_seed {
            out.push(format!(
                "--scene-seed {:?} vs {:?}",
                self.scene_seed, other.scene_seed
            ));
        }
        out
    }
}

/// Why a folder cannot be used.
pub type FolderError = String;

/// Reads `dir`'s plan, if it has one.
pub fn read_plan(dir: &Path) -> Result<Option<Plan>, FolderError> {
    let path = dir.join(PLAN_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let plan: Plan = serde_json::from_str(&text).map_err(|e| {
        format!(
            "{} is not a langgrasp bench plan ({e}): give a new or empty --out folder",
            path.display()
        )
    })?;
    if plan.kind != PLAN_KIND {
        return Err(format!(
            "{} was written by `{}`, not `{PLAN_KIND}`: give a new or empty --out folder",
            path.display(),
            plan.kind
        ));
    }
    Ok(Some(plan))
}

/// Entries a fresh run's folder may already hold: generated scenes (`--scene-seed` writes them
/// first) and the `.part` files of a write a kill interrupted.
fn allowed_before_plan(name: &str) -> bool {
    name == "scenes" || name.ends_with(".part")
}

/// Checks that `out` is new, empty, or a folder of the same run (resumed); for `--scene-seed`,
/// before scenes are generated into it, `plan` may be `None` and only the seed is checked.
pub fn check_folder(
    out: &Path,
    plan: Option<&Plan>,
    scene_seed: Option<u64>,
) -> Result<(), FolderError> {
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        return Err(format!(
            "--out {} is a file, not a folder: give a folder (it is created if missing)",
            out.display()
        ));
    }
    match read_plan(out)? {
        Some(old) => {
            let differences = match plan {
                Some(plan) => plan.differences(&old),
                None if old.scene_seed != scene_seed => vec![format!(
                    "--scene-seed {scene_seed:?} vs {:?}",
                    old.scene_seed
                )],
                None => Vec::new(),
            };
            if differences.is_empty() {
                Ok(())
            } else {
                Err(format!(
                    "{} holds another run ({}): resume it with the same options, or give a new --out folder",
                    out.display(),
                    differences.join("; ")
                ))
            }
        }
        None => {
            let foreign = std::fs::read_dir(out)
                .map_err(|e| format!("{}: {e}", out.display()))?
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().to_string())
                .find(|n| !allowed_before_plan(n));
            match foreign {
                Some(name) => Err(format!(
                    "{} holds {name} but no {PLAN_FILE}, so it is not a langgrasp bench run this version can resume: give a new or empty --out folder",
                    out.display()
                )),
                None => Ok(()),
            }
        }
    }
}

/// Writes the plan (before the first episode).
pub fn write_plan(out: &Path, plan: &Plan) -> std::io::Result<PathBuf> {
    let path = out.join(PLAN_FILE);
    let text = serde_json::to_string_pretty(plan).expect("plans serialise") + "\n";
    write_atomically(&path, text.as_bytes())?;
    Ok(path)
}

fn scene_file(out: &Path, scene: &str) -> PathBuf {
    out.join(EPISODES_DIR).join(format!("{scene}.json"))
}

/// Writes one finished scene's episodes, whole.
pub fn write_scene(out: &Path, scene: &SceneEpisodes) -> std::io::Result<PathBuf> {
    let path = scene_file(out, &scene.scene);
    let text = serde_json::to_string(scene).expect("episodes serialise") + "\n";
    write_atomically(&path, text.as_bytes())?;
    Ok(path)
}

/// The finished episodes of scene `index` of `plan` in `out`, if that scene finished; an
/// episode file that does not belong to the plan is an error naming it.
pub fn read_scene(
    out: &Path,
    plan: &Plan,
    index: usize,
) -> Result<Option<Vec<EpisodeRecord>>, FolderError> {
    let record = &plan.identity.scenes[index];
    let path = scene_file(out, &record.name);
    if !path.exists() {
        return Ok(None);
    }
    let bad = |why: String| {
        format!(
            "{}: {why}; delete it to run the scene again",
            path.display()
        )
    };
    let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
    let scene: SceneEpisodes = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if scene.scene != record.name || scene.sha256 != record.sha256 {
        return Err(bad(format!(
            "it holds {} (sha256 {}…), not {} (sha256 {}…)",
            scene.scene,
            super::provenance::short(&scene.sha256),
            record.name,
            super::provenance::short(&record.sha256)
        )));
    }
    let expected = record.instructions * plan.identity.methods.len();
    if scene.episodes.len() != expected {
        return Err(bad(format!(
            "{} episodes, not the {expected} of the plan",
            scene.episodes.len()
        )));
    }
    Ok(Some(scene.episodes))
}

/// A finished run's folder: its plan and every episode of its scenes, in run order.
pub fn read_finished(dir: &Path) -> Result<(Plan, Vec<EpisodeRecord>), FolderError> {
    let plan = read_plan(dir)?.ok_or_else(|| {
        format!(
            "{} has no {PLAN_FILE}: give the --out folder of a `langgrasp bench` run",
            dir.display()
        )
    })?;
    let mut episodes = Vec::new();
    for i in plan.scene_indices() {
        match read_scene(dir, &plan, i)? {
            Some(e) => episodes.extend(e),
            None => {
                return Err(format!(
                    "{} has not finished {}: run the same `langgrasp bench --out` again to finish it",
                    dir.display(),
                    plan.identity.scenes[i].name
                ));
            }
        }
    }
    Ok((plan, episodes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Deserialize)]
    struct Floats {
        #[serde(with = "crate::bench::exact_float")]
        a: f64,
        #[serde(with = "crate::bench::exact_float::option")]
        b: Option<f64>,
        #[serde(with = "crate::bench::exact_float::option")]
        c: Option<f64>,
    }

    #[test]
    fn floats_read_back_bit_for_bit() {
        let mut x = 0.1f64;
        for i in 0..2000 {
            x = (x * 1.618_033_988_7 + f64::from(i) * 1e-7).fract() * 10f64.powi(i % 9 - 3);
            let f = Floats {
                a: x,
                b: Some(-x / 3.0),
                c: None,
            };
            let back: Floats = serde_json::from_str(&serde_json::to_string(&f).unwrap()).unwrap();
            assert_eq!(back.a.to_bits(), x.to_bits());
            assert_eq!(back.b.unwrap().to_bits(), (-x / 3.0).to_bits());
            assert!(back.c.is_none());
        }
    }
}
