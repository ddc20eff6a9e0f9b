//! The robustness suite (`langgrasp suite generate`, `suite run`, `suite merge`): clean scenes
//! of a seed nobody tuned for and copies of them shifted one factor at a time at levels 1–3
//! ([`crate::scene::perturb`]), every method run on each set as `bench` runs it, shards merged
//! and runs compared set by set. The tables and the page are [`super::robustness`]'s.
//!
//! A suite folder holds `level0/` (the clean scenes) and `<factor>/level<k>/`. A run's folder
//! holds one `bench` run folder per set (each resumable) and, at its top, robustness.csv,
//! robustness.md, report.html and contact_sheet.png.

use super::compare::{CompareOptions, Unusable, check_reference, compare_runs};
use super::episode::EpisodeRecord;
use super::merge::merge_runs;
use super::report::{Tally, in_first_seen_order};
use super::robustness::{
    CONTACT_SHEET, SuiteCell, robustness_csv, robustness_md, suite_report_html,
};
use super::run::{
    BenchError, BenchOptions, PlannedRun, generate_scene_set, plan_run, prepare_workers,
    run_planned_on,
};
use crate::imaging::Canvas;
use crate::method::Stages;
use crate::objects::Library;
use crate::scene::perturb::shifted_scene;
use crate::scene::shift::{Factor, LEVELS};
use crate::scene::show::robot_view;
use crate::scene::{SceneFile, scene_files};
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// The suite's seed: its clean scenes are `scenes generate --seed 4040`'s, a seed no figure was
/// tuned on.
pub const SUITE_SEED: u64 = 4040;
/// Clean scenes per level in the default suite.
pub const DEFAULT_SCENES_PER_LEVEL: usize = 3;
/// The methods `suite run` runs unless told others.
pub const DEFAULT_METHODS: [&str; 5] = [
    "ingress",
    "ours-bbox",
    "ours-mask",
    "oracle-grounding",
    "oracle",
];
/// The folder of the clean scenes in a suite.
pub const CLEAN_SET: &str = "level0";

/// One set of the suite: its factor (none for the clean scenes), level and folder.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteSet {
    /// The factor shifted, `None` at level 0.
    pub factor: Option<Factor>,
    /// 0–[`LEVELS`].
    pub level: u8,
    /// Its folder, relative to the suite's.
    pub folder: PathBuf,
}

impl SuiteSet {
    fn clean() -> SuiteSet {
        SuiteSet {
            factor: None,
            level: 0,
            folder: PathBuf::from(CLEAN_SET),
        }
    }

    fn shifted(factor: Factor, level: u8) -> SuiteSet {
        SuiteSet {
            factor: Some(factor),
            level,
            folder: Path::new(factor.name()).join(format!("level{level}")),
        }
    }
}

/// The sets of a suite of `factors`: the clean one first, then each factor's levels.
pub fn suite_sets(factors: &[Factor]) -> Vec<SuiteSet> {
    let mut sets = vec![SuiteSet::clean()];
    for &f in factors {
        sets.extend((1..=LEVELS).map(|level| SuiteSet::shifted(f, level)));
    }
    sets
}

/// The seed a scene's shift is drawn from: fixed by the suite's seed, the factor, the level and
/// the scene, so that regenerating gives the same bytes. The factor enters by its place in
/// [`Factor::ALL`], so a new factor goes at the end of that list.
fn shift_seed(seed: u64, factor: Factor, level: u8, scene: usize) -> u64 {
    let f = Factor::ALL
        .iter()
        .position(|x| *x == factor)
        .expect("listed") as u64;
    seed.wrapping_mul(1_000_003) ^ (f << 40) ^ (u64::from(level) << 32) ^ scene as u64
}

