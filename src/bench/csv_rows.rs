//! The rows of the CSV files a run writes (episodes.csv, timings.csv, summary.csv, table.csv),
//! written and read through the `csv` crate with serde: `compare` reads episodes.csv back into
//! the same [`EpisodeRow`] the run wrote, so a text, id or file name holding a comma, a quote
//! or a newline survives the round trip.

use super::episode::EpisodeRecord;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// What episodes.csv writes for a missing chosen object or arm.
pub const NONE: &str = "none";

/// A CSV file's row type and its header, which is written even when there are no rows.
pub trait CsvRow: Serialize + DeserializeOwned {
    /// The column names, in the order of the struct's fields.
    const HEADER: &'static [&'static str];
}

/// One row of episodes.csv: everything a run decides about one episode (the same for any number
/// of jobs); wall-clock times go to [`TimingRow`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    pub scene: String,
    pub instruction: String,
    /// The instruction's description type, a–e.
    #[serde(rename = "type")]
    pub kind: String,
    pub text: String,
    pub target: String,
    pub category: String,
    pub method: String,
    /// The object the grounding chose, or `none`.
    pub chosen: String,
    #[serde(with = "zero_one")]
    pub localized: bool,
    #[serde(with = "zero_one")]
    pub grasped: bool,
    /// The failure's name, empty on success.
    pub failure: String,
    pub detail: String,
    /// The plan's arm, or `none`.
    pub arm: String,
    /// The grasped feature, empty without a plan.
    pub feature: String,
    #[serde(with = "fixed3::option")]
    pub position_error_cm: Option<f64>,
    #[serde(with = "fixed3::option")]
    pub rotation_error_deg: Option<f64>,
    #[serde(with = "fixed3")]
    pub simulated_s: f64,
}

impl CsvRow for EpisodeRow {
    const HEADER: &'static [&'static str] = &[
        "scene",
        "instruction",
        "type",
        "text",
        "target",
        "category",
        "method",
        "chosen",
        "localized",
        "grasped",
        "failure",
        "detail",
        "arm",
        "feature",
        "position_error_cm",
        "rotation_error_deg",
        "simulated_s",
    ];
}

impl From<&EpisodeRecord> for EpisodeRow {
    fn from(e: &EpisodeRecord) -> EpisodeRow {
        EpisodeRow {
            scene: e.scene.clone(),
            instruction: e.instruction.clone(),
            kind: e.kind.letter().to_string(),
            text: e.text.clone(),
            target: e.target.clone(),
            category: e.category.name().to_string(),
            method: e.method.clone(),
            chosen: e.chosen.clone().unwrap_or_else(|| NONE.into()),
            localized: e.localized,
            grasped: e.grasped,
            failure: e.failure.map_or("", |f| f.name()).to_string(),
            detail: e.detail.clone(),
            arm: e.arm.map_or(NONE, |a| a.name()).to_string(),
            feature: e.feature.map_or("", |f| f.name()).to_string(),
            position_error_cm: e.position_error_cm,
            rotation_error_deg: e.rotation_error_deg,
            simulated_s: e.simulated_s,
        }
    }
}

/// One row of timings.csv: an episode's wall-clock milliseconds of perception + planning
/// (`plan_ms`) and of the perception in it, of physics (0 when the episode replayed an
/// identical plan's run), and of the scene frame's render.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimingRow {
    pub scene: String,
    pub instruction: String,
    pub method: String,
    #[serde(with = "fixed3")]
    pub plan_ms: f64,
    #[serde(with = "fixed3")]
    pub perception_ms: f64,
    #[serde(with = "fixed3")]
    pub physics_ms: f64,
    #[serde(with = "fixed3")]
    pub render_ms: f64,
}

impl CsvRow for TimingRow {
    const HEADER: &'static [&'static str] = &[
        "scene",
        "instruction",
        "method",
        "plan_ms",
        "perception_ms",
        "physics_ms",
        "render_ms",
    ];
}

impl From<&EpisodeRecord> for TimingRow {
    fn from(e: &EpisodeRecord) -> TimingRow {
        TimingRow {
            scene: e.scene.clone(),
            instruction: e.instruction.clone(),
            method: e.method.clone(),
            plan_ms: e.plan_ms,
            perception_ms: e.perception_ms,
            physics_ms: e.physics_ms,
            render_ms: e.render_ms,
        }
    }
}

/// One row of summary.csv: a method's counts and rates in one category or `all`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    pub method: String,
    pub category: String,
    pub episodes: usize,
    pub localized: usize,
    pub grasped: usize,
    /// Percent, empty without episodes.
    #[serde(with = "fixed2::option")]
    pub l_auc: Option<f64>,
    /// Percent, empty without episodes.
    #[serde(with = "fixed2::option")]
    pub g_suc: Option<f64>,
}

