//! Perception: what the robot makes of the camera image and the instruction.
//!
//! For now the language encoder; the grounding and pose stages come with their issues.

pub mod language;

pub use language::{TextEncoder, TokenFeatures};
