//! The benchmark: episodes run and judged, and the paper's tables written from them. Methods
//! and their built stages come from [`crate::method`]; nothing here knows one stage from
//! another.
//!
//! - [`episode`]: one scene × instruction × method, in a straight line;
//! - [`run`]: all of them, scenes in parallel over workers, and the output files;
//! - [`store`]: the run's folder as it fills (plan, finished scenes), for resuming and merging;
//! - [`profile`]: the harness's steps against a bare `mj_step` loop on the exported model;
//! - [`speed`]: every figure of `render --profile` in one report;
//! - [`merge`]: shards' folders joined into the whole run's;
//! - [`shard`]: a deterministic share of the scenes for job arrays;
//! - [`provenance`]: versions, inputs and machine, for run.json and for refusing to mix runs;
//! - [`report`]: episodes.csv, summary.csv and the Table IV layout;
//! - [`images`]: a picture per episode;
//! - [`html`]: report.html, the run to look at in a browser;
//! - [`compare`]: a finished run against a reference (flips, intervals, a verdict);
//! - [`grounding`]: stage 1 alone on the scenes (`eval-grounding`);
//! - [`suite`]: the robustness suite, generated, run, merged and compared; [`robustness`]: its
//!   tables, score and page.

pub mod compare;
pub mod csv_rows;
pub mod episode;
pub mod exact_float;
pub mod grounding;
pub mod html;
pub mod images;
pub mod merge;
pub mod profile;
pub mod provenance;
pub mod report;
pub mod robustness;
pub mod run;
pub mod shard;
pub mod speed;
pub mod store;
pub mod suite;

pub use run::{BenchOptions, BenchResult, run_bench};
