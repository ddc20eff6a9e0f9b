//! `langgrasp compare RUN REF` and `bench --check REF`: which episodes flipped between two
//! finished runs, each method × category's rates with 95% Wilson intervals, and a verdict
//! (the simulation is deterministic, so by default any episode that got worse fails).

use super::csv_rows::{EpisodeRow, read_rows};
use super::provenance::Identity;
use super::report::{TABLE_CATEGORIES, Tally};
use crate::metrics::wilson_interval_percent;
use std::collections::HashMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Why two runs cannot be compared (the command exits 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Unusable(pub String);

/// How strict the comparison is.
#[derive(Clone, Copy, Debug, Default)]
pub struct CompareOptions {
    /// Percent of a method × category cell's episodes that may get worse (default 0).
    pub tolerance: f64,
    /// Compare runs of different versions (models, MuJoCo, ONNX Runtime, langgrasp).
    pub allow_version_change: bool,
    /// The run may cover part of the reference (some of its methods or scenes, or a shard).
    pub subset: bool,
}

/// The outcome of a comparison.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// compare.md.
    pub markdown: String,
    /// Episodes that got worse (grasped → not, or localized → not).
    pub worse: usize,
    /// Episodes that got better.
    pub better: usize,
    /// Whether a cell got worse beyond the tolerance (the command exits 1).
    pub failed: bool,
}

/// The episode a row is of, in both runs.
fn key(r: &EpisodeRow) -> (&str, &str, &str) {
    (&r.scene, &r.instruction, &r.method)
}

fn outcome(r: &EpisodeRow) -> String {
    let why = if r.detail.is_empty() {
        r.failure.clone()
    } else {
        format!("{}: {}", r.failure, r.detail)
    };
    match (r.localized, r.grasped) {
        (_, true) => "grasped".into(),
        (true, false) => format!("localized, not grasped ({why})"),
        (false, _) => format!("not localized ({why})"),
    }
}

/// A finished run's folder, as a comparison reads it.
struct Run {
    dir: PathBuf,
    identity: Identity,
    git: String,
    rows: Vec<EpisodeRow>,
}

fn read_run(dir: &Path, role: &str) -> Result<Run, Unusable> {
    let bad =
        |file: &str, why: String| Unusable(format!("{role} {}: {why}", dir.join(file).display()));
    let text = std::fs::read_to_string(dir.join("run.json")).map_err(|e| {
        bad(
            "run.json",
            format!("{e} (give the folder of a finished `langgrasp bench` run)"),
        )
    })?;
    let record: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad("run.json", e.to_string()))?;
    let identity: Identity = serde_json::from_value(record["identity"].clone()).map_err(|_| {
        bad(
            "run.json",
            "has no identity of versions, methods and scenes (an older langgrasp wrote it): \
             run the benchmark again into a new folder to make a reference"
                .into(),
        )
    })?;
    let git = match record["git"]["commit"].as_str() {
        Some(c) => format!(
            "{}{}",
            super::provenance::short(c),
            if record["git"]["dirty"] == true {
                ", uncommitted changes"
            } else {
                ""
            }
        ),
        None => "commit unknown".into(),
    };
    let csv = std::fs::read_to_string(dir.join("episodes.csv"))
        .map_err(|e| bad("episodes.csv", e.to_string()))?;
    let rows = read_rows(&csv).map_err(|e| bad("episodes.csv", e))?;
    Ok(Run {
        dir: dir.to_path_buf(),
        identity,
        git,
        rows,
    })
}

/// Whether `run`'s methods and scenes can be compared with `reference`'s: the same, or with
/// `subset` part of them.
pub fn check_inputs(run: &Identity, reference: &Identity, subset: bool) -> Result<(), Unusable> {
    let differences = if subset {
        let mut out = Vec::new();
        for m in &run.methods {
            match reference.methods.iter().find(|r| r.name == m.name) {
                None => out.push(format!("method {} is not in the reference", m.name)),
                Some(r) if r.composition != m.composition => out.push(format!(
                    "method {} is {} here but {} in the reference",
                    m.name, m.composition, r.composition
                )),
                _ => {}
            }
        }
        for s in &run.scenes {
            match reference.scenes.iter().find(|r| r.name == s.name) {
                None => out.push(format!("scene {} is not in the reference", s.name)),
                Some(r) if r != s => {
                    out.push(format!("scene {} differs from the reference's", s.name))
                }
                _ => {}
            }
        }
        out
    } else {
        run.input_differences(reference)
    };
    if differences.is_empty() {
        Ok(())
    } else {
        Err(Unusable(format!(
            "the reference ran other inputs: {}",
            differences.join("; ")
        )))
    }
}

