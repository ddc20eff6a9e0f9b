//! The harness against raw MuJoCo: episodes run as the benchmark runs them, their controls
//! recorded step by step, then the same steps replayed on the exported model by a bare
//! `mj_step` loop. The same physics both ways (the final states are compared bit for bit), so
//! the ratio is the harness's own overhead: servo control, judging, clearance checks.

use super::episode::run_episode;
use super::run::{BenchError, load_scenes, prepare_scene};
use crate::method::{Stages, method};
use crate::objects::Library;
use crate::sim::{TIMESTEP, export::export_mjcf, replay_bare};
use serde::Serialize;
use std::path::Path;
use std::time::Duration;

/// What the comparison measured.
#[derive(Clone, Debug, Serialize)]
pub struct HarnessProfile {
    /// Scenes and method the episodes came from.
    pub scenes: Vec<String>,
    /// The method (its plans decide the motions).
    pub method: String,
    /// Simulated runs measured (episodes that replayed an earlier identical plan have none).
    pub simulated_runs: usize,
    /// Physics steps over all of them.
    pub steps: usize,
    /// Mean simulated seconds per run.
    pub simulated_s_per_run: f64,
    /// The harness: wall microseconds per step inside episodes.
    pub harness_us_per_step: f64,
    /// The bare loop on the exported model, wall microseconds per step.
    pub bare_us_per_step: f64,
    /// harness / bare.
    pub ratio: f64,
    /// Harness wall milliseconds per simulated run.
    pub harness_ms_per_run: f64,
    /// Whether every bare replay ended in exactly the harness's final state.
    pub same_final_states: bool,
}

/// Runs `method_name`'s episodes on the first `scene_count` scenes of `scenes_dir` and their bare
/// replays; the exported models go to `export_dir`.
pub fn harness_against_bare(
    scenes_dir: &Path,
    objects_dir: &Path,
    models_dir: &Path,
    method_name: &str,
    scene_count: usize,
    export_dir: &Path,
) -> Result<HarnessProfile, BenchError> {
    let fail = |scene: &str, why: String| BenchError::SceneRun {
        scene: scene.to_string(),
        why,
    };
    let library = Library::load(objects_dir)?;
    let scenes = load_scenes(scenes_dir, &library)?;
    let m = method(method_name).map_err(|e| fail("profile", e))?;
    let mut stages =
        Stages::build(&m.composition, models_dir).map_err(|error| BenchError::Stage {
            method: m.name.clone(),
            error,
        })?;
    let (mut harness, mut bare) = (Duration::ZERO, Duration::ZERO);
    let (mut runs, mut steps, mut same) = (0, 0, true);
    let mut names = Vec::new();
    for (name, scene) in scenes.iter().take(scene_count.max(1)) {
        names.push(name.clone());
        let (mut run, _) =
            prepare_scene(&library, objects_dir, name, scene).map_err(|e| fail(name, e))?;
        let xml = export_mjcf(&run.scene_world.world, &export_dir.join(name))
            .map_err(|e| fail(name, e.to_string()))?;
        for instruction in &scene.instructions {
            run.scene_world.world.record_controls();
            let outcome = run_episode(&mut run, &mut stages, &m.name, instruction);
            let controls = run.scene_world.world.take_controls();
            if controls.is_empty() || outcome.record.physics_ms == 0.0 {
                continue;
            }
            let (took, qpos) =
                replay_bare(&xml, &run.start, &controls).map_err(|e| fail(name, e.to_string()))?;
            same &= qpos == run.scene_world.world.qpos();
            harness += Duration::from_secs_f64(outcome.record.physics_ms / 1e3);
            bare += took;
            runs += 1;
            steps += controls.len();
        }
    }
    let per_step = |d: Duration| d.as_secs_f64() * 1e6 / steps.max(1) as f64;
    Ok(HarnessProfile {
        scenes: names,
        method: m.name,
        simulated_runs: runs,
        steps,
        simulated_s_per_run: steps as f64 * TIMESTEP / runs.max(1) as f64,
        harness_us_per_step: per_step(harness),
        bare_us_per_step: per_step(bare),
        ratio: harness.as_secs_f64() / bare.as_secs_f64().max(1e-12),
        harness_ms_per_run: harness.as_secs_f64() * 1e3 / runs.max(1) as f64,
        same_final_states: same,
    })
}
