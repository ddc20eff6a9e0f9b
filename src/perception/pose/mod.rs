//! Stage 2: the grounded object's category-level pose and size from its depth points.
//!
//! - [`net`]: the learned point segmenter and pose/size estimator through ort;
//! - [`crops`]: the crops (box or mask), point draws, normalisation and output decoding;
//! - [`silhouette`]: stage 2 for glass, from the silhouette standing on the table;
//! - [`neighbours`]: the frame's other objects completed to upright cylinders, for the planner.

pub mod crops;
pub mod neighbours;
pub mod net;
pub mod silhouette;