/// Whether `run`'s versions may be compared with `reference`'s; gives the differences that
/// `allow` lets through.
pub fn check_versions(
    run: &Identity,
    reference: &Identity,
    allow: bool,
) -> Result<Vec<String>, Unusable> {
    let differences = run.versions.differences(&reference.versions);
    if differences.is_empty() || allow {
        Ok(differences)
    } else {
        Err(Unusable(format!(
            "the reference was made with other versions ({}): make a new reference, or pass \
             --allow-version-change to see what the change did",
            differences.join("; ")
        )))
    }
}

/// `bench --check REF`, before anything runs: whether a run of `run`'s identity can be compared
/// with the finished run in `reference` (its methods and scenes, or with `subset` part of them;
/// its versions, unless `allow_version_change`).
pub fn check_reference(
    run: &Identity,
    reference: &Path,
    subset: bool,
    allow_version_change: bool,
) -> Result<(), Unusable> {
    let known = reference_identity(reference)?;
    check_inputs(run, &known, subset)?;
    check_versions(run, &known, allow_version_change).map(|_| ())
}

/// Reads a reference folder's identity (for checking it before a run starts).
pub fn reference_identity(reference: &Path) -> Result<Identity, Unusable> {
    read_run(reference, "reference").map(|r| r.identity)
}

/// Compares the finished run in `run` with the one in `reference`.
pub fn compare_runs(
    run: &Path,
    reference: &Path,
    opts: CompareOptions,
) -> Result<Comparison, Unusable> {
    let new = read_run(run, "run")?;
    let old = read_run(reference, "reference")?;
    check_inputs(&new.identity, &old.identity, opts.subset)?;
    let version_changes = check_versions(&new.identity, &old.identity, opts.allow_version_change)?;
    let by_key: HashMap<_, &EpisodeRow> = old.rows.iter().map(|r| (key(r), r)).collect();
    let mut pairs = Vec::new();
    for r in &new.rows {
        let Some(o) = by_key.get(&key(r)) else {
            return Err(Unusable(format!(
                "the reference has no episode {} {} {}",
                r.scene, r.instruction, r.method
            )));
        };
        if (&o.text, &o.target) != (&r.text, &r.target) {
            return Err(Unusable(format!(
                "episode {} {} {}: the reference's instruction is `{}` for {}, this run's `{}` for {}",
                r.scene, r.instruction, r.method, o.text, o.target, r.text, r.target
            )));
        }
        pairs.push((*o, r));
    }
    if !opts.subset && pairs.len() != old.rows.len() {
        return Err(Unusable(format!(
            "the run has {} of the reference's {} episodes (a shard or an unfinished run?): \
             pass --subset to compare only those",
            pairs.len(),
            old.rows.len()
        )));
    }
    Ok(judge(&new, &old, &pairs, &version_changes, opts))
}

/// "1 episode", "2 episodes".
pub fn episodes(n: usize) -> String {
    format!("{n} episode{}", if n == 1 { "" } else { "s" })
}

fn got_worse(old: &EpisodeRow, new: &EpisodeRow) -> bool {
    (old.grasped && !new.grasped) || (old.localized && !new.localized)
}

fn got_better(old: &EpisodeRow, new: &EpisodeRow) -> bool {
    !got_worse(old, new) && ((!old.grasped && new.grasped) || (!old.localized && new.localized))
}

fn judge(
    new: &Run,
    old: &Run,
    pairs: &[(&EpisodeRow, &EpisodeRow)],
    version_changes: &[String],
    opts: CompareOptions,
) -> Comparison {
    let worse: Vec<_> = pairs.iter().filter(|(o, n)| got_worse(o, n)).collect();
    let better: Vec<_> = pairs.iter().filter(|(o, n)| got_better(o, n)).collect();
    let changed: Vec<_> = pairs
        .iter()
        .filter(|(o, n)| !got_worse(o, n) && !got_better(o, n) && o != n)
        .collect();
    let (cells, failed_cells) = cell_table(pairs, opts.tolerance);
    let failed = failed_cells > 0;
    let mut md = String::new();
    let _ = writeln!(md, "# Regression check\n");
    let _ = writeln!(
        md,
        "- run: `{}` ({})\n- reference: `{}` ({})\n- episodes compared: {} of the reference's {}\n- tolerance: {} % of a method × category cell's episodes may get worse",
        new.dir.display(),
        new.git,
        old.dir.display(),
        old.git,
        pairs.len(),
        old.rows.len(),
        opts.tolerance
    );
    let verdict = if failed {
        format!(
            "**FAILED**: {} got worse; {failed_cells} method × category cell{} beyond the tolerance",
            episodes(worse.len()),
            if failed_cells == 1 { "" } else { "s" }
        )
    } else if worse.is_empty() {
        format!(
            "**PASSED**: no episode got worse ({} got better)",
            episodes(better.len())
        )
    } else {
        format!(
            "**PASSED** within the tolerance: {} got worse, {} better",
            episodes(worse.len()),
            episodes(better.len())
        )
    };
    let _ = writeln!(md, "\n{verdict}\n");
    if !version_changes.is_empty() {
        let _ = writeln!(
            md,
            "Versions differ (allowed by --allow-version-change): {}\n",
            version_changes.join("; ")
        );
    }
    flip_table(&mut md, "Episodes that got worse", &worse);
    flip_table(&mut md, "Episodes that got better", &better);
    flip_table(&mut md, "Episodes that changed without a flip", &changed);
    md.push_str(&cells);
    Comparison {
        markdown: md,
        worse: worse.len(),
        better: better.len(),
        failed,
    }
}

