//! The robustness suite's tables and page: robustness.csv, robustness.md, each method's
//! robustness score (the mean over factors and levels 1–3 of G_Suc relative to its own level 0,
//! as Colosseum reports), and report.html with a chart per factor and the contact sheet.

use super::csv_rows::{RobustnessRow, write_rows};
use super::report::{Tally, in_first_seen_order};
use crate::metrics::wilson_interval_percent;
use crate::scene::shift::{Factor, LEVELS};
use std::fmt::Write;

/// One method's counts on one set.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteCell {
    /// The method.
    pub method: String,
    /// The set's factor (`None` at level 0).
    pub factor: Option<Factor>,
    /// Its level.
    pub level: u8,
    /// Its episodes, localized and grasped.
    pub tally: Tally,
}

/// The cell of `method` at `factor` and `level` (level 0: the clean set, whatever the factor).
fn cell<'a>(
    cells: &'a [SuiteCell],
    method: &str,
    factor: Factor,
    level: u8,
) -> Option<&'a SuiteCell> {
    cells.iter().find(|c| {
        c.method == method && c.level == level && (level == 0 || c.factor == Some(factor))
    })
}

fn methods_of(cells: &[SuiteCell]) -> Vec<&str> {
    in_first_seen_order(cells.iter().map(|c| c.method.as_str()))
}

fn factors_of(cells: &[SuiteCell]) -> Vec<Factor> {
    Factor::ALL
        .into_iter()
        .filter(|f| cells.iter().any(|c| c.factor == Some(*f)))
        .collect()
}

/// The robustness score of `method`: the mean over factors and levels 1–3 of G_Suc relative to
/// its own level 0, percent (`None` without a clean G_Suc above zero or without shifted sets).
pub fn robustness_score(cells: &[SuiteCell], method: &str) -> Option<f64> {
    let factors = factors_of(cells);
    let clean = cells
        .iter()
        .find(|c| c.method == method && c.level == 0)?
        .tally
        .g_suc()
        .filter(|g| *g > 0.0)?;
    let relative: Vec<f64> = factors
        .iter()
        .flat_map(|f| (1..=LEVELS).filter_map(move |l| cell(cells, method, *f, l)))
        .filter_map(|c| c.tally.g_suc())
        .map(|g| 100.0 * g / clean)
        .collect();
    (!relative.is_empty()).then(|| relative.iter().sum::<f64>() / relative.len() as f64)
}

/// robustness.csv: a [`RobustnessRow`] per method × factor × level, level 0 (the clean set)
/// under every factor.
pub fn robustness_csv(cells: &[SuiteCell]) -> String {
    let mut rows = Vec::new();
    for m in methods_of(cells) {
        for f in factors_of(cells) {
            for level in 0..=LEVELS {
                let Some(c) = cell(cells, m, f, level) else {
                    continue;
                };
                let t = c.tally;
                let interval = wilson_interval_percent(t.grasped, t.episodes);
                rows.push(RobustnessRow {
                    method: m.to_string(),
                    factor: f.name().to_string(),
                    level,
                    episodes: t.episodes,
                    localized: t.localized,
                    grasped: t.grasped,
                    l_auc: t.l_auc(),
                    g_suc: t.g_suc(),
                    g_suc_low: interval.map(|i| i.0),
                    g_suc_high: interval.map(|i| i.1),
                });
            }
        }
    }
    write_rows(rows)
}

/// robustness.md: per factor, G_Suc per level per method and the drop from level 0 to 3; then
/// every method's robustness score.
pub fn robustness_md(cells: &[SuiteCell]) -> String {
    let percent = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |p| format!("{p:.1}"));
    let mut out = String::from(
        "# Robustness: G_Suc (%) per factor and level\n\nLevel 0 is the clean scenes; levels 1–3 shift one factor more and more (docs/robustness.md). Brackets: 95% Wilson interval.\n",
    );
    for f in factors_of(cells) {
        let _ = write!(
            out,
            "\n## {}\n\n| method | level 0 | level 1 | level 2 | level 3 | drop 0→3 |\n|---|---:|---:|---:|---:|---:|\n",
            f.name()
        );
        for m in methods_of(cells) {
            let _ = write!(out, "| {m} |");
            for level in 0..=LEVELS {
                let t = cell(cells, m, f, level).map(|c| c.tally);
                let g = t.and_then(|t| t.g_suc());
                let w = t.and_then(|t| wilson_interval_percent(t.grasped, t.episodes));
                match w {
                    Some((lo, hi)) => {
                        let _ = write!(out, " {} [{lo:.0}, {hi:.0}] |", percent(g));
                    }
                    None => out.push_str(" – |"),
                }
            }
            let g = |l| cell(cells, m, f, l).and_then(|c| c.tally.g_suc());
            let drop = g(0).zip(g(LEVELS)).map(|(a, b)| a - b);
            let _ = writeln!(out, " {} |", percent(drop));
        }
    }
    out.push_str("\n## Robustness score\n\nThe mean over factors and levels 1–3 of G_Suc relative to the method's own level 0 (100: no loss).\n\n| method | score |\n|---|---:|\n");
    for m in methods_of(cells) {
        let _ = writeln!(out, "| {m} | {} |", percent(robustness_score(cells, m)));
    }
    out
}

