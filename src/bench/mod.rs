//! The benchmark: episodes run and judged, and the paper's tables written from them. Methods
//! and their built stages come from [`crate::method`]; nothing here knows one stage from
//! another.
//!
//! - [`episode`]: one scene × instruction × method, in a straight line;
//! - [`run`]: all of them, scenes in parallel over workers, and the output files;
//! - [`report`]: episodes.csv, summary.csv and the Table IV layout;
//! - [`images`]: a picture per episode;
//! - [`grounding`]: stage 1 alone on the scenes (`eval-grounding`).

pub mod episode;
pub mod grounding;
pub mod images;
pub mod report;
pub mod run;

pub use run::{BenchOptions, BenchResult, run_bench};