impl CsvRow for SummaryRow {
    const HEADER: &'static [&'static str] = &[
        "method",
        "category",
        "episodes",
        "localized",
        "grasped",
        "l_auc",
        "g_suc",
    ];
}

/// One row of table.csv: a (method, scene or `all`, category or `all`) cell of Table IV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    pub method: String,
    pub scene: String,
    pub category: String,
    pub episodes: usize,
    pub localized: usize,
    pub grasped: usize,
    #[serde(with = "fixed2::option")]
    pub l_auc: Option<f64>,
    #[serde(with = "fixed2::option")]
    pub g_suc: Option<f64>,
}

impl CsvRow for TableRow {
    const HEADER: &'static [&'static str] = &[
        "method",
        "scene",
        "category",
        "episodes",
        "localized",
        "grasped",
        "l_auc",
        "g_suc",
    ];
}

/// One row of robustness.csv: a method's counts on one factor × level of the robustness suite
/// (level 0, the clean scenes, repeated under every factor).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobustnessRow {
    pub method: String,
    pub factor: String,
    pub level: u8,
    pub episodes: usize,
    pub localized: usize,
    pub grasped: usize,
    #[serde(with = "fixed2::option")]
    pub l_auc: Option<f64>,
    #[serde(with = "fixed2::option")]
    pub g_suc: Option<f64>,
    /// The 95% Wilson interval of G_Suc, percent.
    #[serde(with = "fixed2::option")]
    pub g_suc_low: Option<f64>,
    #[serde(with = "fixed2::option")]
    pub g_suc_high: Option<f64>,
}

impl CsvRow for RobustnessRow {
    const HEADER: &'static [&'static str] = &[
        "method",
        "factor",
        "level",
        "episodes",
        "localized",
        "grasped",
        "l_auc",
        "g_suc",
        "g_suc_low",
        "g_suc_high",
    ];
}

/// CSV text of `rows` under `T::HEADER` (fields quoted where they hold a comma, quote or line
/// break; lines end in `\n`).
pub fn write_rows<T: CsvRow>(rows: impl IntoIterator<Item = T>) -> String {
    let mut writer = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    let written = writer
        .write_record(T::HEADER)
        .and_then(|()| rows.into_iter().try_for_each(|r| writer.serialize(r)));
    // Serialising strings, numbers and booleans into memory has no way to fail.
    written.expect("a CSV row serialises into memory");
    let bytes = writer.into_inner().expect("flushing into memory");
    String::from_utf8(bytes).expect("every field is UTF-8")
}

/// The rows of CSV `text` with a header row; columns are found by name, so extra columns are
/// ignored and a missing one is named.
pub fn read_rows<T: CsvRow>(text: &str) -> Result<Vec<T>, String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    if let Some(missing) = T::HEADER.iter().find(|h| !header.iter().any(|c| c == **h)) {
        return Err(format!("no `{missing}` column"));
    }
    reader
        .deserialize()
        .map(|row| row.map_err(|e| describe(&e)))
        .collect()
}

fn describe(e: &csv::Error) -> String {
    let what = match e.kind() {
        csv::ErrorKind::Deserialize { err, .. } => match err.field() {
            Some(f) => format!("column {}: {}", f + 1, err.kind()),
            None => err.kind().to_string(),
        },
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields, not {expected_len}"),
        _ => e.to_string(),
    };
    match e.position() {
        Some(p) => format!("line {}: {what}", p.line()),
        None => what,
    }
}

/// A flag written as `0` or `1`.
mod zero_one {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    pub fn serialize<S: Serializer>(v: &bool, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(u8::from(*v))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
        match String::deserialize(d)?.as_str() {
            "1" => Ok(true),
            "0" => Ok(false),
            v => Err(D::Error::custom(format!("`{v}` is not 0 or 1"))),
        }
    }
}

/// Fixed-point decimals, as the tables have always printed them; an absent value is empty.
macro_rules! fixed_module {
    ($name:ident, $digits:literal) => {
        #[doc = concat!("A number written with ", stringify!($digits), " decimals.")]
        pub mod $name {
            use serde::{Deserialize, Deserializer, Serializer, de::Error};

            pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(&format!("{v:.prec$}", prec = $digits))
            }

            pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
                let text = String::deserialize(d)?;
                text.parse()
                    .map_err(|_| D::Error::custom(format!("`{text}` is not a number")))
            }

            /// The same, empty when absent.
            pub mod option {
                use serde::{Deserialize, Deserializer, Serializer, de::Error};

                pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
                    match v {
                        Some(v) => s.serialize_str(&format!("{v:.prec$}", prec = $digits)),
                        None => s.serialize_str(""),
                    }
                }

                pub fn deserialize<'de, D: Deserializer<'de>>(
                    d: D,
                ) -> Result<Option<f64>, D::Error> {
                    let text = String::deserialize(d)?;
                    if text.is_empty() {
                        return Ok(None);
                    }
                    text.parse()
                        .map(Some)
                        .map_err(|_| D::Error::custom(format!("`{text}` is not a number")))
                }
            }
        }
    };
}

