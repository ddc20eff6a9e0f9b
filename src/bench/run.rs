//! `langgrasp bench`: every scene × instruction × method, scenes in parallel over workers that
//! each build every method's stages once, results identical whatever the number of jobs,
//! tables written whole at the end. Everything that can be wrong with the configuration fails
//! before the first episode.

use super::episode::{EpisodeOutcome, EpisodeRecord, SceneRun, run_episode};
use super::html;
use super::images::{episode_strip, image_name};
use super::provenance::{self, Identity, Versions};
use super::report;
use super::shard::Shard;
use super::store::{self, Plan, SceneEpisodes};
use crate::files::write_atomically;
use crate::method::{Method, Stages};
use crate::metrics::handle_visible;
use crate::objects::Library;
use crate::perception::onnx::ModelError;
use crate::perception::stages::LabelledInstance;
use crate::perception::stages::TargetTruth;
use crate::scene::{SceneError, SceneFile, scene_files, scene_world};
use crate::sim::{Camera, RenderQuality};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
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
    /// The master seed the scenes were generated from, when the run made its own
    /// (`--scene-seed`), for run.json.
    pub scene_seed: Option<u64>,
    /// Run only this share of the scenes (`--shard I/N`).
    pub shard: Option<Shard>,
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
    /// No methods.
    #[error("no methods to run: give --method or --compose")]
    NoMethods,
    /// Two methods share a name.
    #[error("method `{0}` is given twice")]
    RepeatedMethod(String),
    /// A method's stage could not be built (a model missing, unreadable or of the wrong shape).
    #[error("method `{method}`: {error}")]
    Stage {
        /// The method.
        method: String,
        /// What failed.
        error: ModelError,
    },
    /// The output folder cannot take this run (a file, another run's folder, a bad episode
    /// file), or shards' folders do not make one run.
    #[error("{0}")]
    Folder(String),
    /// A model or scene file could not be read to record its sha256.
    #[error("recording the run's inputs: {0}")]
    Record(std::io::Error),
    /// A scene could not be simulated or rendered.
    #[error("{scene}: {why}")]
    SceneRun {
        /// Scene name.
        scene: String,
        /// What failed.
        why: String,
    },
    /// Writing results failed.
    #[error("writing {path}: {error}")]
    Write {
        /// File.
        path: PathBuf,
        /// OS error.
        error: std::io::Error,
    },
    /// Scenes could not be generated.
    #[error("generating scenes: {0}")]
    Generate(String),
    /// A paraphrase file is unreadable or does not fit the scenes.
    #[error("{path}: {why}")]
    Paraphrases {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the entry.
        why: String,
    },
    /// A worker thread died.
    #[error("a benchmark worker stopped unexpectedly: {0}")]
    Worker(String),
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

/// Checks everything a run needs before its first episode or file: the output folder, the
/// methods, and every stage of every method built once (models loaded and checked).
pub fn check_options(opts: &BenchOptions) -> Result<(), BenchError> {
    store::check_folder(&opts.out, None, opts.scene_seed).map_err(BenchError::Folder)?;
    prepare_workers(opts, 1).map(|_| ())
}

/// `bench --scene-seed SEED --count COUNT`: after the options are checked, generates the scenes
/// into the run's folder (`OUT/scenes`) and points `opts` at them, so that the run carries the
/// scenes it ran on; `on_scene` hears each one.
pub fn use_generated_scenes(
    opts: &mut BenchOptions,
    library: &Library,
    seed: u64,
    count: usize,
    on_scene: &(dyn Fn() + Sync),
) -> Result<(), BenchError> {
    if count == 0 {
        return Err(BenchError::Generate(
            "--count 0: give at least one scene".into(),
        ));
    }
    check_options(opts)?;
    let dir = opts.out.join("scenes");
    opts.scenes_dir = generate_scene_set(
        library,
        &opts.objects_dir,
        seed,
        count,
        &dir,
        opts.jobs,
        on_scene,
    )?;
    Ok(())
}

