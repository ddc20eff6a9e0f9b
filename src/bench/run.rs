//! `langgrasp bench`: every scene × instruction × method, scenes in parallel, results identical
//! whatever the number of jobs, tables written whole at the end.

use super::episode::{EpisodeOutcome, EpisodeRecord, SceneContext, run_episode};
use super::images::episode_strip;
use super::method::Method;
use super::report;
use crate::files::write_atomically;
use crate::objects::Library;
use crate::scene::{SceneError, SceneFile, scene_files, scene_world};
use crate::sim::{DepthSensor, RenderQuality, Renderer, transparent_geoms};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Physics time given to a loaded scene before its frame is taken, seconds (contacts form
/// again after the settled poses are loaded).
pub const START_SETTLE_S: f64 = 0.3;

/// What a run does.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Folder of scene_*.json.
    pub scenes_dir: PathBuf,
    /// Object library folder.
    pub objects_dir: PathBuf,
    /// Learned models folder (for methods with learned stages).
    pub models_dir: PathBuf,
    /// Methods, in table order.
    pub methods: Vec<Method>,
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (scenes run in parallel).
    pub jobs: usize,
    /// Write a PNG strip per episode.
    pub images: bool,
    /// The command line, for run.json.
    pub command: String,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A scene file is bad.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The library could not be read.
    #[error(transparent)]
    Library(#[from] crate::objects::LibraryError),
    /// No scenes.
    #[error("{0} has no scene_*.json files: run `langgrasp scenes generate` or pass --scenes")]
    NoScenes(PathBuf),
    /// A scene could not be simulated or rendered.
    #[error("{scene}: {why}")]
    SceneRun {
        /// Scene name.
        scene: String,
        /// What failed.
        why: String,
    },
    /// Writing results failed.
    #[error("writing {path}: {source}")]
    Write {
        /// File.
        path: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
    /// The thread pool could not start.
    #[error("cannot start {0} worker threads")]
    Threads(usize),
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct BenchResult {
    /// Every episode, in scene, instruction, method order.
    pub episodes: Vec<EpisodeRecord>,
    /// Wall time, seconds.
    pub wall_s: f64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Loads the scenes named in `dir` (all checked before anything runs).
pub fn load_scenes(dir: &Path, library: &Library) -> Result<Vec<(String, SceneFile)>, BenchError> {
    let files = scene_files(dir)?;
    if files.is_empty() {
        return Err(BenchError::NoScenes(dir.to_path_buf()));
    }
    files
        .iter()
        .map(|f| {
            let name = f
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default();
            Ok((name, SceneFile::load(f, library)?))
        })
        .collect()
}

/// Episodes a run of `scenes` × `methods` will have.
pub fn episode_count(scenes: &[(String, SceneFile)], methods: &[Method]) -> usize {
    scenes
        .iter()
        .map(|(_, s)| s.instructions.len())
        .sum::<usize>()
        * methods.len()
}

/// Runs the benchmark; `on_episode` is called after each episode (for a progress bar).
pub fn run_bench(
    opts: &BenchOptions,
    on_episode: &(dyn Fn() + Sync),
) -> Result<BenchResult, BenchError> {
    let started = Instant::now();
    let library = Library::load(&opts.objects_dir)?;
    let scenes = load_scenes(&opts.scenes_dir, &library)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|_| BenchError::Threads(opts.jobs))?;
    let per_scene: Vec<Result<Vec<EpisodeRecord>, BenchError>> = pool.install(|| {
        scenes
            .par_iter()
            .map(|(name, scene)| run_scene(opts, &library, name, scene, on_episode))
            .collect()
    });
    let mut episodes = Vec::new();
    for r in per_scene {
        episodes.extend(r?);
    }
    let wall_s = started.elapsed().as_secs_f64();
    let files = write_results(opts, &scenes, &episodes, wall_s)?;
    Ok(BenchResult {
        episodes,
        wall_s,
        files,
    })
}

fn run_scene(
    opts: &BenchOptions,
    library: &Library,
    name: &str,
    scene: &SceneFile,
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<EpisodeRecord>, BenchError> {
    let fail = |why: String| BenchError::SceneRun {
        scene: name.to_string(),
        why,
    };
    let mut sw = scene_world(scene, library, &opts.objects_dir, RenderQuality::default())
        .map_err(|e| fail(e.to_string()))?;
    sw.world
        .step((START_SETTLE_S / crate::sim::TIMESTEP).round() as usize)
        .map_err(|e| fail(e.to_string()))?;
    let start = sw.world.snapshot();
    let mut renderer = Renderer::new(&sw.world).map_err(|e| fail(e.to_string()))?;
    let render_started = Instant::now();
    let frame = renderer
        .render(&mut sw.world)
        .map_err(|e| fail(e.to_string()))?;
    let render_ms = render_started.elapsed().as_secs_f64() * 1e3;
    let depth = DepthSensor::d415(scene.seed).measure(&frame, &transparent_geoms(sw.world.model()));
    let mut ctx = SceneContext {
        name: name.to_string(),
        scene,
        records: scene.records(library),
        world: sw,
        start,
        frame,
        depth,
        render_ms,
        executions: Default::default(),
        learned: None,
        models_dir: opts.models_dir.clone(),
    };
    let mut records = Vec::new();
    for instruction in &scene.instructions {
        for &method in &opts.methods {
            let outcome: EpisodeOutcome = run_episode(&mut ctx, instruction, method);
            if opts.images {
                let path = opts
                    .out
                    .join("images")
                    .join(format!("{name}_{}_{}.png", instruction.id, method.name));
                episode_strip(&mut ctx, &mut renderer, &outcome, &path)
                    .map_err(|e| fail(e.to_string()))?;
            }
            records.push(outcome.record);
            on_episode();
        }
    }
    Ok(records)
}

fn write_results(
    opts: &BenchOptions,
    scenes: &[(String, SceneFile)],
    episodes: &[EpisodeRecord],
    wall_s: f64,
) -> Result<Vec<PathBuf>, BenchError> {
    let mean = |f: &dyn Fn(&EpisodeRecord) -> f64| {
        if episodes.is_empty() {
            0.0
        } else {
            episodes.iter().map(f).sum::<f64>() / episodes.len() as f64
        }
    };
    // Episodes whose plan matched an earlier one's replay its run (physics_ms 0).
    let simulated: Vec<f64> = episodes
        .iter()
        .map(|e| e.physics_ms)
        .filter(|&t| t > 0.0)
        .collect();
    let run = serde_json::json!({
        "command": opts.command,
        "langgrasp": env!("CARGO_PKG_VERSION"),
        "mujoco": "3.17.0",
        "methods": opts.methods.iter().map(|m| m.name).collect::<Vec<_>>(),
        "scenes": scenes.iter().map(|(n, s)| serde_json::json!({"name": n, "seed": s.seed})).collect::<Vec<_>>(),
        "jobs": opts.jobs,
        "episodes": episodes.len(),
        "wall_s": wall_s,
        "mean_ms_per_episode": {
            "perception_and_planning": mean(&|e| e.plan_ms),
            "physics": mean(&|e| e.physics_ms),
        },
        "simulated_runs": simulated.len(),
        "mean_physics_ms_per_simulated_run": if simulated.is_empty() { 0.0 } else { simulated.iter().sum::<f64>() / simulated.len() as f64 },
        "mean_render_ms_per_scene": mean(&|e| e.render_ms),
        "finished_unix_s": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
    });
    let outputs = [
        ("episodes.csv", report::episodes_csv(episodes)),
        ("timings.csv", report::timings_csv(episodes)),
        ("summary.csv", report::summary_csv(episodes)),
        ("table.csv", report::table_csv(episodes)),
        ("table.md", report::table_md(episodes)),
        // Last: its presence says the run finished.
        (
            "run.json",
            serde_json::to_string_pretty(&run).expect("JSON values serialise") + "\n",
        ),
    ];
    let mut files = Vec::new();
    for (name, text) in outputs {
        let path = opts.out.join(name);
        write_atomically(&path, text.as_bytes()).map_err(|source| BenchError::Write {
            path: path.clone(),
            source,
        })?;
        files.push(path);
    }
    Ok(files)
}

/// A UTC timestamp for folder names, `YYYYMMDD-HHMMSS`.
pub fn utc_timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}