/// The contact sheet's file name in a suite run's folder.
pub const CONTACT_SHEET: &str = "contact_sheet.png";

/// One line colour per method, in table order (repeating after eight).
const LINE_COLOURS: [&str; 8] = [
    "#1b6ca8", "#e07b00", "#2a9d3a", "#c23b3b", "#7b4fb0", "#8c5a3c", "#d45fa8", "#555555",
];

/// report.html of a suite run: the score table, one chart per factor (G_Suc against level, a
/// line per method, 95% Wilson whiskers), the tables per factor, and the contact sheet when the
/// run drew one. `command` is the command line that made the run.
pub fn suite_report_html(cells: &[SuiteCell], command: &str, contact_sheet: bool) -> String {
    let methods = methods_of(cells);
    let mut page = format!(
        "<!doctype html>\n<html lang=en><head><meta charset=utf-8><title>langgrasp robustness suite</title><style>{STYLE}</style></head><body>\n<h1>Robustness suite</h1>\n<p class=meta>command <code>{}</code> · level 0 is the clean scenes, levels 1–3 shift one factor more and more (docs/robustness.md)</p>\n<h2>Robustness score</h2>\n<p>The mean over factors and levels 1–3 of G_Suc relative to the method's own level 0 (100: no loss).</p>\n<table id=score><tr><th>method</th><th>score</th></tr>\n",
        super::html::escape(command)
    );
    for m in &methods {
        let score = robustness_score(cells, m).map_or("–".into(), |s| format!("{s:.1}"));
        let _ = writeln!(
            page,
            "<tr><td>{}</td><td>{score}</td></tr>",
            super::html::escape(m)
        );
    }
    page += "</table>\n<h2>G_Suc per level</h2>\n<div id=legend>";
    for (k, m) in methods.iter().enumerate() {
        let _ = write!(
            page,
            "<span style='color:{}'>■</span> {} ",
            LINE_COLOURS[k % LINE_COLOURS.len()],
            super::html::escape(m)
        );
    }
    page += "</div>\n<div id=charts>\n";
    for f in factors_of(cells) {
        page += &factor_chart(cells, &methods, f);
    }
    page += "</div>\n";
    if contact_sheet {
        let _ = write!(
            page,
            "<h2>What each level looks like</h2>\n<p>The first scene of each set as the robot gets it: its colour image, or for <code>depth</code> its measured depth (near light, far dark, no return red). Cyan crosses are the objects' centres where the robot's calibration puts them.</p>\n<img id=sheet src='{CONTACT_SHEET}' alt='one camera image per factor and level'>\n"
        );
    }
    page += "<h2>Tables</h2>\n<pre>";
    page += &super::html::escape(&robustness_md(cells));
    page += "</pre>\n<script>document.body.dataset.charts = document.querySelectorAll('#charts svg').length; const s = document.getElementById('sheet'); if (!s) { document.body.dataset.ready = 'yes'; } else if (s.complete) { document.body.dataset.sheet = s.naturalWidth; document.body.dataset.ready = 'yes'; } else { s.onload = s.onerror = () => { document.body.dataset.sheet = s.naturalWidth; document.body.dataset.ready = 'yes'; }; }</script>\n</body></html>\n";
    page
}

const STYLE: &str = "body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}#charts svg{margin:0 12px 12px 0}svg text{font:11px sans-serif}svg line.grid{stroke:#ddd}.meta{color:#555}#sheet{max-width:100%}";

