//! The benchmark's tables from its episodes: episodes.csv, timings.csv, summary.csv, and the paper's
//! Table IV layout (per scene × per category L_Auc and G_Suc) as table.md and table.csv.

use super::csv_rows::{EpisodeRow, SummaryRow, TableRow, TimingRow, write_rows};
use super::episode::EpisodeRecord;
use crate::metrics::rate_percent;
use crate::objects::Category;
use std::fmt::Write;

/// Categories in table order (the scenes' three).
pub const TABLE_CATEGORIES: [Category; 3] = [Category::Bottle, Category::Bowl, Category::Mug];

/// Counts of one cell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Episodes.
    pub episodes: usize,
    /// Localized ones.
    pub localized: usize,
    /// Grasped ones.
    pub grasped: usize,
}

impl Tally {
    /// Tally of the episodes for which `keep` holds.
    pub fn of<'a>(
        episodes: impl IntoIterator<Item = &'a EpisodeRecord>,
        keep: impl Fn(&EpisodeRecord) -> bool,
    ) -> Tally {
        episodes
            .into_iter()
            .filter(|e| keep(e))
            .fold(Tally::default(), |t, e| Tally {
                episodes: t.episodes + 1,
                localized: t.localized + usize::from(e.localized),
                grasped: t.grasped + usize::from(e.grasped),
            })
    }

    /// L_Auc in percent.
    pub fn l_auc(&self) -> Option<f64> {
        rate_percent(self.localized, self.episodes)
    }

    /// G_Suc in percent.
    pub fn g_suc(&self) -> Option<f64> {
        rate_percent(self.grasped, self.episodes)
    }
}

fn percent(v: Option<f64>) -> String {
    v.map(|p| format!("{p:.2}")).unwrap_or_default()
}

/// episodes.csv: one [`EpisodeRow`] per episode.
pub fn episodes_csv(episodes: &[EpisodeRecord]) -> String {
    write_rows(episodes.iter().map(EpisodeRow::from))
}

/// timings.csv: one [`TimingRow`] per episode.
pub fn timings_csv(episodes: &[EpisodeRecord]) -> String {
    write_rows(episodes.iter().map(TimingRow::from))
}

/// The methods in the order they first appear.
pub(crate) fn methods_of(episodes: &[EpisodeRecord]) -> Vec<String> {
    in_first_seen_order(episodes.iter().map(|e| e.method.as_str()))
        .into_iter()
        .map(String::from)
        .collect()
}

/// Each name once, in the order first seen.
pub(crate) fn in_first_seen_order<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for n in names {
        if !out.contains(&n) {
            out.push(n);
        }
    }
    out
}

fn scenes_of(episodes: &[EpisodeRecord]) -> Vec<String> {
    let mut out: Vec<String> = episodes.iter().map(|e| e.scene.clone()).collect();
    out.sort();
    out.dedup();
    out
}

/// The table's categories, then `None` for all of them.
pub(crate) fn categories_and_all() -> impl Iterator<Item = Option<Category>> + Clone {
    TABLE_CATEGORIES.into_iter().map(Some).chain([None])
}

fn category_name(c: Option<Category>) -> &'static str {
    c.map_or("all", Category::name)
}

