//! Stage 1's first half: every object the camera sees, each with a box, a full-resolution mask,
//! a category, attributes and a feature vector, for the grounder to choose from. A source
//! implements [`ProposalSource`] and sees the observation alone.
//!
//! - [`sources`]: the trait, the method's slot, the truth's proposals and the depth baseline;
//! - [`net`], [`head`]: the learned proposals, first and second stage, through ort;
//! - [`shape`]: a proposal's category checked against the shape its depth shows;
//! - [`colour`]: an object's colour name by the vote of its pixels.

pub mod colour;
pub mod head;
pub mod net;
pub mod shape;
pub mod sources;

pub use sources::{
    DepthProposals, PLAIN_FEATURES, ProposalSource, ProposalStage, category_slot, touching_groups,
    truth_proposals,
};
