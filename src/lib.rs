//! langgrasp: a seeded, headless benchmark of language-guided, category-level 6-DoF grasping
//! with a simulated Baxter, after Cheang et al. (ICRA 2022).
//!
//! The stages of the data flow (DESIGN.md), one module each:
//! - [`sim`]: the MuJoCo world, off-screen RGB-D + instance rendering, the depth sensor model;
//! - [`perception`]: from image and instruction to the target's pose (language encoder so far);
//!
//! and what they share: [`geometry`] (frames, intrinsics, back-projection), [`imaging`] (PNG
//! output) and [`native`] (finding the fetched native libraries).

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
pub mod perception;
pub mod robot;
pub mod scene;
pub mod sim;
pub mod timing;