/// Generates `count` scenes of master seed `seed` (as `langgrasp scenes generate --seed`) into
/// `dir` on `jobs` threads, for a run on scenes nobody tuned for; gives the folder. The files do
/// not depend on `jobs`.
pub fn generate_scene_set(
    library: &Library,
    objects_dir: &Path,
    seed: u64,
    count: usize,
    dir: &Path,
    jobs: usize,
    on_scene: &(dyn Fn() + Sync),
) -> Result<PathBuf, BenchError> {
    let planned = crate::scene::generate::planned_scenes(dir, Some(count), Some(seed))
        .map_err(|e| BenchError::Generate(e.to_string()))?;
    crate::scene::generate::write_scenes(&planned, library, objects_dir, jobs, on_scene)
        .map_err(|e| BenchError::Generate(e.to_string()))?;
    Ok(dir.to_path_buf())
}

/// Checks the methods (some, each named once) and builds every method's stages, models loaded
/// and checked: one set per worker.
pub fn prepare_workers(
    opts: &BenchOptions,
    workers: usize,
) -> Result<Vec<Vec<Stages>>, BenchError> {
    if opts.methods.is_empty() {
        return Err(BenchError::NoMethods);
    }
    for (i, m) in opts.methods.iter().enumerate() {
        if opts.methods[..i].iter().any(|o| o.name == m.name) {
            return Err(BenchError::RepeatedMethod(m.name.clone()));
        }
    }
    (0..workers.max(1))
        .map(|_| {
            opts.methods
                .iter()
                .map(|m| {
                    Stages::build(&m.composition, &opts.models_dir).map_err(|error| {
                        BenchError::Stage {
                            method: m.name.clone(),
                            error,
                        }
                    })
                })
                .collect()
        })
        .collect()
}

/// A run ready to start: its plan, its scenes, what an earlier run in the same folder finished
/// and what is left.
pub struct PlannedRun {
    /// What the run is (written to OUT/plan.json before the first episode).
    pub plan: Plan,
    /// Every scene of the whole run, in run order.
    pub scenes: Vec<(String, SceneFile)>,
    /// The object library the scenes were read with.
    pub library: Library,
    /// Scenes of this run (its shard) already finished in the folder, by index.
    pub done: BTreeMap<usize, Vec<EpisodeRecord>>,
    /// Scenes of this run still to run, by index, in run order.
    pub to_run: Vec<usize>,
}

impl PlannedRun {
    /// Episodes still to run.
    pub fn episodes_to_run(&self) -> usize {
        let methods = self.plan.identity.methods.len();
        self.to_run
            .iter()
            .map(|&i| self.scenes[i].1.instructions.len() * methods)
            .sum()
    }

    /// Episodes already finished in the folder.
    pub fn episodes_done(&self) -> usize {
        self.done.values().map(Vec::len).sum()
    }
}

/// The run's identity: versions, methods, and the sha256 of every scene and model file.
pub fn identity(
    opts: &BenchOptions,
    scenes: &[(String, SceneFile)],
) -> Result<Identity, BenchError> {
    Ok(Identity {
        versions: Versions::current(&opts.models_dir, &opts.methods).map_err(BenchError::Record)?,
        methods: provenance::method_records(&opts.methods),
        scenes: provenance::scene_records(&opts.scenes_dir, scenes).map_err(BenchError::Record)?,
    })
}

