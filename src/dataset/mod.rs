//! Data for the learned stages: rendered tabletop images with per-instance ground truth, the
//! training crops cut from them, and the evaluation of stage 2 on them. Builds on perception
//! (its crops and networks); perception never imports this module.
//!
//! - [`render`]: `langgrasp dataset` images (rgb, depth, instances, meta.json);
//! - [`augment`]: the paper's training crops (expanded boxes, dilated masks, noise, labels);
//! - [`evaluate`]: NOCS metrics of the learned stage 2 and the crop × segmentation ablation;
//! - [`eval_proposals`]: detection metrics of the proposal stage;
//! - [`paraphrase`]: the grounder's training text said again in the lexicon's training words.

pub mod augment;
pub mod eval_proposals;
pub mod evaluate;
pub mod paraphrase;
pub mod render;
