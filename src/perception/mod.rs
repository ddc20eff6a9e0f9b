//! Perception: what the robot makes of the camera image and the instruction.
//!
//! - [`stages`]: the grounding and pose stage traits, their inputs and outputs, and the oracle
//!   implementations;
//! - [`language`]: the sentence encoder (tokenizers + MiniLM through ort).

pub mod evaluate;
pub mod language;
pub mod pose_net;
pub mod stages;

pub use language::{TextEncoder, TokenFeatures};
