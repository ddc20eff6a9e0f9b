//! Perception: what the robot makes of the camera image and the instruction. Sees only the
//! [`stages::Observation`]; ground truth reaches the oracle stages alone, as an explicit
//! [`stages::Truth`] argument.
//!
//! Three stages, one folder each, behind the traits of [`stages`]:
//! - [`proposals`]: stage 1's first half, every object in the frame (box, mask, category,
//!   colour, feature): the learned two stages, the depth baseline, the truth;
//! - [`grounding`]: stage 1's second half, the instruction's target among the proposals;
//! - [`pose`]: stage 2, the grounded object's pose and size (network, crops, glass, neighbours).
//!
//! And what the stages share: [`stages`] (their inputs, outputs and traits), [`slots`] (the
//! slots a method fills), [`table`] (the table plane measured in the depth), [`oracle`] (the
//! ground-truth stages), [`onnx`] (loading a network
//! against its stage's contract) and [`language`] (the sentence encoder, tokenizers + MiniLM).

pub mod grounding;
pub mod language;
pub mod onnx;
pub mod oracle;
pub mod pose;
pub mod proposals;
pub mod slots;
pub mod stages;
pub mod table;

pub use language::{TextEncoder, TokenFeatures};