fn flip_table(md: &mut String, title: &str, rows: &[&(&EpisodeRow, &EpisodeRow)]) {
    let _ = writeln!(md, "## {title}: {}\n", rows.len());
    if rows.is_empty() {
        return;
    }
    md.push_str("| scene | instruction | method | type | category | text | reference | run |\n|---|---|---|---|---|---|---|---|\n");
    for (o, n) in rows {
        let cell =
            |r: &EpisodeRow| format!("{} (chose {})", outcome(r), r.chosen).replace('|', "\\|");
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            n.scene,
            n.instruction,
            n.method,
            n.kind,
            n.category,
            n.text.replace('|', "\\|"),
            cell(o),
            cell(n)
        );
    }
    md.push('\n');
}

/// The reference's (`old`) or the run's tally of a cell.
fn tally(cell: &[&(&EpisodeRow, &EpisodeRow)], old: bool) -> Tally {
    let rows = cell.iter().map(|(o, n)| if old { *o } else { *n });
    rows.fold(Tally::default(), |t, r| Tally {
        episodes: t.episodes + 1,
        localized: t.localized + usize::from(r.localized),
        grasped: t.grasped + usize::from(r.grasped),
    })
}

fn rate_with_interval(hits: usize, episodes: usize) -> String {
    match (
        crate::metrics::rate_percent(hits, episodes),
        wilson_interval_percent(hits, episodes),
    ) {
        (Some(r), Some((lo, hi))) => format!("{r:.2} [{lo:.1}, {hi:.1}]"),
        _ => String::new(),
    }
}

/// The per method × category table, and how many cells got worse beyond the tolerance.
fn cell_table(pairs: &[(&EpisodeRow, &EpisodeRow)], tolerance: f64) -> (String, usize) {
    let mut methods: Vec<&str> = Vec::new();
    for (_, n) in pairs {
        if !methods.contains(&n.method.as_str()) {
            methods.push(&n.method);
        }
    }
    let mut md = String::from(
        "## L_Auc and G_Suc per method and category, % [95% Wilson interval]\n\n| method | category | episodes | reference L_Auc | run L_Auc | Δ L_Auc | reference G_Suc | run G_Suc | Δ G_Suc | got worse |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut failed = 0;
    // The table's categories first, then any other a user's scenes have; then `all`.
    let mut present: Vec<&str> = TABLE_CATEGORIES.iter().map(|c| c.name()).collect();
    let mut others: Vec<&str> = pairs
        .iter()
        .map(|(_, n)| n.category.as_str())
        .filter(|c| !present.contains(c))
        .collect();
    others.sort_unstable();
    others.dedup();
    present.extend(others);
    let categories = present.into_iter().map(Some).chain([None]);
    for m in &methods {
        for c in categories.clone() {
            let cell: Vec<_> = pairs
                .iter()
                .filter(|(_, n)| n.method == *m && c.is_none_or(|c| n.category == c))
                .collect();
            if cell.is_empty() {
                continue;
            }
            let (old, new) = (tally(&cell, true), tally(&cell, false));
            let worse = cell.iter().filter(|(o, n)| got_worse(o, n)).count();
            let beyond = 100.0 * worse as f64 / cell.len() as f64 > tolerance;
            // The `all` row sums the category rows; only those decide the verdict.
            if c.is_some() && beyond {
                failed += 1;
            }
            let delta = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => format!("{:+.2}", b - a),
                _ => String::new(),
            };
            let _ = writeln!(
                md,
                "| {m} | {} | {} | {} | {} | {} | {} | {} | {} | {}{} |",
                c.unwrap_or("all"),
                cell.len(),
                rate_with_interval(old.localized, old.episodes),
                rate_with_interval(new.localized, new.episodes),
                delta(old.l_auc(), new.l_auc()),
                rate_with_interval(old.grasped, old.episodes),
                rate_with_interval(new.grasped, new.episodes),
                delta(old.g_suc(), new.g_suc()),
                worse,
                if beyond { " ✗" } else { "" }
            );
        }
    }
    (md, failed)
}
