//! Perception: what the robot makes of the camera image and the instruction. Sees only the
//! [`stages::Observation`]; ground truth reaches the oracle stages alone, as an explicit
//! [`stages::Truth`] argument.
//!
//! - [`stages`]: the stage traits, their inputs and outputs, and the slots a method fills;
//! - [`grounding`]: the grounders that choose the instruction's target among the proposals;
//! - [`oracle`]: the ground-truth stages;
//! - [`crops`]: stage 2's crops, point draws, normalisation and output decoding;
//! - [`pose_net`]: the learned stage 2 (point segmenter + pose/size estimator) through ort;
//! - [`silhouette`]: stage 2 for glass, from the silhouette standing on the table;
//! - [`neighbours`]: the frame's other objects completed to upright cylinders, for the planner;
//! - [`proposal_net`], [`proposal_head`]: the learned proposals, first and second stage;
//! - [`proposals`]: every object in the frame (box, mask, category, colour, feature);
//! - [`colour`]: an object's colour name by the vote of its pixels;
//! - [`shape`]: a proposal's category checked against the shape its depth shows;
//! - [`onnx`]: loading a network and checking it against its stage's contract;
//! - [`language`]: the sentence encoder (tokenizers + MiniLM through ort).

pub mod colour;
pub mod crops;
pub mod grounding;
pub mod language;
pub mod neighbours;
pub mod onnx;
pub mod oracle;
pub mod pose_net;
pub mod proposal_head;
pub mod proposal_net;
pub mod proposals;
pub mod shape;
pub mod silhouette;
pub mod stages;

pub use language::{TextEncoder, TokenFeatures};