/// Writes the suite of `per_level` clean scenes of `seed` and their shifts by every factor into
/// `out` on `jobs` threads; `on_scene` hears each file written. Gives the number of scene files.
/// The files do not depend on `jobs`.
pub fn generate_suite(
    library: &Library,
    objects_dir: &Path,
    seed: u64,
    per_level: usize,
    out: &Path,
    jobs: usize,
    on_scene: &(dyn Fn() + Sync),
) -> Result<usize, BenchError> {
    if per_level == 0 {
        return Err(BenchError::Generate(
            "--scenes-per-level 0: give at least one scene".into(),
        ));
    }
    refuse_other_files(out, per_level)?;
    let clean_dir = generate_scene_set(
        library,
        objects_dir,
        seed,
        per_level,
        &out.join(CLEAN_SET),
        jobs,
        on_scene,
    )?;
    let clean: Vec<(PathBuf, SceneFile)> = scene_files(&clean_dir)?
        .into_iter()
        .map(|p| SceneFile::load(&p, library).map(|s| (p, s)))
        .collect::<Result<_, _>>()?;
    let shifts: Vec<(SuiteSet, usize)> = suite_sets(&Factor::ALL)
        .into_iter()
        .skip(1)
        .flat_map(|set| (0..clean.len()).map(move |k| (set.clone(), k)))
        .collect();
    let written = crate::parallel::map_in_order(&shifts, jobs, &|(set, k)| {
        let written = write_shifted(library, objects_dir, seed, set, *k, &clean[*k], out);
        on_scene();
        written
    });
    written.into_iter().collect::<Result<Vec<()>, _>>()?;
    Ok(clean.len() + shifts.len())
}

/// Writes clean scene `k` of the suite of `seed`, `(path, scene)`, shifted as `set` says into
/// `set`'s folder of `out`.
fn write_shifted(
    library: &Library,
    objects_dir: &Path,
    seed: u64,
    set: &SuiteSet,
    k: usize,
    (path, scene): &(PathBuf, SceneFile),
    out: &Path,
) -> Result<(), BenchError> {
    let factor = set.factor.expect("shifted sets have a factor");
    let shifted = shifted_scene(
        scene,
        library,
        objects_dir,
        factor,
        set.level,
        shift_seed(seed, factor, set.level, k),
    )
    .map_err(|e| BenchError::Generate(e.to_string()))?;
    let file = out
        .join(&set.folder)
        .join(path.file_name().expect("a scene file"));
    let text = serde_json::to_string_pretty(&shifted).expect("scenes serialise") + "\n";
    crate::files::write_atomically(&file, text.as_bytes()).map_err(|error| BenchError::Write {
        path: file.clone(),
        error,
    })
}

/// Refuses an output folder that holds a scene file the suite of `per_level` scenes per set
/// would not write (a larger suite's, or another folder's), so that a regenerated suite never
/// keeps a stale scene.
fn refuse_other_files(out: &Path, per_level: usize) -> Result<(), BenchError> {
    let expected: Vec<PathBuf> = suite_sets(&Factor::ALL)
        .iter()
        .flat_map(|set| (1..=per_level).map(|k| set.folder.join(crate::scene::scene_file_name(k))))
        .collect();
    let mut found = Vec::new();
    json_files(out, out, &mut found);
    match found.into_iter().find(|f| !expected.contains(f)) {
        Some(stale) => Err(BenchError::Folder(format!(
            "{} holds {}, which a suite of {per_level} scenes per set does not write: give an \
             empty folder, or remove the old suite first",
            out.display(),
            stale.display()
        ))),
        None => Ok(()),
    }
}

/// Every .json file under `dir`, relative to `base`.
fn json_files(dir: &Path, base: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for path in entries.flatten().map(|e| e.path()) {
        if path.is_dir() {
            json_files(&path, base, out);
        } else if path.extension().is_some_and(|e| e == "json") {
            out.push(path.strip_prefix(base).unwrap_or(&path).to_path_buf());
        }
    }
}

/// What `suite run` runs.
#[derive(Clone, Debug)]
pub struct SuiteOptions {
    /// The suite's folder.
    pub suite_dir: PathBuf,
    /// The factors to run (level 0 always runs).
    pub factors: Vec<Factor>,
    /// Everything else, as `bench` takes it; `scenes_dir` and `out` are set per set.
    pub bench: BenchOptions,
}

/// A suite run's sets, each planned as `bench` plans a run (its folder checked, its finished
/// scenes found), before any episode runs.
pub struct PlannedSuite {
    sets: Vec<(SuiteSet, BenchOptions, PlannedRun)>,
    opts: SuiteOptions,
}

impl PlannedSuite {
    /// Episodes still to run, over every set.
    pub fn episodes_to_run(&self) -> usize {
        self.sets.iter().map(|(_, _, p)| p.episodes_to_run()).sum()
    }