/// The tallies of method `m` in each category and `all`, within `scene` (`"all"`: every scene).
fn method_cells<'a>(
    episodes: &'a [EpisodeRecord],
    m: &'a str,
    scene: &'a str,
) -> impl Iterator<Item = (&'static str, Tally)> + 'a {
    categories_and_all().map(move |category| {
        let t = Tally::of(episodes, |e| {
            e.method == m
                && (scene == "all" || e.scene == scene)
                && category.is_none_or(|c| e.category == c)
        });
        (category_name(category), t)
    })
}

/// summary.csv: a [`SummaryRow`] for each method and each category and `all`.
pub fn summary_csv(episodes: &[EpisodeRecord]) -> String {
    let mut rows = Vec::new();
    for m in methods_of(episodes) {
        for (category, t) in method_cells(episodes, &m, "all") {
            rows.push(SummaryRow {
                method: m.clone(),
                category: category.into(),
                episodes: t.episodes,
                localized: t.localized,
                grasped: t.grasped,
                l_auc: t.l_auc(),
                g_suc: t.g_suc(),
            });
        }
    }
    write_rows(rows)
}

/// table.csv: a [`TableRow`] for every (method, scene or `all`, category or `all`) cell.
pub fn table_csv(episodes: &[EpisodeRecord]) -> String {
    let mut rows = Vec::new();
    let scenes = scenes_of(episodes);
    for m in methods_of(episodes) {
        for scene in scenes.iter().map(String::as_str).chain(["all"]) {
            for (category, t) in method_cells(episodes, &m, scene) {
                rows.push(TableRow {
                    method: m.clone(),
                    scene: scene.into(),
                    category: category.into(),
                    episodes: t.episodes,
                    localized: t.localized,
                    grasped: t.grasped,
                    l_auc: t.l_auc(),
                    g_suc: t.g_suc(),
                });
            }
        }
    }
    write_rows(rows)
}

/// L_Auc / G_Suc for bowl, mug, bottle and overall, percent.
pub type PaperRow = [(f64, f64); 4];

/// The paper's Table IV (Cheang et al., ICRA 2022, real Baxter, ten scenes): method, its row
/// name in the paper, and its figures.
pub const PAPER_TABLE_IV: [(&str, &str, PaperRow); 3] = [
    (
        "ingress",
        "INGRESS",
        [
            (82.00, 75.33),
            (77.55, 72.79),
            (77.78, 69.31),
            (78.40, 72.22),
        ],
    ),
    (
        "ours-bbox",
        "Ours(Bbox)",
        [
            (88.24, 82.35),
            (81.63, 79.59),
            (95.16, 86.56),
            (88.34, 82.83),
        ],
    ),
    (
        "ours-mask",
        "Ours(Mask)",
        [
            (88.24, 83.36),
            (81.63, 80.27),
            (95.16, 90.86),
            (88.34, 84.83),
        ],
    ),
];

/// The categories of the paper's Table IV, in its order.
const PAPER_CATEGORIES: [Category; 3] = [Category::Bowl, Category::Mug, Category::Bottle];

/// The paper's Table IV layout for the methods of the run that it has: ours and the paper's
/// real-robot figures, row under row.
fn paper_layout(episodes: &[EpisodeRecord]) -> String {
    let methods = methods_of(episodes);
    let rows: Vec<_> = PAPER_TABLE_IV
        .iter()
        .filter(|(m, _, _)| methods.iter().any(|x| x == m))
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut out = String::from(
        "\n## Table IV layout: ours in simulation beside the paper's real robot\n\n| method | source |",
    );
    for c in PAPER_CATEGORIES {
        let _ = write!(out, " {c} L_Auc | {c} G_Suc |");
    }
    out.push_str(" overall L_Auc | overall G_Suc |\n|---|---|");
    out.push_str(&"---:|".repeat(2 * PAPER_CATEGORIES.len() + 2));
    out.push('\n');
    for (method, label, paper) in rows {
        let _ = write!(out, "| {label} | langgrasp (`{method}`) |");
        for c in PAPER_CATEGORIES.into_iter().map(Some).chain([None]) {
            let t = Tally::of(episodes, |e| {
                e.method == *method && c.is_none_or(|c| e.category == c)
            });
            let _ = write!(out, " {} | {} |", percent(t.l_auc()), percent(t.g_suc()));
        }
        let _ = write!(out, "\n| {label} | paper, real robot |");
        for (l, g) in paper {
            let _ = write!(out, " {l:.2} | {g:.2} |");
        }
        out.push('\n');
    }
    out
}

/// table.md: the paper's Table IV layout for its methods, then per method rows of scenes and
/// columns of categories, each cell L_Auc / G_Suc, plus the overall row and column.
pub fn table_md(episodes: &[EpisodeRecord]) -> String {
    let mut out = String::from(
        "# Grasping benchmark: L_Auc / G_Suc (%) per scene and category\n\nL_Auc = localized / episodes, G_Suc = grasped / episodes (DESIGN.md). Empty: no episodes.\n",
    );
    out += &paper_layout(episodes);
    let scenes = scenes_of(episodes);
    for m in methods_of(episodes) {
        let _ = write!(out, "\n## {m}\n\n| scene |");
        for c in TABLE_CATEGORIES {
            let _ = write!(out, " {c} L_Auc | {c} G_Suc |");
        }
        out.push_str(" overall L_Auc | overall G_Suc | episodes |\n|---|");
        out.push_str(&"---:|".repeat(2 * TABLE_CATEGORIES.len() + 3));
        out.push('\n');
        for scene in scenes.iter().map(String::as_str).chain(["overall"]) {
            let _ = write!(out, "| {scene} |");
            let in_scene =
                |e: &EpisodeRecord| e.method == m && (scene == "overall" || e.scene == scene);
            for c in TABLE_CATEGORIES {
                let t = Tally::of(episodes, |e| in_scene(e) && e.category == c);
                let _ = write!(out, " {} | {} |", percent(t.l_auc()), percent(t.g_suc()));
            }
            let t = Tally::of(episodes, in_scene);
            let _ = writeln!(
                out,
                " {} | {} | {} |",
                percent(t.l_auc()),
                percent(t.g_suc()),
                t.episodes
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(scene: &str, category: Category, localized: bool, grasped: bool) -> EpisodeRecord {
        EpisodeRecord {
            scene: scene.into(),
            instruction: "i01".into(),
            kind: crate::scene::InstructionType::A,
            text: "Grasp the mug, please".into(),
            target: "o1".into(),
            category,
            method: "oracle".into(),
            chosen: Some("o1".into()),
            localized,
            grasped,
            failure: None,
            detail: String::new(),
            arm: Some(crate::robot::Arm::Left),
            feature: Some(crate::grasp::Feature::Rim),
            position_error_cm: None,
            rotation_error_deg: None,
            plan_ms: 1.0,
            perception_ms: 0.5,
            physics_ms: 2.0,
            render_ms: 3.0,
            simulated_s: 4.0,
        }
    }

    #[test]
    fn summary_counts_per_category_and_overall() {
        let e = vec![
            record("scene_01", Category::Mug, true, true),
            record("scene_01", Category::Mug, true, false),
            record("scene_02", Category::Bowl, false, false),
        ];
        let s = summary_csv(&e);
        assert!(s.contains("oracle,mug,2,2,1,100.00,50.00\n"), "{s}");
        assert!(s.contains("oracle,bowl,1,0,0,0.00,0.00\n"), "{s}");
        assert!(s.contains("oracle,bottle,0,0,0,,\n"), "{s}");
        assert!(s.contains("oracle,all,3,2,1,66.67,33.33\n"), "{s}");
    }

    #[test]
    fn the_paper_layout_leads_with_its_methods_beside_the_paper() {
        let mut e = record("scene_01", Category::Mug, true, false);
        e.method = "ours-mask".into();
        let table = table_md(&[e, record("scene_01", Category::Bowl, true, true)]);
        let layout = table
            .find("## Table IV layout")
            .expect("the layout is there");
        assert!(layout < table.find("## ours-mask").unwrap());
        assert!(
            table.contains("| Ours(Mask) | langgrasp (`ours-mask`) |  |  | 100.00 | 0.00 |  |  | 100.00 | 0.00 |"),
            "{table}"
        );
        assert!(table.contains("| Ours(Mask) | paper, real robot | 88.24 | 83.36 |"));
        assert!(!table.contains("INGRESS"), "only the methods that ran");
        assert!(
            !table_md(&[record("scene_01", Category::Mug, true, true)]).contains("Table IV layout")
        );
    }

    #[test]
    fn episodes_read_back_field_for_field_with_commas_quotes_and_newlines() {
        let mut e = record("scene,01", Category::Mug, true, true);
        e.text = "the \"red\" mug,\nplease".into();
        e.target = "o1,\"o2\"".into();
        let rows: Vec<EpisodeRow> = super::super::csv_rows::read_rows(&episodes_csv(&[e.clone()]))
            .expect("episodes.csv reads back");
        assert_eq!(rows, vec![EpisodeRow::from(&e)]);
        assert_eq!(
            (rows[0].scene.as_str(), rows[0].text.as_str()),
            ("scene,01", e.text.as_str())
        );
    }
}
