//! `langgrasp merge`: the folders of a run's shards joined into the whole run's folder, whose
//! tables are those an unsharded run writes.

use super::episode::EpisodeRecord;
use super::run::{BenchError, BenchResult, run_record, write_results};
use super::shard::Shard;
use super::store::{self, Plan, SceneEpisodes};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Joins the shard folders `dirs` into `out`: every scene of the run exactly once, from
/// folders of the same run (versions, methods, scenes, options).
pub fn merge_runs(dirs: &[PathBuf], out: &Path, command: &str) -> Result<BenchResult, BenchError> {
    let started = Instant::now();
    let fail = |why: String| BenchError::Folder(why);
    let plans = dirs
        .iter()
        .map(|d| match store::read_plan(d) {
            Ok(Some(plan)) => Ok(plan),
            Ok(None) => Err(format!(
                "{} has no {}: give the --out folders of `langgrasp bench --shard` runs",
                d.display(),
                store::PLAN_FILE
            )),
            Err(e) => Err(e),
        })
        .collect::<Result<Vec<Plan>, String>>()
        .map_err(fail)?;
    let Some(first) = plans.first() else {
        return Err(fail("merge needs at least one folder".into()));
    };
    let merged = Plan {
        shard: None,
        ..first.clone()
    };
    for (dir, plan) in dirs.iter().zip(&plans) {
        let differences = merged.differences(&Plan {
            shard: None,
            ..plan.clone()
        });
        if !differences.is_empty() {
            return Err(fail(format!(
                "{} is another run than {} ({}): merge only the shards of one run",
                dir.display(),
                dirs[0].display(),
                differences.join("; ")
            )));
        }
    }
    // Before anything is written there: the folder must be new, empty or this run's.
    store::check_folder(out, Some(&merged), merged.scene_seed).map_err(fail)?;
    let mut episodes: Vec<EpisodeRecord> = Vec::new();
    let mut scenes = Vec::new();
    let mut sources = Vec::new();
    for (i, scene) in merged.identity.scenes.iter().enumerate() {
        let mut found: Option<(&PathBuf, Vec<EpisodeRecord>)> = None;
        for (dir, plan) in dirs.iter().zip(&plans) {
            if let Some(e) = store::read_scene(dir, plan, i).map_err(fail)? {
                if let Some((other, _)) = &found {
                    return Err(fail(format!(
                        "{} is in both {} and {}: give each shard's folder once",
                        scene.name,
                        other.display(),
                        dir.display()
                    )));
                }
                found = Some((dir, e));
            }
        }
        let Some((dir, e)) = found else {
            let owner = plans
                .iter()
                .find_map(|p| p.shard)
                .and_then(|s| {
                    (0..s.count)
                        .map(|index| Shard { index, ..s })
                        .find(|s| s.scenes(&merged.scene_episodes()).contains(&i))
                })
                .map_or(String::new(), |s| format!(" (it falls to shard {s})"));
            return Err(fail(format!(
                "{} is in none of the folders{owner}: run or finish that shard and give its folder",
                scene.name
            )));
        };
        sources.push((dir, scene.name.as_str()));
        scenes.push(SceneEpisodes {
            scene: scene.name.clone(),
            sha256: scene.sha256.clone(),
            episodes: e.clone(),
        });
        episodes.extend(e);
    }
    // Every scene found once: only now is anything written, the plan first.
    let write = |path: PathBuf, error| BenchError::Write { path, error };
    store::write_plan(out, &merged).map_err(|e| write(out.join(store::PLAN_FILE), e))?;
    for (dir, scene) in sources {
        copy_images(dir, out, scene)?;
    }
    for scene in &scenes {
        store::write_scene(out, scene).map_err(|e| write(out.join(store::EPISODES_DIR), e))?;
    }
    let wall_s = started.elapsed().as_secs_f64();
    let mut record = run_record(command, &merged, None, &episodes, wall_s);
    record["merged_from"] = dirs
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .into();
    let files = write_results(out, &episodes, &record)?;
    Ok(BenchResult {
        episodes,
        wall_s,
        files,
    })
}

/// Copies a shard's episode pictures of `scene`, if it wrote any.
fn copy_images(from: &Path, out: &Path, scene: &str) -> Result<(), BenchError> {
    let dir = from.join("images");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Ok(());
    };
    let prefix = format!("{scene}_");
    for entry in entries.filter_map(|e| e.ok()) {
        let name = entry.file_name();
        if !name.to_string_lossy().starts_with(&prefix) {
            continue;
        }
        let to = out.join("images").join(&name);
        let bytes = std::fs::read(entry.path()).map_err(|error| BenchError::Write {
            path: entry.path(),
            error,
        })?;
        crate::files::write_atomically(&to, &bytes)
            .map_err(|error| BenchError::Write { path: to, error })?;
    }
    Ok(())
}