    /// Episodes finished by an earlier, interrupted run and kept.
    pub fn episodes_done(&self) -> usize {
        self.sets.iter().map(|(_, _, p)| p.episodes_done()).sum()
    }

    /// Checks, before any episode runs, that every set the finished suite run `reference` also
    /// ran can be compared with it ([`compare_suite`] skips the sets the reference lacks).
    pub fn check_reference(
        &self,
        reference: &Path,
        allow_version_change: bool,
    ) -> Result<(), Unusable> {
        for (set, bench, planned) in &self.sets {
            let dir = reference.join(&set.folder);
            if !dir.is_dir() {
                continue;
            }
            check_reference(
                &planned.plan.identity,
                &dir,
                bench.shard.is_some(),
                allow_version_change,
            )
            .map_err(|Unusable(why)| Unusable(format!("set {}: {why}", set.folder.display())))?;
        }
        Ok(())
    }
}

/// Plans every set of `opts`: a `bench` run folder per set under `opts.bench.out`.
pub fn plan_suite(opts: &SuiteOptions) -> Result<PlannedSuite, BenchError> {
    let mut sets = Vec::new();
    for set in suite_sets(&opts.factors) {
        let scenes_dir = opts.suite_dir.join(&set.folder);
        if !scenes_dir.is_dir() {
            return Err(BenchError::Folder(format!(
                "{} is missing: give --suite a folder `langgrasp suite generate` wrote",
                scenes_dir.display()
            )));
        }
        let bench = BenchOptions {
            scenes_dir,
            out: opts.bench.out.join(&set.folder),
            ..opts.bench.clone()
        };
        let planned = plan_run(&bench)?;
        sets.push((set, bench, planned));
    }
    Ok(PlannedSuite {
        sets,
        opts: opts.clone(),
    })
}