/// One factor's chart: G_Suc (0–100) against level (0–3), a line per method with its 95%
/// Wilson interval as whiskers.
fn factor_chart(cells: &[SuiteCell], methods: &[&str], factor: Factor) -> String {
    let (w, h, left, top, bottom) = (260.0, 190.0, 34.0, 22.0, 26.0);
    let plot_w = w - left - 12.0;
    let plot_h = h - top - bottom;
    let x_of = |level: u8| left + plot_w * f64::from(level) / f64::from(LEVELS);
    let y_of = |g: f64| top + plot_h * (1.0 - g / 100.0);
    let mut svg = format!(
        "<svg class=factor data-factor='{name}' xmlns='http://www.w3.org/2000/svg' width='{w}' height='{h}' viewBox='0 0 {w} {h}' role='img' aria-label='G_Suc against level for {name}'>\n<text x='{left}' y='14' font-weight='600'>{name}</text>\n",
        name = factor.name()
    );
    for tick in [0.0, 50.0, 100.0] {
        let y = y_of(tick);
        let _ = writeln!(
            svg,
            "<line x1='{left}' y1='{y}' x2='{}' y2='{y}' class=grid /><text x='4' y='{}'>{tick}</text>",
            left + plot_w,
            y + 4.0
        );
    }
    for level in 0..=LEVELS {
        let _ = writeln!(
            svg,
            "<text x='{}' y='{}'>{level}</text>",
            x_of(level) - 3.0,
            h - 8.0
        );
    }
    for (k, m) in methods.iter().enumerate() {
        let colour = LINE_COLOURS[k % LINE_COLOURS.len()];
        let mut points = Vec::new();
        for level in 0..=LEVELS {
            let Some(t) = cell(cells, m, factor, level).map(|c| c.tally) else {
                continue;
            };
            let (Some(g), Some((lo, hi))) =
                (t.g_suc(), wilson_interval_percent(t.grasped, t.episodes))
            else {
                continue;
            };
            // Methods side by side at each level, so that equal lines stay visible.
            let x = x_of(level) + 3.0 * (k as f64 - (methods.len() as f64 - 1.0) / 2.0);
            let _ = writeln!(
                svg,
                "<line x1='{x:.1}' y1='{:.1}' x2='{x:.1}' y2='{:.1}' stroke='{colour}' /><circle cx='{x:.1}' cy='{:.1}' r='2.5' fill='{colour}'><title>{} level {level}: {g:.1}% [{lo:.1}, {hi:.1}] of {}</title></circle>",
                y_of(lo),
                y_of(hi),
                y_of(g),
                super::html::escape(m),
                t.episodes
            );
            points.push(format!("{x:.1},{:.1}", y_of(g)));
        }
        let _ = writeln!(
            svg,
            "<polyline points='{}' fill='none' stroke='{colour}' stroke-width='1.5' />",
            points.join(" ")
        );
    }
    svg.push_str("</svg>\n");
    svg
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::csv_rows::CsvRow;

    fn tally(episodes: usize, grasped: usize) -> Tally {
        Tally {
            episodes,
            localized: episodes,
            grasped,
        }
    }

    fn cells() -> Vec<SuiteCell> {
        let mut cells = vec![SuiteCell {
            method: "m".into(),
            factor: None,
            level: 0,
            tally: tally(10, 10),
        }];
        for (level, grasped) in [(1, 9), (2, 6), (3, 3)] {
            cells.push(SuiteCell {
                method: "m".into(),
                factor: Some(Factor::Light),
                level,
                tally: tally(10, grasped),
            });
        }
        cells
    }

    #[test]
    fn the_score_is_the_mean_of_g_suc_relative_to_level_0() {
        let score = robustness_score(&cells(), "m").unwrap();
        assert!((score - 60.0).abs() < 1e-9, "{score}");
    }

    #[test]
    fn the_tables_carry_level_0_under_each_factor_and_the_drop() {
        let csv = robustness_csv(&cells());
        assert!(csv.starts_with(&(RobustnessRow::HEADER.join(",") + "\n")));
        assert!(csv.contains("\nm,light,0,10,10,10,100.00,100.00,"), "{csv}");
        assert_eq!(csv.lines().count(), 5);
        let md = robustness_md(&cells());
        assert!(md.contains("## light"), "{md}");
        assert!(md.contains("| 70.0 |"), "the drop from 100 to 30: {md}");
        assert!(md.contains("| m | 60.0 |"), "{md}");
    }

    #[test]
    fn the_page_has_a_chart_per_factor_and_names_every_method() {
        let page = suite_report_html(&cells(), "langgrasp suite run <x>", true);
        assert_eq!(page.matches("<svg class=factor").count(), 1);
        assert!(page.contains("data-factor='light'"));
        assert_eq!(page.matches("<circle").count(), 4, "levels 0–3");
        assert!(page.contains("&lt;x&gt;"), "the command is escaped");
        assert!(page.contains(CONTACT_SHEET));
        assert!(!suite_report_html(&cells(), "c", false).contains(CONTACT_SHEET));
    }
}
