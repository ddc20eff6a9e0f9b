//! The speed figures of `langgrasp render --profile` (`make profile`) in one report: physics at
//! rest, rendering at three qualities, the harness against a bare `mj_step` loop on the
//! exported scenes, and dataset rendering on one and two threads.

use super::profile::{HarnessProfile, harness_against_bare};
use crate::dataset::render::{DatasetSpec, render_dataset};
use crate::objects::{Library, Split};
use crate::scene::default_world;
use crate::sim::{self, RenderProfile, RenderQuality};
use serde::Serialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Physics steps timed at rest in the default world.
pub const PHYSICS_STEPS: usize = 5000;
/// Frames timed per rendering quality.
pub const RENDER_FRAMES: usize = 30;
/// Scenes whose `oracle` episodes the harness is timed on.
pub const HARNESS_SCENES: usize = 3;
/// Train-split images rendered per thread count.
pub const DATASET_IMAGES: usize = 20;

/// What `render --profile` measured (profile.json; its fields in alphabetical order, as it was
/// first written).
#[derive(Clone, Debug, Serialize)]
pub struct SpeedReport {
    /// Train-split images rendered per second, by thread count.
    pub dataset_images_per_second: Vec<DatasetRate>,
    /// The rendered frame's size.
    pub frame: String,
    /// The harness's episodes against a bare `mj_step` loop replaying their controls.
    pub harness_against_bare_mujoco: HarnessProfile,
    /// How many steps the physics figure timed.
    pub physics_steps_measured: usize,
    /// Physics steps per second at rest in the default world.
    pub physics_steps_per_second: f64,
    /// Rendering at each quality: default, shadows on, 4× multisampling.
    pub render: Vec<RenderProfile>,
}

/// Dataset rendering speed on `jobs` threads.
#[derive(Clone, Debug, Serialize)]
pub struct DatasetRate {
    /// Images per second.
    pub images_per_s: f64,
    /// Threads.
    pub jobs: usize,
}

/// Why the speed could not be measured.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SpeedError(String);

fn failed(e: impl std::fmt::Display) -> SpeedError {
    SpeedError(e.to_string())
}

/// The qualities rendering is timed at: the default, shadows on, 4× multisampling.
const QUALITIES: [RenderQuality; 3] = [
    RenderQuality {
        shadows: false,
        samples: 0,
    },
    RenderQuality {
        shadows: true,
        samples: 0,
    },
    RenderQuality {
        shadows: false,
        samples: 4,
    },
];

/// Measures everything, writing the exported scenes and rendered images under `out` and the
/// report as `out`/profile.json (returned with the report); `step` hears what is measured next.
pub fn measure_speed(
    out: &Path,
    step: &dyn Fn(&str),
) -> Result<(SpeedReport, PathBuf), SpeedError> {
    let mut world = default_world(RenderQuality::default()).map_err(failed)?;
    let physics = sim::physics_steps_per_second(&mut world, PHYSICS_STEPS).map_err(failed)?;
    let mut render = Vec::new();
    for quality in QUALITIES {
        step(&format!(
            "profiling shadows={} samples={}",
            quality.shadows, quality.samples
        ));
        let mut world = default_world(quality).map_err(failed)?;
        render.push(sim::profile_rendering(&mut world, RENDER_FRAMES).map_err(failed)?);
    }
    step(&format!(
        "profiling the harness against a bare mj_step loop (oracle, {HARNESS_SCENES} scenes)"
    ));
    let harness = harness_against_bare(
        &crate::scene::default_dir(),
        &Library::default_dir(),
        &crate::perception::pose::net::default_models_dir(),
        "oracle",
        HARNESS_SCENES,
        &out.join("mjcf"),
    )
    .map_err(failed)?;
    step(&format!(
        "profiling dataset rendering ({DATASET_IMAGES} train-split images, 1 and 2 threads)"
    ));
    let dataset = dataset_rates(out)?;
    let report = SpeedReport {
        dataset_images_per_second: dataset,
        frame: "640x480".into(),
        harness_against_bare_mujoco: harness,
        physics_steps_measured: PHYSICS_STEPS,
        physics_steps_per_second: physics,
        render,
    };
    let path = out.join("profile.json");
    let json = serde_json::to_string_pretty(&report).expect("the report serialises") + "\n";
    crate::files::write_atomically(&path, json.as_bytes())
        .map_err(|e| SpeedError(format!("writing {}: {e}", path.display())))?;
    Ok((report, path))
}

fn dataset_rates(out: &Path) -> Result<Vec<DatasetRate>, SpeedError> {
    let library = Library::load(&Library::default_dir()).map_err(failed)?;
    let mut rates = Vec::new();
    for jobs in [1, 2] {
        let dir = out.join(format!("dataset-{jobs}"));
        let _ = std::fs::remove_dir_all(&dir);
        let spec = DatasetSpec {
            split: Split::Train,
            seed: 1,
            images: DATASET_IMAGES,
        };
        let started = std::time::Instant::now();
        render_dataset(&library, &Library::default_dir(), spec, &dir, jobs, &|| {})
            .map_err(failed)?;
        rates.push(DatasetRate {
            images_per_s: DATASET_IMAGES as f64 / started.elapsed().as_secs_f64(),
            jobs,
        });
    }
    Ok(rates)
}

impl SpeedReport {
    /// The figures as a Markdown table (docs/speed.md's).
    pub fn table(&self) -> String {
        let default = &self.render[0];
        let h = &self.harness_against_bare_mujoco;
        let mut out = String::from("| measure | value |\n|---|---|\n");
        let mut row = |measure: String, value: String| {
            let _ = writeln!(out, "| {measure} | {value} |");
        };
        row(
            "render, RGB + depth (default quality)".into(),
            format!("{:.1} ms", default.rgbd_ms),
        );
        row(
            "render, instance pass".into(),
            format!("{:.1} ms", default.instances_ms),
        );
        row(
            "physics at rest (default world)".into(),
            format!("{:.0} steps/s", self.physics_steps_per_second),
        );
        row(
            format!(
                "bare mj_step loop, the exported scenes replaying {} episodes' controls",
                h.simulated_runs
            ),
            format!(
                "{:.0} steps/s ({:.1} µs/step)",
                1e6 / h.bare_us_per_step,
                h.bare_us_per_step
            ),
        );
        row(
            "the harness, the same steps inside its episodes".into(),
            format!(
                "{:.0} steps/s ({:.1} µs/step)",
                1e6 / h.harness_us_per_step,
                h.harness_us_per_step
            ),
        );
        row(
            format!(
                "harness / bare (final states identical: {})",
                h.same_final_states
            ),
            format!("{:.3}", h.ratio),
        );
        row(
            format!(
                "wall per simulated run ({:.1} s simulated)",
                h.simulated_s_per_run
            ),
            format!("{:.0} ms", h.harness_ms_per_run),
        );
        for d in &self.dataset_images_per_second {
            row(
                format!("dataset rendering, {} thread(s)", d.jobs),
                format!("{:.2} images/s", d.images_per_s),
            );
        }
        out
    }
}
