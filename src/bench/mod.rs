//! The benchmark: methods as compositions of stages, episodes run and judged, and the paper's
//! tables written from them.
//!
//! - [`method`]: the named methods and their stages;
//! - [`episode`]: one scene × instruction × method;
//! - [`run`]: all of them, scenes in parallel, and the output files;
//! - [`report`]: episodes.csv, summary.csv and the Table IV layout;
//! - [`images`]: a picture per episode.

pub mod episode;
pub mod images;
pub mod method;
pub mod report;
pub mod run;

pub use method::{METHODS, Method, method};
pub use run::{BenchOptions, BenchResult, run_bench};
