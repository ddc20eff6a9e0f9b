//! Data for the learned stage 2: rendered tabletop images with per-instance ground truth, and
//! the point crops the networks train and run on.
//!
//! - [`render`]: `langgrasp dataset` images (rgb, depth, instances, meta.json);
//! - [`crops`]: box and mask crops, noise, sampling, and the networks' point normalisation.

pub mod crops;
pub mod render;