/// Plans a run: its scenes and plan, the folder checked (new, empty, or the same run's, whose
/// finished scenes are kept), and what is left to run. Writes nothing.
pub fn plan_run(opts: &BenchOptions) -> Result<PlannedRun, BenchError> {
    let library = Library::load(&opts.objects_dir)?;
    let scenes = load_scenes(&opts.scenes_dir, &library)?;
    let plan = Plan::new(
        identity(opts, &scenes)?,
        opts.images,
        opts.shard,
        opts.scene_seed,
    );
    store::check_folder(&opts.out, Some(&plan), opts.scene_seed).map_err(BenchError::Folder)?;
    let mut done = BTreeMap::new();
    let mut to_run = Vec::new();
    for i in plan.scene_indices() {
        match store::read_scene(&opts.out, &plan, i).map_err(BenchError::Folder)? {
            Some(episodes) => {
                done.insert(i, episodes);
            }
            None => to_run.push(i),
        }
    }
    Ok(PlannedRun {
        plan,
        scenes,
        library,
        done,
        to_run,
    })
}

/// Runs the benchmark (planned, then run); `on_episode` is called after each episode.
pub fn run_bench(
    opts: &BenchOptions,
    on_episode: &(dyn Fn() + Sync),
) -> Result<BenchResult, BenchError> {
    let planned = plan_run(opts)?;
    run_planned(opts, planned, on_episode)
}

/// Runs what a plan has left, writing each scene's episodes as it finishes, then the tables of
/// the plan's scenes.
pub fn run_planned(
    opts: &BenchOptions,
    planned: PlannedRun,
    on_episode: &(dyn Fn() + Sync),
) -> Result<BenchResult, BenchError> {
    let started = Instant::now();
    let workers = if planned.to_run.is_empty() {
        Vec::new()
    } else {
        prepare_workers(opts, opts.jobs.clamp(1, planned.to_run.len()))?
    };
    run_planned_on(opts, planned, workers, started, on_episode).map(|(result, _)| result)
}

/// [`run_planned`] on workers already built for `opts`'s methods ([`prepare_workers`]), timed
/// from `started`; gives the workers back with the result, for the next run of the same
/// methods (the robustness suite's sets).
pub fn run_planned_on(
    opts: &BenchOptions,
    planned: PlannedRun,
    workers: Vec<Vec<Stages>>,
    started: Instant,
    on_episode: &(dyn Fn() + Sync),
) -> Result<(BenchResult, Vec<Vec<Stages>>), BenchError> {
    let write = |path: PathBuf, error| BenchError::Write { path, error };
    store::write_plan(&opts.out, &planned.plan)
        .map_err(|e| write(opts.out.join(store::PLAN_FILE), e))?;
    let PlannedRun {
        plan,
        scenes,
        library,
        mut done,
        to_run,
    } = planned;
    let todo: Vec<(usize, &(String, SceneFile))> =
        to_run.iter().map(|&i| (i, &scenes[i])).collect();
    let (per_scene, workers) = run_scenes(opts, &plan, &library, &todo, workers, on_episode)?;
    for (i, r) in to_run.iter().zip(per_scene) {
        done.insert(*i, r?);
    }
    let episodes: Vec<EpisodeRecord> = done.into_values().flatten().collect();
    let wall_s = started.elapsed().as_secs_f64();
    let record = run_record(&opts.command, &plan, Some(opts.jobs), &episodes, wall_s);
    let files = write_results(&opts.out, &episodes, &record)?;
    let result = BenchResult {
        episodes,
        wall_s,
        files,
    };
    Ok((result, workers))
}

type SceneResult = Result<Vec<EpisodeRecord>, BenchError>;

/// Each worker takes the next scene until none are left; results land by scene index, so they
/// do not depend on the number of workers.
fn run_scenes(
    opts: &BenchOptions,
    plan: &Plan,
    library: &Library,
    scenes: &[(usize, &(String, SceneFile))],
    workers: Vec<Vec<Stages>>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<(Vec<SceneResult>, Vec<Vec<Stages>>), BenchError> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<SceneResult>>> =
        Mutex::new((0..scenes.len()).map(|_| None).collect());
    let workers = std::thread::scope(|s| {
        let handles: Vec<_> = workers
            .into_iter()
            .map(|mut stages| {
                let (next, results) = (&next, &results);
                s.spawn(move || {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&(index, (name, scene))) = scenes.get(i) else {
                            break;
                        };
                        let r = run_scene(opts, library, name, scene, &mut stages, on_episode)
                            .and_then(|episodes| keep_scene(opts, plan, index, episodes));
                        results.lock().expect("no worker panics holding it")[i] = Some(r);
                    }
                    stages
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().map_err(|e| BenchError::Worker(panic_message(&e))))
            .collect::<Result<Vec<_>, _>>()
    })?;
    let results = results
        .into_inner()
        .expect("workers have finished")
        .into_iter()
        .map(|r| r.expect("every scene ran"))
        .collect();
    Ok((results, workers))
}

fn panic_message(e: &Box<dyn std::any::Any + Send>) -> String {
    e.downcast_ref::<String>()
        .cloned()
        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "panic".into())
}