/// Runs what `planned` has left (each set's folder resumable as a `bench` run's), then writes
/// robustness.csv, robustness.md, report.html and the contact sheet at the top of the run's
/// folder; `on_set` hears each set as it starts, `on_episode` each episode. Sets run side by
/// side, one worker each (all workers on one set when there is only one); the results do not
/// depend on how.
pub fn run_suite(
    planned: PlannedSuite,
    on_set: &(dyn Fn(&SuiteSet) + Sync),
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<SuiteCell>, BenchError> {
    let PlannedSuite { sets, opts } = planned;
    let library = sets.first().map(|(_, _, p)| p.library.clone());
    let jobs = sets.first().map_or(1, |(_, b, _)| b.jobs.max(1));
    // One worker per set, as many sets at once as there are workers: each set loads its
    // methods' models once rather than once per worker.
    let side_by_side = jobs.clamp(1, sets.len().max(1));
    let count = sets.len();
    let queue = Mutex::new(sets.into_iter().enumerate());
    let finished: Mutex<Vec<Option<Vec<SuiteCell>>>> = Mutex::new(vec![None; count]);
    let failure: Mutex<Option<BenchError>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..side_by_side {
            scope.spawn(|| {
                // Built once, for the first set with scenes to run, and kept for the next.
                let mut worker: Vec<Vec<Stages>> = Vec::new();
                loop {
                    if failure.lock().expect("no panics hold it").is_some() {
                        return;
                    }
                    let Some((k, (set, bench, plan))) =
                        queue.lock().expect("no panics hold it").next()
                    else {
                        return;
                    };
                    on_set(&set);
                    let bench = BenchOptions {
                        jobs: (jobs / side_by_side).max(1),
                        ..bench
                    };
                    let started = Instant::now();
                    let built = if worker.is_empty() && !plan.to_run.is_empty() {
                        prepare_workers(&bench, bench.jobs)
                    } else {
                        Ok(std::mem::take(&mut worker))
                    };
                    let ran =
                        built.and_then(|w| run_planned_on(&bench, plan, w, started, on_episode));
                    match ran {
                        Ok((result, kept)) => {
                            worker = kept;
                            finished.lock().expect("no panics hold it")[k] =
                                Some(set_cells(&set, &result.episodes));
                        }
                        Err(e) => {
                            failure.lock().expect("no panics hold it").get_or_insert(e);
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("no panics hold it") {
        return Err(e);
    }
    let cells: Vec<SuiteCell> = finished
        .into_inner()
        .expect("no panics hold it")
        .into_iter()
        .flat_map(|c| c.expect("every set ran"))
        .collect();
    let out = &opts.bench.out;
    if let Some(library) = &library {
        let sheet = contact_sheet(
            &opts.suite_dir,
            &opts.factors,
            library,
            &opts.bench.objects_dir,
        )?;
        let path = out.join(CONTACT_SHEET);
        crate::imaging::write_rgb_png(&path, sheet.width, sheet.height, &sheet.rgb).map_err(
            |e| BenchError::SceneRun {
                scene: path.display().to_string(),
                why: e.to_string(),
            },
        )?;
    }
    write_tables(out, &cells, &opts.bench.command)?;
    Ok(cells)
}

/// Joins the folders of a suite run's shards (`suite run --shard I/N`) set by set, as
/// `langgrasp merge` joins a bench run's, into `out`, and writes its tables there.
pub fn merge_suite(
    dirs: &[PathBuf],
    out: &Path,
    command: &str,
) -> Result<Vec<SuiteCell>, BenchError> {
    let first = dirs
        .first()
        .ok_or_else(|| BenchError::Folder("no shard folders to merge".into()))?;
    let sets: Vec<SuiteSet> = suite_sets(&Factor::ALL)
        .into_iter()
        .filter(|s| first.join(&s.folder).is_dir())
        .collect();
    if sets.is_empty() {
        return Err(BenchError::Folder(format!(
            "{} holds no suite sets ({CLEAN_SET}/, <factor>/level<k>/): give the --out folders of `suite run --shard`",
            first.display()
        )));
    }
    let mut cells = Vec::new();
    for set in &sets {
        let shards: Vec<PathBuf> = dirs.iter().map(|d| d.join(&set.folder)).collect();
        let result = merge_runs(&shards, &out.join(&set.folder), command)?;
        cells.extend(set_cells(set, &result.episodes));
    }
    // Every shard drew the same sheet from the same suite.
    if first.join(CONTACT_SHEET).is_file() {
        std::fs::copy(first.join(CONTACT_SHEET), out.join(CONTACT_SHEET)).map_err(|error| {
            BenchError::Write {
                path: out.join(CONTACT_SHEET),
                error,
            }
        })?;
    }
    write_tables(out, &cells, command)?;
    Ok(cells)
}

/// A finished suite run compared with a reference suite run, set by set.
#[derive(Clone, Debug)]
pub struct SuiteComparison {
    /// compare.md: every set's comparison under its folder's name.
    pub markdown: String,
    /// Episodes that got worse, over every set.
    pub worse: usize,
    /// Whether any set got worse beyond the tolerance.
    pub failed: bool,
}

/// Compares every set the reference ran with the same set of `run` (`langgrasp compare`'s rules
/// per set); a set of the reference missing from the run is refused unless `opts.subset`.
pub fn compare_suite(
    run: &Path,
    reference: &Path,
    opts: CompareOptions,
) -> Result<SuiteComparison, Unusable> {
    let mut out = SuiteComparison {
        markdown: String::from("# Robustness suite against its reference\n"),
        worse: 0,
        failed: false,
    };
    let mut compared = 0;
    for set in suite_sets(&Factor::ALL) {
        if !reference.join(&set.folder).is_dir() {
            continue;
        }
        if !run.join(&set.folder).is_dir() {
            if opts.subset {
                continue;
            }
            return Err(Unusable(format!(
                "the reference ran the set {} and this run did not (pass --subset to compare the sets it has)",
                set.folder.display()
            )));
        }
        let c = compare_runs(&run.join(&set.folder), &reference.join(&set.folder), opts)?;
        let _ = write!(out.markdown, "\n# Set {}\n\n", set.folder.display());
        out.markdown.push_str(&c.markdown.replace("\n#", "\n##"));
        out.worse += c.worse;
        out.failed |= c.failed;
        compared += 1;
    }
    if compared == 0 {
        return Err(Unusable(format!(
            "{} holds no suite sets to compare with",
            reference.display()
        )));
    }
    Ok(out)
}

/// Each method's cell on one set, methods in the order they ran.
fn set_cells(set: &SuiteSet, episodes: &[EpisodeRecord]) -> Vec<SuiteCell> {
    in_first_seen_order(episodes.iter().map(|e| e.method.as_str()))
        .into_iter()
        .map(|m| SuiteCell {
            method: m.to_string(),
            factor: set.factor,
            level: set.level,
            tally: Tally::of(episodes, |e| e.method == m),
        })
        .collect()
}

/// robustness.csv, robustness.md and report.html in `out`.
fn write_tables(out: &Path, cells: &[SuiteCell], command: &str) -> Result<(), BenchError> {
    let sheet = out.join(CONTACT_SHEET).is_file();
    for (name, text) in [
        ("robustness.csv", robustness_csv(cells)),
        ("robustness.md", robustness_md(cells)),
        ("report.html", suite_report_html(cells, command, sheet)),
    ] {
        let path = out.join(name);
        crate::files::write_atomically(&path, text.as_bytes())
            .map_err(|error| BenchError::Write { path, error })?;
    }
    Ok(())
}

/// The contact sheet: a row per factor, its levels 0–3 side by side, each the first scene of
/// the set as the robot gets it ([`crate::scene::show::robot_view`], half size; the `depth`
/// row shows measured depth, the `wording` row its first instruction written over the image).
pub fn contact_sheet(
    suite_dir: &Path,
    factors: &[Factor],
    library: &Library,
    objects_dir: &Path,
) -> Result<Canvas, BenchError> {
    const LABEL_H: u32 = 20;
    let mut panels = Vec::new();
    for factor in factors {
        for level in 0..=LEVELS {
            let set = if level == 0 {
                SuiteSet::clean()
            } else {
                SuiteSet::shifted(*factor, level)
            };
            let dir = suite_dir.join(&set.folder);
            let first = scene_files(&dir)?
                .into_iter()
                .next()
                .ok_or_else(|| BenchError::NoScenes(dir.clone()))?;
            let scene = SceneFile::load(&first, library)?;
            let view = robot_view(&scene, library, objects_dir, *factor == Factor::Depth)
                .map_err(|e| BenchError::SceneRun {
                    scene: first.display().to_string(),
                    why: e.to_string(),
                })?
                .half();
            let mut view = view;
            if *factor == Factor::Wording {
                caption_first_instruction(&mut view, &scene);
            }
            panels.push((format!("{} level {level}", factor.name()), view));
        }
    }
    let (w, h) = panels
        .first()
        .map_or((1, 1), |(_, p)| (p.width, p.height + LABEL_H));
    let columns = u32::from(LEVELS) + 1;
    let rows = (panels.len() as u32).div_ceil(columns).max(1);
    let mut sheet = Canvas::new(columns * w, rows * h, [250; 3]);
    for (i, (label, panel)) in panels.iter().enumerate() {
        let (x, y) = ((i as u32 % columns) * w, (i as u32 / columns) * h);
        sheet.text(x + 4, y + 3, 2, label, [20, 20, 20]);
        sheet.blit(x, y + LABEL_H, panel.width, panel.height, &panel.rgb);
    }
    Ok(sheet)
}

/// The scene's first instruction written on a pale band at the bottom of `panel`, wrapped.
fn caption_first_instruction(panel: &mut Canvas, scene: &SceneFile) {
    const LINE_H: u32 = 10;
    let Some(text) = scene.instructions.first().map(|i| i.text.as_str()) else {
        return;
    };
    let per_line = (panel.width.saturating_sub(8) / Canvas::text_width("m", 1)).max(1) as usize;
    let mut lines: Vec<String> = vec![String::new()];
    for word in text.split(' ') {
        let last = lines.last_mut().expect("one line at least");
        if !last.is_empty() && last.len() + 1 + word.len() > per_line {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    let band = LINE_H * lines.len() as u32 + 6;
    let top = panel.height.saturating_sub(band);
    panel.fill_rect(0, top, panel.width, band, [250, 250, 240]);
    for (k, line) in lines.iter().enumerate() {
        panel.text(4, top + 3 + LINE_H * k as u32, 1, line, [20, 20, 20]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sets_are_the_clean_one_then_each_factor_s_levels() {
        let sets = suite_sets(&[Factor::Table, Factor::Calibration]);
        let folders: Vec<String> = sets
            .iter()
            .map(|s| s.folder.display().to_string())
            .collect();
        assert_eq!(
            folders,
            [
                "level0",
                "table/level1",
                "table/level2",
                "table/level3",
                "calibration/level1",
                "calibration/level2",
                "calibration/level3"
            ]
        );
    }
}