fixed_module!(fixed2, 2);
fixed_module!(fixed3, 3);

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> EpisodeRow {
        EpisodeRow {
            scene: "a,b".into(),
            instruction: "i\"01\"".into(),
            kind: "e".into(),
            text: "the \"red\" mug,\nplease\r\nnow".into(),
            target: "o1,o2".into(),
            category: "mug".into(),
            method: "my, method".into(),
            chosen: NONE.into(),
            localized: true,
            grasped: false,
            failure: "wrong object".into(),
            detail: "chose o2, not o1".into(),
            arm: "left".into(),
            feature: "rim".into(),
            position_error_cm: Some(1.25),
            rotation_error_deg: None,
            simulated_s: 4.5,
        }
    }

    #[test]
    fn ids_and_texts_with_commas_quotes_and_newlines_round_trip() {
        let text = write_rows([row(), row()]);
        assert_eq!(read_rows::<EpisodeRow>(&text).unwrap(), vec![row(), row()]);
        assert!(text.starts_with(&(EpisodeRow::HEADER.join(",") + "\n")));
        assert!(text.contains("\"a,b\",\"i\"\"01\"\"\",e,"), "{text}");
    }

    /// The first line serde writes for `row`: its field names.
    fn serde_header<T: CsvRow>(row: T) -> String {
        let mut writer = csv::Writer::from_writer(Vec::new());
        writer.serialize(row).unwrap();
        let text = String::from_utf8(writer.into_inner().unwrap()).unwrap();
        text.lines().next().unwrap().to_string()
    }

    #[test]
    fn every_header_is_the_serialised_field_order_and_is_written_without_rows() {
        let cells = (3, 2, 1, Some(66.7), None);
        assert_eq!(serde_header(row()), EpisodeRow::HEADER.join(","));
        let timing = TimingRow {
            scene: "s".into(),
            instruction: "i01".into(),
            method: "m".into(),
            plan_ms: 1.0,
            perception_ms: 0.5,
            physics_ms: 2.0,
            render_ms: 3.0,
        };
        assert_eq!(serde_header(timing), TimingRow::HEADER.join(","));
        assert_eq!(
            serde_header(SummaryRow {
                method: "m".into(),
                category: "all".into(),
                episodes: cells.0,
                localized: cells.1,
                grasped: cells.2,
                l_auc: cells.3,
                g_suc: cells.4,
            }),
            SummaryRow::HEADER.join(",")
        );
        assert_eq!(
            serde_header(TableRow {
                method: "m".into(),
                scene: "all".into(),
                category: "all".into(),
                episodes: cells.0,
                localized: cells.1,
                grasped: cells.2,
                l_auc: cells.3,
                g_suc: cells.4,
            }),
            TableRow::HEADER.join(",")
        );
        assert_eq!(
            serde_header(RobustnessRow {
                method: "m".into(),
                factor: "light".into(),
                level: 2,
                episodes: cells.0,
                localized: cells.1,
                grasped: cells.2,
                l_auc: cells.3,
                g_suc: cells.4,
                g_suc_low: cells.3,
                g_suc_high: cells.4,
            }),
            RobustnessRow::HEADER.join(",")
        );
        assert_eq!(
            write_rows(Vec::<TableRow>::new()),
            TableRow::HEADER.join(",") + "\n"
        );
    }

    #[test]
    fn numbers_keep_their_decimals_and_absent_ones_are_empty() {
        let text = write_rows([SummaryRow {
            method: "oracle".into(),
            category: "bottle".into(),
            episodes: 0,
            localized: 0,
            grasped: 0,
            l_auc: None,
            g_suc: Some(100.0 / 3.0),
        }]);
        assert!(text.ends_with("\noracle,bottle,0,0,0,,33.33\n"), "{text}");
    }

    #[test]
    fn a_bad_row_names_its_line_and_a_missing_column_its_name() {
        let good = write_rows([row()]);
        let bad = good.replacen(",1,0,", ",yes,0,", 1);
        let e = read_rows::<EpisodeRow>(&bad).unwrap_err();
        assert!(
            e.contains("line") && e.contains("`yes` is not 0 or 1"),
            "{e}"
        );
        let e = read_rows::<TimingRow>("scene,instruction,method\n").unwrap_err();
        assert_eq!(e, "no `plan_ms` column");
        let short = format!("{}\na,b\n", EpisodeRow::HEADER.join(","));
        let e = read_rows::<EpisodeRow>(&short).unwrap_err();
        assert!(e.contains("2 fields, not 17"), "{e}");
    }
}