/// A scene's world at its start state and the camera's look at it.
pub(crate) fn prepare_scene<'a>(
    library: &Library,
    objects_dir: &Path,
    name: &str,
    scene: &'a SceneFile,
) -> Result<(SceneRun<'a>, Camera), String> {
    let mut scene_world = scene_world(scene, library, objects_dir, RenderQuality::default())
        .map_err(|e| e.to_string())?;
    scene_world
        .world
        .settle(START_SETTLE_S)
        .map_err(|e| e.to_string())?;
    let start = scene_world.world.snapshot();
    let mut camera =
        Camera::new(&scene_world.world, scene.depth_sensor()).map_err(|e| e.to_string())?;
    let look_started = Instant::now();
    let observed = camera
        .observe(&mut scene_world.world)
        .map_err(|e| e.to_string())?;
    let render_ms = look_started.elapsed().as_secs_f64() * 1e3;
    let records = scene.records(library);
    let truths: Vec<TargetTruth> = records
        .iter()
        .enumerate()
        .map(|(i, r)| TargetTruth {
            body: scene_world.bodies[i].1,
            category: r.category,
            pose: scene_world.object_pose(i),
            size: r.size,
        })
        .collect();
    let labels = records
        .iter()
        .zip(&truths)
        .map(|(r, t)| LabelledInstance {
            index: t.body as u16,
            category: r.category,
            colour: r.colour.name.clone(),
        })
        .collect();
    let handle_visible = records
        .iter()
        .zip(&truths)
        .map(|(r, t)| {
            let mask: Vec<bool> = observed
                .truth
                .instance
                .iter()
                .map(|&b| b as usize == t.body)
                .collect();
            handle_visible(
                &observed.percept.intrinsics,
                &observed.truth.depth_m,
                &mask,
                &observed.truth.camera_actual,
                &t.pose,
                r,
            )
        })
        .collect();
    Ok((
        SceneRun {
            name: name.to_string(),
            scene,
            truths,
            labels,
            scene_world,
            start,
            observed,
            handle_visible,
            render_ms,
            executions: Vec::new(),
        },
        camera,
    ))
}

