//! langgrasp: a seeded, headless benchmark of language-guided, category-level 6-DoF grasping
//! with a simulated Baxter, after Cheang et al. (ICRA 2022).
//!
//! The stages of the data flow (DESIGN.md), one module each:
//! - [`sim`]: the MuJoCo world, off-screen RGB-D + instance rendering, the depth sensor model,
//!   and the one observation call;
//! - [`objects`], [`robot`], [`scene`]: the object library, Baxter, and the benchmark scenes
//!   with their instructions and the resolver of their spatial words;
//! - [`perception`]: from image and instruction to the target's box, mask, pose and size (stage
//!   traits, oracles, the learned stage 2, the language encoder);
//! - [`grasp`]: planners, execution through the actuators, the success judge;
//! - [`method`]: methods as compositions of stages, built once per worker;
//! - [`bench`]: episodes, the run, the paper's tables;
//! - [`dataset`]: rendered training and evaluation images, training crops, stage 2's evaluation;
//!
//! and what they share: [`geometry`] (frames, intrinsics, back-projection), [`metrics`] (every
//! metric definition), [`imaging`] (PNG output and drawing), [`files`] (atomic writes),
//! [`parallel`] (work over threads, results in order), [`stats`] (the one quantile), [`timing`]
//! (spreads of timings) and [`native`] (finding the fetched native libraries).

pub mod bench;
pub mod dataset;
pub mod files;
pub mod geometry;
pub mod grasp;
pub mod imaging;
pub mod method;
pub mod metrics;
pub mod native;
pub mod objects;
pub mod parallel;
pub mod perception;
pub mod robot;
pub mod scene;
pub mod sim;
pub mod stats;
pub mod timing;