fn run_scene(
    opts: &BenchOptions,
    library: &Library,
    name: &str,
    scene: &SceneFile,
    stages: &mut [Stages],
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<EpisodeRecord>, BenchError> {
    let fail = |why: String| BenchError::SceneRun {
        scene: name.to_string(),
        why,
    };
    let (mut run, mut camera) =
        prepare_scene(library, &opts.objects_dir, name, scene).map_err(fail)?;
    let mut records = Vec::new();
    for instruction in &scene.instructions {
        for (method, stages) in opts.methods.iter().zip(stages.iter_mut()) {
            let outcome: EpisodeOutcome = run_episode(&mut run, stages, &method.name, instruction);
            if opts.images {
                let path =
                    opts.out
                        .join("images")
                        .join(image_name(name, &instruction.id, &method.name));
                episode_strip(&mut run, &mut camera, &outcome, &path)
                    .map_err(|e| fail(e.to_string()))?;
            }
            records.push(outcome.record);
            on_episode();
        }
    }
    Ok(records)
}

/// Writes a finished scene's episodes to the folder (whole), so that a killed run keeps it.
fn keep_scene(
    opts: &BenchOptions,
    plan: &Plan,
    index: usize,
    episodes: Vec<EpisodeRecord>,
) -> Result<Vec<EpisodeRecord>, BenchError> {
    let scene = SceneEpisodes {
        scene: plan.identity.scenes[index].name.clone(),
        sha256: plan.identity.scenes[index].sha256.clone(),
        episodes,
    };
    store::write_scene(&opts.out, &scene).map_err(|error| BenchError::Write {
        path: opts.out.join(store::EPISODES_DIR),
        error,
    })?;
    Ok(scene.episodes)
}

/// run.json: how the run was made (command, commit, machine, versions, inputs) and its
/// timings.
pub fn run_record(
    command: &str,
    plan: &Plan,
    jobs: Option<usize>,
    episodes: &[EpisodeRecord],
    wall_s: f64,
) -> serde_json::Value {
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
    let identity = &plan.identity;
    serde_json::json!({
        "command": command,
        "git": provenance::git_state(),
        "machine": provenance::machine(),
        "langgrasp": identity.versions.langgrasp,
        "mujoco": identity.versions.mujoco,
        "onnxruntime": identity.versions.onnxruntime,
        "identity": identity,
        "methods": identity.methods,
        "scenes": identity.scenes,
        "scene_seed": plan.scene_seed,
        "shard": plan.shard,
        "jobs": jobs,
        "episodes": episodes.len(),
        "wall_s": wall_s,
        "mean_ms_per_episode": {
            "perception_and_planning": mean(&|e| e.plan_ms),
            "perception": mean(&|e| e.perception_ms),
            "planning": mean(&|e| e.plan_ms - e.perception_ms),
            "physics": mean(&|e| e.physics_ms),
        },
        "simulated_runs": simulated.len(),
        "mean_physics_ms_per_simulated_run": if simulated.is_empty() { 0.0 } else { simulated.iter().sum::<f64>() / simulated.len() as f64 },
        "mean_render_ms_per_scene": mean(&|e| e.render_ms),
        "finished_unix_s": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
    })
}

/// Writes the tables of `episodes`, report.html and, last (its presence says the run finished), run.json.
pub fn write_results(
    out: &Path,
    episodes: &[EpisodeRecord],
    record: &serde_json::Value,
) -> Result<Vec<PathBuf>, BenchError> {
    let outputs = [
        ("episodes.csv", report::episodes_csv(episodes)),
        ("timings.csv", report::timings_csv(episodes)),
        ("summary.csv", report::summary_csv(episodes)),
        ("table.csv", report::table_csv(episodes)),
        ("table.md", report::table_md(episodes)),
        ("report.html", html::report_html(episodes, record, out)),
        (
            "run.json",
            serde_json::to_string_pretty(record).expect("JSON values serialise") + "\n",
        ),
    ];
    let mut files = Vec::new();
    for (name, text) in outputs {
        let path = out.join(name);
        write_atomically(&path, text.as_bytes()).map_err(|error| BenchError::Write {
            path: path.clone(),
            error,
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
/// Writes `dir`/report.html again from the finished run there (after its pictures changed, or
/// for a run made before the report existed).
pub fn rewrite_report(dir: &Path) -> Result<std::path::PathBuf, BenchError> {
    let (_, episodes) = super::store::read_finished(dir).map_err(BenchError::Folder)?;
    let path = dir.join("run.json");
    let record: serde_json::Value = std::fs::read_to_string(&path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .ok_or_else(|| {
            BenchError::Folder(format!(
                "{} is missing or unreadable: the run has not finished",
                path.display()
            ))
        })?;
    let out = dir.join("report.html");
    crate::files::write_atomically(&out, html::report_html(&episodes, &record, dir).as_bytes())
        .map_err(|error| BenchError::Write {
            path: out.clone(),
            error,
        })?;
    Ok(out)
}
